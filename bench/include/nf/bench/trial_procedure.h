#pragma once
// One north-finding trial, through the hal/ interfaces only (docs/architecture.md "Data flow of one
// trial"): move to the azimuth, settle, pre-trial gates, coarse alignment, fine alignment with
// the turntable choreography the algorithm needs (at rest, the 180° flip, continuous rotation),
// result. The trial runs in IMU time: turntable commands go out when IMU time reaches their
// schedule point, and the table's angle is put on IMU time through its sync latch.
#include <atomic>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "nf/bench/stop_cause.h"
#include "nf/core/units.h"
#include "nf/estimation/algorithm.h"
#include "nf/estimation/imu_sample.h"
#include "nf/estimation/parameters.h"
#include "nf/estimation/table_motion.h"
#include "nf/hal/imu_source.h"
#include "nf/hal/turntable.h"

namespace nf::bench {

struct TrialSettings {
  est::Algorithm algorithm = est::Algorithm::kFixed;
  double azimuth = 0.0;        ///< table position of the trial [rad], [0, 2π)
  double settle_s = 2.0;       ///< IMU time at rest after in_position, before the gates
  double coarse_s = 144.0;     ///< coarse alignment (continuous: while rotating)
  double fine_s = 600.0;       ///< fine alignment
  double flip_time_s = 300.0;  ///< two-position: flip command, from the start of fine alignment
  /// two-position: time the flip may take from its command; the table turns at its own move
  /// limits, and a flip that has not ended by then fails the trial (and the ideal prediction,
  /// before any trial, assumes a flip of this length)
  double flip_duration_s = 18.0;
  double rotation_rate = 10.0 * units::kDegPerSecond;  ///< continuous [rad/s]
  /// The filters' model: error model, site, tuning; schedule is filled from the fields above.
  est::Parameters params = est::Parameters::reference();
  double max_tilt = 1.0 * units::kRadPerDeg;  ///< gate [rad]
  double noise_ratio_max = 2.0;               ///< gate: measured per-sample gyro noise / model ARW
  /// gate: samples the IMU stream may lose (gaps in its counter) over the trial; one more fails it
  std::uint64_t max_missing_samples = 0;
  /// gate: the timing's heading cost (TimingRecord::heading_cost_rad) may be at most this share of
  /// the trial's predicted σ; above it the trial is refused. 0 switches the gate off.
  double max_timing_share = 0.5;
  double converge_threshold = 0.1 * units::kRadPerDeg;  ///< [rad] for the time-to-converge figure
  /// Heading of the table's zero mark to score against (truth or surveyed); none: the runner
  /// scores later against the mean of trials.
  std::optional<double> reference_table_heading;
  double motion_timeout_s = 120.0;  ///< IMU time allowed for a move or a spin-up
  double imu_timeout_s = 2.0;       ///< wall time without a sample before the IMU counts as silent
  double poll_interval_s = 5.0;     ///< IMU time between status polls at the latest (fault detection)
  /// How long the IMU had been powered when its sample counter read zero [s]. A sample's time since
  /// power-on is this plus its counter time; at the start of fine alignment that is the age of the
  /// gyros' rate random walk (est::AlignmentSchedule::gyro_rrw_age). 0 for the simulated IMU,
  /// whose counter starts at power-on.
  double imu_warmup_s = 0.0;
  bool record_raw = true;
  bool record_east_gyro = true;  ///< equivalent east gyro series for the Allan curves
  /// Put the table angle on samples through the sync latch (when the table has one). Off for a
  /// replayed IMU log: the latch counts the pulses of a live IMU, not the log's samples, so the
  /// angle comes from the polls (exact at rest).
  bool use_sync_latch = true;
  /// Without a latch, place each poll at its round trip's middle on the estimated IMU clock
  /// (docs/bench.md "Timing without a latch"). Off: on the last sample read, as a replayed log
  /// does (the benchmarks' uncompensated column).
  bool place_polls_on_imu_clock = true;
  /// No move command when the table is already in position at the azimuth, so the trial starts
  /// with its first sample. For a replayed log: its data hold the recorded move already, and the
  /// live table's timing must not decide where the trial's phases begin (determinism).
  bool move_only_when_needed = false;
};

/// How the table angle was put on IMU time in a trial, and what that cost (docs/bench.md "Timing
/// without a latch"). Host times are the IMU source's clock (hal::ImuSource::hostNow).
struct TimingRecord {
  /// "latch" (the controller's latch registers), "timed" (polls at their round trip's middle on
  /// the estimated IMU clock) or "last-sample" (a poll put on the last sample read: a replayed log)
  std::string method = "latch";
  std::uint64_t polls = 0;
  double poll_rtt_median_s = 0.0;  ///< status poll round trip, request to response
  double poll_rtt_p99_s = 0.0;
  double poll_rtt_jitter_s = 0.0;  ///< standard deviation of the round trip
  std::uint64_t poll_spikes = 0;   ///< round trips above 3 × the median
  /// The IMU's clock against the host's, (IMU rate / host rate) - 1; NaN without host times.
  double imu_clock_rate_error = 0.0;
  std::uint64_t imu_clock_resyncs = 0;
  /// RMS residual of the table angle on time during steady rotation (a line through the polls'
  /// angles against their time) [rad]; 0 at rest or with fewer than 3 such polls.
  double angle_residual_rad = 0.0;
  /// The heading error the timing may cost [rad], 1σ: a latch costs nothing; timed polls, the
  /// rate times half the round trip's jitter; a poll on the last sample, the rate times the mean
  /// delay from that sample to the position (a bias).
  double heading_cost_rad = 0.0;
};

struct GateResult {
  std::string name;  ///< "settle", "tilt", "gyro-noise"
  bool passed = true;
  double value = 0.0;
  double limit = 0.0;
  std::string detail;  ///< one line with units
};

struct SeriesPoint {
  double t_s = 0.0;  ///< since the start of fine alignment
  double table_heading_deg = 0.0;
  double sigma_deg = 0.0;
};

enum class RunStatus { kFinished, kFailed, kAborted };
const char* toString(RunStatus status);

struct TrialResult {
  int unit = 0;  ///< the unit whose result it is (several units: docs/bench.md "Several units")
  RunStatus status = RunStatus::kFailed;
  /// Why it did not finish (kind kNone when it did); its detail is the one-line reason.
  StopCause cause;
  double table_heading = 0.0;                     ///< estimated heading of the table's zero mark [rad], (-π, π]
  double final_heading = 0.0;                     ///< estimated heading of the IMU at the trial azimuth [rad], [0, 2π)
  double heading_sigma = 0.0;                     ///< filter-reported 1σ [rad]
  std::optional<double> reference_table_heading;  ///< [rad]
  std::optional<double> heading_error;            ///< wrap(estimate − reference) [rad]
  std::optional<double> converge_time_s;          ///< first fine time after which |error| stays below the threshold
  std::vector<SeriesPoint> series;                ///< 1 Hz during fine alignment
  std::vector<est::ImuSample> raw;                ///< every sample of the trial, with table angles
  std::uint64_t fine_start_seq = 0;               ///< first sample of fine alignment (for reprocessing)
  std::uint64_t coarse_start_seq = 0;
  Eigen::Matrix3d coarse_c_b_n = Eigen::Matrix3d::Identity();  ///< coarse alignment result
  double fine_start_table_angle = 0.0;
  hal::ImuIntegrity integrity;  ///< counters over this trial
  std::vector<GateResult> gates;
  std::vector<double> east_rate_static;       ///< [P48] at rest (fixed trials) [rad/s]
  std::vector<double> east_rate_compensated;  ///< [P49] (rotating trials) [rad/s]
  double imu_start_t = 0.0;
  double imu_end_t = 0.0;
  /// Stop or heartbeat-off commands of the teardown that failed (the link was gone; the table's
  /// own watchdog stops it then). Each one is also reported as a "fault" event.
  int teardown_failures = 0;
  /// The table's angle over fine alignment as driven (time and angle from its start), and the
  /// gyros' rate-random-walk age at that start: what the trial's prediction is computed for.
  est::TableMotion fine_motion;
  double fine_start_rrw_age_s = 0.0;
  /// The fine filter's initial heading σ [rad]: the coarse alignment's predicted σ for this trial
  /// (bench::fineHeadingPrior, at the random walk's age at the coarse start).
  double fine_heading_prior = 0.0;
  TimingRecord timing;
};

/// One processed IMU sample as a live display wants it (the desktop app's live trial plots).
struct LiveSample {
  int unit = 0;                                              ///< whose IMU (0: the single unit)
  double t_s = 0.0;                                          ///< IMU time since the trial's first sample
  const char* phase = "";                                    ///< "move", "settle", "spin-up", "coarse", "fine"
  Eigen::Vector3d gyro_rate = Eigen::Vector3d::Zero();       ///< dθ/dt [rad/s]
  Eigen::Vector3d specific_force = Eigen::Vector3d::Zero();  ///< dv/dt [m/s²]
  double table_angle = 0.0;                                  ///< [rad], unwrapped
  bool has_estimate = false;                                 ///< fine alignment: the filter's current estimate
  double fine_t_s = 0.0;                                     ///< since the start of fine alignment
  double table_heading = 0.0;                                ///< [rad]
  double heading_sigma = 0.0;                                ///< [rad]
};

struct TrialControl {
  const std::atomic<bool>* abort = nullptr;        ///< set from any thread: stop the table, mark aborted
  const std::atomic<int>* abort_signal = nullptr;  ///< who set abort (RunOptions::abort_signal)
  /// Progress: fraction of the trial in [0, 1] and the phase name; called at most a few times per
  /// IMU second.
  std::function<void(double fraction, const char* phase)> progress;
  /// Device events worth keeping (kind: "command", "fault", "gate", ...).
  std::function<void(const std::string& kind, const std::string& message)> event;
  /// Every processed sample, in order, on the trial's thread (keep it cheap; copy and return).
  std::function<void(const LiveSample&)> live;
  /// Several units (runUnitsTrial): the table is shared, so the trial does not stop it or switch
  /// its heartbeat off on its way out; it calls this instead (`finished`: it ended normally).
  std::function<void(bool finished)> leave;
};

/// Runs one trial. Never throws once it has started: every failure, a device's or any other
/// exception, is a result with its kind and reason, and on every way out the table is sent stop
/// (unless the trial finished at rest) and the heartbeat is switched off. Throws
/// std::invalid_argument for bad settings, before anything is sent.
TrialResult runTrial(const TrialSettings& settings, hal::Turntable& table, hal::ImuSource& imu,
                     const TrialControl& control = {});

/// One unit of a multi-unit trial (runUnitsTrial).
struct UnitTrial {
  int unit = 0;  ///< the result's TrialResult::unit
  TrialSettings settings;
  hal::ImuSource* imu = nullptr;
  TrialControl control;  ///< its own; `leave` is runUnitsTrial's
};

struct UnitsTrialOptions {
  /// Every unit's n-th status poll is one request, made by the first unit to get there (the
  /// simulation's lockstep puts every unit's n-th poll at one sample); else each unit polls the
  /// table itself at its own IMU's time (real devices), one request at a time.
  bool share_polls = false;
  /// Called on the unit's thread when its trial has ended; it then reads its IMU only to keep its
  /// bus flowing until every unit has ended.
  std::function<void(int unit)> unit_done;
  /// Called on the unit's thread with its result as soon as its trial has ended (before the
  /// others'), so a display can show a unit that failed alone while the others go on.
  std::function<void(const TrialResult& result)> unit_ended;
};

/// Several units on one table (docs/bench.md "Several units"): every unit's trial runs on a thread
/// of its own, each with its own pipeline, gates and result, on the one motion. The table's m-th
/// command of the trial is sent once, by the first unit to reach it (the units' schedules are the
/// same: a unit whose command differs fails with an internal error). A unit that fails (its gate,
/// its IMU silent) leaves; the others go on. The table is stopped when no unit ended normally,
/// and its heartbeat switched off, once every unit has left. Results in `units` order.
std::vector<TrialResult> runUnitsTrial(std::vector<UnitTrial>& units, hal::Turntable& table,
                                       const UnitsTrialOptions& options = {});

/// Re-runs the fine alignment of a stored trial on its raw samples with another algorithm or
/// tuning (the coarse result and fine start are recomputed the same way from the raw data).
TrialResult reprocessTrial(const TrialSettings& settings, const std::vector<est::ImuSample>& raw,
                           std::uint64_t coarse_start_seq);

/// The predicted 1σ heading error (true error, docs/theory.md §7.4) of an algorithm after fine_s,
/// for the ideal schedule: the rotation or flip starting with fine alignment, the flip at the
/// plan's flip duration, the random walk starting at fine start. For planning, before any trial.
double predictedHeadingSigma(const TrialSettings& settings);
/// The same for the trial that ran: the table motion it drove (spin-up, flip, command latency) and
/// the rate random walk's age at its fine start, with the timing's cost (trial.timing) added in
/// quadrature.
double predictedHeadingSigma(const TrialSettings& settings, const TrialResult& trial);

}  // namespace nf::bench
