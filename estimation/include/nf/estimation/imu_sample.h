#pragma once
// One IMU sample: angle and velocity increments over (t - dt, t], body frame, SI.
#include <cstdint>
#include <limits>

#include <Eigen/Core>

namespace nf::est {

struct ImuSample {
  double t = 0.0;                                    ///< end of the integration interval [s]
  double dt = 0.0;                                   ///< interval length [s]
  Eigen::Vector3d dtheta = Eigen::Vector3d::Zero();  ///< angle increment [rad]
  Eigen::Vector3d dv = Eigen::Vector3d::Zero();      ///< velocity increment [m/s]
  std::uint64_t seq = 0;                             ///< sample counter
  double table_angle = 0.0;                          ///< encoder angle α at t [rad], unwrapped
  /// seq (and t, derived from it) is the receiver's guess, not yet confirmed by the IMU's full-width
  /// status counter (docs/can-imu-protocol.md §7 "Absolute sample numbers").
  bool seq_provisional = false;
  /// When the sample reached the host, on the host's monotonic clock [s] (hal::ImuSource::hostNow);
  /// NaN where unknown (a replayed log, a sample made in memory). Not stored with raw samples.
  double host_t = std::numeric_limits<double>::quiet_NaN();
};

}  // namespace nf::est
