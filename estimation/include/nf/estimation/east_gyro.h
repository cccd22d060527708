#pragma once
// The equivalent east gyro (docs/theory.md §11, paper Eqs 48–49): the gyro error as it projects on
// the east axis, which is what drives the heading error of gyrocompassing. Its Allan deviation
// before and after compensation shows what the rotating filter removes (the paper's Fig. 4).
//   uncompensated, table at rest [P48]:  ω̃_E = e_E^T Ĉ_b^n ω̃_ib^b                  = ε_E + const
//   compensated, rotating [P49]:         ω_E^c = e_E^T Ĉ_b^n(t) [ω̃_ib^b − ε̂^b(t) − α̇ e_z]
// The constants (heading error × Earth rate, the Earth rate itself) do not change an ADEV.
#include <vector>

#include <Eigen/Core>

#include "nf/estimation/imu_sample.h"

namespace nf::est {

/// [P48]: east rate of each sample [rad/s] through one fixed attitude estimate Ĉ_b^n (the
/// alignment result), for a record taken with the table at rest.
std::vector<double> uncompensatedEastRate(const std::vector<ImuSample>& samples, const Eigen::Matrix3d& c_b_n);

/// [P49], accumulated while a filter runs: call add() once per sample with the filter's attitude
/// before and after that sample and its drift estimate. Ĉ at mid-sample is used, and the table
/// rate is subtracted in the body frame through the same Ĉ, so a tilt error does not leak the
/// table rate into the east channel (§11).
class CompensatedEastGyro {
 public:
  /// [in] skip_s: samples before this time (filter convergence) are not recorded.
  explicit CompensatedEastGyro(double skip_s) : skip_s_(skip_s) {}

  /// [in] sample: raw increments; [in] previous_table_angle: encoder angle at the sample start;
  /// [in] c_before, c_after: Ĉ_b^n around the sample; [in] drift: ε̂^b [rad/s].
  void add(const ImuSample& sample, double previous_table_angle, const Eigen::Matrix3d& c_before,
           const Eigen::Matrix3d& c_after, const Eigen::Vector3d& drift);

  const std::vector<double>& eastRate() const { return east_rate_; }  ///< [rad/s]

 private:
  double skip_s_;
  std::vector<double> east_rate_;
};

}  // namespace nf::est
