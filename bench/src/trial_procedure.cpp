#include "nf/bench/trial_procedure.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <new>
#include <stdexcept>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "alignment_pipeline.h"
#include "nf/bench/poll_latency.h"
#include "nf/bench/table_angle_tracker.h"
#include "nf/core/enum_names.h"
#include "nf/core/units.h"
#include "nf/estimation/covariance_analysis.h"
#include "nf/estimation/rotation.h"
#include "nf/hal/hal_error.h"
#include "shared_table.h"
#include "trial_timing.h"

namespace nf::bench {
namespace {

// Minimum IMU time between two status polls made only to cover new samples with a latch: short
// while the procedure waits for the table (a move, a spin-up), long during the alignment, where
// the table is at rest or at constant rate and the interpolation between latches is exact (the
// two-position flip is the exception; there only the angle at rest afterwards matters); the long
// gap is kSteadyPollGapS (poll_latency.h).
constexpr double kWaitPollGapS = 0.1;
// A flip has ended where the table is in position this close to its target [rad]: far above the
// float32 register's 5e-7 rad, far below the half turn a stale status would show.
constexpr double kAtTargetRad = 1e-3;

using trial_detail::AlignmentPipeline;
using trial_detail::coarseWhileRotating;
using trial_detail::filterParameters;
using trial_detail::rotates;

void validate(const TrialSettings& s) {
  auto positive = [](double v, const char* name) {
    if (!(v > 0.0) || !std::isfinite(v))
      throw std::invalid_argument(std::string("trial settings: ") + name + " must be > 0");
  };
  positive(s.coarse_s, "coarse_s");
  positive(s.fine_s, "fine_s");
  positive(s.imu_timeout_s, "imu_timeout_s");
  positive(s.poll_interval_s, "poll_interval_s");
  positive(s.motion_timeout_s, "motion_timeout_s");
  if (!(s.settle_s >= 0.0)) throw std::invalid_argument("trial settings: settle_s must be >= 0");
  if (!(s.azimuth >= 0.0 && s.azimuth < units::kTwoPi))
    throw std::invalid_argument("trial settings: azimuth must be in [0, 2pi)");
  if (rotates(s.algorithm)) positive(std::abs(s.rotation_rate), "rotation_rate");
  if (s.algorithm == est::Algorithm::kTwoPosition && !(s.flip_duration_s > 0.0)) {
    throw std::invalid_argument("trial settings: flip_duration_s must be > 0");
  }
  if (s.algorithm == est::Algorithm::kTwoPosition && !(s.flip_time_s > 0.0 && s.flip_time_s < s.fine_s)) {
    throw std::invalid_argument("trial settings: flip_time_s must be in (0, fine_s)");
  }
}

hal::ImuIntegrity difference(const hal::ImuIntegrity& end, const hal::ImuIntegrity& start) {
  hal::ImuIntegrity d = end;  // max gap and jitter are kept as measured since the source opened
  d.frames -= start.frames;
  d.samples -= start.samples;
  d.dropped_samples -= start.dropped_samples;
  d.duplicated_samples -= start.duplicated_samples;
  d.out_of_order_samples -= start.out_of_order_samples;
  d.incomplete_samples -= start.incomplete_samples;
  d.crc_errors -= start.crc_errors;
  d.bad_dlc -= start.bad_dlc;
  d.rolling_counter_errors -= start.rolling_counter_errors;
  d.error_frames -= start.error_frames;
  d.unknown_frames -= start.unknown_frames;
  d.bad_lines -= start.bad_lines;
  d.provisional_samples -= start.provisional_samples;
  d.resyncs -= start.resyncs;
  d.bad_values -= start.bad_values;
  d.mixed_samples -= start.mixed_samples;
  d.counter_wrap_suspects -= start.counter_wrap_suspects;
  return d;
}

// How the procedure leaves a trial early: the cause, caught once in LiveTrial::run.
struct TrialFailure {
  StopCause cause;
};

// Ends the table's part of a trial on every way out of it, an exception included: stop (unless the
// trial ended at rest with nothing left to stop) and heartbeat off. A failed command cannot make
// the outcome worse, so it is kept as a message for the trial's events; the table's own watchdog
// is the backstop then.
class TableTeardown {
 public:
  TableTeardown(hal::Turntable& table, std::vector<std::string>& errors, const std::function<void(bool)>& leave)
      : table_(table), errors_(errors), leave_(leave) {}
  TableTeardown(const TableTeardown&) = delete;
  TableTeardown& operator=(const TableTeardown&) = delete;
  ~TableTeardown() {
    if (leave_) {
      // A shared table (several units): the last unit to leave stops it.
      try {
        leave_(!stop_);
      } catch (...) {
        // The shared table keeps its own errors; nothing of this unit's outcome depends on it.
      }
      return;
    }
    if (stop_) attempt("stop", [this] { table_.stop(); });
    if (heartbeat_) attempt("heartbeat off", [this] { table_.setHeartbeat(false); });
  }

  void heartbeatOn() {
    table_.setHeartbeat(true);
    heartbeat_ = true;
  }
  /// The trial ended normally with the table at rest: no stop on the way out.
  void stopped() { stop_ = false; }

 private:
  template <typename Command>
  void attempt(const char* what, Command command) noexcept {
    try {
      try {
        command();
      } catch (const std::exception& e) {
        errors_.push_back(std::string("teardown: ") + what + " failed: " + e.what());
      } catch (...) {
        errors_.push_back(std::string("teardown: ") + what + " failed: unknown exception");
      }
    } catch (const std::bad_alloc&) {
      // No memory for the message, in a destructor: the message is lost, the failure was handled.
    }
  }

  hal::Turntable& table_;
  std::vector<std::string>& errors_;
  const std::function<void(bool)>& leave_;
  bool stop_ = true;
  bool heartbeat_ = false;
};

class LiveTrial {
 public:
  LiveTrial(const TrialSettings& s, hal::Turntable& table, hal::ImuSource& imu, const TrialControl& control,
            int unit = 0)
      : s_(s), unit_(unit), table_(table), imu_(imu), control_(control), pipeline_(s), timing_(imu.sampleRate()) {}

  TrialResult run() {
    TrialResult r;
    integrity_start_ = imu_.integrity();
    const hal::ImuIntegrity& integrity_start = integrity_start_;
    std::vector<std::string> teardown_errors;
    {
      TableTeardown teardown(table_, teardown_errors, control_.leave);
      try {
        link_losses_start_ = table_.linkLosses();
        const hal::TurntableStatus st = table_.status();
        checkFault(st);
        teardown.heartbeatOn();
        // 1e-5 rad: float32 registers carry 360 deg to 5e-7 rad.
        const bool there = st.has(hal::status_bit::kInPosition) && !st.has(hal::status_bit::kMoving) &&
                           std::abs(est::wrapPi(st.position - s_.azimuth)) < 1e-5;
        if (s_.move_only_when_needed && there) {
          event("command", fmt::format("already in position at {:.3f} deg: no move", s_.azimuth * units::kDegPerRad));
        } else {
          table_.moveTo(s_.azimuth);
          event("command", fmt::format("move to {:.3f} deg", s_.azimuth * units::kDegPerRad));
        }
        loop();
        checkMissingSamples(true);
        // A rotating trial ends with a stop that must succeed (a failure fails the trial); one at
        // rest needs none.
        if (rotates(s_.algorithm)) table_.stop();
        teardown.stopped();
        pipeline_.finish(r);
        timingGate(r);
      } catch (const TrialFailure& f) {
        fail(r, f.cause);
      } catch (const hal::HalError& e) {
        // The IMU's errors were named at the read (readImu), so a HalError here is the table's.
        fail(r, stopCause(FailureKind::kTurntable, DeviceRole::kTurntable, e, e.what()));
      } catch (const std::exception& e) {
        fail(r, stopCause(FailureKind::kInternal, DeviceRole::kNone, std::string("internal error: ") + e.what()));
      } catch (...) {
        fail(r, stopCause(FailureKind::kInternal, DeviceRole::kNone, "internal error: unknown exception"));
      }
    }
    r.teardown_failures = static_cast<int>(teardown_errors.size());
    for (const std::string& e : teardown_errors) event("fault", e);
    r.gates = gates_;
    r.integrity = difference(imu_.integrity(), integrity_start);
    if (r.integrity.bad_lines + r.integrity.crc_errors + r.integrity.bad_dlc > 0) {
      // Dropped input may have been frames: say so with the result, not only in the counters.
      event("integrity", fmt::format("IMU input dropped: {} malformed transport line(s), {} CRC error(s), {} bad DLC",
                                     r.integrity.bad_lines, r.integrity.crc_errors, r.integrity.bad_dlc));
    }
    if (r.integrity.counter_wrap_suspects + r.integrity.mixed_samples + r.integrity.bad_values > 0) {
      // Samples the decoder could not vouch for (docs/imu-profiles.md "Decoding and counting").
      event("integrity",
            fmt::format("IMU samples in doubt: {} gap(s) in which the sample counter may have wrapped, {} mixed "
                        "sample(s) and {} with values that are not finite dropped",
                        r.integrity.counter_wrap_suspects, r.integrity.mixed_samples, r.integrity.bad_values));
    }
    r.imu_start_t = first_t_;
    r.imu_end_t = last_t_;
    if (s_.record_raw) r.raw = std::move(raw_);
    r.unit = unit_;
    return r;
  }

 private:
  enum class Phase { kMove, kSettle, kSpinUp, kAlign, kDone };

  void event(const std::string& kind, const std::string& message) {
    if (control_.event) control_.event(kind, message);
  }

  static void fail(TrialResult& r, StopCause cause) {
    r.status = cause.kind == FailureKind::kAborted ? RunStatus::kAborted : RunStatus::kFailed;
    r.cause = std::move(cause);
  }

  static TrialFailure failure(FailureKind kind, DeviceRole device, std::string detail, std::string action = {}) {
    return TrialFailure{stopCause(kind, device, std::move(detail), std::move(action))};
  }
  TrialFailure aborted() const {
    return TrialFailure{abortCause(control_.abort_signal ? control_.abort_signal->load() : 0)};
  }

  /// An IMU read whose device errors are named as the IMU's.
  hal::ReadStatus readImu(est::ImuSample& sample, double timeout_s) {
    try {
      return imu_.read(sample, timeout_s);
    } catch (const hal::HalError& e) {
      throw TrialFailure{stopCause(FailureKind::kImu, DeviceRole::kImu, e, std::string("IMU: ") + e.what())};
    }
  }

  void checkFault(const hal::TurntableStatus& st) {
    if (st.has(hal::status_bit::kEstop) || st.fault == hal::TurntableFault::kEmergencyStop) {
      throw failure(FailureKind::kEmergencyStop, DeviceRole::kTurntable, "turntable emergency stop is latched");
    }
    if (st.has(hal::status_bit::kFault) || st.fault != hal::TurntableFault::kNone) {
      TrialFailure f = failure(FailureKind::kTurntableFault, DeviceRole::kTurntable,
                               std::string("turntable fault: ") + hal::toString(st.fault) + " (code " +
                                   std::to_string(static_cast<int>(st.fault)) + ")");
      f.cause.fault = st.fault;
      throw f;
    }
  }

  // The stream's losses so far against the plan's limit: checked at every status poll (at least
  // every poll_interval_s of IMU time) and once more at the end of the trial.
  void checkMissingSamples(bool final_check) {
    const std::uint64_t lost = imu_.integrity().dropped_samples - integrity_start_.dropped_samples;
    if (lost <= s_.max_missing_samples && !final_check) return;
    GateResult g{"missing-samples", lost <= s_.max_missing_samples, static_cast<double>(lost),
                 static_cast<double>(s_.max_missing_samples),
                 std::to_string(lost) + " samples lost from the IMU stream (limit " +
                     std::to_string(s_.max_missing_samples) + ", gates.max_missing_samples)"};
    gates_.push_back(g);
    event("gate", g.name + (g.passed ? " passed: " : " FAILED: ") + g.detail);
    if (!g.passed)
      throw failure(FailureKind::kSamplesLost, DeviceRole::kImu, "gate " + g.name + " failed: " + g.detail, g.name);
  }

  void poll(std::uint64_t last_read_seq) {
    checkMissingSamples(false);
    const double request_t = imu_.hostNow();
    const hal::TurntableStatus st = table_.status();
    const double response_t = imu_.hostNow();
    if (table_.linkLosses() != link_losses_start_) {
      throw failure(FailureKind::kTurntableLinkLost, DeviceRole::kTurntable,
                    fmt::format("turntable link lost and re-established during the trial (at t = {:.2f} s)", last_t_));
    }
    last_poll_t_ = last_t_;
    std::uint64_t at = last_read_seq;
    placePoll(st, request_t, response_t, last_read_seq, at);
    checkFault(st);
    // The first observation counts: the phase changes after the sample the condition was seen at.
    if (!condition_seq_ && phase_ == Phase::kMove && st.has(hal::status_bit::kInPosition) &&
        !st.has(hal::status_bit::kMoving)) {
      condition_seq_ = at;
    }
    if (!condition_seq_ && phase_ == Phase::kSpinUp && st.has(hal::status_bit::kAtRate)) condition_seq_ = at;
    // A spin-up or the flip during alignment: dense latches until the table is steady again, so
    // the interpolated angle follows the acceleration. Steady is the state the command asked for:
    // at rate after a run, in position at the flip's target after a move. The first poll after
    // the command may still show the table at rest in position (the controller read it before
    // the command took effect); taken as steady, it ended the dense polls at once and the spin-up
    // was interpolated over one 2-s gap.
    if (motion_pending_ && (spinning_ ? st.has(hal::status_bit::kAtRate)
                                      : st.has(hal::status_bit::kInPosition) && !st.has(hal::status_bit::kMoving) &&
                                            std::abs(est::wrapPi(st.position - motion_target_)) < kAtTargetRad)) {
      motion_pending_ = false;
    }
    last_status_ = st;
  }

  // The latch where the table has one; else the poll at its round trip's middle on the IMU's
  // clock (a live IMU's samples carry host times), during steady rotation at the line fit's angle
  // there; else, for a replayed log, on the last sample.
  void placePoll(const hal::TurntableStatus& st, double request_t, double response_t, std::uint64_t last_read_seq,
                 std::uint64_t& at) {
    const bool steady_rotation = phase_ == Phase::kAlign && spinning_ && !motion_pending_;
    if (st.latch && s_.use_sync_latch) {
      tracker_.addLatch(st.latch->sync_counter, st.latch->position);
      at = tracker_.latestLatchSeq().value_or(last_read_seq);
      timing_.addPoll(request_t, response_t, "latch", st.position, steady_rotation, last_read_seq);
    } else if (s_.use_sync_latch && s_.place_polls_on_imu_clock && timing_.canPlace()) {
      const double placed = timing_.placePoll(request_t, response_t);
      tracker_.addTimedPoll(
          placed, timing_.addPoll(request_t, response_t, "timed", st.position, steady_rotation, last_read_seq));
      at = tracker_.latestLatchSeq().value_or(last_read_seq);
    } else {
      tracker_.addPoll(last_read_seq, st.position);
      // A live IMU's first poll comes before its first sample, at rest: no method to speak of.
      timing_.addPoll(request_t, response_t, sampled_ ? "last-sample" : "", st.position, steady_rotation,
                      last_read_seq);
    }
  }

  // The timing's heading cost against the trial's predicted σ (TrialSettings::max_timing_share).
  void timingGate(TrialResult& r) {
    r.timing = timing_.record(rotates(s_.algorithm) ? s_.rotation_rate : 0.0);
    if (!(s_.max_timing_share > 0.0) || r.timing.method == "latch") return;
    const double predicted = predictedHeadingSigma(s_);
    const double limit = s_.max_timing_share * predicted;
    GateResult g{"timing", r.timing.heading_cost_rad <= limit, r.timing.heading_cost_rad * units::kDegPerRad,
                 limit * units::kDegPerRad,
                 fmt::format("the table angle's timing ({}, poll round trip {:.1f} ms median, {:.1f} ms jitter) may "
                             "cost {:.4f} deg of heading, {:.0f} % of the predicted sigma {:.4f} deg (limit {:.0f} %, "
                             "gates.max_timing_share)",
                             r.timing.method, r.timing.poll_rtt_median_s * 1e3, r.timing.poll_rtt_jitter_s * 1e3,
                             r.timing.heading_cost_rad * units::kDegPerRad,
                             predicted > 0.0 ? 100.0 * r.timing.heading_cost_rad / predicted : 0.0,
                             predicted * units::kDegPerRad, 100.0 * s_.max_timing_share)};
    gates_.push_back(g);
    event("gate", g.name + (g.passed ? " passed: " : " FAILED: ") + g.detail);
    if (!g.passed)
      throw failure(FailureKind::kGate, DeviceRole::kNone, "gate " + g.name + " failed: " + g.detail, g.name);
  }

  void loop() {
    est::ImuSample sample;
    bool first = true;
    poll(0);
    while (phase_ != Phase::kDone) {
      if (control_.abort && control_.abort->load(std::memory_order_relaxed)) {
        throw aborted();
      }
      const hal::ReadStatus rs = readSample(sample);
      if (rs == hal::ReadStatus::kTimeout) {
        throw failure(FailureKind::kImuSilent, DeviceRole::kImu,
                      fmt::format("IMU silent for {:.1f} s (last sample at t = {:.2f} s)", s_.imu_timeout_s, last_t_),
                      "read");
      }
      if (rs == hal::ReadStatus::kEndOfStream) {
        throw failure(
            FailureKind::kImuEnded, DeviceRole::kImu,
            fmt::format("IMU stream ended after {:.2f} s of samples (the trial needs {:.0f} s after the move)",
                        first ? 0.0 : last_t_ - first_t_, s_.settle_s + s_.coarse_s + s_.fine_s));
      }
      if (first) {
        first = false;
        first_t_ = sample.t - sample.dt;
        phase_start_t_ = first_t_;
        last_poll_t_ = first_t_;
      }
      last_t_ = sample.t;
      sampled_ = true;
      if (const std::optional<std::string> resync = timing_.addSample(sample)) event("imu-clock", *resync);
      tracker_.push(sample);
      const std::optional<std::uint64_t> covered = tracker_.latestLatchSeq();
      const bool uncovered = !covered || *covered < sample.seq;
      // Latches a quarter turn apart at most, so unwrapping between them stays unambiguous.
      const double quarter_turn_s =
          rotates(s_.algorithm) ? 0.5 * units::kPi / std::abs(s_.rotation_rate) : kSteadyPollGapS;
      const bool steady = phase_ == Phase::kAlign && !motion_pending_;
      const double gap = steady ? std::min(kSteadyPollGapS, quarter_turn_s) : kWaitPollGapS;
      // 1e-9: sample times are multiples of 1/rate, and 0.1 s must mean 10 samples, not 11.
      if ((uncovered && sample.t - last_poll_t_ >= gap - 1e-9) || sample.t - last_poll_t_ >= s_.poll_interval_s) {
        poll(sample.seq);
      }
      est::ImuSample ready;
      while (phase_ != Phase::kDone && tracker_.pop(ready)) process(ready);
    }
  }

  bool abortRequested() const { return control_.abort && control_.abort->load(std::memory_order_relaxed); }

  /// imu_.read with the trial's silence timeout, in slices so an abort is seen within one slice
  /// while the IMU is silent (a timeout of many seconds must not delay Ctrl-C).
  hal::ReadStatus readSample(est::ImuSample& sample) {
    constexpr double kAbortSliceS = 0.2;
    double waited = 0.0;
    while (true) {
      const double slice = std::min(kAbortSliceS, s_.imu_timeout_s - waited);
      const hal::ReadStatus rs = readImu(sample, slice);
      if (rs != hal::ReadStatus::kTimeout) return rs;
      waited += slice;
      if (waited >= s_.imu_timeout_s - 1e-9) return rs;
      if (abortRequested()) throw aborted();
    }
  }

  void process(const est::ImuSample& s) {
    if (s_.record_raw) raw_.push_back(s);
    if (control_.live) live(s);
    switch (phase_) {
      case Phase::kMove:
        if (condition_seq_ && s.seq > *condition_seq_) {
          condition_seq_.reset();
          phase_ = Phase::kSettle;
          phase_start_t_ = s.t - s.dt;
          event("phase", fmt::format("in position at {:.3f} deg after {:.1f} s", s.table_angle * units::kDegPerRad,
                                     s.t - first_t_));
          settle(s);
        } else if (s.t - phase_start_t_ > s_.motion_timeout_s) {
          throw failure(FailureKind::kMotionTimeout, DeviceRole::kTurntable,
                        fmt::format("turntable did not reach {:.3f} deg within {:.0f} s (at {:.3f} deg)",
                                    s_.azimuth * units::kDegPerRad, s_.motion_timeout_s,
                                    est::wrapTwoPi(s.table_angle) * units::kDegPerRad),
                        "move");
        }
        break;
      case Phase::kSettle:
        settle(s);
        break;
      case Phase::kSpinUp:
        if (condition_seq_ && s.seq > *condition_seq_) {
          condition_seq_.reset();
          phase_ = Phase::kAlign;
          event("phase", fmt::format("at rate {:.3f} deg/s", s_.rotation_rate * units::kDegPerRad));
          align(s);
        } else if (s.t - phase_start_t_ > s_.motion_timeout_s) {
          throw failure(FailureKind::kMotionTimeout, DeviceRole::kTurntable,
                        fmt::format("turntable did not reach {:.3f} deg/s within {:.0f} s",
                                    s_.rotation_rate * units::kDegPerRad, s_.motion_timeout_s),
                        "run");
        }
        break;
      case Phase::kAlign:
        align(s);
        break;
      case Phase::kDone:
        break;
    }
  }

  void live(const est::ImuSample& s) {
    LiveSample l;
    l.t_s = s.t - first_t_;
    switch (phase_) {
      case Phase::kMove:
        l.phase = "move";
        break;
      case Phase::kSettle:
        l.phase = "settle";
        break;
      case Phase::kSpinUp:
        l.phase = "spin-up";
        break;
      case Phase::kAlign:
        l.phase = pipeline_.inFine() ? "fine" : "coarse";
        break;
      case Phase::kDone:
        l.phase = "done";
        break;
    }
    l.unit = unit_;
    l.gyro_rate = s.dtheta / s.dt;
    l.specific_force = s.dv / s.dt;
    l.table_angle = s.table_angle;
    if (pipeline_.inFine()) {
      l.has_estimate = true;
      l.fine_t_s = pipeline_.fineElapsed();
      l.table_heading = pipeline_.tableHeading();
      l.heading_sigma = pipeline_.headingSigma();
    }
    control_.live(l);
  }

  void settle(const est::ImuSample& s) {
    ++settle_n_;
    settle_dtheta_sum_ += s.dtheta;
    settle_dtheta_sq_ += s.dtheta.cwiseAbs2();
    settle_dv_sum_ += s.dv;
    settle_dt_ = s.dt;
    if (s.t - phase_start_t_ < s_.settle_s - 1e-9 || settle_n_ < 2) return;
    runGates();
    if (coarseWhileRotating(s_)) {
      table_.runAtRate(s_.rotation_rate);
      spinning_ = true;
      event("command", fmt::format("run at {:.3f} deg/s", s_.rotation_rate * units::kDegPerRad));
      phase_ = Phase::kSpinUp;
      phase_start_t_ = s.t;
    } else {
      phase_ = Phase::kAlign;
    }
  }

  void runGates() {
    const double n = static_cast<double>(settle_n_);
    GateResult settle{"settle", true, s_.settle_s, s_.settle_s,
                      fmt::format("{:.1f} s at rest in position", s_.settle_s)};
    gates_.push_back(settle);
    const Eigen::Vector3d f = settle_dv_sum_ / (n * settle_dt_);
    const double tilt = std::atan2(std::hypot(f.x(), f.y()), -f.z());
    GateResult tilt_gate{
        "tilt", tilt <= s_.max_tilt, tilt * units::kDegPerRad, s_.max_tilt * units::kDegPerRad,
        fmt::format("tilt {:.3f} deg (limit {:.3f} deg)", tilt * units::kDegPerRad, s_.max_tilt * units::kDegPerRad)};
    gates_.push_back(tilt_gate);
    const double expected = s_.params.imu.gyro.arw * std::sqrt(settle_dt_);
    const Eigen::Vector3d mean = settle_dtheta_sum_ / n;
    const Eigen::Vector3d var = ((settle_dtheta_sq_ / n - mean.cwiseAbs2()) * n / (n - 1.0)).cwiseMax(0.0);
    const double measured = std::sqrt(var.maxCoeff());
    GateResult noise{"gyro-noise", true, 0.0, s_.noise_ratio_max, ""};
    if (expected > 0.0) {
      noise.value = measured / expected;
      noise.passed = noise.value <= s_.noise_ratio_max;
      noise.detail = fmt::format("gyro noise {:.3g} rad per sample is {:.2f} x the model ARW (limit {:.2f})", measured,
                                 noise.value, s_.noise_ratio_max);
    } else {
      noise.detail = "model ARW is zero: gate not applicable";
    }
    gates_.push_back(noise);
    for (const GateResult& g : gates_) {
      event("gate", g.name + (g.passed ? " passed: " : " FAILED: ") + g.detail);
      if (!g.passed)
        throw failure(FailureKind::kGate, DeviceRole::kNone, "gate " + g.name + " failed: " + g.detail, g.name);
    }
  }

  void align(const est::ImuSample& s) {
    const bool was_fine = pipeline_.inFine();
    pipeline_.add(s);
    if (!was_fine && pipeline_.inFine() && pipeline_.prior().no_information) {
      // The fine filter then starts from a heading spread over the whole circle, where its
      // linearisation does not hold: the trial's numbers are not to be read as north found.
      const HeadingPrior& p = pipeline_.prior();
      const std::string why =
          p.from_coarse
              ? fmt::format("capped at {:.1f} deg (pi/sqrt(3)): this {:.0f}-s coarse alignment predicts {:.0f} deg",
                            p.sigma * units::kDegPerRad, p.coarse_s, p.coarse_sigma * units::kDegPerRad)
              : fmt::format("given as {:.1f} deg, at or above pi/sqrt(3)", p.sigma * units::kDegPerRad);
      event("prior", "heading prior " + why + ", so the fine filter starts knowing nothing of north");
    }
    if (rotates(s_.algorithm) && !spinning_ && pipeline_.inFine()) {
      // Coarse alignment was at rest: the rotation starts with fine alignment.
      spinning_ = true;
      table_.runAtRate(s_.rotation_rate);
      motion_pending_ = true;
      event("command", fmt::format("run at {:.3f} deg/s", s_.rotation_rate * units::kDegPerRad));
    }
    if (s_.algorithm == est::Algorithm::kTwoPosition && !flipped_ && pipeline_.inFine() &&
        pipeline_.fineElapsed() >= s_.flip_time_s - 1e-9) {
      flipped_ = true;
      flip_command_fine_t_ = pipeline_.fineElapsed();
      const double target = est::wrapTwoPi(s_.azimuth + units::kPi);
      table_.moveTo(target);
      motion_pending_ = true;
      motion_target_ = target;
      event("command", fmt::format("flip: move to {:.3f} deg", target * units::kDegPerRad));
    }
    if (flipped_ && motion_pending_ && pipeline_.fineElapsed() - flip_command_fine_t_ > s_.flip_duration_s + 1e-9) {
      throw failure(FailureKind::kMotionTimeout, DeviceRole::kTurntable,
                    fmt::format("the flip did not end within {:.1f} s of its command (two_position.flip_duration_s; at "
                                "{:.3f} deg)",
                                s_.flip_duration_s, est::wrapTwoPi(s.table_angle) * units::kDegPerRad),
                    "flip");
    }
    if (control_.progress && s.t >= next_progress_t_) {
      next_progress_t_ = s.t + 1.0;
      const double done = pipeline_.inFine() ? s_.coarse_s + pipeline_.fineElapsed() : pipeline_.coarseElapsed();
      control_.progress(done / (s_.coarse_s + s_.fine_s), pipeline_.inFine() ? "fine" : "coarse");
    }
    if (pipeline_.fineDone()) phase_ = Phase::kDone;
  }

  const TrialSettings& s_;
  int unit_ = 0;
  hal::Turntable& table_;
  hal::ImuSource& imu_;
  const TrialControl& control_;
  AlignmentPipeline pipeline_;
  TableAngleTracker tracker_;
  trial_detail::TrialTiming timing_;
  bool sampled_ = false;  // a sample has been read
  Phase phase_ = Phase::kMove;
  std::optional<std::uint64_t> condition_seq_;
  hal::TurntableStatus last_status_;
  bool flipped_ = false;
  bool spinning_ = false;
  bool motion_pending_ = false;
  double motion_target_ = 0.0;  // a move's target [rad], for motion_pending_
  std::uint64_t link_losses_start_ = 0;
  hal::ImuIntegrity integrity_start_;
  double flip_command_fine_t_ = 0.0;
  double first_t_ = 0.0;
  double last_t_ = 0.0;
  double last_poll_t_ = 0.0;
  double phase_start_t_ = 0.0;
  double next_progress_t_ = 0.0;
  std::size_t settle_n_ = 0;
  double settle_dt_ = 0.01;
  Eigen::Vector3d settle_dtheta_sum_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d settle_dtheta_sq_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d settle_dv_sum_ = Eigen::Vector3d::Zero();
  std::vector<GateResult> gates_;
  std::vector<est::ImuSample> raw_;
};

}  // namespace

const char* toString(RunStatus status) {
  static constexpr EnumNames<RunStatus, 3> kNames = {
      {{RunStatus::kFinished, "finished"}, {RunStatus::kFailed, "failed"}, {RunStatus::kAborted, "aborted"}}};
  static_assert(namesAreUnique(kNames));
  return nameOf(kNames, status).data();
}

TrialResult runTrial(const TrialSettings& settings, hal::Turntable& table, hal::ImuSource& imu,
                     const TrialControl& control) {
  validate(settings);
  LiveTrial trial(settings, table, imu, control);
  return trial.run();
}

std::vector<TrialResult> runUnitsTrial(std::vector<UnitTrial>& units, hal::Turntable& table,
                                       const UnitsTrialOptions& options) {
  for (const UnitTrial& u : units) validate(u.settings);
  return trial_detail::runSharedTable(units, table, options, [](UnitTrial& u, hal::Turntable& unit_table) {
    LiveTrial trial(u.settings, unit_table, *u.imu, u.control, u.unit);
    return trial.run();
  });
}

TrialResult reprocessTrial(const TrialSettings& settings, const std::vector<est::ImuSample>& raw,
                           std::uint64_t coarse_start_seq) {
  validate(settings);
  TrialResult r;
  AlignmentPipeline pipeline(settings);
  bool rotated = false;
  for (const est::ImuSample& s : raw) {
    if (s.seq < coarse_start_seq) continue;
    if (pipeline.inFine() && std::abs(s.table_angle - raw.front().table_angle) > 0.5 * units::kPi) rotated = true;
    pipeline.add(s);
    if (pipeline.fineDone()) break;
  }
  if (!pipeline.fineDone()) {
    r.status = RunStatus::kFailed;
    r.cause =
        stopCause(FailureKind::kRecordUnusable, DeviceRole::kStore,
                  fmt::format("raw record too short: coarse {:.0f} s + fine {:.0f} s needed after the coarse start",
                              settings.coarse_s, settings.fine_s));
    return r;
  }
  if (rotates(settings.algorithm) && !rotated) {
    r.status = RunStatus::kFailed;
    r.cause = stopCause(FailureKind::kRecordUnusable, DeviceRole::kStore,
                        "the record was taken at rest; this algorithm needs a rotating record");
    return r;
  }
  pipeline.finish(r);
  if (!raw.empty()) {
    r.imu_start_t = raw.front().t - raw.front().dt;
    r.imu_end_t = raw.back().t;
  }
  return r;
}

double predictedHeadingSigma(const TrialSettings& settings) {
  est::CovarianceOptions options;
  options.report_times = {settings.fine_s};
  const std::vector<est::CovariancePoint> points =
      est::analyzeCovariance(est::filterVariantOf(settings.algorithm), filterParameters(settings), options);
  return points.empty() ? 0.0 : points.back().true_heading_sigma;
}

double predictedHeadingSigma(const TrialSettings& settings, const TrialResult& trial) {
  // The prior the trial's filter started from: its coarse alignment began coarse_s before fine.
  est::Parameters params = filterParameters(settings, trial.fine_start_rrw_age_s - settings.coarse_s);
  params.schedule.gyro_rrw_age = trial.fine_start_rrw_age_s;
  est::CovarianceOptions options;
  options.report_times = {settings.fine_s};
  options.motion = trial.fine_motion;
  const std::vector<est::CovariancePoint> points =
      est::analyzeCovariance(est::filterVariantOf(settings.algorithm), params, options);
  const double sigma = points.empty() ? 0.0 : points.back().true_heading_sigma;
  return std::hypot(sigma, trial.timing.heading_cost_rad);
}

}  // namespace nf::bench
