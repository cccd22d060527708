#pragma once
// Coarse alignment in the inertial frame (docs/theory.md §8): gravity's drift in the initial
// body-inertial frame b0 against its analytic course in the initial nav frame n0, solved as a
// Wahba problem. Needs no stationarity of the body, so it works while the table rotates.
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "nf/estimation/imu_sample.h"
#include "nf/estimation/parameters.h"

namespace nf::est {

class InertialCoarseAlignment {
 public:
  /// [in] duration: alignment length T [s] (use an integer number of table turns);
  /// [in] epochs: number of Wahba vector pairs, equally spaced in (0, T].
  InertialCoarseAlignment(const Site& site, double duration, int epochs = 12);

  /// Feed one raw (uncompensated) sample; samples past T are ignored.
  void addSample(const ImuSample& sample);
  bool complete() const;
  double elapsed() const { return elapsed_; }

  /// C_b^n at the end of the alignment (time T). Precondition: complete().
  Eigen::Matrix3d bodyToNav() const;

 private:
  Site site_;
  double duration_;
  int epochs_;
  double elapsed_ = 0.0;
  int next_epoch_ = 1;
  Eigen::Quaterniond q_b_b0_ = Eigen::Quaterniond::Identity();
  Eigen::Vector3d v_b0_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d prev_dtheta_ = Eigen::Vector3d::Zero();
  bool has_prev_ = false;
  std::vector<Eigen::Vector3d> v_b0_epochs_;
  std::vector<double> t_epochs_;
};

}  // namespace nf::est
