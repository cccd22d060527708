// fitNoiseModel on simulated records with the features of real gyros: band-limited
// output, a spectral line, spikes, quantization, flicker, a bump the model cannot follow, a record
// too short for RRW. Every figure is checked against an independent result: the generating
// parameters, or the IEEE graphical reading computed here from its own curve (σ at exactly
// τ = 1 s for ARW, the minimum of a dense curve / 0.664 for B).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

#include "allan_records.h"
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
  // B left out under the misfit (the Markov term fitted to the cycle overshoots the floor): its
  // bound is not 0, which the rejected model's negative extrapolation of B would make it.
  const Term& b = c.fit.fit.bias_instability;
  if (!b.resolved) {
    EXPECT_GT(b.hi, 0.0);
  }
}

// Under a misfit the intervals come from the covariance with the model-error floor, which is the
// misfit's widening (about sqrt(χ²/dof)); they are not scaled by interval_scale on top of it, as
// they were: N's interval on the band-limited record was then ~interval_scale (2.2) times that of
// the chosen terms fitted under the same floor. The fixed-term fit below takes Σ from its own
// terms rather than the largest model's, so the two agree only roughly; the band is the geometric
// midpoint between once (1) and twice (interval_scale).
TEST(AllanModel, AMisfitWidensTheIntervalsOnce) {
  GyroRecordConfig g = adisLike();
  g.lowpass_hz = 8.0;
  const Case c = analyse(simulateGyroRecord(g, 12).rate);
  ASSERT_TRUE(c.fit.misfit);
  ASSERT_GT(c.fit.model_error, 0.0);
  ASSERT_GT(c.fit.interval_scale, 1.5);  // else once and twice are too close to tell apart
  const NoiseFit& f = c.fit.fit;
  ASSERT_TRUE(f.white_rate.resolved);
  FitOptions t;
  t.quantization = f.quantization.resolved;
  t.bias_instability = f.bias_instability.resolved;
  t.rate_random_walk = f.rate_random_walk.resolved;
  t.rate_ramp = f.rate_ramp.resolved;
  t.gauss_markov = f.markov_sigma.resolved;
  t.correlated = true;
  t.num_samples = static_cast<std::int64_t>(c.deg_h.size());
  t.relative_sigma_floor = c.fit.model_error;
  const std::vector<Point> range(c.curve.begin() + static_cast<std::ptrdiff_t>(c.fit.first),
                                 c.curve.begin() + static_cast<std::ptrdiff_t>(c.fit.last) + 1);
  const NoiseFit floored = fitNoiseTerms(range, t);
  const double ratio = (f.white_rate.hi - f.white_rate.lo) / (floored.white_rate.hi - floored.white_rate.lo);
  std::printf("misfit: N half-width over the floored fixed-term fit's %.3f (interval_scale %.3f)\n", ratio,
              c.fit.interval_scale);
  EXPECT_LT(ratio, std::sqrt(c.fit.interval_scale));
  EXPECT_GT(ratio, 1.0 / std::sqrt(c.fit.interval_scale));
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
// One record per behaviour that holds only with the covariance of the estimates; the
// Monte-Carlo statements over many records are test_allan_model_mc (label arithmetic).

using namespace records;

// One record of each statement of test_allan_model_mc: χ² inside its 99.9 % band, no RRW or ramp
// claimed without one, the bound finite.
TEST(AllanModelHonestyOneRecord, ChiSquareInsideItsBandAndNoTermWithoutTruth) {
  NoiseSpec s = memsLike();
  s.rrw = 0.0;
  const Record r = fitRecord(s, 200000, 2400);
  const int dof = r.fit.fit.dof;
  ASSERT_GT(dof, 20);
  EXPECT_GT(r.fit.reduced_chi_square, chiSquareQuantile(0.0005, dof) / dof);
  EXPECT_LT(r.fit.reduced_chi_square, chiSquareQuantile(0.9995, dof) / dof);
  EXPECT_FALSE(r.fit.misfit);
  EXPECT_FALSE(r.fit.fit.rate_random_walk.resolved);
  EXPECT_FALSE(r.fit.fit.rate_ramp.resolved);
  EXPECT_TRUE(std::isfinite(r.fit.fit.rate_random_walk.hi));
}

// The chosen model's value is the GLS of its terms under its own Σ (fitNoiseTerms with the
// correlation on the same range).
TEST(AllanModelHonestyOneRecord, ChosenModelIsFittedUnderItsOwnCovariance) {
  NoiseSpec s = memsLike();
  s.rrw = 0.0;
  const Record r = fitRecord(s, 200000, 2600);
  ASSERT_FALSE(r.fit.misfit);
  const NoiseFit& f = r.fit.fit;
  ASSERT_TRUE(f.bias_instability.resolved);
  FitOptions t;
  t.quantization = f.quantization.resolved;
  t.rate_random_walk = f.rate_random_walk.resolved;
  t.rate_ramp = f.rate_ramp.resolved;
  t.gauss_markov = f.markov_sigma.resolved;
  t.correlated = true;
  t.num_samples = 200000;
  const NoiseFit own = fitNoiseTerms(fittedRange(r), t);
  const double sd = 0.5 * (own.bias_instability.hi - own.bias_instability.lo);
  EXPECT_NEAR(f.bias_instability.value, own.bias_instability.value, 0.05 * sd);
}

// A resolved term's interval is conditional on the selection (a term is kept when its z = ĉ/s
// exceeds a = sqrt(6.63)) and, for B and K, on the whole choice with the coefficient taken in the
// model with both. Near a (a tactical FOG's barely visible floor, B, z = 2.6–4 in its chosen
// model) its lower end lies below the chosen model's plain ĉ − s.
TEST(AllanModelHonestyOneRecord, ResolvedIntervalIsConditionalOnTheSelection) {
  const NoiseSpec fog = tacticalFog();
  int near_threshold = 0;
  // From the coverage benchmark's FOG record 1 (B resolved, z about 3), the next ones as a fallback.
  for (std::uint64_t seed = 20261224u + 7919u; near_threshold == 0 && seed < 20261224u + 7919u * 12u; seed += 7919u) {
    const Record r = fitRecord(fog, 1000000, seed);
    const NoiseFit& f = r.fit.fit;
    ASSERT_TRUE(f.white_rate.resolved);
    if (!f.bias_instability.resolved || r.fit.misfit) continue;
    FitOptions t;
    t.quantization = f.quantization.resolved;
    t.rate_random_walk = f.rate_random_walk.resolved;
    t.rate_ramp = f.rate_ramp.resolved;
    t.gauss_markov = f.markov_sigma.resolved;
    t.correlated = true;
    t.num_samples = 1000000;
    const NoiseFit own = fitNoiseTerms(fittedRange(r), t);
    auto cb = [](double b) { return 2.0 * std::log(2.0) / units::kPi * b * b; };
    const double c = cb(own.bias_instability.value), s = cb(own.bias_instability.hi) - c;
    const double z = c / s, a = std::sqrt(chiSquareQuantile(0.99, 1.0));
    EXPECT_GT(z, 0.9 * a) << "seed " << seed;  // it was selected by its z
    if (z > 4.0) continue;
    ++near_threshold;
    EXPECT_LT(cb(f.bias_instability.lo), c - s) << "seed " << seed;
    // N, at z in the hundreds, is never narrower than in the chosen model alone.
    const double width = f.white_rate.hi - f.white_rate.lo, own_width = own.white_rate.hi - own.white_rate.lo;
    EXPECT_GT(width, 0.99 * own_width) << "seed " << seed;
  }
  EXPECT_EQ(near_threshold, 1);
}

// The coverage benchmark's FOG record 22: the selection kept B and left K out, and B's value (the
// chosen model's, 0.138 deg/h) lies above its interval, which allows for the K the data do not
// rule out. The fit says so rather than stretch the interval to the value (which held MEMS B in
// 77.5 % of records at 68.3 %), and the interval holds the truth, 0.1.
TEST(AllanModelHonestyOneRecord, AValueAboveItsConditionalIntervalIsSaid) {
  const NoiseSpec fog = tacticalFog();
  const Record r = fitRecord(fog, 1000000, 20261224u + 7919u * 22u);
  ASSERT_FALSE(r.fit.misfit);
  const Term& b = r.fit.fit.bias_instability;
  ASSERT_TRUE(b.resolved);
  ASSERT_FALSE(r.fit.fit.rate_random_walk.resolved);
  EXPECT_GT(b.value, b.hi);
  EXPECT_LE(b.lo, 0.1);
  EXPECT_GE(b.hi, 0.1);
  ASSERT_EQ(r.fit.value_outside_interval, std::vector<std::string>{"bias_instability"});
  bool warned = false;
  for (const std::string& w : r.fit.warnings)
    warned = warned || (w.rfind("bias_instability", 0) == 0 && w.find("outside its interval") != std::string::npos &&
                        w.find("rrw") != std::string::npos);
  EXPECT_TRUE(warned);
  EXPECT_FALSE(r.fit.markov_not_ruled_out);
}

// The coverage benchmark's FOG record 31 at 95 %: the selection left B out, and the long-τ points
// came out low, K's estimate with them. With Σ at that K, B's bound was 0.089 deg/h, below the
// truth 0.1; Σ takes K at the upper end of its interval (a nuisance parameter of B's Σ), and
// the bound holds the truth.
TEST(AllanModelHonestyOneRecord, AnUnresolvedFloorsBoundAllowsForTheRrwTheDataAllow) {
  ModelFitOptions at95;
  at95.terms.confidence = 0.95;
  const Record r = fitRecord(tacticalFog(), 1000000, 20261224u + 7919u * 31u, at95);
  ASSERT_FALSE(r.fit.misfit);
  const Term& b = r.fit.fit.bias_instability;
  ASSERT_FALSE(b.resolved);
  EXPECT_GE(b.hi, 0.1);
  // Not so far that it says nothing (0.132 here).
  EXPECT_LT(b.hi, 0.2);
}

// The coverage benchmark's "FOG + Markov" records: the FOG of the record above with a
// Gauss–Markov bump between its floor and its rise (σ_GM 0.3 deg/h, τ_m 20 s).
NoiseSpec fogWithBump() {
  NoiseSpec s = tacticalFog();
  s.gm_sigma = 0.3;
  s.gm_tau_s = 20.0;
  return s;
}

// Record 1: the selection takes the bump for a floor, B 0.28 deg/h against a truth of 0.1; in the
// chosen model B's interval was [0.26, 0.29]. The bump's χ² drop beats one term's price, so the
// interval allows for it and holds the truth, and the fit says why.
TEST(AllanModelHonestyOneRecord, ABumpTheSelectionLeftOutWidensTheFloor) {
  const Record r = fitRecord(fogWithBump(), 1000000, 20261224u + 7919u * 1u);
  ASSERT_FALSE(r.fit.misfit);
  ASSERT_FALSE(r.fit.fit.markov_sigma.resolved);
  const Term& b = r.fit.fit.bias_instability;
  ASSERT_TRUE(b.resolved);
  EXPECT_GT(b.value, 0.2);
  EXPECT_LE(b.lo, 0.1);
  EXPECT_GE(b.hi, 0.1);
  EXPECT_GE(r.fit.fit.markov_sigma.hi, 0.3);
  EXPECT_TRUE(r.fit.markov_not_ruled_out);
  bool warned = false;
  for (const std::string& w : r.fit.warnings)
    warned = warned || w.find("Gauss-Markov bump is not ruled out") != std::string::npos;
  EXPECT_TRUE(warned);
}

// Record 37: the selection takes the bump and leaves B out, so the bump takes the floor's share
// (σ_GM 0.40 deg/h, τ_m 36 s). σ_GM's interval, conditional on the choice in the model with B and
// K, and τ_m's, linearised in that model, hold the truths; in the chosen model they were
// [0.354, 0.415] and [29.7, 43.9] s. The value stays the chosen model's, and the fit says it lies
// outside.
TEST(AllanModelHonestyOneRecord, ABumpChosenWithoutTheFloorIsIntervalledWithIt) {
  const Record r = fitRecord(fogWithBump(), 1000000, 20261224u + 7919u * 37u);
  ASSERT_FALSE(r.fit.misfit);
  ASSERT_FALSE(r.fit.fit.bias_instability.resolved);
  const Term& sigma = r.fit.fit.markov_sigma;
  const Term& tau = r.fit.fit.markov_tau;
  ASSERT_TRUE(sigma.resolved);
  EXPECT_LE(sigma.lo, 0.3);
  EXPECT_GE(sigma.hi, 0.3);
  EXPECT_GT(sigma.value, sigma.hi);
  EXPECT_LE(tau.lo, 20.0);
  EXPECT_GE(tau.hi, 20.0);
  EXPECT_NE(std::find(r.fit.value_outside_interval.begin(), r.fit.value_outside_interval.end(), "markov_sigma"),
            r.fit.value_outside_interval.end());
  EXPECT_FALSE(r.fit.markov_not_ruled_out);
}

// Record 84: the selection leaves the bump out and takes it for a floor (B 0.25 deg/h). σ_GM's
// 95 % bound, conditional on the whole choice in the model with the bump, the floor and the rise,
// holds the truth; the bound of its z in the chosen model plus the bump alone was 0.287 deg/h.
TEST(AllanModelHonestyOneRecord, ABumpTheSelectionLeftOutIsBoundedGivenTheWholeChoice) {
  ModelFitOptions at95;
  at95.terms.confidence = 0.95;
  const Record r = fitRecord(fogWithBump(), 1000000, 20261224u + 7919u * 84u, at95);
  ASSERT_FALSE(r.fit.misfit);
  ASSERT_TRUE(r.fit.fit.bias_instability.resolved);
  const Term& sigma = r.fit.fit.markov_sigma;
  ASSERT_FALSE(sigma.resolved);
  EXPECT_GE(sigma.hi, 0.3);
  // Not so far that it says nothing (0.39 here).
  EXPECT_LT(sigma.hi, 0.6);
}

// The coverage benchmark's "short FOG" record 1 (the FOG at 1e5 samples): B is not resolved and
// its 68.3 % bound is 0, since the points lie lower than even B = 0 makes likely; at 95 % the
// bound is 0.21 deg/h. The fit says what a 0 means rather than leave it to read as "no floor".
TEST(AllanModelHonestyOneRecord, ABoundOfZeroIsSaidNotToShowTheTermAbsent) {
  const NoiseSpec fog = tacticalFog();
  const Record r = fitRecord(fog, 100000, 20261224u + 7919u * 1u);
  ASSERT_FALSE(r.fit.misfit);
  const Term& b = r.fit.fit.bias_instability;
  ASSERT_FALSE(b.resolved);
  ASSERT_EQ(b.hi, 0.0);
  EXPECT_NE(std::find(r.fit.zero_bound.begin(), r.fit.zero_bound.end(), "bias_instability"), r.fit.zero_bound.end());
  bool warned = false;
  for (const std::string& w : r.fit.warnings) warned = warned || w.rfind("bias_instability upper bound 0: ", 0) == 0;
  EXPECT_TRUE(warned);
  ModelFitOptions at95;
  at95.terms.confidence = 0.95;
  const Record r95 = fitRecord(fog, 100000, 20261224u + 7919u * 1u, at95);
  EXPECT_GT(r95.fit.fit.bias_instability.hi, 0.0);
  EXPECT_TRUE(std::find(r95.fit.zero_bound.begin(), r95.fit.zero_bound.end(), "bias_instability") ==
              r95.fit.zero_bound.end());
}

// The bound of an unresolved term solves the truncated normal's identity (the MC file checks it
// over three records at both confidences).
TEST(AllanModelHonestyOneRecord, UnresolvedBoundSolvesItsIdentity) {
  NoiseSpec s;
  s.arw = 18.0;
  int checked = 0;
  for (std::uint64_t seed = 2700; seed < 2706 && checked == 0; ++seed) {
    const Record r = fitRecord(s, 100000, seed);
    const NoiseFit& f = r.fit.fit;
    ASSERT_TRUE(f.white_rate.resolved);
    if (f.quantization.resolved || f.rate_ramp.resolved || f.bias_instability.resolved || f.rate_random_walk.resolved ||
        f.markov_sigma.resolved || r.fit.misfit)
      continue;  // not the model {N}
    FitOptions t;
    t.rate_ramp = t.bias_instability = t.rate_random_walk = false;
    t.correlated = true;
    t.num_samples = 100000;
    const NoiseFit q = fitNoiseTerms(fittedRange(r), t);
    if (!(q.quantization.value > 0.0)) continue;  // clamped: the bound uses the unconstrained z
    ++checked;
    const double c_hat = 3.0 * q.quantization.value * q.quantization.value;
    const double sd = (3.0 * q.quantization.hi * q.quantization.hi - c_hat) / std::sqrt(chiSquareQuantile(0.683, 1.0));
    const double mu = 3.0 * f.quantization.hi * f.quantization.hi / sd;
    auto phi = [](double x) { return 0.5 * std::erfc(-x / std::sqrt(2.0)); };
    EXPECT_NEAR(phi(c_hat / sd - mu) / phi(std::sqrt(chiSquareQuantile(0.99, 1.0)) - mu), 1.0 - 0.683, 0.01)
        << "seed " << seed;
  }
  EXPECT_EQ(checked, 1);
}

// A Gauss–Markov bump without --markov is fitted as one, not as B or K.
TEST(AllanModelHonestyOneRecord, GaussMarkovBumpIsFittedAsGaussMarkov) {
  NoiseSpec s;
  s.arw = 6.0;
  s.gm_sigma = 2.0;
  s.gm_tau_s = 30.0;
  const Record r = fitRecord(s, 1000000, 2500);
  ASSERT_TRUE(r.fit.fit.markov_sigma.resolved);
  EXPECT_NEAR(r.fit.fit.markov_sigma.value, 2.0, 0.6);
  EXPECT_FALSE(r.fit.fit.bias_instability.resolved);
  EXPECT_FALSE(r.fit.fit.rate_random_walk.resolved);
}

// A ramp's variance is its cross term with the noise, which scales with the RRW. Where the ramp
// takes the whole rise K comes out 0, and with Σ at that K the ramp's 95 % interval was ±5 % and
// missed its truth (the coverage benchmark's MEMS + ramp record 31: [0.0368, 0.0406] deg/h/s
// against 0.0314). R's interval, with Σ at a K the data cannot exclude (K's own upper bound),
// holds R's truth. That bound is 0.330 deg/h/√h here, just below K's truth of 0.333: one of the
// 1 in 20 records a 95 % bound misses (it held before the selection region followed Σ; over the
// benchmark's 200 MEMS + ramp records K holds its truth in 93.5 % at 95 %).
TEST(AllanModelHonestyOneRecord, RampIntervalCarriesTheRrwTheDataAllow) {
  constexpr std::int64_t kSamples = 1000000;
  constexpr double kRamp = 0.0314;  // deg/h/s; its AVAR R²τ²/2 is 4× the RRW's at 300 s
  const NoiseSpec s = memsLike();
  std::vector<double> y = nf::testing::generateNoise(s, kSamples, 20261224u + 7919u * 31u);
  for (std::size_t i = 0; i < y.size(); ++i) y[i] += kRamp * static_cast<double>(i) / s.rate_hz;
  ModelFitOptions o;
  o.num_samples = kSamples;
  o.terms.confidence = 0.95;
  const ModelFit fit = fitNoiseModel(deviation(y, s.rate_hz, perDecadeClusterSizes(kSamples, 10)), o);
  ASSERT_FALSE(fit.misfit);
  ASSERT_TRUE(fit.fit.rate_ramp.resolved);
  ASSERT_FALSE(fit.fit.rate_random_walk.resolved);
  EXPECT_LE(fit.fit.rate_ramp.lo, kRamp);
  EXPECT_GE(fit.fit.rate_ramp.hi, kRamp);
}

// A curve that dips far below a flat floor over a few points (a real Xsens MTi-G record: the model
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
