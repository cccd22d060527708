#pragma once
// Encoder angle α(t) of the turntable for the three motion profiles (docs/theory.md §4.3).
// α is positive clockwise seen from above (positive yaw about the down axis).
#include <vector>

namespace nf::est {

/// kSampled: the motion a trial actually drove, as recorded angles (linear between them), so a
/// prediction can follow the real spin-up, flip and command latency instead of the ideal profile.
enum class TableProfile { kStatic, kTwoPosition, kContinuous, kSampled };

struct TableMotion {
  TableProfile profile = TableProfile::kStatic;
  double start_angle = 0.0;           ///< α at t = 0 [rad]
  double rotation_rate = 0.0;         ///< continuous: ω0 [rad/s]
  double flip_time = 300.0;           ///< two-position: T1 [s]
  double flip_duration = 18.0;        ///< two-position: 180° at constant rate π/flip_duration [s]
  std::vector<double> sample_times;   ///< sampled: increasing times [s]
  std::vector<double> sample_angles;  ///< sampled: α at those times [rad]; held constant outside

  static TableMotion fixed(double start_angle = 0.0);
  static TableMotion twoPosition(double flip_time, double flip_duration, double start_angle = 0.0);
  static TableMotion continuous(double rotation_rate, double start_angle = 0.0);
  /// Throws std::invalid_argument unless the times are finite and strictly increasing, with at
  /// least one sample, and the two vectors have the same length.
  static TableMotion sampled(std::vector<double> times, std::vector<double> angles);

  double angle(double t) const;  ///< α(t) [rad], not wrapped
  double rate(double t) const;   ///< α̇(t) [rad/s]
  /// Times in (t0, t1) where the rate changes (for splitting an integration interval).
  std::vector<double> breakpoints(double t0, double t1) const;
};

}  // namespace nf::est
