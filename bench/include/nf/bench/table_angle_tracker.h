#pragma once
// Puts the turntable's angle on IMU time. The IMU frames carry no table angle, and a status poll
// reaches the bench with a latency that, at 10 deg/s, is worth more heading error than the best
// algorithm's whole budget. So the table controller latches its encoder on every IMU sync pulse
// (hal::SyncLatch: the position at the end of IMU sample `sync_counter`), and this tracker holds
// samples back until a latch at or after them has been polled, then interpolates between latches.
// Between latches the angle is taken linear: exact at rest and at constant rate, which are the
// only phases where the filters use the angle to more than telescoping sums (the final heading
// and the turn boundaries of continuous-ext).
//
// Without latch registers (a profile that maps none) a poll is placed where the IMU's clock puts
// the middle of its round trip (addTimedPoll, a fractional sample position: docs/bench.md "Timing
// without a latch"); a replayed log, which has no host times, puts it on the last sample read
// before the poll (addPoll): usable at rest, biased by the poll latency while rotating.
#include <cstdint>
#include <deque>
#include <optional>

#include "nf/estimation/imu_sample.h"

namespace nf::bench {

class TableAngleTracker {
 public:
  /// A latch read from the table: position [rad, in [0, 2π)] at the end of the IMU sample whose
  /// counter is `sync_counter` (mod 2^32).
  void addLatch(std::uint32_t sync_counter, double position);
  /// A poll without latch: position [rad] observed after sample `last_read_seq` was read.
  void addPoll(std::uint64_t last_read_seq, double position);
  /// A poll placed on IMU time: position [rad] at sample position `at` (seq k ends at k; fractional).
  void addTimedPoll(double at, double position);

  void push(const est::ImuSample& sample);
  /// The next sample whose angle is known (table_angle set, unwrapped), in order.
  bool pop(est::ImuSample& sample);
  std::size_t pending() const { return pending_.size(); }
  /// Seq of the newest latch point, if any.
  std::optional<std::uint64_t> latestLatchSeq() const;
  /// Unwrapped angle of the newest latch point [rad].
  double latestAngle() const { return points_.empty() ? 0.0 : points_.back().angle; }

 private:
  struct Point {
    double at = 0.0;     // sample position: seq k ends at k
    double angle = 0.0;  // unwrapped
  };
  void addPoint(double at, double position);
  std::uint64_t extendCounter(std::uint32_t counter) const;

  std::deque<est::ImuSample> pending_;
  std::deque<Point> points_;  // increasing seq; the front brackets the oldest pending sample
  std::uint64_t last_pushed_seq_ = 0;
  bool pushed_any_ = false;
};

}  // namespace nf::bench
