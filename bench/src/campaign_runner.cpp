// The campaign runner: one state machine over the plan's trials (attempts, suspensions while the
// devices recover, pause, resume and abort, the lock, the background publisher). It is one class
// of about 500 lines because its states share the summary, the store and the devices; what it
// hands a trial to and what it stores are elsewhere (trial_procedure.cpp, trial_record.cpp,
// campaign_results.cpp).
#include "nf/bench/campaign_runner.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <stdexcept>
#include <thread>
#include <tuple>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "nf/bench/lab_link.h"
#include "nf/bench/parameter_file.h"
#include "nf/core/units.h"
#include "nf/estimation/rotation.h"
#include "nf/input/json_input.h"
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

// What a trial's prediction depends on beyond the plan: the algorithm, the random walk's age at
// fine start (to 0.1 s: K² × 0.1 s is far below what a report shows) and the motion as driven.
// Two motions count as the same when their angles agree within 0.1 mrad every 0.1 s: the encoder
// and the latch interpolation make repeated spin-ups and flips differ by about 0.1 µrad, and a
// tenth of a milliradian of table angle changes the model's matrices far below a report's digits.
struct PredictionKey {
  est::Algorithm algorithm;
  long long age_ds;  ///< age at fine start [0.1 s]
  bool operator<(const PredictionKey& o) const { return std::tie(algorithm, age_ds) < std::tie(o.algorithm, o.age_ds); }
};
constexpr double kMotionStepS = 0.1;
constexpr double kMotionToleranceRad = 1e-4;

std::vector<double> motionProfile(const TrialSettings& settings, const TrialResult& result) {
  std::vector<double> angles;
  for (double t = 0.0; t <= settings.fine_s + 1e-9; t += kMotionStepS) angles.push_back(result.fine_motion.angle(t));
  return angles;
}

bool sameMotion(const std::vector<double>& a, const std::vector<double>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (std::abs(a[i] - b[i]) > kMotionToleranceRad) return false;
  }
  return true;
}

std::optional<db::RowId> findResumable(const db::Store& store, const std::string& plan_json) {
  const nlohmann::json wanted = input::parseJson(plan_json, "the campaign plan");
  std::optional<db::RowId> found;
  for (const db::CampaignRecord& c : store.campaigns()) {
    if (c.status == db::CampaignStatus::kCompleted) continue;
    nlohmann::json stored;
    try {
      stored = input::parseJson(c.plan_json, "campaign " + std::to_string(c.id) + " plan");
    } catch (const std::exception&) {
      continue;
    }
    if (stored == wanted) found = c.id;  // the latest one wins
  }
  return found;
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
  Runner(const CampaignPlan& plan, db::Store& store, DeviceSession& devices, const RunOptions& options)
      : plan_(plan),
        store_(store),
        devices_(devices),
        options_(options),
        params_(planParameters(plan, options.plan_dir)),
        specs_(planTrials(plan)) {}

  ~Runner() {
    for (const std::string& r : held_) {
      try {
        store_.unlock(r);
      } catch (const std::exception&) {
        // A stale lock of this pid is taken over by the next run on this host.
      }
    }
  }

  RunSummary run() {
    const LabLink* lab = labLink();
    if (!plan_.publish_to.empty() && lab == nullptr) {
      throw ConfigError("campaign.publish_to: this program has no lab store client, so it cannot publish",
                        "campaign.publish_to");
    }
    const std::string given = options_.plan_json.empty() ? campaignPlanToJson(plan_).dump(2) : options_.plan_json;
    // Without a link there is no publish_to (refused above), so nothing to hide.
    const std::string plan_json = lab ? lab->redactPlanJson(given) : given;
    // The devices first: a refusal must come before anything is written.
    for (const std::string& r : devices_.exclusiveResources()) lock(r, std::nullopt, "the bench's " + r);
    if (options_.resume) {
      std::optional<db::RowId> id = options_.campaign_id ? options_.campaign_id : findResumable(store_, plan_json);
      if (options_.campaign_id) checkResumable(*options_.campaign_id, plan_json);
      if (!id || !store_.campaign(*id)) {
        throw std::runtime_error("--resume: the database holds no unfinished campaign of this plan");
      }
      lock("campaign:" + std::to_string(*id), *id, "campaign " + std::to_string(*id));
      // Another process may have completed it while we looked for it.
      if (store_.campaign(*id)->status == db::CampaignStatus::kCompleted) {
        throw std::runtime_error("--resume: campaign " + std::to_string(*id) + " has just been completed");
      }
      summary_.campaign_id = *id;
      log("resuming campaign " + std::to_string(*id));
      // A crash between creating the campaign and inserting its plan leaves trials missing:
      // add them now, so resuming still runs the whole plan.
      std::vector<db::PlannedTrial> missing;
      const std::vector<db::TrialRow> existing = store_.trials(*id);
      for (const TrialSpec& s : specs_) {
        bool found = false;
        for (const db::TrialRow& r : existing) found |= r.index == s.index;
        if (!found) missing.push_back({s.index, s.azimuth_deg, std::string(est::algorithmName(s.algorithm)), s.repeat});
      }
      if (!missing.empty()) store_.insertPlannedTrials(*id, missing);
    } else {
      db::NewCampaign c;
      c.name = plan_.name;
      c.plan_json = plan_json;
      c.parameters_json = parametersToJson(params_).dump();
      c.provenance.nfbench_version = options_.nfbench_version;
      c.provenance.host = db::hostName();
      c.provenance.bench_id = options_.bench_id.empty() ? plan_.bench_id : options_.bench_id;
      c.provenance.devices = devices_.identities();
      c.provenance.uut_model = plan_.unit_under_test.model;
      c.provenance.uut_serial = plan_.unit_under_test.serial;
      c.provenance.operator_name = plan_.operator_name;
      summary_.campaign_id = store_.createCampaign(c);
      lock("campaign:" + std::to_string(summary_.campaign_id), summary_.campaign_id,
           "campaign " + std::to_string(summary_.campaign_id));
      std::vector<db::PlannedTrial> planned;
      for (const TrialSpec& s : specs_) {
        planned.push_back({s.index, s.azimuth_deg, std::string(est::algorithmName(s.algorithm)), s.repeat});
      }
      store_.insertPlannedTrials(summary_.campaign_id, planned);
    }
    summary_.planned = static_cast<int>(specs_.size());
    store_.setCampaignStatus(summary_.campaign_id, db::CampaignStatus::kRunning);
    event(std::nullopt, "info", options_.resume ? "campaign resumed" : "campaign started");
    if (!plan_.publish_to.empty()) {
      // Its own thread and its own read-only connection: the trials never wait for the lab.
      publisher_ = lab->publisher(store_.path(), store_.campaign(summary_.campaign_id)->uuid, plan_.publish_to);
      publisher_->trialStored();  // the campaign row, and a resumed campaign's earlier trials
    }

    const std::vector<db::TrialRow> pending = store_.pendingTrials(summary_.campaign_id, plan_.max_attempts);
    summary_.finished_total = static_cast<int>(store_.finishedTrials(summary_.campaign_id).size());
    to_run_ = static_cast<int>(pending.size());
    run_started_ = Clock::now();
    for (const db::TrialRow& row : pending) {
      const bool go_on = runOne(row);
      publishNotices();
      if (!go_on) break;
    }
    finish();
    finishPublishing();
    return summary_;
  }

 private:
  /// The background publisher's failure (and recovery) lines: one event and one log line each.
  void publishNotices() {
    if (!publisher_) return;
    for (const std::string& line : publisher_->takeNotices()) {
      event(std::nullopt, "publish", line);
      log(line);
    }
  }

  /// The last publish round (the campaign's final status, events and Allan curves) and the line
  /// saying what reached the lab store.
  void finishPublishing() {
    if (!publisher_) return;
    const CampaignPublisher::Outcome r = publisher_->finish(options_.publish_wait_s, summary_.finished_total);
    publishNotices();
    publisher_.reset();
    summary_.published_all = r.all_published;
    summary_.publish_line = r.line;
    event(std::nullopt, "publish", summary_.publish_line);
  }

  /// Takes the lock on `resource` or throws OwnedElsewhere naming its live holder.
  void lock(const std::string& resource, std::optional<db::RowId> campaign, const std::string& what) {
    std::optional<db::LockHolder> before;
    for (const db::LockHolder& h : store_.locks()) {
      if (h.resource == resource) before = h;
    }
    const std::string stale_why = before ? db::staleReason(*before) : std::string();
    if (const std::optional<db::LockHolder> holder = store_.tryLock(resource, campaign)) {
      throw OwnedElsewhere(what + " is owned by another nfbench process (pid " + std::to_string(holder->pid) +
                           " on host '" + holder->host + "' since " + holder->acquired_utc +
                           "): wait for it to end or stop it");
    }
    held_.push_back(resource);
    const db::LockHolder me = db::thisProcess();
    if (before && !(before->pid == me.pid && before->process_start == me.process_start)) {
      log("took over the lock of " + what + " from pid " + std::to_string(before->pid) + " on host '" + before->host +
          "' (no longer running: " + (stale_why.empty() ? "released meanwhile" : stale_why) + ")");
    }
  }

  /// --campaign-id: the campaign must exist, be unfinished and have been run with this plan (its
  /// trial rows are this plan's trials).
  void checkResumable(db::RowId id, const std::string& plan_json) const {
    const std::optional<db::CampaignRecord> c = store_.campaign(id);
    const std::string which = "--campaign-id " + std::to_string(id);
    if (!c) throw std::runtime_error(which + ": the database has no such campaign");
    if (c->status == db::CampaignStatus::kCompleted) throw std::runtime_error(which + ": the campaign is completed");
    bool same = false;
    try {
      same = nlohmann::json::parse(c->plan_json) == nlohmann::json::parse(plan_json);
    } catch (const std::exception&) {
      // A stored plan that does not parse is not this plan: `same` stays false and says so below.
    }
    if (!same) throw std::runtime_error(which + ": the campaign was run with another plan than --campaign");
  }

  void log(const std::string& line) {
    if (options_.log) options_.log(line);
  }
  void event(std::optional<db::RowId> trial, const std::string& kind, const std::string& message) {
    db::EventRecord e;
    e.time_utc = db::nowUtc();
    e.kind = kind;
    e.message = message;
    store_.addEvent(summary_.campaign_id, trial, e);
    if (options_.event) options_.event(e);
  }
  static std::string trialName(const TrialSpec& spec, int attempt) {
    return fmt::format("trial {} ({} at {:g} deg, attempt {})", spec.index + 1, est::algorithmName(spec.algorithm),
                       spec.azimuth_deg, attempt);
  }
  /// "heading error 0.0123 deg, sigma 0.0100 deg, verdict pass", judged as the report judges it.
  std::string trialOutcome(const TrialSpec& spec, const TrialResult& r) const {
    if (!r.heading_error) {
      return fmt::format("heading {:.4f} deg, sigma {:.4f} deg (scored against the mean when reported)",
                         r.final_heading / units::kRadPerDeg, r.heading_sigma / units::kRadPerDeg);
    }
    const auto it = plan_.limits.find(spec.algorithm);
    const AcceptanceLimits limits = it != plan_.limits.end() ? it->second : defaultLimits(spec.algorithm);
    const double error_deg = *r.heading_error / units::kRadPerDeg;
    return fmt::format("heading error {:.4f} deg, sigma {:.4f} deg, verdict {}", error_deg,
                       r.heading_sigma / units::kRadPerDeg, verdictName(judge(limits, error_deg)));
  }

  /// The trial's own prediction (its motion as driven, its random walk's age). Trials that drove the
  /// same motion at the same age share one covariance analysis: in a simulated campaign that is
  /// one per algorithm and move length; on real hardware each trial gets its own.
  double predicted(const TrialSettings& settings, const TrialResult& result) {
    const PredictionKey key{settings.algorithm, std::llround(result.fine_start_rrw_age_s * 10.0)};
    std::vector<double> profile = motionProfile(settings, result);
    std::vector<CachedPrediction>& cached = predicted_[key];
    for (const CachedPrediction& c : cached) {
      if (sameMotion(c.profile, profile)) return c.sigma;
    }
    cached.push_back({std::move(profile), predictedHeadingSigma(settings, result)});
    return cached.back().sigma;
  }

  void progress(const TrialSpec& spec, int attempt, double fraction, const std::string& phase) {
    if (!options_.progress) return;
    RunProgress p;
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
        progress(spec, 1, 0.0, "paused");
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
  Suspend suspend(const TrialSpec& spec, int attempt, const std::string& reason) {
    log("suspended: " + reason);
    event(std::nullopt, "fault", "suspended: " + reason);
    const Clock::time_point start = Clock::now();
    std::string why = reason;
    while (true) {
      if (set(options_.abort)) return Suspend::kAborted;
      progress(spec, attempt, 0.0, "suspended: " + why);
      if (devices_.recover(why)) {
        log("resumed after " + std::to_string(static_cast<int>(seconds(Clock::now() - start))) + " s");
        event(std::nullopt, "resume", "devices healthy again");
        return Suspend::kRecovered;
      }
      if (seconds(Clock::now() - start) > options_.suspend_limit_s) {
        summary_.stop_reason = "devices did not recover within " +
                               std::to_string(static_cast<int>(options_.suspend_limit_s)) + " s: " + why;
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
        return stopAborted(trial, "aborted by the operator");
      case Suspend::kGaveUp:
        return stopPaused(trial, summary_.stop_reason);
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
      if (!holdWhilePaused(spec)) return stopAborted(row.id, "aborted by the operator");
      if (set(options_.abort)) return stopAborted(row.id, "aborted by the operator");
      ++attempt;
      if (attempt > row.attempts + 1) ++summary_.retries;
      store_.markRunning(row.id, attempt);
      event(row.id, "trial", trialName(spec, attempt) + " started");
      try {
        devices_.beginTrial(spec, attempt);
      } catch (const std::exception& e) {
        store_.markFailed(row.id, std::string("devices: ") + e.what());
        if (!afterSuspend(suspend(spec, attempt, e.what()), row.id)) return false;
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
        events.push_back(e);
        if (options_.event) options_.event(e);
      };
      const std::string started = db::nowUtc();
      TrialResult result = runTrial(settings, devices_.turntable(), devices_.imu(), control);
      scope.end();
      if (scope.failed()) log("trial " + std::to_string(spec.index + 1) + ": " + scope.error());
      if (result.status == RunStatus::kFinished && commit(row, spec, settings, started, result, events)) {
        event(row.id, "trial", trialName(spec, attempt) + " finished: " + trialOutcome(spec, result));
        if (publisher_) publisher_->trialStored();
        if (options_.trial_done) options_.trial_done(row.id, result);
        ++summary_.finished_now;
        ++summary_.finished_total;
        ++done_in_run_;
        return true;
      }
      if (options_.trial_done) options_.trial_done(row.id, result);
      for (const db::EventRecord& e : events) store_.addEvent(summary_.campaign_id, row.id, e);
      if (result.status == RunStatus::kAborted) return stopAborted(row.id, result.reason);
      if (result.failure == FailureKind::kEmergencyStop) {
        return stopPaused(row.id, "emergency stop: " + result.reason +
                                      "; the table is stopped. Clear the e-stop, then resume the campaign");
      }
      if (result.failure == FailureKind::kImuEnded && devices_.replayedLog()) {
        // Every trial replays the log from its start: the next one would end at the same place.
        return stopPaused(row.id, "trial " + std::to_string(spec.index + 1) + ": the replayed log '" +
                                      *devices_.replayedLog() + "' ended: " + result.reason);
      }
      store_.markFailed(row.id, result.reason);
      log("trial " + std::to_string(spec.index + 1) + " attempt " + std::to_string(attempt) +
          " failed: " + result.reason);
      event(row.id, "trial", trialName(spec, attempt) + " failed: " + result.reason);
      const bool device_trouble = result.failure == FailureKind::kImuSilent || result.failure == FailureKind::kImu ||
                                  result.failure == FailureKind::kImuEnded ||
                                  result.failure == FailureKind::kTurntable ||
                                  result.failure == FailureKind::kTurntableFault;
      if (device_trouble && !afterSuspend(suspend(spec, attempt, result.reason), row.id)) return false;
      if (attempt >= plan_.max_attempts) return giveUp(row.id);
      event(row.id, "retry",
            "retrying (attempt " + std::to_string(attempt + 1) + " of " + std::to_string(plan_.max_attempts) + ")");
    }
  }

  /// Stores a finished trial in one transaction. A store that fails turns the trial into an
  /// internal failure (nothing of it was committed), which the caller marks and retries.
  bool commit(const db::TrialRow& row, const TrialSpec& /*spec*/, const TrialSettings& settings,
              const std::string& started, TrialResult& result, std::vector<db::EventRecord>& events) {
    db::TrialResultRecord record;
    try {
      record.trial_id = row.id;
      record.result = record_detail::storedResult(plan_, result, predicted(settings, result), started);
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
      result.failure = FailureKind::kInternal;
      result.reason = std::string("internal error: the trial could not be stored: ") + e.what();
      return false;
    }
  }

  bool giveUp(db::RowId) {
    ++summary_.failed;
    ++done_in_run_;
    return true;  // the campaign goes on
  }

  bool stopAborted(std::optional<db::RowId> trial, const std::string& reason) {
    if (trial) store_.markAborted(*trial, reason);
    if (summary_.stop_reason.empty()) summary_.stop_reason = reason;
    summary_.outcome = RunOutcome::kAborted;
    store_.setCampaignStatus(summary_.campaign_id, db::CampaignStatus::kAborted);
    event(trial, "abort", reason);
    return false;
  }

  /// The devices cannot go on by themselves (gave up waiting, e-stop, end of a replayed log):
  /// the campaign is paused, the trial aborted so --resume runs it again.
  bool stopPaused(std::optional<db::RowId> trial, const std::string& reason) {
    if (trial) store_.markAborted(*trial, reason);
    if (summary_.stop_reason.empty()) summary_.stop_reason = reason;
    summary_.outcome = RunOutcome::kPaused;
    store_.setCampaignStatus(summary_.campaign_id, db::CampaignStatus::kPaused);
    event(trial, "pause", reason);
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
    if (!summary_.stop_reason.empty()) return;
    // Completed means every trial is done: finished, or failed with all its attempts used.
    const std::size_t pending = store_.pendingTrials(summary_.campaign_id, plan_.max_attempts).size();
    if (pending > 0) {
      stopPaused(std::nullopt, std::to_string(pending) + " trial(s) not finished");
      return;
    }
    summary_.completed = true;
    // Failed trials of earlier runs count too: the outcome is the campaign's, not this run's.
    summary_.failed_total = 0;
    for (const db::TrialRow& r : store_.trials(summary_.campaign_id)) {
      if (r.status == db::TrialStatus::kFailed) ++summary_.failed_total;
    }
    summary_.outcome = summary_.failed_total > 0 ? RunOutcome::kSomeFailed : RunOutcome::kAllFinished;
    store_.setCampaignStatus(summary_.campaign_id, db::CampaignStatus::kCompleted);
    event(std::nullopt, "info",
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
  est::Parameters params_;
  std::vector<TrialSpec> specs_;
  struct CachedPrediction {
    std::vector<double> profile;  ///< fine-alignment table angle every kMotionStepS
    double sigma = 0.0;
  };
  std::map<PredictionKey, std::vector<CachedPrediction>> predicted_;
  RunSummary summary_;
  std::vector<std::string> held_;                 // locks to release
  std::unique_ptr<CampaignPublisher> publisher_;  // with the plan's publish_to
  int to_run_ = 0;
  int done_in_run_ = 0;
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
  s.converge_threshold = plan.converge_threshold_deg * units::kRadPerDeg;
  s.motion_timeout_s = plan.devices.turntable.move_timeout_s;
  s.imu_timeout_s = plan.devices.imu.read_timeout_s;
  s.imu_warmup_s = plan.devices.imu.warmup_s;
  return s;
}

RunSummary runCampaign(const CampaignPlan& plan, db::Store& store, DeviceSession& devices, const RunOptions& options) {
  Runner runner(plan, store, devices, options);
  return runner.run();
}

}  // namespace nf::bench
