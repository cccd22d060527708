#pragma once
// Closed-loop Monte-Carlo trial shared by the unit and slow suites (docs/theory.md §13.2): random
// table heading, tilt N(0, 0.5°) per axis, sensor errors drawn from the model, the filter started
// at the truth perturbed by a draw from its own P0, fine alignment over schedule.duration.
#include <cmath>
#include <cstdint>
#include <vector>

#include "nf/core/units.h"
#include "nf/estimation/alignment_filter.h"
#include "nf/estimation/imu_simulator.h"
#include "nf/estimation/rotation.h"
#include "nf/estimation/statistics.h"

namespace nf::est::testing {

struct TrialOutcome {
  double heading_error = 0.0;                                  ///< wrap(ψ̂0 − ψ0) [rad]
  double heading_sigma = 0.0;                                  ///< filter-reported [rad]
  Eigen::Vector3d drift_error = Eigen::Vector3d::Zero();       ///< estimated − true total drift [rad/s]
  Eigen::Vector2d accel_bias_error = Eigen::Vector2d::Zero();  ///< estimated − true x, y accel bias [m/s²]
};

/// `true_lever_arm`: where the simulated accelerometers sit off the table axis (body frame, m);
/// what the filter compensates is params.mounting. The draws do not depend on it, so runs of one
/// seed with different lever arms share every random number (a paired comparison).
inline TrialOutcome runTrial(Algorithm algorithm, const Parameters& params, std::uint64_t seed,
                             const AlignmentFilterOptions& options = {},
                             const Eigen::Vector3d& true_lever_arm = Eigen::Vector3d::Zero()) {
  NormalRng rng(seed ^ 0x9E3779B97F4A7C15ull);
  SimulationConfig cfg;
  cfg.site = params.site;
  cfg.errors = params.imu;
  cfg.motion = alignmentMotion(algorithm, params.schedule);
  cfg.sample_rate = 100.0;
  cfg.table_heading = 2.0 * units::kPi * rng.uniform() - units::kPi;
  cfg.table_pitch = units::degToRad(0.5) * rng.normal();
  cfg.table_roll = units::degToRad(0.5) * rng.normal();
  cfg.lever_arm = true_lever_arm;
  ImuSimulator sim(cfg, seed);

  const auto& tuning = params.tuning;
  const Eigen::Vector3d phi0(tuning.init_level_sigma * rng.normal(), tuning.init_level_sigma * rng.normal(),
                             tuning.init_heading_sigma * rng.normal());
  // Ĉ = (I − [φ×]) C to first order (§1.4); exp keeps it a rotation.
  const Eigen::Matrix3d c_hat = dcmFromRotationVector(-phi0) * sim.bodyToNav();
  AlignmentFilter filter(algorithm, params, c_hat, 0.0, cfg.motion.angle(0.0), options);
  const auto samples = static_cast<long>(std::llround(params.schedule.duration * cfg.sample_rate));
  for (long k = 0; k < samples; ++k) filter.addSample(sim.next());

  TrialOutcome out;
  out.heading_error = wrapPi(filter.tableHeading() - sim.trueTableHeading());
  out.heading_sigma = filter.headingSigma();
  const TrueSensorErrors& e = sim.sensorErrors();
  out.drift_error = filter.gyroDriftEstimate() - (e.gyro_bias + e.gyro_rrw + e.gyro_markov);
  out.accel_bias_error = filter.accelBiasEstimate() - e.accel_bias.head<2>();
  return out;
}

struct MonteCarloSummary {
  int runs = 0;
  double rms = 0.0;                                     ///< RMS heading error [rad]
  double mean_sigma = 0.0;                              ///< mean reported σ [rad]
  Interval band;                                        ///< χ² interval of the RMS [rad] at the requested confidence
  Eigen::Vector3d drift_rms = Eigen::Vector3d::Zero();  ///< RMS total-drift error per axis [rad/s]
  Eigen::Vector2d accel_bias_rms = Eigen::Vector2d::Zero();  ///< RMS x, y accel-bias error [m/s²]
};

inline MonteCarloSummary runMonteCarlo(Algorithm algorithm, const Parameters& params, int runs,
                                       std::uint64_t first_seed, double confidence = 0.95,
                                       const AlignmentFilterOptions& options = {},
                                       const Eigen::Vector3d& true_lever_arm = Eigen::Vector3d::Zero()) {
  MonteCarloSummary s;
  s.runs = runs;
  double sum_sq = 0.0, sum_sigma = 0.0;
  Eigen::Vector3d drift_sq = Eigen::Vector3d::Zero();
  Eigen::Vector2d accel_sq = Eigen::Vector2d::Zero();
  for (int i = 0; i < runs; ++i) {
    const TrialOutcome o =
        runTrial(algorithm, params, first_seed + static_cast<std::uint64_t>(i), options, true_lever_arm);
    sum_sq += o.heading_error * o.heading_error;
    sum_sigma += o.heading_sigma;
    drift_sq += o.drift_error.cwiseAbs2();
    accel_sq += o.accel_bias_error.cwiseAbs2();
  }
  s.accel_bias_rms = (accel_sq / runs).cwiseSqrt();
  s.drift_rms = (drift_sq / runs).cwiseSqrt();
  s.rms = std::sqrt(sum_sq / runs);
  s.mean_sigma = sum_sigma / runs;
  const Interval f = rmsConfidenceFactors(runs, confidence);
  s.band = {s.rms * f.lo, s.rms * f.hi};
  return s;
}

}  // namespace nf::est::testing
