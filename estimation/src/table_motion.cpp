#include "nf/estimation/table_motion.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "nf/core/units.h"

namespace nf::est {

TableMotion TableMotion::fixed(double start_angle) {
  TableMotion m;
  m.profile = TableProfile::kStatic;
  m.start_angle = start_angle;
  return m;
}

TableMotion TableMotion::twoPosition(double flip_time, double flip_duration, double start_angle) {
  TableMotion m;
  m.profile = TableProfile::kTwoPosition;
  m.flip_time = flip_time;
  m.flip_duration = flip_duration;
  m.start_angle = start_angle;
  return m;
}

TableMotion TableMotion::continuous(double rotation_rate, double start_angle) {
  TableMotion m;
  m.profile = TableProfile::kContinuous;
  m.rotation_rate = rotation_rate;
  m.start_angle = start_angle;
  return m;
}

TableMotion TableMotion::sampled(std::vector<double> times, std::vector<double> angles) {
  if (times.empty() || times.size() != angles.size()) {
    throw std::invalid_argument("TableMotion::sampled: needs as many angles as times, at least one");
  }
  for (std::size_t i = 0; i < times.size(); ++i) {
    if (!std::isfinite(times[i]) || !std::isfinite(angles[i]) || (i > 0 && !(times[i] > times[i - 1]))) {
      throw std::invalid_argument("TableMotion::sampled: times must be finite and strictly increasing (sample " +
                                  std::to_string(i) + ")");
    }
  }
  TableMotion m;
  m.profile = TableProfile::kSampled;
  m.start_angle = angles.front();
  m.sample_times = std::move(times);
  m.sample_angles = std::move(angles);
  return m;
}

namespace {
// Index i of the sampled segment [t_i, t_i+1] holding t (t strictly inside the recorded span).
std::size_t segmentOf(const std::vector<double>& times, double t) {
  const auto it = std::upper_bound(times.begin(), times.end(), t);
  return static_cast<std::size_t>(it - times.begin()) - 1;
}
}  // namespace

double TableMotion::angle(double t) const {
  switch (profile) {
    case TableProfile::kSampled: {
      if (t <= sample_times.front()) return sample_angles.front();
      if (t >= sample_times.back()) return sample_angles.back();
      const std::size_t i = segmentOf(sample_times, t);
      const double w = (t - sample_times[i]) / (sample_times[i + 1] - sample_times[i]);
      return sample_angles[i] + w * (sample_angles[i + 1] - sample_angles[i]);
    }
    case TableProfile::kStatic:
      return start_angle;
    case TableProfile::kContinuous:
      return start_angle + rotation_rate * t;
    case TableProfile::kTwoPosition:
      if (t <= flip_time) return start_angle;
      if (t >= flip_time + flip_duration) return start_angle + units::kPi;
      return start_angle + units::kPi * (t - flip_time) / flip_duration;
  }
  return start_angle;
}

double TableMotion::rate(double t) const {
  switch (profile) {
    case TableProfile::kSampled: {
      if (t < sample_times.front() || t >= sample_times.back()) return 0.0;
      const std::size_t i = segmentOf(sample_times, t);
      return (sample_angles[i + 1] - sample_angles[i]) / (sample_times[i + 1] - sample_times[i]);
    }
    case TableProfile::kStatic:
      return 0.0;
    case TableProfile::kContinuous:
      return rotation_rate;
    case TableProfile::kTwoPosition:
      return (t >= flip_time && t < flip_time + flip_duration) ? units::kPi / flip_duration : 0.0;
  }
  return 0.0;
}

std::vector<double> TableMotion::breakpoints(double t0, double t1) const {
  std::vector<double> out;
  if (profile == TableProfile::kSampled) {
    auto it = std::upper_bound(sample_times.begin(), sample_times.end(), t0);
    for (; it != sample_times.end() && *it < t1; ++it) out.push_back(*it);
    return out;
  }
  if (profile != TableProfile::kTwoPosition) return out;
  for (double tb : {flip_time, flip_time + flip_duration}) {
    if (tb > t0 && tb < t1) out.push_back(tb);
  }
  return out;
}

}  // namespace nf::est
