#pragma once
// The campaign runner (docs/bench.md): runs the plan's trials in order through a device
// session, persists each finished trial in one transaction, reports progress, pauses, resumes and
// aborts, suspends while a device is unhealthy, retries failed trials up to the plan's limit, and
// resumes an interrupted campaign running exactly the trials not yet finished.
#include <algorithm>
#include <atomic>
#include <functional>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "nf/bench/campaign_plan.h"
#include "nf/bench/stop_cause.h"
#include "nf/bench/trial_procedure.h"
#include "nf/database/store.h"
#include "nf/hal/imu_source.h"
#include "nf/hal/turntable.h"

namespace nf::bench {

/// The devices a campaign runs on: the simulated pair (fresh world per trial attempt, so trials
/// are independent draws and a resumed trial is the same trial) or the lab's real ones.
/// Thread contract: used from the runner's worker thread only.
class DeviceSession {
 public:
  virtual ~DeviceSession() = default;
  DeviceSession() = default;
  DeviceSession(const DeviceSession&) = delete;
  DeviceSession& operator=(const DeviceSession&) = delete;

  /// Make the devices ready for a trial. Throws hal::HalError when a device cannot be reached.
  virtual void beginTrial(const TrialSpec& spec, int attempt) = 0;
  virtual void endTrial() {}
  /// After a device failure: try once to bring the devices back (reconnect, wait for the IMU).
  /// Returns true when healthy, else false with `why` (the device, its error, one line as its
  /// detail); the runner keeps asking.
  virtual bool recover(StopCause& why) = 0;
  virtual hal::Turntable& turntable() = 0;
  virtual hal::ImuSource& imu() = 0;
  /// The true heading of the table's zero mark, where the session knows it (simulation).
  virtual std::optional<double> truthTableHeading() const { return std::nullopt; }
  virtual std::vector<db::DeviceIdentity> identities() const = 0;
  /// The bus traffic of the trial that just ended, where the transport records one.
  virtual std::optional<db::BusLog> takeBusLog() { return std::nullopt; }
  /// Devices one process at a time may drive ("turntable:URL", "imu:…"): the runner locks them in
  /// the database for the run (one database per bench).
  virtual std::vector<std::string> exclusiveResources() const { return {}; }
  /// The log file the IMU replays, if it does: every trial replays it from its start (so a
  /// replayed trial is deterministic), and its end is the end of the data, not a device fault.
  virtual std::optional<std::string> replayedLog() const { return std::nullopt; }

  // --- Several units on the table (docs/bench.md "Several units"); a single unit is unit 0. ---

  /// The units whose IMUs each trial reads (the plan's units, or 1).
  virtual int unitCount() const { return 1; }
  /// Make the devices ready for a trial of several units: `attempts[u]` is unit u's attempt, 0 for
  /// a unit not in it (finished before, or given up). Throws as beginTrial.
  virtual void beginUnitsTrial(const TrialSpec& spec, const std::vector<int>& attempts) {
    int attempt = 1;
    for (const int a : attempts) attempt = std::max(attempt, a);
    beginTrial(spec, attempt);
  }
  /// Unit `unit`'s IMU during a trial (unit 0's is imu()); from the unit's own thread.
  virtual hal::ImuSource& unitImu(int unit) {
    (void)unit;
    return imu();
  }
  /// Whether the units' trials share each status poll of the table (the n-th poll of every unit is
  /// one request): true in the simulation, whose lockstep puts every unit's n-th poll at the same
  /// sample; false on real devices, where each unit polls at its own IMU's time.
  virtual bool sharesPolls() const { return false; }
  /// Whether the table's sync latch counts this unit's samples (only one IMU can be wired to the
  /// latch input: unit 0; every unit in the simulation, whose units share one clock).
  virtual bool latchCountsUnit(int unit) const { return unit == 0; }
  /// Unit `unit`'s trial has ended before the others': its IMU is read only to keep its bus
  /// flowing from now on, and no longer paces the simulated world.
  virtual void unitDone(int unit) { (void)unit; }
};

/// The campaign or a device is owned by another live process (its lock in the database): the run
/// is refused before anything is written.
class OwnedElsewhere : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Where one unit of a multi-unit campaign is in the running trial (RunProgress::units).
struct UnitProgress {
  int unit = 0;  ///< 0-based position in the plan's units
  std::string serial;
  /// kWaiting: not in this attempt (finished before, or given up); kRunning: in the trial;
  /// kFinished: its result is stored; kFailed: it failed alone (`detail` says why), the others go on.
  enum class State { kWaiting, kRunning, kFinished, kFailed };
  State state = State::kWaiting;
  int attempt = 0;    ///< its attempt at the running trial (units retried alone count their own)
  std::string phase;  ///< its trial's phase ("coarse", "fine") while running
  double trial_fraction = 0.0;
  std::string detail;  ///< kFailed: the one line of its failure
};

struct RunProgress {
  int position = 0;  ///< 1-based position of the trial in the run order
  int total = 0;     ///< trials in the plan
  int finished = 0;  ///< finished trials of the campaign so far
  TrialSpec spec;
  int attempt = 1;
  double trial_fraction = 0.0;
  /// Where the run is: in a trial (its phase in `phase`), suspended (`phase` says why), paused.
  enum class State { kTrial, kSuspended, kPaused };
  State state = State::kTrial;
  std::string phase;    ///< "coarse", "fine", "suspended: <why>", "paused"
  double eta_s = -1.0;  ///< wall seconds to the end of the campaign; < 0: not known yet
  /// A multi-unit campaign's units in the running trial, unit order; empty for a single unit.
  std::vector<UnitProgress> units;
};

struct RunOptions {
  bool resume = false;
  std::optional<db::RowId>
      campaign_id;        ///< with resume: this campaign (default: the latest unfinished one of this plan)
  std::string plan_json;  ///< the plan text to store (default: campaignPlanToJson)
  std::string nfbench_version = "unknown";
  std::string
      bench_id;  ///< the bench in a lab of benches (docs/lab-store.md); "" = the plan's bench_id, else the host name
  const std::atomic<bool>* abort = nullptr;  ///< SIGINT: stop the table, mark the trial aborted, return
  /// Who raised abort: 0 the operator, else the signal's number (abortCause); read once abort is set.
  const std::atomic<int>* abort_signal = nullptr;
  const std::atomic<bool>* pause = nullptr;  ///< hold before the next trial while set
  /// progress, live and event: on the runner's thread, and with several units during a trial from
  /// the units' own threads too, one call at a time (the runner holds one lock around each), so
  /// they need no lock against each other; log and trial_done: on the runner's thread only.
  std::function<void(const RunProgress&)> progress;
  std::function<void(const std::string&)> log;  ///< one-line notices: suspend, resume, retry
  /// Every processed sample of the running trial (live plots; LiveSample::unit says whose); on
  /// the runner's thread, or with several units on the unit's own thread.
  std::function<void(const RunProgress&, const LiveSample&)> live;
  /// Every event as the runner stores it in the campaign's events table (time filled in), so a
  /// display shows the same history `nfbench report --events` reads later (EventRecord::unit names
  /// a unit's); on the runner's thread, or a unit's own device events from the unit's thread.
  std::function<void(const db::EventRecord&)> event;
  /// Called after each trial ends (finished, failed or aborted), with its trial row id; with
  /// several units once per unit in the attempt (TrialResult::unit), on the runner's thread.
  std::function<void(db::RowId trial_id, const TrialResult& result)> trial_done;
  double suspend_poll_s = 0.5;     ///< wall time between recovery attempts
  double suspend_limit_s = 600.0;  ///< give up (campaign paused) after this long suspended
  bool record_raw = true;
  bool store_allan = true;  ///< east-gyro Allan curves when the campaign completes
  /// With the plan's publish_to: how long the run's end waits for the last background publish
  /// (then it stops it between two trials, which the publisher's 10 s network timeout bounds).
  double publish_wait_s = 30.0;
  /// Several units: each unit's parameters (unitParameters: its error model and known mounting),
  /// unit order; empty: the run's parameters for every unit.
  std::vector<est::Parameters> unit_parameters;
};

/// How a run ended, for nfbench run's exit code (docs/bench.md "Exit codes").
enum class RunOutcome {
  kAllFinished,  ///< the campaign is completed and every trial finished
  kSomeFailed,   ///< completed, but some trials failed after all their attempts
  kAborted,      ///< stopped by the operator (SIGINT/SIGTERM); --resume continues
  kPaused,       ///< stopped on a device condition it cannot clear itself; --resume continues
};

struct RunSummary {
  db::RowId campaign_id = 0;
  int planned = 0;
  int finished_now = 0;  ///< trials finished by this run
  int finished_total = 0;
  int failed = 0;        ///< trials given up after max_attempts in this run
  int failed_total = 0;  ///< trials of the campaign given up after max_attempts (set when completed)
  int retries = 0;
  bool completed = false;  ///< every trial finished or failed after all its attempts
  RunOutcome outcome = RunOutcome::kPaused;
  /// Why the run stopped early (kind kNone when completed); its detail is the one line the CLI
  /// prints and the stop event stores.
  StopCause stop;
  /// With the plan's publish_to: one line, what reached the lab store or why not (also an event).
  std::string publish_line;
  bool published_all = false;  ///< the last publish round ended with everything in the lab store
  /// A multi-unit campaign's count per unit (unit order; empty for a single unit).
  struct Unit {
    int unit = 0;
    std::string serial;
    int finished_total = 0;
    int failed_total = 0;  ///< set when completed
  };
  std::vector<Unit> units;
};

/// The settings of one trial of the plan (SI) with the filters' parameters.
TrialSettings trialSettings(const CampaignPlan& plan, const est::Parameters& params, const TrialSpec& spec);

/// Runs (or resumes) the campaign with the plan's parameters (planParameters, computed once by the
/// caller: CampaignSession). Throws std::runtime_error for a refusal before anything runs
/// (e.g. --resume with no unfinished campaign of this plan), OwnedElsewhere when another process
/// holds the campaign's or a device's lock. The locks are held for the run and released after.
RunSummary runCampaign(const CampaignPlan& plan, const est::Parameters& params, db::Store& store,
                       DeviceSession& devices, const RunOptions& options);
/// The same with planParameters(plan): for a plan without a relative parameters_file (tests).
RunSummary runCampaign(const CampaignPlan& plan, db::Store& store, DeviceSession& devices, const RunOptions& options);

/// The equivalent east gyro's Allan deviation before (a fixed trial at rest, [P48]) and after
/// compensation (a continuous-ext trial, [P49]), from the stored raw data; stored in
/// allan_curves unless the campaign has them. Returns the number of curves stored.
int storeEastGyroAllan(const CampaignPlan& plan, const est::Parameters& params, db::Store& store,
                       db::RowId campaign_id);

/// Heading error per trial against the plan's reference (for mean-of-trials the inverse-variance
/// weighted mean of the table-zero estimates, weights from the predicted true σ).
struct ScoredTrial {
  db::FinishedTrial trial;
  double reference_heading_deg = 0.0;
  double heading_error_deg = 0.0;
};
std::vector<ScoredTrial> scoreTrials(const std::vector<db::FinishedTrial>& trials);

/// The raw-record sample where the live trial's coarse alignment started (stored in the notes).
std::uint64_t coarseStartSeq(const db::StoredResult& result);

}  // namespace nf::bench
