#pragma once
// Internals shared by the Allan fit's files (allan_fit.cpp: the fixed-model least squares and its
// intervals; allan_model*.cpp: range, selection, misfit and the chosen model's intervals). Not
// installed; estimation/src only.
#include <Eigen/Core>

#include <array>
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "nf/core/units.h"
#include "nf/estimation/allan_covariance.h"
#include "nf/estimation/allan_fit.h"
#include "nf/estimation/statistics.h"

namespace nf::est::allan::detail {

constexpr double kLn2 = 0.693147180559945309417;
/// Allan variance of bias instability on its floor: σ² = (2 ln 2/π) B² (§2.3).
constexpr double kFloorVarianceFactor = 2.0 * kLn2 / units::kPi;
constexpr double kInfinity = std::numeric_limits<double>::infinity();

enum TermIndex { kQ = 0, kN, kB, kK, kR, kGM, kNumTerms };

/// The NoiseFit member of each TermIndex (kGM: σ_GM; its τ_m is NoiseFit::markov_tau).
inline constexpr Term NoiseFit::*kTermMember[kNumTerms] = {&NoiseFit::quantization,     &NoiseFit::white_rate,
                                                           &NoiseFit::bias_instability, &NoiseFit::rate_random_walk,
                                                           &NoiseFit::rate_ramp,        &NoiseFit::markov_sigma};

/// Each term of `f`, by TermIndex.
inline std::array<Term*, kNumTerms> termsOf(NoiseFit& f) {
  std::array<Term*, kNumTerms> out{};
  for (int t = 0; t < kNumTerms; ++t) out[static_cast<std::size_t>(t)] = &(f.*kTermMember[t]);
  return out;
}
inline std::array<const Term*, kNumTerms> termsOf(const NoiseFit& f) {
  std::array<const Term*, kNumTerms> out{};
  for (int t = 0; t < kNumTerms; ++t) out[static_cast<std::size_t>(t)] = &(f.*kTermMember[t]);
  return out;
}

double markovShape(double tau, double tau_m);
double markovShapeDLogTau(double tau, double tau_m);
double basis(int term, double tau, double tau_m);
/// Term value from its coefficient (§12.3 conversions) and back; all monotone in c.
double termFromCoefficient(int term, double c);
double coefficientFromTerm(int term, double value);

/// How residuals are weighted. Independent: weights sqrt(edf/2)/σ²_model, the EDF capped at
/// edf_cap, re-solved `iterations` times with the model. Correlated: a fixed covariance Σ = L Lᵀ of
/// the σ² estimates (generalized least squares, whitened by L⁻¹).
struct Weighting {
  const Eigen::MatrixXd* chol_lower = nullptr;  ///< L; null: independent points
  double edf_cap = kInfinity;
  int iterations = 4;
  /// A searched τ_m stays within [τ_first·span, τ_last/span] of the points.
  double markov_span = 1.0;
};

/// The (re)weighted NNLS at one τ_m (τ_m is ignored when there is no GM term).
struct LinearFit {
  std::array<double, kNumTerms> c{};   ///< coefficients (0 for terms not in the model)
  std::array<bool, kNumTerms> free{};  ///< coefficient > 0 and off the constraint
  Eigen::VectorXd weight;              ///< w_i of independent points (empty when correlated)
  double chi_square = 0.0;
};

LinearFit fitLinear(const std::vector<Point>& curve, const std::vector<int>& terms, double tau_m,
                    const Weighting& weighting);

/// The fixed-model fit of the enabled terms of `options` under `weighting`: coefficients, χ², dof
/// and the intervals from the weighted (whitened) normal matrix.
NoiseFit fitWith(const std::vector<Point>& curve, const FitOptions& options, const Weighting& weighting);

/// The stochastic model of a fit (its resolved terms), for the covariance of the estimates.
AvarModel avarModelOf(const NoiseFit& fit);

/// Σ of the points from `model` (diagonal EDF variances 2σ⁴/edf for a curve without cluster sizes
/// or record length), plus the independent floor (relative_sigma_floor · σ²_model)² on
/// the diagonal; returns its lower Cholesky factor (a tiny diagonal load if rounding makes Σ
/// indefinite).
Eigen::MatrixXd covarianceFactor(const std::vector<Point>& curve, std::int64_t num_samples, const AvarModel& model,
                                 const std::vector<double>& model_avar, double relative_sigma_floor);

void validateCurve(const std::vector<Point>& curve, const char* who, bool need_edf);

/// The comparison's Σ and the curve's band are computed from the points, and move with them: along
/// σ̂² + u·v, Σ(u) = sigma + u·sigma_slope + u²·sigma_curvature (sigma = LLᵀ of the rule's factor),
/// and each band factor (the band's end over the point's σ̂²) likewise (ModelSearch::movingAlong).
struct MovingComparison {
  Eigen::MatrixXd sigma, sigma_slope, sigma_curvature;
  Eigen::VectorXd band_lo_slope, band_lo_curvature, band_hi_slope, band_hi_curvature;
};

/// fitNoiseModel's choice of a term subset as a function of the points (allan_selective.cpp), for
/// intervals conditional on it: the candidates with their price and τ_m (a Markov term's, fixed
/// at its fit to the observed points), the comparison's Σ = L Lᵀ, and the curve's band at each
/// point as factors of its σ̂².
struct SelectionRule {
  std::vector<int> allowed;  ///< the term of each mask bit
  std::vector<unsigned> masks;
  std::vector<double> price;
  std::vector<double> tau_m;
  std::vector<double> band_lo_factor, band_hi_factor;
  const Eigen::MatrixXd* chol_lower = nullptr;
  /// Where set, the edges of the region that holds u = 0 are found again with Σ and the band
  /// moving along the line as they do when the selection is run on the shifted points.
  const MovingComparison* moving = nullptr;
};

/// The shifts u of the points σ̂² + u·v for which `rule` chooses `chosen`: ascending disjoint
/// intervals within [−span, span], an end at ±span read as ±∞. Empty when the rule does not choose
/// `chosen` at u = 0 (the choice was made by a step it does not model: a ramp test, a demotion).
std::vector<Interval> selectionRegion(const std::vector<Point>& range, const SelectionRule& rule,
                                      const Eigen::VectorXd& v, unsigned chosen, double span);

/// The GLS estimate of term t's coefficient in the model of `terms` under Σ = L Lᵀ, without the
/// constraint c ≥ 0, its σ, and the direction v (σ² at the points) that moves the estimate one for
/// one and leaves the part of the points independent of it: v = Ση/(ηᵀΣη) for the estimate ηᵀy.
/// sd = 0 when the model does not determine t.
struct Contrast {
  double estimate = 0.0;
  double sd = 0.0;
  Eigen::VectorXd direction;
};
Contrast glsContrast(const std::vector<Point>& range, const std::vector<int>& terms, double tau_m, int t,
                     const Eigen::MatrixXd& chol_lower);

/// The fixed point L = g(L) of a limit g(L) computed under Σ at the model with its term at L (the
/// score rule), from `start` (the limit under Σ at the fit): plain passes until a step is within
/// tolerance(L), and where two passes straddle the fixed point (they alternated between two
/// values) bisection between them. At most 8 calls of g; where g fails, the last limit it gave
/// (`start` if none).
double scoreRuleFixedPoint(double start, const std::function<std::optional<double>(double)>& g,
                           const std::function<double(double)>& tolerance);

/// z = ĉ_t/s_t of term t fitted without its constraint c_t ≥ 0, the other coefficients of `f`
/// that are free (> 0) kept with it: the statistic of the one-dimensional selection event (the
/// term is left out when z < a; NNLS clamps it at 0 for any z ≤ 0, which would hide how far below
/// 0 the data put it). Under Σ = L Lᵀ, τ_m at f's.
double unconstrainedZ(const std::vector<Point>& range, const NoiseFit& f, int t, const Eigen::MatrixXd& l);

/// `f` with term t held at `value` and its other free coefficients (> 0) re-solved by GLS under
/// Σ = L Lᵀ given it (a coefficient that comes out negative is set to 0), τ_m at f's: the model
/// that follows the curve with t there.
NoiseFit heldAt(const std::vector<Point>& range, NoiseFit f, int t, double value, const Eigen::MatrixXd& l);

/// The points of a curve the noise model is fitted to, [first, last] (allan_range.cpp): long τ
/// while at least min_clusters clusters (samples / m) remain (every point when samples is 0), short τ
/// from where the curve looks like quantization or ARW; short_tau_reason says why points were left
/// out there (empty when none were).
struct FittedRange {
  std::size_t first = 0, last = 0;
  std::string short_tau_reason;
};
FittedRange fittedRange(const std::vector<Point>& curve, std::int64_t samples, double min_clusters);

/// Samples of the record behind an OADEV curve: OADEV averages M + 1 − 2m squared differences.
std::int64_t samplesOf(const std::vector<Point>& curve);

}  // namespace nf::est::allan::detail
