#pragma once
// The fine filter's initial heading σ and the verdict on what a fine alignment can claim
// (docs/theory.md §8.1, docs/design.md "When north cannot be found"). The prior is the coarse
// alignment's own predicted σ for the gyro, site, coarse duration and table motion, so a result
// never restates an assumed heading; the trial, `nfbench design`, `nfbench covariance` and the
// desktop app's Design page all take it from here.
#include <string>

#include "nf/estimation/algorithm.h"
#include "nf/estimation/parameters.h"

namespace nf::bench {

struct HeadingPrior {
  double coarse_sigma = 0.0;  ///< the coarse alignment's predicted heading σ [rad]
  double sigma = 0.0;         ///< the fine filter's initial heading σ [rad]
  bool from_coarse = true;    ///< false: the parameters gave the σ explicitly (filter.init_heading_sigma_deg)
  bool no_information = false;  ///< coarse_sigma ≥ π/√3: capped there; the linearised fine filter is not to be trusted
  bool coarse_rotating = false;  ///< the coarse alignment runs while the table turns
  double coarse_s = 0.0;         ///< the coarse duration it was computed for [s]
};

/// Whether the bench runs a trial's coarse alignment while the table turns: rotating algorithms
/// with at least three turns in the coarse window (fewer alias badly; docs/bench.md "One trial").
bool coarseWhileRotating(bool algorithm_rotates, double coarse_s, double rotation_rate);

/// The prior for a fine alignment after `coarse_s` of coarse alignment (at rest, or turning at
/// `rotation_rate` [rad/s] when the bench would), with the rate random walk `rrw_age_s` old at the
/// coarse start. Unless params.tuning.heading_prior_from_coarse is false, the σ is the coarse
/// prediction capped at est::noHeadingInformationSigma().
HeadingPrior fineHeadingPrior(const est::Parameters& params, bool algorithm_rotates, double coarse_s,
                              double rotation_rate, double rrw_age_s = 0.0);
HeadingPrior fineHeadingPrior(const est::Parameters& params, est::Algorithm algorithm, double coarse_s,
                              double rotation_rate, double rrw_age_s = 0.0);

/// A result within this fraction of its prior adds nothing to it; beyond kMaxFoundHeadingSigmaDeg
/// a heading is not north found.
inline constexpr double kPriorGainRatio = 0.9;
inline constexpr double kMaxFoundHeadingSigmaDeg = 30.0;

struct NorthVerdict {
  bool findable = true;
  std::string reason;  ///< one sentence when not findable, empty otherwise
};

/// The verdict on a predicted true heading σ [rad] after `fine_s` of fine alignment from `prior`.
NorthVerdict northVerdict(double sigma, const HeadingPrior& prior, double fine_s);

}  // namespace nf::bench
