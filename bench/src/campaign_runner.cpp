// The campaign runner: one state machine over the plan's trials (attempts, suspensions while the
// devices recover, pause, resume and abort). What it starts from and what it hands work to are
// elsewhere: the locks and the campaign row (campaign_start.cpp), the trial (trial_procedure.cpp),
// its row (trial_record.cpp), its prediction (trial_prediction.cpp), the lab store
// (run_publishing.cpp) and the campaign's results (campaign_results.cpp).
// Not split yet, at 818 lines: Runner is one class whose members share the run's state, and its
// several-units path (runUnits, runGroup, afterUnitsSuspend) moves out only with the class in a
// private header; that split is the next change to this file.
#include "nf/bench/campaign_runner.h"

#include <algorithm>
#include <chrono>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <thread>

#include <fmt/format.h>

#include "campaign_start.h"
#include "nf/bench/lab_link.h"
#include "nf/bench/parameter_file.h"
#include "nf/core/units.h"
#include "nf/estimation/rotation.h"
#include "run_publishing.h"
#include "trial_prediction.h"
#include "trial_record.h"

namespace nf::bench {
namespace {

using Clock = std::chrono::steady_clock;

double seconds(Clock::duration d) {
  return std::chrono::duration<double>(d).count();
}

bool set(const std::atomic<bool>* flag) {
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

  RunSummary run() {
    const LabLink* lab = labLink();
    if (!plan_.publish_to.empty() && lab == nullptr) {
      throw ConfigError("campaign.publish_to: this program has no lab store client, so it cannot publish",
                        "campaign.publish_to");
    }
    const std::string given = options_.plan_json.empty() ? campaignPlanToJson(plan_).dump(2) : options_.plan_json;
    // Without a link there is no publish_to (refused above), so nothing to hide.
    const std::string plan_json = lab ? lab->redactPlanJson(given) : given;
    summary_.campaign_id = run_detail::openCampaign(plan_, params_, specs_, plan_json, store_, devices_, options_,
                                                    locks_, [this](const std::string& line) { log(line); });
    summary_.planned = static_cast<int>(specs_.size()) * (hasUnits(plan_) ? static_cast<int>(plan_.units.size()) : 1);
    store_.setCampaignStatus(summary_.campaign_id, db::CampaignStatus::kRunning);
    // Its own kind: the report's event trail shows where a campaign started, resumed and ended.
    event(std::nullopt, "campaign", options_.resume ? "campaign resumed" : "campaign started");
    publishing_.emplace(
        plan_, lab, store_, summary_.campaign_id,
        [this](const std::string& kind, const std::string& message) { event(std::nullopt, kind, message); },
        [this](const std::string& line) { log(line); });

    const std::vector<db::TrialRow> pending = store_.pendingTrials(summary_.campaign_id, plan_.max_attempts);
    summary_.finished_total = static_cast<int>(store_.finishedTrials(summary_.campaign_id).size());
    run_started_ = Clock::now();
    if (hasUnits(plan_)) {
      runUnits(pending);
    } else {
      to_run_ = static_cast<int>(pending.size());
      for (const db::TrialRow& row : pending) {
        const bool go_on = runOne(row);
        publishing_->notices();
        if (!go_on) break;
      }
    }
    finish();
    publishing_->finish(options_.publish_wait_s, summary_);
    return summary_;
  }

 private:
  void log(const std::string& line) {
    if (options_.log) options_.log(line);
  }
  void event(std::optional<db::RowId> trial, const std::string& kind, const std::string& message,
             db::EventSeverity severity = db::EventSeverity::kInfo, const StopCause* cause = nullptr,
             std::optional<int> unit = std::nullopt) {
    db::EventRecord e;
    e.time_utc = db::nowUtc();
    e.kind = kind;
    e.message = message;
    e.severity = severity;
    e.unit = unit;
    if (cause != nullptr) e.cause = toStored(*cause);
    store_.addEvent(summary_.campaign_id, trial, e);
    if (options_.event) options_.event(e);
  }
  static std::string trialName(const TrialSpec& spec, int attempt) {
    return fmt::format("trial {} ({} at {:g} deg, attempt {})", spec.index + 1, est::algorithmName(spec.algorithm),
                       spec.azimuth_deg, attempt);
  }
  /// "heading error 0.0123 deg, sigma 0.0100 deg, verdict pass", judged as the report judges it;
  /// `failing` tells whether that verdict is a fail.
  std::string trialOutcome(const TrialSpec& spec, const TrialResult& r, bool& failing) const {
    failing = false;
    if (!r.heading_error) {
      return fmt::format("heading {:.4f} deg, sigma {:.4f} deg (scored against the mean when reported)",
                         r.final_heading / units::kRadPerDeg, r.heading_sigma / units::kRadPerDeg);
    }
    const auto it = plan_.limits.find(spec.algorithm);
    const AcceptanceLimits limits = it != plan_.limits.end() ? it->second : defaultLimits(spec.algorithm);
    const double error_deg = *r.heading_error / units::kRadPerDeg;
    const Verdict verdict = judge(limits, error_deg);
    failing = verdict == Verdict::kFail;
    return fmt::format("heading error {:.4f} deg, sigma {:.4f} deg, verdict {}", error_deg,
                       r.heading_sigma / units::kRadPerDeg, verdictName(verdict));
  }

  void progress(const TrialSpec& spec, int attempt, double fraction, const std::string& phase,
                RunProgress::State state = RunProgress::State::kTrial) {
    if (!options_.progress) return;
    RunProgress p;
    p.state = state;
    p.position = spec.index + 1;
    p.total = summary_.planned;
    p.finished = summary_.finished_total;
    p.spec = spec;
    p.attempt = attempt;
    p.trial_fraction = fraction;
    p.phase = phase;
    const double done = static_cast<double>(done_in_run_) + fraction;
    if (done > 0.05) {
      const double per_trial = seconds(Clock::now() - run_started_) / done;
      p.eta_s = per_trial * (static_cast<double>(to_run_) - done);
    }
    options_.progress(p);
  }

  /// Waits while paused; false if aborted meanwhile.
  bool holdWhilePaused(const TrialSpec& spec) {
    bool announced = false;
    while (set(options_.pause)) {
      if (set(options_.abort)) return false;
      if (!announced) {
        announced = true;
        store_.setCampaignStatus(summary_.campaign_id, db::CampaignStatus::kPaused);
        event(std::nullopt, "pause", "paused by the operator");
        progress(spec, 1, 0.0, "paused", RunProgress::State::kPaused);
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    if (announced) {
      store_.setCampaignStatus(summary_.campaign_id, db::CampaignStatus::kRunning);
      event(std::nullopt, "resume", "resumed by the operator");
    }
    return true;
  }

  enum class Suspend { kRecovered, kAborted, kGaveUp };

  /// Suspends until the devices recover, the operator aborts, or the limit passes.
  Suspend suspend(const TrialSpec& spec, int attempt, const StopCause& cause) {
    log("suspended: " + cause.detail);
    event(std::nullopt, "fault", "suspended: " + cause.detail, db::EventSeverity::kAlarm, &cause);
    const Clock::time_point start = Clock::now();
    StopCause why = cause;
    while (true) {
      if (set(options_.abort)) return Suspend::kAborted;
      progress(spec, attempt, 0.0, "suspended: " + why.detail, RunProgress::State::kSuspended);
      if (devices_.recover(why)) {
        log("resumed after " + std::to_string(static_cast<int>(seconds(Clock::now() - start))) + " s");
        event(std::nullopt, "resume", "devices healthy again");
        return Suspend::kRecovered;
      }
      if (seconds(Clock::now() - start) > options_.suspend_limit_s) {
        summary_.stop = why;
        summary_.stop.unrecovered = true;
        summary_.stop.detail = "devices did not recover within " +
                               std::to_string(static_cast<int>(options_.suspend_limit_s)) + " s: " + why.detail;
        return Suspend::kGaveUp;
      }
      // Short sleeps: a signal must end the suspension within a fraction of a second, whatever
      // the poll period.
      const Clock::time_point next = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                                        std::chrono::duration<double>(options_.suspend_poll_s));
      for (Clock::time_point t = Clock::now(); t < next && !set(options_.abort); t = Clock::now()) {
        std::this_thread::sleep_for(std::min<Clock::duration>(next - t, std::chrono::milliseconds(20)));
      }
    }
  }

  /// After a failed attempt and its suspension: false (stop the campaign) unless it recovered.
  /// An abort during the suspension marks the trial aborted, so --resume runs it again whatever
  /// its attempts; giving up pauses the campaign.
  bool afterSuspend(Suspend s, db::RowId trial) {
    switch (s) {
      case Suspend::kRecovered:
        return true;
      case Suspend::kAborted:
        return stopAborted(trial, byOperator());
      case Suspend::kGaveUp:
        return stopPaused(trial, summary_.stop);
    }
    return false;
  }

  const TrialSpec& specOf(const db::TrialRow& row) const {
    for (const TrialSpec& s : specs_) {
      if (s.index == row.index) return s;
    }
    throw std::runtime_error("campaign " + std::to_string(row.campaign_id) + ": trial index " +
                             std::to_string(row.index) + " is not in the plan");
  }

  /// Runs a trial until it finishes or its attempts are used up. False: stop the campaign.
  bool runOne(const db::TrialRow& row) {
    const TrialSpec& spec = specOf(row);
    int attempt = row.attempts;
    while (true) {
      if (!holdWhilePaused(spec)) return stopAborted(row.id, byOperator());
      if (set(options_.abort)) return stopAborted(row.id, byOperator());
      ++attempt;
      if (attempt > row.attempts + 1) ++summary_.retries;
      store_.markRunning(row.id, attempt);
      event(row.id, "trial", trialName(spec, attempt) + " started");
      try {
        devices_.beginTrial(spec, attempt);
      } catch (const std::exception& e) {
        store_.markFailed(row.id, toStored(stopCause(FailureKind::kDevicesUnavailable, DeviceRole::kNone, e,
                                                     std::string("devices: ") + e.what())));
        const StopCause why = stopCause(FailureKind::kDevicesUnavailable, DeviceRole::kNone, e, e.what());
        if (!afterSuspend(suspend(spec, attempt, why), row.id)) return false;
        if (attempt >= plan_.max_attempts) return giveUp(row.id);
        continue;
      }
      TrialScope scope(devices_);
      TrialSettings settings = trialSettings(plan_, params_, spec);
      settings.record_raw = options_.record_raw;
      settings.reference_table_heading = reference();
      settings.use_sync_latch = !devices_.replayedLog();
      settings.move_only_when_needed = devices_.replayedLog().has_value();
      TrialControl control;
      control.abort = options_.abort;
      control.progress = [&](double f, const char* phase) { progress(spec, attempt, f, phase); };
      if (options_.live) {
        RunProgress where;
        where.position = spec.index + 1;
        where.total = summary_.planned;
        where.spec = spec;
        where.attempt = attempt;
        control.live = [this, where](const LiveSample& l) { options_.live(where, l); };
      }
      std::vector<db::EventRecord> events;
      control.event = [&](const std::string& kind, const std::string& message) {
        db::EventRecord e;
        e.time_utc = db::nowUtc();
        e.kind = kind == "fault" ? "fault" : "info";
        e.message = kind + ": " + message;
        e.severity = kind == "fault" ? db::EventSeverity::kAlarm : db::EventSeverity::kInfo;
        events.push_back(e);
        if (options_.event) options_.event(e);
      };
      const std::string started = db::nowUtc();
      TrialResult result = runTrial(settings, devices_.turntable(), devices_.imu(), control);
      scope.end();
      if (scope.failed()) log("trial " + std::to_string(spec.index + 1) + ": " + scope.error());
      if (result.status == RunStatus::kFinished && commit(row, spec, settings, started, result, events)) {
        bool failing = false;
        const std::string outcome = trialOutcome(spec, result, failing);
        event(row.id, "trial", trialName(spec, attempt) + " finished: " + outcome,
              failing ? db::EventSeverity::kAlarm : db::EventSeverity::kInfo);
        publishing_->trialStored();
        if (options_.trial_done) options_.trial_done(row.id, result);
        ++summary_.finished_now;
        ++summary_.finished_total;
        ++done_in_run_;
        return true;
      }
      if (options_.trial_done) options_.trial_done(row.id, result);
      for (const db::EventRecord& e : events) store_.addEvent(summary_.campaign_id, row.id, e);
      const StopCause& cause = result.cause;
      if (result.status == RunStatus::kAborted) return stopAborted(row.id, cause);
      if (cause.kind == FailureKind::kEmergencyStop) {
        StopCause paused = cause;
        paused.detail =
            "emergency stop: " + cause.detail + "; the table is stopped. Clear the e-stop, then resume the campaign";
        return stopPaused(row.id, paused);
      }
      if (cause.kind == FailureKind::kImuEnded && devices_.replayedLog()) {
        // Every trial replays the log from its start: the next one would end at the same place.
        StopCause ended = cause;
        ended.detail = "trial " + std::to_string(spec.index + 1) + ": the replayed log '" + *devices_.replayedLog() +
                       "' ended: " + cause.detail;
        return stopPaused(row.id, ended);
      }
      store_.markFailed(row.id, toStored(cause));
      log("trial " + std::to_string(spec.index + 1) + " attempt " + std::to_string(attempt) +
          " failed: " + cause.detail);
      event(row.id, "trial", trialName(spec, attempt) + " failed: " + cause.detail, db::EventSeverity::kAlarm, &cause);
      if (isDeviceTrouble(cause.kind) && !afterSuspend(suspend(spec, attempt, cause), row.id)) return false;
      if (attempt >= plan_.max_attempts) return giveUp(row.id);
      event(row.id, "retry",
            "retrying (attempt " + std::to_string(attempt + 1) + " of " + std::to_string(plan_.max_attempts) + ")");
    }
  }

  // --- Several units (docs/bench.md "Several units"). ---

  std::string unitName(int unit) const {
    return fmt::format("unit {} ({})", unit + 1, plan_.units[static_cast<std::size_t>(unit)].serial);
  }

  const est::Parameters& unitParams(int unit) const {
    const auto u = static_cast<std::size_t>(unit);
    return u < options_.unit_parameters.size() ? options_.unit_parameters[u] : params_;
  }

  /// A failure of the table, which every unit of the attempt shares (as opposed to a unit's own:
  /// its gate, its IMU), after which the runner waits for the devices as with one unit.
  static bool isTableTrouble(FailureKind kind) {
    switch (kind) {
      case FailureKind::kTurntable:
      case FailureKind::kTurntableLinkLost:
      case FailureKind::kMotionTimeout:
      case FailureKind::kTurntableFault:
        return true;
      default:
        return false;
    }
  }

  /// The pending rows by plan trial (every unit's row of a trial together), in plan order.
  void runUnits(const std::vector<db::TrialRow>& pending) {
    std::vector<std::vector<db::TrialRow>> groups;
    for (const db::TrialRow& row : pending) {
      if (groups.empty() || groups.back().front().index != row.index) groups.emplace_back();
      groups.back().push_back(row);
    }
    to_run_ = static_cast<int>(groups.size());
    unit_progress_.clear();
    for (std::size_t i = 0; i < plan_.units.size(); ++i) {
      UnitProgress u;
      u.unit = static_cast<int>(i);
      u.serial = plan_.units[i].serial;
      unit_progress_.push_back(u);
    }
    for (const std::vector<db::TrialRow>& group : groups) {
      const bool go_on = runGroup(group);
      publishing_->notices();
      if (!go_on) break;
    }
  }

  void unitsProgress(const TrialSpec& spec, int attempt, double fraction, const std::string& phase,
                     RunProgress::State state = RunProgress::State::kTrial) {
    if (!options_.progress) return;
    RunProgress p;
    p.state = state;
    p.position = spec.index + 1;
    p.total = static_cast<int>(specs_.size());
    p.finished = summary_.finished_total / static_cast<int>(plan_.units.size());  // trials, all units
    p.spec = spec;
    p.attempt = attempt;
    p.trial_fraction = fraction;
    p.phase = phase;
    const double done = static_cast<double>(done_in_run_) + fraction;
    if (done > 0.05) p.eta_s = seconds(Clock::now() - run_started_) / done * (static_cast<double>(to_run_) - done);
    p.units = unit_progress_;
    options_.progress(p);
  }

  /// Marks every row of `rows` not finished `how` (aborted) and stops the campaign as `stop` does.
  bool stopUnitsRun(const std::vector<const db::TrialRow*>& rows, const StopCause& cause, bool paused) {
    for (std::size_t i = 0; i + 1 < rows.size(); ++i) store_.markAborted(rows[i]->id, toStored(cause));
    const std::optional<db::RowId> last = rows.empty() ? std::nullopt : std::optional<db::RowId>(rows.back()->id);
    return paused ? stopPaused(last, cause) : stopAborted(last, cause);
  }

  /// Runs one plan trial for every unit whose row is pending, until each has finished or used its
  /// attempts. A unit's own failure (its gate, its IMU) fails that unit alone: it is retried in the
  /// trial's next attempt, with only the units that still need it on the table. A table failure
  /// is every unit's: the runner suspends, pauses or aborts as with one unit. False: stop.
  bool runGroup(const std::vector<db::TrialRow>& rows) {
    const TrialSpec& spec = specOf(rows.front());
    const std::size_t n_units = plan_.units.size();
    std::vector<const db::TrialRow*> row_of(n_units, nullptr);
    std::vector<int> attempts(n_units, 0);
    for (const db::TrialRow& r : rows) {
      row_of[static_cast<std::size_t>(r.unit)] = &r;
      attempts[static_cast<std::size_t>(r.unit)] = r.attempts;
    }
    std::vector<bool> active(n_units, false);
    for (const db::TrialRow& r : rows) active[static_cast<std::size_t>(r.unit)] = true;
    const auto open_rows = [&] {
      std::vector<const db::TrialRow*> out;
      for (std::size_t u = 0; u < n_units; ++u) {
        if (active[u]) out.push_back(row_of[u]);
      }
      return out;
    };
    while (true) {
      if (!holdWhilePaused(spec) || set(options_.abort)) return stopUnitsRun(open_rows(), byOperator(), false);
      std::vector<int> in_attempt(n_units, 0);
      int attempt = 0;
      for (std::size_t u = 0; u < n_units; ++u) {
        UnitProgress& up = unit_progress_[u];
        up.state = active[u] ? UnitProgress::State::kRunning : UnitProgress::State::kWaiting;
        up.phase.clear();
        up.trial_fraction = 0.0;
        up.detail.clear();
        if (!active[u]) continue;
        const int a = ++attempts[u];
        if (a > row_of[u]->attempts + 1) ++summary_.retries;
        in_attempt[u] = a;
        up.attempt = a;
        attempt = std::max(attempt, a);
        store_.markRunning(row_of[u]->id, a);
        event(row_of[u]->id, "trial", unitName(static_cast<int>(u)) + ": " + trialName(spec, a) + " started",
              db::EventSeverity::kInfo, nullptr, static_cast<int>(u));
      }
      try {
        devices_.beginUnitsTrial(spec, in_attempt);
      } catch (const std::exception& e) {
        const StopCause why = stopCause(FailureKind::kDevicesUnavailable, DeviceRole::kNone, e, e.what());
        for (const db::TrialRow* r : open_rows()) store_.markFailed(r->id, toStored(why));
        if (!afterUnitsSuspend(suspend(spec, attempt, why), open_rows())) return false;
        giveUpExhausted(active, attempts, row_of);
        if (open_rows().empty()) return true;
        continue;
      }
      TrialScope scope(devices_);
      std::vector<UnitTrial> trials;
      std::vector<std::vector<db::EventRecord>> events(n_units);
      std::mutex callbacks;  // the units' threads call back one at a time
      for (std::size_t u = 0; u < n_units; ++u) {
        if (!active[u]) continue;
        UnitTrial t;
        t.unit = static_cast<int>(u);
        t.settings = trialSettings(plan_, unitParams(t.unit), spec);
        t.settings.imu_warmup_s = plan_.units[u].imu.warmup_s;
        t.settings.record_raw = options_.record_raw;
        t.settings.reference_table_heading = reference();
        t.settings.use_sync_latch = devices_.latchCountsUnit(t.unit);
        t.imu = &devices_.unitImu(t.unit);
        t.control.abort = options_.abort;
        const int a = in_attempt[u];
        t.control.progress = [this, &callbacks, &spec, u, a](double f, const char* phase) {
          const std::lock_guard<std::mutex> lock(callbacks);
          unit_progress_[u].trial_fraction = f;
          unit_progress_[u].phase = phase;
          // The trial's fraction is its slowest unit's still in it.
          double slowest = 1.0;
          for (const UnitProgress& p : unit_progress_) {
            if (p.state == UnitProgress::State::kRunning) slowest = std::min(slowest, p.trial_fraction);
          }
          unitsProgress(spec, a, slowest, phase);
        };
        if (options_.live) {
          RunProgress where;
          where.position = spec.index + 1;
          where.total = static_cast<int>(specs_.size());
          where.spec = spec;
          where.attempt = a;
          t.control.live = [this, &callbacks, where](const LiveSample& l) {
            const std::lock_guard<std::mutex> lock(callbacks);
            options_.live(where, l);
          };
        }
        t.control.event = [this, &callbacks, &events, u](const std::string& kind, const std::string& message) {
          db::EventRecord e;
          e.time_utc = db::nowUtc();
          e.kind = kind == "fault" ? "fault" : "info";
          e.message = unitName(static_cast<int>(u)) + ": " + kind + ": " + message;
          e.severity = kind == "fault" ? db::EventSeverity::kAlarm : db::EventSeverity::kInfo;
          e.unit = static_cast<int>(u);
          const std::lock_guard<std::mutex> lock(callbacks);
          events[u].push_back(e);
          if (options_.event) options_.event(e);
        };
        trials.push_back(std::move(t));
      }
      UnitsTrialOptions how;
      how.share_polls = devices_.sharesPolls();
      how.unit_done = [this](int unit) { devices_.unitDone(unit); };
      how.unit_ended = [this, &callbacks, &spec, attempt](const TrialResult& r) {
        const std::lock_guard<std::mutex> lock(callbacks);
        UnitProgress& up = unit_progress_[static_cast<std::size_t>(r.unit)];
        up.state = r.status == RunStatus::kFinished ? UnitProgress::State::kFinished : UnitProgress::State::kFailed;
        up.detail = r.status == RunStatus::kFinished ? std::string() : r.cause.detail;
        if (r.status == RunStatus::kFinished) up.trial_fraction = 1.0;
        unitsProgress(spec, attempt, up.trial_fraction, up.phase);
      };
      const std::string started = db::nowUtc();
      std::vector<TrialResult> results = runUnitsTrial(trials, devices_.turntable(), how);
      scope.end();
      if (scope.failed()) log("trial " + std::to_string(spec.index + 1) + ": " + scope.error());
      // Each unit's outcome, in unit order.
      std::optional<StopCause> aborted;
      std::optional<StopCause> estop;
      std::optional<StopCause> table_trouble;
      std::vector<std::size_t> failed;
      for (std::size_t k = 0; k < trials.size(); ++k) {
        const auto u = static_cast<std::size_t>(trials[k].unit);
        TrialResult& result = results[k];
        const db::TrialRow& row = *row_of[u];
        UnitProgress& up = unit_progress_[u];
        if (result.status == RunStatus::kFinished &&
            commit(row, spec, trials[k].settings, started, result, events[u], &unitPredictions(trials[k].unit))) {
          bool failing = false;
          const std::string outcome = trialOutcome(spec, result, failing);
          event(row.id, "trial",
                unitName(trials[k].unit) + ": " + trialName(spec, in_attempt[u]) + " finished: " + outcome,
                failing ? db::EventSeverity::kAlarm : db::EventSeverity::kInfo, nullptr, trials[k].unit);
          publishing_->trialStored();
          if (options_.trial_done) options_.trial_done(row.id, result);
          ++summary_.finished_now;
          ++summary_.finished_total;
          active[u] = false;
          up.state = UnitProgress::State::kFinished;
          up.trial_fraction = 1.0;
          continue;
        }
        if (options_.trial_done) options_.trial_done(row.id, result);
        for (const db::EventRecord& e : events[u]) store_.addEvent(summary_.campaign_id, row.id, e);
        const StopCause& cause = result.cause;
        up.state = UnitProgress::State::kFailed;
        up.detail = cause.detail;
        if (result.status == RunStatus::kAborted) {
          if (!aborted) aborted = cause;
          continue;
        }
        if (cause.kind == FailureKind::kEmergencyStop) {
          if (!estop) estop = cause;
          continue;
        }
        if (isTableTrouble(cause.kind) && !table_trouble) table_trouble = cause;
        store_.markFailed(row.id, toStored(cause));
        log(unitName(trials[k].unit) + ": trial " + std::to_string(spec.index + 1) + " attempt " +
            std::to_string(in_attempt[u]) + " failed: " + cause.detail);
        event(row.id, "trial",
              unitName(trials[k].unit) + ": " + trialName(spec, in_attempt[u]) + " failed: " + cause.detail,
              db::EventSeverity::kAlarm, &cause, trials[k].unit);
        failed.push_back(u);
      }
      unitsProgress(spec, attempt, 1.0, "attempt ended");
      if (aborted) return stopUnitsRun(open_rows(), *aborted, false);
      if (estop) {
        StopCause paused = *estop;
        paused.detail =
            "emergency stop: " + estop->detail + "; the table is stopped. Clear the e-stop, then resume the campaign";
        return stopUnitsRun(open_rows(), paused, true);
      }
      if (table_trouble && !afterUnitsSuspend(suspend(spec, attempt, *table_trouble), open_rows())) return false;
      giveUpExhausted(active, attempts, row_of);
      if (open_rows().empty()) {
        ++done_in_run_;
        return true;
      }
      for (const std::size_t u : failed) {
        if (!active[u]) continue;
        event(row_of[u]->id, "retry",
              unitName(static_cast<int>(u)) + ": retrying (attempt " + std::to_string(attempts[u] + 1) + " of " +
                  std::to_string(plan_.max_attempts) + ")",
              db::EventSeverity::kInfo, nullptr, static_cast<int>(u));
      }
    }
  }

  /// The prediction cache of a unit: shared by the units of one error model (a prediction depends
  /// on it, not on the mounting), which are most.
  run_detail::PredictionCache& unitPredictions(int unit) {
    const UnitConfig& me = plan_.units[static_cast<std::size_t>(unit)];
    for (int u = 0; u < unit; ++u) {
      const UnitConfig& other = plan_.units[static_cast<std::size_t>(u)];
      if (other.parameters == me.parameters && other.parameters_file == me.parameters_file) {
        return unitPredictions(u);
      }
    }
    return unit_predictions_[unit];
  }

  /// Units whose attempts are used up are given up (the campaign goes on without them).
  void giveUpExhausted(std::vector<bool>& active, const std::vector<int>& attempts,
                       const std::vector<const db::TrialRow*>& row_of) {
    for (std::size_t u = 0; u < active.size(); ++u) {
      if (!active[u] || attempts[u] < plan_.max_attempts) continue;
      active[u] = false;
      ++summary_.failed;
      event(row_of[u]->id, "trial",
            unitName(static_cast<int>(u)) + ": trial " + std::to_string(row_of[u]->index + 1) + " given up after " +
                std::to_string(attempts[u]) + " attempt(s)",
            db::EventSeverity::kAlarm, nullptr, static_cast<int>(u));
    }
  }

  bool afterUnitsSuspend(Suspend s, const std::vector<const db::TrialRow*>& rows) {
    switch (s) {
      case Suspend::kRecovered:
        return true;
      case Suspend::kAborted:
        return stopUnitsRun(rows, byOperator(), false);
      case Suspend::kGaveUp:
        return stopUnitsRun(rows, summary_.stop, true);
    }
    return false;
  }

  /// Stores a finished trial in one transaction. A store that fails turns the trial into an
  /// internal failure (nothing of it was committed), which the caller marks and retries.
  bool commit(const db::TrialRow& row, const TrialSpec& /*spec*/, const TrialSettings& settings,
              const std::string& started, TrialResult& result, std::vector<db::EventRecord>& events,
              run_detail::PredictionCache* cache = nullptr) {
    db::TrialResultRecord record;
    try {
      record.trial_id = row.id;
      run_detail::PredictionCache& predictions = cache != nullptr ? *cache : predictions_;
      record.result = record_detail::storedResult(plan_, result, predictions.predicted(settings, result), started);
      record.series = record_detail::seriesRows(result.series);
      record.raw_samples = std::move(result.raw);
      record.recording_format.sample_rate_hz = plan_.devices.imu.sample_rate_hz;
      record.bus_log = devices_.takeBusLog();
      record.events = events;
      store_.finishTrial(record);
      result.raw = std::move(record.raw_samples);
      return true;
    } catch (const std::exception& e) {
      result.raw = std::move(record.raw_samples);
      result.status = RunStatus::kFailed;
      result.cause = stopCause(FailureKind::kInternal, DeviceRole::kStore,
                               std::string("internal error: the trial could not be stored: ") + e.what());
      return false;
    }
  }

  bool giveUp(db::RowId) {
    ++summary_.failed;
    ++done_in_run_;
    return true;  // the campaign goes on
  }

  static StopCause byOperator() {
    return stopCause(FailureKind::kAborted, DeviceRole::kOperator, "aborted by the operator");
  }

  /// Whether the devices are suspect after this failure: the runner waits for them to recover.
  static bool isDeviceTrouble(FailureKind kind) {
    switch (kind) {
      case FailureKind::kImuSilent:
      case FailureKind::kImu:
      case FailureKind::kImuEnded:
        return true;
      default:
        return isTableTrouble(kind);
    }
  }

  bool stopAborted(std::optional<db::RowId> trial, const StopCause& cause) {
    if (trial) store_.markAborted(*trial, toStored(cause));
    if (summary_.stop.kind == FailureKind::kNone) summary_.stop = cause;
    summary_.outcome = RunOutcome::kAborted;
    store_.setCampaignStatus(summary_.campaign_id, db::CampaignStatus::kAborted);
    event(trial, "abort", cause.detail, db::EventSeverity::kInfo, &cause);
    return false;
  }

  /// The devices cannot go on by themselves (gave up waiting, e-stop, end of a replayed log):
  /// the campaign is paused, the trial aborted so --resume runs it again.
  bool stopPaused(std::optional<db::RowId> trial, const StopCause& cause) {
    if (trial) store_.markAborted(*trial, toStored(cause));
    if (summary_.stop.kind == FailureKind::kNone) summary_.stop = cause;
    summary_.outcome = RunOutcome::kPaused;
    store_.setCampaignStatus(summary_.campaign_id, db::CampaignStatus::kPaused);
    event(trial, "pause", cause.detail, db::EventSeverity::kInfo, &cause);
    return false;
  }

  std::optional<double> reference() const {
    switch (plan_.bench.reference) {
      case ReferenceSource::kTruth:
        return devices_.truthTableHeading();
      case ReferenceSource::kSurveyed:
        return plan_.bench.surveyed_heading_deg.value_or(0.0) * units::kRadPerDeg;
      case ReferenceSource::kMeanOfTrials:
        return std::nullopt;
    }
    return std::nullopt;
  }

  void finish() {
    if (summary_.stop.kind != FailureKind::kNone) return;
    // Completed means every trial is done: finished, or failed with all its attempts used.
    const std::size_t pending = store_.pendingTrials(summary_.campaign_id, plan_.max_attempts).size();
    if (pending > 0) {
      stopPaused(std::nullopt, stopCause(FailureKind::kTrialsPending, DeviceRole::kNone,
                                         std::to_string(pending) + " trial(s) not finished"));
      return;
    }
    summary_.completed = true;
    // Failed trials of earlier runs count too: the outcome is the campaign's, not this run's.
    summary_.failed_total = 0;
    for (const db::TrialRow& r : store_.trials(summary_.campaign_id)) {
      if (r.status == db::TrialStatus::kFailed) ++summary_.failed_total;
    }
    summary_.outcome = summary_.failed_total > 0 ? RunOutcome::kSomeFailed : RunOutcome::kAllFinished;
    if (hasUnits(plan_)) {
      for (std::size_t u = 0; u < plan_.units.size(); ++u)
        summary_.units.push_back({static_cast<int>(u), plan_.units[u].serial});
      for (const db::TrialRow& r : store_.trials(summary_.campaign_id)) {
        if (r.unit < 0 || r.unit >= static_cast<int>(summary_.units.size())) continue;
        RunSummary::Unit& u = summary_.units[static_cast<std::size_t>(r.unit)];
        if (r.status == db::TrialStatus::kFinished) ++u.finished_total;
        if (r.status == db::TrialStatus::kFailed) ++u.failed_total;
      }
    }
    store_.setCampaignStatus(summary_.campaign_id, db::CampaignStatus::kCompleted);
    event(std::nullopt, "campaign",
          "campaign completed: " + std::to_string(summary_.finished_total) + " of " + std::to_string(summary_.planned) +
              " trials finished");
    if (options_.store_allan && options_.record_raw) {
      try {
        storeEastGyroAllan(plan_, params_, store_, summary_.campaign_id);
      } catch (const std::exception& e) {
        log(std::string("east-gyro Allan curves not stored: ") + e.what());
      }
    }
  }

  const CampaignPlan& plan_;
  db::Store& store_;
  DeviceSession& devices_;
  const RunOptions& options_;
  const est::Parameters& params_;
  std::vector<TrialSpec> specs_;
  run_detail::PredictionCache predictions_;
  RunSummary summary_;
  std::optional<run_detail::RunPublishing> publishing_;
  run_detail::RunLocks locks_;  // released first when the runner goes (declared last)
  int to_run_ = 0;
  int done_in_run_ = 0;
  std::vector<UnitProgress> unit_progress_;  // several units: where each is in the running trial
  std::map<int, run_detail::PredictionCache> unit_predictions_;
  Clock::time_point run_started_;
};

}  // namespace

TrialSettings trialSettings(const CampaignPlan& plan, const est::Parameters& params, const TrialSpec& spec) {
  TrialSettings s;
  s.algorithm = spec.algorithm;
  s.azimuth = est::wrapTwoPi(spec.azimuth_deg * units::kRadPerDeg);
  s.settle_s = plan.durations.settle_s;
  s.coarse_s = plan.durations.coarse_s;
  s.fine_s = plan.durations.fine_s;
  s.flip_time_s = plan.two_position.flip_time_s;
  s.flip_duration_s = plan.two_position.flip_duration_s;
  s.rotation_rate = plan.rotation_rate_deg_s * units::kRadPerDeg;
  s.params = params;
  s.max_tilt = plan.gates.max_tilt_deg * units::kRadPerDeg;
  s.noise_ratio_max = plan.gates.noise_ratio_max;
  s.max_missing_samples = static_cast<std::uint64_t>(plan.gates.max_missing_samples);
  s.max_timing_share = plan.gates.max_timing_share;
  s.converge_threshold = plan.converge_threshold_deg * units::kRadPerDeg;
  s.motion_timeout_s = plan.devices.turntable.move_timeout_s;
  s.imu_timeout_s = plan.devices.imu.read_timeout_s;
  s.imu_warmup_s = plan.devices.imu.warmup_s;
  return s;
}

RunSummary runCampaign(const CampaignPlan& plan, const est::Parameters& params, db::Store& store,
                       DeviceSession& devices, const RunOptions& options) {
  Runner runner(plan, params, store, devices, options);
  return runner.run();
}

RunSummary runCampaign(const CampaignPlan& plan, db::Store& store, DeviceSession& devices, const RunOptions& options) {
  return runCampaign(plan, planParameters(plan), store, devices, options);
}

}  // namespace nf::bench
