#include "nf/estimation/allan_fit.h"

// The fit a user gets (docs/allan.md "Noise-term fit"): over the fitted τ range (allan_range.cpp), the
// covariance of the estimates, the term subset, the misfit verdict and what it demotes. The
// fixed-model least squares it calls is allan_fit.cpp.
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

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "allan_fit_detail.h"
#include "nf/estimation/statistics.h"

namespace nf::est::allan {

using namespace detail;

namespace {

std::string formatNumber(double v) {
  return fmt::format("{:.3g}", v);
}

/// A candidate Markov term peaks (at 1.89 τ_m) well inside the fitted range: τ_m within
/// [3 τ_first, τ_last/3]. At the ends of the range it is an ARW (beyond its peak) or an RRW (below
/// it) with a bend, and would take those terms' place (a 20-Hz line's tail fitted as N = 0 and a
/// Markov term at τ_m = τ_first).
constexpr double kMarkovSpan = 3.0;

}  // namespace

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
  std::vector<int> allowed;
  const FitOptions& base = options.terms;
  if (base.quantization) allowed.push_back(kQ);
  if (base.white_rate) allowed.push_back(kN);
  if (base.bias_instability) allowed.push_back(kB);
  if (base.rate_random_walk) allowed.push_back(kK);
  if (base.rate_ramp) allowed.push_back(kR);
  if (base.gauss_markov || options.markov_candidate) allowed.push_back(kGM);
  if (allowed.empty()) throw std::invalid_argument("fitNoiseModel: no term enabled");
  const bool search_tau = std::find(allowed.begin(), allowed.end(), kGM) != allowed.end() && !base.markov_tau_s;
  unsigned required = 0;
  for (std::size_t j = 0; j < allowed.size(); ++j)
    if (allowed[j] == kGM && base.gauss_markov) required |= 1u << j;
  if (!(options.relative_sigma_floor >= 0.0 && options.relative_sigma_floor < 1.0))
    throw std::invalid_argument("fitNoiseModel: relative_sigma_floor must be in [0, 1)");
  if (!(base.confidence > 0.5 && base.confidence < 1.0))
    throw std::invalid_argument(
        "fitNoiseModel: confidence must be in (0.5, 1) (an unresolved term's one-sided upper bound needs it)");
  if (!(options.term_penalty >= 0.0 && std::isfinite(options.term_penalty)))
    throw std::invalid_argument("fitNoiseModel: term_penalty must be finite and >= 0");
  const double penalty = options.term_penalty > 0.0 ? options.term_penalty : chiSquareQuantile(0.99, 1.0);

  auto options_for = [&](unsigned mask, double scale) {
    FitOptions o = base;
    o.quantization = o.white_rate = o.bias_instability = o.rate_random_walk = o.rate_ramp = o.gauss_markov = false;
    bool* flags[kNumTerms] = {&o.quantization,     &o.white_rate, &o.bias_instability,
                              &o.rate_random_walk, &o.rate_ramp,  &o.gauss_markov};
    for (std::size_t j = 0; j < allowed.size(); ++j)
      if (mask & (1u << j)) *flags[allowed[j]] = true;
    o.interval_scale = scale;
    return o;
  };
  auto params_of = [&](unsigned mask) {
    int k = 0;
    for (std::size_t j = 0; j < allowed.size(); ++j)
      if (mask & (1u << j)) k += (allowed[j] == kGM && search_tau) ? 2 : 1;
    return k;
  };
  const char* names[kNumTerms] = {"quantization", "arw", "bias_instability", "rrw", "rate_ramp", "markov_sigma"};
  const auto np = static_cast<int>(range.size());
  const unsigned full = (1u << allowed.size()) - 1u;
  auto fits_points = [&](unsigned mask) { return np - params_of(mask) - 1 > 0; };
  // Every term of the subset came out > 0 in its fit `f` (else it is a smaller subset's fit).
  auto all_positive = [&](unsigned mask, const NoiseFit& f) {
    for (std::size_t j = 0; j < allowed.size(); ++j)
      if ((mask & (1u << j)) && !((f.*kTermMember[allowed[j]]).value > 0.0)) return false;
    return true;
  };
  // The selection's price of a subset: the penalty per parameter. Every coefficient is one-sided
  // (c ≥ 0), so the χ² drop of a term whose truth is 0 is ½χ²(0) + ½χ²(1) and the penalty
  // χ²₁(1 − 2α) is a test at level α (6.63: α = 0.5 %); a ramp is no exception. What let a ramp be
  // claimed in 6 % of MEMS records was not its price but a comparison of non-nested models (a ramp
  // in the RRW's place): that is the nested test in `select`.
  auto cost_of = [&](unsigned mask) { return penalty * params_of(mask); };
  std::size_t bit_b = allowed.size(), bit_k = allowed.size(), bit_r = allowed.size(), bit_gm = allowed.size();
  for (std::size_t j = 0; j < allowed.size(); ++j) {
    if (allowed[j] == kB) bit_b = j;
    if (allowed[j] == kK) bit_k = j;
    if (allowed[j] == kR) bit_r = j;
    if (allowed[j] == kGM) bit_gm = j;
  }

  // Σ from a model: the stochastic terms of `f` and its ramp's cross term, its σ² for the floor.
  // The shared Σ of the comparison (the reference below) leaves the cross term out: the largest
  // model's free R follows the long-τ points up in records without a ramp, and its cross term then
  // made those points look imprecise for every candidate (MEMS K resolved in 29 of 100 records
  // instead of 41). A ramp is claimed by its own nested test under the null's Σ, which has none.
  auto factor_of = [&](const NoiseFit& f, bool ramp_cross_term = true) {
    std::vector<double> avar(range.size());
    for (std::size_t i = 0; i < range.size(); ++i) {
      const double s = modelDeviation(f, range[i].tau);
      avar[i] = s > 0.0 ? s * s : range[i].deviation * range[i].deviation;
    }
    AvarModel model = avarModelOf(f);
    if (!ramp_cross_term) model.c_r = 0.0;
    return covarianceFactor(range, samples, model, avar, options.relative_sigma_floor);
  };
  auto weighting_of = [](const Eigen::MatrixXd& l) {
    Weighting w;
    w.chol_lower = &l;
    w.markov_span = kMarkovSpan;
    return w;
  };

  // Reference model: independent points (EDF capped at a 5 % point, as the fit was before), the
  // largest term set the points carry.
  unsigned largest = full;
  while (!fits_points(largest) && largest != 0) largest &= largest - 1u;  // drop the lowest terms first
  if (largest == 0)
    throw std::invalid_argument("fitNoiseModel: " + std::to_string(np) +
                                " points in the fitted range cannot determine any term subset");
  Weighting start;
  start.edf_cap = 2.0 / (0.05 * 0.05);
  start.markov_span = kMarkovSpan;
  // Σ from the largest model, fitted by GLS under its own Σ twice: a candidate's own Σ would judge
  // it by itself (a model without B or K predicts small variances at long τ and then calls the
  // data there a misfit, or the other way round), while the largest model follows the curve, and
  // the variance of an estimate is set by the curve's level and shape.
  NoiseFit reference = fitWith(range, options_for(largest, 1.0), start);
  Eigen::MatrixXd chol;
  for (int pass = 0; pass < 2; ++pass) {
    chol = factor_of(reference, false);
    reference = fitWith(range, options_for(largest, 1.0), weighting_of(chol));
  }
  chol = factor_of(reference, false);
  std::vector<double> reference_avar(range.size());
  for (std::size_t i = 0; i < range.size(); ++i) {
    const double s = modelDeviation(reference, range[i].tau);
    reference_avar[i] = s > 0.0 ? s * s : range[i].deviation * range[i].deviation;
  }

  // The curve's band: the interval of the true σ² that each σ̂²_i allows at 1 − p/n (Bonferroni over
  // the fitted points), χ² with the point's effective dof 2σ⁴/Σ_ii.
  const double beta = options.misfit_p / np;
  std::vector<double> band_lo(range.size()), allowed_avar(range.size());
  for (std::size_t i = 0; i < range.size(); ++i) {
    const double sigma_ii = chol.row(static_cast<Eigen::Index>(i)).squaredNorm();
    const double nu = std::max(1.0, 2.0 * reference_avar[i] * reference_avar[i] / sigma_ii);
    const double data = range[i].deviation * range[i].deviation;
    band_lo[i] = data * nu / chiSquareQuantile(1.0 - 0.5 * beta, nu);
    allowed_avar[i] = data * nu / chiSquareQuantile(0.5 * beta, nu);
  }
  auto band_check = [&](const NoiseFit& f) {
    std::vector<std::size_t> outside;
    for (std::size_t i = 0; i < range.size(); ++i) {
      const double model = std::pow(modelDeviation(f, range[i].tau), 2);
      if (model < band_lo[i] || model > allowed_avar[i]) outside.push_back(i);
    }
    return outside;
  };
  // Every candidate under the comparison's Σ: the selection is repeated (a ramp test, a demotion)
  // and the conditional intervals need each candidate's τ_m.
  std::map<unsigned, NoiseFit> at_chol;
  auto fit_at_chol = [&](unsigned mask) -> const NoiseFit& {
    auto it = at_chol.find(mask);
    if (it == at_chol.end())
      it = at_chol.emplace(mask, fitWith(range, options_for(mask, 1.0), weighting_of(chol))).first;
    return it->second;
  };
  auto select = [&](unsigned excluded) {
    // The best score among the candidates that stay inside the curve's band; if none does, the
    // best score (and a misfit verdict below).
    unsigned best = 0, best_inside = 0;
    double best_score = kInfinity, best_inside_score = kInfinity;
    for (unsigned mask = 1; mask <= full; ++mask) {
      if ((mask & required) != required || (mask & excluded) != 0 || !fits_points(mask)) continue;
      const NoiseFit& f = fit_at_chol(mask);
      if (!all_positive(mask, f)) continue;  // the same fit as a smaller subset
      const double score = f.chi_square + cost_of(mask);
      if (score < best_score) {
        best_score = score;
        best = mask;
      }
      if (score < best_inside_score && band_check(f).empty()) {
        best_inside_score = score;
        best_inside = mask;
      }
    }
    if (best_inside != 0) best = best_inside;
    if (best == 0)
      throw std::invalid_argument("fitNoiseModel: " + std::to_string(np) +
                                  " points in the fitted range cannot determine any term subset");
    return best;
  };

  // A ramp is claimed only by a test of R = 0 against the chosen model with the RRW free, under the
  // covariance of that null model. A ramp is deterministic and adds no variance, so Σ of a model
  // in which it took the long-τ rise has no RRW variance exactly where its evidence lies: the
  // points there look precise, the rise significant, and the ramp stood in for the RRW in 6 % of
  // MEMS records (at twice a parameter's price, and with the drop tested nested under the shared
  // Σ, 5 %). Under the null's own Σ the drop is ½χ²(0) + ½χ²(1), so the penalty is a level-α test.
  // Σ of a model's own fit: from the comparison's Σ, recomputed from the model's fit twice (as
  // fitNoiseTerms does).
  auto own_sigma = [&](unsigned mask) {
    Eigen::MatrixXd l = chol;
    for (int pass = 0; pass < 2; ++pass) l = factor_of(fitWith(range, options_for(mask, 1.0), weighting_of(l)));
    return l;
  };
  // The χ² drop from `null` to `alt` (null plus terms) under the null's own Σ: the nested tests of
  // a ramp and of a bump the selection left out.
  auto nested_drop = [&](unsigned null, unsigned alt) {
    const Eigen::MatrixXd l0 = own_sigma(null);
    return fitWith(range, options_for(null, 1.0), weighting_of(l0)).chi_square -
           fitWith(range, options_for(alt, 1.0), weighting_of(l0)).chi_square;
  };
  auto ramp_supported = [&](unsigned mask, unsigned excluded) {
    if (bit_r >= allowed.size() || !(mask & (1u << bit_r))) return true;
    unsigned with_k = mask;
    if (bit_k < allowed.size() && !(excluded & (1u << bit_k))) with_k |= 1u << bit_k;
    const unsigned null = with_k & ~(1u << bit_r);
    if (null == 0 || !fits_points(with_k)) return true;
    return nested_drop(null, with_k) > penalty;
  };
  auto select_tested = [&](unsigned excluded) {
    const unsigned b = select(excluded);
    if (ramp_supported(b, excluded)) return b;
    return select(excluded | (1u << bit_r));
  };
  unsigned best = select_tested(0);
  NoiseFit chosen = fitWith(range, options_for(best, 1.0), weighting_of(chol));

  auto misfit_of = [&](const NoiseFit& f, const std::vector<std::size_t>& outside) {
    const double thr = f.dof > 0 ? chiSquareQuantile(1.0 - options.misfit_p, f.dof) : kInfinity;
    return (f.dof > 0 && f.chi_square > thr) || !outside.empty();
  };
  out.outside_band = band_check(chosen);
  bool misfit = misfit_of(chosen, out.outside_band);

  // Under a misfit the model does not represent the curve, and the estimates' covariance alone
  // understates what the points can tell: a model-error floor, an independent (f·σ²_i)² on each
  // point's variance, is added with f such that χ²/dof = 1 (the excess-variance form of the Birge
  // ratio). It keeps hyper-precise short-τ points from deciding a model that cannot follow them
  // (a spectral line's tail), widens the intervals by about sqrt(χ²/dof), and is the covariance
  // under which the doubtful terms are tested.
  const Eigen::MatrixXd sigma_base = chol * chol.transpose();
  const std::vector<double>& base_avar = reference_avar;
  auto floored = [&](double f) {
    Eigen::MatrixXd sigma = sigma_base;
    for (Eigen::Index i = 0; i < sigma.rows(); ++i)
      sigma(i, i) += f * f * base_avar[static_cast<std::size_t>(i)] * base_avar[static_cast<std::size_t>(i)];
    return Eigen::MatrixXd(Eigen::LLT<Eigen::MatrixXd>(sigma).matrixL());
  };
  auto model_error_for = [&](unsigned mask) {
    const double dof = np - params_of(mask);
    auto reduced = [&](double f) {
      const Eigen::MatrixXd l = floored(f);
      return fitWith(range, options_for(mask, 1.0), weighting_of(l)).chi_square / dof;
    };
    if (!(dof > 0.0) || reduced(0.0) <= 1.0) return 0.0;
    double lo = 0.0, hi = 0.01;
    while (reduced(hi) > 1.0 && hi < 10.0) {
      lo = hi;
      hi *= 4.0;
    }
    for (int it = 0; it < 14; ++it) {  // to ~0.5 % of f: the intervals move far less than that
      const double mid = lo > 0.0 ? std::sqrt(lo * hi) : 0.5 * hi;
      (reduced(mid) > 1.0 ? lo : hi) = mid;
    }
    return hi;
  };

  // Demotions: the terms of the chosen model that the curve does not allow, and under a misfit the
  // terms it makes doubtful, leave the candidates, and the selection is repeated over the rest (a
  // plain refit without them would inflate the remaining terms to make up for them).
  std::array<double, kNumTerms> curve_bound{};
  curve_bound.fill(kInfinity);
  bool misfit_tested = false;
  unsigned excluded = 0;
  for (std::size_t round = 0; round < allowed.size(); ++round) {
    unsigned drop = 0;
    const double tau_m = chosen.markov_tau.value > 0.0 ? chosen.markov_tau.value : 1.0;
    for (std::size_t j = 0; j < allowed.size(); ++j) {
      // The long-τ terms claim a floor or a rise; Q and N are held by the shortest, most precise
      // points, and one that has grown to stand in for a missing term is the misfit's symptom.
      const int t = allowed[j];
      if (!(best & (1u << j)) || (required & (1u << j)) || t == kQ || t == kN) continue;
      const double c = coefficientFromTerm(t, (chosen.*kTermMember[t]).value);
      double bound_c = kInfinity;
      for (std::size_t i = 0; i < range.size(); ++i)
        bound_c = std::min(bound_c, allowed_avar[i] / basis(t, range[i].tau, tau_m));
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
      const Eigen::MatrixXd l = floored(model_error_for(best));
      const double with = fitWith(range, options_for(best, 1.0), weighting_of(l)).chi_square;
      for (std::size_t j = 0; j < allowed.size(); ++j) {
        const unsigned without = best & ~(1u << j);
        if (!(best & (1u << j)) || (required & (1u << j)) || without == 0) continue;
        const int t = allowed[j];
        bool dominant = false;
        for (const Point& p : range) {
          const double mine = coefficientFromTerm(t, (chosen.*kTermMember[t]).value) * basis(t, p.tau, tau_m);
          dominant = dominant || mine > 0.5 * std::pow(modelDeviation(chosen, p.tau), 2);
        }
        if (dominant) continue;
        const double gain = fitWith(range, options_for(without, 1.0), weighting_of(l)).chi_square - with;
        if (gain < cost_of(best) - cost_of(without)) drop |= 1u << j;
      }
    }
    if (drop == 0 || (best & ~drop) == 0) break;
    for (std::size_t j = 0; j < allowed.size(); ++j)
      if (drop & (1u << j)) out.demoted.emplace_back(names[allowed[j]]);
    excluded |= drop;
    misfit = true;  // the model the curve chose left its band or could not be trusted
    best = select_tested(excluded);
    chosen = fitWith(range, options_for(best, 1.0), weighting_of(chol));
    out.outside_band = band_check(chosen);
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
  const Eigen::MatrixXd own_chol = misfit ? chol : own_sigma(best);
  out.model_error = misfit ? model_error_for(best) : 0.0;
  const Eigen::MatrixXd final_chol = out.model_error > 0.0 ? floored(out.model_error) : own_chol;
  out.fit = fitWith(range, options_for(best, 1.0), weighting_of(final_chol));
  out.fit.chi_square = chosen.chi_square;  // under the estimates' covariance: the misfit measure
  out.fit.dof = chosen.dof;
  // B and K conditional on the whole choice (docs/allan.md, "B and K: intervals conditional on
  // the whole choice"): the term's coefficient in the chosen model with both, its GLS estimate a
  // normal truncated to the shifts at which the selection chooses what it chose
  // (allan_selective.cpp). The rules above held FOG B in 60 % and MEMS K in 82 % at 68.3 %; they
  // stand under a misfit and where the rule does not reproduce the choice; where it does, they are
  // not computed for B and K.
  const std::array<Term*, kNumTerms> slots = termsOf(out.fit);
  std::array<bool, kNumTerms> conditioned{};
  std::array<double, kNumTerms> conditional_bound{};
  if (!misfit) {
    SelectionRule rule;
    rule.allowed = allowed;
    rule.chol_lower = &chol;
    for (std::size_t i = 0; i < range.size(); ++i) {
      const double data = range[i].deviation * range[i].deviation;
      rule.band_lo_factor.push_back(band_lo[i] / data);
      rule.band_hi_factor.push_back(allowed_avar[i] / data);
    }
    auto masks_without = [&](unsigned left_out) {
      rule.masks.clear();
      rule.price.clear();
      rule.tau_m.clear();
      for (unsigned mask = 1; mask <= full; ++mask) {
        if ((mask & required) != required || (mask & left_out) != 0 || !fits_points(mask)) continue;
        rule.masks.push_back(mask);
        rule.price.push_back(cost_of(mask));
        const double tau_m = fit_at_chol(mask).markov_tau.value;
        rule.tau_m.push_back(tau_m > 0.0 ? tau_m : 1.0);
      }
    };
    masks_without(0);
    unsigned target = best;
    if (bit_b < allowed.size()) target |= 1u << bit_b;
    if (bit_k < allowed.size()) target |= 1u << bit_k;
    std::vector<int> target_terms;
    for (std::size_t j = 0; j < allowed.size(); ++j)
      if (target & (1u << j)) target_terms.push_back(allowed[j]);
    const double tau_m = out.fit.markov_tau.value > 0.0 ? out.fit.markov_tau.value : 1.0;
    struct Conditional {
      double estimate, sd;
      std::vector<Interval> support;
    };
    bool ramp_left_out = false;  // the choice was the ramp test's: the rule without R reproduces it
    auto conditional = [&](int t, const Eigen::MatrixXd& l_dist) -> std::optional<Conditional> {
      const Contrast c = glsContrast(range, target_terms, tau_m, t, l_dist);
      if (!(c.sd > 0.0 && std::isfinite(c.sd) && std::isfinite(c.estimate))) return std::nullopt;
      std::vector<Interval> region = selectionRegion(range, rule, c.direction, best, 12.0 * c.sd);
      if (region.empty() && !ramp_left_out && bit_r < allowed.size() && !(best & (1u << bit_r))) {
        ramp_left_out = true;
        masks_without(1u << bit_r);
        region = selectionRegion(range, rule, c.direction, best, 12.0 * c.sd);
      }
      if (region.empty()) return std::nullopt;
      for (Interval& i : region) {
        i.lo += c.estimate;
        i.hi += c.estimate;
      }
      return Conditional{c.estimate, c.sd, std::move(region)};
    };
    const double alpha = 1.0 - base.confidence;
    if (fits_points(target)) {
      const FitOptions target_options = options_for(target, 1.0);
      const NoiseFit target_fit = fitWith(range, target_options, weighting_of(final_chol));
      // The limit where the observed estimate's conditional CDF is p, under Σ at the model with
      // the term at that limit and the others re-solved (the score rule): the fixed point
      // L = g(L) of g(L), the limit under Σ at L, from Σ of the model with both. Guards
      // (docs/allan.md): the term is held at no more than what the curve allows for it alone,
      // where near a region's edge the passes ran away (a 95 % MEMS K bound 1800 times its truth);
      // and where two passes straddle the fixed point (a plain iteration alternated between two
      // values) it is found by bisection between them.
      auto limit = [&](int t, double p) -> std::optional<double> {
        double allows = kInfinity;
        for (std::size_t i = 0; i < range.size(); ++i)
          allows = std::min(allows, allowed_avar[i] / basis(t, range[i].tau, tau_m));
        double sd = 0.0;
        auto limit_under = [&](const Eigen::MatrixXd& l) -> std::optional<double> {
          const std::optional<Conditional> c = conditional(t, l);
          if (!c) return std::nullopt;
          sd = c->sd;
          return std::clamp(truncatedNormalMeanAt(c->estimate, c->sd, c->support, p), 0.0, allows);
        };
        auto g = [&](double held) -> std::optional<double> {
          return limit_under(factor_of(heldAt(range, target_fit, t, termFromCoefficient(t, held), final_chol)));
        };
        const std::optional<double> at = limit_under(factor_of(target_fit));
        if (!at) return std::nullopt;
        return scoreRuleFixedPoint(*at, g, [&](double held) { return 0.005 * std::max(held, sd); });
      };
      // The value stays the chosen model's, the model that follows the curve (with the conditional
      // median instead, the model drawn left the curve's band in 28 % of FOG and MEMS fits); said
      // when it lies outside the interval, rather than the interval stretched to it (that took
      // MEMS B to 77.5 % at 68.3 %).
      auto say_if_outside = [&](const char* name, const Term& term, std::size_t partner) {
        if (term.value >= term.lo && term.value <= term.hi) return;
        const bool partner_left_out = partner < allowed.size() && !(best & (1u << partner));
        out.value_outside_interval.emplace_back(name);
        out.warnings.push_back(
            std::string(name) + " " + formatNumber(term.value) + " lies outside its interval [" +
            formatNumber(term.lo) + ", " + formatNumber(term.hi) + "]: the value is the chosen model's; the interval " +
            (partner_left_out ? "also allows for " + std::string(names[allowed[partner]]) +
                                    ", which the selection left out but the data do not rule out"
                              : std::string("allows for the selection, which took the term where it came out high")));
      };
      // σ_GM as B and K: a bump chosen without B takes the floor's share (FOG + Markov records:
      // σ_GM 1.1 times its truth, its interval in the chosen model holding it in 25 % at 68.3 %).
      for (const std::size_t j : {bit_b, bit_k, bit_gm}) {
        if (j >= allowed.size() || (j == bit_gm && !(best & (1u << j)))) continue;
        const int t = allowed[j];
        if (best & (1u << j)) {
          Term& term = *slots[t];
          const std::optional<double> lo = limit(t, 1.0 - 0.5 * alpha);
          const std::optional<double> hi = limit(t, 0.5 * alpha);
          // An upper limit at 0: the points sit at the edge of the region where this choice is
          // made, and given it they are unlikely for any θ ≥ 0 (at most α/2 of the records with
          // θ ≥ 0; 5 of 101 resolved B and K of the FOG records at 68.3 %). [0, 0] would read as
          // "resolved at 0", so the rules above stand there.
          if (!lo || !hi || !(*hi > 0.0)) continue;
          term.lo = termFromCoefficient(t, *lo);
          term.hi = termFromCoefficient(t, *hi);
          conditioned[static_cast<std::size_t>(t)] = true;
          const std::size_t partner = j == bit_b ? bit_k : bit_b;
          say_if_outside(names[t], term, partner);
          // τ_m is not linear in the points: its interval is the linearised one of the model
          // with B and K, whose normal matrix holds the τ_m column (in the chosen model it held the
          // truth in 44 % of those records at 68.3 %).
          if (t == kGM && std::isfinite(target_fit.markov_tau.hi) && target_fit.markov_tau.hi > 0.0) {
            out.fit.markov_tau.lo = target_fit.markov_tau.lo;
            out.fit.markov_tau.hi = target_fit.markov_tau.hi;
            say_if_outside("markov_tau", out.fit.markov_tau, partner);
          }
          continue;
        }
        const std::optional<double> bound = limit(t, alpha);
        if (!bound) continue;
        conditional_bound[static_cast<std::size_t>(t)] = termFromCoefficient(t, *bound);
        conditioned[static_cast<std::size_t>(t)] = true;
      }
    }
  }
  {
    // A resolved term's interval carries the uncertainty of the selection, in two parts.
    // (1) Which model: the model-averaged tail-area interval (MATA, Turek & Fletcher 2012) over
    // the candidates that hold the term, each weighted by exp(−Δscore/2) with the selection's own
    // score (Burnham & Anderson 2002): a term that another term may stand in for (K for a barely
    // visible floor in FOG records) takes that candidate's estimate into its interval. (2) That
    // it was selected: in each candidate the term is there because its χ² drop z² = (ĉ/s)² beat
    // its price a², so its tail is that of the normal truncated to z > a (Lee, Sun, Sun & Taylor
    // 2016; the same rule as the unresolved bound's z < a). Without (2), B was resolved in FOG only
    // where it came out high (16 of 38 resolved records held the truth at 68.3 %, z mean +1.4).
    // Before, (1) was the unconditional σ of Buckland, Burnham & Augustin (1997), which counts
    // each candidate without the term as an estimate 0: K's intervals came out 2–3× the spread of
    // its estimates and covered 76–89 % at 68.3 %.
    struct Candidate {
      double score;
      unsigned mask;
      NoiseFit fit;
    };
    std::vector<Candidate> candidates;
    for (unsigned mask = 1; mask <= full; ++mask) {
      if ((mask & required) != required || (mask & excluded) != 0 || !fits_points(mask)) continue;
      NoiseFit f = mask == best ? out.fit : fitWith(range, options_for(mask, 1.0), weighting_of(final_chol));
      if (!all_positive(mask, f)) continue;  // the same fit as a smaller subset
      candidates.push_back({f.chi_square + cost_of(mask), mask, f});
    }
    const double z_ref = std::sqrt(chiSquareQuantile(base.confidence, 1.0));
    for (std::size_t j = 0; j < allowed.size(); ++j) {
      const int t = allowed[j];
      if (!(best & (1u << j)) || conditioned[static_cast<std::size_t>(t)]) continue;
      std::vector<SelectedEstimate> evidence;
      bool unbounded = false;
      for (const Candidate& k : candidates) {
        if (!(k.mask & (1u << j))) continue;
        const Term& term = k.fit.*kTermMember[t];
        const double c = coefficientFromTerm(t, term.value);
        if (!std::isfinite(term.hi)) {
          unbounded = unbounded || k.mask == best;
          continue;
        }
        // Under a misfit the candidates are fitted under the covariance with the model-error
        // floor, which is the misfit's widening: scaling by interval_scale as well widened twice.
        const double sd = (coefficientFromTerm(t, term.hi) - c) / z_ref;
        if (!(sd > 0.0)) continue;
        const unsigned without = k.mask & ~(1u << j);
        const bool selected_by_z = !(required & (1u << j)) && without != 0;
        const double a = selected_by_z ? std::sqrt(cost_of(k.mask) - cost_of(without)) : -kInfinity;
        evidence.push_back({k.score, c, sd, a});  // the score, made a weight below
      }
      // Weights relative to the best candidate that holds the term (MATA renormalises over them).
      double lowest = kInfinity;
      for (const SelectedEstimate& e : evidence) lowest = std::min(lowest, e.weight);
      for (SelectedEstimate& e : evidence) e.weight = std::exp(-0.5 * (e.weight - lowest));
      if (unbounded) {
        slots[t]->hi = kInfinity;
        continue;
      }
      if (evidence.empty()) continue;
      const Interval limits = selectiveAveragedInterval(evidence, base.confidence);
      slots[t]->lo = termFromCoefficient(t, std::min(limits.lo, coefficientFromTerm(t, slots[t]->value)));
      slots[t]->hi = termFromCoefficient(t, std::max(limits.hi, coefficientFromTerm(t, slots[t]->value)));
    }
    // B and K substitute for each other over the long-τ end of a record (a floor against a rise):
    // where the selection kept one and left the other out, the one kept carries the other's share
    // (tactical FOG: resolved B held the truth in 15 of 37 records with K left out, 41 %, its
    // estimate 1.16× what the fit with both gives; MEMS B in 27 of 59). Conditioning on the
    // selection cannot mend that: it covers the chosen model's own coefficient, not the truth, when
    // that model lacks a term the data did not rule out. So the interval of the one kept is its
    // interval in the model with both, under that model's own Σ (extended to the chosen model's
    // value if that lies outside); if the other comes out 0 there, the chosen model is that model.
    if (!misfit && bit_k < allowed.size()) {
      // And a ramp kept with K left out is taken in the model with K, as its claim was tested (a
      // ramp swamps the RRW's rise: in MEMS + ramp records K was left out in 90 of 100 and R came
      // out 1.05× its truth, its interval holding it in 27 %). Not K with R: a K kept with R free
      // is widened by R's τ² in every record whose R comes out > 0 (K covered 84–87 % so).
      for (const auto& [kept, other] : {std::pair{bit_b, bit_k}, std::pair{bit_k, bit_b}, std::pair{bit_r, bit_k}}) {
        if (kept >= allowed.size() || other >= allowed.size() || !(best & (1u << kept)) || (best & (1u << other)) ||
            (excluded & (1u << other)) || !fits_points(best | (1u << other)) ||
            conditioned[static_cast<std::size_t>(allowed[kept])])
          continue;
        const FitOptions both = options_for(best | (1u << other), 1.0);
        NoiseFit f = fitWith(range, both, weighting_of(final_chol));
        if (!((f.*kTermMember[allowed[other]]).value > 0.0)) continue;
        const Eigen::MatrixXd l = factor_of(f);
        f = fitWith(range, both, weighting_of(l));
        const Term& in_both = f.*kTermMember[allowed[kept]];
        if (!((f.*kTermMember[allowed[other]]).value > 0.0) || !std::isfinite(in_both.hi)) continue;
        Term& mine_t = *slots[allowed[kept]];
        mine_t.lo = std::min(in_both.lo, mine_t.value);
        mine_t.hi = std::max(in_both.hi, mine_t.value);
      }
    }
    // τ_m: its interval in the chosen model, which includes the coefficients' uncertainty (its
    // column is in the normal matrix).
  }
  if (misfit) {
    std::string why = "reduced chi-square " + formatNumber(out.reduced_chi_square) + " (threshold " +
                      formatNumber(out.misfit_threshold) + ", p = " + formatNumber(options.misfit_p) + ", " +
                      std::to_string(chosen.dof) + " dof)";
    if (!out.outside_band.empty())
      why += ", model outside the curve's band at " + std::to_string(out.outside_band.size()) + " point(s) from " +
             formatNumber(range[out.outside_band.front()].tau) + " s";
    out.warnings.push_back("misfit: " + why + ": the noise model does not represent the curve; a model error of " +
                           formatNumber(100.0 * out.model_error) + " % per point widens the intervals (about x" +
                           formatNumber(out.interval_scale) + ")");
  }
  for (const std::string& d : out.demoted)
    out.warnings.push_back(d + " not resolved: the curve does not support it (" +
                           (misfit ? std::string("misfit") : std::string("above the curve's band")) +
                           "); only an upper bound is given");

  // Every allowed term left out: not resolved, with the bound of the chosen model plus that term.
  for (std::size_t j = 0; j < allowed.size(); ++j) {
    if (best & (1u << j)) continue;
    const int t = allowed[j];
    Term bound{};
    bound.fitted = true;
    bound.resolved = false;
    if (conditioned[static_cast<std::size_t>(t)]) {
      bound.hi = conditional_bound[static_cast<std::size_t>(t)];
    } else if (params_of(best | (1u << j)) < np) {
      // An upper bound is one-sided, and it is stated only where the selection left the term out,
      // which it does when the term's z = ĉ/s in the chosen model plus the term is below
      // a = sqrt(its price): the bound is conditional on that. Selective inference for a
      // one-dimensional selection (Lee, Sun, Sun & Taylor 2016): the bound U is the mean at which
      // the observed z is the (1 − c) quantile of the normal truncated to z < a,
      //   Φ(z − U/s) / Φ(a − U/s) = 1 − c.
      // The plain one-sided ĉ + Φ⁻¹(c)·s held the truth in 38 % (FOG K) to 54 % (MEMS K) of the
      // unresolved records at 68.3 %: they are the records where the term came out low. A clamped
      // coefficient takes the z of its unconstrained fit.
      // At scale 1: under a misfit final_chol carries the model-error floor, the misfit's widening.
      const FitOptions with_t = options_for(best | (1u << j), 1.0);
      const double z_ref = std::sqrt(chiSquareQuantile(base.confidence, 1.0));
      const double a = std::sqrt(cost_of(best | (1u << j)) - cost_of(best));
      auto selective_hi = [&](const NoiseFit& f, const Eigen::MatrixXd& l) {
        const Term& term = f.*kTermMember[t];
        if (!std::isfinite(term.hi)) return kInfinity;
        const double c_hat = coefficientFromTerm(t, term.value);
        const double sd = (coefficientFromTerm(t, term.hi) - c_hat) / z_ref;
        if (!(sd > 0.0)) return term.hi;
        // A clamped coefficient: the z the data gave it without the constraint (z = 0 instead
        // made the bound hold K in 80 of 82 unresolved short MEMS records at 68.3 %). Not under a
        // misfit: there the model is rejected, and how far below 0 it puts a term measures the
        // other terms' overshoot, not the term (the 50-s cycle's Markov bump put B's z so far
        // below 0 that its bound was 0 under a 30 deg/h floor); the clamp's z = 0 stays.
        const double z = c_hat > 0.0 ? c_hat / sd : misfit ? 0.0 : std::min(0.0, unconstrainedZ(range, f, t, l));
        return termFromCoefficient(t, sd * selectiveUpperBound(z, a, base.confidence));
      };
      NoiseFit with = fitWith(range, with_t, weighting_of(final_chol));
      bound.hi = selective_hi(with, final_chol);
      // The bound is where the data would reject the term's value, and a noise term's value sets
      // the variance of the estimates it dominates: Σ is taken at the model with the term at its
      // bound (the score interval's rule, as Wilson's for a proportion), not at the chosen model,
      // which lacks it. With Σ from a model without K, the bound of an RRW that the selection did
      // not take held its truth in 24 of 41 MEMS records at 95 %. A fixed point, a few passes (the
      // bound grows with its own Σ, less than in proportion). The other terms keep their fit at
      // the chosen model's Σ (with them re-fitted under the bound, Σ would be a little smaller).
      if (!misfit && (t == kB || t == kK)) {
        for (int pass = 0; pass < 4 && std::isfinite(bound.hi) && bound.hi > 0.0; ++pass) {
          NoiseFit at = with;
          (at.*kTermMember[t]).value = bound.hi;
          const Eigen::MatrixXd l = factor_of(at);
          const double next = selective_hi(fitWith(range, with_t, weighting_of(l)), l);
          const bool settled = std::abs(next - bound.hi) <= 0.005 * bound.hi;
          bound.hi = std::max(bound.hi, next);
          if (settled) break;
        }
      }
    } else {
      bound.hi = kInfinity;
    }
    bound.hi = std::min(bound.hi, curve_bound[static_cast<std::size_t>(t)]);
    *slots[t] = bound;
  }
  // A Markov bump the selection left out but the data do not rule out. It is charged two
  // parameters (σ_GM and its searched τ_m), and a bump between the floor and the rise at the
  // curve's own level is seldom worth that: in FOG + Markov records the selection took it for B in
  // half, with B 2.5 times its truth and its interval holding it in 1 of 53 at 95 %. The bump is
  // tested as one term, against the chosen model with B and K free under that model's own Σ, at
  // the price any single term pays: where its χ² drop beats that price, B's, K's and σ_GM's
  // intervals are joined with those of the model with the bump (their linearised intervals, whose
  // normal matrix holds the τ_m column). Without a bump this test passes in 1–3.5 % of records.
  if (!misfit && bit_gm < allowed.size() && !(best & (1u << bit_gm)) && !(excluded & (1u << bit_gm))) {
    unsigned without_bump = best;
    for (const std::size_t j : {bit_b, bit_k})
      if (j < allowed.size() && !(excluded & (1u << j))) without_bump |= 1u << j;
    const unsigned with_bump = without_bump | (1u << bit_gm);
    if (fits_points(with_bump)) {
      const double drop = nested_drop(without_bump, with_bump);
      if (drop > penalty) {
        const NoiseFit bump = fitWith(range, options_for(with_bump, 1.0), weighting_of(own_sigma(with_bump)));
        if (bump.markov_sigma.value > 0.0) {
          for (const int t : {kB, kK, kGM}) {
            const Term& in_bump = bump.*kTermMember[t];
            if (!in_bump.fitted || !std::isfinite(in_bump.hi)) continue;
            slots[t]->lo = std::min(slots[t]->lo, in_bump.lo);
            slots[t]->hi = std::max(slots[t]->hi, in_bump.hi);
          }
          out.markov_not_ruled_out = true;
          out.warnings.push_back(fmt::format(
              "a Gauss-Markov bump is not ruled out (sigma {:.3g} at tau_m {:.3g} s; its chi-square drop {:.3g} "
              "beats one term's price {:.3g}, not the two the selection charges a Markov term): the intervals of "
              "bias_instability, rrw and markov_sigma allow for it",
              bump.markov_sigma.value, bump.markov_tau.value, drop, penalty));
        }
      }
    }
  }
  // A resolved ramp's variance is its cross term with the noise (docs/allan.md, "The covariance of
  // the estimates"), which carries the rate's drift over the record and so scales with the RRW:
  // with Σ at K's estimate, R is as precise as K is small, and where R takes the whole rise K comes
  // out near 0 and R's interval shrinks to a few per cent (five of eight 95 % misses in 40 MEMS +
  // ramp records). K is a nuisance parameter of R's Σ whose value the data leave open up to K's own
  // upper end at the same confidence (its bound, or its interval's hi if resolved): R's interval
  // is the union of those at each K in [0, K_hi] (the projection of the joint confidence set onto
  // R), and as R's half-width grows with K that union is the interval at Σ of the model with both,
  // K held at K_hi and the other terms re-solved given it, joined with the one already given. With
  // R left at its fit instead, that model lies above the curve at long τ and its Σ is too large
  // everywhere (R covered 99 % at 95 % of 200 records, its lower end 0 in half).
  if (!misfit && bit_r < allowed.size() && bit_k < allowed.size() && (best & (1u << bit_r)) &&
      out.fit.rate_ramp.resolved && !(excluded & (1u << bit_k)) && fits_points(best | (1u << bit_k))) {
    const double k_hi = std::max(out.fit.rate_random_walk.value, out.fit.rate_random_walk.hi);
    if (std::isfinite(k_hi) && k_hi > 0.0) {
      const FitOptions both = options_for(best | (1u << bit_k), 1.0);
      NoiseFit at = fitWith(range, both, weighting_of(final_chol));
      if (k_hi > at.rate_random_walk.value) at = heldAt(range, at, kK, k_hi, final_chol);
      const Eigen::MatrixXd l = factor_of(at);
      const Term r_at = fitWith(range, both, weighting_of(l)).rate_ramp;
      if (std::isfinite(r_at.hi) && r_at.hi > 0.0) {
        out.fit.rate_ramp.lo = std::min(out.fit.rate_ramp.lo, r_at.lo);
        out.fit.rate_ramp.hi = std::max(out.fit.rate_ramp.hi, r_at.hi);
      }
    }
  }
  if (!out.fit.markov_sigma.resolved || !(out.fit.markov_sigma.value > 0.0)) out.fit.markov_tau = Term{};
  // A curve that never turns up has not shown the long-τ terms; say so rather than leave a bound
  // that reads like a measurement.
  out.record_too_short = no_minimum && !out.fit.rate_random_walk.resolved;
  if (out.record_too_short)
    out.warnings.push_back("record too short: the curve still falls at tau = " + formatNumber(out.tau_hi) +
                           " s, so rate random walk is not resolved (only an upper bound)");
  // A bound of 0 (no θ ≥ 0 makes the points likely; short FOG B, 68.3 %: 56 of 199) reads as "absent".
  for (const int t : allowed) {
    if (slots[t]->fitted && !slots[t]->resolved && slots[t]->hi == 0.0 && !(t == kK && out.record_too_short)) {
      out.zero_bound.emplace_back(names[t]);
      out.warnings.push_back(std::string(names[t]) + " upper bound 0: the points lie lower than even " + names[t] +
                             " = 0 makes likely; that does not show it is absent, only that this record cannot see it");
    }
  }
  return out;
}

}  // namespace nf::est::allan
