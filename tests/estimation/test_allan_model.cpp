// fitNoiseModel on simulated records with the features of real gyros (issue 14): band-limited
// output, a spectral line, spikes, quantization, flicker, a bump the model cannot follow, a record
// too short for RRW. Every figure is checked against an independent result: the generating
// parameters, or the IEEE graphical reading computed here from its own curve (σ at exactly
// τ = 1 s for ARW, the minimum of a dense curve / 0.664 for B).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <vector>

#include "independent_noise.h"
#include "nf/core/units.h"
#include "nf/estimation/allan.h"
#include "nf/estimation/allan_fit.h"
#include "nf/estimation/gyro_record.h"
#include "nf/estimation/statistics.h"

namespace nf::est::allan {
namespace {

constexpr double kRateHz = 100.0;
constexpr double kDegH = units::kDegPerHour;
// An ADIS16405-like axis (deg/h units): N = 2 deg/√h, B = 30 deg/h, K = 60 deg/h/√h.
constexpr double kN = 2.0 * units::kDegPerRootHour;
constexpr double kB = 30.0 * kDegH;
constexpr double kK = 60.0 * units::kDegPerHourPerRootHour;

GyroRecordConfig adisLike(double duration_s = 7200.0) {
  GyroRecordConfig c;
  c.sample_rate_hz = kRateHz;
  c.duration_s = duration_s;
  c.arw = kN;
  c.bias_instability = kB;
  c.rrw = kK;
  return c;
}

struct Case {
  std::vector<double> deg_h;  ///< rate [deg/h]
  std::vector<Point> curve;   ///< octave OADEV [deg/h]
  ModelFit fit;
  double arw_1s = 0.0;    ///< σ(1 s) [deg/h] = N [deg/h·√s] where ARW dominates at 1 s
  double slope_1s = 0.0;  ///< local log-log slope over 0.5 … 2 s
  double graphical_b = std::numeric_limits<double>::quiet_NaN();  ///< [deg/h]; NaN: no minimum
};

Case analyse(std::vector<double> rate_rad_s, const FitOptions& terms = {}) {
  Case c;
  c.deg_h = std::move(rate_rad_s);
  for (double& v : c.deg_h) v /= kDegH;
  const auto n = static_cast<std::int64_t>(c.deg_h.size());
  c.curve = deviation(c.deg_h, kRateHz, octaveClusterSizes(n));
  ModelFitOptions o;
  o.terms = terms;
  c.fit = fitNoiseModel(c.curve, o);
  const std::vector<Point> around =
      deviation(c.deg_h, kRateHz,
                {static_cast<std::int64_t>(kRateHz / 2), static_cast<std::int64_t>(kRateHz),
                 static_cast<std::int64_t>(2 * kRateHz)});
  c.arw_1s = around[1].deviation;
  c.slope_1s = std::log(around[2].deviation / around[0].deviation) / std::log(4.0);
  const std::vector<Point> dense = deviation(c.deg_h, kRateHz, perDecadeClusterSizes(n, 10));
  const auto it = std::min_element(dense.begin(), dense.end(),
                                   [](const Point& a, const Point& b) { return a.deviation < b.deviation; });
  if (it != dense.begin() && it + 1 != dense.end()) c.graphical_b = it->deviation / 0.664;
  return c;
}

/// N in deg/h·√s from the fit in deg/h input units (N·√s has the input unit).
void report(const char* name, const Case& c) {
  const NoiseFit& f = c.fit.fit;
  std::printf(
      "%-14s tau %.3g..%.4g s  N %.4g [%.4g, %.4g] (1-s %.4g)  B %s%.4g [%.4g, %.4g] (graphical %.4g)"
      "  K %s%.4g [%.4g, %.4g]  Q %s%.4g  chi2/dof %.3g (thr %.3g)%s%s\n",
      name, c.fit.tau_lo, c.fit.tau_hi, f.white_rate.value, f.white_rate.lo, f.white_rate.hi, c.arw_1s,
      f.bias_instability.resolved ? "" : "nr<",
      f.bias_instability.resolved ? f.bias_instability.value : f.bias_instability.hi, f.bias_instability.lo,
      f.bias_instability.hi, c.graphical_b, f.rate_random_walk.resolved ? "" : "nr<",
      f.rate_random_walk.resolved ? f.rate_random_walk.value : f.rate_random_walk.hi, f.rate_random_walk.lo,
      f.rate_random_walk.hi, f.quantization.resolved ? "" : "nr<",
      f.quantization.resolved ? f.quantization.value : f.quantization.hi, c.fit.reduced_chi_square,
      c.fit.misfit_threshold, c.fit.misfit ? " MISFIT" : "", c.fit.record_too_short ? " SHORT" : "");
  std::printf("    GM %s%.4g tau_m %.4g  R %s%.4g\n", f.markov_sigma.resolved ? "" : "nr<",
              f.markov_sigma.resolved ? f.markov_sigma.value : f.markov_sigma.hi, f.markov_tau.value,
              f.rate_ramp.resolved ? "" : "nr<", f.rate_ramp.resolved ? f.rate_ramp.value : f.rate_ramp.hi);
  for (const std::string& w : c.fit.warnings) std::printf("    warning: %s\n", w.c_str());
}

/// The acceptance: B within ±30 % of the graphical reading, and N within ±10 % of the 1-s
/// reading where that reading exists (IEEE 952 reads the −½ line at 1 s: the local slope there
/// must be −½ ± 0.1; with a strong floor the curve at 1 s is not the ARW line).
void expectAcceptance(const Case& c, const char* name) {
  const NoiseFit& f = c.fit.fit;
  ASSERT_TRUE(f.white_rate.resolved) << name;
  if (c.slope_1s > -0.6 && c.slope_1s < -0.4) {
    EXPECT_NEAR(f.white_rate.value, c.arw_1s, 0.10 * c.arw_1s) << name;
  }
  ASSERT_TRUE(std::isfinite(c.graphical_b)) << name;
  ASSERT_TRUE(f.bias_instability.resolved) << name;
  EXPECT_NEAR(f.bias_instability.value, c.graphical_b, 0.30 * c.graphical_b) << name;
}

TEST(AllanModel, CleanRecordMeetsTheAcceptanceWithoutAFlag) {
  // 95 %: a single record's 68 % interval misses the truth one time in three by construction.
  FitOptions terms;
  terms.confidence = 0.95;
  const Case c = analyse(simulateGyroRecord(adisLike(), 11).rate, terms);
  report("clean", c);
  expectAcceptance(c, "clean");
  EXPECT_FALSE(c.fit.misfit);
  EXPECT_EQ(c.fit.first, 0u);
  // The generating parameters inside the intervals (deg/h·√s, deg/h, deg/h/√s).
  const NoiseFit& f = c.fit.fit;
  EXPECT_LE(f.white_rate.lo, kN / kDegH);
  EXPECT_GE(f.white_rate.hi, kN / kDegH);
  EXPECT_LE(f.bias_instability.lo, kB / kDegH);
  EXPECT_GE(f.bias_instability.hi, kB / kDegH);
  EXPECT_FALSE(f.quantization.resolved);  // none was generated
}

TEST(AllanModel, BandLimitedShortTauRegionIsLeftOut) {
  GyroRecordConfig g = adisLike();
  g.lowpass_hz = 8.0;
  const Case c = analyse(simulateGyroRecord(g, 12).rate);
  report("band-limited", c);
  // The first-order filter's time constant is 1/(2π·8 Hz) = 20 ms: the curve below ~0.1 s is not
  // the ARW line.
  EXPECT_GT(c.fit.first, 0u);
  EXPECT_GE(c.fit.tau_lo, 0.04);
  EXPECT_FALSE(c.fit.short_tau_reason.empty());
  expectAcceptance(c, "band-limited");
}

TEST(AllanModel, SpectralLineRegionIsLeftOut) {
  GyroRecordConfig g = adisLike();
  g.line_hz = 20.0;
  g.line_amplitude = 3000.0 * kDegH;  // dominates the ARW (1200 deg/h per sample) at short τ
  const Case c = analyse(simulateGyroRecord(g, 13).rate);
  report("20 Hz line", c);
  EXPECT_GT(c.fit.first, 0u);
  // The line's tail beyond the points left out oscillates as sin⁴(π f τ)/(π f τ)², which no term
  // follows: with the covariance of the estimates that is a misfit (χ²/dof ≈ 60; the fit that
  // took the points as independent saw 1.06 and said nothing). N still reads the ARW; B, which
  // competes with the tail and a Markov term, is either near the graphical reading or not
  // resolved with a bound that holds the generating 30 deg/h.
  EXPECT_TRUE(c.fit.misfit);
  const NoiseFit& f = c.fit.fit;
  ASSERT_TRUE(f.white_rate.resolved);
  EXPECT_NEAR(f.white_rate.value, c.arw_1s, 0.10 * c.arw_1s);
  if (f.bias_instability.resolved) {
    EXPECT_NEAR(f.bias_instability.value, c.graphical_b, 0.30 * c.graphical_b);
  } else {
    EXPECT_GE(f.bias_instability.hi, kB / kDegH);
  }
}

TEST(AllanModel, SpikesAreCountedAndDespikingRestoresTheArw) {
  GyroRecordConfig g = adisLike();
  g.spike_probability = 1e-4;
  g.spike_amplitude = 60000.0 * kDegH;  // 50σ of a 100-Hz sample
  const GyroRecord rec = simulateGyroRecord(g, 14);
  std::vector<double> rate = rec.rate;
  const SpikeReport seen = findSpikes(rate, 10.0, false);
  EXPECT_EQ(seen.count, rec.spikes);  // every 50-100σ spike, and no Gaussian sample, beyond 10σ
  const Case raw = analyse(rate);
  report("spikes", raw);
  const SpikeReport replaced = findSpikes(rate, 10.0, true);
  EXPECT_EQ(replaced.count, rec.spikes);
  EXPECT_EQ(findSpikes(rate, 10.0, false).count, 0);
  const Case clean = analyse(rate);
  report("despiked", clean);
  // Spikes are white: N² grows by their variance × dt, p·E[a²]·dt with |a| uniform in [1, 2]·A.
  const double spike_var = g.spike_probability * g.spike_amplitude * g.spike_amplitude * 7.0 / 3.0;
  const double inflated = std::sqrt(kN * kN + spike_var / kRateHz) / kDegH;
  EXPECT_NEAR(raw.fit.fit.white_rate.value, inflated, 0.03 * inflated);
  EXPECT_NEAR(clean.fit.fit.white_rate.value, kN / kDegH, 0.03 * kN / kDegH);
  expectAcceptance(clean, "despiked");
}

TEST(AllanModel, QuantizationIsResolved) {
  GyroRecordConfig g = adisLike();
  // An LSB of 1.5× the per-sample angle noise (12 deg/h·s = 0.0033°): the noise dithers the
  // quantizer, so its error is white phase (Q = q/√12). A coarser LSB is not (findings in allan.md).
  g.angle_lsb = 0.005 * units::kRadPerDeg;
  const Case c = analyse(simulateGyroRecord(g, 15).rate);
  report("quantized", c);
  const double q_deg_h_s = g.angle_lsb / std::sqrt(12.0) / kDegH;  // Q [rad] in deg/h·s
  ASSERT_TRUE(c.fit.fit.quantization.resolved);
  EXPECT_NEAR(c.fit.fit.quantization.value, q_deg_h_s, 0.10 * q_deg_h_s);
  expectAcceptance(c, "quantized");
}

TEST(AllanModel, FlickerDominatedAxis) {
  GyroRecordConfig g = adisLike();
  g.arw = 0.3 * units::kDegPerRootHour;
  g.rrw = 0.0;
  const Case c = analyse(simulateGyroRecord(g, 16).rate);
  report("flicker", c);
  expectAcceptance(c, "flicker");
  EXPECT_NEAR(c.fit.fit.bias_instability.value, kB / kDegH, 0.15 * kB / kDegH);
  EXPECT_NEAR(c.fit.fit.white_rate.value, g.arw / kDegH, 0.05 * g.arw / kDegH);
  EXPECT_FALSE(c.fit.fit.rate_random_walk.resolved && c.fit.fit.rate_random_walk.lo > 0.0);
}

TEST(AllanModel, ABumpTheModelCannotFollowIsFlagged) {
  GyroRecordConfig g = adisLike();
  g.line_hz = 0.02;
  g.line_amplitude = 40.0 * kDegH;  // a 50-s oscillation (a thermal cycle): a bump at τ ~ 25 s
  const Case c = analyse(simulateGyroRecord(g, 17).rate);
  report("50-s cycle", c);
  EXPECT_TRUE(c.fit.misfit);
  EXPECT_GT(c.fit.interval_scale, 1.0);
  EXPECT_FALSE(c.fit.warnings.empty());
}

TEST(AllanModel, SixtySecondsIsTooShortForRrw) {
  const Case c = analyse(simulateGyroRecord(adisLike(60.0), 18).rate);
  report("60 s", c);
  EXPECT_TRUE(c.fit.record_too_short);
  EXPECT_FALSE(c.fit.fit.rate_random_walk.resolved);
  EXPECT_NEAR(c.fit.fit.white_rate.value, c.arw_1s, 0.10 * c.arw_1s);
}

TEST(AllanModel, LongTauPointsWithFewClustersAreLeftOut) {
  const Case c = analyse(simulateGyroRecord(adisLike(3600.0), 19).rate);
  const double samples = 3600.0 * kRateHz;
  ASSERT_LT(c.fit.last + 1, c.curve.size());
  EXPECT_GE(samples / static_cast<double>(c.curve[c.fit.last].m), 16.0);
  EXPECT_LT(samples / static_cast<double>(c.curve[c.fit.last + 1].m), 16.0);
}

// A point with an enormous EDF that is 3 % off the model must not drag N (the floor caps its
// weight at that of a 5 % point); without the floor it does.
TEST(AllanModel, HugeEdfPointCannotDecideTheFit) {
  std::vector<Point> curve;
  for (int j = 0; j < 16; ++j) {
    Point p;
    p.m = std::int64_t{1} << j;
    p.tau = static_cast<double>(p.m) / kRateHz;
    p.deviation = std::sqrt(4.0 / p.tau + 1.0);
    p.edf = j == 0 ? 1e8 : 1e6 / static_cast<double>(p.m);
    p.terms = 1000000 - 2 * p.m + 1;
    curve.push_back(p);
  }
  curve[0].deviation *= 1.03;
  FitOptions o;
  o.quantization = o.rate_random_walk = o.rate_ramp = false;
  o.relative_sigma_floor = 0.05;
  const double with_floor = fitNoiseTerms(curve, o).white_rate.value;
  o.relative_sigma_floor = 0.0;
  const double without = fitNoiseTerms(curve, o).white_rate.value;
  EXPECT_NEAR(with_floor, 2.0, 0.005 * 2.0);
  EXPECT_GT(std::abs(without - 2.0), 0.01 * 2.0);
}

// ---------------------------------------------------------------------------------------------
// Issue 23: statements that hold only with the covariance of the estimates. Records from the
// independent generator (independent_noise.h, checked against the closed forms by
// test_independent_noise), OADEV at 10 points per decade as the issue measured, 2e5 samples at
// 100 Hz (2000 s). Rate unit deg/h: N [deg/h·√s], B [deg/h], K [deg/h/√s].

using nf::testing::NoiseSpec;

struct Record {
  std::vector<Point> curve;
  ModelFit fit;
};

Record fitRecord(const NoiseSpec& spec, std::int64_t samples, std::uint64_t seed, const ModelFitOptions& o = {}) {
  Record r;
  r.curve =
      deviation(nf::testing::generateNoise(spec, samples, seed), spec.rate_hz, perDecadeClusterSizes(samples, 10));
  ModelFitOptions options = o;
  options.num_samples = samples;
  r.fit = fitNoiseModel(r.curve, options);
  return r;
}

NoiseSpec memsLike() {  // N 0.3 deg/√h, B 5 deg/h, K 20 deg/h/√h
  NoiseSpec s;
  s.arw = 18.0;
  s.flicker_b = 5.0;
  s.rrw = 20.0 / 60.0;
  return s;
}

// With the correlation of the 10-per-decade points in the fit, the reduced χ² of records whose
// noise the model holds follows χ²(dof)/dof: each record inside its two-sided 99.9 % band (the six
// together miss it 0.6 % of the time). Treated as independent, the points gave 0.1–0.4, below the
// band's lower end (≈ 0.4 at 33 dof).
TEST(AllanModelHonesty, ReducedChiSquareFollowsItsDistribution) {
  for (std::uint64_t seed = 0; seed < 6; ++seed) {
    const Record r = fitRecord(memsLike(), 200000, 2300 + seed);
    const int dof = r.fit.fit.dof;
    ASSERT_GT(dof, 20);
    const double lo = chiSquareQuantile(0.0005, dof) / dof, hi = chiSquareQuantile(0.9995, dof) / dof;
    EXPECT_GT(r.fit.reduced_chi_square, lo) << "seed " << seed << " dof " << dof;
    EXPECT_LT(r.fit.reduced_chi_square, hi) << "seed " << seed << " dof " << dof;
    EXPECT_FALSE(r.fit.misfit) << "seed " << seed;
  }
}

// No rate random walk and no ramp generated: neither may be claimed. The requirement is ≤ 5 % of
// records; over 16 records, 3 or more claims of one term happen with probability 4 % at a 5 % rate
// (and 0.1 % at the coverage benchmark's measured rate of < 1 %). The fit before claimed K in
// 20–28 % and a ramp in up to 17 % of such records.
TEST(AllanModelHonesty, TermsWithoutTruthAreNotClaimed) {
  NoiseSpec s = memsLike();
  s.rrw = 0.0;
  int k_claimed = 0, r_claimed = 0, q_claimed = 0;
  for (std::uint64_t seed = 0; seed < 16; ++seed) {
    const Record r = fitRecord(s, 200000, 2400 + seed);
    k_claimed += r.fit.fit.rate_random_walk.resolved;
    r_claimed += r.fit.fit.rate_ramp.resolved;
    q_claimed += r.fit.fit.quantization.resolved;
    // An unresolved term still has a finite bound, and the truth (0) is inside it.
    EXPECT_TRUE(std::isfinite(r.fit.fit.rate_random_walk.hi)) << "seed " << seed;
  }
  EXPECT_LE(k_claimed, 2);
  EXPECT_LE(r_claimed, 2);
  EXPECT_LE(q_claimed, 2);
}

// The chosen model's numbers come from its own covariance: B of a "no RRW" record (N 0.3 deg/√h,
// B 5 deg/h, 1e6 samples) equals the fixed-model GLS of the same terms on the same range
// (fitNoiseTerms with the correlation, which recomputes Σ from its own fit). Under the largest
// model's Σ, B came out 0.02–0.57 of its σ lower in each of these records (its free K, R and Markov
// terms follow the long-τ points up, and Σ then weighs those points less), which held the truth in
// 61 % / 90 % of the coverage benchmark's records at 68.3 % / 95 %.
TEST(AllanModelHonesty, ChosenModelIsFittedUnderItsOwnCovariance) {
  NoiseSpec s = memsLike();
  s.rrw = 0.0;
  for (std::uint64_t seed = 2600; seed < 2604; ++seed) {
    ModelFitOptions o;
    o.terms.confidence = 0.95;
    const Record r = fitRecord(s, 1000000, seed, o);
    ASSERT_FALSE(r.fit.misfit) << "seed " << seed;
    const NoiseFit& f = r.fit.fit;
    ASSERT_TRUE(f.bias_instability.resolved) << "seed " << seed;
    std::vector<Point> range(r.curve.begin() + static_cast<std::ptrdiff_t>(r.fit.first),
                             r.curve.begin() + static_cast<std::ptrdiff_t>(r.fit.last) + 1);
    FitOptions t;
    t.quantization = f.quantization.resolved;
    t.rate_random_walk = f.rate_random_walk.resolved;
    t.rate_ramp = f.rate_ramp.resolved;
    t.gauss_markov = f.markov_sigma.resolved;
    t.correlated = true;
    t.num_samples = 1000000;
    t.confidence = 0.95;
    const NoiseFit own = fitNoiseTerms(range, t);
    const double sd = 0.5 * (own.bias_instability.hi - own.bias_instability.lo) / 1.96;
    EXPECT_NEAR(f.bias_instability.value, own.bias_instability.value, 0.05 * sd) << "seed " << seed;
  }
}

// An RRW that the selection does not take (MEMS-like, K 20 deg/h/√h, 1e6 samples, 95 %): its
// upper bound holds the truth. The bound comes from Σ at the model with K at its bound; from the
// chosen model's Σ, which has no RRW variance, it was below the truth in 3 of the 7 unresolved
// records here (and in 17 of 41 of the coverage benchmark's). At a 5 % miss rate, 2 or more
// misses among 7 happen with probability 4 %.
TEST(AllanModelHonesty, UnresolvedRrwBoundHoldsItsTruth) {
  const double truth = memsLike().rrw;
  int unresolved = 0, missed = 0;
  for (std::uint64_t seed = 2600; seed < 2610; ++seed) {
    ModelFitOptions o;
    o.terms.confidence = 0.95;
    const Record r = fitRecord(memsLike(), 1000000, seed, o);
    const Term& k = r.fit.fit.rate_random_walk;
    if (k.resolved) continue;
    ++unresolved;
    missed += k.hi < truth;
    EXPECT_TRUE(std::isfinite(k.hi)) << "seed " << seed;
  }
  EXPECT_GE(unresolved, 4);
  EXPECT_LE(missed, 1) << "of " << unresolved;
}

// The rise of an RRW (MEMS-like, no ramp) is not claimed as a ramp: R = 0 is tested against the
// model with K free under that null's own Σ. Two records (the coverage benchmark's MEMS records
// 31 and 43) in which the fit before claimed R ≈ 0.012 deg/h/s with K not resolved. And a real
// ramp (0.0314 deg/h/s, its AVAR R²τ²/2 four times the RRW's at 300 s) is still resolved.
TEST(AllanModelHonesty, RrwRiseIsNotClaimedAsARamp) {
  for (std::uint64_t seed : {20261224u + 7919u * 31u, 20261224u + 7919u * 43u}) {
    const Record r = fitRecord(memsLike(), 1000000, seed);
    EXPECT_FALSE(r.fit.fit.rate_ramp.resolved) << "seed " << seed;
    EXPECT_TRUE(r.fit.fit.rate_random_walk.resolved) << "seed " << seed;
  }
  constexpr double kRampDegHPerS = 0.0314;
  for (std::uint64_t seed = 2600; seed < 2602; ++seed) {
    std::vector<double> y = nf::testing::generateNoise(memsLike(), 1000000, seed);
    for (std::size_t i = 0; i < y.size(); ++i) y[i] += kRampDegHPerS * static_cast<double>(i) / kRateHz;
    ModelFitOptions o;
    o.num_samples = 1000000;
    const ModelFit f = fitNoiseModel(deviation(y, kRateHz, perDecadeClusterSizes(1000000, 10)), o);
    ASSERT_TRUE(f.fit.rate_ramp.resolved) << "seed " << seed;
    EXPECT_NEAR(f.fit.rate_ramp.value, kRampDegHPerS, 0.2 * kRampDegHPerS) << "seed " << seed;
  }
}

// A Gauss–Markov bump (σ 2 deg/h, τ_m 30 s, beside an ARW of 0.1 deg/√h) without --markov: the
// default candidates include the term, so the bump is fitted as what it is and not as B (which the
// fit before reported at ±4 % in every such record) or K. σ and τ_m within 30 % and a factor 2
// (their spread in 1e6-sample records is ~6 % and ~15 %, bench_allan_coverage).
TEST(AllanModelHonesty, GaussMarkovBumpIsFittedAsGaussMarkov) {
  NoiseSpec s;
  s.arw = 6.0;
  s.gm_sigma = 2.0;
  s.gm_tau_s = 30.0;
  for (std::uint64_t seed = 0; seed < 3; ++seed) {
    const Record r = fitRecord(s, 1000000, 2500 + seed);
    const NoiseFit& f = r.fit.fit;
    ASSERT_TRUE(f.markov_sigma.resolved) << "seed " << seed;
    EXPECT_NEAR(f.markov_sigma.value, 2.0, 0.6) << "seed " << seed;
    EXPECT_GT(f.markov_tau.value, 15.0) << "seed " << seed;
    EXPECT_LT(f.markov_tau.value, 60.0) << "seed " << seed;
    EXPECT_FALSE(f.bias_instability.resolved) << "seed " << seed;
    EXPECT_FALSE(f.rate_random_walk.resolved) << "seed " << seed;
  }
}

// A curve that dips far below a flat floor over a few points (the Xsens record: the model
// 2.5–4× above the data at 200–500 s): B's floor alone, 0.664 B in ADEV, would lie above what
// those points allow, so B is not resolved, its upper bound is what the dip allows, and the fit
// says misfit. Analytic N + B curve of a 1e6-sample record at 100 Hz, EDF of white rate.
TEST(AllanModelHonesty, FlickerFloorAboveTheCurveIsNotResolved) {
  constexpr std::int64_t kSamples = 1000000;
  std::vector<Point> curve;
  for (std::int64_t m : perDecadeClusterSizes(kSamples, 10)) {
    Point p;
    p.m = m;
    p.tau = static_cast<double>(m) / 100.0;
    p.deviation = std::sqrt(400.0 / p.tau + 0.4413 * 900.0);  // N 20 deg/h·√s, B 30 deg/h
    if (p.tau > 150.0 && p.tau < 450.0) p.deviation /= 3.0;
    p.terms = kSamples + 1 - 2 * m;
    p.edf = overlappingAllanEdf(NoiseType::kWhiteRate, kSamples + 1, m);
    curve.push_back(p);
  }
  ModelFitOptions o;
  o.num_samples = kSamples;
  const ModelFit fit = fitNoiseModel(curve, o);
  EXPECT_TRUE(fit.misfit);
  EXPECT_FALSE(fit.fit.bias_instability.resolved);
  // What the dip allows: its σ is 0.664 B_true / 3 ≈ 6.6 deg/h, a few-percent band on top.
  EXPECT_LT(fit.fit.bias_instability.hi, 0.5 * 30.0);
  // No resolved term may lie above the dip on its own.
  for (const Point& p : curve) {
    if (!(p.tau > 150.0 && p.tau < 450.0)) continue;
    EXPECT_LT(modelDeviation(fit.fit, p.tau), 1.5 * p.deviation) << p.tau;
  }
}

// A curve read back from a stored report has τ, σ and its interval but no cluster sizes: nothing
// to correlate, so its points are fitted as independent with their EDF (the GUI's stored curves).
// Analytic N + B curve: both recovered to rounding-level misfit.
TEST(AllanModelHonesty, CurveWithoutClusterSizesIsFittedAsIndependentPoints) {
  std::vector<Point> curve;
  for (int j = 0; j < 18; ++j) {
    Point p;
    p.tau = 0.01 * std::pow(2.0, j);
    p.deviation = std::sqrt(400.0 / p.tau + 0.4413 * 900.0);
    p.edf = 1e6 / std::pow(2.0, j);
    curve.push_back(p);  // m = 0, terms = 0
  }
  const ModelFit fit = fitNoiseModel(curve);
  ASSERT_TRUE(fit.fit.white_rate.resolved);
  EXPECT_NEAR(fit.fit.white_rate.value, 20.0, 1e-6 * 20.0);
  ASSERT_TRUE(fit.fit.bias_instability.resolved);
  EXPECT_NEAR(fit.fit.bias_instability.value, 30.0, 1e-3 * 30.0);  // 0.4413 = 2 ln 2/π to 4 digits
  EXPECT_FALSE(fit.misfit);
}

}  // namespace
}  // namespace nf::est::allan
