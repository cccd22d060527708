#pragma once
// Closed-form azimuth error budget of gyrocompassing (docs/theory.md §3, Appendix A and B).
//
// Averaging model (§3.2): a fine alignment of length T uses the mean east drift, so the azimuth
// error is φ_D ≈ θ_E(T) / (T Ω cos L) with θ_E(t) = ∫_0^t ε_E dt. Each gyro noise source gives
// the variance P_θθ(T) of that integral for three table schedules:
//   * static        — one east gyro, table at rest (App. A, §3.3);
//   * rotating      — level table turning at a constant ω0; x and y gyros iid (App. B, §3.4);
//   * two-position  — east projection flips sign at T/2 (§3.5, averaging view, not the filter).
// The accelerometer term tan L ∇_E / g of §3.1 is reported on its own line and is NOT part of
// the total, so the total is the gyro RSS that Table 2R quotes.
//
// All inputs and outputs are SI: rates in rad/s, times in s, angles in rad. See
// docs/error-budget.md for the formulas and the reference numbers.
#include <string>
#include <vector>

#include "nf/estimation/parameters.h"

namespace nf::est {

/// Variances P_θθ(T) [rad²] of the equivalent-east-gyro integral, one closed form per source and
/// schedule. `duration` T [s] > 0; `rotation_rate` ω0 [rad/s] may be 0 (then the rotating forms
/// equal the static ones); `tau` [s] > 0. Evaluated without cancellation as ω0 T → 0 and as
/// T/τ → 0 (only the rotating Markov drive loses digits when both go to 0 together).
namespace budget {

// Static, App. A.
double staticBiasVariance(double bias_sigma, double duration);  ///< σ_b² T²  [P8]
double staticArwVariance(double arw, double duration);          ///< N² T  [A1–A3]
double staticRrwVariance(double rrw, double duration);          ///< K² T³/3  [A8]
/// (q_m τ²/2)(2T − 3τ + 4τ e^{−T/τ} − τ e^{−2T/τ})  [A14, drive part]; q_m = driving PSD.
double staticMarkovDriveVariance(double driving_psd, double tau, double duration);
/// P_m0 τ² (1 − e^{−T/τ})²  [A14, initial-value part]; P_m0 = initial variance of ε_m.
double staticMarkovInitVariance(double initial_variance, double tau, double duration);

// Continuous rotation at ω0, App. B (exact forms, T need not be a whole number of turns).
double rotatingBiasVariance(double bias_sigma, double rotation_rate, double duration);  ///< σ_b²(2 − 2cos ω0T)/ω0²
double rotatingArwVariance(double arw, double rotation_rate, double duration);          ///< N² T  [B3]
double rotatingRrwVariance(double rrw, double rotation_rate, double duration);  ///< (2K²/ω0²)(T − sin ω0T/ω0)  [B7]
/// Drive part of [B14]: q_m τ²/(2D²)[2TD − 3τ − τe^{−2T/τ} + τ³ω0²(1 − e^{−2T/τ})
///                       + 4τ e^{−T/τ} cos ω0T − 4τ²ω0 e^{−T/τ} sin ω0T],  D = 1 + τ²ω0².
double rotatingMarkovDriveVariance(double driving_psd, double tau, double rotation_rate, double duration);
/// Initial-value part of [B14]: P_m0 τ²/D (1 + e^{−2T/τ} − 2e^{−T/τ} cos ω0T).
double rotatingMarkovInitVariance(double initial_variance, double tau, double rotation_rate, double duration);

// Two-position, flip of the east projection at T/2 (§3.5). h = T/2, a = e^{−h/τ}.
double twoPositionBiasVariance(double bias_sigma, double duration);  ///< 0: the bias cancels
double twoPositionArwVariance(double arw, double duration);          ///< N² T
double twoPositionRrwVariance(double rrw, double duration);          ///< K² T³/12
/// (q_m τ/2)[4τh − 4τ²(1 − a) − 2τ²(1 − a)² − τ²(1 − a)⁴]
double twoPositionMarkovDriveVariance(double driving_psd, double tau, double duration);
/// P_m0 τ² (1 − a)⁴
double twoPositionMarkovInitVariance(double initial_variance, double tau, double duration);

/// σ_φD = sqrt(P_θθ) / (T Ω cos L) [rad]  (§3.2). Throws std::invalid_argument if cos L ≤ 0.
double azimuthSigma(double integral_variance, double duration, double latitude);

}  // namespace budget

/// One source's 1-σ azimuth error [rad] under each schedule.
struct BudgetLine {
  std::string source;               ///< bias, arw, rrw, markov_drive, markov_init, markov, total, accel
  double static_sigma = 0.0;        ///< table at rest [rad]
  double rotating_sigma = 0.0;      ///< continuous rotation at ω0 [rad]
  double two_position_sigma = 0.0;  ///< 180° flip at T/2, averaging view [rad]
};

/// The budget of one gyro/accelerometer model at one site, duration and rotation rate.
struct ErrorBudget {
  BudgetLine bias;
  BudgetLine arw;
  BudgetLine rrw;
  BudgetLine markov_drive;  ///< Gauss-Markov driving noise q_m = 2σ_GM²/τ
  BudgetLine markov_init;   ///< Gauss-Markov initial value, P_m0 = σ_GM² (stationary start)
  BudgetLine markov;        ///< RSS of markov_drive and markov_init
  BudgetLine total;         ///< RSS of bias, arw, rrw, markov (gyro only; accel excluded)
  BudgetLine accel;         ///< tan L ∇_E / g (§3.1); rotation/flip average ∇_E like a gyro bias

  /// Report order: bias, arw, rrw, markov, total, markov_drive, markov_init, accel.
  std::vector<BudgetLine> lines() const;
};

/// The closed-form budget. `latitude` [rad] with cos L > 0, `duration` T [s] > 0,
/// `rotation_rate` ω0 [rad/s] (sign irrelevant; 0 makes the rotating column static).
/// g is the normal gravity at the site. Throws std::invalid_argument on out-of-domain inputs
/// (non-finite values, T ≤ 0, |L| ≥ 90°, τ ≤ 0, negative noise magnitudes).
ErrorBudget azimuthErrorBudget(const ImuErrorModel& imu, const Site& site, double duration, double rotation_rate);

/// Same, with duration and rotation rate from `params.schedule`.
ErrorBudget azimuthErrorBudget(const Parameters& params);

}  // namespace nf::est
