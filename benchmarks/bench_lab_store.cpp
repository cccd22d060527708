// Not Google Benchmark: publishing to the lab store and the lab report, against a real PostgreSQL
// server started as in the tests (tests/database/pg/pg_server.h), printed as a table.
//
//   bench_lab_store [--trials N] [--samples N] [--report-trials N]
//
// 1. Publish N trials (default 200; 600-point series, and `--samples` raw IMU samples each, default
//    60000 = 600 s at 100 Hz) to an empty store, without and with --raw: trials/s, and MB/s both of
//    what was sent (raw chunk bytes) and of the store's growth (pg_database_size).
// 2. The lab report (every campaign's RMS tables, bench::loadLabReport + formatLabCsv) over
//    `--report-trials` finished trials (default 10000, in 25 campaigns of 400), target <= 2 s.
//
// Figures (docs/lab-store.md "Tests and figures"; 2 cores, a build alongside, PostgreSQL 15 with
// fsync=off): 29 trials/s without raw, 7.7 trials/s and 8.4 MB/s with 600 s of raw samples per
// trial; the lab report over 10,000 trials in 1.4-1.8 s.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <fstream>
#include <pqxx/pqxx>
#include <sstream>
#include <string>

#include "../tests/database/pg/pg_server.h"
#include "../tests/database/store_test_util.h"
#include "nf/bench/lab_report.h"
#include "nf/database/pg/lab_store.h"
#include "nf/database/store.h"

namespace {

using Clock = std::chrono::steady_clock;
using nf::db::testing::PgServer;
using nf::db::testing::ScratchDir;

double seconds(Clock::time_point since) {
  return std::chrono::duration<double>(Clock::now() - since).count();
}

// A bench file: `campaigns` campaigns of `trials` finished trials of the demo plan.
void makeFile(const std::string& path, int campaigns, int trials, std::size_t samples, std::size_t series) {
  const std::string plan = [] {
    std::ifstream in(std::string(NF_EXAMPLES_DIR) + "/demo-campaign.json");
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  }();
  const char* algorithms[] = {"fixed", "two-position", "continuous", "continuous-ext"};
  nf::db::Store s = nf::db::Store::open(path);
  // The raw samples are simulated once and reused: the store's cost, not the simulator's, is measured.
  const std::vector<nf::est::ImuSample> raw = nf::db::testing::simulatedSamples(samples, 1);
  for (int c = 0; c < campaigns; ++c) {
    nf::db::NewCampaign nc = nf::db::testing::sampleCampaign();
    nc.plan_json = plan;
    nc.provenance.bench_id = "bench-1";
    const nf::db::RowId id = s.createCampaign(nc);
    std::vector<nf::db::PlannedTrial> planned;
    for (int i = 0; i < trials; ++i) planned.push_back({i, 90.0 * ((i / 4) % 2), algorithms[i % 4], i / 8});
    const std::vector<nf::db::RowId> ids = s.insertPlannedTrials(id, planned);
    for (int i = 0; i < trials; ++i) {
      nf::db::TrialResultRecord r = nf::db::testing::sampleRecord(ids[static_cast<std::size_t>(i)], i, 0, series);
      r.raw_samples = raw;
      r.recording_format.chunk_samples = 6000;
      r.result.heading_error_deg = 0.001 * ((i * 7919) % 1000 - 500);
      s.markRunning(r.trial_id, 1);
      s.finishTrial(r);
    }
  }
}

long long databaseSize(const std::string& uri) {
  pqxx::connection c(uri);
  pqxx::work w(c);
  return w.exec1("SELECT pg_database_size(current_database())")[0].as<long long>();
}

std::string freshDatabase(PgServer& server, const std::string& name) {
  pqxx::connection c(server.uri("lab"));
  pqxx::nontransaction w(c);
  w.exec("CREATE DATABASE " + name);
  return server.uri(name);
}

int run(int argc, char** argv) {
  int trials = 200;
  std::size_t samples = 60000;
  int report_trials = 10000;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--trials")) trials = std::atoi(argv[i + 1]);
    if (!std::strcmp(argv[i], "--samples")) samples = static_cast<std::size_t>(std::atol(argv[i + 1]));
    if (!std::strcmp(argv[i], "--report-trials")) report_trials = std::atoi(argv[i + 1]);
  }
  std::string why;
  const std::string bin = PgServer::binDir(&why);
  if (bin.empty()) {
    std::fprintf(stderr, "bench_lab_store: %s\n", why.c_str());
    return 77;
  }
  PgServer server(bin);
  ScratchDir dir;

  const std::string file = dir.file("bench.db");
  auto t0 = Clock::now();
  makeFile(file, 1, trials, samples, 600);
  std::printf("bench file: %d trials, %zu raw samples each, written in %.1f s\n", trials, samples, seconds(t0));
  const nf::db::Store local = nf::db::Store::open(file, {false, true, 5000});
  std::printf("%-28s %10s %10s %12s %14s\n", "publish", "time_s", "trials/s", "sent_MB/s", "store_MB/s");
  for (const bool raw : {false, true}) {
    const std::string uri = freshDatabase(server, raw ? "pub_raw" : "pub_plain");
    nf::db::pg::migrate(uri);
    const long long before = databaseSize(uri);
    nf::db::pg::PublishOptions options;
    options.raw = raw;
    t0 = Clock::now();
    const nf::db::pg::PublishSummary s = nf::db::pg::publish(local, uri, options);
    const double t = seconds(t0);
    const double grown = static_cast<double>(databaseSize(uri) - before);
    std::printf("%-28s %10.2f %10.1f %12.2f %14.2f\n", raw ? "with --raw" : "without raw", t, s.trials_new / t,
                static_cast<double>(s.bytes_sent) / 1e6 / t, grown / 1e6 / t);
    t0 = Clock::now();
    nf::db::pg::publish(local, uri, options);
    std::printf("%-28s %10.2f %10.1f\n", "  again (all there)", seconds(t0), trials / seconds(t0));
  }

  const int per_campaign = 400;
  const int campaigns = (report_trials + per_campaign - 1) / per_campaign;
  const std::string big = dir.file("big.db");
  t0 = Clock::now();
  makeFile(big, campaigns, per_campaign, 0, 60);
  const nf::db::Store big_local = nf::db::Store::open(big, {false, true, 5000});
  const std::string uri = freshDatabase(server, "report");
  nf::db::pg::publish(big_local, uri);
  std::printf("\nlab report: %d campaigns x %d trials published in %.1f s\n", campaigns, per_campaign, seconds(t0));
  const auto reader = nf::db::pg::LabReader::open(uri);
  for (int run = 0; run < 3; ++run) {
    t0 = Clock::now();
    const std::vector<nf::bench::CampaignReport> reports = nf::bench::loadLabReport(*reader, {});
    const std::string csv = nf::bench::formatLabCsv(reports);
    std::printf("lab report over %d trials: %.3f s (%zu bytes of CSV)\n", campaigns * per_campaign, seconds(t0),
                csv.size());
  }
  t0 = Clock::now();
  const std::string local_csv = nf::bench::formatLabCsv(nf::bench::loadLabReport(big_local, {}));
  std::printf("the same over the bench's SQLite file: %.3f s (%zu bytes of CSV)\n", seconds(t0), local_csv.size());
  return 0;
}

}  // namespace

// A server or store that fails ends the run with its one-line reason rather than std::terminate.
int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_lab_store: %s\n", e.what());
    return 1;
  }
}
