// Equivalent degrees of freedom of an Allan curve's points: the closed forms of the overlapping
// Allan variance (SP 1065 Table 5) and Greenhall's algorithm for the others.
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <stdexcept>

#include "allan_detail.h"

namespace nf::est::allan {
namespace detail {
namespace {

// ---- Greenhall & Riley EDF (Greenhall, "Uncertainty of stability variances based on finite
// differences", 2004; the algorithm Stable32 uses) for the non-overlapping Allan and the
// overlapping Hadamard variances. d = difference order (2 Allan, 3 Hadamard), F = m (unmodified),
// S = m (overlapping) or 1.
double gSw(double t, int alpha) {
  const double at = std::abs(t);
  switch (alpha) {
    case 2:
      return -at;
    case 1:
      return at == 0.0 ? 0.0 : t * t * std::log(at);
    case 0:
      return at * at * at;
    case -1:
      return at == 0.0 ? 0.0 : t * t * t * t * std::log(at);
    case -2:
      return at * at * at * at * at;
    case -3:
      return at == 0.0 ? 0.0 : std::pow(t, 6) * std::log(at);
    default:
      return std::pow(at, 7);  // α = −4
  }
}

double gSx(double t, double f, int alpha) {  // f = +inf: the F → ∞ limit
  if (std::isinf(f)) return gSw(t, alpha + 2);
  return f * f * (2.0 * gSw(t, alpha) - gSw(t - 1.0 / f, alpha) - gSw(t + 1.0 / f, alpha));
}

double gSz(double t, double f, int alpha, int d) {
  static constexpr double kBinom[4][4] = {{1, 0, 0, 0}, {2, -1, 0, 0}, {6, -4, 1, 0}, {20, -15, 6, -1}};
  double s = kBinom[d][0] * gSx(t, f, alpha);
  for (int k = 1; k <= d; ++k) s += kBinom[d][k] * (gSx(t - k, f, alpha) + gSx(t + k, f, alpha));
  return s;
}

double gBasicSum(double j_max, double big_m, double s, double f, int alpha, int d) {
  double sum = std::pow(gSz(0.0, f, alpha, d), 2);
  sum += (1.0 - j_max / big_m) * std::pow(gSz(j_max / s, f, alpha, d), 2);
  for (int j = 1; j < static_cast<int>(j_max); ++j) {
    sum += 2.0 * (1.0 - j / big_m) * std::pow(gSz(j / s, f, alpha, d), 2);
  }
  return sum;
}

}  // namespace

double greenhallEdf(int alpha, int d, std::int64_t m_int, std::int64_t num_phase, bool overlapping) {
  const double m = static_cast<double>(m_int);
  const double n = static_cast<double>(num_phase);
  const double s = overlapping ? m : 1.0;
  const double big_m = 1.0 + std::floor(s * (n - m * d - 1.0) / m);  // L = m/F + m d = 1 + m d
  const double j = std::min(big_m, (d + 1) * s);
  constexpr double kJMax = 100.0;
  const double r = big_m / s;
  // Table 2 of Greenhall (unmodified variances), rows α = +2 … −2, columns d = 1 … 3.
  static constexpr double kTable2[5][3][2] = {{{1.5, 0.5}, {35.0 / 18.0, 1.0}, {2.31, 1.5}},
                                              {{78.6, 25.2}, {790.0, 410.0}, {9950.0, 6520.0}},
                                              {{2.0 / 3.0, 1.0 / 6.0}, {2.0 / 3.0, 1.0 / 3.0}, {7.0 / 9.0, 0.5}},
                                              {{-1, -1}, {0.852, 0.375}, {0.997, 0.617}},
                                              {{-1, -1}, {1.079, 0.368}, {1.033, 0.607}}};
  static constexpr double kTable3[3][2] = {{6.0, 4.0}, {15.23, 12.0}, {47.8, 40.0}};
  const auto& t2 = kTable2[2 - alpha][d - 1];
  double inv_edf = 0.0;
  if (alpha <= 0) {
    if (j <= kJMax) {
      const double f = m * (d + 1) <= kJMax ? m : std::numeric_limits<double>::infinity();
      inv_edf = gBasicSum(j, big_m, s, f, alpha, d) / (std::pow(gSz(0.0, f, alpha, d), 2) * big_m);
    } else if (r > d + 1) {
      inv_edf = (t2[0] - t2[1] / r) / r;
    } else {
      const double inf = std::numeric_limits<double>::infinity();
      inv_edf = gBasicSum(kJMax, kJMax, kJMax / r, inf, alpha, d) / (std::pow(gSz(0.0, inf, alpha, d), 2) * kJMax);
    }
  } else if (alpha == 1) {
    const auto& t3 = kTable3[d - 1];
    if (j <= kJMax) {
      inv_edf = gBasicSum(j, big_m, s, m, 1, d) / (std::pow(gSz(0.0, m, 1, d), 2) * big_m);
    } else if (r > d + 1) {
      inv_edf = (t2[0] - t2[1] / r) / (std::pow(t3[0] + t3[1] * std::log(m), 2) * r);
    } else {
      const double mp = kJMax / r;
      inv_edf = gBasicSum(kJMax, kJMax, mp, mp, 1, d) / (std::pow(t3[0] + t3[1] * std::log(m), 2) * kJMax);
    }
  } else {  // α = 2
    const double k = std::ceil(r);
    if (k <= d) return std::max(1.0, big_m / (d + 1));  // too few terms for the formula; conservative
    double binom_4d = 1.0, binom_2d = 1.0;              // C(4d, 2d) and C(2d, d)
    for (int i = 1; i <= 2 * d; ++i) binom_4d = binom_4d * (2 * d + i) / i;
    for (int i = 1; i <= d; ++i) binom_2d = binom_2d * (d + i) / i;
    inv_edf = (binom_4d / (binom_2d * binom_2d) - 0.5 * d / r) / big_m;
  }
  return 1.0 / inv_edf;
}

}  // namespace detail

double overlappingAllanEdf(NoiseType noise, std::int64_t num_phase_points, std::int64_t m_int) {
  const double n = static_cast<double>(num_phase_points);
  const double m = static_cast<double>(m_int);
  switch (noise) {
    case NoiseType::kWhitePhase:
      return (n + 1.0) * (n - 2.0 * m) / (2.0 * (n - m));
    case NoiseType::kFlickerPhase:
      return std::exp(std::sqrt(std::log((n - 1.0) / (2.0 * m)) * std::log((2.0 * m + 1.0) * (n - 1.0) / 4.0)));
    case NoiseType::kWhiteRate:
      return (3.0 * (n - 1.0) / (2.0 * m) - 2.0 * (n - 2.0) / n) * 4.0 * m * m / (4.0 * m * m + 5.0);
    case NoiseType::kFlickerRate:
      // Stein / SP 1065 Table 5: 2(N−2)²/(2.3N−4.9) at m = 1. (docs/theory.md §12.2 and allantools
      // drop the square, which gives edf < 1 for any N — a transcription slip.)
      if (m_int == 1) return 2.0 * (n - 2.0) * (n - 2.0) / (2.3 * n - 4.9);
      return 5.0 * n * n / (4.0 * m * (n + 3.0 * m));
    case NoiseType::kRandomWalkRate:
      return (n - 2.0) / (m * (n - 3.0) * (n - 3.0)) * ((n - 1.0) * (n - 1.0) - 3.0 * m * (n - 1.0) + 4.0 * m * m);
  }
  throw std::invalid_argument("allan: unknown noise type");
}

}  // namespace nf::est::allan
