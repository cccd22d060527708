// The campaign runner (nf/bench/campaign_runner.h): one state machine over the plan's trials
// (attempts, suspensions while the devices recover, pause, resume and abort), here with its
// one-unit path and what the several-units path (campaign_runner_units.cpp) shares with it: the
// run's start and end, events, progress, suspension, storing a trial, stopping. What it starts
// from and what it hands work to are elsewhere: the locks and the campaign row
// (campaign_start.cpp), the trial (trial_procedure.cpp), its row (trial_record.cpp), its
// prediction (trial_prediction.cpp), the lab store (run_publishing.cpp) and the campaign's results
// (campaign_results.cpp).
#include "nf/bench/campaign_runner.h"

#include <algorithm>
#include <chrono>
#include <optional>
#include <stdexcept>
#include <thread>

#include <fmt/format.h>

#include "nf/bench/lab_link.h"
#include "nf/bench/parameter_file.h"
#include "nf/core/units.h"
#include "nf/estimation/rotation.h"
#include "runner.h"
#include "trial_record.h"

namespace nf::bench {
namespace run_detail {

RunSummary Runner::run() {
  const LabLink* lab = labLink();
  if (!plan_.publish_to.empty() && lab == nullptr) {
    throw ConfigError("campaign.publish_to: this program has no lab store client, so it cannot publish",
                      "campaign.publish_to");
  }
  const std::string given = options_.plan_json.empty() ? campaignPlanToJson(plan_).dump(2) : options_.plan_json;
  // Without a link there is no publish_to (refused above), so nothing to hide.
  const std::string plan_json = lab ? lab->redactPlanJson(given) : given;
  summary_.campaign_id = openCampaign(plan_, params_, specs_, plan_json, store_, devices_, options_, locks_,
                                      [this](const std::string& line) { log(line); });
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

void Runner::log(const std::string& line) {
  if (options_.log) options_.log(line);
}

void Runner::event(std::optional<db::RowId> trial, const std::string& kind, const std::string& message,
                   db::EventSeverity severity, const StopCause* cause, std::optional<int> unit) {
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

std::string Runner::trialName(const TrialSpec& spec, int attempt) {
  return fmt::format("trial {} ({} at {:g} deg, attempt {})", spec.index + 1, est::algorithmName(spec.algorithm),
                     spec.azimuth_deg, attempt);
}

std::string Runner::trialOutcome(const TrialSpec& spec, const TrialResult& r, bool& failing) const {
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

void Runner::progress(const TrialSpec& spec, int attempt, double fraction, const std::string& phase,
                      RunProgress::State state) {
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

bool Runner::holdWhilePaused(const TrialSpec& spec) {
  bool announced = false;
  while (isSet(options_.pause)) {
    if (isSet(options_.abort)) return false;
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

Runner::Suspend Runner::suspend(const TrialSpec& spec, int attempt, const StopCause& cause) {
  log("suspended: " + cause.detail);
  event(std::nullopt, "fault", "suspended: " + cause.detail, db::EventSeverity::kAlarm, &cause);
  const Clock::time_point start = Clock::now();
  StopCause why = cause;
  while (true) {
    if (isSet(options_.abort)) return Suspend::kAborted;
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
    for (Clock::time_point t = Clock::now(); t < next && !isSet(options_.abort); t = Clock::now()) {
      std::this_thread::sleep_for(std::min<Clock::duration>(next - t, std::chrono::milliseconds(20)));
    }
  }
}

bool Runner::afterSuspend(Suspend s, db::RowId trial) {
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

const TrialSpec& Runner::specOf(const db::TrialRow& row) const {
  for (const TrialSpec& s : specs_) {
    if (s.index == row.index) return s;
  }
  throw std::runtime_error("campaign " + std::to_string(row.campaign_id) + ": trial index " +
                           std::to_string(row.index) + " is not in the plan");
}

bool Runner::runOne(const db::TrialRow& row) {
  const TrialSpec& spec = specOf(row);
  int attempt = row.attempts;
  while (true) {
    if (!holdWhilePaused(spec)) return stopAborted(row.id, byOperator());
    if (isSet(options_.abort)) return stopAborted(row.id, byOperator());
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
    control.abort_signal = options_.abort_signal;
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
    log("trial " + std::to_string(spec.index + 1) + " attempt " + std::to_string(attempt) + " failed: " + cause.detail);
    event(row.id, "trial", trialName(spec, attempt) + " failed: " + cause.detail, db::EventSeverity::kAlarm, &cause);
    if (isDeviceTrouble(cause.kind) && !afterSuspend(suspend(spec, attempt, cause), row.id)) return false;
    if (attempt >= plan_.max_attempts) return giveUp(row.id);
    event(row.id, "retry",
          "retrying (attempt " + std::to_string(attempt + 1) + " of " + std::to_string(plan_.max_attempts) + ")");
  }
}

bool Runner::isTableTrouble(FailureKind kind) {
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

bool Runner::commit(const db::TrialRow& row, const TrialSpec& /*spec*/, const TrialSettings& settings,
                    const std::string& started, TrialResult& result, std::vector<db::EventRecord>& events,
                    PredictionCache* cache) {
  db::TrialResultRecord record;
  try {
    record.trial_id = row.id;
    PredictionCache& predictions = cache != nullptr ? *cache : predictions_;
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

bool Runner::giveUp(db::RowId) {
  ++summary_.failed;
  ++done_in_run_;
  return true;  // the campaign goes on
}

StopCause Runner::byOperator() const {
  return abortCause(options_.abort_signal ? options_.abort_signal->load() : 0);
}

bool Runner::isDeviceTrouble(FailureKind kind) {
  switch (kind) {
    case FailureKind::kImuSilent:
    case FailureKind::kImu:
    case FailureKind::kImuEnded:
      return true;
    default:
      return isTableTrouble(kind);
  }
}

bool Runner::stopAborted(std::optional<db::RowId> trial, const StopCause& cause) {
  if (trial) store_.markAborted(*trial, toStored(cause));
  if (summary_.stop.kind == FailureKind::kNone) summary_.stop = cause;
  summary_.outcome = RunOutcome::kAborted;
  store_.setCampaignStatus(summary_.campaign_id, db::CampaignStatus::kAborted);
  event(trial, "abort", cause.detail, db::EventSeverity::kInfo, &cause);
  return false;
}

bool Runner::stopPaused(std::optional<db::RowId> trial, const StopCause& cause) {
  if (trial) store_.markAborted(*trial, toStored(cause));
  if (summary_.stop.kind == FailureKind::kNone) summary_.stop = cause;
  summary_.outcome = RunOutcome::kPaused;
  store_.setCampaignStatus(summary_.campaign_id, db::CampaignStatus::kPaused);
  event(trial, "pause", cause.detail, db::EventSeverity::kInfo, &cause);
  return false;
}

std::optional<double> Runner::reference() const {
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

void Runner::finish() {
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

}  // namespace run_detail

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
  run_detail::Runner runner(plan, params, store, devices, options);
  return runner.run();
}

RunSummary runCampaign(const CampaignPlan& plan, db::Store& store, DeviceSession& devices, const RunOptions& options) {
  return runCampaign(plan, planParameters(plan), store, devices, options);
}

}  // namespace nf::bench
