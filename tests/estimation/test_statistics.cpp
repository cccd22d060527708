#include <cmath>

#include <gtest/gtest.h>

#include "nf/estimation/statistics.h"

using namespace nf::est;

// Published χ² table values (e.g. NIST/SEMATECH e-Handbook, Table of critical values).
TEST(Statistics, ChiSquareQuantilesMatchPublishedTables) {
  EXPECT_NEAR(chiSquareQuantile(0.975, 50), 71.420, 1e-3);
  EXPECT_NEAR(chiSquareQuantile(0.025, 50), 32.357, 1e-3);
  EXPECT_NEAR(chiSquareQuantile(0.975, 5), 12.833, 1e-3);
  EXPECT_NEAR(chiSquareQuantile(0.025, 5), 0.831, 1e-3);
  EXPECT_NEAR(chiSquareQuantile(0.95, 1), 3.841, 1e-3);
  EXPECT_NEAR(chiSquareQuantile(0.5, 2), 2.0 * std::log(2.0), 1e-10);  // closed form for k = 2
}

TEST(Statistics, CdfClosedFormsForTwoDegreesOfFreedom) {
  for (double x : {0.1, 1.0, 5.0, 40.0}) EXPECT_NEAR(chiSquareCdf(x, 2), 1.0 - std::exp(-x / 2), 1e-13);
}

TEST(Statistics, RmsBandFactorsOfEstimationMd) {
  // docs/theory.md §10: n = 5: ×[0.62, 2.45]; n = 30: ×[0.80, 1.34].
  const Interval five = rmsConfidenceFactors(5);
  EXPECT_NEAR(five.lo, 0.62, 0.005);
  EXPECT_NEAR(five.hi, 2.45, 0.005);
  const Interval thirty = rmsConfidenceFactors(30);
  EXPECT_NEAR(thirty.lo, 0.80, 0.005);
  EXPECT_NEAR(thirty.hi, 1.34, 0.005);
  EXPECT_THROW(rmsConfidenceFactors(0), std::invalid_argument);
}
