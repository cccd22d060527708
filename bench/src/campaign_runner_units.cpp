// The campaign runner's several-units path (docs/bench.md "Several units"): each plan trial run
// for every unit whose row is pending, all on the table at once, each unit's trial on its own
// thread (runUnitsTrial); a unit's own failure fails it alone and is retried with only the units
// that still need the trial, a table failure stops or suspends them all. The runner's state and
// its one-unit path: runner.h, campaign_runner.cpp.
#include <algorithm>
#include <cstddef>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "runner.h"

namespace nf::bench::run_detail {

std::string Runner::unitName(int unit) const {
  return fmt::format("unit {} ({})", unit + 1, plan_.units[static_cast<std::size_t>(unit)].serial);
}

const est::Parameters& Runner::unitParams(int unit) const {
  const auto u = static_cast<std::size_t>(unit);
  return u < options_.unit_parameters.size() ? options_.unit_parameters[u] : params_;
}

void Runner::runUnits(const std::vector<db::TrialRow>& pending) {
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

void Runner::unitsProgress(const TrialSpec& spec, int attempt, double fraction, const std::string& phase,
                           RunProgress::State state) {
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

bool Runner::stopUnitsRun(const std::vector<const db::TrialRow*>& rows, const StopCause& cause, bool paused) {
  for (std::size_t i = 0; i + 1 < rows.size(); ++i) store_.markAborted(rows[i]->id, toStored(cause));
  const std::optional<db::RowId> last = rows.empty() ? std::nullopt : std::optional<db::RowId>(rows.back()->id);
  return paused ? stopPaused(last, cause) : stopAborted(last, cause);
}

bool Runner::runGroup(const std::vector<db::TrialRow>& rows) {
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
    if (!holdWhilePaused(spec) || isSet(options_.abort)) return stopUnitsRun(open_rows(), byOperator(), false);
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
      t.control.abort_signal = options_.abort_signal;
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

PredictionCache& Runner::unitPredictions(int unit) {
  const UnitConfig& me = plan_.units[static_cast<std::size_t>(unit)];
  for (int u = 0; u < unit; ++u) {
    const UnitConfig& other = plan_.units[static_cast<std::size_t>(u)];
    if (other.parameters == me.parameters && other.parameters_file == me.parameters_file) {
      return unitPredictions(u);
    }
  }
  return unit_predictions_[unit];
}

void Runner::giveUpExhausted(std::vector<bool>& active, const std::vector<int>& attempts,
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

bool Runner::afterUnitsSuspend(Suspend s, const std::vector<const db::TrialRow*>& rows) {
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
}  // namespace nf::bench::run_detail
