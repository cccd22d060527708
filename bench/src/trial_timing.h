#pragma once
// A trial's timing without a latch (docs/bench.md "Timing without a latch"): the IMU's clock
// estimated from the samples' receive times, each status poll placed at its round trip's middle
// on that clock, during steady rotation at the line fit's angle there (SteadyRotationFit), and
// the figures of TimingRecord. Private to bench/src (trial_procedure.cpp).
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "nf/bench/imu_clock.h"
#include "nf/bench/steady_rotation_fit.h"
#include "nf/bench/trial_procedure.h"
#include "nf/estimation/imu_sample.h"

namespace nf::bench::trial_detail {

class TrialTiming {
 public:
  explicit TrialTiming(double sample_rate) : clock_(sample_rate) {}

  /// Every sample read, in order: the IMU clock's estimate. Returns a resync event's message.
  std::optional<std::string> addSample(const est::ImuSample& s);
  /// Whether a poll can be placed on the IMU's clock: the samples carry host times.
  bool canPlace() const { return clock_.ready(); }
  /// The sample position (fractional seq) of a poll requested at t0 and answered at t1.
  double placePoll(double t0, double t1) const;
  /// A poll's round trip, the angle it read (`position` [rad], any turn) and how its position is
  /// put on IMU time (`method`); `steady_rotation`: the table turns at constant rate (the
  /// angle-on-time line). `last_read_seq`: the sample a poll without placement is put on. Returns
  /// the angle for the poll's point: for a "timed" poll during steady rotation the line fit's at
  /// its round trip's middle once three polls are in it, else `position`. A spike (a round trip
  /// above 3 × the median so far) stays out of the fit and gets the line's angle.
  double addPoll(double t0, double t1, const std::string& method, double position, bool steady_rotation,
                 std::uint64_t last_read_seq);
  TimingRecord record(double rotation_rate) const;

 private:
  ImuClockEstimator clock_;
  std::vector<double> rtt_s_;
  double fitCost(const SteadyRotationFit& fit) const;

  SteadyRotationFit fit_;        // the steady rotation under way
  SteadyRotationFit ended_fit_;  // the last one that ended
  double fit_last_angle_ = 0.0;  // the previous fitted poll's unwrapped angle
  double fit_rtt_sum_ = 0.0;     // the fitted polls' round trips, for the residual they explain
  double fit_rtt_sq_ = 0.0;
  std::uint64_t fit_rtt_n_ = 0;
  double last_sample_delay_sum_ = 0.0;  // poll middle − host time of the sample it was put on
  std::uint64_t last_sample_polls_ = 0;
  std::string method_ = "latch";
};

}  // namespace nf::bench::trial_detail
