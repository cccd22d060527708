#pragma once
// Internals shared by the Allan fit's files (allan_fit.cpp: the fixed-model least squares and its
// intervals; allan_model.cpp: range, selection and misfit). Not installed; estimation/src only.
#include <Eigen/Core>

#include <array>
#include <limits>
#include <vector>

#include "nf/core/units.h"
#include "nf/estimation/allan_covariance.h"
#include "nf/estimation/allan_fit.h"

namespace nf::est::allan::detail {

constexpr double kLn2 = 0.693147180559945309417;
/// Allan variance of bias instability on its floor: σ² = (2 ln 2/π) B² (§2.3).
constexpr double kFloorVarianceFactor = 2.0 * kLn2 / units::kPi;
constexpr double kInfinity = std::numeric_limits<double>::infinity();

enum TermIndex { kQ = 0, kN, kB, kK, kR, kGM, kNumTerms };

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

/// Samples of the record behind an OADEV curve: OADEV averages M + 1 − 2m squared differences.
std::int64_t samplesOf(const std::vector<Point>& curve);

}  // namespace nf::est::allan::detail
