// The table-motion model on its own: angle and rate of each profile, the flip's continuity, and
// the breakpoints an integrator splits at.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "nf/core/units.h"
#include "nf/estimation/alignment_filter.h"
#include "nf/estimation/table_motion.h"

namespace nf::est {
namespace {

TEST(TableMotion, FixedStaysAtItsStartAngle) {
  const TableMotion m = TableMotion::fixed(0.7);
  for (double t : {0.0, 1.0, 300.0, 1e4}) {
    EXPECT_EQ(m.angle(t), 0.7);
    EXPECT_EQ(m.rate(t), 0.0);
  }
  EXPECT_TRUE(m.breakpoints(0.0, 1e4).empty());
}

TEST(TableMotion, ContinuousTurnsAtItsRateWithoutWrapping) {
  const double rate = 10.0 * units::kRadPerDeg;
  const TableMotion m = TableMotion::continuous(rate, 0.5);
  EXPECT_DOUBLE_EQ(m.angle(0.0), 0.5);
  EXPECT_DOUBLE_EQ(m.angle(72.0), 0.5 + 4.0 * units::kPi);  // two turns, unwrapped
  EXPECT_EQ(m.rate(13.0), rate);
  EXPECT_TRUE(m.breakpoints(0.0, 100.0).empty());
  const TableMotion backwards = TableMotion::continuous(-rate);
  EXPECT_DOUBLE_EQ(backwards.angle(36.0), -2.0 * units::kPi);
}

TEST(TableMotion, TwoPositionFlipsHalfATurnAtConstantRateAndIsContinuous) {
  const TableMotion m = TableMotion::twoPosition(300.0, 18.0, 1.0);
  EXPECT_EQ(m.angle(0.0), 1.0);
  EXPECT_EQ(m.angle(300.0), 1.0);
  EXPECT_EQ(m.rate(299.9), 0.0);
  EXPECT_DOUBLE_EQ(m.rate(300.0), units::kPi / 18.0);
  EXPECT_DOUBLE_EQ(m.angle(309.0), 1.0 + 0.5 * units::kPi);
  EXPECT_DOUBLE_EQ(m.angle(318.0), 1.0 + units::kPi);
  EXPECT_EQ(m.rate(318.0), 0.0);
  EXPECT_DOUBLE_EQ(m.angle(1000.0), 1.0 + units::kPi);
  // No jump at either end of the flip.
  for (double tb : {300.0, 318.0}) EXPECT_NEAR(m.angle(tb - 1e-9), m.angle(tb + 1e-9), 1e-9);
  // The angle is the integral of the rate.
  double integral = 1.0;
  const double dt = 1e-3;
  for (double t = 0.0; t < 400.0 - 1e-12; t += dt) integral += m.rate(t + 0.5 * dt) * dt;
  EXPECT_NEAR(integral, m.angle(400.0), 1e-9);
}

TEST(TableMotion, BreakpointsAreTheFlipsEndsStrictlyInsideTheInterval) {
  const TableMotion m = TableMotion::twoPosition(300.0, 18.0);
  EXPECT_EQ(m.breakpoints(0.0, 1000.0), (std::vector<double>{300.0, 318.0}));
  EXPECT_EQ(m.breakpoints(299.0, 301.0), (std::vector<double>{300.0}));
  EXPECT_EQ(m.breakpoints(300.0, 310.0), std::vector<double>{});  // open interval
  EXPECT_EQ(m.breakpoints(310.0, 320.0), (std::vector<double>{318.0}));
  EXPECT_TRUE(m.breakpoints(320.0, 1000.0).empty());
}

TEST(TableMotion, EachAlgorithmGetsTheMotionItsFilterAssumes) {
  AlignmentSchedule schedule;
  schedule.rotation_rate = 0.2;
  schedule.flip_time = 100.0;
  schedule.flip_duration = 10.0;
  EXPECT_EQ(alignmentMotion(Algorithm::kFixed, schedule, 0.3).profile, TableProfile::kStatic);
  const TableMotion two = alignmentMotion(Algorithm::kTwoPosition, schedule, 0.3);
  EXPECT_EQ(two.profile, TableProfile::kTwoPosition);
  EXPECT_EQ(two.flip_time, 100.0);
  EXPECT_EQ(two.flip_duration, 10.0);
  EXPECT_EQ(two.start_angle, 0.3);
  for (Algorithm a : {Algorithm::kContinuous, Algorithm::kContinuousExt}) {
    const TableMotion c = alignmentMotion(a, schedule, 0.3);
    EXPECT_EQ(c.profile, TableProfile::kContinuous);
    EXPECT_EQ(c.rotation_rate, 0.2);
  }
}

}  // namespace
}  // namespace nf::est
