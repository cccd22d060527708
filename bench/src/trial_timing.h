#pragma once
// A trial's timing without a latch (docs/bench.md "Timing without a latch"): the IMU's clock
// estimated from the samples' receive times, each status poll placed at its round trip's middle
// on that clock, and the figures of TimingRecord. Private to bench/src (trial_procedure.cpp).
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "nf/bench/imu_clock.h"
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
  /// A poll's round trip and how its position was put on IMU time. `angle`: the unwrapped angle
  /// it gave; `steady_rotation`: the table turns at constant rate (the angle-on-time model).
  /// `last_read_seq`: the sample a poll without placement was put on.
  void addPoll(double t0, double t1, const std::string& method, double angle, bool steady_rotation,
               std::uint64_t last_read_seq);
  TimingRecord record(double rotation_rate) const;

 private:
  ImuClockEstimator clock_;
  std::vector<double> rtt_s_;
  std::vector<double> steady_t_;
  std::vector<double> steady_angle_;
  double last_sample_delay_sum_ = 0.0;  // poll middle − host time of the sample it was put on
  std::uint64_t last_sample_polls_ = 0;
  std::string method_ = "latch";
};

}  // namespace nf::bench::trial_detail
