#include "nf/estimation/allan_fit.h"

// Noise-term fit of an Allan-variance curve at a fixed term set, docs/theory.md §12.3: the model,
// its non-negative least squares (independent points, or generalized least squares with the
// covariance of the estimates), the τ_m search and the intervals, which share the weighted normal
// matrix. Range, selection and misfit are in allan_model*.cpp, the covariance in
// allan_covariance.cpp.
//
// Model (σ² in input units², τ in s):
//   σ²(τ) = c_Q τ⁻² + c_N τ⁻¹ + c_B + c_K τ + c_R τ² + c_GM g(τ; τ_m)
// with g the first-order Gauss–Markov AVAR shape of §2.3 per unit variance (c_GM = σ_GM²).
//
// Independent points: weighted NNLS on σ² itself. Var of an AVAR estimate is 2σ⁴/edf, so the
// residual of point i has weight w_i = sqrt(edf_i/2)/σ²_model(τ_i). The first solve uses the
// measured σ² as the model (the only thing available), then `iterations` re-solves use the current
// model: weighting by the data biases the fit low (low points get large weights).
// Correlated points (FitOptions::correlated, and always in fitNoiseModel): the covariance Σ of the
// σ² estimates of the current model (allan_covariance.h), NNLS of L⁻¹(Dc − s²) with Σ = LLᵀ; Σ is
// recomputed from the new model and the fit repeated. Overlapping estimates at neighbouring τ
// correlate at ~0.9: treated as independent, 45 points carry the information of a handful, the
// intervals came out 2–3× too narrow and χ²/dof 0.1–0.4.
// For a searched τ_m the whole fit is repeated on a log grid of τ_m, and the best grid cell is
// refined by golden-section search on ln τ_m (so an off-grid τ_m is recovered too).
//
// Intervals: linearised covariance of the coefficients = inverse of the (whitened) normal matrix
// JᵀJ over the coefficients that are free at the solution (> 0; a coefficient clamped at 0 sits
// on the constraint and has no symmetric error). When τ_m was searched, J also holds the column
// ∂σ²/∂ln τ_m, so the coefficient intervals include the τ_m uncertainty (RRW and Markov are
// confounded in short records, §12.3 caution). Per coefficient: c ± z s_c with z the two-sided
// normal quantile of `confidence`, the lower end clipped at 0, both ends mapped through the
// monotone conversion (N = sqrt(c_N), ...). τ_m: ln τ_m ± z s. A clamped coefficient reports
// value = lo = 0 and hi = conversion of z s_c, s_c from the normal matrix of the free set plus that
// coefficient (how large it could be).

#include <Eigen/Dense>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "allan_fit_detail.h"
#include "nf/estimation/statistics.h"

namespace nf::est::allan {
namespace detail {
namespace {

/// τ_m search grid density [points per decade] before the golden-section refinement.
constexpr int kGridPerDecade = 10;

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

/// Covariance of the parameters whose Jacobian columns (already weighted) are given: inverse of
/// JᵀJ, by eigen-decomposition of the column-normalised matrix so that a (near-)degenerate
/// direction yields an infinite variance instead of garbage.
Eigen::VectorXd parameterVariances(const Eigen::MatrixXd& jac) {
  const Eigen::Index n = jac.cols();
  if (n == 0) return Eigen::VectorXd();  // every coefficient clamped at 0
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

}  // namespace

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

LinearFit fitLinear(const std::vector<Point>& curve, const std::vector<int>& terms, double tau_m,
                    const Weighting& weighting) {
  const auto np = static_cast<Eigen::Index>(curve.size());
  const auto nt = static_cast<Eigen::Index>(terms.size());
  Eigen::MatrixXd design(np, nt);
  Eigen::VectorXd s2(np), half_edf(np);
  for (Eigen::Index i = 0; i < np; ++i) {
    const Point& p = curve[static_cast<std::size_t>(i)];
    for (Eigen::Index k = 0; k < nt; ++k) design(i, k) = basis(terms[static_cast<std::size_t>(k)], p.tau, tau_m);
    s2(i) = p.deviation * p.deviation;
    half_edf(i) = 0.5 * std::min(p.edf, weighting.edf_cap);
  }
  LinearFit fit;
  auto solve = [&](const Eigen::MatrixXd& a, const Eigen::VectorXd& b) {
    // Normalise columns: τ⁻² … τ² span ~16 decades over a curve, far beyond QR's comfort.
    Eigen::VectorXd scale = a.colwise().norm().transpose();
    for (Eigen::Index k = 0; k < nt; ++k)
      if (!(scale(k) > 0.0)) scale(k) = 1.0;
    const NnlsResult r = nnls(a * scale.cwiseInverse().asDiagonal(), b);
    const Eigen::VectorXd c = r.x.cwiseQuotient(scale);
    for (Eigen::Index k = 0; k < nt; ++k) {
      fit.c[static_cast<std::size_t>(terms[static_cast<std::size_t>(k)])] = c(k);
      fit.free[static_cast<std::size_t>(terms[static_cast<std::size_t>(k)])] =
          r.free[static_cast<std::size_t>(k)] && c(k) > 0.0;
    }
    return c;
  };
  if (weighting.chol_lower != nullptr) {
    const auto l = weighting.chol_lower->triangularView<Eigen::Lower>();
    const Eigen::MatrixXd a = l.solve(design);
    const Eigen::VectorXd b = l.solve(s2);
    const Eigen::VectorXd c = solve(a, b);
    fit.chi_square = (b - a * c).squaredNorm();
    return fit;
  }
  Eigen::VectorXd model = s2;  // first pass: the data are the best model there is
  Eigen::VectorXd c;
  for (int pass = 0; pass <= weighting.iterations; ++pass) {
    const Eigen::VectorXd w = half_edf.array().sqrt() / model.array();
    c = solve(w.asDiagonal() * design, w.cwiseProduct(s2));
    const Eigen::VectorXd next = design * c;
    // A point the model cannot reach (all its terms 0) keeps its previous weight instead of an
    // infinite one.
    for (Eigen::Index i = 0; i < np; ++i)
      if (next(i) > 0.0) model(i) = next(i);
  }
  fit.weight = half_edf.array().sqrt() / model.array();
  // χ² against the final model with weights from that same model.
  fit.chi_square = (fit.weight.cwiseProduct(s2 - design * c)).squaredNorm();
  return fit;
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

namespace {

struct GmFit {
  LinearFit linear;
  double tau_m = 0.0;
};

GmFit searchMarkovTau(const std::vector<Point>& curve, const std::vector<int>& terms, const Weighting& weighting) {
  double tau_lo = kInfinity, tau_hi = 0.0;
  for (const Point& p : curve) {
    tau_lo = std::min(tau_lo, p.tau);
    tau_hi = std::max(tau_hi, p.tau);
  }
  // τ_m outside the observed τ span is indistinguishable from RRW (above) or ARW (below).
  tau_lo *= weighting.markov_span;
  tau_hi /= weighting.markov_span;
  if (!(tau_hi > tau_lo)) tau_lo = tau_hi = std::sqrt(tau_lo * tau_hi);
  const double decades = std::log10(tau_hi / tau_lo);
  const int cells = tau_hi > tau_lo ? std::max(2, static_cast<int>(std::ceil(decades * kGridPerDecade))) : 1;
  std::vector<double> grid_log(static_cast<std::size_t>(cells) + 1);
  for (int j = 0; j <= cells; ++j)
    grid_log[static_cast<std::size_t>(j)] = std::log(tau_lo) + (std::log(tau_hi) - std::log(tau_lo)) * j / cells;
  auto chi2_at = [&](double log_tau) { return fitLinear(curve, terms, std::exp(log_tau), weighting).chi_square; };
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
  out.linear = fitLinear(curve, terms, out.tau_m, weighting);
  return out;
}

}  // namespace

NoiseFit fitWith(const std::vector<Point>& curve, const FitOptions& options, const Weighting& weighting) {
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
  if (!(options.interval_scale >= 1.0 && std::isfinite(options.interval_scale)))
    throw std::invalid_argument("fitNoiseTerms: interval_scale must be finite and >= 1");

  GmFit gm;
  if (search_tau) {
    gm = searchMarkovTau(curve, terms, weighting);
  } else {
    gm.tau_m = options.gauss_markov ? *options.markov_tau_s : 1.0;  // 1.0: unused placeholder
    gm.linear = fitLinear(curve, terms, gm.tau_m, weighting);
  }
  const LinearFit& lf = gm.linear;

  NoiseFit fit;
  fit.chi_square = lf.chi_square;
  fit.dof = static_cast<int>(curve.size()) - num_params;
  const double z = std::sqrt(chiSquareQuantile(options.confidence, 1.0)) * options.interval_scale;
  const bool tau_column = search_tau && lf.free[kGM];

  // Weighted (or whitened) Jacobian of σ²_model over a parameter list (coefficients, then
  // optionally ln τ_m).
  auto jacobian = [&](const std::vector<int>& params, bool with_tau) {
    Eigen::MatrixXd j(static_cast<Eigen::Index>(curve.size()),
                      static_cast<Eigen::Index>(params.size()) + (with_tau ? 1 : 0));
    for (std::size_t i = 0; i < curve.size(); ++i) {
      const auto ii = static_cast<Eigen::Index>(i);
      const double w = weighting.chol_lower != nullptr ? 1.0 : lf.weight(ii);
      for (std::size_t k = 0; k < params.size(); ++k)
        j(ii, static_cast<Eigen::Index>(k)) = w * basis(params[k], curve[i].tau, gm.tau_m);
      if (with_tau)
        j(ii, static_cast<Eigen::Index>(params.size())) = w * lf.c[kGM] * markovShapeDLogTau(curve[i].tau, gm.tau_m);
    }
    if (weighting.chol_lower != nullptr)
      return Eigen::MatrixXd(weighting.chol_lower->triangularView<Eigen::Lower>().solve(j));
    return j;
  };
  std::vector<int> free_terms;
  for (int t : terms)
    if (lf.free[static_cast<std::size_t>(t)]) free_terms.push_back(t);
  const Eigen::VectorXd var = parameterVariances(jacobian(free_terms, tau_column));

  const auto slots = termsOf(fit);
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

AvarModel avarModelOf(const NoiseFit& fit) {
  auto c = [](int t, const Term& term) { return term.fitted ? coefficientFromTerm(t, term.value) : 0.0; };
  AvarModel m;
  m.c_q = c(kQ, fit.quantization);
  m.c_n = c(kN, fit.white_rate);
  m.c_b = c(kB, fit.bias_instability);
  m.c_k = c(kK, fit.rate_random_walk);
  m.c_r = c(kR, fit.rate_ramp);
  m.c_gm = fit.markov_tau.value > 0.0 ? c(kGM, fit.markov_sigma) : 0.0;
  m.tau_m = fit.markov_tau.value > 0.0 ? fit.markov_tau.value : 1.0;
  return m;
}

Eigen::MatrixXd covarianceFactor(const std::vector<Point>& curve, std::int64_t num_samples, const AvarModel& model,
                                 const std::vector<double>& model_avar, double relative_sigma_floor) {
  bool known = num_samples > 0;
  for (const Point& p : curve) known = known && p.m >= 1 && num_samples >= 2 * p.m;
  // A curve read back without its cluster sizes (a stored report's τ, σ, lo, hi) has no record
  // behind it to correlate: its points stay independent, with their EDF variance.
  const auto n = static_cast<Eigen::Index>(curve.size());
  Eigen::MatrixXd cov = known ? avarCovariance(curve, num_samples, model) : Eigen::MatrixXd::Zero(n, n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const double a = model_avar[static_cast<std::size_t>(i)];
    // A point the stochastic model does not reach (a ramp alone) keeps its EDF variance.
    const double edf_var = 2.0 * a * a / std::max(curve[static_cast<std::size_t>(i)].edf, 1.0);
    if (!(cov(i, i) > 1e-6 * edf_var)) {
      cov.row(i).setZero();
      cov.col(i).setZero();
      cov(i, i) = edf_var;
    }
    cov(i, i) += relative_sigma_floor * relative_sigma_floor * a * a;
  }
  // Points a few samples apart correlate above 0.999; rounding can leave Σ a hair indefinite.
  for (double load = 0.0;; load = load == 0.0 ? 1e-12 : load * 10.0) {
    Eigen::MatrixXd c = cov;
    c.diagonal() *= 1.0 + load;
    Eigen::LLT<Eigen::MatrixXd> llt(c);
    if (llt.info() == Eigen::Success) return llt.matrixL();
    if (load > 1e-3) throw std::runtime_error("allan fit: the covariance of the estimates is not positive definite");
  }
}

std::int64_t samplesOf(const std::vector<Point>& curve) {
  std::int64_t samples = 0;
  for (const Point& p : curve) samples = std::max(samples, p.terms + 2 * p.m - 1);
  return samples;
}

}  // namespace detail

using namespace detail;

NoiseFit fitNoiseTerms(const std::vector<Point>& curve, const FitOptions& options) {
  validateCurve(curve, "fitNoiseTerms", true);
  if (!(options.relative_sigma_floor >= 0.0 && options.relative_sigma_floor < 1.0))
    throw std::invalid_argument("fitNoiseTerms: relative_sigma_floor must be in [0, 1)");
  Weighting independent;
  independent.iterations = options.iterations;
  if (options.relative_sigma_floor > 0.0 && !options.correlated)
    independent.edf_cap = 2.0 / (options.relative_sigma_floor * options.relative_sigma_floor);
  NoiseFit fit = fitWith(curve, options, independent);
  if (!options.correlated) return fit;
  const std::int64_t samples = options.num_samples > 0 ? options.num_samples : samplesOf(curve);
  // Σ depends on the model: from the independent fit, then once more from the first GLS fit (a
  // third pass moved no interval by more than 1 % on the coverage benchmark's records).
  for (int pass = 0; pass < 2; ++pass) {
    std::vector<double> avar(curve.size());
    for (std::size_t i = 0; i < curve.size(); ++i) {
      const double s = modelDeviation(fit, curve[i].tau);
      avar[i] = s > 0.0 ? s * s : curve[i].deviation * curve[i].deviation;
    }
    const Eigen::MatrixXd l = covarianceFactor(curve, samples, avarModelOf(fit), avar, options.relative_sigma_floor);
    Weighting correlated;
    correlated.chol_lower = &l;
    fit = fitWith(curve, options, correlated);
  }
  return fit;
}

double modelDeviation(const NoiseFit& fit, double tau) {
  if (!(std::isfinite(tau) && tau > 0.0)) throw std::invalid_argument("modelDeviation: τ must be finite and > 0");
  const auto slots = termsOf(fit);
  double s2 = 0.0;
  for (int t = 0; t < kNumTerms; ++t) {
    if (!slots[t]->fitted) continue;
    if (t == kGM && !(fit.markov_tau.value > 0.0)) continue;
    s2 += coefficientFromTerm(t, slots[t]->value) * basis(t, tau, fit.markov_tau.value);
  }
  return std::sqrt(s2);
}

}  // namespace nf::est::allan
