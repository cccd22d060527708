// Cluster sizes of an Allan curve: octave, per decade, every one, or the nearest to given τ.
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "nf/estimation/allan.h"

namespace nf::est::allan {
namespace {

std::vector<std::int64_t> uniqueSorted(std::vector<std::int64_t> v) {
  std::sort(v.begin(), v.end());
  v.erase(std::unique(v.begin(), v.end()), v.end());
  return v;
}

std::int64_t maxClusterSize(std::int64_t num_samples, int min_clusters) {
  if (min_clusters < 1) throw std::invalid_argument("allan: min_clusters must be >= 1");
  return num_samples / min_clusters;
}

}  // namespace

std::vector<std::int64_t> octaveClusterSizes(std::int64_t num_samples, int min_clusters) {
  const std::int64_t m_max = maxClusterSize(num_samples, min_clusters);
  std::vector<std::int64_t> out;
  for (std::int64_t m = 1; m <= m_max; m *= 2) out.push_back(m);
  return out;
}

std::vector<std::int64_t> perDecadeClusterSizes(std::int64_t num_samples, int per_decade, int min_clusters) {
  if (per_decade < 1) throw std::invalid_argument("allan: per_decade must be >= 1");
  const std::int64_t m_max = maxClusterSize(num_samples, min_clusters);
  std::vector<std::int64_t> out;
  for (int k = 0;; ++k) {
    const auto m = static_cast<std::int64_t>(std::llround(std::pow(10.0, static_cast<double>(k) / per_decade)));
    if (m > m_max) break;
    out.push_back(m);
  }
  return uniqueSorted(std::move(out));
}

std::vector<std::int64_t> allClusterSizes(std::int64_t num_samples, int min_clusters) {
  const std::int64_t m_max = maxClusterSize(num_samples, min_clusters);
  std::vector<std::int64_t> out;
  for (std::int64_t m = 1; m <= m_max; ++m) out.push_back(m);
  return out;
}

std::vector<std::int64_t> clusterSizesForTaus(const std::vector<double>& taus_s, double sample_rate_hz,
                                              std::int64_t num_samples, int min_clusters) {
  if (!(sample_rate_hz > 0.0) || !std::isfinite(sample_rate_hz)) {
    throw std::invalid_argument("allan: sample rate must be positive and finite");
  }
  const std::int64_t m_max = maxClusterSize(num_samples, min_clusters);
  std::vector<std::int64_t> out;
  for (double tau : taus_s) {
    const double ratio = tau * sample_rate_hz;
    if (!std::isfinite(ratio) || ratio < 1.0 - 1e-9) {
      throw std::invalid_argument("allan: tau=" + std::to_string(tau) + " s is below the sample interval " +
                                  std::to_string(1.0 / sample_rate_hz) + " s");
    }
    const auto m = static_cast<std::int64_t>(std::llround(ratio));
    if (m > m_max) {
      throw std::invalid_argument("allan: tau=" + std::to_string(tau) + " s (m=" + std::to_string(m) +
                                  ") leaves fewer than " + std::to_string(min_clusters) + " clusters; needs " +
                                  std::to_string(m * min_clusters) + " samples, have " + std::to_string(num_samples));
    }
    out.push_back(m);
  }
  return uniqueSorted(std::move(out));
}

}  // namespace nf::est::allan
