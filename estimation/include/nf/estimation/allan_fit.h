#pragma once
// Noise-term fit of an Allan-variance curve (docs/theory.md §12.3, docs/allan.md): non-negative
// least squares of σ²(τ) = c_Q τ⁻² + c_N τ⁻¹ + c_B + c_K τ + c_R τ² [+ c_GM g(τ; τ_m)], either with
// independent points weighted by their EDF or by generalized least squares with the covariance of
// the overlapping estimates (allan_covariance.h); an optional first-order Gauss–Markov term with
// τ_m fixed or searched on a grid. Also the IEEE-952 graphical readings. Units follow the input
// (rad/s → N in rad/√s, B in rad/s, K in rad/s^1.5, R in rad/s², Q in rad, σ_GM in rad/s).
#include <cstdint>
#include <optional>
#include <string>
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
  /// Of the reported term intervals: linearised covariance of the coefficients, c ± z·s clipped at
  /// 0, mapped through the conversions; see allan_fit.cpp.
  double confidence = 0.683;
  /// Generalized least squares with the covariance of the overlapping estimates of the fitted model
  /// (recomputed from the model twice). false: the points are taken as independent, which for
  /// overlapping estimates at 10 per decade makes the intervals 2–3× too narrow and χ² ~0.2·dof;
  /// right only for non-overlapping or pooled independent points.
  bool correlated = false;
  /// Record length for the covariance (correlated); 0: inferred from the points (OADEV counts).
  std::int64_t num_samples = 0;
  int iterations = 4;  ///< re-solves with model weights after the first, data-weighted solve
  /// Floor on the relative σ of each point's σ² (sqrt(2/edf)): independent points: edf is capped at
  /// 2/floor², so a few short-τ points with huge EDF cannot decide the fit alone; correlated: an
  /// independent (floor·σ²)² is added to each point's variance (model error of the short-τ end).
  /// 0: none.
  double relative_sigma_floor = 0.0;
  /// Multiplies every coefficient's standard deviation before the intervals are formed (a Birge
  /// ratio sqrt(χ²/dof) chosen by the caller; fitNoiseModel widens by a model-error floor instead).
  double interval_scale = 1.0;
};

struct Term {
  bool fitted = false;  ///< term was part of the model (may still be 0 if the data reject it)
  /// false: the data do not support the term (fitNoiseModel's selection left it out); value and lo
  /// are 0 and hi is the one-sided upper bound at the confidence (ĉ + Φ⁻¹(c)·s: at 0.683 it lies
  /// below the two-sided interval's upper end, at 0.95 it uses 1.645, not 1.96).
  bool resolved = true;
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

/// The fit a user gets (nfbench allan --fit, the GUI): fitted τ range chosen from the data, GLS
/// with the covariance of the estimates, term subset chosen by a likelihood-ratio penalty, misfit
/// measured against χ² and the curve's band and acted on by demoting terms. docs/allan.md.
struct ModelFitOptions {
  /// The terms that may enter and the confidence, in (0.5, 1): two-sided for a resolved term's
  /// interval, one-sided for an unresolved term's upper bound. terms.gauss_markov = true requires the
  /// Gauss–Markov term in every candidate (the user knows there is one: --markov, --markov-tau).
  FitOptions terms;
  /// The Gauss–Markov term (τ_m searched, or terms.markov_tau_s) is among the candidates even when
  /// terms.gauss_markov is false, so that a bump is not reported as B or K.
  bool markov_candidate = true;
  /// Independent relative σ added to each point's σ² (FitOptions::relative_sigma_floor).
  double relative_sigma_floor = 0.0;
  /// A term enters only if it lowers the GLS χ² by more than this per parameter (a searched τ_m
  /// counts as one). 0: chiSquareQuantile(0.99, 1) = 6.63. Coefficients are one-sided, so for one
  /// term whose truth is 0 (half its draws clamped) the penalty χ²₁(1 − 2α) is a test at level α:
  /// 6.63 claims it in 0.5 % of records. A ramp is also tested against R = 0 with K free.
  double term_penalty = 0.0;
  /// Long-τ points with fewer clusters (samples / m) than this are left out.
  double min_clusters = 16.0;
  /// Misfit flag when χ² exceeds its (1 − misfit_p) quantile for the fit's dof.
  double misfit_p = 0.001;
  std::int64_t num_samples = 0;  ///< record length; 0: inferred from the points (OADEV counts)
};

struct ModelFit {
  NoiseFit fit;                       ///< terms of the chosen model resolved; other enabled terms not resolved
  std::size_t first = 0, last = 0;    ///< fitted points [first, last] of the curve
  double tau_lo = 0.0, tau_hi = 0.0;  ///< their τ [s]
  double reduced_chi_square = 0.0;    ///< χ²/dof of the chosen model (NaN when dof = 0)
  double misfit_threshold = 0.0;      ///< reduced χ² above which `misfit`
  bool misfit = false;
  /// sqrt(max(1, reduced χ²)) under a misfit, else 1: about the factor by which model_error widens
  /// the intervals.
  double interval_scale = 1.0;
  /// Under a misfit: relative σ of each point's σ² added as model error (independent per point) so
  /// that χ²/dof = 1; the intervals come from the covariance with it. 0 without a misfit.
  double model_error = 0.0;
  /// Points where the model leaves the curve's simultaneous band (each point's EDF interval at
  /// 1 − misfit_p/n); any makes a misfit.
  std::vector<std::size_t> outside_band;
  std::vector<std::string> demoted;  ///< terms the misfit or the curve's band made not resolved
  /// Resolved terms (B, K, markov_sigma, markov_tau) whose value, the chosen model's, lies outside
  /// their interval: the interval is conditional on the selection and allows for the partner the
  /// selection left out (docs/allan.md), while the model that follows the curve gives the term the
  /// partner's share.
  std::vector<std::string> value_outside_interval;
  /// The selection left a Gauss–Markov term out, but its χ² drop beats one term's price: the
  /// intervals of B, K and σ_GM allow for it (docs/allan.md).
  bool markov_not_ruled_out = false;
  /// Terms not resolved whose upper bound is exactly 0 (no value ≥ 0 makes the points as low as
  /// they are likely): said, since a bound of 0 reads as "absent".
  std::vector<std::string> zero_bound;
  bool record_too_short = false;      ///< no minimum inside the fitted range: RRW, ramp not resolved
  std::string short_tau_reason;       ///< why points were left out at short τ (empty: none)
  std::vector<std::string> warnings;  ///< one line each, for stderr and the GUI
};

ModelFit fitNoiseModel(const std::vector<Point>& curve, const ModelFitOptions& options = {});

/// Samples beyond k robust σ of their block median (blocks of 64 samples; σ = 1.4826 MAD of the
/// residuals). With replace, those samples become their block's median.
struct SpikeReport {
  std::int64_t count = 0;
  double robust_sigma = 0.0;  ///< input units
  double threshold = 0.0;     ///< k × robust_sigma
};
SpikeReport findSpikes(std::vector<double>& rate, double k_sigma, bool replace);
Readings graphicalReadings(const std::vector<Point>& curve);
/// σ(τ) of a fitted model, for plotting the fit over the data.
double modelDeviation(const NoiseFit& fit, double tau);

}  // namespace nf::est::allan
