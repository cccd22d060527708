#include "nf/estimation/gyro_record.h"

#include <cmath>
#include <stdexcept>

#include "nf/core/units.h"
#include "nf/estimation/imu_simulator.h"

namespace nf::est {

// Flicker: Σ_j x_j with x_j first-order Gauss–Markov of variance c and correlation time τ_j on a
// log grid of ratio r. One-sided PSD of one process: 4cτ/(1 + (2πfτ)²); summed over the grid
// ≈ (4c/ln r)∫dτ/(1 + (2πfτ)²) = c/(f ln r). So c = h₋₁ ln r gives S(f) = h₋₁/f, and the AVAR
// floor 2 ln 2 h₋₁ equals (2 ln 2/π) B² for h₋₁ = B²/π. Two per decade keeps the ripple of the
// Allan floor at a few per cent (the AVAR kernel spans more than a decade of frequency).
GyroRecord simulateGyroRecord(const GyroRecordConfig& c, std::uint64_t seed) {
  if (!(c.sample_rate_hz > 0.0) || !(c.duration_s > 0.0) || !std::isfinite(c.sample_rate_hz * c.duration_s))
    throw std::invalid_argument("simulateGyroRecord: sample_rate_hz and duration_s must be finite and > 0");
  if (c.arw < 0 || c.bias_instability < 0 || c.rrw < 0 || c.markov_sigma < 0 || c.lowpass_hz < 0 ||
      c.line_amplitude < 0 || c.spike_probability < 0 || c.spike_probability > 1 || c.spike_amplitude < 0 ||
      c.angle_lsb < 0 || !(c.markov_tau_s > 0))
    throw std::invalid_argument("simulateGyroRecord: a noise parameter is negative or out of range");
  const double dt = 1.0 / c.sample_rate_hz;
  const auto n = static_cast<std::int64_t>(std::llround(c.duration_s * c.sample_rate_hz));
  NormalRng rng(seed);

  const double ratio = std::sqrt(10.0);
  std::vector<double> fl_a, fl_step, fl_x;
  if (c.bias_instability > 0.0) {
    const double var = c.bias_instability * c.bias_instability / units::kPi * std::log(ratio);
    for (double tau = dt / (2.0 * units::kPi); tau < 10.0 * c.duration_s; tau *= ratio) {
      const double a = std::exp(-dt / tau);
      fl_a.push_back(a);
      fl_step.push_back(std::sqrt(var * (1.0 - a * a)));
      fl_x.push_back(std::sqrt(var) * rng.normal());
    }
  }
  const double gm_a = std::exp(-dt / c.markov_tau_s);
  const double gm_step = c.markov_sigma * std::sqrt(1.0 - gm_a * gm_a);
  double gm = c.markov_sigma * rng.normal();
  const double lp_a = c.lowpass_hz > 0.0 ? std::exp(-2.0 * units::kPi * c.lowpass_hz * dt) : 0.0;
  const double phase = 2.0 * units::kPi * rng.uniform();

  GyroRecord out;
  out.rate.resize(static_cast<std::size_t>(n));
  double rrw = 0.0, filtered = 0.0, angle = 0.0, quantized_prev = 0.0;
  for (std::int64_t k = 0; k < n; ++k) {
    double y = c.arw / std::sqrt(dt) * rng.normal();
    rrw += c.rrw * std::sqrt(dt) * rng.normal();
    y += rrw;
    gm = gm_a * gm + gm_step * rng.normal();
    y += gm;
    for (std::size_t j = 0; j < fl_x.size(); ++j) {
      fl_x[j] = fl_a[j] * fl_x[j] + fl_step[j] * rng.normal();
      y += fl_x[j];
    }
    if (c.line_amplitude > 0.0) {
      // Mean of A sin(2πft + φ) over the sample, so that the line is exact at any f.
      const double w = 2.0 * units::kPi * c.line_hz;
      const double t0 = static_cast<double>(k) * dt;
      y += w > 0.0 ? c.line_amplitude * (std::cos(w * t0 + phase) - std::cos(w * (t0 + dt) + phase)) / (w * dt)
                   : c.line_amplitude * std::sin(phase);
    }
    filtered = k == 0 || lp_a == 0.0 ? y : lp_a * filtered + (1.0 - lp_a) * y;
    double v = filtered;
    if (c.spike_probability > 0.0 && rng.uniform() < c.spike_probability) {
      v += (rng.uniform() < 0.5 ? -1.0 : 1.0) * c.spike_amplitude * (1.0 + rng.uniform());
      ++out.spikes;
    }
    if (c.angle_lsb > 0.0) {
      angle += v * dt;
      const double q = c.angle_lsb * std::round(angle / c.angle_lsb);
      v = (q - quantized_prev) / dt;
      quantized_prev = q;
    }
    out.rate[static_cast<std::size_t>(k)] = v;
  }
  return out;
}

}  // namespace nf::est
