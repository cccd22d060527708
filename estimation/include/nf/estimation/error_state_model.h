#pragma once
// The stationary SINS error-state model (docs/theory.md §4.2, §5, §6.3): named state blocks,
// continuous-time F, G, Q at a given attitude, the initial covariance, and Van Loan
// discretisation. Dynamic-size matrices: this is the reference model used by the covariance
// analysis and by the tests of the real-time filter (which has its own fixed-size fast path).
#include <Eigen/Core>

#include "nf/estimation/parameters.h"
#include "nf/estimation/rotation.h"

namespace nf::est {

/// Offsets of the state blocks. Full state X (16) = [φ_N φ_E φ_D | δV_N δV_E | ∇_x ∇_y |
/// ε_b(3) | ε_r(3) | ε_m(3)]; the exact extended-observation form appends S(3), the integral of
/// the total gyro error since the start of the current table turn. The 5-state model is [φ | δV].
namespace state {
inline constexpr int kAttitude = 0;       // φ: phi-angle attitude error, nav frame [rad]
inline constexpr int kVelocity = 3;       // δV_N, δV_E [m/s]
inline constexpr int kAccelBias = 5;      // ∇_x, ∇_y, body [m/s²]
inline constexpr int kGyroBias = 7;       // ε_b, body [rad/s]
inline constexpr int kGyroRrw = 10;       // ε_r, body [rad/s]
inline constexpr int kGyroMarkov = 13;    // ε_m, body [rad/s]
inline constexpr int kGyroIntegral = 16;  // S, body [rad]
inline constexpr int kNav = 5;
inline constexpr int kFull = 16;
inline constexpr int kExact = 19;
}  // namespace state

/// Process-noise vector W = [w_ax w_ay | w_g(3) | w_r(3) | w_m(3)] (11), §4.2 [P17].
namespace noise {
inline constexpr int kAccelWhite = 0;
inline constexpr int kGyroWhite = 2;
inline constexpr int kGyroRrw = 5;
inline constexpr int kGyroMarkov = 8;
inline constexpr int kCount = 11;
}  // namespace noise

enum class ErrorModel {
  kNav5,     ///< [φ, δV]: the fixed-position filter of Eq 50 (no sensor states)
  kFull16,   ///< the 16-state model
  kExact19,  ///< 16 states + S for the exact extended observation (§6.3)
};

int stateCount(ErrorModel model);

/// Which error sources are switched on (for per-source budgets, §7.4: variances add up).
struct ErrorSources {
  bool initial_attitude = true;
  bool initial_velocity = true;
  bool accel_bias = true;
  bool accel_white = true;
  bool gyro_bias = true;
  bool gyro_white = true;
  bool gyro_rrw = true;
  bool markov_drive = true;
  bool markov_initial = true;
  bool measurement_noise = true;
  static ErrorSources all() { return {}; }
  static ErrorSources none();
};

struct ContinuousModel {
  Eigen::MatrixXd f;  ///< n × n
  Eigen::MatrixXd g;  ///< n × 11
  Eigen::MatrixXd q;  ///< 11 × 11 PSD diag (two-sided)
};

/// F, G, Q at attitude c_b_n (use the mid-interval attitude), stationary at a known site.
ContinuousModel continuousModel(ErrorModel model, const Parameters& params, const Eigen::Matrix3d& c_b_n,
                                const ErrorSources& sources = ErrorSources::all());

/// P0 of §7.3, restricted to the enabled sources.
Eigen::MatrixXd initialCovariance(ErrorModel model, const Parameters& params,
                                  const ErrorSources& sources = ErrorSources::all());

struct DiscreteModel {
  Eigen::MatrixXd phi;
  Eigen::MatrixXd q_d;
};

/// Exact discretisation over dt (Van Loan, §7.1): Φ = expm(F dt), Q_d = ∫ Φ(s) G Q G^T Φ(s)^T ds.
DiscreteModel discretizeVanLoan(const ContinuousModel& model, double dt);

/// Row vector mapping φ to the heading error of a frame with yaw ψ and pitch θ (§1.4):
/// δψ = −φ_D − tanθ (φ_N cosψ + φ_E sinψ).
Eigen::RowVector3d headingErrorRow(double yaw, double pitch);

/// Φ or Q_d discretised at table angle 0 (C_b^n = C_r^n), turned to table angle alpha
/// (C_b^n = C_r^n R_z(alpha)): Tᵀ m T with T = diag(I₅, R₂, R, R, R[, R]) on the body-vector
/// states, R = R_z(alpha), R₂ its x-y block. Exact, not an approximation: alpha enters F and G Q Gᵀ
/// only through C_b^n, and each sensor block's noise is the same on every axis, so F(alpha) =
/// Tᵀ F(0) T and G Q Gᵀ(alpha) = Tᵀ G Q Gᵀ(0) T (docs/theory.md §7.1). Works for any of the three
/// models (by m's size) and for fixed-size or dynamic matrices.
template <typename Mat>
Mat rotatedToTableAngle(const Mat& m, double alpha) {
  using namespace state;
  Mat out = m;
  if (m.rows() <= kNav) return out;  // the navigation states are in the nav frame already
  const Eigen::Matrix3d r = rotZ(alpha);
  const Eigen::Matrix2d r2 = r.topLeftCorner<2, 2>();
  out.template middleRows<2>(kAccelBias) = (r2.transpose() * out.template middleRows<2>(kAccelBias)).eval();
  out.template middleCols<2>(kAccelBias) = (out.template middleCols<2>(kAccelBias) * r2).eval();
  for (int block : {kGyroBias, kGyroRrw, kGyroMarkov, kGyroIntegral}) {
    if (block + 3 > m.rows()) break;
    out.template middleRows<3>(block) = (r.transpose() * out.template middleRows<3>(block)).eval();
    out.template middleCols<3>(block) = (out.template middleCols<3>(block) * r).eval();
  }
  return out;
}

}  // namespace nf::est
