#include "nf/estimation/allan_fit.h"

// Noise-term fit of an Allan-variance curve, docs/theory.md §12.3. About 760 lines, one fit: the
// model, its reweighted non-negative least squares, the τ_m search and the intervals below share
// the weighted normal matrix, and split apart each would need it passed around.
//
// Model (σ² in input units², τ in s):
//   σ²(τ) = c_Q τ⁻² + c_N τ⁻¹ + c_B + c_K τ + c_R τ² + c_GM g(τ; τ_m)
// with g the first-order Gauss–Markov AVAR shape of §2.3 per unit variance (c_GM = σ_GM²).
//
// Fit: weighted non-negative least squares on σ² itself. Var of an AVAR estimate is 2σ⁴/edf, so
// the residual of point i has weight w_i = sqrt(edf_i/2)/σ²_model(τ_i). The first solve uses the
// measured σ² as the model (the only thing available), then `iterations` re-solves use the
// current model: weighting by the data biases the fit low (low points get large weights).
// For a searched τ_m the whole reweighted fit is repeated on a log grid of τ_m, and the best grid
// cell is refined by golden-section search on ln τ_m (so an off-grid τ_m is recovered too).
//
// Intervals: linearised covariance of the coefficients = inverse of the weighted normal matrix
// JᵀJ over the coefficients that are free at the solution (> 0; a coefficient clamped at 0 sits
// on the constraint and has no symmetric error). When τ_m was searched, J also holds the column
// ∂σ²/∂ln τ_m, so the coefficient intervals include the τ_m uncertainty (RRW and Markov are
// confounded in short records, §12.3 caution). Per coefficient: c ± z s_c with z the two-sided
// normal quantile of `confidence`, the lower end clipped at 0, both ends mapped through the
// monotone conversion (N = sqrt(c_N), ...). τ_m: ln τ_m ± z s. A clamped coefficient reports
// value = lo = 0 and hi = conversion of z s_c, s_c from the normal matrix of the free set plus that
// coefficient (how large it could be). The intervals treat the τ points as independent; the
// overlapping estimates at neighbouring τ are correlated, so with dense τ sets they are optimistic.

#include <Eigen/Dense>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include <fmt/format.h>

#include "nf/estimation/statistics.h"
#include "nf/estimation/units.h"

namespace nf::est::allan {
namespace {

constexpr double kLn2 = 0.693147180559945309417;
/// Allan variance of bias instability on its floor: σ² = (2 ln 2/π) B² (§2.3).
constexpr double kFloorVarianceFactor = 2.0 * kLn2 / units::kPi;
/// IEEE Std 952 graphical rule B = σ_min/0.664 (the rounded sqrt(2 ln 2/π) = 0.66428).
constexpr double kIeeeFloorFactor = 0.664;
/// A segment belongs to a ±½-slope region if its log–log slope is within this of ±½.
constexpr double kSlopeWindow = 0.1;
/// τ_m search grid density [points per decade] before the golden-section refinement.
constexpr int kGridPerDecade = 10;
constexpr double kInfinity = std::numeric_limits<double>::infinity();

enum TermIndex { kQ = 0, kN, kB, kK, kR, kGM, kNumTerms };

/// h(x) = x − 3/2 + 2e^{−x} − e^{−2x}/2, so that g = 2 h(x)/x² with x = τ/τ_m. The closed form
/// cancels to O(x³) for small x; the Taylor series Σ_{n≥3} (−1)ⁿ (2 − 2ⁿ⁻¹) xⁿ/n! is used there.
double markovH(double x) {
  if (x < 0.5) {
    double power_over_factorial = x * x / 2.0;  // xⁿ/n! at n = 2
    double two_pow = 2.0;                       // 2ⁿ⁻¹ at n = 2
    double sum = 0.0;
    for (int n = 3; n < 60; ++n) {
      power_over_factorial *= x / n;
      two_pow *= 2.0;
      const double term = ((n % 2 == 0) ? 1.0 : -1.0) * (2.0 - two_pow) * power_over_factorial;
      sum += term;
      if (std::abs(term) <= 1e-17 * std::abs(sum)) break;
    }
    return sum;
  }
  return x - 1.5 + 2.0 * std::exp(-x) - 0.5 * std::exp(-2.0 * x);
}

/// Gauss–Markov AVAR per unit stationary variance (§2.3):
/// (2τ_m/τ)[1 − (τ_m/2τ)(3 − 4e^{−τ/τ_m} + e^{−2τ/τ_m})] = 2h(x)/x².
double markovShape(double tau, double tau_m) {
  const double x = tau / tau_m;
  return 2.0 * markovH(x) / (x * x);
}

/// ∂g/∂ln τ_m = −x g'(x) = 2g − 2(1 − e^{−x})²/x (for the τ_m column of the Jacobian).
double markovShapeDLogTau(double tau, double tau_m) {
  const double x = tau / tau_m;
  const double u = -std::expm1(-x);
  return 2.0 * markovShape(tau, tau_m) - 2.0 * u * u / x;
}

double basis(int term, double tau, double tau_m) {
  switch (term) {
    case kQ:
      return 1.0 / (tau * tau);
    case kN:
      return 1.0 / tau;
    case kB:
      return 1.0;
    case kK:
      return tau;
    case kR:
      return tau * tau;
    default:
      return markovShape(tau, tau_m);
  }
}

/// Term value from its coefficient (§12.3 conversions); all monotone in c.
double termFromCoefficient(int term, double c) {
  switch (term) {
    case kQ:
      return std::sqrt(c / 3.0);
    case kN:
      return std::sqrt(c);
    case kB:
      return std::sqrt(c / kFloorVarianceFactor);
    case kK:
      return std::sqrt(3.0 * c);
    case kR:
      return std::sqrt(2.0 * c);
    default:
      return std::sqrt(c);
  }
}

double coefficientFromTerm(int term, double value) {
  const double v2 = value * value;
  switch (term) {
    case kQ:
      return 3.0 * v2;
    case kN:
      return v2;
    case kB:
      return kFloorVarianceFactor * v2;
    case kK:
      return v2 / 3.0;
    case kR:
      return 0.5 * v2;
    default:
      return v2;
  }
}

struct NnlsResult {
  Eigen::VectorXd x;
  std::vector<bool> free;  ///< Lawson–Hanson passive set: coefficient not held at 0
};

/// min ‖A x − b‖ subject to x ≥ 0: Lawson & Hanson (1974), ch. 23, active-set algorithm. The
/// columns are expected to be scaled to comparable norms (the caller normalises them).
NnlsResult nnls(const Eigen::MatrixXd& a, const Eigen::VectorXd& b) {
  const Eigen::Index n = a.cols();
  NnlsResult out{Eigen::VectorXd::Zero(n), std::vector<bool>(static_cast<std::size_t>(n), false)};
  // A dual value below this is rounding noise, not a descent direction: a term whose true
  // coefficient is 0 in exact data stays exactly 0.
  const double tol = 10.0 * std::numeric_limits<double>::epsilon() * static_cast<double>(a.rows() + n) *
                     std::max(1.0, a.norm()) * b.norm();
  auto solve_free = [&](Eigen::VectorXd& z) {
    std::vector<Eigen::Index> idx;
    for (Eigen::Index j = 0; j < n; ++j)
      if (out.free[static_cast<std::size_t>(j)]) idx.push_back(j);
    Eigen::MatrixXd af(a.rows(), static_cast<Eigen::Index>(idx.size()));
    for (std::size_t k = 0; k < idx.size(); ++k) af.col(static_cast<Eigen::Index>(k)) = a.col(idx[k]);
    const Eigen::VectorXd zf = af.colPivHouseholderQr().solve(b);
    z.setZero(n);
    for (std::size_t k = 0; k < idx.size(); ++k) z(idx[k]) = zf(static_cast<Eigen::Index>(k));
  };
  // Each outer step frees one coefficient; the cap is far beyond the finite termination of the
  // algorithm (n ≤ 6) and only guards against rounding cycles.
  std::vector<bool> excluded(static_cast<std::size_t>(n), false);  // stalled at 0 since x last moved
  for (int outer = 0; outer < 10 * static_cast<int>(n) + 10; ++outer) {
    const Eigen::VectorXd w = a.transpose() * (b - a * out.x);
    Eigen::Index t = -1;
    for (Eigen::Index j = 0; j < n; ++j)
      if (!out.free[static_cast<std::size_t>(j)] && !excluded[static_cast<std::size_t>(j)] && w(j) > tol &&
          (t < 0 || w(j) > w(t)))
        t = j;
    if (t < 0) break;
    out.free[static_cast<std::size_t>(t)] = true;
    for (int inner = 0; inner <= static_cast<int>(n); ++inner) {
      Eigen::VectorXd z;
      solve_free(z);
      Eigen::Index blocking = -1;
      double alpha = 1.0;
      for (Eigen::Index j = 0; j < n; ++j) {
        if (!out.free[static_cast<std::size_t>(j)] || z(j) > 0.0) continue;
        const double step = out.x(j) / (out.x(j) - z(j));
        if (blocking < 0 || step < alpha) {
          alpha = step;
          blocking = j;
        }
      }
      if (blocking < 0) {  // z feasible: accept it
        out.x = z;
        std::fill(excluded.begin(), excluded.end(), false);
        break;
      }
      if (inner == 0 && blocking == t && alpha <= 0.0) {
        // The coefficient just freed cannot move off 0: its dual value was rounding noise.
        out.free[static_cast<std::size_t>(t)] = false;
        excluded[static_cast<std::size_t>(t)] = true;
        break;
      }
      // Step from x towards z as far as feasibility allows; the blocking coefficients leave.
      out.x += alpha * (z - out.x);
      out.free[static_cast<std::size_t>(blocking)] = false;
      for (Eigen::Index j = 0; j < n; ++j) {
        if (out.free[static_cast<std::size_t>(j)] && out.x(j) <= 0.0) out.free[static_cast<std::size_t>(j)] = false;
        if (!out.free[static_cast<std::size_t>(j)]) out.x(j) = 0.0;
      }
    }
  }
  return out;
}

/// The reweighted NNLS at one τ_m (τ_m is ignored when there is no GM term).
struct LinearFit {
  std::array<double, kNumTerms> c{};   ///< coefficients (0 for terms not in the model)
  std::array<bool, kNumTerms> free{};  ///< coefficient > 0 and off the constraint
  Eigen::VectorXd model;               ///< σ²_model(τ_i)
  Eigen::VectorXd weight;              ///< w_i from the final model
  double chi_square = 0.0;
};

LinearFit fitLinear(const std::vector<Point>& curve, const std::vector<int>& terms, double tau_m, int iterations,
                    double edf_cap) {
  const auto np = static_cast<Eigen::Index>(curve.size());
  const auto nt = static_cast<Eigen::Index>(terms.size());
  Eigen::MatrixXd design(np, nt);
  Eigen::VectorXd s2(np), half_edf(np);
  for (Eigen::Index i = 0; i < np; ++i) {
    const Point& p = curve[static_cast<std::size_t>(i)];
    for (Eigen::Index k = 0; k < nt; ++k) design(i, k) = basis(terms[static_cast<std::size_t>(k)], p.tau, tau_m);
    s2(i) = p.deviation * p.deviation;
    half_edf(i) = 0.5 * std::min(p.edf, edf_cap);
  }
  LinearFit fit;
  fit.model = s2;  // first pass: the data are the best model there is
  for (int pass = 0; pass <= iterations; ++pass) {
    const Eigen::VectorXd w = half_edf.array().sqrt() / fit.model.array();
    const Eigen::MatrixXd a = w.asDiagonal() * design;
    const Eigen::VectorXd b = w.cwiseProduct(s2);
    // Normalise columns: τ⁻² … τ² span ~16 decades over a curve, far beyond QR's comfort.
    Eigen::VectorXd scale = a.colwise().norm().transpose();
    for (Eigen::Index k = 0; k < nt; ++k)
      if (!(scale(k) > 0.0)) scale(k) = 1.0;
    const NnlsResult r = nnls(a * scale.cwiseInverse().asDiagonal(), b);
    const Eigen::VectorXd c = r.x.cwiseQuotient(scale);
    const Eigen::VectorXd model = design * c;
    for (Eigen::Index k = 0; k < nt; ++k) {
      fit.c[static_cast<std::size_t>(terms[static_cast<std::size_t>(k)])] = c(k);
      fit.free[static_cast<std::size_t>(terms[static_cast<std::size_t>(k)])] =
          r.free[static_cast<std::size_t>(k)] && c(k) > 0.0;
    }
    // A point the model cannot reach (all its terms 0) keeps its previous weight instead of an
    // infinite one.
    for (Eigen::Index i = 0; i < np; ++i)
      if (model(i) > 0.0) fit.model(i) = model(i);
  }
  fit.weight = half_edf.array().sqrt() / fit.model.array();
  // χ² against the final model with weights from that same model.
  const Eigen::VectorXd final_model = design * [&] {
    Eigen::VectorXd c(nt);
    for (Eigen::Index k = 0; k < nt; ++k) c(k) = fit.c[static_cast<std::size_t>(terms[static_cast<std::size_t>(k)])];
    return c;
  }();
  fit.chi_square = (fit.weight.cwiseProduct(s2 - final_model)).squaredNorm();
  return fit;
}

/// Covariance of the parameters whose Jacobian columns (already weighted) are given: inverse of
/// JᵀJ, by eigen-decomposition of the column-normalised matrix so that a (near-)degenerate
/// direction yields an infinite variance instead of garbage.
Eigen::VectorXd parameterVariances(const Eigen::MatrixXd& jac) {
  const Eigen::Index n = jac.cols();
  Eigen::VectorXd scale = jac.colwise().norm().transpose();
  Eigen::VectorXd var = Eigen::VectorXd::Constant(n, kInfinity);
  for (Eigen::Index k = 0; k < n; ++k)
    if (!(scale(k) > 0.0)) return var;
  const Eigen::MatrixXd js = jac * scale.cwiseInverse().asDiagonal();
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(js.transpose() * js);
  const Eigen::VectorXd& lambda = eig.eigenvalues();
  const double cutoff = 1e-13 * lambda.maxCoeff();
  var.setZero();
  for (Eigen::Index j = 0; j < n; ++j) {
    for (Eigen::Index k = 0; k < n; ++k) {
      const double v2 = eig.eigenvectors()(k, j) * eig.eigenvectors()(k, j);
      if (lambda(j) > cutoff) {
        var(k) += v2 / lambda(j);
      } else if (v2 > 1e-12) {
        var(k) = kInfinity;
      }
    }
  }
  return var.cwiseQuotient(scale.cwiseProduct(scale));
}

void validateCurve(const std::vector<Point>& curve, const char* who, bool need_edf) {
  if (curve.empty()) throw std::invalid_argument(std::string(who) + ": empty curve");
  for (std::size_t i = 0; i < curve.size(); ++i) {
    const Point& p = curve[i];
    const bool ok = std::isfinite(p.tau) && p.tau > 0.0 && std::isfinite(p.deviation) && p.deviation > 0.0 &&
                    (!need_edf || (std::isfinite(p.edf) && p.edf > 0.0));
    if (!ok)
      throw std::invalid_argument(std::string(who) + ": point " + std::to_string(i) +
                                  " needs finite τ > 0, deviation > 0" + (need_edf ? " and edf > 0" : ""));
  }
}

struct GmFit {
  LinearFit linear;
  double tau_m = 0.0;
};

GmFit searchMarkovTau(const std::vector<Point>& curve, const std::vector<int>& terms, int iterations, double edf_cap) {
  double tau_lo = kInfinity, tau_hi = 0.0;
  for (const Point& p : curve) {
    tau_lo = std::min(tau_lo, p.tau);
    tau_hi = std::max(tau_hi, p.tau);
  }
  // τ_m outside the observed τ span is indistinguishable from RRW (above) or ARW (below).
  const double decades = std::log10(tau_hi / tau_lo);
  const int cells = std::max(2, static_cast<int>(std::ceil(decades * kGridPerDecade)));
  std::vector<double> grid_log(static_cast<std::size_t>(cells) + 1);
  for (int j = 0; j <= cells; ++j)
    grid_log[static_cast<std::size_t>(j)] = std::log(tau_lo) + (std::log(tau_hi) - std::log(tau_lo)) * j / cells;
  auto chi2_at = [&](double log_tau) {
    return fitLinear(curve, terms, std::exp(log_tau), iterations, edf_cap).chi_square;
  };
  std::size_t best = 0;
  double best_chi2 = kInfinity;
  for (std::size_t j = 0; j < grid_log.size(); ++j) {
    const double c2 = chi2_at(grid_log[j]);
    if (c2 < best_chi2) {
      best_chi2 = c2;
      best = j;
    }
  }
  // Golden section on the two cells around the best node (χ² is smooth in ln τ_m).
  double lo = grid_log[best == 0 ? 0 : best - 1];
  double hi = grid_log[std::min(best + 1, grid_log.size() - 1)];
  const double inv_phi = 0.5 * (std::sqrt(5.0) - 1.0);
  double x1 = hi - inv_phi * (hi - lo), x2 = lo + inv_phi * (hi - lo);
  double f1 = chi2_at(x1), f2 = chi2_at(x2);
  for (int it = 0; it < 200 && hi - lo > 1e-12; ++it) {
    if (f1 <= f2) {
      hi = x2;
      x2 = x1;
      f2 = f1;
      x1 = hi - inv_phi * (hi - lo);
      f1 = chi2_at(x1);
    } else {
      lo = x1;
      x1 = x2;
      f1 = f2;
      x2 = lo + inv_phi * (hi - lo);
      f2 = chi2_at(x2);
    }
  }
  double log_tau = grid_log[best];
  const double refined = f1 <= f2 ? x1 : x2;
  if (std::min(f1, f2) <= best_chi2) log_tau = refined;
  GmFit out;
  out.tau_m = std::exp(log_tau);
  out.linear = fitLinear(curve, terms, out.tau_m, iterations, edf_cap);
  return out;
}

}  // namespace

NoiseFit fitNoiseTerms(const std::vector<Point>& curve, const FitOptions& options) {
  validateCurve(curve, "fitNoiseTerms", true);
  if (!(options.confidence > 0.0 && options.confidence < 1.0))
    throw std::invalid_argument("fitNoiseTerms: confidence must be in (0, 1)");
  if (options.iterations < 0) throw std::invalid_argument("fitNoiseTerms: iterations must be >= 0");
  if (options.gauss_markov && options.markov_tau_s &&
      !(std::isfinite(*options.markov_tau_s) && *options.markov_tau_s > 0.0))
    throw std::invalid_argument("fitNoiseTerms: markov_tau_s must be finite and > 0");

  std::vector<int> terms;
  if (options.quantization) terms.push_back(kQ);
  if (options.white_rate) terms.push_back(kN);
  if (options.bias_instability) terms.push_back(kB);
  if (options.rate_random_walk) terms.push_back(kK);
  if (options.rate_ramp) terms.push_back(kR);
  if (options.gauss_markov) terms.push_back(kGM);
  if (terms.empty()) throw std::invalid_argument("fitNoiseTerms: no term enabled");
  const bool search_tau = options.gauss_markov && !options.markov_tau_s;
  const int num_params = static_cast<int>(terms.size()) + (search_tau ? 1 : 0);
  if (static_cast<int>(curve.size()) < num_params)
    throw std::invalid_argument("fitNoiseTerms: " + std::to_string(curve.size()) + " points cannot determine " +
                                std::to_string(num_params) + " parameters");

  if (!(options.relative_sigma_floor >= 0.0 && options.relative_sigma_floor < 1.0))
    throw std::invalid_argument("fitNoiseTerms: relative_sigma_floor must be in [0, 1)");
  if (!(options.interval_scale >= 1.0 && std::isfinite(options.interval_scale)))
    throw std::invalid_argument("fitNoiseTerms: interval_scale must be finite and >= 1");
  const double edf_cap = options.relative_sigma_floor > 0.0
                             ? 2.0 / (options.relative_sigma_floor * options.relative_sigma_floor)
                             : kInfinity;
  GmFit gm;
  if (search_tau) {
    gm = searchMarkovTau(curve, terms, options.iterations, edf_cap);
  } else {
    gm.tau_m = options.gauss_markov ? *options.markov_tau_s : 1.0;  // 1.0: unused placeholder
    gm.linear = fitLinear(curve, terms, gm.tau_m, options.iterations, edf_cap);
  }
  const LinearFit& lf = gm.linear;

  NoiseFit fit;
  fit.chi_square = lf.chi_square;
  fit.dof = static_cast<int>(curve.size()) - num_params;
  const double z = std::sqrt(chiSquareQuantile(options.confidence, 1.0)) * options.interval_scale;
  const bool tau_column = search_tau && lf.free[kGM];

  // Weighted Jacobian of σ²_model over a parameter list (coefficients, then optionally ln τ_m).
  auto jacobian = [&](const std::vector<int>& params, bool with_tau) {
    Eigen::MatrixXd j(static_cast<Eigen::Index>(curve.size()),
                      static_cast<Eigen::Index>(params.size()) + (with_tau ? 1 : 0));
    for (std::size_t i = 0; i < curve.size(); ++i) {
      const auto ii = static_cast<Eigen::Index>(i);
      for (std::size_t k = 0; k < params.size(); ++k)
        j(ii, static_cast<Eigen::Index>(k)) = lf.weight(ii) * basis(params[k], curve[i].tau, gm.tau_m);
      if (with_tau)
        j(ii, static_cast<Eigen::Index>(params.size())) =
            lf.weight(ii) * lf.c[kGM] * markovShapeDLogTau(curve[i].tau, gm.tau_m);
    }
    return j;
  };
  std::vector<int> free_terms;
  for (int t : terms)
    if (lf.free[static_cast<std::size_t>(t)]) free_terms.push_back(t);
  const Eigen::VectorXd var = parameterVariances(jacobian(free_terms, tau_column));

  Term* slots[kNumTerms] = {&fit.quantization,     &fit.white_rate, &fit.bias_instability,
                            &fit.rate_random_walk, &fit.rate_ramp,  &fit.markov_sigma};
  for (int t : terms) {
    Term& out = *slots[t];
    out.fitted = true;
    const double c = lf.c[static_cast<std::size_t>(t)];
    double sd = 0.0;
    if (lf.free[static_cast<std::size_t>(t)]) {
      const auto pos = std::find(free_terms.begin(), free_terms.end(), t) - free_terms.begin();
      sd = std::sqrt(var(pos));
    } else {
      // Clamped at 0: how far the data would let it rise, with the free set plus this term.
      std::vector<int> with_t = free_terms;
      with_t.push_back(t);
      sd = std::sqrt(parameterVariances(jacobian(with_t, tau_column))(static_cast<Eigen::Index>(free_terms.size())));
    }
    out.value = termFromCoefficient(t, c);
    out.lo = termFromCoefficient(t, std::max(0.0, c - z * sd));
    out.hi = std::isfinite(sd) ? termFromCoefficient(t, c + z * sd) : kInfinity;
  }
  if (options.gauss_markov) {
    fit.markov_tau.fitted = true;
    fit.markov_tau.value = gm.tau_m;
    fit.markov_tau.lo = fit.markov_tau.hi = gm.tau_m;
    if (tau_column) {
      const double sd_log = std::sqrt(var(static_cast<Eigen::Index>(free_terms.size())));
      fit.markov_tau.lo = std::isfinite(sd_log) ? gm.tau_m * std::exp(-z * sd_log) : 0.0;
      fit.markov_tau.hi = std::isfinite(sd_log) ? gm.tau_m * std::exp(z * sd_log) : kInfinity;
    } else if (search_tau) {
      // σ_GM = 0: every τ_m fits equally well, nothing is known about it, so no τ_m is reported.
      fit.markov_tau = Term{};
    }
  }
  return fit;
}

Readings graphicalReadings(const std::vector<Point>& curve) {
  validateCurve(curve, "graphicalReadings", false);
  if (curve.size() < 2) throw std::invalid_argument("graphicalReadings: need at least 2 points");
  for (std::size_t i = 1; i < curve.size(); ++i)
    if (!(curve[i].tau > curve[i - 1].tau))
      throw std::invalid_argument("graphicalReadings: τ must be strictly ascending (point " + std::to_string(i) + ")");
  const std::size_t n = curve.size();
  std::vector<double> slope(n - 1);
  for (std::size_t i = 0; i + 1 < n; ++i)
    slope[i] = std::log(curve[i + 1].deviation / curve[i].deviation) / std::log(curve[i + 1].tau / curve[i].tau);

  // The line of slope `target` through the points of one contiguous run of segments whose slope
  // is within kSlopeWindow of it: ln A = mean(ln σ − target ln τ), read at τ_read. The −½ line is
  // read in the first (shortest-τ) run: a Gauss–Markov term also shows −½ beyond its peak, but
  // that is not the ARW. The +½ line in the last run: Markov shows +½ below τ_m, RRW at long τ.
  auto line_reading = [&](double target, bool first_run, double tau_read) -> std::optional<double> {
    std::optional<std::pair<std::size_t, std::size_t>> run;  // segments [begin, end)
    for (std::size_t i = 0; i < slope.size();) {
      if (std::abs(slope[i] - target) > kSlopeWindow) {
        ++i;
        continue;
      }
      std::size_t j = i;
      while (j < slope.size() && std::abs(slope[j] - target) <= kSlopeWindow) ++j;
      run = std::make_pair(i, j);
      if (first_run) break;
      i = j;
    }
    if (!run) return std::nullopt;
    double sum = 0.0;
    for (std::size_t k = run->first; k <= run->second; ++k)
      sum += std::log(curve[k].deviation) - target * std::log(curve[k].tau);
    const double log_a = sum / static_cast<double>(run->second - run->first + 1);
    return std::exp(log_a + target * std::log(tau_read));
  };

  Readings r;
  r.arw_at_1s = line_reading(-0.5, true, 1.0);
  r.rrw_at_3s = line_reading(0.5, false, 3.0);
  std::size_t k_min = 0;
  for (std::size_t i = 1; i < n; ++i)
    if (curve[i].deviation < curve[k_min].deviation) k_min = i;
  r.tau_min = curve[k_min].tau;
  // A minimum at an end of the curve is a floor only if the curve is (nearly) flat there;
  // otherwise the floor lies outside the τ range and σ_min would overstate it.
  const bool falling_at_end = k_min == n - 1 && slope.back() < -kSlopeWindow;
  const bool rising_at_start = k_min == 0 && slope.front() > kSlopeWindow;
  if (!falling_at_end && !rising_at_start) r.bias_instability = curve[k_min].deviation / kIeeeFloorFactor;
  return r;
}

double modelDeviation(const NoiseFit& fit, double tau) {
  if (!(std::isfinite(tau) && tau > 0.0)) throw std::invalid_argument("modelDeviation: τ must be finite and > 0");
  const Term* slots[kNumTerms] = {&fit.quantization,     &fit.white_rate, &fit.bias_instability,
                                  &fit.rate_random_walk, &fit.rate_ramp,  &fit.markov_sigma};
  double s2 = 0.0;
  for (int t = 0; t < kNumTerms; ++t) {
    if (!slots[t]->fitted) continue;
    if (t == kGM && !(fit.markov_tau.value > 0.0)) continue;
    s2 += coefficientFromTerm(t, slots[t]->value) * basis(t, tau, fit.markov_tau.value);
  }
  return std::sqrt(s2);
}

namespace {

/// A leading segment fits the short-τ end of the model when its slope is between quantization's
/// −1 and ARW's −½: band-limiting flattens the slope above −½, a spectral line makes it oscillate
/// outside [−1, −½]. Above −½ the allowance is 3 standard errors of the measured slope (from the
/// two points' EDF) plus kSlopeModelSlack; no term of the model flattens the curve at short τ, so
/// a significant excess is the filter. Below −1 the allowance is kSlopeBelowQuantization.
constexpr double kSlopeModelSlack = 0.02;
constexpr double kSlopeBelowQuantization = 0.15;

std::string formatNumber(double v) {
  return fmt::format("{:.3g}", v);
}

bool whiteLike(NoiseType n) {
  return n == NoiseType::kWhitePhase || n == NoiseType::kFlickerPhase || n == NoiseType::kWhiteRate;
}

}  // namespace

ModelFit fitNoiseModel(const std::vector<Point>& curve, const ModelFitOptions& options) {
  validateCurve(curve, "fitNoiseModel", true);
  for (std::size_t i = 1; i < curve.size(); ++i)
    if (!(curve[i].tau > curve[i - 1].tau))
      throw std::invalid_argument("fitNoiseModel: τ must be strictly ascending (point " + std::to_string(i) + ")");
  if (!(options.min_clusters >= 2.0)) throw std::invalid_argument("fitNoiseModel: min_clusters must be >= 2");
  if (!(options.misfit_p > 0.0 && options.misfit_p < 1.0))
    throw std::invalid_argument("fitNoiseModel: misfit_p must be in (0, 1)");
  const std::size_t n = curve.size();

  // Long τ: clusters = samples / m. OADEV averages N + 1 − 2m squared differences.
  std::int64_t samples = options.num_samples;
  if (samples <= 0)
    for (const Point& p : curve) samples = std::max(samples, p.terms + 2 * p.m - 1);
  std::size_t last = n - 1;
  while (last > 0 && static_cast<double>(samples) / static_cast<double>(std::max<std::int64_t>(curve[last].m, 1)) <
                         options.min_clusters)
    --last;

  // Short τ: start at the first point from which two segments in a row look like Q/ARW and the
  // noise identified there is white-like; search only well below the curve's minimum.
  std::vector<double> slope(n > 1 ? n - 1 : 0);
  for (std::size_t i = 0; i + 1 < n; ++i)
    slope[i] = std::log(curve[i + 1].deviation / curve[i].deviation) / std::log(curve[i + 1].tau / curve[i].tau);
  std::size_t k_min = 0;
  for (std::size_t i = 1; i <= last; ++i)
    if (curve[i].deviation < curve[k_min].deviation) k_min = i;
  auto good = [&](std::size_t i) {
    if (i + 2 > last) return false;
    for (std::size_t j = i; j < i + 2; ++j) {
      // σ of ln σ² is sqrt(2/edf), of ln σ half that.
      const double se =
          std::sqrt(0.5 / curve[j].edf + 0.5 / curve[j + 1].edf) / std::log(curve[j + 1].tau / curve[j].tau);
      if (!(slope[j] >= -1.0 - kSlopeBelowQuantization && slope[j] <= -0.5 + kSlopeModelSlack + 3.0 * se)) return false;
    }
    return whiteLike(curve[i].noise);
  };
  std::size_t first = 0;
  ModelFit out;
  if (!good(0)) {
    for (std::size_t i = 1; i <= last && i < n / 2 && curve[i].tau <= curve[k_min].tau / 8.0; ++i) {
      if (good(i)) {
        first = i;
        break;
      }
    }
    if (first > 0)
      out.short_tau_reason = std::to_string(first) + " short-tau point(s) left out: local slope " +
                             formatNumber(slope[0]) + " at " + formatNumber(curve[0].tau) +
                             " s is not the -1 .. -1/2 of quantization/ARW (band-limited output or a spectral line)";
  }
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
  if (base.gauss_markov) allowed.push_back(kGM);
  if (allowed.empty()) throw std::invalid_argument("fitNoiseModel: no term enabled");
  const bool search_tau = base.gauss_markov && !base.markov_tau_s;

  auto options_for = [&](unsigned mask, double scale) {
    FitOptions o = base;
    o.quantization = o.white_rate = o.bias_instability = o.rate_random_walk = o.rate_ramp = o.gauss_markov = false;
    bool* flags[kNumTerms] = {&o.quantization,     &o.white_rate, &o.bias_instability,
                              &o.rate_random_walk, &o.rate_ramp,  &o.gauss_markov};
    for (std::size_t j = 0; j < allowed.size(); ++j)
      if (mask & (1u << j)) *flags[allowed[j]] = true;
    o.relative_sigma_floor = options.relative_sigma_floor;
    o.interval_scale = scale;
    return o;
  };
  auto params_of = [&](unsigned mask) {
    int k = 0;
    for (std::size_t j = 0; j < allowed.size(); ++j)
      if (mask & (1u << j)) k += (allowed[j] == kGM && search_tau) ? 2 : 1;
    return k;
  };
  const Term NoiseFit::*members[kNumTerms] = {&NoiseFit::quantization,     &NoiseFit::white_rate,
                                              &NoiseFit::bias_instability, &NoiseFit::rate_random_walk,
                                              &NoiseFit::rate_ramp,        &NoiseFit::markov_sigma};
  const auto np = static_cast<int>(range.size());
  const unsigned full = (1u << allowed.size()) - 1u;

  // QAICc (Burnham & Anderson 2002): χ² divided by the overdispersion ĉ of the largest model that
  // the points can carry, so that a misfit does not make every extra term look significant.
  unsigned largest = full;
  while (params_of(largest) >= np && largest != 0) largest &= largest - 1u;  // drop the lowest terms first
  double c_hat = 1.0;
  if (largest != 0) {
    const NoiseFit f = fitNoiseTerms(range, options_for(largest, 1.0));
    if (f.dof > 0) c_hat = std::max(1.0, f.chi_square / f.dof);
  }
  unsigned best = 0;
  double best_score = kInfinity;
  for (unsigned mask = 1; mask <= full; ++mask) {
    const int k = params_of(mask);
    if (np - k - 1 <= 0) continue;
    const NoiseFit f = fitNoiseTerms(range, options_for(mask, 1.0));
    bool all_free = true;
    for (std::size_t j = 0; j < allowed.size(); ++j)
      if ((mask & (1u << j)) && !((f.*members[allowed[j]]).value > 0.0)) all_free = false;
    if (!all_free) continue;  // the same fit as a smaller subset
    const double score = f.chi_square / c_hat + 2.0 * k + 2.0 * k * (k + 1.0) / (np - k - 1.0);
    if (score < best_score) {
      best_score = score;
      best = mask;
    }
  }
  if (best == 0)
    throw std::invalid_argument("fitNoiseModel: " + std::to_string(np) +
                                " points in the fitted range cannot determine any term subset");

  const NoiseFit chosen = fitNoiseTerms(range, options_for(best, 1.0));
  out.reduced_chi_square = chosen.dof > 0 ? chosen.chi_square / chosen.dof : std::numeric_limits<double>::quiet_NaN();
  out.misfit_threshold =
      chosen.dof > 0 ? chiSquareQuantile(1.0 - options.misfit_p, chosen.dof) / chosen.dof : kInfinity;
  out.misfit = chosen.dof > 0 && out.reduced_chi_square > out.misfit_threshold;
  out.interval_scale = chosen.dof > 0 ? std::sqrt(std::max(1.0, out.reduced_chi_square)) : 1.0;
  out.fit = fitNoiseTerms(range, options_for(best, out.interval_scale));
  if (out.misfit)
    out.warnings.push_back("misfit: reduced chi-square " + formatNumber(out.reduced_chi_square) + " > " +
                           formatNumber(out.misfit_threshold) + " (p < " + formatNumber(options.misfit_p) + ", " +
                           std::to_string(chosen.dof) +
                           " dof): the noise model does not represent the curve; "
                           "intervals widened x" +
                           formatNumber(out.interval_scale));

  // Every allowed term left out: not resolved, with the bound of the chosen model plus that term.
  Term* slots[kNumTerms] = {&out.fit.quantization,     &out.fit.white_rate, &out.fit.bias_instability,
                            &out.fit.rate_random_walk, &out.fit.rate_ramp,  &out.fit.markov_sigma};
  for (std::size_t j = 0; j < allowed.size(); ++j) {
    if (best & (1u << j)) continue;
    Term bound{};
    bound.fitted = true;
    bound.resolved = false;
    if (params_of(best | (1u << j)) < np) {
      const NoiseFit with = fitNoiseTerms(range, options_for(best | (1u << j), out.interval_scale));
      bound.hi = (with.*members[allowed[j]]).hi;
    } else {
      bound.hi = kInfinity;
    }
    *slots[allowed[j]] = bound;
  }
  if (!out.fit.markov_sigma.resolved || !(out.fit.markov_sigma.value > 0.0)) out.fit.markov_tau = Term{};
  // A curve that never turns up has not shown the long-τ terms; say so rather than leave a bound
  // that reads like a measurement.
  out.record_too_short = no_minimum && !out.fit.rate_random_walk.resolved;
  if (out.record_too_short)
    out.warnings.push_back("record too short: the curve still falls at tau = " + formatNumber(out.tau_hi) +
                           " s, so rate random walk is not resolved (only an upper bound)");
  return out;
}

SpikeReport findSpikes(std::vector<double>& rate, double k_sigma, bool replace) {
  if (!(k_sigma > 0.0 && std::isfinite(k_sigma))) throw std::invalid_argument("findSpikes: k must be finite and > 0");
  constexpr std::size_t kBlock = 64;
  const std::size_t n = rate.size();
  std::vector<double> centre(n), residual(n), scratch;
  for (std::size_t b = 0; b < n; b += kBlock) {
    const std::size_t e = std::min(n, b + kBlock);
    scratch.assign(rate.begin() + static_cast<std::ptrdiff_t>(b), rate.begin() + static_cast<std::ptrdiff_t>(e));
    auto mid = scratch.begin() + static_cast<std::ptrdiff_t>(scratch.size() / 2);
    std::nth_element(scratch.begin(), mid, scratch.end());
    for (std::size_t i = b; i < e; ++i) {
      centre[i] = *mid;
      residual[i] = rate[i] - *mid;
    }
  }
  SpikeReport r;
  if (n == 0) return r;
  scratch = residual;
  auto mid = scratch.begin() + static_cast<std::ptrdiff_t>(n / 2);
  std::nth_element(scratch.begin(), mid, scratch.end());
  const double med = *mid;
  for (double& v : scratch) v = std::abs(v - med);
  std::nth_element(scratch.begin(), mid, scratch.end());
  r.robust_sigma = 1.4826 * *mid;
  if (!(r.robust_sigma > 0.0)) {
    // Coarse quantization can make most residuals equal: fall back to their RMS.
    double ss = 0.0;
    for (double v : residual) ss += (v - med) * (v - med);
    r.robust_sigma = std::sqrt(ss / static_cast<double>(n));
  }
  r.threshold = k_sigma * r.robust_sigma;
  if (!(r.threshold > 0.0)) return r;
  for (std::size_t i = 0; i < n; ++i) {
    if (std::abs(residual[i] - med) > r.threshold) {
      ++r.count;
      if (replace) rate[i] = centre[i];
    }
  }
  return r;
}

}  // namespace nf::est::allan
