#pragma once
// Covariance analysis of the alignment filters (docs/theory.md §7): each filter's own Riccati
// recursion (what it reports), and its true error covariance against the full truth model
// (§7.4: augmented truth/filter vector, truth = 19 states with the exact per-turn gyro
// integral), which exposes filters that ignore error sources (the 5-state fixed filter).
#include <limits>
#include <optional>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "nf/estimation/algorithm.h"
#include "nf/estimation/error_state_model.h"
#include "nf/estimation/parameters.h"
#include "nf/estimation/table_motion.h"

namespace nf::est {

/// Filter designs analysed. The four algorithms map to kFixed5, kTwoPosition, kContinuous and
/// kContinuousExtPaper; kFixed16 and kContinuousExtExact are the reference variants of §13.1.
enum class FilterVariant {
  kFixed5,              ///< fixed position, 5 states [P50]
  kFixed16,             ///< fixed position, 16 states (consistent, but stuck at the drift floor)
  kTwoPosition,         ///< 16 states, 180° turn at schedule.flip_time
  kContinuous,          ///< 16 states, continuous rotation, zero-velocity updates only
  kContinuousExtPaper,  ///< + per-turn extended observation, paper form (16 states, R = N²/T_c)
  kContinuousExtExact,  ///< + extended observation, exact form (19 states with S)
};

FilterVariant filterVariantOf(Algorithm algorithm);
std::string_view filterVariantName(FilterVariant variant);
ErrorModel filterErrorModel(FilterVariant variant);

struct CovarianceOptions {
  /// Attitude of the table-zero frame (heading does not matter for isotropic sensor errors).
  double table_heading = 0.0;
  double table_pitch = 0.0;
  double table_roll = 0.0;
  /// Error sources present in the truth (the filter is always tuned for all of them).
  ErrorSources truth_sources = ErrorSources::all();
  /// Times [s] at which to report, each rounded to the nearest filter step; must be ≤ duration.
  std::vector<double> report_times;
  /// The table motion over fine alignment (time from its start); default: the variant's ideal
  /// profile from params.schedule. A trial's prediction passes the motion it actually drove.
  std::optional<TableMotion> motion;
};

struct CovariancePoint {
  double time = 0.0;                  ///< [s]
  double filter_heading_sigma = 0.0;  ///< what the filter reports, 1σ [rad]
  double true_heading_sigma = 0.0;    ///< actual 1σ error against the truth model [rad]
  /// 1σ of the total drift estimate ε_b+ε_r+ε_m per body axis [rad/s] (NaN for the 5-state filter).
  Eigen::Vector3d filter_drift_sigma = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  Eigen::Vector3d true_drift_sigma = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
};

/// Runs the schedule of params.schedule (duration, filter_dt, flip, rotation rate) with
/// zero-velocity updates every step and, for the ext variants, an extended update at the end of
/// every full turn. Exact (Van Loan) discretisation at the mid-interval attitude.
std::vector<CovariancePoint> analyzeCovariance(FilterVariant variant, const Parameters& params,
                                               const CovarianceOptions& options);

}  // namespace nf::est
