#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <vector>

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

namespace {

/// P(Z ≤ z | Z > a) for Z ~ N(m, 1) by the trapezoid rule on the density (independent of the
/// erfc-based tails under test).
double truncatedCdfByQuadrature(double z, double a, double m) {
  auto integral = [&](double from, double to) {
    constexpr int kSteps = 200000;
    const double h = (to - from) / kSteps;
    double sum = 0.0;
    for (int i = 0; i <= kSteps; ++i) {
      const double x = from + i * h;
      sum += (i == 0 || i == kSteps ? 0.5 : 1.0) * std::exp(-0.5 * (x - m) * (x - m));
    }
    return sum * h;
  };
  const double top = std::max(z, m) + 12.0;
  return integral(a, z) / integral(a, top);
}

}  // namespace

TEST(SelectiveInference, OneCandidateNotSelectedByItsZIsTheNormalInterval) {
  const double z = std::sqrt(chiSquareQuantile(0.683, 1.0));
  const Interval i = selectiveAveragedInterval({{1.0, 3.0, 0.5, -1e300}}, 0.683);
  EXPECT_NEAR(i.lo, 3.0 - z * 0.5, 1e-9);
  EXPECT_NEAR(i.hi, 3.0 + z * 0.5, 1e-9);
  // Two identical candidates are one.
  const Interval two = selectiveAveragedInterval({{0.3, 3.0, 0.5, 2.0}, {0.7, 3.0, 0.5, 2.0}}, 0.95);
  const Interval one = selectiveAveragedInterval({{1.0, 3.0, 0.5, 2.0}}, 0.95);
  EXPECT_NEAR(two.lo, one.lo, 1e-9);
  EXPECT_NEAR(two.hi, one.hi, 1e-9);
  EXPECT_THROW(selectiveAveragedInterval({}, 0.95), std::invalid_argument);
  EXPECT_THROW(selectiveAveragedInterval({{1.0, 1.0, 0.0, 0.0}}, 0.95), std::invalid_argument);
}

// The limits solve their definition, checked by quadrature of the truncated density.
TEST(SelectiveInference, TruncatedLimitsSolveTheirDefinition) {
  const double a = std::sqrt(chiSquareQuantile(0.99, 1.0));
  for (double z : {2.7, 3.5, 6.0}) {
    for (double c : {0.683, 0.95}) {
      const Interval i = selectiveAveragedInterval({{1.0, z, 1.0, a}}, c);
      ASSERT_GT(i.hi, i.lo);
      EXPECT_NEAR(truncatedCdfByQuadrature(z, a, i.hi), 0.5 * (1.0 - c), 1e-5) << z << " " << c;
      if (i.lo > 0.0) {
        EXPECT_NEAR(truncatedCdfByQuadrature(z, a, i.lo), 1.0 - 0.5 * (1.0 - c), 1e-5) << z;
      }
    }
  }
  // Far above the threshold the truncation no longer matters.
  const Interval far = selectiveAveragedInterval({{1.0, 40.0, 1.0, a}}, 0.95);
  EXPECT_NEAR(far.lo, 40.0 - 1.959964, 1e-4);
  EXPECT_NEAR(far.hi, 40.0 + 1.959964, 1e-4);
}

// What the intervals are for: among the draws that a selection kept (z > a, a term's χ² drop
// beating its price), the conditional interval holds the mean at its confidence; the plain
// z ± Φ⁻¹ does not (it is the resolved B of FOG records: held in 16 of 38 at 68.3 %). And among
// those it left out (z < a), the selective upper bound holds the mean at its one-sided
// confidence. Binomial bands at 4σ over the kept draws.
TEST(SelectiveInference, SelectedDrawsAreCoveredAtTheirConfidence) {
  const double a = std::sqrt(chiSquareQuantile(0.99, 1.0));
  std::mt19937_64 engine(20261224);
  std::normal_distribution<double> normal;
  for (double mu : {1.5, 2.3, 3.0}) {
    for (double c : {0.683, 0.95}) {
      const double zc = std::sqrt(chiSquareQuantile(c, 1.0));
      int kept = 0, covered = 0, plain = 0, left = 0, bounded = 0;
      for (int i = 0; i < 8000; ++i) {
        const double z = mu + normal(engine);
        if (z > a) {
          ++kept;
          const Interval iv = selectiveAveragedInterval({{1.0, z, 1.0, a}}, c);
          covered += iv.lo <= mu && mu <= iv.hi;
          plain += z - zc <= mu && mu <= z + zc;
        } else {
          ++left;
          bounded += mu <= selectiveUpperBound(z, a, c);
        }
      }
      ASSERT_GT(kept, 300) << mu;
      const double band = 4.0 * std::sqrt(c * (1.0 - c) / kept);
      EXPECT_NEAR(static_cast<double>(covered) / kept, c, band) << "mu " << mu << " c " << c;
      if (mu < 2.0 || (mu < 2.5 && c < 0.9)) {
        EXPECT_LT(static_cast<double>(plain) / kept, c - band) << "mu " << mu << " c " << c;
      }
      const double band_left = 4.0 * std::sqrt(c * (1.0 - c) / left);
      EXPECT_NEAR(static_cast<double>(bounded) / left, c, band_left) << "mu " << mu << " c " << c;
    }
  }
}

// A support of one interval below a is the one-dimensional selection of selectiveUpperBound, which
// solves its equation in closed logs: the general inversion must agree with it, and with no
// truncation at all it is the plain normal limit x − s·Φ⁻¹(p).
TEST(SelectiveInference, TheGeneralTruncationAgreesWithItsOneSidedCase) {
  const double inf = std::numeric_limits<double>::infinity();
  for (double z : {-2.0, 0.3, 2.0, 2.5}) {
    for (double c : {0.683, 0.95}) {
      const double a = 2.575;
      const double expected = selectiveUpperBound(z, a, c);
      const double got = truncatedNormalMeanAt(z, 1.0, {{-inf, a}}, 1.0 - c);
      EXPECT_NEAR(std::max(0.0, got), expected, 1e-8) << z << " " << c;
      // Scale: x and the support in units of s.
      EXPECT_NEAR(std::max(0.0, truncatedNormalMeanAt(3.0 * z, 3.0, {{-inf, 3.0 * a}}, 1.0 - c)), 3.0 * expected, 3e-8);
    }
  }
  // Φ⁻¹(0.975) = 1.959964.
  EXPECT_NEAR(truncatedNormalMeanAt(1.0, 0.5, {{-inf, inf}}, 0.025), 1.0 + 0.5 * 1.959964, 1e-5);
  EXPECT_NEAR(truncatedNormalMeanAt(1.0, 0.5, {{-inf, inf}}, 0.975), 1.0 - 0.5 * 1.959964, 1e-5);
}

// Coverage over a support of two pieces (the shape a selection between two partners gives): draws
// of N(μ, 1) kept only when they fall in it, the two-sided interval from the limits at 1 − α/2 and
// α/2 holds μ at its confidence, and the upper limit at 1 − c at its one-sided confidence, also
// for a mean outside the support and an observation far in a tail of it. Binomial bands at 4σ.
TEST(SelectiveInference, ATwoPieceSupportIsCoveredAtItsConfidence) {
  const double inf = std::numeric_limits<double>::infinity();
  const std::vector<Interval> support = {{-inf, -1.0}, {0.5, 1.5}};
  std::mt19937_64 engine(777);
  std::normal_distribution<double> normal;
  for (double mu : {-3.0, 0.0, 1.0, 4.0}) {
    for (double c : {0.683, 0.95}) {
      int kept = 0, covered = 0, bounded = 0;
      while (kept < 1500) {
        const double x = mu + normal(engine);
        if (!(x < -1.0 || (x >= 0.5 && x <= 1.5))) continue;
        ++kept;
        const double lo = truncatedNormalMeanAt(x, 1.0, support, 0.5 + 0.5 * c);
        const double hi = truncatedNormalMeanAt(x, 1.0, support, 0.5 - 0.5 * c);
        ASSERT_LT(lo, hi) << x;
        covered += lo <= mu && mu <= hi;
        bounded += mu <= truncatedNormalMeanAt(x, 1.0, support, 1.0 - c);
      }
      const double band = 4.0 * std::sqrt(c * (1.0 - c) / kept);
      EXPECT_NEAR(static_cast<double>(covered) / kept, c, band) << "mu " << mu << " c " << c;
      EXPECT_NEAR(static_cast<double>(bounded) / kept, c, band) << "mu " << mu << " c " << c;
    }
  }
}

TEST(SelectiveInference, ASupportThatMissesTheObservationIsRefused) {
  EXPECT_THROW(truncatedNormalMeanAt(2.0, 1.0, {{0.0, 1.0}}, 0.5), std::invalid_argument);
  EXPECT_THROW(truncatedNormalMeanAt(0.5, 1.0, {{0.0, 1.0}, {0.5, 2.0}}, 0.5), std::invalid_argument);
  EXPECT_THROW(truncatedNormalMeanAt(0.5, 0.0, {{0.0, 1.0}}, 0.5), std::invalid_argument);
}
