#pragma once
// A gyro-noise generator written apart from everything under estimation/ (shared by
// test_independent_noise and benchmarks/bench_allan_coverage): rate samples of white rate (ARW),
// flicker rate (bias instability, Kasdin & Walter 1992 fractional differencing, α = −1 of the rate,
// by FFT convolution), rate random walk and first-order Gauss–Markov. Its own random numbers
// (mt19937_64 and the polar method) so that nothing in it shares code with the fit it checks.
//
// Scaling, per unit of the rate y (any unit u; τ0 = 1/rate):
//   white      y = N/√τ0 · n                       AVAR N²/τ
//   flicker    y = h * (B n), h_0 = 1, h_k = h_{k−1}(k − ½)/k: the two-sided PSD of the sequence is
//              B² τ0 / |2 sin(π f τ0)|, one-sided ≈ B²/(π f), so AVAR → 2 ln 2 · B²/π (the §2.3 floor)
//   RRW        y_{k+1} = y_k + K √τ0 n             AVAR K² τ/3 (+ K² τ0²/(6τ), a white-like rest)
//   Markov     y_{k+1} = a y_k + σ √(1 − a²) n, a = e^{−τ0/τ_m}, y_0 ~ N(0, σ²)
#include <Eigen/Core>
#include <unsupported/Eigen/FFT>

#include <cmath>
#include <complex>
#include <cstdint>
#include <random>
#include <vector>

#include "nf/core/units.h"

namespace nf::testing {

struct NoiseSpec {
  double rate_hz = 100.0;
  double arw = 0.0;        ///< N [u·√s]
  double flicker_b = 0.0;  ///< B [u]
  double rrw = 0.0;        ///< K [u/√s]
  double gm_sigma = 0.0;   ///< σ_GM [u]
  double gm_tau_s = 1.0;   ///< τ_m [s]
  /// Q [u·s]: white angle noise of this σ per sample, so the rate carries its first difference
  /// over τ0 (white phase, the quantizer's textbook model): AVAR 3Q²/τ² at every τ = mτ0.
  double quantization = 0.0;
};

/// A spec in deg/h from datasheet units: N deg/√h, B deg/h, K deg/h/√h, σ_GM deg/h.
inline NoiseSpec datasheetSpec(double arw_deg_rt_h, double b_deg_h, double rrw_deg_h_rt_h, double gm_sigma_deg_h = 0.0,
                               double gm_tau_s = 1.0) {
  NoiseSpec s;
  s.arw = arw_deg_rt_h * 60.0;
  s.flicker_b = b_deg_h;
  s.rrw = rrw_deg_h_rt_h / 60.0;
  s.gm_sigma = gm_sigma_deg_h;
  s.gm_tau_s = gm_tau_s;
  return s;
}

class IndependentNormal {
 public:
  explicit IndependentNormal(std::uint64_t seed) : engine_(seed) {}
  double operator()() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    double u = 0.0, v = 0.0, s = 0.0;
    do {
      u = 2.0 * uniform() - 1.0;
      v = 2.0 * uniform() - 1.0;
      s = u * u + v * v;
    } while (s >= 1.0 || s == 0.0);
    const double f = std::sqrt(-2.0 * std::log(s) / s);
    spare_ = v * f;
    has_spare_ = true;
    return u * f;
  }

 private:
  double uniform() { return static_cast<double>(engine_() >> 11) * 0x1p-53; }
  std::mt19937_64 engine_;
  bool has_spare_ = false;
  double spare_ = 0.0;
};

/// Kasdin–Walter flicker of n samples with unit innovation variance: the first n outputs of the
/// linear convolution h * w, by FFT of length ≥ 2n (no wrap-around).
inline std::vector<double> kasdinFlicker(std::int64_t n, IndependentNormal& normal) {
  std::size_t size = 1;
  while (size < 2 * static_cast<std::size_t>(n)) size *= 2;
  std::vector<double> h(size, 0.0), w(size, 0.0);
  h[0] = 1.0;
  for (std::size_t k = 1; k < static_cast<std::size_t>(n); ++k)
    h[k] = h[k - 1] * (static_cast<double>(k) - 0.5) / static_cast<double>(k);
  for (std::size_t k = 0; k < static_cast<std::size_t>(n); ++k) w[k] = normal();
  Eigen::FFT<double> fft;
  std::vector<std::complex<double>> hf, wf;
  fft.fwd(hf, h);
  fft.fwd(wf, w);
  for (std::size_t k = 0; k < hf.size(); ++k) hf[k] *= wf[k];
  std::vector<double> x;
  fft.inv(x, hf);
  x.resize(static_cast<std::size_t>(n));
  return x;
}

inline std::vector<double> generateNoise(const NoiseSpec& spec, std::int64_t n, std::uint64_t seed) {
  IndependentNormal normal(seed);
  const double tau0 = 1.0 / spec.rate_hz;
  std::vector<double> y(static_cast<std::size_t>(n), 0.0);
  if (spec.flicker_b > 0.0) {
    const std::vector<double> f = kasdinFlicker(n, normal);
    for (std::size_t k = 0; k < y.size(); ++k) y[k] += spec.flicker_b * f[k];
  }
  const double white = spec.arw / std::sqrt(tau0);
  const double walk_step = spec.rrw * std::sqrt(tau0);
  const double a = std::exp(-tau0 / spec.gm_tau_s);
  const double gm_step = spec.gm_sigma * std::sqrt(1.0 - a * a);
  double walk = 0.0;
  double gm = spec.gm_sigma * normal();
  // Drawn only with a quantization, so that the records of a spec without one do not change.
  double angle_error = spec.quantization > 0.0 ? spec.quantization * normal() : 0.0;
  for (double& v : y) {
    if (white > 0.0) v += white * normal();
    if (walk_step > 0.0) {
      v += walk;
      walk += walk_step * normal();
    }
    if (spec.gm_sigma > 0.0) {
      v += gm;
      gm = a * gm + gm_step * normal();
    }
    if (spec.quantization > 0.0) {
      const double next = spec.quantization * normal();
      v += (next - angle_error) / tau0;
      angle_error = next;
    }
  }
  return y;
}

/// The closed-form AVAR of the spec at τ (continuous-time forms of §2.3, written here again).
inline double closedFormAvar(const NoiseSpec& spec, double tau) {
  const double ln2 = std::log(2.0);
  double s2 = spec.arw * spec.arw / tau + 2.0 * ln2 / nf::units::kPi * spec.flicker_b * spec.flicker_b +
              spec.rrw * spec.rrw * tau / 3.0 + 3.0 * spec.quantization * spec.quantization / (tau * tau);
  if (spec.gm_sigma > 0.0) {
    const double tm = spec.gm_tau_s;
    s2 += 2.0 * spec.gm_sigma * spec.gm_sigma * tm / tau *
          (1.0 - tm / (2.0 * tau) * (3.0 - 4.0 * std::exp(-tau / tm) + std::exp(-2.0 * tau / tm)));
  }
  return s2;
}

}  // namespace nf::testing
