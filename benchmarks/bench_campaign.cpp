// The paper campaign (examples/paper-campaign.json: 6 azimuths x 5 repeats x 4 algorithms, 600 s
// of fine alignment at 100 Hz) through the whole stack at speed max: simulated turntable over
// Modbus TCP, simulated IMU over CAN frames on a socketpair, raw recordings into a new SQLite
// file. Prints a table: wall and CPU time, simulated seconds per wall second, database size per
// trial, and the voluntary context switches (a thread blocked and gave up its CPU) per simulated
// second: unlike the wall time, that count hardly depends on what else the machine runs, and it
// shows what the world's lockstep costs (docs/bench.md "Speed").
// A plan with units (examples/units-campaign.json: the same campaign with four units on the table)
// runs every unit on the same motion; the table then counts the units' samples, and the load
// average before and after says what else the machine ran (docs/bench.md "Several units").
// Usage: bench_campaign [PLAN] [--trials N] (N: stop after N trials, for a quick look).
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>

#include "nf/bench/campaign_plan.h"
#include "nf/bench/campaign_runner.h"
#include "nf/bench/campaign_session.h"
#include "nf/bench/plan_file.h"
#include "nf/database/store.h"

namespace {
double cpuSeconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}
// The calling thread's time on a CPU and waiting in the run queue for one (/proc schedstat, ns),
// so the wall time splits into running, waiting for a CPU (other load) and blocked (the campaign's
// own waits). Running + blocked is what an idle machine would take, whatever else runs now.
bool threadSchedstat(double& running_s, double& runqueue_s) {
  const std::string path = "/proc/self/task/" + std::to_string(static_cast<long>(::gettid())) + "/schedstat";
  std::FILE* f = std::fopen(path.c_str(), "r");
  if (!f) return false;
  unsigned long long run_ns = 0, wait_ns = 0;
  const bool ok = std::fscanf(f, "%llu %llu", &run_ns, &wait_ns) == 2;
  std::fclose(f);
  running_s = 1e-9 * static_cast<double>(run_ns);
  runqueue_s = 1e-9 * static_cast<double>(wait_ns);
  return ok;
}
// The 1-minute load average: what else the machine runs (a shared machine's other builds).
double loadAverage() {
  double load = -1.0;
  if (std::FILE* f = std::fopen("/proc/loadavg", "r")) {
    if (std::fscanf(f, "%lf", &load) != 1) load = -1.0;
    std::fclose(f);
  }
  return load;
}
// Of all the process's threads (RUSAGE_SELF), voluntary: blocking waits, not preemption.
long voluntarySwitches() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_nvcsw;
}
}  // namespace

int main(int argc, char** argv) {
  std::string plan_path = NF_EXAMPLES_DIR "/paper-campaign.json";
  int max_trials = -1;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--trials" && i + 1 < argc) {
      max_trials = std::atoi(argv[++i]);
    } else {
      plan_path = a;
    }
  }
  try {
    // The campaign session, as nfbench run: the plan read once, each unit's parameters, its buses.
    auto session = std::make_unique<nf::bench::CampaignSession>(nf::bench::readPlanFile(plan_path));
    session->setForceSimulated(true);
    const std::string db_path = (std::filesystem::temp_directory_path() / "nfbench-bench-campaign.db").string();
    for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(db_path + suffix);
    session->open(db_path);
    int started = 0;
    nf::bench::RunOptions options;
    options.progress = [&](const nf::bench::RunProgress& p) {
      if (max_trials > 0 && p.finished >= max_trials) session->abort();
      started = p.position;
    };
    const double load0 = loadAverage();
    const auto t0 = std::chrono::steady_clock::now();
    const double cpu0 = cpuSeconds();
    const long switches0 = voluntarySwitches();
    double run0 = 0.0, queue0 = 0.0;
    const bool have_sched = threadSchedstat(run0, queue0);
    const nf::bench::RunSummary s = session->run(options);
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const double cpu = cpuSeconds() - cpu0;
    const auto switches = static_cast<double>(voluntarySwitches() - switches0);
    double run1 = 0.0, queue1 = 0.0;
    const bool sched_ok = have_sched && threadSchedstat(run1, queue1);
    const double load1 = loadAverage();
    double simulated = 0.0;
    std::size_t samples = 0;
    int units = 1;
    {
      nf::db::OpenMode read;
      read.read_only = true;
      const nf::db::Store store = nf::db::Store::open(db_path, read);
      // Simulated time is the table's: one unit's trials (unit 0), however many units measured it.
      for (const nf::db::FinishedTrial& t : store.finishedTrials(s.campaign_id)) {
        if (t.row.unit == 0) simulated += t.result.duration_s;
        units = std::max(units, t.row.unit + 1);
        samples += store.recordingInfo(t.row.id).samples;
      }
    }
    session.reset();  // close the file before measuring it
    const double bytes = static_cast<double>(std::filesystem::file_size(db_path));
    const int n = s.finished_total;
    std::printf("| measure | value |\n|---|---|\n");
    std::printf("| plan | %s |\n", plan_path.c_str());
    std::printf("| units on the table | %d |\n", units);
    std::printf("| trials finished (every unit's) | %d of %d |\n", n, s.planned);
    std::printf("| load average (1 min) before, after | %.2f, %.2f |\n", load0, load1);
    std::printf("| simulated table time | %.0f s (%.2f M samples of all units) |\n", simulated,
                static_cast<double>(samples) * 1e-6);
    std::printf("| wall time | %.1f s |\n", wall);
    std::printf("| CPU time (all threads) | %.1f s |\n", cpu);
    std::printf("| simulated s per wall s | %.0f |\n", simulated / wall);
    std::printf("| samples per wall s | %.0f |\n", static_cast<double>(samples) / wall);
    std::printf("| voluntary context switches | %.0f (%.1f per simulated s) |\n", switches,
                simulated > 0.0 ? switches / simulated : 0.0);
    if (sched_ok) {
      const double running = run1 - run0, queued = queue1 - queue0;
      const double blocked = std::max(0.0, wall - running - queued);
      std::printf(
          "| campaign thread (filters, decoding, store) | running %.1f s, waiting for a CPU %.1f s, blocked %.1f s |\n",
          running, queued, blocked);
      std::printf("| idle-machine estimate (running + blocked) | %.1f s |\n", running + blocked);
    }
    std::printf("| database size | %.1f MB, %.2f MB per trial |\n", bytes * 1e-6, n > 0 ? bytes * 1e-6 / n : 0.0);
    std::filesystem::remove(db_path);
    (void)started;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_campaign: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
