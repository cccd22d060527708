// The Allan fit's selection as a function of the points (allan_selective.cpp): the region of shifts
// along a direction at which the closed-form emulation chooses the observed term set, checked
// against the selection itself (NNLS fits of every candidate at each shifted curve) and, with the
// comparison's Σ and band moving, against fitNoiseModel's search rerun on the shifted points; and
// the GLS contrast that the conditional intervals are built on.
#include <Eigen/Dense>

#include <cmath>
#include <optional>
#include <vector>

#include <gtest/gtest.h>

#include "../../estimation/src/allan_fit_detail.h"
#include "../../estimation/src/allan_model_detail.h"
#include "allan_records.h"

namespace nf::est::allan {
namespace {

using namespace detail;
using records::NoiseSpec;

constexpr std::int64_t kSamples = 200000;

struct FogCase {
  std::vector<Point> range;
  Eigen::MatrixXd chol;
  SelectionRule rule;
};

/// A FOG-like record (N, a barely visible floor, a rise), Σ from its true terms, candidates every
/// subset of {N, B, K, R} holding N at 6.63 per term, and a band of [0.85, 1.18] × each σ̂² (far
/// tighter than the fit's, so that the band's preference decides some shifts: without it in the
/// emulation, the region test fails).
FogCase fogSetup() {
  const NoiseSpec fog = nf::testing::datasheetSpec(0.02, 0.1, 0.5);
  FogCase s;
  const std::vector<Point> curve =
      deviation(nf::testing::generateNoise(fog, kSamples, 4242), fog.rate_hz, perDecadeClusterSizes(kSamples, 10));
  for (const Point& p : curve)
    if (static_cast<double>(kSamples) / static_cast<double>(p.m) >= 16.0) s.range.push_back(p);
  AvarModel truth;
  truth.c_n = fog.arw * fog.arw;
  truth.c_b = kFloorVarianceFactor * fog.flicker_b * fog.flicker_b;
  truth.c_k = fog.rrw * fog.rrw / 3.0;
  std::vector<double> avar;
  for (const Point& p : s.range) avar.push_back(truth.c_n / p.tau + truth.c_b + truth.c_k * p.tau);
  s.chol = covarianceFactor(s.range, kSamples, truth, avar, 0.0);
  s.rule.allowed = {kN, kB, kK, kR};
  s.rule.chol_lower = &s.chol;
  for (unsigned mask = 1; mask < 16; ++mask) {
    if (!(mask & 1u)) continue;
    s.rule.masks.push_back(mask);
    s.rule.price.push_back(6.63 * __builtin_popcount(mask));
    s.rule.tau_m.push_back(1.0);
  }
  s.rule.band_lo_factor.assign(s.range.size(), 0.85);
  s.rule.band_hi_factor.assign(s.range.size(), 1.18);
  return s;
}

/// The selection itself on a curve: NNLS GLS of every candidate under the rule's Σ, a candidate
/// with a coefficient at 0 skipped, the best score, preferring the candidates inside the band.
unsigned selectByFitting(const std::vector<Point>& curve, const std::vector<double>& data, const FogCase& s) {
  Weighting w;
  w.chol_lower = &s.chol;
  unsigned best = 0, best_inside = 0;
  double best_score = kInfinity, best_inside_score = kInfinity;
  for (std::size_t c = 0; c < s.rule.masks.size(); ++c) {
    const unsigned mask = s.rule.masks[c];
    FitOptions o;
    o.quantization = false;
    o.white_rate = true;
    o.bias_instability = (mask & 2u) != 0;
    o.rate_random_walk = (mask & 4u) != 0;
    o.rate_ramp = (mask & 8u) != 0;
    o.gauss_markov = false;
    const NoiseFit f = fitWith(curve, o, w);
    const Term* terms[] = {&f.white_rate, &f.bias_instability, &f.rate_random_walk, &f.rate_ramp};
    bool all_free = true;
    for (int j = 0; j < 4; ++j)
      if ((mask & (1u << j)) && !(terms[j]->value > 0.0)) all_free = false;
    if (!all_free) continue;
    const double score = f.chi_square + s.rule.price[c];
    if (score < best_score) {
      best_score = score;
      best = mask;
    }
    bool inside = true;
    for (std::size_t i = 0; i < curve.size(); ++i) {
      const double model = std::pow(modelDeviation(f, curve[i].tau), 2);
      inside = inside && model >= 0.85 * data[i] && model <= 1.18 * data[i];
    }
    if (inside && score < best_inside_score) {
      best_inside_score = score;
      best_inside = mask;
    }
  }
  return best_inside != 0 ? best_inside : best;
}

// Along the direction of B's estimate in the model with N, B and K, the emulated region is where
// fitting every candidate chooses what it chose at the observed points: checked at 81 shifts over
// ±4 σ (those that keep every σ² > 0), away from the region's ends by 1 % of a σ. The region is
// not the whole line, or the test would not have shown the emulation anything.
TEST(AllanSelective, TheRegionIsWhereTheSelectionChoosesTheSame) {
  const FogCase s = fogSetup();
  const Contrast c = glsContrast(s.range, {kN, kB, kK}, 1.0, kB, s.chol);
  ASSERT_GT(c.sd, 0.0);
  std::vector<double> y0;
  for (const Point& p : s.range) y0.push_back(p.deviation * p.deviation);
  const unsigned chosen = selectByFitting(s.range, y0, s);
  const std::vector<Interval> region = selectionRegion(s.range, s.rule, c.direction, chosen, 12.0 * c.sd);
  ASSERT_FALSE(region.empty()) << "the emulation does not reproduce the choice at the observed points";
  int checked = 0, outside = 0;
  for (int k = -40; k <= 40; ++k) {
    const double u = 0.1 * k * c.sd;
    bool near_edge = false, in = false;
    for (const Interval& i : region) {
      near_edge = near_edge || std::abs(u - i.lo) < 0.01 * c.sd || std::abs(u - i.hi) < 0.01 * c.sd;
      in = in || (i.lo <= u && u <= i.hi);
    }
    std::vector<Point> shifted = s.range;
    std::vector<double> data(y0.size());
    bool positive = true;
    for (std::size_t i = 0; i < shifted.size(); ++i) {
      data[i] = y0[i] + u * c.direction(static_cast<Eigen::Index>(i));
      positive = positive && data[i] > 0.0;
      shifted[i].deviation = std::sqrt(std::max(data[i], 1e-300));
    }
    if (near_edge || !positive) continue;
    ++checked;
    outside += !in;
    EXPECT_EQ(in, selectByFitting(shifted, data, s) == chosen) << "shift " << u / c.sd << " sd";
  }
  EXPECT_GT(checked, 60);
  EXPECT_GT(outside, 0);
  EXPECT_LT(outside, checked);
}

// The comparison's Σ and band are computed from the points, so the selection's own region along a
// line ends where fitNoiseModel's search, rerun on the shifted points, turns: in this MEMS record
// (K unresolved), at 2.37 σ of K's estimate, against 0.87 σ with Σ and band held (the gap that
// made K's bounds hold their truth in 83 % of such records at 68.3 %). With both moving, the
// region's upper end is within 0.1 σ of the rerun's (2.40 σ).
TEST(AllanSelective, TheRegionEndsWhereTheSelectionRerunOnShiftedPointsTurns) {
  constexpr std::int64_t kRecordSamples = 1000000;
  const records::Record rec = records::fitRecord(records::memsLike(), kRecordSamples, 20261224u + 3u * 7919u);
  const std::vector<Point> range = records::fittedRange(rec);
  ModelFitOptions o;
  o.num_samples = kRecordSamples;
  ModelSearch s(range, kRecordSamples, o);
  const unsigned best = s.selectTested(0);
  ASSERT_LT(s.bit_k, s.allowed.size());
  ASSERT_FALSE(best & (1u << s.bit_k)) << "the record was meant to leave K out";
  const unsigned target = best | (1u << s.bit_b) | (1u << s.bit_k);
  std::vector<int> terms;
  for (std::size_t j = 0; j < s.allowed.size(); ++j)
    if (target & (1u << j)) terms.push_back(s.allowed[j]);
  const Eigen::MatrixXd own = s.ownSigma(best);
  const Eigen::MatrixXd l_dist = s.factorOf(fitWith(range, s.optionsFor(target), weightingOf(own)));
  const Contrast c = glsContrast(range, terms, 1.0, kK, l_dist);
  ASSERT_GT(c.sd, 0.0);
  SelectionRule rule = s.selectionRule(0);
  auto upper_end = [&](const std::vector<Interval>& region) {
    for (const Interval& i : region)
      if (i.lo <= 0.0 && i.hi >= 0.0) return i.hi / c.sd;
    return std::nan("");
  };
  const double held = upper_end(selectionRegion(range, rule, c.direction, best, 12.0 * c.sd));
  const std::optional<MovingComparison> moving = s.movingAlong(c.direction, 2.0 * c.sd);
  ASSERT_TRUE(moving.has_value());
  rule.moving = &*moving;
  const double followed = upper_end(selectionRegion(range, rule, c.direction, best, 12.0 * c.sd));
  auto rerun_chooses = [&](double u_sd) {
    std::vector<Point> shifted = range;
    for (std::size_t i = 0; i < shifted.size(); ++i)
      shifted[i].deviation = std::sqrt(shifted[i].deviation * shifted[i].deviation +
                                       u_sd * c.sd * c.direction(static_cast<Eigen::Index>(i)));
    ModelSearch again(shifted, kRecordSamples, o);
    return again.selectTested(0) == best;
  };
  double inside = 0.0, outside = 0.0;
  for (double u = 0.25; u <= 6.0; u += 0.25) {
    if (!rerun_chooses(u)) {
      outside = u;
      break;
    }
    inside = u;
  }
  ASSERT_GT(outside, 0.0) << "the rerun keeps the choice over 6 sigma";
  for (int it = 0; it < 10; ++it) {
    const double mid = 0.5 * (inside + outside);
    (rerun_chooses(mid) ? inside : outside) = mid;
  }
  const double rerun = 0.5 * (inside + outside);
  EXPECT_GT(std::abs(held - rerun), 0.3) << "held " << held << ", rerun " << rerun;
  EXPECT_NEAR(followed, rerun, 0.1) << "held " << held;
}

// The contrast's direction moves its estimate one for one (ηᵀv = 1): the estimate of the points
// shifted by u·v is the estimate + u, and its σ does not depend on the points.
TEST(AllanSelective, TheContrastDirectionMovesItsEstimateOneForOne) {
  const FogCase s = fogSetup();
  for (int t : {kB, kK}) {
    const Contrast c = glsContrast(s.range, {kN, kB, kK}, 1.0, t, s.chol);
    ASSERT_GT(c.sd, 0.0);
    std::vector<Point> shifted = s.range;
    for (std::size_t i = 0; i < shifted.size(); ++i) {
      const double y =
          shifted[i].deviation * shifted[i].deviation + 0.5 * c.sd * c.direction(static_cast<Eigen::Index>(i));
      shifted[i].deviation = std::sqrt(y);
    }
    const Contrast moved = glsContrast(shifted, {kN, kB, kK}, 1.0, t, s.chol);
    EXPECT_NEAR(moved.estimate, c.estimate + 0.5 * c.sd, 1e-6 * c.sd) << t;
    EXPECT_NEAR(moved.sd, c.sd, 1e-9 * c.sd) << t;
  }
}

// The score rule's fixed point: a contraction is followed to its fixed point, and a map that
// sends each pass to the far side (g(L) = 2 − L from 0: plain passes alternate 0, 2, 0, ...) is
// bisected between the two values to its fixed point 1, within 1/16 of their distance; where g
// fails at once, the start stands.
TEST(AllanSelective, TheScoreRuleFixedPointIsFoundWhereThePassesAlternate) {
  auto tolerance = [](double) { return 1e-9; };
  int calls = 0;
  const double contraction = scoreRuleFixedPoint(
      0.0,
      [&](double l) -> std::optional<double> {
        ++calls;
        return 0.1 * l + 1.8;
      },
      tolerance);
  EXPECT_NEAR(contraction, 2.0, 0.01);
  EXPECT_LE(calls, 8);
  calls = 0;
  const double alternating = scoreRuleFixedPoint(
      0.0,
      [&](double l) -> std::optional<double> {
        ++calls;
        return 2.0 - l;
      },
      tolerance);
  EXPECT_NEAR(alternating, 1.0, 2.0 / 16.0);
  EXPECT_LE(calls, 8);
  EXPECT_EQ(scoreRuleFixedPoint(
                0.5, [](double) { return std::optional<double>(); }, tolerance),
            0.5);
}

}  // namespace
}  // namespace nf::est::allan
