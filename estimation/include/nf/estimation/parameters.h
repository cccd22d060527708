#pragma once
#include <string>

#include <Eigen/Core>
// Sensor, site, filter and schedule parameters, all SI. The defaults are the reconstructed
// reference set of docs/theory.md (Table 1R, §7.3); parsing from files lives outside estimation/.

namespace nf::est {

/// Stochastic error model of one gyro axis (all three axes share it, independently).
/// docs/theory.md §2.1: ε = ε_b + ε_r + ε_m + w_g.
struct GyroErrorModel {
  double bias_sigma = 0.0;    ///< random-constant turn-on bias σ_b [rad/s]
  double arw = 0.0;           ///< angle random walk N [rad/sqrt(s)] (white rate PSD N²)
  double rrw = 0.0;           ///< rate random walk K [rad/s^1.5] (driving PSD K²)
  double markov_sigma = 0.0;  ///< Gauss-Markov stationary σ_GM [rad/s]
  double markov_tau = 60.0;   ///< Gauss-Markov correlation time τ [s]

  /// Driving-noise PSD q_m = 2 σ_GM² / τ [rad²/s³].
  double markovDrivingPsd() const { return 2.0 * markov_sigma * markov_sigma / markov_tau; }
};

/// Accelerometer error model of one axis: random constant plus white noise (§2.2).
struct AccelErrorModel {
  double bias_sigma = 0.0;  ///< random-constant bias σ_∇ [m/s²]
  double vrw = 0.0;         ///< velocity random walk, white PSD VRW² [m/s/sqrt(s)]
};

struct ImuErrorModel {
  GyroErrorModel gyro;
  AccelErrorModel accel;
};

/// Throws std::invalid_argument ("<who>: gyro.arw must be finite and >= 0, got -1") for the first
/// noise level that is negative or not finite, and for a non-positive Markov τ when the Markov
/// process is on. Shared by every consumer of an error model, so all refuse the same inputs.
void validateErrorModel(const ImuErrorModel& model, const std::string& who);

struct Site {
  double latitude = 0.0;  ///< geodetic latitude [rad]
  double height = 0.0;    ///< height above the ellipsoid [m]
};

/// Filter tuning: initial covariance and measurement noise (§7.3).
struct FilterTuning {
  double init_level_sigma = 0.0;    ///< φ_N, φ_E prior σ [rad]
  double init_heading_sigma = 0.0;  ///< φ_D prior σ [rad]
  /// Whoever runs the coarse alignment before the filter (the bench's trial, design and covariance
  /// commands) replaces init_heading_sigma with the coarse alignment's predicted σ (§8.1) unless
  /// this is false: a parameter file that gives the prior explicitly.
  bool heading_prior_from_coarse = true;
  double init_velocity_sigma = 0.0;  ///< δV prior σ [m/s]
  double velocity_meas_sigma = 0.0;  ///< zero-velocity measurement σ per filter step [m/s]
  /// Exact (19-state) extended observation: encoder/numerical noise as a fraction of N (§6.3).
  double ext_exact_noise_fraction = 0.05;
};

/// Alignment schedule and table motion (§4.3, §7.2).
struct AlignmentSchedule {
  double duration = 600.0;      ///< fine-alignment length T [s]
  double filter_dt = 0.04;      ///< Kalman step [s] (25 Hz)
  double rotation_rate = 0.0;   ///< continuous rotation rate ω0 [rad/s]
  double flip_time = 300.0;     ///< two-position: start of the 180° turn T1 [s]
  double flip_duration = 18.0;  ///< two-position: duration of the turn [s]
  /// How long the gyros' rate random walk has been running when fine alignment starts [s]: the
  /// IMU's time since power-on. The walk starts at zero at power-on, so at fine start each axis
  /// carries K²·age of variance on top of the turn-on bias; it is the ε_r prior of the filter and
  /// of the truth model alike (docs/theory.md §7.3). 0: the walk starts with fine alignment.
  double gyro_rrw_age = 0.0;
};

/// The IMU's mounting on the table as the lab knows it (measured, not simulated): the filters
/// compensate these (docs/theory.md §6.6). The simulator's truth is separate (SimulationConfig),
/// so a mounting measured wrongly can be studied.
struct Mounting {
  /// r: the accelerometers' origin from the table axis point, body frame [m]
  Eigen::Vector3d lever_arm = Eigen::Vector3d::Zero();
  /// μ: small rotation vector of the body from the table frame, C_b^table = exp([μ×]) [rad]
  Eigen::Vector3d misalignment = Eigen::Vector3d::Zero();
};

struct Parameters {
  ImuErrorModel imu;
  Site site;
  FilterTuning tuning;
  AlignmentSchedule schedule;
  Mounting mounting;  ///< zero: the IMU sits on the axis, aligned (no compensation)

  /// docs/theory.md Table 1R and §7.3: the reconstructed reference set.
  static Parameters reference();
};

}  // namespace nf::est
