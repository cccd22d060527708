// The lab store against a real PostgreSQL server (docs/lab-store.md): schema and migration,
// idempotent and resumable publishing (a killed publisher, a killed server), the lab report equal
// to the bench's own, refusals that leave the bench's file untouched, and the roles.
#include <gtest/gtest.h>
#include <pwd.h>
#include <signal.h>  // NOLINT(modernize-deprecated-headers): kill() is POSIX, declared by <signal.h> only
#include <sys/mount.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <memory>
#include <pqxx/pqxx>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "../store_test_util.h"
#include "lab_test_util.h"
#include "nf/bench/campaign_report.h"
#include "nf/bench/lab_report.h"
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

// A bench's file: `campaigns` campaigns of the demo plan, `trials` finished trials each (the four
// algorithms at two azimuths), heading errors drawn from a seeded generator at full double
// precision, a reprocessed trial, events, an Allan curve and a noise fit per campaign.
struct BenchFile {
  std::string path;
  int trials = 0;         ///< finished rows, derived ones included
  int series_points = 0;  ///< trial_series rows
  int chunks = 0;         ///< raw recording chunks
  int events = 0;
};

BenchFile makeBenchFile(const std::string& path, const std::string& bench, const std::string& serial, int campaigns,
                        int trials, std::size_t raw_samples, unsigned seed, const std::string& first_day = "2026-03") {
  const std::string plan = readText(std::string(NF_SOURCE_DIR) + "/examples/demo-campaign.json");
  const char* algorithms[] = {"fixed", "two-position", "continuous", "continuous-ext"};
  const double sigma[] = {1.0, 0.3, 0.09, 0.09};
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  BenchFile f;
  f.path = path;
  Store s = Store::open(path);
  for (int c = 0; c < campaigns; ++c) {
    NewCampaign nc = testing::sampleCampaign("campaign " + std::to_string(c));
    nc.plan_json = plan;
    nc.provenance.bench_id = bench;
    nc.provenance.uut_serial = serial;
    nc.provenance.uut_model = "IMU-9";
    char day[40];
    std::snprintf(day, sizeof day, "%s-%02dT10:00:00.000Z", first_day.c_str(), 10 + c);
    nc.provenance.started_utc = day;
    const RowId id = s.createCampaign(nc);
    std::vector<PlannedTrial> planned;
    for (int i = 0; i < trials; ++i) planned.push_back({i, 90.0 * ((i / 4) % 2), algorithms[i % 4], i / 8});
    const std::vector<RowId> ids = s.insertPlannedTrials(id, planned);
    for (int i = 0; i < trials; ++i) {
      TrialResultRecord r = testing::sampleRecord(ids[static_cast<std::size_t>(i)], i, raw_samples, 20);
      if (raw_samples == 0) r.bus_log.reset();
      r.result.heading_error_deg = sigma[i % 4] * normal(rng);
      r.result.final_heading_deg = planned[static_cast<std::size_t>(i)].azimuth_deg + r.result.heading_error_deg;
      r.result.reference_heading_deg = planned[static_cast<std::size_t>(i)].azimuth_deg;
      r.result.heading_sigma_deg = sigma[i % 4] * (0.5 + 0.25 * normal(rng) * normal(rng));
      r.result.predicted_sigma_deg = sigma[i % 4] * (1.0 + 0.01 * normal(rng));
      s.markRunning(r.trial_id, 1);
      s.finishTrial(r);
      f.series_points += 20;
      f.chunks += static_cast<int>((raw_samples + 599) / 600);
      ++f.events;
    }
    DerivedResult d;
    d.algorithm = "continuous-ext";
    d.tuning_json = R"({"q_scale":2})";
    d.result = s.trialResult(ids[2]).value();
    d.result.heading_error_deg *= 0.5;
    d.series = {{1.0, 3.0, 0.5}, {2.0, 3.1, 0.25}};
    s.insertDerivedResult(ids[2], d);
    f.series_points += 2;
    s.addEvent(id, std::nullopt, {"", "info", "campaign " + std::to_string(c) + " done"});
    ++f.events;
    s.storeAllanCurve(
        {"east-gyro before compensation", id, ids[0], "deg/h", {{1.0, 0.5, 0.4, 0.6, 100}, {2.0, 0.3, 0.2, 0.4, 50}}});
    s.storeNoiseFit({"east-gyro", id, std::nullopt, {{"arw", 0.005, 0.004, 0.006, "deg/sqrt(h)"}}});
    s.setCampaignStatus(id, CampaignStatus::kCompleted);
    f.trials += trials + 1;
  }
  return f;
}

class LabStore : public PgSuite<LabStore> {
 protected:
  LabStore() : PgSuite("t") {}
  std::string uri(const std::string& user = "nfadmin") const { return server_->uri(db_, user); }
  long long count(const std::string& table, const std::string& where = "") const {
    pqxx::connection c(uri());
    pqxx::work w(c);
    return w.exec1("SELECT count(*) FROM " + table + (where.empty() ? "" : " WHERE " + where))[0].as<long long>();
  }

  ScratchDir dir_;
};

TEST_F(LabStore, SchemaIsCreatedOnceAndVersioned) {
  EXPECT_EQ(pg::migrate(uri()), 0);
  EXPECT_EQ(pg::migrate(uri()), pg::kLabSchemaVersion);
  pqxx::connection c(uri());
  pqxx::work w(c);
  const pqxx::result v = w.exec("SELECT version FROM schema_version ORDER BY version");
  ASSERT_EQ(v.size(), static_cast<std::size_t>(pg::kLabSchemaVersion));
  EXPECT_EQ(v[0][0].as<int>(), 1);
  // The eleven data tables of version 1, campaign_units of version 2, and schema_version.
  EXPECT_EQ(w.exec1("SELECT count(*) FROM pg_tables WHERE schemaname = 'public'")[0].as<int>(), 13);
  EXPECT_EQ(w.exec1("SELECT count(*) FROM pg_roles WHERE rolname IN ('nfbench_bench', 'nfbench_report')")[0].as<int>(),
            2);
  EXPECT_TRUE(w.exec1("SELECT relrowsecurity FROM pg_class WHERE relname = 'trials'")[0].as<bool>());
}

TEST_F(LabStore, ANewerSchemaIsRefused) {
  pg::migrate(uri());
  {
    pqxx::connection c(uri());
    pqxx::work w(c);
    w.exec("INSERT INTO schema_version (version) VALUES (99)");
    w.commit();
  }
  try {
    pg::migrate(uri());
    FAIL() << "migrated a newer schema";
  } catch (const pg::LabError& e) {
    EXPECT_EQ(std::string(e.what()), "lab store '" + uri() + "' has schema version 99, newer than this nfbench's " +
                                         std::to_string(pg::kLabSchemaVersion) + ": use a newer nfbench");
  }
}

TEST_F(LabStore, PublishingTwiceGivesEveryRowOnce) {
  const BenchFile f = makeBenchFile(dir_.file("a.db"), "bench-a", "SN1", 2, 12, 1300, 1);
  Store local = Store::open(f.path, {false, true, 5000});
  pg::PublishOptions raw;
  raw.raw = true;
  const pg::PublishSummary first = pg::publish(local, uri(), raw);
  EXPECT_EQ(first.campaigns_new, 2);
  EXPECT_EQ(first.trials_new, f.trials);
  EXPECT_EQ(first.trials_present, 0);
  EXPECT_EQ(first.events_new, f.events);
  EXPECT_EQ(first.raw_chunks_new, f.chunks);
  EXPECT_EQ(first.allan_curves_new, 2);
  EXPECT_EQ(first.noise_fits_new, 2);
  const pg::PublishSummary second = pg::publish(local, uri(), raw);
  EXPECT_EQ(second.campaigns_new, 0);
  EXPECT_EQ(second.campaigns_present, 2);
  EXPECT_EQ(second.trials_new, 0);
  EXPECT_EQ(second.trials_present, f.trials);
  EXPECT_EQ(second.events_new + second.raw_chunks_new + second.allan_curves_new + second.noise_fits_new, 0);

  EXPECT_EQ(count("campaigns"), 2);
  EXPECT_EQ(count("devices"), 4);
  EXPECT_EQ(count("trials"), f.trials);
  EXPECT_EQ(count("trials", "derived_from_trial_id IS NOT NULL"), 2);
  EXPECT_EQ(count("trial_series"), f.series_points);
  EXPECT_EQ(count("imu_recordings"), f.chunks);
  EXPECT_EQ(count("trial_bus_logs"), 24);
  EXPECT_EQ(count("events"), f.events);
  EXPECT_EQ(count("events", "trial_uuid IS NOT NULL"), 24);
  EXPECT_EQ(count("allan_points"), 4);
  EXPECT_EQ(count("noise_terms"), 2);
  EXPECT_EQ(count("campaigns", "status = 'completed' AND bench_id = 'bench-a'"), 2);

  // The lab's copy of every finished row is the bench's, bit for bit.
  const auto lab = pg::LabReader::open(uri());
  const std::vector<CampaignRecord> lab_campaigns = lab->campaigns();
  ASSERT_EQ(lab_campaigns.size(), 2u);
  for (const CampaignRecord& lc : lab_campaigns) {
    const CampaignRecord* mine = nullptr;
    const std::vector<CampaignRecord> all = local.campaigns();
    for (const CampaignRecord& c : all) {
      if (c.uuid == lc.uuid) mine = &c;
    }
    ASSERT_NE(mine, nullptr) << lc.uuid;
    EXPECT_EQ(lc.plan_json, mine->plan_json);
    EXPECT_EQ(lc.provenance.devices.size(), mine->provenance.devices.size());
    EXPECT_EQ(lc.provenance.devices.at(1).identity, mine->provenance.devices.at(1).identity);
    const std::vector<FinishedTrial> theirs = lab->finishedTrials(lc.id, true);
    const std::vector<FinishedTrial> ours = local.finishedTrials(mine->id, true);
    ASSERT_EQ(theirs.size(), ours.size());
    for (std::size_t i = 0; i < ours.size(); ++i) {
      EXPECT_EQ(theirs[i].row.uuid, ours[i].row.uuid);
      EXPECT_EQ(theirs[i].row.index, ours[i].row.index);
      EXPECT_EQ(theirs[i].row.derived_from_trial_id.has_value(), ours[i].row.derived_from_trial_id.has_value());
      EXPECT_EQ(theirs[i].result.heading_error_deg, ours[i].result.heading_error_deg);
      EXPECT_EQ(theirs[i].result.heading_sigma_deg, ours[i].result.heading_sigma_deg);
      EXPECT_EQ(theirs[i].result.predicted_sigma_deg, ours[i].result.predicted_sigma_deg);
      EXPECT_EQ(theirs[i].result.converge_time_s, ours[i].result.converge_time_s);
      EXPECT_EQ(theirs[i].result.integrity.bad_lines, ours[i].result.integrity.bad_lines);
      EXPECT_EQ(theirs[i].result.gates_json, ours[i].result.gates_json);
    }
  }
}

TEST_F(LabStore, AReprocessAfterPublishingIsANewRowAndTheOriginalStays) {
  const BenchFile f = makeBenchFile(dir_.file("a.db"), "bench-a", "SN1", 1, 8, 0, 11);
  RowId original = 0;
  std::string original_uuid;
  {
    Store s = Store::open(f.path);
    s.setCampaignStatus(1, CampaignStatus::kRunning);  // published while it runs
    original = s.finishedTrials(1).at(5).row.id;
    original_uuid = s.trial(original)->uuid;
  }
  pg::publish(Store::open(f.path, {false, true, 5000}), uri());
  EXPECT_EQ(count("campaigns", "status = 'running'"), 1);
  const long long before = count("trials");
  double original_error = 0;
  {
    Store s = Store::open(f.path);
    DerivedResult d;
    d.algorithm = "continuous";
    d.result = s.trialResult(original).value();
    original_error = d.result.heading_error_deg;
    d.result.heading_error_deg = 0.125;
    d.series = {{1.0, 2.0, 0.5}};
    s.insertDerivedResult(original, d);
    s.setCampaignStatus(1, CampaignStatus::kCompleted);
  }
  const pg::PublishSummary again = pg::publish(Store::open(f.path, {false, true, 5000}), uri());
  EXPECT_EQ(again.trials_new, 1);
  EXPECT_EQ(again.trials_present, before);
  EXPECT_EQ(count("trials"), before + 1);
  EXPECT_EQ(count("campaigns", "status = 'completed'"), 1);
  pqxx::connection c(uri());
  pqxx::work w(c);
  const pqxx::row derived = w.exec_params1(
      "SELECT d.heading_error_deg, o.uuid::text, o.heading_error_deg FROM trials d JOIN trials o "
      "ON o.id = d.derived_from_trial_id WHERE d.algorithm = 'continuous' AND d.heading_error_deg = $1",
      0.125);
  EXPECT_EQ(derived[1].as<std::string>(), original_uuid);
  EXPECT_EQ(derived[2].as<double>(), original_error) << "the original was overwritten";
}

TEST_F(LabStore, RawRecordingsFollowOnALaterPublishWithRaw) {
  const BenchFile f = makeBenchFile(dir_.file("a.db"), "bench-a", "SN1", 1, 8, 700, 2);
  Store local = Store::open(f.path, {false, true, 5000});
  pg::publish(local, uri());
  EXPECT_EQ(count("imu_recordings"), 0);
  pg::PublishOptions raw;
  raw.raw = true;
  const pg::PublishSummary s = pg::publish(local, uri(), raw);
  EXPECT_EQ(s.trials_new, 0);
  EXPECT_EQ(s.raw_chunks_new, f.chunks);
  EXPECT_EQ(count("imu_recordings"), f.chunks);
  pqxx::connection c(uri());
  pqxx::work w(c);
  // The copied chunk is the stored BLOB itself, CRC and all.
  const RowId first = local.finishedTrials(1)[0].row.id;
  const std::vector<RecordingChunk> mine = local.recordingChunks(first);
  const pqxx::row r = w.exec_params1(
      "SELECT r.crc32, r.data FROM imu_recordings r JOIN trials t ON t.id = r.trial_id "
      "WHERE t.uuid = $1 AND r.chunk_index = 0",
      local.trial(first)->uuid);
  EXPECT_EQ(r[0].as<std::int64_t>(), static_cast<std::int64_t>(mine[0].crc32));
  const pqxx::binarystring bytes(r[1]);
  EXPECT_EQ(std::vector<std::uint8_t>(bytes.begin(), bytes.end()), mine[0].data);
}

TEST_F(LabStore, LabReportEqualsTheBenchReport) {
  const BenchFile a = makeBenchFile(dir_.file("a.db"), "bench-a", "SN1", 2, 40, 0, 3);
  const BenchFile b = makeBenchFile(dir_.file("b.db"), "bench-b", "SN2", 1, 24, 0, 4, "2026-04");
  ASSERT_EQ(nfbench(dir_, {"publish", "--db", a.path, "--to", uri(), "--quiet"}).code, 0);
  ASSERT_EQ(nfbench(dir_, {"publish", "--db", b.path, "--to", uri(), "--quiet"}).code, 0);

  for (const char* format : {"csv", "md"}) {
    const Outcome local = nfbench(dir_, {"report", "--db", a.path, "--since", "2000-01-01", "--format", format});
    const Outcome lab = nfbench(dir_, {"report", "--db", uri(), "--bench", "bench-a", "--format", format});
    ASSERT_EQ(local.code, 0) << local.err;
    ASSERT_EQ(lab.code, 0) << lab.err;
    EXPECT_EQ(lab.out, local.out) << format;
    EXPECT_NE(local.out.find("bench-a"), std::string::npos);
  }
  // The whole lab is the two benches' reports together, in time order (a's campaigns are older).
  const Outcome all = nfbench(dir_, {"report", "--db", uri()});
  const Outcome la = nfbench(dir_, {"report", "--db", a.path, "--since", "2000-01-01"});
  const Outcome lb = nfbench(dir_, {"report", "--db", b.path, "--since", "2000-01-01"});
  ASSERT_EQ(all.code, 0) << all.err;
  EXPECT_EQ(all.out, la.out + lb.out.substr(lb.out.find('\n') + 1));
  // 3 campaigns x (4 algorithms x (2 azimuths + all)) rows and a header.
  EXPECT_EQ(lines(all.out), 1u + 3u * 12u);

  // One unit's history: its campaigns in time order, each algorithm's RMS with its interval, the
  // same numbers as the bench's own history.
  const Outcome hist_lab = nfbench(dir_, {"report", "--db", uri(), "--unit", "SN1", "--history"});
  const Outcome hist_local = nfbench(dir_, {"report", "--db", a.path, "--history"});
  ASSERT_EQ(hist_lab.code, 0) << hist_lab.err;
  EXPECT_EQ(hist_lab.out, hist_local.out);
  EXPECT_EQ(lines(hist_lab.out), 1u + 2u * 4u);
  // The RMS of continuous-ext in the first campaign, from the bench's own rows.
  Store s = Store::open(a.path, {false, true, 5000});
  double sum = 0;
  int n = 0;
  for (const FinishedTrial& t : s.finishedTrials(1)) {
    if (t.row.algorithm != "continuous-ext") continue;
    sum += t.result.heading_error_deg * t.result.heading_error_deg;
    ++n;
  }
  const bench::StoredReport mine = bench::loadStoredReport(s, 1);
  EXPECT_DOUBLE_EQ(bench::findRow(mine.report, est::Algorithm::kContinuousExt, std::nullopt)->rms_deg,
                   std::sqrt(sum / n));
  const std::string first_campaign = s.campaign(1)->uuid;
  EXPECT_NE(hist_lab.out.find("SN1,IMU-9,bench-a," + first_campaign + ",2026-03-10T10:00:00.000Z,continuous-ext," +
                              std::to_string(n) + ","),
            std::string::npos)
      << hist_lab.out;

  const Outcome since = nfbench(dir_, {"report", "--db", uri(), "--since", "2026-04-01"});
  EXPECT_EQ(since.out, lb.out);
  const Outcome none = nfbench(dir_, {"report", "--db", uri(), "--unit", "SN404"});
  EXPECT_EQ(none.code, 1);
  EXPECT_EQ(none.err, "nfbench report: error: " + uri() + ": no campaign matches the selection\n");
  const Outcome bad = nfbench(dir_, {"report", "--db", uri(), "--since", "March"});
  EXPECT_EQ(bad.code, 1);
  EXPECT_EQ(bad.err,
            "nfbench report: error: --since 'March' is not a date YYYY-MM-DD or a UTC time YYYY-MM-DDTHH:MM[:SS]\n");
}

TEST_F(LabStore, APublishKilledMidwayThenRunAgainGivesEveryRowOnce) {
  const BenchFile f = makeBenchFile(dir_.file("a.db"), "bench-a", "SN1", 1, 240, 3000, 5);
  int pipe_fd[2];
  ASSERT_EQ(::pipe(pipe_fd), 0);
  const std::string target = uri();
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::dup2(pipe_fd[1], STDERR_FILENO);
    ::close(pipe_fd[0]);
    ::execl(NF_NFBENCH, NF_NFBENCH, "publish", "--db", f.path.c_str(), "--to", target.c_str(), "--raw",
            static_cast<char*>(nullptr));
    ::_exit(127);
  }
  ::close(pipe_fd[1]);
  // Kill it (SIGKILL: no clean-up of any kind) once 30 trials are reported published.
  FILE* progress = ::fdopen(pipe_fd[0], "r");
  char line[512];
  int published = 0;
  while (published < 30 && std::fgets(line, sizeof line, progress))
    published += std::string(line).find(" published") != std::string::npos;
  ::kill(pid, SIGKILL);
  int status = 0;
  ::waitpid(pid, &status, 0);
  std::fclose(progress);
  ASSERT_EQ(published, 30);
  ASSERT_TRUE(WIFSIGNALED(status));
  const long long partial = count("trials");
  EXPECT_GE(partial, 30);
  EXPECT_LT(partial, f.trials) << "the publish finished before it was killed: nothing was tested";
  // Every trial there is complete: a trial's series and raw chunks commit with it (20 points and
  // 5 chunks for a plan trial, 2 points and no raw data for the reprocessed one).
  const long long derived = count("trials", "derived_from_trial_id IS NOT NULL");
  EXPECT_EQ(count("trial_series"), (partial - derived) * 20 + derived * 2);
  EXPECT_EQ(count("imu_recordings"), (partial - derived) * 5);

  const Outcome again = nfbench(dir_, {"publish", "--db", f.path, "--to", uri(), "--raw", "--quiet"});
  ASSERT_EQ(again.code, 0) << again.err;
  EXPECT_NE(again.out.find("trials " + std::to_string(f.trials - partial) + " new, " + std::to_string(partial) +
                           " already there"),
            std::string::npos)
      << again.out;
  EXPECT_EQ(count("campaigns"), 1);
  EXPECT_EQ(count("trials"), f.trials);
  EXPECT_EQ(count("trial_series"), f.series_points);
  EXPECT_EQ(count("imu_recordings"), f.chunks);
  EXPECT_EQ(count("events"), f.events);
  EXPECT_EQ(count("allan_points"), 2);
}

TEST_F(LabStore, AServerKilledMidPublishThenRestartedLosesAndDuplicatesNothing) {
  const BenchFile f = makeBenchFile(dir_.file("a.db"), "bench-a", "SN1", 1, 240, 3000, 6);
  const std::vector<char> before = testing::readBytes(f.path);
  int pipe_fd[2];
  ASSERT_EQ(::pipe(pipe_fd), 0);
  const std::string target = uri();
  const std::string out = dir_.file("killed.out");
  const pid_t pid = ::fork();
  if (pid == 0) {
    if (!std::freopen(out.c_str(), "w", stdout)) ::_exit(126);
    ::dup2(pipe_fd[1], STDERR_FILENO);
    ::close(pipe_fd[0]);
    ::execl(NF_NFBENCH, NF_NFBENCH, "publish", "--db", f.path.c_str(), "--to", target.c_str(), "--raw",
            static_cast<char*>(nullptr));
    ::_exit(127);
  }
  ::close(pipe_fd[1]);
  FILE* err = ::fdopen(pipe_fd[0], "r");
  char line[512];
  int published = 0;
  while (published < 20 && std::fgets(line, sizeof line, err))
    published += std::string(line).find(" published") != std::string::npos;
  server_->stopImmediate();
  std::string rest;
  while (std::fgets(line, sizeof line, err)) rest += line;
  int status = 0;
  ::waitpid(pid, &status, 0);
  std::fclose(err);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 1);
  // The progress lines, then one error line naming the store.
  ASSERT_NE(rest.rfind("nfbench publish: error: "), std::string::npos) << rest;
  const std::string last = rest.substr(rest.rfind("nfbench publish: error: "));
  EXPECT_EQ(lines(last), 1u) << rest;
  EXPECT_EQ(last.rfind("nfbench publish: error: lab store '" + target + "': ", 0), 0u) << last;
  server_->start();

  const Outcome again = nfbench(dir_, {"publish", "--db", f.path, "--to", uri(), "--raw", "--quiet"});
  ASSERT_EQ(again.code, 0) << again.err;
  EXPECT_EQ(count("trials"), f.trials);
  EXPECT_EQ(count("trial_series"), f.series_points);
  EXPECT_EQ(count("imu_recordings"), f.chunks);
  EXPECT_EQ(count("events"), f.events);
  EXPECT_EQ(testing::readBytes(f.path), before) << "publishing wrote to the bench's file";
}

TEST_F(LabStore, ARefusedConnectionIsOneLineAndLeavesTheFileUntouched) {
  const BenchFile f = makeBenchFile(dir_.file("a.db"), "bench-a", "SN1", 1, 4, 0, 7);
  const testing::FileSnapshot before = testing::snapshot(f.path);
  // A port nothing listens on: the server's port + 1 is not ours, so take a closed one.
  const int sock = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t len = sizeof a;
  ASSERT_EQ(::bind(sock, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
  ASSERT_EQ(::getsockname(sock, reinterpret_cast<sockaddr*>(&a), &len), 0);
  const std::string dead = "postgresql://nfadmin@127.0.0.1:" + std::to_string(ntohs(a.sin_port)) + "/lab";
  ::close(sock);
  const Outcome r = nfbench(dir_, {"publish", "--db", f.path, "--to", dead});
  EXPECT_EQ(r.code, 1);
  EXPECT_EQ(lines(r.err), 1u) << r.err;
  EXPECT_EQ(r.err.rfind("nfbench publish: error: lab store '" + dead + "': cannot connect: ", 0), 0u) << r.err;
  EXPECT_NE(r.err.find("Connection refused"), std::string::npos) << r.err;
  EXPECT_TRUE(testing::snapshot(f.path) == before);

  const Outcome pw = nfbench(dir_, {"publish", "--db", f.path, "--to", "postgresql://nfadmin:hunter2@127.0.0.1/lab"});
  EXPECT_EQ(pw.code, 1);
  EXPECT_EQ(pw.err,
            "nfbench publish: error: --to: the connection string holds a password; give it in PGPASSFILE "
            "(~/.pgpass), a service file (PGSERVICEFILE) or PGPASSWORD instead, so it is never stored or shown\n");
  const Outcome rep =
      nfbench(dir_, {"report", "--db", "postgresql://nfadmin@127.0.0.1:" + std::to_string(ntohs(a.sin_port)) + "/lab"});
  EXPECT_EQ(rep.code, 1);
  EXPECT_EQ(lines(rep.err), 1u) << rep.err;
  EXPECT_TRUE(testing::snapshot(f.path) == before);
}

// A full disk on the lab server: the raw recordings' tables in a tablespace on a 1 MiB tmpfs, so
// the server's own writes fail with ENOSPC as on a full data directory. Needs root (mount); the
// server user owns the mount.
class TinyDisk {
 public:
  explicit TinyDisk(std::string* why) {
    if (::geteuid() != 0) {
      *why = "mounting a 1 MiB tmpfs for the lab server's full disk needs root";
      return;
    }
    std::string tmpl = "/tmp/nftiny-XXXXXX";
    if (::mkdtemp(tmpl.data()) == nullptr) {
      *why = "mkdtemp failed";
      return;
    }
    dir_ = tmpl;
    const passwd* nobody = ::getpwnam("nobody");
    const std::string opts = "size=1m,mode=0700,uid=" + std::to_string(nobody ? nobody->pw_uid : 65534);
    if (::mount("tmpfs", dir_.c_str(), "tmpfs", 0, opts.c_str()) != 0) {
      *why = "mount -t tmpfs failed (" + std::string(std::strerror(errno)) + "): no way to fill a disk here";
      return;
    }
    mounted_ = true;
  }
  ~TinyDisk() {
    // The server may still hold files there: detach now, freed when it closes them.
    if (mounted_) ::umount2(dir_.c_str(), MNT_DETACH);
    if (!dir_.empty()) ::rmdir(dir_.c_str());
  }
  TinyDisk(const TinyDisk&) = delete;
  TinyDisk& operator=(const TinyDisk&) = delete;
  bool mounted() const { return mounted_; }
  const std::string& dir() const { return dir_; }

 private:
  std::string dir_;
  bool mounted_ = false;
};

TEST_F(LabStore, AFullDiskIsOneLineLeavesTheFileUntouchedAndTheNextPublishCompletes) {
  std::string why;
  TinyDisk disk(&why);
  if (!disk.mounted()) GTEST_SKIP() << why;
  // 8 trials of 20000 raw samples: several MiB of chunks, far more than the disk holds.
  const BenchFile f = makeBenchFile(dir_.file("a.db"), "bench-a", "SN1", 1, 8, 20000, 21);
  const testing::FileSnapshot before = testing::snapshot(f.path);
  ASSERT_EQ(nfbench(dir_, {"publish", "--to", uri(), "--schema-only"}).code, 0);
  {
    pqxx::connection c(uri());
    pqxx::nontransaction w(c);
    w.exec("CREATE TABLESPACE tiny_" + db_ + " LOCATION '" + disk.dir() + "'");
    w.exec("ALTER TABLE imu_recordings SET TABLESPACE tiny_" + db_);
  }
  const Outcome full = nfbench(dir_, {"publish", "--db", f.path, "--to", uri(), "--raw", "--quiet"});
  EXPECT_EQ(full.code, 1);
  EXPECT_EQ(lines(full.err), 1u) << full.err;
  EXPECT_EQ(full.err.rfind("nfbench publish: error: lab store '" + uri() + "': publish trial ", 0), 0u) << full.err;
  EXPECT_NE(full.err.find("No space left on device"), std::string::npos) << full.err;
  EXPECT_TRUE(testing::snapshot(f.path) == before);
  // What committed is whole: every trial there has all its chunks, and some did not make it.
  const long long there = count("trials");
  EXPECT_LT(there, f.trials);
  EXPECT_EQ(count("imu_recordings"), there * ((20000 + 599) / 600)) << there << " trials there";

  // Space again (the table back on the server's own disk): the same command completes it.
  {
    pqxx::connection c(uri());
    pqxx::nontransaction w(c);
    w.exec("ALTER TABLE imu_recordings SET TABLESPACE pg_default");
  }
  const Outcome again = nfbench(dir_, {"publish", "--db", f.path, "--to", uri(), "--raw", "--quiet"});
  ASSERT_EQ(again.code, 0) << again.err;
  EXPECT_EQ(count("trials"), f.trials);
  EXPECT_EQ(count("imu_recordings"), f.chunks);
  EXPECT_TRUE(testing::snapshot(f.path) == before);
}

TEST_F(LabStore, ABenchRoleInsertsItsOwnRowsAndCannotTouchAnotherBenchs) {
  pg::migrate(uri());
  {
    pqxx::connection c(uri());
    pqxx::nontransaction w(c);
    for (const char* role : {"bench-a", "bench-b"}) {
      w.exec(std::string("DO $$ BEGIN IF NOT EXISTS (SELECT FROM pg_roles WHERE rolname = '") + role +
             "') THEN CREATE ROLE \"" + role + "\" LOGIN IN ROLE nfbench_bench; END IF; END $$");
    }
    w.exec(
        "DO $$ BEGIN IF NOT EXISTS (SELECT FROM pg_roles WHERE rolname = 'reporter') THEN "
        "CREATE ROLE reporter LOGIN IN ROLE nfbench_report; END IF; END $$");
  }
  const BenchFile a = makeBenchFile(dir_.file("a.db"), "bench-a", "SN1", 1, 8, 700, 8);
  const BenchFile b = makeBenchFile(dir_.file("b.db"), "bench-b", "SN2", 1, 8, 700, 9);
  ASSERT_EQ(nfbench(dir_, {"publish", "--db", a.path, "--to", uri("bench-a"), "--raw", "--quiet"}).code, 0);
  ASSERT_EQ(nfbench(dir_, {"publish", "--db", b.path, "--to", uri("bench-b"), "--raw", "--quiet"}).code, 0);
  // Publishing again as the bench updates nothing it may not (the status is unchanged).
  ASSERT_EQ(nfbench(dir_, {"publish", "--db", a.path, "--to", uri("bench-a"), "--quiet"}).code, 0);

  // bench-a may not publish bench-b's file.
  const BenchFile b2 = makeBenchFile(dir_.file("b2.db"), "bench-b", "SN2", 1, 4, 0, 10);
  const Outcome wrong = nfbench(dir_, {"publish", "--db", b2.path, "--to", uri("bench-a"), "--quiet"});
  EXPECT_EQ(wrong.code, 1);
  EXPECT_NE(wrong.err.find("row-level security"), std::string::npos) << wrong.err;

  pqxx::connection c(uri("bench-a"));
  auto refused = [&](const std::string& sql) {
    pqxx::work w(c);
    try {
      w.exec(sql);
      return std::string("allowed");
    } catch (const pqxx::sql_error& e) {
      return std::string(e.what());
    }
  };
  EXPECT_NE(refused("UPDATE trials SET notes = 'x' WHERE bench_id = 'bench-b'").find("permission denied"),
            std::string::npos);
  EXPECT_NE(refused("DELETE FROM trials WHERE bench_id = 'bench-b'").find("permission denied"), std::string::npos);
  EXPECT_NE(refused("DELETE FROM trial_series").find("permission denied"), std::string::npos);
  EXPECT_NE(refused("DELETE FROM campaigns WHERE bench_id = 'bench-a'").find("permission denied"), std::string::npos);
  EXPECT_NE(refused("UPDATE imu_recordings SET data = '' WHERE bench_id = 'bench-b'").find("permission denied"),
            std::string::npos);
  {
    // The status it may set is its own campaigns' only: another bench's rows are not even visible
    // to the UPDATE.
    pqxx::work w(c);
    EXPECT_EQ(w.exec("UPDATE campaigns SET status = 'aborted' WHERE bench_id = 'bench-b'").affected_rows(), 0u);
    w.commit();
  }
  EXPECT_EQ(count("campaigns", "bench_id = 'bench-b' AND status = 'completed'"), 1);
  EXPECT_EQ(count("trials", "bench_id = 'bench-b'"), b.trials);
  EXPECT_EQ(count("trial_series", "bench_id = 'bench-b'"), b.series_points);

  pqxx::connection r(uri("reporter"));
  {
    pqxx::work w(r);
    EXPECT_EQ(w.exec1("SELECT count(*) FROM trials")[0].as<int>(), a.trials + b.trials);
  }
  {
    pqxx::work w(r);
    EXPECT_THROW(w.exec("INSERT INTO events (campaign_id, source_id, bench_id, time_utc, kind, message) "
                        "SELECT id, 999, bench_id, '', 'info', 'x' FROM campaigns LIMIT 1"),
                 pqxx::sql_error);
  }
  const Outcome as_reporter = nfbench(dir_, {"report", "--db", uri("reporter"), "--bench", "bench-b"});
  EXPECT_EQ(as_reporter.code, 0) << as_reporter.err;
  EXPECT_EQ(as_reporter.out, nfbench(dir_, {"report", "--db", b.path, "--since", "2000-01-01"}).out);
}

}  // namespace
}  // namespace nf::db
