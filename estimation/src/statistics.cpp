#include "nf/estimation/statistics.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace nf::est {

double regularizedGammaP(double a, double x) {
  if (!(a > 0.0) || x < 0.0) throw std::invalid_argument("regularizedGammaP: need a > 0, x >= 0");
  if (x == 0.0) return 0.0;
  const double log_prefactor = a * std::log(x) - x - std::lgamma(a);
  if (x < a + 1.0) {
    // Series: converges fast for x < a + 1.
    double term = 1.0 / a, sum = term;
    for (int n = 1; n < 10000; ++n) {
      term *= x / (a + n);
      sum += term;
      if (std::abs(term) < std::abs(sum) * 1e-16) break;
    }
    return sum * std::exp(log_prefactor);
  }
  // Continued fraction for Q(a, x) (modified Lentz), converges fast for x > a + 1.
  constexpr double kTiny = 1e-300;
  double b = x + 1.0 - a, c = 1.0 / kTiny, d = 1.0 / b, h = d;
  for (int i = 1; i < 10000; ++i) {
    const double an = -i * (i - a);
    b += 2.0;
    d = an * d + b;
    if (std::abs(d) < kTiny) d = kTiny;
    c = b + an / c;
    if (std::abs(c) < kTiny) c = kTiny;
    d = 1.0 / d;
    const double delta = d * c;
    h *= delta;
    if (std::abs(delta - 1.0) < 1e-16) break;
  }
  return 1.0 - std::exp(log_prefactor) * h;
}

double chiSquareCdf(double x, double k) {
  if (!(k > 0.0)) throw std::invalid_argument("chiSquareCdf: need k > 0");
  return x <= 0.0 ? 0.0 : regularizedGammaP(0.5 * k, 0.5 * x);
}

double chiSquareQuantile(double p, double k) {
  if (!(p > 0.0 && p < 1.0) || !(k > 0.0)) throw std::invalid_argument("chiSquareQuantile: need 0 < p < 1, k > 0");
  // Bracket then bisect in log space: robust for every k, and fast enough for report use.
  double lo = 0.0, hi = std::max(1.0, k);
  while (chiSquareCdf(hi, k) < p) hi *= 2.0;
  for (int i = 0; i < 200 && hi - lo > 1e-14 * hi; ++i) {
    const double mid = 0.5 * (lo + hi);
    (chiSquareCdf(mid, k) < p ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

Interval rmsConfidenceFactors(int n, double confidence) {
  if (n < 1 || !(confidence > 0.0 && confidence < 1.0)) {
    throw std::invalid_argument("rmsConfidenceFactors: need n >= 1 and 0 < confidence < 1");
  }
  const double beta = 1.0 - confidence;
  return {std::sqrt(n / chiSquareQuantile(1.0 - 0.5 * beta, n)), std::sqrt(n / chiSquareQuantile(0.5 * beta, n))};
}

double logNormalCdf(double x) {
  if (x > -30.0) return std::log(0.5 * std::erfc(-x / std::sqrt(2.0)));
  // Mills' ratio below −30, where erfc underflows.
  return -0.5 * x * x - std::log(-x) - 0.5 * std::log(2.0 * 3.14159265358979323846);
}

double selectiveUpperBound(double z, double a, double confidence) {
  if (!(confidence > 0.5 && confidence < 1.0))
    throw std::invalid_argument("selectiveUpperBound: confidence must be in (0.5, 1)");
  if (!(z < a)) return std::max(0.0, z + std::sqrt(chiSquareQuantile(2.0 * confidence - 1.0, 1.0)));
  // The ratio Φ(z − μ)/Φ(a − μ) falls monotonically in μ: bisection.
  const double target = std::log(1.0 - confidence);
  auto excess = [&](double mu) { return logNormalCdf(z - mu) - logNormalCdf(a - mu) - target; };
  double lo = z - 10.0, hi = std::max(z, a) + 10.0;
  while (excess(hi) > 0.0) hi += 10.0;
  for (int it = 0; it < 100 && hi - lo > 1e-10; ++it) {
    const double mid = 0.5 * (lo + hi);
    (excess(mid) > 0.0 ? lo : hi) = mid;
  }
  return std::max(0.0, 0.5 * (lo + hi));
}

namespace {

/// P(Z ≤ z | Z > a) for Z ~ N(m, 1), decreasing in m; Φ(z − m) when z < a (not selected by z).
double truncatedCdfAbove(double z, double a, double m) {
  if (!(z >= a)) return 0.5 * std::erfc(-(z - m) / std::sqrt(2.0));
  // 1 − S(z − m)/S(a − m), S(x) = Φ(−x), in logs for the far tail.
  return -std::expm1(logNormalCdf(m - z) - logNormalCdf(m - a));
}

}  // namespace

Interval selectiveAveragedInterval(const std::vector<SelectedEstimate>& candidates, double confidence) {
  if (!(confidence > 0.0 && confidence < 1.0))
    throw std::invalid_argument("selectiveAveragedInterval: confidence must be in (0, 1)");
  double weight_sum = 0.0, span = 0.0;
  for (const SelectedEstimate& e : candidates) {
    if (!(e.weight >= 0.0 && e.s > 0.0 && std::isfinite(e.c) && std::isfinite(e.s)))
      throw std::invalid_argument("selectiveAveragedInterval: need weight >= 0, finite c and s > 0");
    weight_sum += e.weight;
    span = std::max(span, std::abs(e.c) + 40.0 * e.s);
  }
  if (!(weight_sum > 0.0)) throw std::invalid_argument("selectiveAveragedInterval: no candidate with weight > 0");
  auto mixture = [&](double theta) {
    double f = 0.0;
    for (const SelectedEstimate& e : candidates) f += e.weight * truncatedCdfAbove(e.c / e.s, e.a, theta / e.s);
    return f / weight_sum;
  };
  // The mixture falls from 1 to 0 in θ; a limit far below the estimates (a selection just above
  // its threshold) is found by widening the bracket.
  auto solve = [&](double target) {
    double lo = -span, hi = span;
    for (int k = 0; k < 60 && mixture(lo) < target; ++k) lo *= 2.0;
    for (int k = 0; k < 60 && mixture(hi) > target; ++k) hi *= 2.0;
    for (int it = 0; it < 200 && hi - lo > 1e-13 * span; ++it) {
      const double mid = 0.5 * (lo + hi);
      (mixture(mid) > target ? lo : hi) = mid;
    }
    return 0.5 * (lo + hi);
  };
  const double alpha = 1.0 - confidence;
  return {std::max(0.0, solve(1.0 - 0.5 * alpha)), solve(0.5 * alpha)};
}

namespace {

/// ln of the standard normal mass of [lo, hi], lo ≤ hi, also where both ends lie far in one tail
/// (the differences of Φ there cancel to 0 in doubles): −∞ for an empty interval.
double logNormalMass(double lo, double hi) {
  if (!(hi > lo)) return -std::numeric_limits<double>::infinity();
  if (lo > 0.0) return logNormalMass(-hi, -lo);  // the mirror, in the lower tail
  if (hi > 0.0) return std::log(0.5 * std::erfc(-hi / std::sqrt(2.0)) - 0.5 * std::erfc(-lo / std::sqrt(2.0)));
  const double log_hi = logNormalCdf(hi);
  return log_hi + std::log1p(-std::exp(logNormalCdf(lo) - log_hi));
}

double logSumExp(const std::vector<double>& v) {
  double top = -std::numeric_limits<double>::infinity();
  for (double x : v) top = std::max(top, x);
  if (!std::isfinite(top)) return top;
  double sum = 0.0;
  for (double x : v) sum += std::exp(x - top);
  return top + std::log(sum);
}

}  // namespace

double truncatedNormalMeanAt(double x, double s, const std::vector<Interval>& support, double p) {
  if (!(s > 0.0 && std::isfinite(s) && std::isfinite(x)))
    throw std::invalid_argument("truncatedNormalMeanAt: need finite x and s > 0");
  if (!(p > 0.0 && p < 1.0)) throw std::invalid_argument("truncatedNormalMeanAt: p must be in (0, 1)");
  bool holds = false;
  for (std::size_t k = 0; k < support.size(); ++k) {
    if (!(support[k].lo <= support[k].hi) || (k > 0 && support[k].lo < support[k - 1].hi))
      throw std::invalid_argument("truncatedNormalMeanAt: the support must be ascending disjoint intervals");
    holds = holds || (support[k].lo <= x && x <= support[k].hi);
  }
  if (!holds) throw std::invalid_argument("truncatedNormalMeanAt: the support does not hold the observation");
  // ln P(X ≤ x | X ∈ support) at mean μ.
  auto log_cdf = [&](double mu) {
    std::vector<double> below, all;
    for (const Interval& i : support) {
      const double lo = (i.lo - mu) / s, hi = (i.hi - mu) / s;
      all.push_back(logNormalMass(lo, hi));
      if (i.lo < x) below.push_back(logNormalMass(lo, (std::min(i.hi, x) - mu) / s));
    }
    return logSumExp(below) - logSumExp(all);
  };
  const double target = std::log(p);
  // Bracket: the probability is 1 far below the support and 0 far above it.
  double step = 4.0 * s, lo = x - step, hi = x + step;
  for (int k = 0; k < 200 && !(log_cdf(lo) > target); ++k) lo -= (step *= 2.0);
  step = 4.0 * s;
  for (int k = 0; k < 200 && !(log_cdf(hi) < target); ++k) hi += (step *= 2.0);
  for (int it = 0; it < 200 && hi - lo > 1e-12 * (std::abs(x) + s); ++it) {
    const double mid = 0.5 * (lo + hi);
    const double f = log_cdf(mid);
    // NaN: both masses underflowed at a mean far from the support; that side is the far side.
    (f > target || (std::isnan(f) && mid < x) ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

}  // namespace nf::est
