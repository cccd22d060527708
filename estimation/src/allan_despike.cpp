#include "nf/estimation/allan_fit.h"

// Spike count and replacement of a rate record before its Allan curve (docs/allan.md, "Spikes and
// units"): robust σ from the MAD of the residuals about 64-sample block medians.

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

namespace nf::est::allan {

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
