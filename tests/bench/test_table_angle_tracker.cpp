// Latch interpolation against closed-form table motion.
#include <gtest/gtest.h>

#include <cmath>

#include "nf/bench/table_angle_tracker.h"
#include "nf/estimation/rotation.h"

namespace nf::bench {
namespace {

est::ImuSample sampleAt(std::uint64_t seq) {
  est::ImuSample s;
  s.seq = seq;
  s.t = (seq + 1) * 0.01;
  s.dt = 0.01;
  return s;
}

TEST(TableAngleTracker, TimedPollsAtFractionalSamplePositionsInterpolateExactlyAtConstantRate) {
  // 0.2 rad/s at 100 Hz: 0.002 rad a sample. Polls placed between samples (their round trip's
  // middle on the IMU clock) at 10.5 and 30.25.
  TableAngleTracker tracker;
  const auto angle = [](double at) { return 1.0 + 0.002 * at; };
  tracker.addTimedPoll(10.5, angle(10.5));
  tracker.addTimedPoll(30.25, angle(30.25));
  for (std::uint64_t k = 11; k <= 31; ++k) tracker.push(sampleAt(k));
  est::ImuSample s;
  for (std::uint64_t k = 11; k <= 30; ++k) {
    ASSERT_TRUE(tracker.pop(s));
    EXPECT_NEAR(s.table_angle, angle(static_cast<double>(k)), 1e-12) << k;
  }
  EXPECT_FALSE(tracker.pop(s));  // sample 31 waits for a poll after it
  EXPECT_EQ(tracker.latestLatchSeq(), 30u);
}

TEST(TableAngleTracker, InterpolatesExactlyAtConstantRateAcrossTheZeroCrossing) {
  TableAngleTracker tracker;
  const double rate_per_sample = 0.0017;  // rad per sample, about 10 deg/s
  const double start = 6.2;               // just below 2π: the positions wrap at once
  auto angle = [&](std::uint64_t seq) { return start + rate_per_sample * static_cast<double>(seq); };
  std::uint64_t next_pop = 0;
  double previous = 0.0;
  for (std::uint64_t seq = 0; seq < 5000; ++seq) {
    tracker.push(sampleAt(seq));
    if (seq % 37 == 0) tracker.addLatch(static_cast<std::uint32_t>(seq + 60), est::wrapTwoPi(angle(seq + 60)));
    est::ImuSample out;
    while (tracker.pop(out)) {
      ASSERT_EQ(out.seq, next_pop++);
      if (out.seq < 60) continue;
      // The first latch fixes the branch (it was already wrapped); after it the angle is continuous.
      ASSERT_NEAR(est::wrapPi(out.table_angle - angle(out.seq)), 0.0, 1e-9) << out.seq;
      if (out.seq > 60) {
        ASSERT_NEAR(out.table_angle - previous, rate_per_sample, 1e-9) << out.seq;
      }
      previous = out.table_angle;
    }
  }
  EXPECT_GT(next_pop, 4900u);
}

TEST(TableAngleTracker, HoldsSamplesUntilALatchCoversThem) {
  TableAngleTracker tracker;
  tracker.push(sampleAt(10));
  est::ImuSample out;
  EXPECT_FALSE(tracker.pop(out));  // no latch yet
  tracker.addLatch(9, 1.0);
  EXPECT_FALSE(tracker.pop(out));  // latch older than the sample
  tracker.addLatch(12, 1.3);
  ASSERT_TRUE(tracker.pop(out));
  EXPECT_NEAR(out.table_angle, 1.0 + 0.3 / 3.0, 1e-12);
  EXPECT_EQ(tracker.pending(), 0u);
}

TEST(TableAngleTracker, StaleAndRepeatedLatchesAreIgnored) {
  TableAngleTracker tracker;
  tracker.addLatch(100, 2.0);
  tracker.addLatch(100, 2.0);
  tracker.addLatch(50, 5.0);  // a late reply from an earlier poll
  tracker.addLatch(200, 3.0);
  tracker.push(sampleAt(150));
  est::ImuSample out;
  ASSERT_TRUE(tracker.pop(out));
  EXPECT_NEAR(out.table_angle, 2.5, 1e-12);
}

TEST(TableAngleTracker, ExtendsTheThirtyTwoBitCounterAcrossItsWrap) {
  TableAngleTracker tracker;
  const std::uint64_t base = (1ull << 32) - 5;
  tracker.push(sampleAt(base));
  tracker.addLatch(static_cast<std::uint32_t>(base), 1.0);
  tracker.push(sampleAt(base + 10));
  tracker.addLatch(static_cast<std::uint32_t>(base + 20), 1.2);  // counter wrapped to 15
  est::ImuSample out;
  ASSERT_TRUE(tracker.pop(out));
  EXPECT_EQ(out.seq, base);
  ASSERT_TRUE(tracker.pop(out));
  EXPECT_EQ(out.seq, base + 10);
  EXPECT_NEAR(out.table_angle, 1.1, 1e-12);
}

TEST(TableAngleTracker, WithoutLatchThePollIsPutOnTheLastReadSample) {
  TableAngleTracker tracker;
  tracker.push(sampleAt(0));
  tracker.addPoll(0, 0.5);
  tracker.push(sampleAt(1));
  tracker.push(sampleAt(2));
  tracker.addPoll(2, 0.7);
  est::ImuSample out;
  ASSERT_TRUE(tracker.pop(out));
  EXPECT_DOUBLE_EQ(out.table_angle, 0.5);
  ASSERT_TRUE(tracker.pop(out));
  EXPECT_NEAR(out.table_angle, 0.6, 1e-12);
  ASSERT_TRUE(tracker.pop(out));
  EXPECT_NEAR(out.table_angle, 0.7, 1e-12);
}

}  // namespace
}  // namespace nf::bench
