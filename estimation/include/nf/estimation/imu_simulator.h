#pragma once
// Seeded, deterministic IMU simulator: an IMU on a turntable at a fixed site (docs/theory.md §2.4).
// Truth increments are the exact integrals over each sample of the body rate and specific force
// (Earth rate and gravity seen through the table's motion); the stochastic sensor errors of §2.1
// and §2.2 are added with their exact discretisation. Same seed and config => bit-identical output
// on the same platform (the normal deviates come from our own generator, not <random>'s
// implementation-defined distributions).
#include <cstddef>
#include <cstdint>

#include <Eigen/Core>

#include "nf/estimation/imu_sample.h"
#include "nf/estimation/parameters.h"
#include "nf/estimation/table_motion.h"

namespace nf::est {

/// Deterministic N(0,1) source: xoshiro256** + Marsaglia polar method, seeded by splitmix64.
class NormalRng {
 public:
  explicit NormalRng(std::uint64_t seed);
  double normal();
  double uniform();  ///< in [0, 1)
 private:
  std::uint64_t next();
  std::uint64_t s_[4];
  bool has_spare_ = false;
  double spare_ = 0.0;
};

struct SimulationConfig {
  Site site;
  ImuErrorModel errors;  ///< the truth error model; zero => error-free data
  TableMotion motion;
  double sample_rate = 100.0;  ///< IMU output rate [Hz]
  /// Attitude of the turntable-zero frame r in NED: C_r^n = Rz(heading) Ry(pitch) Rx(roll) [rad].
  double table_heading = 0.0;
  double table_pitch = 0.0;
  double table_roll = 0.0;
  /// Small rotation vector of the IMU body from the table frame (C_b^table = exp([μ×])); zero
  /// means the IMU z axis is the table axis (docs/theory.md §6.5 misalignment hazard).
  Eigen::Vector3d mounting_misalignment = Eigen::Vector3d::Zero();
  /// r: the accelerometers' origin from the table axis point, body frame [m]. While the table
  /// turns they sense ω̇ × r + ω × (ω × r) on top of f (docs/theory.md §6.6).
  Eigen::Vector3d lever_arm = Eigen::Vector3d::Zero();
};

/// The true sensor error components at the current time (body frame, SI), for tests and
/// filter-consistency checks.
struct TrueSensorErrors {
  Eigen::Vector3d gyro_bias = Eigen::Vector3d::Zero();    ///< ε_b [rad/s]
  Eigen::Vector3d gyro_rrw = Eigen::Vector3d::Zero();     ///< ε_r [rad/s]
  Eigen::Vector3d gyro_markov = Eigen::Vector3d::Zero();  ///< ε_m [rad/s]
  Eigen::Vector3d accel_bias = Eigen::Vector3d::Zero();   ///< ∇_b [m/s²]
};

/// The table's true angle at one instant, for a table driven from outside the simulator.
struct AnglePoint {
  double t = 0.0;      ///< [s]
  double alpha = 0.0;  ///< [rad], unwrapped
};

class ImuSimulator {
 public:
  ImuSimulator(const SimulationConfig& config, std::uint64_t seed);

  /// The next sample over (t_k, t_k + 1/rate]; seq counts from 0, t of the first sample is 1/rate.
  ImuSample next();
  /// The next sample when the table is driven from outside (a physical table model rather than
  /// config().motion): `knots` covers the sample's interval in increasing time, the first knot at
  /// or before its start, the last at its end (t = (seq+1)/rate); α is taken linear between knots.
  ImuSample nextDriven(const AnglePoint* knots, std::size_t count);

  double time() const { return t_; }
  /// The encoder angle after the last sample (config().motion's, or the last driven knot's).
  double tableAngle() const { return last_alpha_; }
  const SimulationConfig& config() const { return config_; }
  /// C_r^n: the true attitude of the table-zero frame (constant: the table base is Earth-fixed).
  Eigen::Matrix3d tableToNav() const;
  /// True C_b^n at the current time (after the last sample).
  Eigen::Matrix3d bodyToNav() const;
  /// True heading of the table zero (the north-finding answer) [rad].
  double trueTableHeading() const { return config_.table_heading; }
  const TrueSensorErrors& sensorErrors() const { return errors_; }

 private:
  SimulationConfig config_;
  NormalRng rng_;
  double t_ = 0.0;
  std::uint64_t seq_ = 0;
  double last_alpha_ = 0.0;
  double last_rate_ = 0.0;  ///< α̇ at the end of the last sample (the lever arm's tangential term)
  TrueSensorErrors errors_;
  // Implementation state (precomputed constants) is private to the .cpp.
  Eigen::Matrix3d c_r_n_;
  Eigen::Matrix3d c_b_table_;
  Eigen::Vector3d omega_ie_n_;
  Eigen::Vector3d f_n_;
  /// Truth + errors for one sample, given ∫cos α dt and ∫sin α dt over it.
  /// `int_rate_sq` = ∫α̇² dt over the sample and `end_rate` = α̇ at its end, for the lever arm.
  ImuSample finishSample(double t1, double dt, double int_cos, double int_sin, double delta_alpha, double alpha1,
                         double int_rate_sq, double end_rate);
  // The truth increments need only these: the table axis u in body coordinates and the body
  // vectors at α = 0 split along u (parallel part, perpendicular part, u × v), docs/theory.md §2.4.
  Eigen::Vector3d table_axis_b_;
  Eigen::Vector3d omega_par_b_, omega_perp_b_, omega_cross_b_;
  Eigen::Vector3d f_par_b_, f_perp_b_, f_cross_b_;
  // Per-step noise scale factors at the nominal interval 1/rate.
  double markov_a_ = 0.0;     ///< exp(−Δt/τ)
  double markov_step_ = 0.0;  ///< σ_GM sqrt(1 − a²)
  double rrw_step_ = 0.0;     ///< K sqrt(Δt)
  double arw_step_ = 0.0;     ///< N sqrt(Δt)
  double vrw_step_ = 0.0;     ///< VRW sqrt(Δt)
};

}  // namespace nf::est
