// Noise identification of an Allan curve's points (Riley & Greenhall's lag-1 autocorrelation of
// the averages), which picks the EDF formula of each point (allan_edf.cpp).
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "allan_detail.h"

namespace nf::est::allan {
namespace detail {
namespace {

NoiseType clampNoise(long alpha) {
  alpha = std::clamp(alpha, -2L, 2L);
  return static_cast<NoiseType>(alpha);
}

}  // namespace

// Riley & Greenhall lag-1 ACF method on frequency-type data z (already m-averaged): remove a
// linear drift, then difference until δ = r1/(1+r1) < 0.25; α = −round(2δ) − 2d (d = number of
// differences; for frequency data p = α, no +2 as for phase data).
NoiseType identifyFromAverages(std::vector<double> z, int dmax) {
  const std::size_t n = z.size();
  {  // least-squares line removal (t centred, so the two normal equations decouple)
    const double t_mid = 0.5 * static_cast<double>(n - 1);
    double mean = 0.0, stt = 0.0, sty = 0.0;
    for (double v : z) mean += v;
    mean /= static_cast<double>(n);
    for (std::size_t i = 0; i < n; ++i) {
      const double t = static_cast<double>(i) - t_mid;
      stt += t * t;
      sty += t * (z[i] - mean);
    }
    const double slope = stt > 0.0 ? sty / stt : 0.0;
    for (std::size_t i = 0; i < n; ++i) z[i] -= mean + slope * (static_cast<double>(i) - t_mid);
  }
  for (int d = 0;; ++d) {
    double mu = 0.0;
    for (double v : z) mu += v;
    mu /= static_cast<double>(z.size());
    double num = 0.0, den = 0.0;
    for (std::size_t i = 0; i < z.size(); ++i) {
      const double a = z[i] - mu;
      den += a * a;
      if (i + 1 < z.size()) num += a * (z[i + 1] - mu);
    }
    if (!(den > 0.0)) return NoiseType::kWhiteRate;  // constant after detrending: no noise to name
    const double r1 = num / den;
    const double delta = r1 <= -1.0 ? -std::numeric_limits<double>::infinity() : r1 / (1.0 + r1);
    if (delta < 0.25 || d >= dmax || z.size() < 3) {
      if (!std::isfinite(delta)) return NoiseType::kWhitePhase;
      return clampNoise(-std::lround(2.0 * delta) - 2L * d);
    }
    for (std::size_t i = 0; i + 1 < z.size(); ++i) z[i] = z[i + 1] - z[i];
    z.pop_back();
  }
}

// Averaging factor actually used for identification: at most M/kMinIdPoints (see there; larger
// τ inherit the type found at that factor).
std::int64_t identificationFactor(std::int64_t num_samples, std::int64_t m) {
  return std::max<std::int64_t>(1, std::min(m, num_samples / kMinIdPoints));
}

void checkFinite(const std::vector<double>& rate) {
  for (std::size_t i = 0; i < rate.size(); ++i) {
    if (!std::isfinite(rate[i])) {
      throw std::invalid_argument("allan: non-finite rate value at sample index " + std::to_string(i));
    }
  }
}

std::string fitMessage(std::int64_t m, std::int64_t need, std::int64_t have) {
  return "allan: cluster size m=" + std::to_string(m) + " needs at least " + std::to_string(need) + " samples, have " +
         std::to_string(have);
}

}  // namespace detail

using namespace detail;

NoiseType identifyNoise(const std::vector<double>& rate, std::int64_t m) {
  checkFinite(rate);
  const auto num_samples = static_cast<std::int64_t>(rate.size());
  if (m < 1 || num_samples < 4 * m)
    throw std::invalid_argument(fitMessage(m, 4 * std::max<std::int64_t>(m, 1), num_samples));
  const std::int64_t f = identificationFactor(num_samples, m);
  const std::int64_t count = std::min(num_samples / f, kMaxIdPoints);
  std::vector<double> z(static_cast<std::size_t>(count));
  for (std::int64_t k = 0; k < count; ++k) {
    double s = 0.0;
    for (std::int64_t i = k * f; i < (k + 1) * f; ++i) s += rate[static_cast<std::size_t>(i)] - rate[0];
    z[static_cast<std::size_t>(k)] = s / static_cast<double>(f);
  }
  return identifyFromAverages(std::move(z), 2);
}

}  // namespace nf::est::allan
