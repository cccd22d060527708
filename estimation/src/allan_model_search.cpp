// The comparison that chooses the term subset (allan_model.cpp's header says why it is built so):
// every candidate under one Σ, that of the largest model, the curve's band, the nested test a ramp
// must pass, and the model-error floor of a misfit.

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "allan_model_detail.h"
#include "nf/estimation/statistics.h"

namespace nf::est::allan::detail {

std::string formatNumber(double v) {
  return fmt::format("{:.3g}", v);
}

ModelSearch::ModelSearch(std::vector<Point> fitted_points, std::int64_t num_samples, const ModelFitOptions& fit_options)
    : range(std::move(fitted_points)), samples(num_samples), options(fit_options), base(fit_options.terms) {
  if (base.quantization) allowed.push_back(kQ);
  if (base.white_rate) allowed.push_back(kN);
  if (base.bias_instability) allowed.push_back(kB);
  if (base.rate_random_walk) allowed.push_back(kK);
  if (base.rate_ramp) allowed.push_back(kR);
  if (base.gauss_markov || options.markov_candidate) allowed.push_back(kGM);
  if (allowed.empty()) throw std::invalid_argument("fitNoiseModel: no term enabled");
  search_tau = std::find(allowed.begin(), allowed.end(), kGM) != allowed.end() && !base.markov_tau_s;
  for (std::size_t j = 0; j < allowed.size(); ++j)
    if (allowed[j] == kGM && base.gauss_markov) required |= 1u << j;
  if (!(options.relative_sigma_floor >= 0.0 && options.relative_sigma_floor < 1.0))
    throw std::invalid_argument("fitNoiseModel: relative_sigma_floor must be in [0, 1)");
  if (!(base.confidence > 0.5 && base.confidence < 1.0))
    throw std::invalid_argument(
        "fitNoiseModel: confidence must be in (0.5, 1) (an unresolved term's one-sided upper bound needs it)");
  if (!(options.term_penalty >= 0.0 && std::isfinite(options.term_penalty)))
    throw std::invalid_argument("fitNoiseModel: term_penalty must be finite and >= 0");
  // The selection's price of a subset: the penalty per parameter. Every coefficient is one-sided
  // (c ≥ 0), so the χ² drop of a term whose truth is 0 is ½χ²(0) + ½χ²(1) and the penalty
  // χ²₁(1 − 2α) is a test at level α (6.63: α = 0.5 %); a ramp is no exception. What let a ramp be
  // claimed in 6 % of MEMS records was not its price but a comparison of non-nested models (a ramp
  // in the RRW's place): that is the nested test in `selectTested`.
  penalty = options.term_penalty > 0.0 ? options.term_penalty : chiSquareQuantile(0.99, 1.0);
  np = static_cast<int>(range.size());
  full = (1u << allowed.size()) - 1u;
  bit_b = bit_k = bit_r = bit_gm = allowed.size();
  for (std::size_t j = 0; j < allowed.size(); ++j) {
    if (allowed[j] == kB) bit_b = j;
    if (allowed[j] == kK) bit_k = j;
    if (allowed[j] == kR) bit_r = j;
    if (allowed[j] == kGM) bit_gm = j;
  }

  // Reference model: independent points (EDF capped at a 5 % point, as the fit was before), the
  // largest term set the points carry.
  unsigned largest = full;
  while (!fitsPoints(largest) && largest != 0) largest &= largest - 1u;  // drop the lowest terms first
  if (largest == 0)
    throw std::invalid_argument("fitNoiseModel: " + std::to_string(np) +
                                " points in the fitted range cannot determine any term subset");
  largest_ = largest;
  referenceOf(range, chol, reference_avar);
  sigma_base_ = chol * chol.transpose();
  bandOf(range, reference_avar, chol, band_lo, allowed_avar);
}

// Σ from the largest model, fitted by GLS under its own Σ twice, from independent points (EDF
// capped at a 5 % point, as the fit was before): a candidate's own Σ would judge it by itself (a
// model without B or K predicts small variances at long τ and then calls the data there a misfit,
// or the other way round), while the largest model follows the curve, and the variance of an
// estimate is set by the curve's level and shape.
void ModelSearch::referenceOf(const std::vector<Point>& points, Eigen::MatrixXd& l, std::vector<double>& avar) const {
  Weighting start;
  start.edf_cap = 2.0 / (0.05 * 0.05);
  start.markov_span = kMarkovSpan;
  NoiseFit reference = fitWith(points, optionsFor(largest_), start);
  for (int pass = 0; pass < 2; ++pass) {
    l = factorOf(reference, false);
    reference = fitWith(points, optionsFor(largest_), weightingOf(l));
  }
  l = factorOf(reference, false);
  avar.resize(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    const double s = modelDeviation(reference, points[i].tau);
    avar[i] = s > 0.0 ? s * s : points[i].deviation * points[i].deviation;
  }
}

// The curve's band: the interval of the true σ² that each σ̂²_i allows at 1 − p/n (Bonferroni over
// the fitted points), χ² with the point's effective dof 2σ⁴/Σ_ii.
void ModelSearch::bandOf(const std::vector<Point>& points, const std::vector<double>& ref_avar,
                         const Eigen::MatrixXd& l, std::vector<double>& lo, std::vector<double>& hi) const {
  const double beta = options.misfit_p / np;
  lo.resize(points.size());
  hi.resize(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    const double sigma_ii = l.row(static_cast<Eigen::Index>(i)).squaredNorm();
    const double nu = std::max(1.0, 2.0 * ref_avar[i] * ref_avar[i] / sigma_ii);
    const double data = points[i].deviation * points[i].deviation;
    lo[i] = data * nu / chiSquareQuantile(1.0 - 0.5 * beta, nu);
    hi[i] = data * nu / chiSquareQuantile(0.5 * beta, nu);
  }
}

FitOptions ModelSearch::optionsFor(unsigned mask) const {
  FitOptions o = base;
  o.quantization = o.white_rate = o.bias_instability = o.rate_random_walk = o.rate_ramp = o.gauss_markov = false;
  bool* flags[kNumTerms] = {&o.quantization,     &o.white_rate, &o.bias_instability,
                            &o.rate_random_walk, &o.rate_ramp,  &o.gauss_markov};
  for (std::size_t j = 0; j < allowed.size(); ++j)
    if (mask & (1u << j)) *flags[allowed[j]] = true;
  o.interval_scale = 1.0;
  return o;
}

int ModelSearch::paramsOf(unsigned mask) const {
  int k = 0;
  for (std::size_t j = 0; j < allowed.size(); ++j)
    if (mask & (1u << j)) k += (allowed[j] == kGM && search_tau) ? 2 : 1;
  return k;
}

bool ModelSearch::allPositive(unsigned mask, const NoiseFit& f) const {
  for (std::size_t j = 0; j < allowed.size(); ++j)
    if ((mask & (1u << j)) && !((f.*kTermMember[allowed[j]]).value > 0.0)) return false;
  return true;
}

// The shared Σ of the comparison (the reference) leaves the cross term out: the largest model's
// free R follows the long-τ points up in records without a ramp, and its cross term then made those
// points look imprecise for every candidate (MEMS K resolved in 29 of 100 records instead of 41).
// A ramp is claimed by its own nested test under the null's Σ, which has none.
Eigen::MatrixXd ModelSearch::factorOf(const NoiseFit& f, bool ramp_cross_term) const {
  std::vector<double> avar(range.size());
  for (std::size_t i = 0; i < range.size(); ++i) {
    const double s = modelDeviation(f, range[i].tau);
    avar[i] = s > 0.0 ? s * s : range[i].deviation * range[i].deviation;
  }
  AvarModel model = avarModelOf(f);
  if (!ramp_cross_term) model.c_r = 0.0;
  return covarianceFactor(range, samples, model, avar, options.relative_sigma_floor);
}

double ModelSearch::curveAllows(int t, double tau_m) const {
  double allows = kInfinity;
  for (std::size_t i = 0; i < range.size(); ++i)
    allows = std::min(allows, allowed_avar[i] / basis(t, range[i].tau, tau_m));
  return allows;
}

std::vector<std::size_t> ModelSearch::bandCheck(const NoiseFit& f) const {
  std::vector<std::size_t> outside;
  for (std::size_t i = 0; i < range.size(); ++i) {
    const double model = std::pow(modelDeviation(f, range[i].tau), 2);
    if (model < band_lo[i] || model > allowed_avar[i]) outside.push_back(i);
  }
  return outside;
}

bool ModelSearch::misfitOf(const NoiseFit& f, const std::vector<std::size_t>& outside) const {
  const double thr = f.dof > 0 ? chiSquareQuantile(1.0 - options.misfit_p, f.dof) : kInfinity;
  return (f.dof > 0 && f.chi_square > thr) || !outside.empty();
}

// Kept: the selection is repeated (a ramp test, a demotion) and the conditional intervals need
// each candidate's τ_m.
const NoiseFit& ModelSearch::fitAtChol(unsigned mask) {
  auto it = at_chol_.find(mask);
  if (it == at_chol_.end()) it = at_chol_.emplace(mask, fitUnder(mask, chol)).first;
  return it->second;
}

unsigned ModelSearch::select(unsigned excluded) {
  // The best score among the candidates that stay inside the curve's band; if none does, the
  // best score (and a misfit verdict in fitNoiseModel).
  unsigned best = 0, best_inside = 0;
  double best_score = kInfinity, best_inside_score = kInfinity;
  for (unsigned mask = 1; mask <= full; ++mask) {
    if ((mask & required) != required || (mask & excluded) != 0 || !fitsPoints(mask)) continue;
    const NoiseFit& f = fitAtChol(mask);
    if (!allPositive(mask, f)) continue;  // the same fit as a smaller subset
    const double score = f.chi_square + costOf(mask);
    if (score < best_score) {
      best_score = score;
      best = mask;
    }
    if (score < best_inside_score && bandCheck(f).empty()) {
      best_inside_score = score;
      best_inside = mask;
    }
  }
  if (best_inside != 0) best = best_inside;
  if (best == 0)
    throw std::invalid_argument("fitNoiseModel: " + std::to_string(np) +
                                " points in the fitted range cannot determine any term subset");
  return best;
}

Eigen::MatrixXd ModelSearch::ownSigma(unsigned mask) const {
  Eigen::MatrixXd l = chol;
  for (int pass = 0; pass < 2; ++pass) l = factorOf(fitUnder(mask, l));
  return l;
}

double ModelSearch::nestedDrop(unsigned null, unsigned alt) const {
  const Eigen::MatrixXd l0 = ownSigma(null);
  return fitUnder(null, l0).chi_square - fitUnder(alt, l0).chi_square;
}

// A ramp is claimed only by a test of R = 0 against the chosen model with the RRW free, under the
// covariance of that null model. A ramp is deterministic and adds no variance, so Σ of a model
// in which it took the long-τ rise has no RRW variance exactly where its evidence lies: the
// points there look precise, the rise significant, and the ramp stood in for the RRW in 6 % of
// MEMS records (at twice a parameter's price, and with the drop tested nested under the shared
// Σ, 5 %). Under the null's own Σ the drop is ½χ²(0) + ½χ²(1), so the penalty is a level-α test.
bool ModelSearch::rampSupported(unsigned mask, unsigned excluded) const {
  if (bit_r >= allowed.size() || !(mask & (1u << bit_r))) return true;
  unsigned with_k = mask;
  if (bit_k < allowed.size() && !(excluded & (1u << bit_k))) with_k |= 1u << bit_k;
  const unsigned null = with_k & ~(1u << bit_r);
  if (null == 0 || !fitsPoints(with_k)) return true;
  return nestedDrop(null, with_k) > penalty;
}

unsigned ModelSearch::selectTested(unsigned excluded) {
  const unsigned b = select(excluded);
  if (rampSupported(b, excluded)) return b;
  return select(excluded | (1u << bit_r));
}

namespace {

/// A band's end at each point over the point's σ̂².
Eigen::VectorXd overEstimates(const std::vector<Point>& points, const std::vector<double>& band) {
  Eigen::VectorXd factor(static_cast<Eigen::Index>(points.size()));
  for (std::size_t i = 0; i < points.size(); ++i)
    factor(static_cast<Eigen::Index>(i)) = band[i] / (points[i].deviation * points[i].deviation);
  return factor;
}

}  // namespace

SelectionRule ModelSearch::selectionRule(unsigned left_out) {
  SelectionRule rule;
  rule.allowed = allowed;
  rule.chol_lower = &chol;
  const Eigen::VectorXd lo = overEstimates(range, band_lo), hi = overEstimates(range, allowed_avar);
  rule.band_lo_factor.assign(lo.data(), lo.data() + lo.size());
  rule.band_hi_factor.assign(hi.data(), hi.data() + hi.size());
  for (unsigned mask = 1; mask <= full; ++mask) {
    if ((mask & required) != required || (mask & left_out) != 0 || !fitsPoints(mask)) continue;
    rule.masks.push_back(mask);
    rule.price.push_back(costOf(mask));
    const double tau_m = fitAtChol(mask).markov_tau.value;
    rule.tau_m.push_back(tau_m > 0.0 ? tau_m : 1.0);
  }
  return rule;
}

std::optional<MovingComparison> ModelSearch::movingAlong(const Eigen::VectorXd& v, double h) const {
  struct At {
    Eigen::MatrixXd sigma;
    Eigen::VectorXd band_lo, band_hi;  // over each shifted σ̂²
  };
  auto at = [&](double u) -> std::optional<At> {
    std::vector<Point> shifted = range;
    for (std::size_t i = 0; i < shifted.size(); ++i) {
      const double avar = shifted[i].deviation * shifted[i].deviation + u * v(static_cast<Eigen::Index>(i));
      if (!(avar > 0.0)) return std::nullopt;
      shifted[i].deviation = std::sqrt(avar);
    }
    // As the constructor does on the shifted points (one pass from this Σ instead left Σ at the
    // longest τ 15 % from it at a shift of one σ, and the region's edges up to 0.4 σ from the
    // selection's own).
    Eigen::MatrixXd l;
    std::vector<double> ref_avar, lo, hi;
    referenceOf(shifted, l, ref_avar);
    bandOf(shifted, ref_avar, l, lo, hi);
    return At{l * l.transpose(), overEstimates(shifted, lo), overEstimates(shifted, hi)};
  };
  if (!(h > 0.0)) return std::nullopt;
  const std::optional<At> below = at(-h), above = at(h);
  if (!below || !above) return std::nullopt;
  // The constructor's, at u = 0.
  const At mid{sigma_base_, overEstimates(range, band_lo), overEstimates(range, allowed_avar)};
  auto slope = [&](const auto& b, const auto& a) { return (a - b) / (2.0 * h); };
  auto curvature = [&](const auto& b, const auto& m, const auto& a) { return (a + b - 2.0 * m) / (2.0 * h * h); };
  MovingComparison mc;
  mc.sigma = sigma_base_;
  mc.sigma_slope = slope(below->sigma, above->sigma);
  mc.sigma_curvature = curvature(below->sigma, mid.sigma, above->sigma);
  mc.band_lo_slope = slope(below->band_lo, above->band_lo);
  mc.band_lo_curvature = curvature(below->band_lo, mid.band_lo, above->band_lo);
  mc.band_hi_slope = slope(below->band_hi, above->band_hi);
  mc.band_hi_curvature = curvature(below->band_hi, mid.band_hi, above->band_hi);
  return mc;
}

// Under a misfit the model does not represent the curve, and the estimates' covariance alone
// understates what the points can tell: a model-error floor, an independent (f·σ²_i)² on each
// point's variance, is added with f such that χ²/dof = 1 (the excess-variance form of the Birge
// ratio). It keeps hyper-precise short-τ points from deciding a model that cannot follow them
// (a spectral line's tail), widens the intervals by about sqrt(χ²/dof), and is the covariance
// under which the doubtful terms are tested.
Eigen::MatrixXd ModelSearch::floored(double f) const {
  Eigen::MatrixXd sigma = sigma_base_;
  for (Eigen::Index i = 0; i < sigma.rows(); ++i)
    sigma(i, i) += f * f * reference_avar[static_cast<std::size_t>(i)] * reference_avar[static_cast<std::size_t>(i)];
  return Eigen::MatrixXd(Eigen::LLT<Eigen::MatrixXd>(sigma).matrixL());
}

double ModelSearch::modelErrorFor(unsigned mask) const {
  const double dof = np - paramsOf(mask);
  auto reduced = [&](double f) {
    const Eigen::MatrixXd l = floored(f);
    return fitUnder(mask, l).chi_square / dof;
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
}

}  // namespace nf::est::allan::detail
