// nfbench run: run (or resume) a campaign on the simulated or real devices into the SQLite store,
// with one updating progress line on the terminal, then print the RMS table.
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <csignal>
#include <cstdlib>
#include <iostream>

#include <fmt/format.h>

#include "commands.h"
#include "nf/bench/build_info.h"
#include "nf/bench/campaign_report.h"
#include "nf/bench/campaign_session.h"
#include "nf/bench/output_text.h"
#include "nf/database/store.h"

namespace nf::app {
namespace {

// Exit codes of nfbench run (docs/bench.md "Exit codes"); 1 and 2 are every command's error and
// usage codes.
constexpr int kExitSomeFailed = 3;
constexpr int kExitAborted = 4;
constexpr int kExitPaused = 5;
// 6, kExitOwnedElsewhere: commands.h.

// The running session, for the signal handlers: set while they are installed. Its controls are
// lock-free atomic stores, which a handler may make.
std::atomic<bench::CampaignSession*> g_session{nullptr};
static_assert(std::atomic<bench::CampaignSession*>::is_always_lock_free);

// SIGUSR1 toggles pause: the campaign holds before its next trial (the table at rest, nothing
// running), and goes on at the next SIGUSR1. `kill -USR1 PID` from another terminal.
extern "C" void onPauseToggle(int) {
  bench::CampaignSession* session = g_session.load();
  if (session == nullptr) return;
  if (session->paused()) {
    session->resume();
  } else {
    session->pause();
  }
}

extern "C" void onInterrupt(int signal_number) {
  // First signal: stop the table and mark the trial aborted (the campaign can be resumed). A
  // second one falls back to the default action, for an operator who must kill it now.
  if (bench::CampaignSession* session = g_session.load()) session->abort(signal_number);
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
  std::signal(SIGHUP, SIG_DFL);
}

struct RunArgs {
  std::string campaign;
  std::string db;
  bool sim = false;
  std::string speed;
  bool resume = false;
  std::optional<long long> campaign_id;
  bool quiet = false;
  bool bus_log = false;
  bool no_raw = false;
  std::vector<std::string> sim_faults;
  std::optional<std::string> uut_model;
  std::optional<std::string> uut_serial;
  std::optional<std::string> operator_name;
  std::string bench_id;
};

// --speed: "max" (0, the simulated world's as fast as it goes) or N times wall time.
double parseSpeed(const std::string& text) {
  if (text == "max") return 0.0;
  // strtod, not stod: a malformed number is an ordinary outcome here, not an exception.
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || end != text.c_str() + text.size() || !(v > 0.0 && v <= 1e6)) {
    throw std::runtime_error("--speed '" + text + "' is not 'max' or a number in (0, 1e6]");
  }
  return v;
}

// The store's stop flag is the session's abort for the command's time, and nothing after it.
class StopFlagScope {
 public:
  explicit StopFlagScope(const std::atomic<bool>& flag) { db::setStopFlag(&flag); }
  StopFlagScope(const StopFlagScope&) = delete;
  StopFlagScope& operator=(const StopFlagScope&) = delete;
  ~StopFlagScope() { db::setStopFlag(nullptr); }
};

// The run's signal handlers, for the time the session runs: the default actions back, and the
// session forgotten, when the run ends however it ends (a refusal throws past them).
class RunSignals {
 public:
  explicit RunSignals(bench::CampaignSession& session) {
    g_session.store(&session);
    std::signal(SIGINT, onInterrupt);
    std::signal(SIGTERM, onInterrupt);
    std::signal(SIGHUP, onInterrupt);
    std::signal(SIGUSR1, onPauseToggle);
  }
  RunSignals(const RunSignals&) = delete;
  RunSignals& operator=(const RunSignals&) = delete;
  ~RunSignals() { restore(); }
  void restore() {
    if (!installed_) return;
    installed_ = false;
    std::signal(SIGINT, SIG_DFL);
    std::signal(SIGTERM, SIG_DFL);
    std::signal(SIGHUP, SIG_DFL);
    std::signal(SIGUSR1, SIG_DFL);
    g_session.store(nullptr);
  }

 private:
  bool installed_ = true;
};

std::string clock(double s) {
  if (s < 0) return "--:--:--";
  const long t = std::lround(s);
  return fmt::format("{:02}:{:02}:{:02}", t / 3600, (t / 60) % 60, t % 60);
}

void run(const RunArgs& args) {
  // The bench id names the bench's role in the lab store (docs/lab-store.md "Roles"): a PostgreSQL
  // role name, without quoting surprises.
  if (!args.bench_id.empty()) {
    if (!bench::isBenchId(args.bench_id)) {
      throw std::runtime_error("--bench-id '" + args.bench_id + "': use at most 63 letters, digits, '-', '_' or '.'");
    }
  }
  bench::CampaignSession session(bench::readPlanFile(args.campaign));
  if (args.uut_model || args.uut_serial || args.operator_name) {
    session.setUnitUnderTest(args.uut_model, args.uut_serial, args.operator_name);
  }
  if (!args.speed.empty()) session.setSimulationSpeed(parseSpeed(args.speed));
  session.setForceSimulated(args.sim);
  session.setRecordBusLog(args.bus_log);
  for (const std::string& text : args.sim_faults) session.addSimFault(text);
  // The store's progress handler stops a statement still running half a second after SIGINT or
  // SIGTERM: a query that hangs (a crafted view) cannot swallow the operator's first signal.
  const StopFlagScope stop_flag(session.abortFlag());
  session.open(args.db);

  bench::RunOptions options;
  options.resume = args.resume;
  if (args.campaign_id) options.campaign_id = *args.campaign_id;
  options.nfbench_version = std::string(bench::version());
  options.bench_id = args.bench_id;
  options.record_raw = !args.no_raw;
  const bool tty = isatty(STDERR_FILENO) != 0;
  int last_position = -1;
  // Several units: how many are in the trial, and which failed in it.
  const auto units_line = [](const bench::RunProgress& p) {
    if (p.units.empty()) return std::string();
    int running = 0;
    std::string failed;
    for (const bench::UnitProgress& u : p.units) {
      if (u.state == bench::UnitProgress::State::kRunning) ++running;
      if (u.state == bench::UnitProgress::State::kFailed) failed += " " + std::to_string(u.unit + 1);
    }
    return fmt::format("  units {} running{}", running, failed.empty() ? "" : ", failed:" + failed);
  };
  options.progress = [&](const bench::RunProgress& p) {
    // Once a write to stderr failed (EPIPE from a closed pipe, EIO from a hung-up terminal), the
    // progress stops; the run goes on.
    if (args.quiet || !std::cerr) return;
    const std::string line = fmt::format("trial {} of {}  {:<14} az {:6.1f}  {:<8} {:3.0f}%  done {}  ETA {}",
                                         p.position, p.total, est::algorithmName(p.spec.algorithm), p.spec.azimuth_deg,
                                         p.phase, 100.0 * p.trial_fraction, p.finished, clock(p.eta_s)) +
                             units_line(p);
    if (tty) {
      std::cerr << "\r\033[K" << line << std::flush;
    } else if (p.position != last_position) {
      std::cerr << line << "\n";
    }
    last_position = p.position;
  };
  options.log = [&](const std::string& message) {
    if (tty && !args.quiet) std::cerr << "\r\033[K";
    // Messages carry stored text (a lock holder's host name, a device's identity): inert here.
    std::cerr << "nfbench run: " << bench::terminalText(message) << "\n";
  };
  // SIGHUP (the terminal or the ssh session closed) and SIGTERM stop the run as Ctrl-C does: the
  // table stopped, the trial aborted, the campaign resumable. Their default action would leave the
  // table running and the rows "running".
  RunSignals run_signals(session);
  // A closed progress pipe (`nfbench run … 2>&1 | head -1`) must not kill the run mid-trial. With
  // SIGPIPE ignored a write to it fails with EPIPE instead, the stream goes bad and prints nothing
  // more, and the campaign runs on to its end; its exit code is the campaign's. Left ignored to the
  // end of the command, so that the summary written to a closed pipe cannot kill it either.
  std::signal(SIGPIPE, SIG_IGN);
  bench::RunSummary summary;
  try {
    summary = session.run(options);
  } catch (const bench::OwnedElsewhere& e) {
    throw CommandExit(kExitOwnedElsewhere, std::string("error: ") + e.what());
  }
  run_signals.restore();
  if (tty && !args.quiet) std::cerr << "\r\033[K";

  const bench::StoredReport report = session.report(summary);
  std::cout << "campaign " << summary.campaign_id << " (" << args.db << "): " << summary.finished_total << " of "
            << summary.planned << " trials finished";
  if (summary.failed > 0) std::cout << ", " << summary.failed << " failed after all attempts";
  if (summary.retries > 0) std::cout << ", " << summary.retries << " retries";
  if (report.units.empty()) {
    std::cout << "\n" << bench::formatRmsTable(report.report);
  } else {
    // Several units: their comparison, then each unit's own table.
    std::cout << "\n" << bench::formatUnitComparison(report);
    for (const bench::UnitReport& u : report.units) {
      std::cout << "\nunit " << u.unit.unit + 1 << " (" << bench::terminalText(u.unit.serial)
                << "): " << bench::formatRmsTable(u.report);
    }
  }
  // The lab store never decides the exit code: the bench's file has every trial either way.
  if (!summary.publish_line.empty()) {
    (summary.published_all ? std::cout : std::cerr)
        << (summary.published_all ? "" : "nfbench run: ") << summary.publish_line << "\n";
  }
  const std::string campaign = "campaign " + std::to_string(summary.campaign_id);
  switch (summary.outcome) {
    case bench::RunOutcome::kAllFinished:
      return;
    case bench::RunOutcome::kSomeFailed:
      throw CommandExit(kExitSomeFailed, campaign + " completed with " + std::to_string(summary.failed_total) +
                                             " trial(s) failed after all attempts");
    case bench::RunOutcome::kAborted:
      throw CommandExit(kExitAborted, campaign + " aborted: " + summary.stop.detail + " (continue with --resume)");
    case bench::RunOutcome::kPaused:
      throw CommandExit(kExitPaused, campaign + " paused: " + summary.stop.detail + " (continue with --resume)");
  }
}

}  // namespace

void addRunCommand(CLI::App& app) {
  auto args = std::make_shared<RunArgs>();
  CLI::App* cmd = app.add_subcommand("run", "Run a campaign (azimuths x repeats x algorithms) into the SQLite store");
  cmd->add_option("--campaign", args->campaign,
                  "Campaign plan (JSON, " + bench::docRef("docs/campaign-plan.md") +
                      "): a file, or an example's name (demo, paper, ...) in " + std::string(bench::examplesDir()))
      ->required()
      ->transform([](const std::string& given) { return bench::findCampaignPlan(given); });
  cmd->add_option("--db", args->db, "SQLite database file (created if missing)")->required();
  cmd->add_flag("--sim", args->sim, "Use the simulated turntable and IMU whatever the plan's devices say");
  cmd->add_option("--speed", args->speed, "Simulation speed: max, or N x wall time (overrides the plan)");
  auto* resume =
      cmd->add_flag("--resume", args->resume, "Resume the latest unfinished campaign of this plan in the database");
  cmd->footer(
      "Ctrl-C (SIGINT), SIGTERM and SIGHUP stop the table, mark the running trial aborted and exit;\n"
      "--resume continues. A closed progress pipe (SIGPIPE, EPIPE) stops the output, not the run.\n"
      "SIGUSR1 pauses before the next trial, and resumes at the next SIGUSR1.\n"
      "Exit codes: 0 every trial finished; 1 error (nothing run, or the database refused); 2 usage;\n"
      "3 completed, some trials failed after all attempts; 4 aborted (SIGINT/SIGTERM/SIGHUP); 5 paused on a\n"
      "device condition (e-stop, devices not recovered, replayed log ended); 6 another process owns\n"
      "the campaign or the bench's devices. 4 and 5: --resume continues.\n"
      "With the plan's publish_to (" +
      bench::docRef("docs/lab-store.md") +
      "), each stored trial is published to the lab store\n"
      "in the background; a lab that cannot be reached never stops a trial (one event and one stderr\n"
      "line per cause, a retry after the next trial). The end waits up to 30 s for a last round, then\n"
      "one line says what reached the lab store, or why not and the nfbench publish that completes it.");
  cmd->add_option("--campaign-id", args->campaign_id, "With --resume: the campaign to resume")->needs(resume);
  cmd->add_flag("--quiet", args->quiet, "No progress line");
  cmd->add_option("--uut-model", args->uut_model,
                  "Model of the unit under test (overrides the plan's unit_under_test)");
  cmd->add_option("--uut-serial", args->uut_serial, "Serial number of the unit under test (overrides the plan's)");
  cmd->add_option("--operator", args->operator_name, "Who runs the campaign (overrides the plan's operator)");
  cmd->add_option("--bench-id", args->bench_id,
                  "This bench's id in the lab store (" + bench::docRef("docs/lab-store.md") +
                      "; default: the plan's bench_id, else the host "
                      "name); a new campaign keeps it");
  cmd->add_flag("--bus-log", args->bus_log, "Store each trial's CAN traffic (candump -l) in the database");
  cmd->add_flag("--no-raw", args->no_raw, "Do not store raw IMU samples (no reprocessing, no Allan curves)");
  cmd->add_option("--sim-fault", args->sim_faults,
                  "Inject a fault into the simulated devices: imu-stall:TRIAL:AT_S:WALL_S[:UNIT], "
                  "turntable-drop:TRIAL:AT_S, estop:TRIAL:AT_S, drive-fault:TRIAL:AT_S (TRIAL = 0-based plan index; "
                  "UNIT = 1-based unit of a plan with units, default 1)");
  cmd->callback([args] { run(*args); });
}

}  // namespace nf::app
