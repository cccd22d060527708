#pragma once
// Covariance of overlapping Allan-variance estimates at several cluster sizes, for a Gaussian noise
// model (docs/allan.md "How intervals and χ² are computed"). Units follow the input: coefficients of
// σ²(τ) in input units², the covariance of σ̂² in input units⁴.
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "nf/estimation/allan.h"

namespace nf::est::allan {

/// The §12.3 model, as coefficients of σ²(τ): c_Q τ⁻² + c_N τ⁻¹ + c_B + c_K τ + c_R τ² +
/// c_GM g(τ; τ_m). A rate ramp is deterministic and adds no variance of its own, but its cross term
/// with the noise does: R² Σ_l n(l) C(l)/(K1 K2), R² = 2 c_R (allan_covariance.cpp).
struct AvarModel {
  double c_q = 0.0;
  double c_n = 0.0;
  double c_b = 0.0;
  double c_k = 0.0;
  double c_r = 0.0;  ///< rate ramp, R²/2
  double c_gm = 0.0;
  double tau_m = 1.0;  ///< [s], used only when c_gm > 0
};

/// Cov(σ̂²(τ_i), σ̂²(τ_j)) of the overlapping estimator (the `deviation` of allan.h, OADEV) over
/// one record of `num_samples` samples at the points' sample interval τ_i/m_i. Exact for a Gaussian
/// process with stationary second differences: σ̂² is a quadratic form of the phase, so the
/// covariance is 2 Σ_l n(l) C_ij(l)² / (4 m_i² m_j² τ0⁴ K_i K_j), with C_ij(l) the covariance of
/// second differences l samples apart, from each noise's generalized covariance of the phase
/// (white rate −c_N|t|/2, RRW c_K|t|³/4, flicker c_B t² ln|t| / (4 ln 2), Gauss–Markov
/// −c_GM τ_m (|t| + τ_m e^{−|t|/τ_m}), quantization c_Q/3 at lag 0). The sum over l is exact for
/// short clusters and Gauss–Legendre on its smooth pieces otherwise (relative error < 1e-4).
/// Throws std::invalid_argument on a point without m ≥ 1 or terms ≥ 1, or num_samples too small.
Eigen::MatrixXd avarCovariance(const std::vector<Point>& curve, std::int64_t num_samples, const AvarModel& model);

}  // namespace nf::est::allan
