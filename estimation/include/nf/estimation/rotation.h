#pragma once
// Rotation helpers (docs/theory.md §1.2). DCMs map the subscript frame to the superscript frame:
// v^n = C_b^n v^b. Quaternions are Eigen's (Hamilton, active), q_b^n rotates b into n.
#include <Eigen/Core>
#include <Eigen/Geometry>

namespace nf::est {

/// [a×]: skew-symmetric matrix with skew(a) b = a × b.
Eigen::Matrix3d skew(const Eigen::Vector3d& a);
/// vee(½(E − E^T)): the small-angle vector of a near-identity rotation matrix.
Eigen::Vector3d veeSkewPart(const Eigen::Matrix3d& e);

Eigen::Matrix3d rotX(double angle);
Eigen::Matrix3d rotY(double angle);
Eigen::Matrix3d rotZ(double angle);

/// C_b^n = Rz(yaw) Ry(pitch) Rx(roll) (3-2-1 Euler angles).
Eigen::Matrix3d dcmFromEuler(double yaw, double pitch, double roll);
double yawOf(const Eigen::Matrix3d& c_b_n);    // atan2(C21, C11)
double pitchOf(const Eigen::Matrix3d& c_b_n);  // -asin(C31)
double rollOf(const Eigen::Matrix3d& c_b_n);   // atan2(C32, C33)

/// Quaternion of a rotation vector, with the series form for tiny angles (§9.1).
Eigen::Quaterniond quatFromRotationVector(const Eigen::Vector3d& v);
/// Rotation matrix exp([v×]).
Eigen::Matrix3d dcmFromRotationVector(const Eigen::Vector3d& v);

/// Wrap an angle to (-π, π].
double wrapPi(double angle);
/// Wrap an angle to [0, 2π).
double wrapTwoPi(double angle);

}  // namespace nf::est
