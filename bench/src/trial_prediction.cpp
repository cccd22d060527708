// The runner's cache of predicted heading sigmas (trial_prediction.h).
#include "trial_prediction.h"

#include <cmath>
#include <tuple>
#include <utility>

namespace nf::bench::run_detail {
namespace {

// Two motions count as the same when their angles agree within 0.1 mrad every 0.1 s: the encoder
// and the latch interpolation make repeated spin-ups and flips differ by about 0.1 µrad, and a
// tenth of a milliradian of table angle changes the model's matrices far below a report's digits.
constexpr double kMotionStepS = 0.1;
constexpr double kMotionToleranceRad = 1e-4;

std::vector<double> motionProfile(const TrialSettings& settings, const TrialResult& result) {
  std::vector<double> angles;
  for (double t = 0.0; t <= settings.fine_s + 1e-9; t += kMotionStepS) angles.push_back(result.fine_motion.angle(t));
  return angles;
}

bool sameMotion(const std::vector<double>& a, const std::vector<double>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (std::abs(a[i] - b[i]) > kMotionToleranceRad) return false;
  }
  return true;
}

}  // namespace

bool PredictionCache::Key::operator<(const Key& o) const {
  return std::tie(algorithm, age_ds) < std::tie(o.algorithm, o.age_ds);
}

double PredictionCache::predicted(const TrialSettings& settings, const TrialResult& result) {
  const Key key{settings.algorithm, std::llround(result.fine_start_rrw_age_s * 10.0)};
  std::vector<double> profile = motionProfile(settings, result);
  std::vector<Cached>& cached = cached_[key];
  for (const Cached& c : cached) {
    if (sameMotion(c.profile, profile)) return c.sigma;
  }
  cached.push_back({std::move(profile), predictedHeadingSigma(settings, result)});
  return cached.back().sigma;
}

}  // namespace nf::bench::run_detail
