#pragma once
// One static gyro axis with the features real recordings show and the error model of §2 does not
// have: flicker rate noise (bias instability), the output's band-limiting filter, a spectral
// line, heavy spikes and angle quantization. For testing the Allan noise-term fit against known
// generating parameters. SI throughout (rad/s, rad, s, Hz).
#include <cstdint>
#include <vector>

namespace nf::est {

struct GyroRecordConfig {
  double sample_rate_hz = 100.0;
  double duration_s = 3600.0;
  double arw = 0.0;               ///< N [rad/√s]
  double bias_instability = 0.0;  ///< B [rad/s]: flicker with AVAR floor (2 ln 2/π) B²
  double rrw = 0.0;               ///< K [rad/s^1.5]
  double markov_sigma = 0.0;      ///< σ_GM [rad/s]
  double markov_tau_s = 60.0;
  double lowpass_hz = 0.0;         ///< first-order low-pass cut-off on the output (0: none)
  double line_amplitude = 0.0;     ///< sinusoid amplitude [rad/s]
  double line_hz = 0.0;            ///< sinusoid frequency
  double spike_probability = 0.0;  ///< per sample
  double spike_amplitude = 0.0;    ///< |spike| is uniform in [1, 2] × this [rad/s]
  double angle_lsb = 0.0;          ///< output angle quantum q [rad] (Q = q/√12); 0: none
};

struct GyroRecord {
  std::vector<double> rate;  ///< [rad/s], mean rate over each sample interval
  std::int64_t spikes = 0;   ///< spikes injected
};

/// Flicker is a sum of unit-ratio Gauss–Markov processes, two per decade of correlation time from
/// 1/(2π·rate) to 10× the duration, each of variance (B²/π) ln √10: their one-sided PSD sum is
/// h₋₁/f with h₋₁ = B²/π inside that band (gyro_record.cpp). Deterministic for a seed.
GyroRecord simulateGyroRecord(const GyroRecordConfig& config, std::uint64_t seed);

}  // namespace nf::est
