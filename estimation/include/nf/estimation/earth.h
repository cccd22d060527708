#pragma once
// WGS-84 Earth model at a fixed site (docs/theory.md §1.3). NED navigation frame.
#include <Eigen/Core>

namespace nf::est {

inline constexpr double kEarthRate = 7.292115e-5;  // rad/s, WGS-84

/// Normal gravity magnitude [m/s^2] at geodetic latitude [rad] and height [m] (Somigliana with
/// the linear free-air height term).
double normalGravity(double latitude, double height);

/// Earth rotation rate in NED: Ω [cos L, 0, -sin L].
Eigen::Vector3d earthRateNed(double latitude);

/// Specific force sensed at rest in NED: [0, 0, -g].
Eigen::Vector3d specificForceAtRestNed(double latitude, double height);

}  // namespace nf::est
