#include "nf/estimation/table_motion.h"

#include "nf/estimation/units.h"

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

double TableMotion::angle(double t) const {
  switch (profile) {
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
  if (profile != TableProfile::kTwoPosition) return out;
  for (double tb : {flip_time, flip_time + flip_duration}) {
    if (tb > t0 && tb < t1) out.push_back(tb);
  }
  return out;
}

}  // namespace nf::est
