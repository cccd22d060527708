#pragma once
// Coarse alignment in the inertial frame (docs/theory.md §8): gravity's drift in the initial
// body-inertial frame b0 against its analytic course in the initial nav frame n0, solved as a
// Wahba problem. Needs no stationarity of the body, so it works while the table rotates.
#include <cmath>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "nf/core/units.h"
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

/// The σ of a heading spread uniformly over the circle, π/√3 [rad]: a heading σ at or above it
/// carries no information about north (docs/theory.md §8.1).
inline double noHeadingInformationSigma() {
  return units::kPi / std::sqrt(3.0);
}

/// What the coarse alignment's prediction needs of its schedule (docs/theory.md §8.1).
struct CoarseSchedule {
  double duration = 60.0;      ///< T [s]
  double rotation_rate = 0.0;  ///< table rate during coarse alignment [rad/s]; 0 at rest
  int epochs = 12;             ///< Wahba epochs, as InertialCoarseAlignment
  /// Age of the gyros' rate random walk at the start of coarse alignment [s]: its value then acts
  /// as extra turn-on bias of variance K²·age (§7.3).
  double gyro_rrw_age = 0.0;
};

/// Predicted 1σ heading error of InertialCoarseAlignment per error source, level table [rad]
/// (docs/theory.md §8.1): the linearised 12-epoch Wahba fit, each source's variance through it.
struct CoarseHeadingBudget {
  double gyro_bias = 0.0;      ///< turn-on bias (and the aged random walk) of the horizontal gyros
  double gyro_arw = 0.0;       ///< angle random walk of the horizontal gyros
  double gyro_rrw = 0.0;       ///< rate random walk over the window
  double gyro_markov = 0.0;    ///< Gauss–Markov (stationary)
  double vertical_gyro = 0.0;  ///< the z gyro's integrated error over T (heading of C_b^{b0}(T))
  double accel_bias = 0.0;     ///< static: tan L ∇_E/g; rotating: the turning x/y bias
  double accel_vrw = 0.0;
  double total = 0.0;  ///< root sum of squares (the sources are independent)
};

/// Throws std::invalid_argument for a non-positive duration, fewer than 2 epochs, or a latitude
/// at a pole (no horizontal Earth rate: no heading information at all).
CoarseHeadingBudget coarseHeadingBudget(const ImuErrorModel& model, const Site& site, const CoarseSchedule& schedule);

}  // namespace nf::est
