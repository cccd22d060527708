// The simulated table's motion against the closed forms of trapezoidal and triangular profiles.
#include <gtest/gtest.h>

#include <cmath>

#include "nf/core/units.h"
#include "nf/hal/sim/table_model.h"

namespace nf::hal::sim {
namespace {

constexpr double kDeg = 0.017453292519943295;

TableDynamics dynamics() {
  TableDynamics d;
  d.max_rate = 60.0 * kDeg;
  d.default_accel = 20.0 * kDeg;
  d.settle_time = 0.5;
  return d;
}

// Advance in 10 ms steps until `pred` holds; returns the time or -1.
template <typename Pred>
double runUntil(TableModel& table, Pred pred, double limit_s) {
  while (table.time() < limit_s) {
    table.advance(table.time() + 0.01);
    if (pred(table.state())) return table.time();
  }
  return -1.0;
}

TEST(TableModel, LongMoveIsTrapezoidalAndTakesDistanceOverRatePlusRateOverAccel) {
  TableModel table(dynamics(), 0.0);
  ASSERT_TRUE(table.commandMove(180.0 * kDeg));
  double peak_rate = 0.0;
  double max_alpha = 0.0;
  double arrived = -1.0;
  while (table.time() < 10.0) {
    table.advance(table.time() + 0.001);
    peak_rate = std::max(peak_rate, std::abs(table.rate()));
    max_alpha = std::max(max_alpha, table.alpha());
    if (arrived < 0.0 && table.rate() == 0.0 && std::abs(table.alpha() - 180.0 * kDeg) < 1e-9) arrived = table.time();
  }
  // d/v + v/a = 3 s + 3 s for 180° at 60°/s and 20°/s² (reaching the rate limit).
  EXPECT_NEAR(arrived, 6.0, 0.02);
  EXPECT_NEAR(peak_rate, 60.0 * kDeg, 1e-12);
  EXPECT_LT(max_alpha - 180.0 * kDeg, dynamics().in_position_window);
  EXPECT_TRUE(table.state().has(status_bit::kInPosition));
}

TEST(TableModel, ShortMoveIsTriangularAndInPositionWaitsForTheSettleTime) {
  TableModel table(dynamics(), 0.0);
  ASSERT_TRUE(table.commandMove(10.0 * kDeg));
  const double at_rest = runUntil(
      table, [](const TableState& s) { return s.rate == 0.0 && s.alpha > 0.1; }, 10.0);
  EXPECT_NEAR(at_rest, 2.0 * std::sqrt(10.0 / 20.0), 0.02);  // 2 sqrt(d/a)
  const double in_position = runUntil(
      table, [](const TableState& s) { return s.has(status_bit::kInPosition); }, 10.0);
  EXPECT_NEAR(in_position - at_rest, 0.5, 0.02);
}

TEST(TableModel, MoveTakesTheShorterWayRound) {
  TableModel table(dynamics(), 350.0 * kDeg);
  ASSERT_TRUE(table.commandMove(10.0 * kDeg));
  runUntil(
      table, [](const TableState& s) { return s.has(status_bit::kInPosition); }, 20.0);
  EXPECT_NEAR(table.alpha(), 370.0 * kDeg, 1e-9);
  EXPECT_NEAR(table.state().position, 10.0 * kDeg, 2 * 6.283185307179586 / (1 << 24));
}

TEST(TableModel, RateCommandRampsAtTheLimitAndHoldsTheRate) {
  TableModel table(dynamics(), 0.0);
  ASSERT_TRUE(table.commandRate(10.0 * kDeg));
  table.advance(0.3);
  EXPECT_FALSE(table.state().has(status_bit::kAtRate));
  table.advance(20.0);
  EXPECT_TRUE(table.state().has(status_bit::kAtRate));
  EXPECT_DOUBLE_EQ(table.rate(), 10.0 * kDeg);
  // α = v T − v²/(2a): the ramp loses v²/(2a) against a step in rate.
  const double v = 10.0 * kDeg;
  const double a = 20.0 * kDeg;
  EXPECT_NEAR(table.alpha(), v * 20.0 - v * v / (2 * a), 1e-6);
}

TEST(TableModel, StopBrakesOverRateSquaredOverTwiceTheAccel) {
  TableModel table(dynamics(), 0.0);
  ASSERT_TRUE(table.commandRate(30.0 * kDeg));
  table.advance(5.0);
  const double alpha0 = table.alpha();
  table.commandStop();
  table.advance(10.0);
  EXPECT_EQ(table.rate(), 0.0);
  const double v = 30.0 * kDeg;
  EXPECT_NEAR(table.alpha() - alpha0, v * v / (2 * 20.0 * kDeg), 1e-4);
  EXPECT_FALSE(table.state().has(status_bit::kMoving));
}

TEST(TableModel, RefusesRatesAboveTheLimitAndBadAccelerations) {
  TableModel table(dynamics(), 0.0);
  EXPECT_FALSE(table.commandRate(61.0 * kDeg));
  EXPECT_FALSE(table.commandMove(360.0 * kDeg));
  EXPECT_FALSE(table.commandMove(-1.0 * kDeg));
  EXPECT_FALSE(table.setAccelLimit(0.0));
  EXPECT_FALSE(table.setAccelLimit(1000.0 * kDeg));
  EXPECT_TRUE(table.setAccelLimit(50.0 * kDeg));
  EXPECT_DOUBLE_EQ(table.accelLimit(), 50.0 * kDeg);
}

TEST(TableModel, EmergencyStopLatchesUntilClearedAtRest) {
  TableModel table(dynamics(), 0.0);
  ASSERT_TRUE(table.commandRate(40.0 * kDeg));
  table.advance(5.0);
  table.emergencyStop();
  EXPECT_TRUE(table.state().has(status_bit::kEstop));
  EXPECT_EQ(table.state().fault, TurntableFault::kEmergencyStop);
  EXPECT_FALSE(table.state().has(status_bit::kReady));
  EXPECT_FALSE(table.commandRate(10.0 * kDeg));
  EXPECT_FALSE(table.commandMove(1.0));
  table.advance(5.01);
  table.clearFault();  // still braking: ignored
  EXPECT_TRUE(table.state().has(status_bit::kEstop));
  // E-stop braking at 100°/s² from 40°/s takes 0.4 s.
  table.advance(5.45);
  EXPECT_EQ(table.rate(), 0.0);
  EXPECT_TRUE(table.state().has(status_bit::kEstop));  // latched after rest too
  table.clearFault();
  EXPECT_FALSE(table.state().has(status_bit::kEstop));
  EXPECT_EQ(table.state().fault, TurntableFault::kNone);
  EXPECT_TRUE(table.commandRate(10.0 * kDeg));
}

TEST(TableModel, RaisedFaultStopsTheTable) {
  TableModel table(dynamics(), 0.0);
  ASSERT_TRUE(table.commandRate(20.0 * kDeg));
  table.advance(3.0);
  table.raiseFault(TurntableFault::kWatchdog);
  table.advance(4.0);
  EXPECT_EQ(table.rate(), 0.0);
  EXPECT_EQ(table.state().fault, TurntableFault::kWatchdog);
  EXPECT_TRUE(table.state().has(status_bit::kFault));
  EXPECT_FALSE(table.commandMove(1.0));
}

TEST(TableModel, EncoderQuantisesDownToWholeCountsAndCanStick) {
  TableDynamics d = dynamics();
  d.encoder_counts_per_rev = 3600;  // 0.1° counts make the quantisation visible
  TableModel table(d, 12.345 * kDeg);
  const TableState s = table.state();
  EXPECT_EQ(s.encoder_counts, 123u);
  EXPECT_NEAR(s.position, 12.3 * kDeg, 1e-12);
  table.setEncoderStuck(true);
  ASSERT_TRUE(table.commandRate(10.0 * kDeg));
  table.advance(2.0);
  EXPECT_GT(table.alpha(), 20.0 * kDeg);
  EXPECT_NEAR(table.state().position, 12.3 * kDeg, 1e-12);
  table.setEncoderStuck(false);
  EXPECT_GT(table.state().position, 20.0 * kDeg);
}

TEST(TableModel, KnotsEndAtTheRequestedTimeAndAreDenseOnlyWhileAccelerating) {
  TableModel table(dynamics(), 0.0);
  std::vector<AngleKnot> knots;
  table.advance(0.01, &knots);
  EXPECT_EQ(knots.size(), 1u);  // at rest: one linear piece
  EXPECT_DOUBLE_EQ(knots.back().t, 0.01);
  ASSERT_TRUE(table.commandRate(10.0 * kDeg));
  knots.clear();
  table.advance(0.02, &knots);
  EXPECT_GE(knots.size(), 10u);
  for (std::size_t i = 1; i < knots.size(); ++i) EXPECT_LE(knots[i].t - knots[i - 1].t, 1e-3 * 1.000001);
  EXPECT_DOUBLE_EQ(knots.back().t, 0.02);
  table.advance(5.0);
  knots.clear();
  table.advance(5.01, &knots);
  EXPECT_EQ(knots.size(), 1u);  // at rate: linear again
}

}  // namespace
}  // namespace nf::hal::sim
