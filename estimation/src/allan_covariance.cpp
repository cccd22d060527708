#include "nf/estimation/allan_covariance.h"

// Covariance of overlapping AVAR estimates, docs/allan.md "How intervals and χ² are computed".
//
// σ̂²(m) = Σ_j d_j² / (2 m² τ0² K) with d_j = θ_{j+2m} − 2θ_{j+m} + θ_j, K = M + 1 − 2m. For a
// Gaussian phase, Cov(d_j², e_k²) = 2 Cov(d_j, e_k)², so
//   Cov(σ̂²(m1), σ̂²(m2)) = Σ_l n(l) C(l)² / (2 m1² m2² τ0⁴ K1 K2),
// with n(l) the number of index pairs k − j = l and C(l) = Cov(d_j, e_{j+l}) = Σ_pq a_p b_q G((l + q − p)τ0),
// a, b = (1, −2, 1) at offsets p ∈ {0, m1, 2m1}, q ∈ {0, m2, 2m2}. G is the generalized covariance of
// the phase (second differences annihilate polynomials of degree ≤ 1, and every product a_p b_q of
// the double sum annihilates degree ≤ 3 in the offset): any part of G that is such a polynomial is
// dropped, which is what keeps the sums from cancelling.
//
// White rate and RRW give C = 0 once |l| leaves the core (−2m2, 2m1), flicker and Gauss–Markov have
// tails: flicker's C falls as l⁻², Markov's as e^{−|l|τ0/τ_m}. In the tails all arguments have one
// sign, and both have forms without cancellation (a series in the offsets over l for flicker, a
// product of expm1 for Markov).
//
// A rate ramp R is deterministic: d_j = R τ² + e_j, and σ̂² = R²τ²/2 + (R/K) Σ_j e_j + Σ_j e_j²/(2τ²K).
// The cross term has mean 0 and, for Gaussian e, no correlation with the quadratic part; it adds
// R² Σ_l n(l) C(l) / (K1 K2), the same lag sum with C instead of C².

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

namespace nf::est::allan {
namespace {

constexpr double kLn2 = 0.693147180559945309417;
/// Up to this cluster size the sum over l is done term by term; above, by quadrature (the
/// midpoint-rule error of replacing the sum by an integral is O(1/m²) of a piece).
constexpr std::int64_t kDirectMax = 48;
/// In direct mode the tails are summed term by term this far beyond the core, then integrated (the
/// midpoint rule's relative error on a tail falling as l⁻⁴ is ~1/d² at distance d).
constexpr std::int64_t kDirectTail = 32;
/// A tail's panels stop once one adds less than this fraction of the sum so far (flicker's tail
/// falls as l⁻⁴ n(l), Markov's exponentially).
constexpr double kTailTolerance = 1e-10;
/// Flicker tails use the series once every offset is below this fraction of the lag.
constexpr double kSeriesRatio = 0.25;
constexpr int kSeriesTerms = 28;

// 8-point Gauss–Legendre on [−1, 1] (Abramowitz & Stegun Table 25.4).
constexpr std::array<double, 8> kGlX = {-0.9602898564975363, -0.7966664774136267, -0.5255324099163290,
                                        -0.1834346424956498, 0.1834346424956498,  0.5255324099163290,
                                        0.7966664774136267,  0.9602898564975363};
constexpr std::array<double, 8> kGlW = {0.1012285362903763, 0.2223810344533745, 0.3137066458778873, 0.3626837833783620,
                                        0.3626837833783620, 0.3137066458778873, 0.2223810344533745, 0.1012285362903763};

/// e^{−s} − 1 + s − s²/2 without cancellation (the part of the Markov phase covariance that is not
/// annihilated): the series below s = 0.02, where the closed form has lost 6 of its digits.
double markovTail(double s) {
  if (s < 0.02) {
    double term = -s * s * s / 6.0, sum = 0.0;
    for (int k = 3; k < 40; ++k) {
      sum += term;
      term *= -s / (k + 1);
      if (std::abs(term) < 1e-18 * std::abs(sum)) break;
    }
    return sum;
  }
  return std::expm1(-s) + s - 0.5 * s * s;
}

class PairSum {
 public:
  /// linear: Σ_l n(l) C(l) (the ramp's cross term) instead of Σ_l n(l) C(l)².
  PairSum(const AvarModel& model, double tau0, std::int64_t m1, std::int64_t m2, std::int64_t k1, std::int64_t k2,
          bool linear = false)
      : model_(model), tau0_(tau0), m1_(m1), m2_(m2), k1_(k1), k2_(k2), linear_(linear) {
    const std::array<double, 3> w = {1.0, -2.0, 1.0};
    int idx = 0;
    for (int p = 0; p < 3; ++p)
      for (int q = 0; q < 3; ++q) {
        u_[idx] = static_cast<double>(q * m2 - p * m1);  // argument (l + u) τ0
        ab_[idx] = w[p] * w[q];
        ++idx;
      }
    scale_t_ = static_cast<double>(std::max(m1, m2)) * tau0;
    flicker_c_ = model.c_b / (4.0 * kLn2);
    tails_ = model.c_b > 0.0 || model.c_gm > 0.0;
    // Series coefficients of (1 + v)² ln(1 + v): e_k + 2 e_{k−1} + e_{k−2}, e_j = (−1)^{j+1}/j.
    auto e = [](int j) { return j <= 0 ? 0.0 : ((j % 2 == 1) ? 1.0 : -1.0) / j; };
    umax_ = 0.0;
    for (double u : u_) umax_ = std::max(umax_, std::abs(u));
    // Σ_pq ab u^k times the series coefficient: the flicker tail is then a power series in 1/l.
    std::array<double, 9> pw{};
    for (std::size_t i = 0; i < 9; ++i) pw[i] = u_[i] * u_[i] * u_[i];
    for (int k = 4; k < kSeriesTerms; ++k) {
      double mk = 0.0;
      for (std::size_t i = 0; i < 9; ++i) {
        pw[i] *= u_[i];
        mk += ab_[i] * pw[i];
      }
      moments_[k] = (e(k) + 2.0 * e(k - 1) + e(k - 2)) * mk;
    }
    if (model.c_gm > 0.0) {
      const double beta = tau0 / model.tau_m;
      const double f1 = std::expm1(-static_cast<double>(m1) * beta);
      const double f2 = std::expm1(-static_cast<double>(m2) * beta);
      gm_factor_ = model.c_gm * model.tau_m * model.tau_m * f1 * f1 * f2 * f2;
      gm_beta_ = beta;
    }
  }

  double total() const {
    const double lmin = static_cast<double>(-(k1_ - 1));
    const double lmax = static_cast<double>(k2_ - 1);
    const double core_lo = static_cast<double>(-2 * m2_), core_hi = static_cast<double>(2 * m1_);
    double s = 0.0;
    if (std::max(m1_, m2_) <= kDirectMax) {
      const std::int64_t reach = tails_ ? kDirectTail : 0;
      const auto a = static_cast<std::int64_t>(std::max(lmin, core_lo - static_cast<double>(reach)));
      const auto b = static_cast<std::int64_t>(std::min(lmax, core_hi + static_cast<double>(reach)));
      // Inside the core every argument is an integer lag |l + u| ≤ 2(m1 + m2): each G once.
      std::vector<double> g_at(static_cast<std::size_t>(2 * (m1_ + m2_)) + 1);
      for (std::size_t k = 0; k < g_at.size(); ++k) g_at[k] = phaseCovariance(static_cast<double>(k) * tau0_);
      for (std::int64_t l = a; l <= b; ++l) {
        const double c = coreOrTailCovariance(l, g_at) + quantization(l);
        s += count(static_cast<double>(l)) * kernel(c);
      }
      if (tails_) {
        s += tail(static_cast<double>(b) + 0.5, lmax + 0.5, core_hi, s);
        s += tail(lmin - 0.5, static_cast<double>(a) - 0.5, core_lo, s);
      }
      return s;
    }
    // Core: pieces between the kinks of G (argument 0) and of n(l), integrated.
    std::vector<double> cuts = {core_lo, core_hi, 0.0, static_cast<double>(k2_ - k1_)};
    for (double u : u_) cuts.push_back(-u);
    std::vector<double> inside;
    for (double c : cuts)
      if (c >= core_lo && c <= core_hi && c >= lmin && c <= lmax) inside.push_back(c);
    std::sort(inside.begin(), inside.end());
    inside.erase(std::unique(inside.begin(), inside.end()), inside.end());
    for (std::size_t i = 0; i + 1 < inside.size(); ++i) s += integrate(inside[i], inside[i + 1]);
    // Quantization lives on the lattice points where an argument is 0: add its exact terms.
    if (model_.c_q > 0.0) {
      for (std::size_t i = 0; i < 9; ++i) {
        const auto l = static_cast<std::int64_t>(-u_[i]);
        bool seen = false;
        for (std::size_t j = 0; j < i; ++j) seen = seen || static_cast<std::int64_t>(-u_[j]) == l;
        if (seen || static_cast<double>(l) < lmin || static_cast<double>(l) > lmax) continue;
        const double c = covariance(static_cast<double>(l));
        const double cq = quantization(l);
        s += count(static_cast<double>(l)) * (kernel(c + cq) - kernel(c));
      }
    }
    if (tails_) {
      s += tail(core_hi, lmax + 0.5, core_hi, s);
      s += tail(lmin - 0.5, core_lo, core_lo, s);
    }
    return s;
  }

 private:
  double kernel(double c) const { return linear_ ? c : c * c; }

  /// n(l): index pairs j ∈ [0, K1), j + l ∈ [0, K2), continued linearly between integers.
  double count(double l) const {
    const double n = std::min(static_cast<double>(k1_), static_cast<double>(k2_) - l) - std::max(0.0, -l);
    return std::max(0.0, n);
  }

  double quantization(std::int64_t l) const {
    if (!(model_.c_q > 0.0)) return 0.0;
    double s = 0.0;
    for (std::size_t i = 0; i < 9; ++i)
      if (static_cast<std::int64_t>(u_[i]) == -l) s += ab_[i];
    return s * model_.c_q / 3.0;
  }

  /// The generalized covariance of the phase at lag t ≥ 0, less what the second differences annihilate.
  double phaseCovariance(double t) const {
    double g = -0.5 * model_.c_n * t + 0.25 * model_.c_k * t * t * t;
    if (model_.c_b > 0.0 && t > 0.0) g += flicker_c_ * t * t * std::log(t / scale_t_);
    if (model_.c_gm > 0.0) g -= model_.c_gm * model_.tau_m * model_.tau_m * markovTail(t / model_.tau_m);
    return g;
  }

  /// C(l) of the continuous-lag noises (all but quantization), any l.
  double covariance(double l) const {
    const double core_lo = static_cast<double>(-2 * m2_), core_hi = static_cast<double>(2 * m1_);
    if (l >= core_hi || l <= core_lo) return tailCovariance(l);
    double s = 0.0;
    for (std::size_t i = 0; i < 9; ++i) s += ab_[i] * phaseCovariance(std::abs((l + u_[i]) * tau0_));
    return s;
  }

  /// covariance(l) at an integer lag, the core's G taken from `g_at` (G at |k| τ0).
  double coreOrTailCovariance(std::int64_t l, const std::vector<double>& g_at) const {
    if (l >= 2 * m1_ || l <= -2 * m2_) return tailCovariance(static_cast<double>(l));
    double s = 0.0;
    for (std::size_t i = 0; i < 9; ++i) {
      const auto k = static_cast<std::int64_t>(static_cast<double>(l) + u_[i]);
      s += ab_[i] * g_at[static_cast<std::size_t>(k < 0 ? -k : k)];
    }
    return s;
  }

  /// C(l) outside the core: every argument has the sign of l; white rate and RRW give 0.
  double tailCovariance(double l) const {
    double s = 0.0;
    if (model_.c_b > 0.0) {
      const double x = l * tau0_;
      if (umax_ <= kSeriesRatio * std::abs(l)) {
        // c x² Σ_{k≥4} coef_k Σ_pq ab (u/l)^k: the terms of degree < 4 are annihilated.
        const double inv = 1.0 / l;
        double pw = inv * inv * inv * inv, sum = 0.0;
        for (int k = 4; k < kSeriesTerms; ++k) {
          const double term = moments_[k] * pw;
          sum += term;
          if (std::abs(term) <= 1e-17 * std::abs(sum)) break;
          pw *= inv;
        }
        s += flicker_c_ * x * x * sum;
      } else {
        // (x + u)² ln|x + u| = (x + u)² (ln|x| + log1p(u/x)); the ln|x| part is annihilated.
        for (std::size_t i = 0; i < 9; ++i) {
          const double t = x + u_[i] * tau0_;
          if (t == 0.0) continue;
          s += ab_[i] * flicker_c_ * t * t * std::log1p(u_[i] / l);
        }
      }
    }
    if (model_.c_gm > 0.0) {
      // −c τ_m² Σ ab e^{−|l+u|β}: a product of (1 − e^{−mβ})² factors times the decay beyond the core.
      const double beyond = l > 0 ? l - static_cast<double>(2 * m1_) : -l - static_cast<double>(2 * m2_);
      s -= gm_factor_ * std::exp(-beyond * gm_beta_);
    }
    return s;
  }

  double integrate(double a, double b) const {
    if (!(b > a)) return 0.0;
    const double mid = 0.5 * (a + b), half = 0.5 * (b - a);
    double s = 0.0;
    for (std::size_t k = 0; k < kGlX.size(); ++k) {
      const double l = mid + half * kGlX[k];
      const double c = covariance(l);
      s += kGlW[k] * count(l) * kernel(c);
    }
    return s * half;
  }

  /// ∫ over [a, b] (one side of the core, `edge` its boundary) on panels whose width doubles away
  /// from the core; the kink of n(l) at K2 − K1 is a panel boundary.
  double tail(double a, double b, double edge, double so_far) const {
    if (!(b > a)) return 0.0;
    const bool right = a >= edge;
    const double kink = static_cast<double>(k2_ - k1_);
    double s = 0.0;
    double width = static_cast<double>(std::max<std::int64_t>(std::max(m1_, m2_), 1));
    double from = right ? a : b;
    while (right ? from < b : from > a) {
      double to = right ? std::min(b, from + width) : std::max(a, from - width);
      if (right && kink > from && kink < to) to = kink;
      if (!right && kink < from && kink > to) to = kink;
      const double piece = right ? integrate(from, to) : integrate(to, from);
      s += piece;
      // The linear sum's pieces may have either sign: compare magnitudes.
      if (std::abs(piece) < kTailTolerance * std::abs(so_far + s)) break;
      from = to;
      width *= 2.0;
    }
    return s;
  }

  AvarModel model_;
  double tau0_;
  std::int64_t m1_, m2_, k1_, k2_;
  std::array<double, 9> u_{}, ab_{};
  std::array<double, kSeriesTerms> moments_{};
  double scale_t_ = 1.0, flicker_c_ = 0.0, umax_ = 0.0, gm_factor_ = 0.0, gm_beta_ = 0.0;
  bool tails_ = false;
  bool linear_ = false;
};

}  // namespace

Eigen::MatrixXd avarCovariance(const std::vector<Point>& curve, std::int64_t num_samples, const AvarModel& model) {
  const auto n = static_cast<Eigen::Index>(curve.size());
  Eigen::MatrixXd cov = Eigen::MatrixXd::Zero(n, n);
  if (curve.empty()) return cov;
  for (std::size_t i = 0; i < curve.size(); ++i) {
    const Point& p = curve[i];
    if (p.m < 1 || !(p.tau > 0.0) || num_samples < 2 * p.m)
      throw std::invalid_argument("avarCovariance: point " + std::to_string(i) + " (m = " + std::to_string(p.m) +
                                  ") does not fit a record of " + std::to_string(num_samples) + " samples");
  }
  if (model.c_gm > 0.0 && !(model.tau_m > 0.0)) throw std::invalid_argument("avarCovariance: tau_m must be > 0");
  const double tau0 = curve.front().tau / static_cast<double>(curve.front().m);
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index j = i; j < n; ++j) {
      const std::int64_t m1 = curve[static_cast<std::size_t>(i)].m, m2 = curve[static_cast<std::size_t>(j)].m;
      const std::int64_t k1 = num_samples + 1 - 2 * m1, k2 = num_samples + 1 - 2 * m2;
      const double s = PairSum(model, tau0, m1, m2, k1, k2).total();
      const double md1 = static_cast<double>(m1), md2 = static_cast<double>(m2);
      const double norm =
          2.0 * md1 * md1 * md2 * md2 * std::pow(tau0, 4) * static_cast<double>(k1) * static_cast<double>(k2);
      double c = s / norm;
      if (model.c_r > 0.0) {
        // A ramp R: d_j = R τ² + e_j, so σ̂² holds the cross term (R/K) Σ_j e_j, uncorrelated with
        // the quadratic part for Gaussian noise: R² Σ_l n(l) C(l) / (K1 K2), R² = 2 c_R. Σ_j e_j
        // telescopes to the record's end blocks, so with an RRW it carries the rate's drift from
        // start to end: without it, the ramp's intervals were 10× too narrow.
        const double linear = PairSum(model, tau0, m1, m2, k1, k2, true).total();
        c += 2.0 * model.c_r * linear / (static_cast<double>(k1) * static_cast<double>(k2));
      }
      cov(i, j) = cov(j, i) = c;
    }
  }
  return cov;
}

}  // namespace nf::est::allan
