#include "nf/estimation/rotation.h"

#include <algorithm>
#include <cmath>

#include "nf/core/units.h"

namespace nf::est {

Eigen::Matrix3d skew(const Eigen::Vector3d& a) {
  Eigen::Matrix3d m;
  m << 0.0, -a.z(), a.y(), a.z(), 0.0, -a.x(), -a.y(), a.x(), 0.0;
  return m;
}

Eigen::Vector3d veeSkewPart(const Eigen::Matrix3d& e) {
  const Eigen::Matrix3d s = 0.5 * (e - e.transpose());
  return {s(2, 1), s(0, 2), s(1, 0)};
}

Eigen::Matrix3d rotX(double a) {
  Eigen::Matrix3d m;
  m << 1, 0, 0, 0, std::cos(a), -std::sin(a), 0, std::sin(a), std::cos(a);
  return m;
}

Eigen::Matrix3d rotY(double a) {
  Eigen::Matrix3d m;
  m << std::cos(a), 0, std::sin(a), 0, 1, 0, -std::sin(a), 0, std::cos(a);
  return m;
}

Eigen::Matrix3d rotZ(double a) {
  Eigen::Matrix3d m;
  m << std::cos(a), -std::sin(a), 0, std::sin(a), std::cos(a), 0, 0, 0, 1;
  return m;
}

Eigen::Matrix3d dcmFromEuler(double yaw, double pitch, double roll) {
  return rotZ(yaw) * rotY(pitch) * rotX(roll);
}

double yawOf(const Eigen::Matrix3d& c) {
  return std::atan2(c(1, 0), c(0, 0));
}
double pitchOf(const Eigen::Matrix3d& c) {
  return -std::asin(std::clamp(c(2, 0), -1.0, 1.0));
}
double rollOf(const Eigen::Matrix3d& c) {
  return std::atan2(c(2, 1), c(2, 2));
}

Eigen::Quaterniond quatFromRotationVector(const Eigen::Vector3d& v) {
  const double angle_sq = v.squaredNorm();
  const double angle = std::sqrt(angle_sq);
  // sin(|v|/2)/|v| loses all precision for tiny angles; its series is exact to double there.
  const double k = angle < 1e-8 ? 0.5 - angle_sq / 48.0 : std::sin(0.5 * angle) / angle;
  return Eigen::Quaterniond(std::cos(0.5 * angle), k * v.x(), k * v.y(), k * v.z());
}

Eigen::Matrix3d dcmFromRotationVector(const Eigen::Vector3d& v) {
  return quatFromRotationVector(v).toRotationMatrix();
}

double wrapPi(double a) {
  a = std::remainder(a, 2.0 * units::kPi);
  return a <= -units::kPi ? a + 2.0 * units::kPi : a;
}

double wrapTwoPi(double a) {
  a = std::fmod(a, 2.0 * units::kPi);
  return a < 0.0 ? a + 2.0 * units::kPi : a;
}

}  // namespace nf::est
