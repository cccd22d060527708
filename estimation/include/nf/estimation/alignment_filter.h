#pragma once
// Closed-loop fine alignment on real samples (docs/theory.md §9.3): strapdown mechanization at the
// IMU rate, an error-state Kalman filter at schedule.filter_dt with zero-velocity updates, and for
// continuous-ext the per-turn gyro-integral observation (§6.4, paper form). Attitude and velocity
// errors are fed back and reset; sensor states are kept as total errors (not reset) so the Markov
// estimate decays with the true process.
//
// The 16-state propagation uses the block structure of F (nav block, sensor block that is
// diagonal in time) instead of dense 16×16 products: the filter then runs at millions of IMU
// samples per second. tests/estimation/test_alignment_filter.cpp checks it against the dense
// Van Loan reference model.
#include <memory>

#include <Eigen/Core>

#include "nf/estimation/algorithm.h"
#include "nf/estimation/imu_sample.h"
#include "nf/estimation/parameters.h"
#include "nf/estimation/table_motion.h"

namespace nf::est {

/// The table motion each algorithm needs during fine alignment: at rest (fixed), the 180° flip of
/// the schedule (two-position), constant rotation (continuous, continuous-ext).
TableMotion alignmentMotion(Algorithm algorithm, const AlignmentSchedule& schedule, double start_angle = 0.0);

struct AlignmentFilterOptions {
  /// continuous-ext: use only the z row of the extended observation. It carries the whole heading
  /// benefit and is immune to an IMU-to-table-axis misalignment (§6.5).
  bool extended_z_row_only = false;
};

class AlignmentFilter {
 public:
  /// [in] c_b_n: initial attitude (from coarse alignment); [in] start_time, start_table_angle: the
  /// time and encoder angle at which fine alignment starts (the end of the last sample before it).
  /// They set the filter clock and the turn boundaries of the extended observation
  /// (start_table_angle + 2πk).
  AlignmentFilter(Algorithm algorithm, const Parameters& params, const Eigen::Matrix3d& c_b_n, double start_time,
                  double start_table_angle, const AlignmentFilterOptions& options = {});
  ~AlignmentFilter();
  AlignmentFilter(const AlignmentFilter&) = delete;
  AlignmentFilter& operator=(const AlignmentFilter&) = delete;

  /// Feed one raw sample (uncompensated increments and the encoder angle at its end).
  void addSample(const ImuSample& sample);

  Algorithm algorithm() const;
  double time() const;                ///< time of the last sample [s]
  Eigen::Matrix3d bodyToNav() const;  ///< Ĉ_b^n
  /// Heading of the table zero, ψ̂0 = yaw(Ĉ_b^n Rz(α)^T), in (-π, π] (§10).
  double tableHeading() const;
  /// Filter-reported 1σ of the table-zero heading [rad].
  double headingSigma() const;
  /// 1σ of the attitude error φ (N, E, D) [rad].
  Eigen::Vector3d attitudeSigma() const;
  /// Estimated total gyro drift ε_b+ε_r+ε_m, body frame [rad/s] (zero for the 5-state filter).
  Eigen::Vector3d gyroDriftEstimate() const;
  /// Estimated horizontal accelerometer bias [m/s²] (zero for the 5-state filter).
  Eigen::Vector2d accelBiasEstimate() const;
  Eigen::Vector2d velocity() const;  ///< V̂_N, V̂_E [m/s]
  int extendedUpdates() const;       ///< completed turns used by the extended observation

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace nf::est
