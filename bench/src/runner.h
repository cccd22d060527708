#pragma once
// Private to bench/src: the campaign runner (nf/bench/campaign_runner.h) as one class, whose
// members share the run's state (its summary, progress, publishing and locks). Its one-unit path
// and what both paths share are in campaign_runner.cpp; the several-units path (each plan trial
// run for every unit at once, a unit failing alone) in campaign_runner_units.cpp.
#include <atomic>
#include <chrono>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "campaign_start.h"
#include "nf/bench/campaign_runner.h"
#include "run_publishing.h"
#include "trial_prediction.h"

namespace nf::bench::run_detail {

using Clock = std::chrono::steady_clock;

inline double seconds(Clock::duration d) {
  return std::chrono::duration<double>(d).count();
}

/// Whether the operator's flag (abort, pause) is raised; a flag not given never is.
inline bool isSet(const std::atomic<bool>* flag) {
  return flag && flag->load();
}

// Ends the device session of a trial on every way out of the attempt, an exception included. An
// endTrial() that throws is kept as a message for the log: the trial's outcome is already decided.
class TrialScope {
 public:
  explicit TrialScope(DeviceSession& devices) : devices_(devices) {}
  TrialScope(const TrialScope&) = delete;
  TrialScope& operator=(const TrialScope&) = delete;
  ~TrialScope() { end(); }

  void end() noexcept {
    if (ended_) return;
    ended_ = true;
    try {
      devices_.endTrial();
    } catch (const std::exception& e) {
      failed_ = true;
      error_ = std::string("ending the device session failed: ") + e.what();
    } catch (...) {
      failed_ = true;
      error_ = "ending the device session failed: unknown exception";
    }
  }
  bool failed() const { return failed_; }
  const std::string& error() const { return error_; }

 private:
  DeviceSession& devices_;
  bool ended_ = false;
  bool failed_ = false;
  std::string error_;
};

class Runner {
 public:
  Runner(const CampaignPlan& plan, const est::Parameters& params, db::Store& store, DeviceSession& devices,
         const RunOptions& options)
      : plan_(plan),
        store_(store),
        devices_(devices),
        options_(options),
        params_(params),
        specs_(planTrials(plan)),
        locks_(store, [this](const std::string& line) { log(line); }) {}

  /// Opens (or resumes) the campaign, runs its pending trials, and ends it (runCampaign).
  RunSummary run();

 private:
  enum class Suspend { kRecovered, kAborted, kGaveUp };

  void log(const std::string& line);
  void event(std::optional<db::RowId> trial, const std::string& kind, const std::string& message,
             db::EventSeverity severity = db::EventSeverity::kInfo, const StopCause* cause = nullptr,
             std::optional<int> unit = std::nullopt);
  static std::string trialName(const TrialSpec& spec, int attempt);
  /// "heading error 0.0123 deg, sigma 0.0100 deg, verdict pass", judged as the report judges it;
  /// `failing` tells whether that verdict is a fail.
  std::string trialOutcome(const TrialSpec& spec, const TrialResult& r, bool& failing) const;
  void progress(const TrialSpec& spec, int attempt, double fraction, const std::string& phase,
                RunProgress::State state = RunProgress::State::kTrial);
  /// Waits while paused; false if aborted meanwhile.
  bool holdWhilePaused(const TrialSpec& spec);
  /// Suspends until the devices recover, the operator aborts, or the limit passes.
  Suspend suspend(const TrialSpec& spec, int attempt, const StopCause& cause);
  /// After a failed attempt and its suspension: false (stop the campaign) unless it recovered.
  /// An abort during the suspension marks the trial aborted, so --resume runs it again whatever
  /// its attempts; giving up pauses the campaign.
  bool afterSuspend(Suspend s, db::RowId trial);
  const TrialSpec& specOf(const db::TrialRow& row) const;
  /// Runs a trial until it finishes or its attempts are used up. False: stop the campaign.
  bool runOne(const db::TrialRow& row);
  /// A failure of the table, which every unit of the attempt shares (as opposed to a unit's own:
  /// its gate, its IMU), after which the runner waits for the devices as with one unit.
  static bool isTableTrouble(FailureKind kind);
  /// Stores a finished trial in one transaction. A store that fails turns the trial into an
  /// internal failure (nothing of it was committed), which the caller marks and retries.
  bool commit(const db::TrialRow& row, const TrialSpec& /*spec*/, const TrialSettings& settings,
              const std::string& started, TrialResult& result, std::vector<db::EventRecord>& events,
              PredictionCache* cache = nullptr);
  bool giveUp(db::RowId);
  StopCause byOperator() const;
  /// Whether the devices are suspect after this failure: the runner waits for them to recover.
  static bool isDeviceTrouble(FailureKind kind);
  bool stopAborted(std::optional<db::RowId> trial, const StopCause& cause);
  /// The devices cannot go on by themselves (gave up waiting, e-stop, end of a replayed log):
  /// the campaign is paused, the trial aborted so --resume runs it again.
  bool stopPaused(std::optional<db::RowId> trial, const StopCause& cause);
  std::optional<double> reference() const;
  void finish();

  // --- Several units (docs/bench.md "Several units"): campaign_runner_units.cpp. ---

  std::string unitName(int unit) const;
  const est::Parameters& unitParams(int unit) const;
  /// The pending rows by plan trial (every unit's row of a trial together), in plan order.
  void runUnits(const std::vector<db::TrialRow>& pending);
  void unitsProgress(const TrialSpec& spec, int attempt, double fraction, const std::string& phase,
                     RunProgress::State state = RunProgress::State::kTrial);
  /// Marks every row of `rows` not finished `how` (aborted) and stops the campaign as `stop` does.
  bool stopUnitsRun(const std::vector<const db::TrialRow*>& rows, const StopCause& cause, bool paused);
  /// Runs one plan trial for every unit whose row is pending, until each has finished or used its
  /// attempts. A unit's own failure (its gate, its IMU) fails that unit alone: it is retried in the
  /// trial's next attempt, with only the units that still need it on the table. A table failure
  /// is every unit's: the runner suspends, pauses or aborts as with one unit. False: stop.
  bool runGroup(const std::vector<db::TrialRow>& rows);
  /// The prediction cache of a unit: shared by the units of one error model (a prediction depends
  /// on it, not on the mounting), which are most.
  PredictionCache& unitPredictions(int unit);
  /// Units whose attempts are used up are given up (the campaign goes on without them).
  void giveUpExhausted(std::vector<bool>& active, const std::vector<int>& attempts,
                       const std::vector<const db::TrialRow*>& row_of);
  bool afterUnitsSuspend(Suspend s, const std::vector<const db::TrialRow*>& rows);

  const CampaignPlan& plan_;
  db::Store& store_;
  DeviceSession& devices_;
  const RunOptions& options_;
  const est::Parameters& params_;
  std::vector<TrialSpec> specs_;
  PredictionCache predictions_;
  RunSummary summary_;
  std::optional<RunPublishing> publishing_;
  RunLocks locks_;  // released first when the runner goes (declared last)
  int to_run_ = 0;
  int done_in_run_ = 0;
  std::vector<UnitProgress> unit_progress_;  // several units: where each is in the running trial
  std::map<int, PredictionCache> unit_predictions_;
  Clock::time_point run_started_;
};

}  // namespace nf::bench::run_detail
