#pragma once
// One campaign run as both front ends drive it, `nfbench run` and the desktop app's bench worker
// (docs/bench.md "The campaign session"): the plan read once with its parameters computed once,
// the run's settings (the unit under test, the simulation's speed, injected faults), the store and
// the devices opened, the run itself, and its controls from any thread: pause, resume, abort and
// the emergency stop of the running trial's turntable. A display that shows the campaign's devices
// watches them through a DeviceObserver instead of a request of its own to a device the campaign
// drives. The front ends keep only their I/O: progress lines and signals, or Qt signals.
#include <atomic>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "nf/bench/campaign_report.h"
#include "nf/bench/campaign_runner.h"
#include "nf/bench/device_session.h"
#include "nf/bench/plan_file.h"
#include "nf/database/store.h"
#include "nf/hal/imu_source.h"
#include "nf/hal/turntable.h"

namespace nf::bench {

/// What the running trial sees of its devices, as it sees it (docs/desktop-app.md "The campaign's
/// devices"). Every call comes on the run's thread; the references are valid during the call.
class DeviceObserver {
 public:
  virtual ~DeviceObserver() = default;
  DeviceObserver() = default;
  DeviceObserver(const DeviceObserver&) = delete;
  DeviceObserver& operator=(const DeviceObserver&) = delete;

  /// A trial attempt has its devices; `imu` exists until trialEnding.
  virtual void trialStarted(const hal::Turntable& table, const hal::ImuSource& imu) = 0;
  /// The trial read the table's status (each of its polls).
  virtual void tableRead(const hal::TurntableStatus& status) = 0;
  /// The attempt's devices are about to go (its counters are final).
  virtual void trialEnding(const hal::ImuSource& imu) = 0;
};

class CampaignSession {
 public:
  /// Computes the plan's parameters, reading its parameters_file once: a bad one is refused here
  /// (planFileParameters).
  explicit CampaignSession(PlanFile file);
  ~CampaignSession();
  CampaignSession(const CampaignSession&) = delete;
  CampaignSession& operator=(const CampaignSession&) = delete;

  const CampaignPlan& plan() const { return file_.plan; }
  const std::string& planDir() const { return file_.dir; }
  const est::Parameters& parameters() const { return params_; }

  // --- Before open(). ---

  /// nfbench run --uut-model/--uut-serial/--operator (setUnitUnderTest): who and what is tested is
  /// part of the campaign (stored with its plan, so --resume with another unit is another plan).
  void setUnitUnderTest(const std::optional<std::string>& model, const std::optional<std::string>& serial,
                        const std::optional<std::string>& operator_name);
  /// A multi-unit plan's serials and models, one per unit in plan order (setUnitSerials): the
  /// desktop app's unit dialog. Part of the stored plan, as setUnitUnderTest's are.
  void setUnitSerials(const std::vector<UnitUnderTest>& units);
  /// The simulated world's speed (0: max). Not part of the stored plan: a faster run of a campaign
  /// is the same campaign, and --resume finds it.
  void setSimulationSpeed(double speed);
  /// nfbench run --sim: the simulated pair whatever the plan's devices say.
  void setForceSimulated(bool force) { force_simulated_ = force; }
  /// Whether the run's devices are the simulated pair.
  bool simulated() const;
  /// nfbench run --sim-fault (parseSimFault), checked against the plan: the devices are simulated,
  /// the trial exists, the time is within the plan's longest trial. Errors name the option.
  void addSimFault(const std::string& text);
  /// Store each trial's CAN traffic (nfbench run --bus-log).
  void setRecordBusLog(bool record) { device_options_.record_bus_log = record; }
  /// The plan as the campaign stores it (canonical JSON, without setSimulationSpeed's speed).
  std::string storedPlanJson() const;

  /// Opens the store (created if missing) and the plan's devices (openDeviceSession).
  void open(const std::string& db_path);
  /// The same with a store and devices of the caller's (tests, tools).
  void open(db::Store store, std::unique_ptr<DeviceSession> devices);

  /// Runs (or, with options.resume, resumes) the campaign on this thread (runCampaign with the
  /// session's parameters). The session owns options' abort, pause and plan_json. After open();
  /// once per session.
  RunSummary run(RunOptions options);
  /// After run(): the campaign as stored (loadStoredReport).
  StoredReport report(const RunSummary& summary) const;

  // --- Any thread, while run() runs. ---

  /// Hold before the next trial (the table at rest) until resume().
  void pause() { pause_.store(true); }
  void resume() { pause_.store(false); }
  bool paused() const { return pause_.load(); }
  /// Stop the table, mark the running trial aborted, end the run (resumable). signal_number: the
  /// signal that asked (its name is stored as the cause, abortCause), 0 for the operator; the first
  /// abort's asker is kept. Lock-free stores: safe in a signal handler.
  void abort(int signal_number = 0) {
    if (!abort_.load()) abort_signal_.store(signal_number);
    abort_.store(true);
  }
  /// The flag abort() sets, for the store's stop handler (db::setStopFlag).
  const std::atomic<bool>& abortFlag() const { return abort_; }
  /// E-stops the running trial's turntable; the runner then pauses the campaign ("emergency stop",
  /// resumable once cleared). Between trials (or while the devices recover) there is no table to
  /// stop: the run is aborted, so no further trial moves it. False when no trial held a turntable.
  /// Never waits for the run's thread.
  bool emergencyStop();

  /// Run's thread, before run(): the observer sees the trial's devices through the trial's calls.
  void setDeviceObserver(DeviceObserver* observer) { observer_ = observer; }

 private:
  class WatchedDevices;
  void setTrialTurntable(hal::Turntable* table);

  PlanFile file_;
  double stored_speed_;  ///< the plan's own speed, which the stored plan keeps
  est::Parameters params_;
  std::vector<est::Parameters> unit_params_;  // several units: each unit's (unitParameters)
  bool force_simulated_ = false;
  SessionOptions device_options_;
  std::optional<db::Store> store_;
  std::unique_ptr<WatchedDevices> devices_;
  DeviceObserver* observer_ = nullptr;
  std::atomic<bool> abort_{false};
  std::atomic<int> abort_signal_{0};
  static_assert(std::atomic<int>::is_always_lock_free);
  std::atomic<bool> pause_{false};
  // The running trial's turntable, for emergencyStop() from any thread: set on the run's thread
  // for exactly the time the trial holds it (a simulated session makes a fresh table per attempt,
  // so a pointer kept longer would dangle), and used under the same lock.
  std::mutex table_mutex_;
  hal::Turntable* table_ = nullptr;
};

}  // namespace nf::bench
