// The plan's publish_to against a real PostgreSQL server (docs/lab-store.md "Publishing while the
// campaign runs"): a simulated campaign lands every trial once in the lab store and the lab report
// is the bench's own; with the server down the campaign completes all the same, the events say
// why once, and `nfbench publish` completes the lab store when the server is back.
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <nlohmann/json.hpp>
#include <pqxx/pqxx>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "../store_test_util.h"
#include "lab_test_util.h"
#include "nf/database/pg/background_publisher.h"
#include "nf/database/pg/lab_store.h"
#include "nf/database/store.h"
#include "pg_server.h"

namespace nf::db {
namespace {

using testing::lines;
using testing::nfbench;
using testing::Outcome;
using testing::PgServer;
using testing::PgSuite;
using testing::readText;
using testing::ScratchDir;

class LabPublishTo : public PgSuite<LabPublishTo> {
 protected:
  LabPublishTo() : PgSuite("p") {}
  std::string uri() const { return server_->uri(db_); }
  long long count(const std::string& sql) const {
    pqxx::connection c(uri());
    pqxx::work w(c);
    return w.exec1(sql)[0].as<long long>();
  }
  // The demo plan (8 trials) publishing to `to`, as bench `bench_id` when given.
  std::string plan(const std::string& to, const std::string& bench_id = "") const {
    nlohmann::json doc = nlohmann::json::parse(readText(std::string(NF_SOURCE_DIR) + "/examples/demo-campaign.json"));
    doc["publish_to"] = to;
    if (!bench_id.empty()) doc["bench_id"] = bench_id;
    const std::string path = dir_.file("plan.json");
    std::ofstream(path) << doc.dump(2);
    return path;
  }
  static std::vector<StoredEvent> publishEvents(const Store& s, RowId campaign) {
    std::vector<StoredEvent> out;
    for (const StoredEvent& e : s.events(campaign)) {
      if (e.event.kind == "publish") out.push_back(e);
    }
    return out;
  }

  ScratchDir dir_;
};

std::size_t occurrences(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

TEST_F(LabPublishTo, ASimulatedCampaignLandsEveryTrialOnceAndTheLabReportEqualsTheBenchs) {
  const std::string db = dir_.file("bench.db");
  const Outcome run =
      // --bench-id wins over the plan's bench_id.
      nfbench(dir_, {"run", "--campaign", plan(uri(), "bench-of-the-plan"), "--db", db, "--sim", "--quiet",
                     "--bench-id", "bench-7"});
  ASSERT_EQ(run.code, 0) << run.err;
  // The one line of the run's end, on stdout: the eight trials, none there before, no failure.
  EXPECT_NE(run.out.find("published to lab store '" + uri() + "': trials 8 new, 8 of 8 finished there; events "),
            std::string::npos)
      << run.out;
  EXPECT_NE(run.out.find(" 0 failed)\n"), std::string::npos) << run.out;
  EXPECT_EQ(run.err.find("publish"), std::string::npos) << run.err;

  OpenMode ro;
  ro.create_if_missing = false;
  ro.read_only = true;
  const Store local = Store::open(db, ro);
  const CampaignRecord campaign = local.campaigns().at(0);
  const std::vector<FinishedTrial> finished = local.finishedTrials(campaign.id);
  ASSERT_EQ(finished.size(), 8u);
  // Every trial exactly once, under its own uuid, with every series point of the bench's file.
  EXPECT_EQ(count("SELECT count(*) FROM trials"), 8);
  EXPECT_EQ(count("SELECT count(DISTINCT uuid) FROM trials"), 8);
  std::size_t series = 0;
  for (const FinishedTrial& t : finished) {
    series += local.trialSeries(t.row.id).size();
    EXPECT_EQ(count("SELECT count(*) FROM trials WHERE uuid = '" + t.row.uuid + "'"), 1) << t.row.uuid;
  }
  EXPECT_EQ(count("SELECT count(*) FROM trial_series"), static_cast<long long>(series));
  EXPECT_EQ(count("SELECT count(*) FROM campaigns WHERE status = 'completed' AND bench_id = 'bench-7' AND uuid = '" +
                  campaign.uuid + "'"),
            1);
  // The last round ran after the campaign completed: its Allan curves are there too.
  EXPECT_EQ(count("SELECT count(*) FROM allan_curves"), static_cast<long long>(local.allanCurves(campaign.id).size()));
  EXPECT_GT(local.allanCurves(campaign.id).size(), 0u);
  // The run's end line is an event of the campaign too.
  const std::vector<StoredEvent> events = publishEvents(local, campaign.id);
  ASSERT_EQ(events.size(), 1u);
  EXPECT_EQ(events[0].event.message.rfind("published to lab store '" + uri() + "': trials 8 new", 0), 0u);

  for (const char* format : {"csv", "md"}) {
    const Outcome mine = nfbench(dir_, {"report", "--db", db, "--since", "2000-01-01", "--format", format});
    const Outcome lab = nfbench(dir_, {"report", "--db", uri(), "--bench", "bench-7", "--format", format});
    ASSERT_EQ(mine.code, 0) << mine.err;
    ASSERT_EQ(lab.code, 0) << lab.err;
    EXPECT_EQ(lab.out, mine.out) << format;
  }
  // Nothing left to publish but the events written after the last round (the end line).
  const Outcome again = nfbench(dir_, {"publish", "--db", db, "--to", uri(), "--quiet"});
  ASSERT_EQ(again.code, 0) << again.err;
  EXPECT_NE(again.out.find("campaigns 0 new, 1 already there; trials 0 new, 8 already there; events 1 new;"),
            std::string::npos)
      << again.out;
}

TEST_F(LabPublishTo, WithTheServerDownTheCampaignCompletesAndNfbenchPublishCompletesItLater) {
  const std::string db = dir_.file("bench.db");
  const std::string to = uri();
  const std::string plan_path = plan(to, "bench-8");  // the bench id from the plan this time
  server_->stopImmediate();
  const Outcome run = nfbench(dir_, {"run", "--campaign", plan_path, "--db", db, "--sim", "--quiet"});
  server_->start();
  // The bench does not stop for the lab: every trial ran and is in the bench's file.
  ASSERT_EQ(run.code, 0) << run.err;
  OpenMode ro;
  ro.create_if_missing = false;
  ro.read_only = true;
  {
    const Store local = Store::open(db, ro);
    const CampaignRecord campaign = local.campaigns().at(0);
    EXPECT_EQ(campaign.status, CampaignStatus::kCompleted);
    EXPECT_EQ(campaign.provenance.bench_id, "bench-8");
    EXPECT_EQ(local.finishedTrials(campaign.id).size(), 8u);
    // Nine rounds failed for the same cause (the start and eight trials; the last round too):
    // one failure line, then the run's end line.
    const std::vector<StoredEvent> events = publishEvents(local, campaign.id);
    ASSERT_EQ(events.size(), 2u);
    EXPECT_EQ(events[0].event.message.rfind("publish failed: lab store '" + to + "': cannot connect: ", 0), 0u)
        << events[0].event.message;
    EXPECT_NE(events[0].event.message.find("Connection refused"), std::string::npos) << events[0].event.message;
    EXPECT_EQ(events[1].event.message.rfind("not all published: lab store '" + to + "': cannot connect: ", 0), 0u)
        << events[1].event.message;
    EXPECT_NE(events[1].event.message.find("; 0 trial(s) reached it. The bench's file has everything: nfbench "
                                           "publish --db " +
                                           db + " --to '" + to + "'"),
              std::string::npos)
        << events[1].event.message;
  }
  // On stderr once each as well, never per trial.
  EXPECT_EQ(occurrences(run.err, "publish failed: "), 1u) << run.err;
  EXPECT_EQ(occurrences(run.err, "nfbench run: not all published: "), 1u) << run.err;
  EXPECT_EQ(run.out.find("published to lab store"), std::string::npos) << run.out;

  const Outcome publish = nfbench(dir_, {"publish", "--db", db, "--to", to, "--quiet"});
  ASSERT_EQ(publish.code, 0) << publish.err;
  EXPECT_NE(publish.out.find("campaigns 1 new, 0 already there; trials 8 new, 0 already there;"), std::string::npos)
      << publish.out;
  EXPECT_EQ(count("SELECT count(DISTINCT uuid) FROM trials"), 8);
  EXPECT_EQ(count("SELECT count(*) FROM trials"), 8);
  const Outcome mine = nfbench(dir_, {"report", "--db", db, "--since", "2000-01-01"});
  const Outcome lab = nfbench(dir_, {"report", "--db", to, "--bench", "bench-8"});
  ASSERT_EQ(lab.code, 0) << lab.err;
  EXPECT_EQ(lab.out, mine.out);
}

// The desktop app's Cancel: publish() asked to stop between two trials leaves those before it whole
// (row, series) and nothing of the rest, and the next publish completes the store.
TEST_F(LabPublishTo, ACancelledPublishStopsBetweenTwoTrialsAndTheNextOneCompletesIt) {
  const std::string db = dir_.file("bench.db");
  const Outcome run = nfbench(dir_, {"run", "--campaign", std::string(NF_SOURCE_DIR) + "/examples/demo-campaign.json",
                                     "--db", db, "--sim", "--quiet", "--bench-id", "bench-9"});
  ASSERT_EQ(run.code, 0) << run.err;
  OpenMode ro;
  ro.create_if_missing = false;
  ro.read_only = true;
  const Store local = Store::open(db, ro);
  pg::PublishOptions options;
  int asked = 0;
  // Asked before the campaign and before each trial: the fifth question comes before trial 4.
  options.cancelled = [&asked] { return ++asked > 4; };
  std::vector<std::size_t> steps;
  options.step = [&steps](int campaign, int campaigns, std::size_t trial, std::size_t trials) {
    EXPECT_EQ(campaign, 0);
    EXPECT_EQ(campaigns, 1);
    EXPECT_EQ(trials, 8u);
    steps.push_back(trial);
  };
  const pg::PublishSummary first = pg::publish(local, uri(), options);
  EXPECT_TRUE(first.cancelled);
  EXPECT_EQ(first.trials_new, 3);
  EXPECT_EQ(first.events_new, 0);  // a campaign's events go after its trials
  EXPECT_EQ(steps, (std::vector<std::size_t>{1, 2, 3}));
  EXPECT_EQ(count("SELECT count(*) FROM trials"), 3);
  const std::vector<FinishedTrial> finished = local.finishedTrials(local.campaigns().at(0).id);
  std::size_t series = 0;
  for (std::size_t i = 0; i < 3; ++i) series += local.trialSeries(finished.at(i).row.id).size();
  EXPECT_EQ(count("SELECT count(*) FROM trial_series"), static_cast<long long>(series));

  const pg::PublishSummary second = pg::publish(local, uri());
  EXPECT_FALSE(second.cancelled);
  EXPECT_EQ(second.trials_new, 5);
  EXPECT_EQ(second.trials_present, 3);
  EXPECT_EQ(count("SELECT count(DISTINCT uuid) FROM trials"), 8);
  EXPECT_EQ(count("SELECT count(*) FROM trials"), 8);
}

// The publisher itself: rounds that fail for one cause give one notice, the first good round after
// them says the store is reachable again, and finish() reports every round.
TEST_F(LabPublishTo, TheBackgroundPublisherReportsACauseOnceAndTheRecovery) {
  const std::string db = dir_.file("bench.db");
  const Outcome run = nfbench(dir_, {"run", "--campaign", std::string(NF_SOURCE_DIR) + "/examples/demo-campaign.json",
                                     "--db", db, "--sim", "--quiet"});
  ASSERT_EQ(run.code, 0) << run.err;
  OpenMode ro;
  ro.create_if_missing = false;
  ro.read_only = true;
  const std::string uuid = Store::open(db, ro).campaigns().at(0).uuid;
  // Waits (60 s at most) for `n` rounds to have ended.
  auto rounds_reach = [](pg::BackgroundPublisher& p, int n) {
    for (int i = 0; i < 6000 && p.roundsDone() < n; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
    return p.roundsDone() >= n;
  };
  server_->stopImmediate();
  pg::BackgroundPublisher publisher(db, uuid, uri(), 5.0);
  publisher.trialStored();
  ASSERT_TRUE(rounds_reach(publisher, 1));
  publisher.trialStored();
  ASSERT_TRUE(rounds_reach(publisher, 2));
  const std::vector<std::string> down = publisher.takeNotices();
  ASSERT_EQ(down.size(), 1u);
  EXPECT_EQ(down[0].rfind("publish failed: lab store '" + uri() + "': cannot connect: ", 0), 0u) << down[0];
  EXPECT_TRUE(publisher.takeNotices().empty());  // handed out once

  server_->start();
  publisher.trialStored();
  ASSERT_TRUE(rounds_reach(publisher, 3));
  EXPECT_EQ(publisher.takeNotices(),
            std::vector<std::string>{"publish: lab store '" + uri() + "' reachable again; 8 trial(s) published"});
  const pg::BackgroundPublisher::Result r = publisher.finish(30.0);
  EXPECT_TRUE(r.last_ok) << r.last_error;
  EXPECT_FALSE(r.timed_out);
  EXPECT_EQ(r.rounds, 4);
  EXPECT_EQ(r.failed_rounds, 2);
  EXPECT_EQ(r.published.trials_new, 8);
  EXPECT_EQ(r.trials_in_store, 8);
  EXPECT_EQ(r.published.campaigns_new, 1);
  EXPECT_EQ(count("SELECT count(*) FROM trials"), 8);
}

// A lab server that accepts the connection and then never answers (a hung host, a half-open VPN):
// with a network timeout the publish fails with libpq's own "timeout expired" instead of waiting
// for the kernel's TCP timeouts; without one this test would hang until ctest kills it.
TEST_F(LabPublishTo, AServerThatNeverAnswersFailsThePublishAfterTheNetworkTimeout) {
  const int sock = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t len = sizeof a;
  ASSERT_EQ(::bind(sock, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
  ASSERT_EQ(::getsockname(sock, reinterpret_cast<sockaddr*>(&a), &len), 0);
  ASSERT_EQ(::listen(sock, 8), 0);  // the kernel completes the handshake; nothing ever replies
  const std::string mute = "postgresql://nfadmin@127.0.0.1:" + std::to_string(ntohs(a.sin_port)) + "/lab";
  const std::string db = dir_.file("bench.db");
  const Outcome run = nfbench(dir_, {"run", "--campaign", std::string(NF_SOURCE_DIR) + "/examples/demo-campaign.json",
                                     "--db", db, "--sim", "--quiet"});
  ASSERT_EQ(run.code, 0) << run.err;
  OpenMode ro;
  ro.create_if_missing = false;
  ro.read_only = true;
  const Store local = Store::open(db, ro);
  pg::PublishOptions options;
  options.network_timeout_s = 1.0;
  std::string error;
  try {
    pg::publish(local, mute, options);
  } catch (const pg::LabError& e) {
    error = e.what();
  }
  ::close(sock);
  EXPECT_EQ(error.rfind("lab store '" + mute + "': cannot connect: ", 0), 0u) << error;
  EXPECT_NE(error.find("timeout expired"), std::string::npos) << error;
}

}  // namespace
}  // namespace nf::db
