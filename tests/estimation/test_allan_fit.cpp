// Noise-term fit of an Allan curve (docs/theory.md §12.3). Analytic curves built from the model
// itself must be recovered exactly (to rounding); constrained terms must come out exactly 0; the
// reported intervals follow the documented covariance mapping; the IEEE-952 graphical readings
// read back the lines they are defined by.
#include "nf/estimation/allan_fit.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "nf/core/units.h"
#include "nf/estimation/allan.h"
#include "nf/estimation/imu_simulator.h"
#include "nf/estimation/parameters.h"
#include "nf/estimation/statistics.h"

namespace nf::est::allan {
namespace {

constexpr double kLn2 = 0.693147180559945309417;
constexpr double kRecords = 108000;  // samples of a 3-h record at 10 Hz (the paper's Allan data)
constexpr double kRate = 10.0;       // [Hz]

/// Coefficients of the σ² model, SI (rad/s input).
struct Coefficients {
  double q = 0.0, n = 0.0, b = 0.0, k = 0.0, r = 0.0, gm = 0.0;  // c_Q … c_R, c_GM = σ_GM²
  double tau_m = 60.0;
};

/// Table-1R-like terms (docs/theory.md §2.5), plus a quantization and a rate ramp chosen so each
/// of the six terms dominates or at least bends the curve somewhere in 0.1 … 1000 s.
constexpr double kQ = 2e-7;                                 // rad
constexpr double kN = 0.008 * units::kDegPerRootHour;       // rad/√s
constexpr double kB = 0.1 * units::kDegPerHour;             // rad/s
constexpr double kK = 0.8 * units::kDegPerHourPerRootHour;  // rad/s^1.5
constexpr double kR = 1e-9;                                 // rad/s²
constexpr double kSigmaGm = 0.1 * units::kDegPerHour;       // rad/s

Coefficients fromTerms(double q, double n, double b, double k, double r, double sigma_gm, double tau_m) {
  Coefficients c;
  c.q = 3.0 * q * q;
  c.n = n * n;
  c.b = 2.0 * kLn2 / units::kPi * b * b;
  c.k = k * k / 3.0;
  c.r = r * r / 2.0;
  c.gm = sigma_gm * sigma_gm;
  c.tau_m = tau_m;
  return c;
}

/// The §2.3 Gauss–Markov AVAR, written exactly as in the document (a second, independent form
/// from the one in the code, which avoids its cancellation at small τ/τ_m).
double markovAvar(double sigma2, double tau_m, double tau) {
  return 2.0 * sigma2 * tau_m / tau *
         (1.0 - tau_m / (2.0 * tau) * (3.0 - 4.0 * std::exp(-tau / tau_m) + std::exp(-2.0 * tau / tau_m)));
}

double modelAvar(const Coefficients& c, double tau) {
  double s2 = c.q / (tau * tau) + c.n / tau + c.b + c.k * tau + c.r * tau * tau;
  if (c.gm > 0.0) s2 += markovAvar(c.gm, c.tau_m, tau);
  return s2;
}

/// Quarter-octave cluster sizes of a 3-h 10-Hz record (m = round(2^{j/4}), ≥ 9 clusters), the
/// §12.1 set; edf from the quick rule 1/sqrt(2(M/m − 1)) = relative σ of σ ⇒ edf = M/m − 1.
std::vector<Point> analyticCurve(const Coefficients& c, int per_octave = 4) {
  std::vector<Point> curve;
  std::int64_t last = 0;
  for (int j = 0;; ++j) {
    const auto m = static_cast<std::int64_t>(std::llround(std::pow(2.0, static_cast<double>(j) / per_octave)));
    if (m > static_cast<std::int64_t>(kRecords) / 9) break;
    if (m == last) continue;
    last = m;
    Point p;
    p.m = m;
    p.tau = static_cast<double>(m) / kRate;
    p.deviation = std::sqrt(modelAvar(c, p.tau));
    p.edf = kRecords / static_cast<double>(m) - 1.0;
    p.lo = p.hi = p.deviation;
    curve.push_back(p);
  }
  return curve;
}

FitOptions onlyTerms(bool q, bool n, bool b, bool k, bool r) {
  FitOptions o;
  o.quantization = q;
  o.white_rate = n;
  o.bias_instability = b;
  o.rate_random_walk = k;
  o.rate_ramp = r;
  return o;
}

void expectRelNear(double actual, double expected, double rel, const char* what) {
  EXPECT_NEAR(actual, expected, rel * std::abs(expected)) << what;
}

void expectIntervalHolds(const Term& t, const char* what) {
  EXPECT_TRUE(t.fitted) << what;
  EXPECT_LE(t.lo, t.value) << what;
  EXPECT_GE(t.hi, t.value) << what;
  EXPECT_GE(t.lo, 0.0) << what;
}

// ---------------------------------------------------------------------------------------------
// Exact recovery from noise-free analytic curves.

TEST(AllanFitAnalytic, RecoversAllFiveTermsExactly) {
  const std::vector<Point> curve = analyticCurve(fromTerms(kQ, kN, kB, kK, kR, 0.0, 60.0));
  const NoiseFit fit = fitNoiseTerms(curve);
  expectRelNear(fit.quantization.value, kQ, 1e-8, "Q");
  expectRelNear(fit.white_rate.value, kN, 1e-8, "N");
  expectRelNear(fit.bias_instability.value, kB, 1e-8, "B");
  expectRelNear(fit.rate_random_walk.value, kK, 1e-8, "K");
  expectRelNear(fit.rate_ramp.value, kR, 1e-8, "R");
  EXPECT_FALSE(fit.markov_sigma.fitted);
  EXPECT_FALSE(fit.markov_tau.fitted);
  EXPECT_EQ(fit.dof, static_cast<int>(curve.size()) - 5);
  // χ² of exact data: relative residuals at rounding level times Σ edf/2 ≈ 1e5.
  EXPECT_LT(fit.chi_square, 1e-12);
  for (const Term* t :
       {&fit.quantization, &fit.white_rate, &fit.bias_instability, &fit.rate_random_walk, &fit.rate_ramp})
    expectIntervalHolds(*t, "five-term interval");
  for (const Point& p : curve) expectRelNear(modelDeviation(fit, p.tau), p.deviation, 1e-9, "modelDeviation");
}

TEST(AllanFitAnalytic, RecoversGaussMarkovWithFixedTau) {
  const std::vector<Point> curve = analyticCurve(fromTerms(kQ, kN, kB, kK, kR, kSigmaGm, 60.0));
  FitOptions o;
  o.gauss_markov = true;
  o.markov_tau_s = 60.0;
  const NoiseFit fit = fitNoiseTerms(curve, o);
  expectRelNear(fit.quantization.value, kQ, 1e-7, "Q");
  expectRelNear(fit.white_rate.value, kN, 1e-8, "N");
  expectRelNear(fit.bias_instability.value, kB, 1e-7, "B");
  expectRelNear(fit.rate_random_walk.value, kK, 1e-7, "K");
  expectRelNear(fit.rate_ramp.value, kR, 1e-7, "R");
  expectRelNear(fit.markov_sigma.value, kSigmaGm, 1e-7, "σ_GM");
  EXPECT_EQ(fit.markov_tau.value, 60.0);
  EXPECT_EQ(fit.markov_tau.lo, 60.0);  // given, not estimated
  EXPECT_EQ(fit.markov_tau.hi, 60.0);
  EXPECT_EQ(fit.dof, static_cast<int>(curve.size()) - 6);
  // Off the sample points too, including τ ≪ τ_m where the GM shape cancels to O((τ/τ_m)³).
  const Coefficients truth = fromTerms(kQ, kN, kB, kK, kR, kSigmaGm, 60.0);
  for (double tau : {0.013, 0.37, 5.5, 61.0, 333.0, 4000.0})
    expectRelNear(modelDeviation(fit, tau), std::sqrt(modelAvar(truth, tau)), 1e-7, "model off the points");
}

// The searched τ_m: log grid over the curve's τ span (10 per decade, docs/theory.md §12.3 "grid
// over τ_m"), then golden-section refinement in ln τ_m. τ_m on a grid node and between nodes.
TEST(AllanFitAnalytic, RecoversGaussMarkovTauOnAndOffTheSearchGrid) {
  const std::vector<Point> probe = analyticCurve(fromTerms(0, kN, 0, kK, 0, kSigmaGm, 60.0));
  const double tau_lo = probe.front().tau, tau_hi = probe.back().tau;
  const int cells = static_cast<int>(std::ceil(std::log10(tau_hi / tau_lo) * 10));
  const double on_grid = tau_lo * std::pow(tau_hi / tau_lo, 19.0 / cells);  // a node near 30 s
  for (double tau_m : {on_grid, 60.0, 7.3}) {
    SCOPED_TRACE(tau_m);
    const std::vector<Point> curve = analyticCurve(fromTerms(0, kN, kB, kK, 0, kSigmaGm, tau_m));
    FitOptions o = onlyTerms(false, true, true, true, false);
    o.gauss_markov = true;
    const NoiseFit fit = fitNoiseTerms(curve, o);
    expectRelNear(fit.markov_tau.value, tau_m, 1e-6, "τ_m");
    expectRelNear(fit.markov_sigma.value, kSigmaGm, 1e-6, "σ_GM");
    expectRelNear(fit.white_rate.value, kN, 1e-7, "N");
    expectRelNear(fit.bias_instability.value, kB, 1e-6, "B");
    expectRelNear(fit.rate_random_walk.value, kK, 1e-6, "K");
    EXPECT_EQ(fit.dof, static_cast<int>(curve.size()) - 5);  // 4 coefficients + τ_m
    EXPECT_LT(fit.markov_tau.lo, fit.markov_tau.value);
    EXPECT_GT(fit.markov_tau.hi, fit.markov_tau.value);
  }
}

TEST(AllanFitAnalytic, FullModelWithSearchedTauRecoversEverything) {
  const std::vector<Point> curve = analyticCurve(fromTerms(kQ, kN, kB, kK, kR, kSigmaGm, 60.0));
  FitOptions o;
  o.gauss_markov = true;
  const NoiseFit fit = fitNoiseTerms(curve, o);
  expectRelNear(fit.markov_tau.value, 60.0, 1e-5, "τ_m");
  expectRelNear(fit.markov_sigma.value, kSigmaGm, 1e-5, "σ_GM");
  expectRelNear(fit.quantization.value, kQ, 1e-5, "Q");
  expectRelNear(fit.white_rate.value, kN, 1e-6, "N");
  expectRelNear(fit.bias_instability.value, kB, 1e-5, "B");
  expectRelNear(fit.rate_random_walk.value, kK, 1e-5, "K");
  expectRelNear(fit.rate_ramp.value, kR, 1e-5, "R");
}

// ---------------------------------------------------------------------------------------------
// Non-negativity.

// σ² = c_N/τ + c_B − δτ (positive over the curve): the unconstrained least-squares RRW
// coefficient is −δ. The NNLS must put K exactly at 0 and then give the same N and B as a fit
// without the RRW term (the KKT point of the constrained problem is the reduced problem's optimum).
TEST(AllanFitNonNegativity, DroopingCurveGivesZeroRrwNotNegative) {
  Coefficients truth = fromTerms(0, kN, kB, 0, 0, 0, 60.0);
  std::vector<Point> curve = analyticCurve(truth);
  const double delta = 0.5 * truth.b / curve.back().tau;  // σ² still > c_B/2 at the last point
  for (Point& p : curve) p.deviation = std::sqrt(modelAvar(truth, p.tau) - delta * p.tau);

  // The premise: an unconstrained weighted LS on {τ⁻¹, 1, τ} gives a negative RRW coefficient.
  Eigen::MatrixXd a(static_cast<Eigen::Index>(curve.size()), 3);
  Eigen::VectorXd y(a.rows());
  for (Eigen::Index i = 0; i < a.rows(); ++i) {
    const Point& p = curve[static_cast<std::size_t>(i)];
    const double w = std::sqrt(p.edf / 2) / (p.deviation * p.deviation);
    a.row(i) << w / p.tau, w, w * p.tau;
    y(i) = w * p.deviation * p.deviation;
  }
  const Eigen::Vector3d c_free = a.colPivHouseholderQr().solve(y);
  ASSERT_LT(c_free(2), 0.0);
  EXPECT_NEAR(c_free(2), -delta, 1e-6 * delta);

  const NoiseFit with_k = fitNoiseTerms(curve, onlyTerms(false, true, true, true, false));
  const NoiseFit without_k = fitNoiseTerms(curve, onlyTerms(false, true, true, false, false));
  EXPECT_TRUE(with_k.rate_random_walk.fitted);
  EXPECT_EQ(with_k.rate_random_walk.value, 0.0);
  EXPECT_EQ(with_k.rate_random_walk.lo, 0.0);
  // A clamped term still reports how large the data allow it to be.
  EXPECT_GT(with_k.rate_random_walk.hi, 0.0);
  EXPECT_TRUE(std::isfinite(with_k.rate_random_walk.hi));
  expectRelNear(with_k.white_rate.value, without_k.white_rate.value, 1e-10, "N with/without K");
  expectRelNear(with_k.bias_instability.value, without_k.bias_instability.value, 1e-10, "B with/without K");
  EXPECT_NEAR(with_k.chi_square, without_k.chi_square, 1e-9 * without_k.chi_square);
  EXPECT_GT(with_k.chi_square, 0.0);
}

// Terms absent from exact data come out exactly 0 (not ±rounding, not NaN from sqrt of < 0).
TEST(AllanFitNonNegativity, AbsentTermsOfExactDataAreExactlyZero) {
  const std::vector<Point> curve = analyticCurve(fromTerms(0, kN, kB, 0, 0, 0, 60.0));
  const NoiseFit fit = fitNoiseTerms(curve);
  EXPECT_EQ(fit.quantization.value, 0.0);
  EXPECT_EQ(fit.rate_random_walk.value, 0.0);
  EXPECT_EQ(fit.rate_ramp.value, 0.0);
  expectRelNear(fit.white_rate.value, kN, 1e-9, "N");
  expectRelNear(fit.bias_instability.value, kB, 1e-9, "B");
  for (const Term* t : {&fit.quantization, &fit.rate_random_walk, &fit.rate_ramp}) {
    EXPECT_TRUE(std::isfinite(t->hi));
    EXPECT_EQ(t->lo, 0.0);
  }
}

// GM enabled on data without any Markov process: σ_GM = 0, and τ_m is then unknown.
TEST(AllanFitNonNegativity, MarkovTermAbsentGivesZeroSigmaAndUnknownTau) {
  const std::vector<Point> curve = analyticCurve(fromTerms(0, kN, 0, kK, 0, 0, 60.0));
  FitOptions o = onlyTerms(false, true, false, true, false);
  o.gauss_markov = true;
  const NoiseFit fit = fitNoiseTerms(curve, o);
  EXPECT_EQ(fit.markov_sigma.value, 0.0);
  EXPECT_FALSE(fit.markov_tau.fitted);  // no τ_m is printed for an absent process
  expectRelNear(fit.white_rate.value, kN, 1e-9, "N");
  expectRelNear(fit.rate_random_walk.value, kK, 1e-9, "K");
}

// ---------------------------------------------------------------------------------------------
// Intervals: a one-term fit has a closed-form coefficient variance. With w_i = sqrt(edf_i/2)/σ²_i
// and basis 1/τ_i on σ²_i = c_N/τ_i: Σ w_i² τ_i⁻² = Σ (edf_i/2)/c_N², so s_c = c_N sqrt(2/Σ edf).
TEST(AllanFitIntervals, OneTermIntervalMatchesClosedFormCovariance) {
  const std::vector<Point> curve = analyticCurve(fromTerms(0, kN, 0, 0, 0, 0, 60.0));
  double sum_edf = 0.0;
  for (const Point& p : curve) sum_edf += p.edf;
  const double c_n = kN * kN;
  const double s_c = c_n * std::sqrt(2.0 / sum_edf);
  for (double confidence : {0.683, 0.95, 0.999}) {
    FitOptions o = onlyTerms(false, true, false, false, false);
    o.confidence = confidence;
    const NoiseFit fit = fitNoiseTerms(curve, o);
    const double z = std::sqrt(chiSquareQuantile(confidence, 1.0));  // two-sided normal quantile
    expectRelNear(fit.white_rate.lo, std::sqrt(c_n - z * s_c), 1e-9, "lo");
    expectRelNear(fit.white_rate.hi, std::sqrt(c_n + z * s_c), 1e-9, "hi");
  }
  EXPECT_NEAR(std::sqrt(chiSquareQuantile(0.95, 1.0)), 1.959964, 1e-6);
}

// The lower bound is clipped at 0 when z s_c exceeds the coefficient (a barely-present term).
TEST(AllanFitIntervals, LowerBoundClippedAtZero) {
  // A quantization term of ~1e-3 of the σ² at the shortest τ: far below its uncertainty.
  const std::vector<Point> curve = analyticCurve(fromTerms(1e-9, kN, kB, kK, 0, 0, 60.0));
  FitOptions o = onlyTerms(true, true, true, true, false);
  o.confidence = 0.95;
  const NoiseFit fit = fitNoiseTerms(curve, o);
  expectRelNear(fit.quantization.value, 1e-9, 1e-4, "Q");
  EXPECT_EQ(fit.quantization.lo, 0.0);
  EXPECT_GT(fit.quantization.hi, 1e-9);
}

TEST(AllanFitInputs, RefusesBadCurvesAndOptions) {
  std::vector<Point> curve = analyticCurve(fromTerms(0, kN, 0, 0, 0, 0, 60.0));
  FitOptions o;
  o.confidence = 1.0;
  EXPECT_THROW(fitNoiseTerms(curve, o), std::invalid_argument);
  EXPECT_THROW(fitNoiseTerms({}), std::invalid_argument);
  EXPECT_THROW(fitNoiseTerms(curve, onlyTerms(false, false, false, false, false)), std::invalid_argument);
  FitOptions gm;
  gm.gauss_markov = true;
  gm.markov_tau_s = -1.0;
  EXPECT_THROW(fitNoiseTerms(curve, gm), std::invalid_argument);
  std::vector<Point> three(curve.begin(), curve.begin() + 3);
  EXPECT_THROW(fitNoiseTerms(three), std::invalid_argument);  // 3 points, 5 coefficients
  curve[4].edf = 0.0;
  EXPECT_THROW(fitNoiseTerms(curve), std::invalid_argument);
  curve[4].edf = 10.0;
  curve[2].deviation = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(fitNoiseTerms(curve), std::invalid_argument);
  EXPECT_THROW(graphicalReadings(curve), std::invalid_argument);
  EXPECT_THROW(modelDeviation(NoiseFit{}, 0.0), std::invalid_argument);
}

// ---------------------------------------------------------------------------------------------
// Graphical readings (IEEE Std 952 Annex C).

TEST(AllanReadings, WhiteRateCurveReadsNAtOneSecond) {
  const Readings r = graphicalReadings(analyticCurve(fromTerms(0, kN, 0, 0, 0, 0, 60.0)));
  ASSERT_TRUE(r.arw_at_1s.has_value());
  expectRelNear(*r.arw_at_1s, kN, 1e-12, "N reading");
  EXPECT_FALSE(r.rrw_at_3s.has_value());         // no +½ region
  EXPECT_FALSE(r.bias_instability.has_value());  // still falling at the longest τ: no floor seen
}

TEST(AllanReadings, RandomWalkCurveReadsKAtThreeSeconds) {
  const Readings r = graphicalReadings(analyticCurve(fromTerms(0, 0, 0, kK, 0, 0, 60.0)));
  ASSERT_TRUE(r.rrw_at_3s.has_value());
  expectRelNear(*r.rrw_at_3s, kK, 1e-12, "K reading");
  EXPECT_FALSE(r.arw_at_1s.has_value());
  EXPECT_FALSE(r.bias_instability.has_value());  // minimum at the shortest τ, rising
}

TEST(AllanReadings, FlatFloorReadsSigmaMinOver0664) {
  // Pure flicker floor: σ = 0.6643 B everywhere; the IEEE rule B = σ_min/0.664 reads 1.0004 B.
  const std::vector<Point> flat = analyticCurve(fromTerms(0, 0, kB, 0, 0, 0, 60.0));
  const Readings r = graphicalReadings(flat);
  ASSERT_TRUE(r.bias_instability.has_value());
  expectRelNear(*r.bias_instability, flat.front().deviation / 0.664, 1e-12, "B reading");
  expectRelNear(*r.bias_instability, kB * std::sqrt(2 * kLn2 / units::kPi) / 0.664, 1e-12, "B reading vs B");

  // White + floor + RRW: the floor is the interior minimum, the lines are read in the outer runs.
  const Coefficients bowl = fromTerms(0, kN, kB, kK, 0, 0, 60.0);
  const std::vector<Point> curve = analyticCurve(bowl);
  std::size_t k_min = 0;
  for (std::size_t i = 0; i < curve.size(); ++i)
    if (curve[i].deviation < curve[k_min].deviation) k_min = i;
  const Readings b = graphicalReadings(curve);
  ASSERT_TRUE(b.bias_instability.has_value());
  expectRelNear(*b.bias_instability, curve[k_min].deviation / 0.664, 1e-12, "bowl B reading");
  EXPECT_EQ(b.tau_min, curve[k_min].tau);
  // The ±½ lines are fitted where the curve is within ±0.1 of those slopes, so the other terms
  // bias them a little: N reads high by the floor's share at short τ, K by the floor at long τ.
  ASSERT_TRUE(b.arw_at_1s.has_value());
  ASSERT_TRUE(b.rrw_at_3s.has_value());
  EXPECT_GT(*b.arw_at_1s, kN);
  EXPECT_LT(*b.arw_at_1s, 1.05 * kN);
  EXPECT_GT(*b.rrw_at_3s, kK);
  EXPECT_LT(*b.rrw_at_3s, 1.25 * kK);
}

// A Markov bump shows −½ beyond its peak (N_apparent = σ_GM sqrt(2τ_m)); the ARW reading must come
// from the short-τ white region, not from that tail.
TEST(AllanReadings, ArwReadingIgnoresTheMarkovTail) {
  const std::vector<Point> curve = analyticCurve(fromTerms(0, kN, 0, 0, 0, kSigmaGm, 60.0));
  const Readings r = graphicalReadings(curve);
  ASSERT_TRUE(r.arw_at_1s.has_value());
  const double tail_n = kSigmaGm * std::sqrt(2.0 * 60.0);
  ASSERT_GT(std::abs(tail_n / kN - 1.0), 0.1);  // the tail line would read a different N
  EXPECT_LT(std::abs(*r.arw_at_1s / kN - 1.0), 0.03);
}

// ---------------------------------------------------------------------------------------------
// Data from estimation's own IMU simulator: Table 1R gyro (docs/theory.md §2.5: N = 0.008 deg/√h,
// K = 0.8 deg/h/√h, σ_GM = 0.1 deg/h, τ_m = 60 s, plus a random-constant bias), static and
// level, 3-h records at 10 Hz, OADEV at octave cluster sizes (0.1 … 819 s).
//
// Expectation. The model has no quantization, flicker floor or ramp, so the fit uses N + K + GM.
// §12.3 (caution, Part 4): in a 3-h record the RRW and the Markov +½ branch are confounded —
// a free τ_m wanders (43 s for one record) and drags K; with τ_m fixed at the true 60 s a single
// record still gave K = 0.91, and 24 pooled curves recovered N, K and σ_GM to < 1 %. So: τ_m
// fixed at 60 s, and 8 records × 3 independent axes pooled (AVAR averaged per τ, edf summed,
// which is what averaging independent estimates does to the variance 2σ⁴/edf). The constant
// (Earth rate + turn-on bias) does not change an AVAR, so each axis's mean is just removed.
// N is fixed by ~2·10⁶ samples of white rate at τ ≤ 1 s: its relative σ is ~0.1 %, so 2 % is a
// loose check. K and σ_GM are checked against the fit's own 95 % intervals (which must then not
// be vacuous: relative half-width below 25 %), the free-τ_m fit against its τ_m interval.

struct PooledData {
  std::vector<Point> pooled;               ///< 24 curves averaged
  std::vector<std::vector<Point>> single;  ///< each axis of each record
};

const PooledData& simulatedCurves() {
  static const PooledData data = [] {
    constexpr int kNumRecords = 8;
    constexpr int kSamples = 108000;
    SimulationConfig config;
    config.site = Parameters::reference().site;
    config.errors = Parameters::reference().imu;
    config.sample_rate = kRate;
    const std::vector<std::int64_t> m = octaveClusterSizes(kSamples);
    PooledData out;
    for (int record = 0; record < kNumRecords; ++record) {
      ImuSimulator sim(config, 20260301u + static_cast<std::uint64_t>(record));
      std::vector<std::vector<double>> rate(3, std::vector<double>(kSamples));
      for (int k = 0; k < kSamples; ++k) {
        const ImuSample s = sim.next();
        for (int axis = 0; axis < 3; ++axis)
          rate[static_cast<std::size_t>(axis)][static_cast<std::size_t>(k)] = s.dtheta(axis) / s.dt;
      }
      for (std::vector<double>& y : rate) {
        double mean = 0.0;
        for (double v : y) mean += v;
        mean /= kSamples;
        for (double& v : y) v -= mean;
        out.single.push_back(deviation(y, kRate, m));
      }
    }
    out.pooled = out.single.front();
    for (std::size_t i = 0; i < out.pooled.size(); ++i) {
      double sum_var = 0.0, sum_edf = 0.0;
      for (const std::vector<Point>& c : out.single) {
        sum_var += c[i].deviation * c[i].deviation;
        sum_edf += c[i].edf;
      }
      out.pooled[i].deviation = std::sqrt(sum_var / static_cast<double>(out.single.size()));
      out.pooled[i].edf = sum_edf;
    }
    return out;
  }();
  return data;
}

FitOptions markovOptions(std::optional<double> tau_m) {
  FitOptions o = onlyTerms(false, true, false, true, false);
  o.gauss_markov = true;
  o.markov_tau_s = tau_m;
  o.confidence = 0.95;
  return o;
}

void expectInside(const Term& t, double truth, const char* what) {
  EXPECT_LE(t.lo, truth) << what << " = " << t.value << " [" << t.lo << ", " << t.hi << "]";
  EXPECT_GE(t.hi, truth) << what << " = " << t.value << " [" << t.lo << ", " << t.hi << "]";
}

TEST(AllanFitSimulator, PooledRecordsRecoverTable1RWithMarkovTauFixed) {
  const GyroErrorModel truth = Parameters::reference().imu.gyro;
  const NoiseFit fit = fitNoiseTerms(simulatedCurves().pooled, markovOptions(truth.markov_tau));
  const double n = fit.white_rate.value / units::kDegPerRootHour;
  const double k = fit.rate_random_walk.value / units::kDegPerHourPerRootHour;
  const double s = fit.markov_sigma.value / units::kDegPerHour;
  RecordProperty("N_deg_per_root_h", std::to_string(n));
  RecordProperty("K_deg_per_h_per_root_h", std::to_string(k));
  RecordProperty("sigma_gm_deg_per_h", std::to_string(s));
  std::printf(
      "pooled, tau_m fixed: N %.5f [%.5f, %.5f] deg/rt-h, K %.4f [%.4f, %.4f] deg/h/rt-h, "
      "sigma_GM %.4f [%.4f, %.4f] deg/h, chi2 %.1f / %d\n",
      n, fit.white_rate.lo / units::kDegPerRootHour, fit.white_rate.hi / units::kDegPerRootHour, k,
      fit.rate_random_walk.lo / units::kDegPerHourPerRootHour, fit.rate_random_walk.hi / units::kDegPerHourPerRootHour,
      s, fit.markov_sigma.lo / units::kDegPerHour, fit.markov_sigma.hi / units::kDegPerHour, fit.chi_square, fit.dof);
  EXPECT_NEAR(fit.white_rate.value, truth.arw, 0.02 * truth.arw);
  expectInside(fit.rate_random_walk, truth.rrw, "K");
  expectInside(fit.markov_sigma, truth.markov_sigma, "σ_GM");
  EXPECT_LT(fit.rate_random_walk.hi - fit.rate_random_walk.lo, 0.5 * truth.rrw);
  EXPECT_LT(fit.markov_sigma.hi - fit.markov_sigma.lo, 0.5 * truth.markov_sigma);
}

TEST(AllanFitSimulator, PooledRecordsWithSearchedTauCoverTheTruth) {
  const GyroErrorModel truth = Parameters::reference().imu.gyro;
  const NoiseFit fit = fitNoiseTerms(simulatedCurves().pooled, markovOptions(std::nullopt));
  std::printf(
      "pooled, tau_m searched: tau_m %.1f [%.1f, %.1f] s, K %.4f [%.4f, %.4f], sigma_GM %.4f [%.4f, %.4f], "
      "N %.5f\n",
      fit.markov_tau.value, fit.markov_tau.lo, fit.markov_tau.hi,
      fit.rate_random_walk.value / units::kDegPerHourPerRootHour,
      fit.rate_random_walk.lo / units::kDegPerHourPerRootHour, fit.rate_random_walk.hi / units::kDegPerHourPerRootHour,
      fit.markov_sigma.value / units::kDegPerHour, fit.markov_sigma.lo / units::kDegPerHour,
      fit.markov_sigma.hi / units::kDegPerHour, fit.white_rate.value / units::kDegPerRootHour);
  EXPECT_NEAR(fit.white_rate.value, truth.arw, 0.02 * truth.arw);
  expectInside(fit.markov_tau, truth.markov_tau, "τ_m");
  expectInside(fit.rate_random_walk, truth.rrw, "K");
  expectInside(fit.markov_sigma, truth.markov_sigma, "σ_GM");
}

// One axis of one record, τ_m fixed: the §12.3 single-record case (K = 0.91 there). K scatters
// by ~15 % per record. The fit treats the τ points as independent, but overlapping AVARs at
// neighbouring octaves are positively correlated (χ²/dof ≈ 0.6 here, where independent points
// would give ≈ 1), so the reported σ_K is ≈ 0.7–0.8 of the actual scatter: over 120 simulated
// curves (3 seed sets) the nominal 95 % interval held the truth for K in 94 (78 %), for σ_GM in
// 106 (88 %). This test pins that calibration loosely: at least half the 24 curves (the seed
// here gives 15 for K, 20 for σ_GM); intervals a further factor 3 too narrow would cover ≈ 40 %.
TEST(AllanFitSimulator, SingleRecordIntervalsAreRoughlyCalibrated) {
  const GyroErrorModel truth = Parameters::reference().imu.gyro;
  int k_inside = 0, s_inside = 0;
  const std::vector<std::vector<Point>>& curves = simulatedCurves().single;
  for (const std::vector<Point>& c : curves) {
    const NoiseFit fit = fitNoiseTerms(c, markovOptions(truth.markov_tau));
    EXPECT_NEAR(fit.white_rate.value, truth.arw, 0.03 * truth.arw);  // N's σ ≈ 0.5 % per curve
    k_inside += fit.rate_random_walk.lo <= truth.rrw && truth.rrw <= fit.rate_random_walk.hi;
    s_inside += fit.markov_sigma.lo <= truth.markov_sigma && truth.markov_sigma <= fit.markov_sigma.hi;
  }
  std::printf("single curves: truth inside the 95%% interval for K %d/%zu, sigma_GM %d/%zu\n", k_inside, curves.size(),
              s_inside, curves.size());
  EXPECT_GE(k_inside, 12);
  EXPECT_GE(s_inside, 12);
}

}  // namespace
}  // namespace nf::est::allan
