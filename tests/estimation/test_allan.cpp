// Allan-family deviations (docs/theory.md §12): published NBS14 values, analytic expectations,
// an extended-precision reference, EDF checked by Monte Carlo, refusals.
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "nf/estimation/allan.h"
#include "nf/estimation/imu_simulator.h"

using namespace nf::est;
using namespace nf::est::allan;

namespace {

__extension__ typedef __float128 Quad;

// NBS14 1000-point set (NIST SP 1065 §12.3 / Riley, "1000-point test suite"): Lehmer LCG
// n_{i+1} = 16807 n_i mod (2^31 − 1), n_0 = 1234567890, x_i = n_i / (2^31 − 1), i = 0 … 999.
std::vector<double> nbs14Thousand() {
  std::vector<double> x(1000);
  std::int64_t n = 1234567890;
  for (double& v : x) {
    v = static_cast<double>(n) / 2147483647.0;
    n = (16807 * n) % 2147483647;
  }
  return x;
}

std::vector<double> whiteRate(std::int64_t n, double sigma, std::uint64_t seed) {
  NormalRng rng(seed);
  std::vector<double> y(static_cast<std::size_t>(n));
  for (double& v : y) v = sigma * rng.normal();
  return y;
}

std::vector<double> randomWalkRate(std::int64_t n, double step, std::uint64_t seed) {
  NormalRng rng(seed);
  std::vector<double> y(static_cast<std::size_t>(n));
  double r = 0.0;
  for (double& v : y) {
    r += step * rng.normal();
    v = r;
  }
  return y;
}

// Extended-precision (binary128) reference of the same estimators, straight from the definition.
double referenceVariance(const std::vector<double>& y, std::int64_t m, Estimator estimator) {
  const std::size_t n_theta = y.size() + 1;
  std::vector<Quad> theta(n_theta);
  theta[0] = 0;
  for (std::size_t i = 1; i < n_theta; ++i) theta[i] = theta[i - 1] + static_cast<Quad>(y[i - 1]);
  Quad sum = 0;
  std::int64_t terms = 0;
  const auto um = static_cast<std::size_t>(m);
  if (estimator == Estimator::kOverlappingHadamard) {
    for (std::size_t j = 0; j + 3 * um < n_theta; ++j, ++terms) {
      const Quad d = theta[j + 3 * um] - 3 * theta[j + 2 * um] + 3 * theta[j + um] - theta[j];
      sum += d * d;
    }
    return static_cast<double>(sum / (6 * static_cast<Quad>(m) * m * terms));
  }
  const std::size_t stride = estimator == Estimator::kAllan ? um : 1;
  for (std::size_t j = 0; j + 2 * um < n_theta; j += stride, ++terms) {
    const Quad d = theta[j + 2 * um] - 2 * theta[j + um] + theta[j];
    sum += d * d;
  }
  return static_cast<double>(sum / (2 * static_cast<Quad>(m) * m * terms));
}

double relErr(double a, double b) {
  return std::abs(a - b) / std::abs(b);
}

// Exact expectation of the Allan variance of point samples of a stationary AR(1) rate
// (R(k) = σ² a^|k|): Var(ȳ_B − ȳ_A)/2 from the autocovariance sums.
double gaussMarkovDiscreteAvar(double sigma, double a, std::int64_t m) {
  double within = static_cast<double>(m), cross = 0.0, ak = 1.0;
  for (std::int64_t k = 1; k < 2 * m; ++k) {
    ak *= a;
    if (k < m) within += 2.0 * static_cast<double>(m - k) * ak;
    cross += static_cast<double>(std::min(k, 2 * m - k)) * ak;
  }
  const double md = static_cast<double>(m);
  return sigma * sigma * (2.0 * within - 2.0 * cross) / (md * md) / 2.0;
}

// docs/theory.md §2.3 closed form for a first-order Gauss–Markov rate.
double gaussMarkovAvar(double sigma, double tau_m, double tau) {
  const double x = tau / tau_m;
  return 2.0 * sigma * sigma * tau_m / tau * (1.0 - (3.0 - 4.0 * std::exp(-x) + std::exp(-2.0 * x)) / (2.0 * x));
}

}  // namespace

// --- Published values ---------------------------------------------------------------------

TEST(Allan, Nbs14LcgMatchesPublishedFirstValues) {
  std::int64_t n = 1234567890;
  n = (16807 * n) % 2147483647;
  EXPECT_EQ(n, 395529916);
  n = (16807 * n) % 2147483647;
  EXPECT_EQ(n, 1209410747);
  n = (16807 * n) % 2147483647;
  EXPECT_EQ(n, 633705974);
}

TEST(Allan, Nbs14ThousandPointMatchesPublishedDeviations) {
  // SP 1065 Table 31 (Riley, 1000-point test suite), τ = 1, 10, 100 at τ0 = 1.
  const std::vector<double> x = nbs14Thousand();
  struct Case {
    Estimator estimator;
    double expected[3];
  };
  const Case cases[] = {{Estimator::kAllan, {2.922319e-01, 9.965736e-02, 3.897804e-02}},
                        {Estimator::kOverlappingAllan, {2.922319e-01, 9.159953e-02, 3.241343e-02}},
                        {Estimator::kOverlappingHadamard, {2.943883e-01, 9.581083e-02, 3.237638e-02}}};
  for (const Case& c : cases) {
    Options options;
    options.estimator = c.estimator;
    const std::vector<Point> pts = deviation(x, 1.0, {1, 10, 100}, options);
    ASSERT_EQ(pts.size(), 3u);
    for (int i = 0; i < 3; ++i) {
      EXPECT_NEAR(pts[i].deviation, c.expected[i], 6e-7 * c.expected[i])
          << "estimator " << static_cast<int>(c.estimator) << " m=" << pts[i].m;
    }
  }
}

TEST(Allan, Nbs14NinePointMatchesPublishedDeviations) {
  // SP 1065 §12.3 NBS14 frequency data; ADEV, OADEV, OHDEV at τ = 1, 2.
  const std::vector<double> f = {892, 809, 823, 798, 671, 644, 883, 903, 677};
  Options o;
  o.estimator = Estimator::kAllan;
  auto p = deviation(f, 1.0, {1, 2}, o);
  EXPECT_NEAR(p[0].deviation, 91.22945, 1e-5);
  EXPECT_NEAR(p[1].deviation, 115.8082, 1e-4);
  o.estimator = Estimator::kOverlappingAllan;
  p = deviation(f, 1.0, {1, 2}, o);
  EXPECT_NEAR(p[0].deviation, 91.22945, 1e-5);
  EXPECT_NEAR(p[1].deviation, 85.95287, 1e-5);
  o.estimator = Estimator::kOverlappingHadamard;
  p = deviation(f, 1.0, {1, 2}, o);
  EXPECT_NEAR(p[0].deviation, 70.80607, 1e-5);
  EXPECT_NEAR(p[1].deviation, 85.61487, 1e-5);
}

// --- Precision --------------------------------------------------------------------------------

TEST(Allan, MatchesBinary128ReferenceOnRandomWalkRate) {
  // 2e5 samples of RRW plus a large bias; the 1e7-sample version is test_allan_slow.
  std::vector<double> y = randomWalkRate(200000, 1e-3, 11);
  for (double& v : y) v += 7.0;
  for (Estimator e : {Estimator::kOverlappingAllan, Estimator::kAllan, Estimator::kOverlappingHadamard}) {
    Options o;
    o.estimator = e;
    o.noise = NoiseType::kRandomWalkRate;
    const std::vector<std::int64_t> ms = {1, 3, 100, 5000};
    const auto pts = deviation(y, 10.0, ms, o);
    for (std::size_t i = 0; i < ms.size(); ++i) {
      const double ref = referenceVariance(y, ms[i], e);
      EXPECT_LT(relErr(pts[i].deviation * pts[i].deviation, ref), 1e-12)
          << "estimator " << static_cast<int>(e) << " m=" << ms[i];
    }
  }
}

TEST(Allan, ConstantInputGivesExactlyZero) {
  const std::vector<double> y(5000, 0.1234567);
  for (Estimator e : {Estimator::kOverlappingAllan, Estimator::kAllan, Estimator::kOverlappingHadamard}) {
    Options o;
    o.estimator = e;
    for (const Point& p : deviation(y, 100.0, octaveClusterSizes(5000), o)) {
      EXPECT_EQ(p.deviation, 0.0);
      EXPECT_EQ(p.lo, 0.0);
      EXPECT_EQ(p.hi, 0.0);
    }
  }
}

// --- Analytic laws -------------------------------------------------------------------------

TEST(Allan, WhiteRateFollowsArwLawAndIntervalsCoverTruth) {
  // ARW N: white rate samples of std N/sqrt(τ0); σ²(τ) = N²/τ exactly for every m.
  const double rate_hz = 10.0, arw = 2e-3;
  const std::int64_t n = 400000;
  const std::vector<double> y = whiteRate(n, arw * std::sqrt(rate_hz), 3);
  Options o;
  o.confidence = 0.95;
  const auto pts = deviation(y, rate_hz, octaveClusterSizes(n), o);
  int covered = 0;
  for (const Point& p : pts) {
    const double truth = arw / std::sqrt(p.tau);
    covered += p.lo <= truth && truth <= p.hi;
    EXPECT_NEAR(p.deviation, truth, 5.0 * (p.hi - p.lo) / 2.0) << "m=" << p.m;
  }
  EXPECT_GE(covered, static_cast<int>(std::ceil(0.9 * static_cast<double>(pts.size()))));
  EXPECT_NEAR(pts.front().deviation, arw / std::sqrt(0.1), 0.01 * arw / std::sqrt(0.1));
  EXPECT_EQ(pts.front().noise, NoiseType::kWhiteRate);
}

TEST(Allan, RandomWalkRateFollowsExactDiscreteLaw) {
  // y_k random walk with step K sqrt(τ0): σ²(mτ0) = K² τ0 (2m² + 1)/(6m) → K² τ/3.
  const double rate_hz = 10.0, k_rrw = 1e-4, tau0 = 0.1;
  const std::int64_t n = 400000;
  const std::vector<double> y = randomWalkRate(n, k_rrw * std::sqrt(tau0), 5);
  for (Estimator e : {Estimator::kOverlappingAllan, Estimator::kAllan}) {
    Options o;
    o.confidence = 0.95;
    o.estimator = e;
    const auto pts = deviation(y, rate_hz, perDecadeClusterSizes(n, 5), o);
    int covered = 0;
    for (const Point& p : pts) {
      const double md = static_cast<double>(p.m);
      const double truth = k_rrw * std::sqrt(tau0 * (2.0 * md * md + 1.0) / (6.0 * md));
      covered += p.lo <= truth && truth <= p.hi;
      if (p.m >= 10) {
        EXPECT_EQ(p.noise, NoiseType::kRandomWalkRate) << "m=" << p.m;
      }
    }
    EXPECT_GE(covered, static_cast<int>(std::ceil(0.9 * static_cast<double>(pts.size()))))
        << "estimator " << static_cast<int>(e);
  }
  // Continuous law K sqrt(τ/3) is the large-m limit of the discrete one.
  const double md = 1000.0;
  EXPECT_NEAR(std::sqrt(tau0 * (2 * md * md + 1) / (6 * md)) / std::sqrt(md * tau0 / 3.0), 1.0, 1e-6);
}

TEST(Allan, GaussMarkovFollowsClosedForm) {
  const double rate_hz = 10.0, tau0 = 0.1, tau_m = 6.0, sigma = 0.05;
  const std::int64_t n = 600000;
  const double a = std::exp(-tau0 / tau_m);
  NormalRng rng(9);
  std::vector<double> y(static_cast<std::size_t>(n));
  double x = sigma * rng.normal();
  for (double& v : y) {
    v = x;
    x = a * x + sigma * std::sqrt(1.0 - a * a) * rng.normal();
  }
  Options o;
  o.confidence = 0.95;
  const auto pts = deviation(y, rate_hz, perDecadeClusterSizes(n, 5), o);
  int covered = 0;
  for (const Point& p : pts) {
    const double exact = gaussMarkovDiscreteAvar(sigma, a, p.m);
    covered += p.lo * p.lo <= exact && exact <= p.hi * p.hi;
    // Point sampling vs the continuous average of §2.3 differ by O(τ0/τ_m) for τ ≫ τ0.
    if (p.tau >= 1.0) {
      EXPECT_NEAR(exact, gaussMarkovAvar(sigma, tau_m, p.tau), 0.02 * exact) << "tau=" << p.tau;
    }
  }
  EXPECT_GE(covered, static_cast<int>(std::ceil(0.9 * static_cast<double>(pts.size()))));
  // Maximum near 1.89 τ_m (§2.3). Its value is 0.61736 σ_GM (§2.3 rounds it to 0.6177).
  EXPECT_NEAR(std::sqrt(gaussMarkovAvar(sigma, tau_m, 1.893 * tau_m)), 0.61736 * sigma, 1e-5 * sigma);
}

// --- EDF: the variance of the estimate over many records must be 2σ⁴/edf ----------------------

TEST(Allan, EdfMatchesMonteCarloSpread) {
  const std::int64_t n = 1000, m = 10;
  const int runs = 600;
  struct Case {
    Estimator estimator;
    bool rrw;
    NoiseType noise;
  };
  for (const Case c : {Case{Estimator::kOverlappingAllan, false, NoiseType::kWhiteRate},
                       Case{Estimator::kOverlappingAllan, true, NoiseType::kRandomWalkRate},
                       Case{Estimator::kAllan, false, NoiseType::kWhiteRate},
                       Case{Estimator::kOverlappingHadamard, false, NoiseType::kWhiteRate}}) {
    Options o;
    o.estimator = c.estimator;
    o.noise = c.noise;
    double s1 = 0.0, s2 = 0.0, edf = 0.0;
    for (int r = 0; r < runs; ++r) {
      const auto y = c.rrw ? randomWalkRate(n, 1.0, 100 + r) : whiteRate(n, 1.0, 100 + r);
      const Point p = deviation(y, 1.0, {m}, o)[0];
      const double v = p.deviation * p.deviation;
      s1 += v;
      s2 += v * v;
      edf = p.edf;
    }
    const double mean = s1 / runs, var = s2 / runs - mean * mean;
    const double edf_mc = 2.0 * mean * mean / var;
    // The sample variance of `runs` draws is itself uncertain by ~sqrt(2/runs)·(kurtosis) ≈ 10 %.
    EXPECT_NEAR(edf / edf_mc, 1.0, 0.2) << "estimator " << static_cast<int>(c.estimator) << " edf " << edf << " mc "
                                        << edf_mc;
  }
}

TEST(Allan, OverlappingEdfFormulasOfSection12) {
  // Spot values of §12.2 at N = 1001, m = 10 (hand-evaluated).
  EXPECT_NEAR(overlappingAllanEdf(NoiseType::kWhiteRate, 1001, 10), (150.0 - 1998.0 / 1001.0) * 400.0 / 405.0, 1e-9);
  EXPECT_NEAR(overlappingAllanEdf(NoiseType::kFlickerRate, 1001, 10), 5.0 * 1001.0 * 1001.0 / (40.0 * 1031.0), 1e-9);
  EXPECT_GT(overlappingAllanEdf(NoiseType::kFlickerRate, 1001, 1), 800.0);  // squared numerator, see allan.cpp
}

// --- Noise identification ----------------------------------------------------------------------

TEST(Allan, FewClustersDoNotMisnameWhiteRateNoiseAndNarrowTheBounds) {
  // The case found by the plots work: 200 000 white samples at 100 Hz, octave τ. Every point must
  // be named white rate, so the largest τ keeps the white-rate EDF (about 17 for ~24 clusters),
  // not the flicker-phase one (hundreds), which would make its interval far too narrow.
  const std::int64_t n = 200000;
  for (std::uint64_t seed : {42u, 43u, 44u, 45u}) {
    const auto y = whiteRate(n, 1.0, seed);
    const auto pts = deviation(y, 100.0, octaveClusterSizes(n));
    for (const Point& p : pts) {
      ASSERT_EQ(p.noise, NoiseType::kWhiteRate) << "seed " << seed << " tau " << p.tau;
      ASSERT_NEAR(p.edf, overlappingAllanEdf(NoiseType::kWhiteRate, n + 1, p.m), 1e-9);
    }
    EXPECT_LT(pts.back().edf, 60.0);
  }
}

TEST(Allan, IdentifiesPowerLawNoise) {
  const std::int64_t n = 100000;
  EXPECT_EQ(identifyNoise(whiteRate(n, 1.0, 21), 1), NoiseType::kWhiteRate);
  EXPECT_EQ(identifyNoise(whiteRate(n, 1.0, 22), 100), NoiseType::kWhiteRate);
  EXPECT_EQ(identifyNoise(randomWalkRate(n, 1.0, 23), 1), NoiseType::kRandomWalkRate);
  EXPECT_EQ(identifyNoise(randomWalkRate(n, 1.0, 24), 50), NoiseType::kRandomWalkRate);
  // White phase (quantization): the rate is the first difference of white angle noise.
  const auto w = whiteRate(n + 1, 1.0, 25);
  std::vector<double> q(static_cast<std::size_t>(n));
  for (std::size_t i = 0; i < q.size(); ++i) q[i] = w[i + 1] - w[i];
  EXPECT_EQ(identifyNoise(q, 1), NoiseType::kWhitePhase);
}

// --- Cluster sets ----------------------------------------------------------------------------

TEST(Allan, ClusterSets) {
  EXPECT_EQ(octaveClusterSizes(1000), (std::vector<std::int64_t>{1, 2, 4, 8, 16, 32, 64}));
  EXPECT_EQ(perDecadeClusterSizes(1000, 4), (std::vector<std::int64_t>{1, 2, 3, 6, 10, 18, 32, 56, 100}));
  EXPECT_EQ(allClusterSizes(50).size(), 5u);
  EXPECT_EQ(clusterSizesForTaus({0.1, 1.0, 0.5, 1.0}, 10.0, 1000), (std::vector<std::int64_t>{1, 5, 10}));
  EXPECT_THROW(clusterSizesForTaus({0.01}, 10.0, 1000), std::invalid_argument);
  EXPECT_THROW(clusterSizesForTaus({20.0}, 10.0, 1000), std::invalid_argument);
}

// --- Refusals ----------------------------------------------------------------------------------

TEST(Allan, RefusesNonFiniteNamingTheIndex) {
  std::vector<double> y(1000, 1.0);
  y[123] = std::nan("");
  try {
    deviation(y, 1.0, {1, 2});
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("123"), std::string::npos) << e.what();
  }
  y[123] = 1.0;
  y[999] = INFINITY;
  EXPECT_THROW(identifyNoise(y, 1), std::invalid_argument);
}

TEST(Allan, RefusesClusterSizeThatDoesNotFit) {
  const std::vector<double> y(1000, 1.0);
  try {
    deviation(y, 1.0, {10, 600});
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("m=600"), std::string::npos) << what;
    EXPECT_NE(what.find("1200"), std::string::npos) << what;
  }
  Options h;
  h.estimator = Estimator::kOverlappingHadamard;
  EXPECT_THROW(deviation(y, 1.0, {400}, h), std::invalid_argument);  // needs 1200 for 3 clusters
  EXPECT_THROW(deviation(y, 1.0, {0}), std::invalid_argument);
  EXPECT_THROW(deviation(y, 0.0, {1}), std::invalid_argument);
}
