#include "nf/estimation/allan_fit.h"

// The fit a user gets (docs/allan.md "Noise-term fit"): over the fitted τ range (allan_range.cpp), the
// covariance of the estimates, the term subset, the misfit verdict and what it demotes. The
// fixed-model least squares it calls is allan_fit.cpp; the comparison of the candidates is
// allan_model_search.cpp, the chosen model's intervals allan_model_intervals.cpp and the bounds of
// the terms it left out allan_model_bounds.cpp.
//
// Selection. All candidate subsets are compared under one covariance Σ, that of the largest model
// (fitted by GLS, Σ recomputed from it twice), so that their χ² differ only by the model: a term
// enters if it lowers the GLS χ² by more than term_penalty per parameter (a searched τ_m counts as
// one). With Σ right, χ² of a true model is χ²(dof) and the drop from a term whose truth is 0 is
// ½χ²(0) + ½χ²(1) (a boundary): the default 6.63 (χ²₁'s 99 %) would claim it in 0.5 % of records;
// the long-τ estimates are skewed (few EDF) and there are many candidates, so the coverage
// benchmark measures the real rate (docs/allan.md). The QAICc used before (2 per parameter, and χ²
// 3–10× too small from the correlation) claimed K in 20–28 % of records without one. A ramp is
// claimed only by a nested test against R = 0 with K free, under the null model's own Σ. The shared
// Σ serves the comparison only: the chosen model's numbers come from its own Σ, and an unresolved
// B's or K's bound from Σ at the model with that term at its bound.
//
// Misfit: χ² above its (1 − p) quantile, or the model outside the curve's simultaneous band at
// some fitted point (1 − p/n per point, χ² with the point's effective dof 2σ⁴/Σ_ii). The selection
// prefers the best candidate that stays inside the band, so a term the band needs (a rise at the
// last points that the χ² penalty alone would not take) enters rather than a misfit being declared. Acted on:
// a term whose contribution alone exceeds what the curve allows at some τ is not resolved (its
// bound is what the curve allows), and under a misfit a model-error floor brings χ²/dof to 1 and
// each term whose χ² drop under it is below the penalty is not resolved either; the rest is
// refitted under the floor, which widens its intervals by about sqrt(χ²/dof).

#include <Eigen/Dense>

#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "allan_fit_detail.h"
#include "allan_model_detail.h"
#include "nf/estimation/statistics.h"

namespace nf::est::allan {

using namespace detail;

ModelFit fitNoiseModel(const std::vector<Point>& curve, const ModelFitOptions& options) {
  validateCurve(curve, "fitNoiseModel", true);
  for (std::size_t i = 1; i < curve.size(); ++i)
    if (!(curve[i].tau > curve[i - 1].tau))
      throw std::invalid_argument("fitNoiseModel: τ must be strictly ascending (point " + std::to_string(i) + ")");
  if (!(options.min_clusters >= 2.0)) throw std::invalid_argument("fitNoiseModel: min_clusters must be >= 2");
  if (!(options.misfit_p > 0.0 && options.misfit_p < 1.0))
    throw std::invalid_argument("fitNoiseModel: misfit_p must be in (0, 1)");
  const std::int64_t samples = options.num_samples > 0 ? options.num_samples : samplesOf(curve);
  ModelFit out;
  const FittedRange fitted = fittedRange(curve, samples, options.min_clusters);
  const std::size_t first = fitted.first, last = fitted.last;
  out.short_tau_reason = fitted.short_tau_reason;
  std::vector<Point> range(curve.begin() + static_cast<std::ptrdiff_t>(first),
                           curve.begin() + static_cast<std::ptrdiff_t>(last) + 1);
  out.first = first;
  out.last = last;
  out.tau_lo = range.front().tau;
  out.tau_hi = range.back().tau;
  if (!out.short_tau_reason.empty()) out.warnings.push_back(out.short_tau_reason);

  std::size_t r_min = 0;
  for (std::size_t i = 1; i < range.size(); ++i)
    if (range[i].deviation < range[r_min].deviation) r_min = i;
  const bool no_minimum = r_min + 1 >= range.size();
  ModelSearch s(std::move(range), samples, options);
  unsigned best = s.selectTested(0);
  NoiseFit chosen = s.fitAtChol(best);  // the selection fitted it under that Σ

  out.outside_band = s.bandCheck(chosen);
  bool misfit = s.misfitOf(chosen, out.outside_band);

  // Demotions: the terms of the chosen model that the curve does not allow, and under a misfit the
  // terms it makes doubtful, leave the candidates, and the selection is repeated over the rest (a
  // plain refit without them would inflate the remaining terms to make up for them).
  std::array<double, kNumTerms> curve_bound{};
  curve_bound.fill(kInfinity);
  bool misfit_tested = false;
  unsigned excluded = 0;
  for (std::size_t round = 0; round < s.allowed.size(); ++round) {
    unsigned drop = 0;
    const double tau_m = chosen.markov_tau.value > 0.0 ? chosen.markov_tau.value : 1.0;
    for (std::size_t j = 0; j < s.allowed.size(); ++j) {
      // The long-τ terms claim a floor or a rise; Q and N are held by the shortest, most precise
      // points, and one that has grown to stand in for a missing term is the misfit's symptom.
      const int t = s.allowed[j];
      if (!(best & (1u << j)) || (s.required & (1u << j)) || t == kQ || t == kN) continue;
      const double c = coefficientFromTerm(t, (chosen.*kTermMember[t]).value);
      const double bound_c = s.curveAllows(t, tau_m);
      if (c > bound_c) {
        curve_bound[static_cast<std::size_t>(t)] = termFromCoefficient(t, bound_c);
        drop |= 1u << j;
      }
    }
    if (misfit && !misfit_tested) {
      // Once, under the floor of the first chosen model: recomputing it after each demotion would
      // let a model that cannot follow the curve shed its terms one after another. A term that
      // dominates the model somewhere in the fitted range is what the curve shows there.
      misfit_tested = true;
      const Eigen::MatrixXd l = s.floored(s.modelErrorFor(best));
      const double with = s.fitUnder(best, l).chi_square;
      for (std::size_t j = 0; j < s.allowed.size(); ++j) {
        const unsigned without = best & ~(1u << j);
        if (!(best & (1u << j)) || (s.required & (1u << j)) || without == 0) continue;
        const int t = s.allowed[j];
        bool dominant = false;
        for (const Point& p : s.range) {
          const double mine = coefficientFromTerm(t, (chosen.*kTermMember[t]).value) * basis(t, p.tau, tau_m);
          dominant = dominant || mine > 0.5 * std::pow(modelDeviation(chosen, p.tau), 2);
        }
        if (dominant) continue;
        const double gain = s.fitUnder(without, l).chi_square - with;
        if (gain < s.costOf(best) - s.costOf(without)) drop |= 1u << j;
      }
    }
    if (drop == 0 || (best & ~drop) == 0) break;
    for (std::size_t j = 0; j < s.allowed.size(); ++j)
      if (drop & (1u << j)) out.demoted.emplace_back(kTermName[s.allowed[j]]);
    excluded |= drop;
    misfit = true;  // the model the curve chose left its band or could not be trusted
    best = s.selectTested(excluded);
    chosen = s.fitAtChol(best);
    out.outside_band = s.bandCheck(chosen);
  }

  out.reduced_chi_square = chosen.dof > 0 ? chosen.chi_square / chosen.dof : std::numeric_limits<double>::quiet_NaN();
  out.misfit_threshold =
      chosen.dof > 0 ? chiSquareQuantile(1.0 - options.misfit_p, chosen.dof) / chosen.dof : kInfinity;
  out.misfit = misfit;
  out.interval_scale = chosen.dof > 0 && misfit ? std::sqrt(std::max(1.0, out.reduced_chi_square)) : 1.0;
  // The chosen model's numbers come from its own Σ. The shared Σ of the largest model serves the
  // comparison only: its free K, R and Markov terms follow the long-τ fluctuations, so Σ is large
  // where the points came out high, those points weigh less, and B came out low by 0.3 of its σ in
  // the "no RRW" records (true Σ: −0.04 σ), which with the plug-in σ held the truth in 61 % / 90 %
  // at 68.3 % / 95 %. Under a misfit the chosen model does not follow the curve and its own Σ would
  // judge it by itself: the reference Σ and its model-error floor stay.
  const Eigen::MatrixXd own_chol = misfit ? s.chol : s.ownSigma(best);
  out.model_error = misfit ? s.modelErrorFor(best) : 0.0;
  const Eigen::MatrixXd final_chol = out.model_error > 0.0 ? s.floored(out.model_error) : own_chol;
  out.fit = s.fitUnder(best, final_chol);
  out.fit.chi_square = chosen.chi_square;  // under the estimates' covariance: the misfit measure
  out.fit.dof = chosen.dof;
  ChosenModel c;
  c.best = best;
  c.excluded = excluded;
  c.misfit = misfit;
  c.final_chol = final_chol;
  const ConditionalTerms done = conditionalIntervals(s, c, out);
  averagedIntervals(s, c, done, out);
  if (misfit) {
    std::string why = "reduced chi-square " + formatNumber(out.reduced_chi_square) + " (threshold " +
                      formatNumber(out.misfit_threshold) + ", p = " + formatNumber(options.misfit_p) + ", " +
                      std::to_string(chosen.dof) + " dof)";
    if (!out.outside_band.empty())
      why += ", model outside the curve's band at " + std::to_string(out.outside_band.size()) + " point(s) from " +
             formatNumber(s.range[out.outside_band.front()].tau) + " s";
    out.warnings.push_back("misfit: " + why + ": the noise model does not represent the curve; a model error of " +
                           formatNumber(100.0 * out.model_error) + " % per point widens the intervals (about x" +
                           formatNumber(out.interval_scale) + ")");
  }
  for (const std::string& d : out.demoted)
    out.warnings.push_back(d + " not resolved: the curve does not support it (" +
                           (misfit ? std::string("misfit") : std::string("above the curve's band")) +
                           "); only an upper bound is given");

  unresolvedBounds(s, c, done, curve_bound, out);
  allowForBump(s, c, out);
  rampAtRrwBound(s, c, out);
  if (!out.fit.markov_sigma.resolved || !(out.fit.markov_sigma.value > 0.0)) out.fit.markov_tau = Term{};
  // A curve that never turns up has not shown the long-τ terms; say so rather than leave a bound
  // that reads like a measurement.
  out.record_too_short = no_minimum && !out.fit.rate_random_walk.resolved;
  if (out.record_too_short)
    out.warnings.push_back("record too short: the curve still falls at tau = " + formatNumber(out.tau_hi) +
                           " s, so rate random walk is not resolved (only an upper bound)");
  const std::array<Term*, kNumTerms> slots = termsOf(out.fit);
  // A bound of 0 (no θ ≥ 0 makes the points likely; short FOG B, 68.3 %: 56 of 199) reads as "absent".
  for (const int t : s.allowed) {
    if (slots[t]->fitted && !slots[t]->resolved && slots[t]->hi == 0.0 && !(t == kK && out.record_too_short)) {
      out.zero_bound.emplace_back(kTermName[t]);
      out.warnings.push_back(std::string(kTermName[t]) + " upper bound 0: the points lie lower than even " +
                             kTermName[t] +
                             " = 0 makes likely; that does not show it is absent, only that this record cannot see it");
    }
  }
  return out;
}

}  // namespace nf::est::allan
