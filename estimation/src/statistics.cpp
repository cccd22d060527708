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

}  // namespace nf::est
