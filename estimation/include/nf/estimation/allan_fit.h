#pragma once
// Noise-term fit of an Allan-variance curve (docs/theory.md §12.3): weighted non-negative least
// squares of σ²(τ) = c_Q τ⁻² + c_N τ⁻¹ + c_B + c_K τ + c_R τ² [+ c_GM g(τ; τ_m)], weights from each
// point's EDF, iterated with the current model; an optional first-order Gauss–Markov term with τ_m
// fixed or searched on a grid. Also the IEEE-952 graphical readings. Units follow the input
// (rad/s → N in rad/√s, B in rad/s, K in rad/s^1.5, R in rad/s², Q in rad, σ_GM in rad/s).
#include <optional>
#include <vector>

#include "nf/estimation/allan.h"

namespace nf::est::allan {

struct FitOptions {
  bool quantization = true;
  bool white_rate = true;              ///< ARW N
  bool bias_instability = true;        ///< B (flat floor)
  bool rate_random_walk = true;        ///< K
  bool rate_ramp = true;               ///< R
  bool gauss_markov = false;           ///< add σ_GM, τ_m
  std::optional<double> markov_tau_s;  ///< fixed τ_m; searched on a log grid when empty
  /// Of the reported term intervals: linearised covariance of the coefficients (τ points taken as
  /// independent, hence somewhat optimistic for overlapping estimates), c ± z·s clipped at 0,
  /// mapped through the conversions; see allan_fit.cpp.
  double confidence = 0.683;
  int iterations = 4;  ///< re-solves with model weights after the first, data-weighted solve
};

struct Term {
  bool fitted = false;  ///< term was part of the model (may still be 0 if the data reject it)
  double value = 0.0;
  double lo = 0.0;
  double hi = 0.0;
};

struct NoiseFit {
  Term quantization;        ///< Q
  Term white_rate;          ///< N
  Term bias_instability;    ///< B = sqrt(c_B π / (2 ln 2))
  Term rate_random_walk;    ///< K = sqrt(3 c_K)
  Term rate_ramp;           ///< R = sqrt(2 c_R)
  Term markov_sigma;        ///< σ_GM
  Term markov_tau;          ///< τ_m [s]
  double chi_square = 0.0;  ///< weighted residual sum of squares at the solution
  int dof = 0;              ///< points − fitted coefficients
};

/// Graphical readings (IEEE Std 952 Annex C).
struct Readings {
  std::optional<double> arw_at_1s;         ///< −½-slope line through the curve, read at τ = 1 s
  std::optional<double> rrw_at_3s;         ///< +½-slope line read at τ = 3 s
  std::optional<double> bias_instability;  ///< σ_min / 0.664
  double tau_min = 0.0;                    ///< τ of σ_min [s]
};

NoiseFit fitNoiseTerms(const std::vector<Point>& curve, const FitOptions& options = {});
Readings graphicalReadings(const std::vector<Point>& curve);
/// σ(τ) of a fitted model, for plotting the fit over the data.
double modelDeviation(const NoiseFit& fit, double tau);

}  // namespace nf::est::allan
