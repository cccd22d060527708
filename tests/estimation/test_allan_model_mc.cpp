// The Monte-Carlo statements about fitNoiseModel's honesty (docs/allan.md "Noise-term fit"):
// over several records of known noise, what holds only with the covariance of the estimates and
// the selective intervals. Label arithmetic (1–7 s each under load): the plain build runs them,
// the ASan step leaves them out; test_allan_model holds a one-record test of each behaviour.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <vector>

#include "allan_records.h"
#include "nf/estimation/statistics.h"

namespace nf::est::allan {
namespace {

using namespace records;

constexpr double kRateHz = 100.0;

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

// An unresolved term's bound is one-sided and conditional on the selection that left the term
// out (z = ĉ/s in the chosen model plus the term below a = sqrt(6.63), the price of one term):
// the bound U solves Φ(z − U/s)/Φ(a − U/s) = 1 − c, the truncated normal's (1 − c) quantile. A
// white rate record (N 0.3 deg/√h, 1e5 samples) resolves N alone, so ĉ and s of Q and R (no fixed
// point for them) can be recomputed by fitNoiseTerms with the correlation on the same range, and
// the identity checked by evaluating Φ. The fit before used the two-sided z (1 at 68.3 %, 1.96 at
// 95 %); the plain one-sided z (0.476, 1.645) held the truth in only 38–54 % of unresolved records
// at 68.3 % (bench_allan_coverage: they are the records where the term came out low).
TEST(AllanModelHonesty, UnresolvedBoundIsOneSidedAtItsConfidence) {
  NoiseSpec s;
  s.arw = 18.0;
  int checked = 0;
  for (std::uint64_t seed = 2700; seed < 2703; ++seed) {
    for (double c : {0.683, 0.95}) {
      ModelFitOptions o;
      o.terms.confidence = c;
      const Record r = fitRecord(s, 100000, seed, o);
      const NoiseFit& f = r.fit.fit;
      ASSERT_TRUE(f.white_rate.resolved) << "seed " << seed;
      ASSERT_FALSE(r.fit.misfit) << "seed " << seed;
      if (f.quantization.resolved || f.rate_ramp.resolved || f.bias_instability.resolved ||
          f.rate_random_walk.resolved || f.markov_sigma.resolved)
        continue;  // not the model {N}: the recomputation below would not be the same fit
      ++checked;
      const std::vector<Point> range(r.curve.begin() + static_cast<std::ptrdiff_t>(r.fit.first),
                                     r.curve.begin() + static_cast<std::ptrdiff_t>(r.fit.last) + 1);
      for (bool ramp : {false, true}) {
        FitOptions t;
        t.quantization = !ramp;
        t.rate_ramp = ramp;
        t.bias_instability = t.rate_random_walk = false;
        t.correlated = true;
        t.num_samples = 100000;
        t.confidence = c;
        const NoiseFit two_sided = fitNoiseTerms(range, t);
        const Term& got = ramp ? f.rate_ramp : f.quantization;
        const Term& fit = ramp ? two_sided.rate_ramp : two_sided.quantization;
        auto coefficient = [&](double v) { return ramp ? 0.5 * v * v : 3.0 * v * v; };
        const double z_c = std::sqrt(chiSquareQuantile(c, 1.0));
        // A clamped coefficient's bound uses its unconstrained z, which this recomputation lacks.
        if (!(fit.value > 0.0)) continue;
        const double c_hat = coefficient(fit.value);
        const double sd = (coefficient(fit.hi) - c_hat) / z_c;
        auto phi = [](double x) { return 0.5 * std::erfc(-x / std::sqrt(2.0)); };
        const double mu = coefficient(got.hi) / sd;
        const double tail = phi(c_hat / sd - mu) / phi(std::sqrt(chiSquareQuantile(0.99, 1.0)) - mu);
        // Σ here is recomputed from fitNoiseTerms' own fit, the fit's from the chosen model {N}:
        // the same model to the rounding of N; 0.01 in the tail probability is ~1 % in U.
        EXPECT_NEAR(tail, 1.0 - c, 0.01) << "seed " << seed << " c " << c << (ramp ? " R" : " Q");
      }
    }
  }
  EXPECT_GE(checked, 4);
}

// A resolved term's interval carries the selection's uncertainty in proportion to the evidence for
// the other candidates (the weights exp(−Δscore/2) of the model-averaged tail areas), not the
// interval of the largest model. There Q's τ⁻², nearly collinear with N's τ⁻¹ over the first
// points, widened N whenever Q came out > 0 in the largest model (about half the records, by
// 1.4–2.5×), and N covered 76–83 % at 68.3 %. Against the GLS fit of the true terms (N, B, K) on
// the same range, whose N has z-scores of rms 1.0–1.1 over 100 records: mean width ratio < 1.2
// over the coverage benchmark's first 16 short MEMS records (1e5 samples; 1.6 with the largest
// model's span).
TEST(AllanModelHonesty, ArwIntervalIsNotWidenedByAnUnclaimedQuantization) {
  double sum = 0.0;
  int count = 0;
  for (std::uint64_t record = 0; record < 16; ++record) {
    const Record r = fitRecord(memsLike(), 100000, 20261224u + 7919u * record);
    const NoiseFit& f = r.fit.fit;
    ASSERT_TRUE(f.white_rate.resolved) << "record " << record;
    if (f.quantization.resolved) continue;
    const std::vector<Point> range(r.curve.begin() + static_cast<std::ptrdiff_t>(r.fit.first),
                                   r.curve.begin() + static_cast<std::ptrdiff_t>(r.fit.last) + 1);
    FitOptions t;
    t.quantization = t.rate_ramp = false;
    t.correlated = true;
    t.num_samples = 100000;
    const NoiseFit truth_terms = fitNoiseTerms(range, t);
    const double ratio = (f.white_rate.hi - f.white_rate.lo) / (truth_terms.white_rate.hi - truth_terms.white_rate.lo);
    EXPECT_GT(ratio, 0.95) << "record " << record;  // never narrower than the true model's
    sum += ratio;
    ++count;
  }
  ASSERT_GE(count, 12);
  EXPECT_LT(sum / count, 1.2);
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

}  // namespace
}  // namespace nf::est::allan
