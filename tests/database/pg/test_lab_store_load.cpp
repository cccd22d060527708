// Four benches at once (docs/lab-store.md): four nfbench processes each run a simulated campaign of
// 120 trials into their own file and publish it to one real PostgreSQL server concurrently; every
// trial arrives exactly once and the lab report is the union of the four benches' own reports.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <fstream>
#include <nlohmann/json.hpp>
#include <pqxx/pqxx>
#include <sstream>
#include <string>
#include <vector>

#include "lab_test_util.h"
#include "nf/database/store.h"
#include "pg_server.h"

namespace nf::db {
namespace {

using testing::nfbench;
using testing::Outcome;
using testing::PgServer;
using testing::readText;
using testing::ScratchDir;

std::vector<std::string> sortedBody(const std::string& csv) {
  std::vector<std::string> out;
  std::istringstream in(csv);
  std::string line;
  std::getline(in, line);  // the header
  while (std::getline(in, line)) out.push_back(line);
  std::sort(out.begin(), out.end());
  return out;
}

TEST(LabStoreLoad, FourBenchesPublishingAtOnceGiveEveryTrialOnceAndTheUnionOfTheirReports) {
  std::string why;
  const std::string bin = PgServer::binDir(&why);
  if (bin.empty()) GTEST_SKIP() << why;
  PgServer server(bin);
  ScratchDir dir;
  const std::string uri = server.uri("lab");
  // The schema first, as the lab's administrator does once; the benches then only insert.
  ASSERT_EQ(nfbench(dir, {"publish", "--to", uri, "--schema-only"}).code, 0);

  nlohmann::json plan = nlohmann::json::parse(readText(std::string(NF_SOURCE_DIR) + "/examples/demo-campaign.json"));
  plan["repeats"] = 15;  // 2 azimuths x 4 algorithms x 15 = 120 trials
  plan["durations"]["fine_s"] = 40.0;
  plan["two_position"]["flip_time_s"] = 20.0;
  constexpr int kBenches = 4;
  std::vector<pid_t> pids;
  for (int b = 0; b < kBenches; ++b) {
    plan["devices"]["simulation"]["seed"] = 100 + b;
    plan["name"] = "load " + std::to_string(b);
    const std::string plan_path = dir.file("plan" + std::to_string(b) + ".json");
    std::ofstream(plan_path) << plan.dump(2);
    const std::string db = dir.file("bench" + std::to_string(b) + ".db");
    // Each bench publishes twice: once while the others are still running, once at the end.
    const std::string script = std::string("set -e; N='") + NF_NFBENCH + "'; \"$N\" run --campaign '" + plan_path +
                               "' --db '" + db + "' --sim --quiet --no-raw --bench-id bench-" + std::to_string(b) +
                               " > /dev/null; \"$N\" publish --db '" + db + "' --to '" + uri +
                               "' --quiet > /dev/null; \"$N\" publish --db '" + db + "' --to '" + uri +
                               "' --quiet > '" + dir.file("published" + std::to_string(b)) + "'";
    const pid_t pid = ::fork();
    if (pid == 0) {
      ::execl("/bin/sh", "sh", "-c", script.c_str(), static_cast<char*>(nullptr));
      ::_exit(127);
    }
    pids.push_back(pid);
  }
  for (const pid_t pid : pids) {
    int status = 0;
    ::waitpid(pid, &status, 0);
    ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "a bench process failed";
  }

  pqxx::connection c(uri);
  pqxx::work w(c);
  EXPECT_EQ(w.exec1("SELECT count(*) FROM campaigns")[0].as<int>(), kBenches);
  EXPECT_EQ(w.exec1("SELECT count(*) FROM trials")[0].as<int>(), kBenches * 120);
  EXPECT_EQ(w.exec1("SELECT count(DISTINCT uuid) FROM trials")[0].as<int>(), kBenches * 120);
  EXPECT_EQ(w.exec1("SELECT count(*) FROM trials GROUP BY bench_id ORDER BY 1 LIMIT 1")[0].as<int>(), 120);

  std::vector<std::string> local;
  std::string header;
  for (int b = 0; b < kBenches; ++b) {
    const std::string db = dir.file("bench" + std::to_string(b) + ".db");
    Store s = Store::open(db, {false, true, 5000});
    long long series = 0;
    for (const FinishedTrial& t : s.finishedTrials(1)) series += static_cast<long long>(s.trialSeries(t.row.id).size());
    EXPECT_EQ(w.exec_params1("SELECT count(*) FROM trial_series ts JOIN trials t ON t.id = ts.trial_id "
                             "WHERE t.bench_id = $1",
                             "bench-" + std::to_string(b))[0]
                  .as<long long>(),
              series);
    EXPECT_NE(readText(dir.file("published" + std::to_string(b))).find("trials 0 new, 120 already there"),
              std::string::npos);
    const Outcome mine = nfbench(dir, {"report", "--db", db, "--since", "2000-01-01"});
    ASSERT_EQ(mine.code, 0) << mine.err;
    header = mine.out.substr(0, mine.out.find('\n'));
    for (const std::string& line : sortedBody(mine.out)) local.push_back(line);
  }
  std::sort(local.begin(), local.end());
  const Outcome lab = nfbench(dir, {"report", "--db", uri});
  ASSERT_EQ(lab.code, 0) << lab.err;
  EXPECT_EQ(lab.out.substr(0, lab.out.find('\n')), header);
  EXPECT_EQ(sortedBody(lab.out), local);
  EXPECT_EQ(local.size(), static_cast<std::size_t>(kBenches * 12));
}

}  // namespace
}  // namespace nf::db
