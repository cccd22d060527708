#pragma once
// The specific force of an accelerometer triad off the table axis (docs/theory.md §6.6). The table
// turns the body at ω = α̇ u (u: the table axis in body coordinates); a point at r from the axis
// point then accelerates by ω̇ × r + ω × (ω × r), which the accelerometers sense on top of f. The
// simulator adds it to the truth, the filters remove the predicted one; both use these two forms.
#include <Eigen/Core>

namespace nf::est {

/// Instantaneous lever-arm specific force [m/s²] at table rate `rate` [rad/s] and acceleration
/// `rate_dot` [rad/s²]: tangential ω̇ u × r plus centripetal ω² u × (u × r) (= −ω² r⊥).
inline Eigen::Vector3d leverArmSpecificForce(const Eigen::Vector3d& axis_b, const Eigen::Vector3d& lever_arm_b,
                                             double rate, double rate_dot) {
  const Eigen::Vector3d u_x_r = axis_b.cross(lever_arm_b);
  return rate_dot * u_x_r + rate * rate * axis_b.cross(u_x_r);
}

/// Its integral over an interval [m/s]: u and r are constant in the body frame, so only the
/// scalars ∫ω̇ dt = Δα̇ (the rate change) and ∫α̇² dt are needed.
inline Eigen::Vector3d leverArmVelocityIncrement(const Eigen::Vector3d& axis_b, const Eigen::Vector3d& lever_arm_b,
                                                 double rate_change, double integral_rate_sq) {
  const Eigen::Vector3d u_x_r = axis_b.cross(lever_arm_b);
  return rate_change * u_x_r + integral_rate_sq * axis_b.cross(u_x_r);
}

}  // namespace nf::est
