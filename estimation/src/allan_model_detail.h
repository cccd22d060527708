#pragma once

// The steps of fitNoiseModel (allan_model.cpp) and what they share. ModelSearch holds the fitted
// points, the candidate models and the comparison that chooses among them
// (allan_model_search.cpp); the chosen model's intervals (allan_model_intervals.cpp) and the
// bounds of what it left out (allan_model_bounds.cpp) read it.

#include <Eigen/Dense>

#include <array>
#include <cstddef>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "allan_fit_detail.h"
#include "nf/estimation/allan_fit.h"

namespace nf::est::allan::detail {

/// A term's name in warnings and in ModelFit's lists, by TermIndex.
inline constexpr const char* kTermName[kNumTerms] = {"quantization", "arw",       "bias_instability",
                                                     "rrw",          "rate_ramp", "markov_sigma"};

/// A candidate Markov term peaks (at 1.89 τ_m) well inside the fitted range: τ_m within
/// [3 τ_first, τ_last/3]. At the ends of the range it is an ARW (beyond its peak) or an RRW (below
/// it) with a bend, and would take those terms' place (a 20-Hz line's tail fitted as N = 0 and a
/// Markov term at τ_m = τ_first).
inline constexpr double kMarkovSpan = 3.0;

/// The GLS weighting by a covariance factor `l` (which must outlive the fit), with the Markov span.
inline Weighting weightingOf(const Eigen::MatrixXd& l) {
  Weighting w;
  w.chol_lower = &l;
  w.markov_span = kMarkovSpan;
  return w;
}

std::string formatNumber(double v);

/// The candidate models of one fit and the comparison that chooses among them. A model is a mask
/// over `allowed`: bit j holds the term allowed[j].
class ModelSearch {
 public:
  /// Throws std::invalid_argument for options no fit can use or too few points for any model.
  ModelSearch(std::vector<Point> fitted_points, std::int64_t num_samples, const ModelFitOptions& fit_options);

  const std::vector<Point> range;  ///< the fitted points
  const std::int64_t samples;
  const ModelFitOptions& options;
  const FitOptions& base;    ///< options.terms
  std::vector<int> allowed;  ///< the candidate terms (TermIndex), in mask-bit order
  bool search_tau = false;   ///< a Markov term's τ_m is searched (it costs a parameter)
  unsigned required = 0;     ///< the terms every candidate holds (a Markov term the user asked for)
  unsigned full = 0;         ///< every allowed term
  int np = 0;                ///< fitted points
  double penalty = 0.0;      ///< the selection's price of a parameter
  /// A term's bit, allowed.size() where it is not allowed.
  std::size_t bit_b = 0, bit_k = 0, bit_r = 0, bit_gm = 0;
  Eigen::MatrixXd chol;                ///< Σ of the comparison (the largest model's), lower factor
  std::vector<double> reference_avar;  ///< that model's σ² at each point
  /// The curve's band: the true σ² each point allows at 1 − p/n, low and high.
  std::vector<double> band_lo, allowed_avar;

  FitOptions optionsFor(unsigned mask) const;
  int paramsOf(unsigned mask) const;
  bool fitsPoints(unsigned mask) const { return np - paramsOf(mask) - 1 > 0; }
  /// Every term of the subset came out > 0 in its fit `f` (else it is a smaller subset's fit).
  bool allPositive(unsigned mask, const NoiseFit& f) const;
  double costOf(unsigned mask) const { return penalty * paramsOf(mask); }
  /// The model's GLS fit under the covariance factor `l`.
  NoiseFit fitUnder(unsigned mask, const Eigen::MatrixXd& l) const {
    return fitWith(range, optionsFor(mask), weightingOf(l));
  }
  /// Σ from a model: the stochastic terms of `f` and its ramp's cross term, its σ² for the floor.
  Eigen::MatrixXd factorOf(const NoiseFit& f, bool ramp_cross_term = true) const;
  /// The largest coefficient of term `t` alone (τ_m for a Markov term) that the curve's band
  /// allows at every fitted point.
  double curveAllows(int t, double tau_m) const;
  /// The fitted points outside the curve's band under `f`.
  std::vector<std::size_t> bandCheck(const NoiseFit& f) const;
  bool misfitOf(const NoiseFit& f, const std::vector<std::size_t>& outside) const;
  /// A candidate under the comparison's Σ, fitted once.
  const NoiseFit& fitAtChol(unsigned mask);
  /// The best candidate without the `excluded` terms, a ramp only where its nested test holds it.
  unsigned selectTested(unsigned excluded);
  /// Σ of a model's own fit: from the comparison's Σ, recomputed from the model's fit twice.
  Eigen::MatrixXd ownSigma(unsigned mask) const;
  /// The χ² drop from `null` to `alt` (null plus terms) under the null's own Σ.
  double nestedDrop(unsigned null, unsigned alt) const;
  /// The comparison's Σ with a model-error floor f·σ²_i on each point.
  Eigen::MatrixXd floored(double f) const;
  /// The floor that brings the model's χ²/dof to 1 (0 where it is ≤ 1).
  double modelErrorFor(unsigned mask) const;
  /// The search as a function of the points, for the conditional intervals: every candidate
  /// without the `left_out` terms, with its price and τ_m, under the comparison's Σ and band.
  SelectionRule selectionRule(unsigned left_out);
  /// How the comparison's Σ and the band move when the points move to σ̂² + u·v: computed as the
  /// constructor does at u = −h and +h, with its own at 0 (Σ is quadratic in the reference
  /// model's coefficients, which follow the points), as slopes and curvatures in u. Empty where a
  /// shifted point is not > 0.
  std::optional<MovingComparison> movingAlong(const Eigen::VectorXd& v, double h) const;

 private:
  unsigned select(unsigned excluded);
  bool rampSupported(unsigned mask, unsigned excluded) const;

  std::map<unsigned, NoiseFit> at_chol_;
  Eigen::MatrixXd sigma_base_;
  unsigned largest_ = 0;  ///< the reference model, whose Σ is the comparison's
  /// The reference model's Σ factor and σ² at `points`.
  void referenceOf(const std::vector<Point>& points, Eigen::MatrixXd& l, std::vector<double>& avar) const;
  /// The band of `points` from the reference model's σ² there and Σ's factor.
  void bandOf(const std::vector<Point>& points, const std::vector<double>& ref_avar, const Eigen::MatrixXd& l,
              std::vector<double>& lo, std::vector<double>& hi) const;
};

/// The model the selection chose and the covariance its numbers come from.
struct ChosenModel {
  unsigned best = 0;
  unsigned excluded = 0;  ///< the demoted terms
  bool misfit = false;
  Eigen::MatrixXd final_chol;
};

/// Which terms got their numbers conditional on the whole choice, and the bound of those left out.
struct ConditionalTerms {
  std::array<bool, kNumTerms> conditioned{};
  std::array<double, kNumTerms> bound{};
};

/// B, K and σ_GM, chosen or left out, conditional on the whole choice (nothing under a misfit).
ConditionalTerms conditionalIntervals(ModelSearch& s, const ChosenModel& c, ModelFit& out);
/// The other resolved terms: the model-averaged selective interval, and the partner rule of B and K.
void averagedIntervals(ModelSearch& s, const ChosenModel& c, const ConditionalTerms& done, ModelFit& out);
/// Every allowed term left out: not resolved, with its upper bound (at most what the curve allows).
void unresolvedBounds(ModelSearch& s, const ChosenModel& c, const ConditionalTerms& done,
                      const std::array<double, kNumTerms>& curve_bound, ModelFit& out);
/// A Markov bump the selection left out but the data do not rule out widens B, K and σ_GM.
void allowForBump(ModelSearch& s, const ChosenModel& c, ModelFit& out);
/// A resolved ramp's interval at the RRW the data allow.
void rampAtRrwBound(ModelSearch& s, const ChosenModel& c, ModelFit& out);

}  // namespace nf::est::allan::detail
