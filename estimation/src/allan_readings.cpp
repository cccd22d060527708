#include "nf/estimation/allan_fit.h"

// IEEE Std 952 Annex C graphical readings of an Allan curve (the lines the standard reads by eye),
// printed beside the fit so that a reader can compare.

#include <cmath>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>

#include "allan_fit_detail.h"

namespace nf::est::allan {
namespace {

/// IEEE Std 952 graphical rule B = σ_min/0.664 (the rounded sqrt(2 ln 2/π) = 0.66428).
constexpr double kIeeeFloorFactor = 0.664;
/// A segment belongs to a ±½-slope region if its log–log slope is within this of ±½.
constexpr double kSlopeWindow = 0.1;

}  // namespace

Readings graphicalReadings(const std::vector<Point>& curve) {
  detail::validateCurve(curve, "graphicalReadings", false);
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

}  // namespace nf::est::allan
