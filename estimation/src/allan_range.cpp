// The Allan fit's τ range (docs/allan.md "Noise-term fit"): which points of a curve the noise
// model is fitted to. Long τ ends where too few clusters are left; short τ starts where the curve
// looks like quantization or ARW, so that a band-limited output or a spectral line is left out
// rather than bent into the model.
#include <cmath>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "allan_fit_detail.h"

namespace nf::est::allan::detail {

namespace {

/// A leading segment fits the short-τ end of the model when its slope is between quantization's
/// −1 and ARW's −½: band-limiting flattens the slope above −½, a spectral line makes it oscillate
/// outside [−1, −½]. Above −½ the allowance is 3 standard errors of the measured slope (from the
/// two points' EDF) plus kSlopeModelSlack; no term of the model flattens the curve at short τ, so
/// a significant excess is the filter. Below −1 the allowance is kSlopeBelowQuantization.
constexpr double kSlopeModelSlack = 0.02;
constexpr double kSlopeBelowQuantization = 0.15;

bool whiteLike(NoiseType n) {
  return n == NoiseType::kWhitePhase || n == NoiseType::kFlickerPhase || n == NoiseType::kWhiteRate;
}

}  // namespace

FittedRange fittedRange(const std::vector<Point>& curve, std::int64_t samples, double min_clusters) {
  const std::size_t n = curve.size();
  FittedRange out;
  // Long τ: clusters = samples / m. OADEV averages N + 1 − 2m squared differences.
  std::size_t last = n - 1;
  // A curve without cluster sizes (read back from a stored report) has no record length to cut by.
  while (samples > 0 && last > 0 &&
         static_cast<double>(samples) / static_cast<double>(std::max<std::int64_t>(curve[last].m, 1)) < min_clusters)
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
  if (!good(0)) {
    for (std::size_t i = 1; i <= last && i < n / 2 && curve[i].tau <= curve[k_min].tau / 8.0; ++i) {
      if (good(i)) {
        first = i;
        break;
      }
    }
    if (first > 0)
      out.short_tau_reason = fmt::format(
          "{} short-tau point(s) left out: local slope {:.3g} at {:.3g} s is not the -1 .. -1/2 of "
          "quantization/ARW (band-limited output or a spectral line)",
          first, slope[0], curve[0].tau);
  }
  out.first = first;
  out.last = last;
  return out;
}

}  // namespace nf::est::allan::detail
