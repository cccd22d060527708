#pragma once
// Campaign design from a noise model (docs/design.md): for each algorithm over a grid of rotation
// rates and fine-alignment durations, the true heading σ of the covariance analysis
// (docs/theory.md §7), the shortest duration meeting a target, the best rate, and the noise source
// that limits it (the closed-form budget, §3). `nfbench design` and the desktop app's Analysis tab
// both call designCampaign, so the two cannot disagree.
#include <atomic>
#include <functional>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "nf/bench/heading_prior.h"
#include "nf/estimation/algorithm.h"
#include "nf/estimation/parameters.h"

namespace nf::bench {

struct DesignGridOptions {
  std::vector<double> rates_deg_s{1, 2, 3, 5, 7.5, 10, 15, 20, 30, 45};
  double max_fine_s = 900.0;
  double step_s = 60.0;
  /// Coarse alignment before each fine alignment [s] (the plan's durations.coarse_s default): its
  /// predicted σ is the fine filter's heading prior (bench::fineHeadingPrior).
  double coarse_s = 60.0;
  int threads = 2;
  /// Called from the worker threads after each analysis (done of total).
  std::function<void(int done, int total)> progress;
  /// Set by another thread to stop between analyses; designCampaign then returns what it has,
  /// with `cancelled` set.
  const std::atomic<bool>* cancel = nullptr;
};

struct DesignCell {
  est::Algorithm algorithm = est::Algorithm::kFixed;
  double rate_deg_s = 0.0;  ///< 0 for the algorithms that do not rotate continuously
  double fine_s = 0.0;
  double sigma_deg = 0.0;  ///< predicted true heading σ
  std::string limiting;    ///< bias, arw, rrw or markov: the largest line of the closed-form budget
  HeadingPrior prior;      ///< the fine filter's heading prior for this algorithm and rate
  /// False when the σ adds nothing to the prior, exceeds kMaxFoundHeadingSigmaDeg, or starts from
  /// a coarse alignment without heading information; `reason` says which, in words.
  bool north_findable = true;
  std::string reason;
};

struct DesignRecommendation {
  est::Algorithm algorithm = est::Algorithm::kFixed;
  std::optional<DesignCell> meets;  ///< shortest duration meeting the target (at the best rate there), findable
  DesignCell best;                  ///< smallest σ over the findable cells, or over all when none is
  bool north_findable = true;       ///< some cell of the grid finds north
  std::string reason;               ///< when none does: why, for the grid's longest duration
};

struct CampaignDesign {
  std::vector<DesignCell> grid;                       ///< in a fixed order: algorithm, rate, duration
  std::vector<DesignRecommendation> recommendations;  ///< one per algorithm, est::kAllAlgorithms order
  bool cancelled = false;
};

/// The grid for `model` (its site latitude and schedule.filter_dt are used; the schedule's duration,
/// rate and flip are set per cell). Throws std::invalid_argument on an empty rate list or a
/// non-positive step, duration, target or thread count.
CampaignDesign designCampaign(const est::Parameters& model, double target_deg, const DesignGridOptions& options);

/// A measured gyro's noise terms in datasheet units, 0 where the fit did not resolve the term.
/// A measured term the gyro model cannot do without, named as the fit file names it ("arw",
/// "markov_tau", "tau_min_s"), so a caller says where it belongs without reading the message.
class MissingTermError : public std::invalid_argument {
 public:
  MissingTermError(std::string term, const std::string& why)
      : std::invalid_argument(term + ": " + why), term_(std::move(term)) {}
  const std::string& term() const noexcept { return term_; }

 private:
  std::string term_;
};

struct MeasuredGyroTerms {
  double arw_deg_rt_h = 0.0;
  double rrw_deg_h_rt_h = 0.0;
  double markov_sigma_deg_h = 0.0;
  double markov_tau_s = 0.0;
  double bias_instability_deg_h = 0.0;
  double curve_minimum_tau_s = 0.0;  ///< τ of the Allan curve's minimum, where B is read
};

/// The gyro model the filters and the simulator use, from measured terms: ARW and RRW as measured;
/// a fitted Gauss–Markov term as is, otherwise the bias instability as the Gauss–Markov process
/// with the same Allan-deviation peak at the curve's minimum (IEEE 952's flicker floor 0.664 B
/// against the first-order Gauss–Markov peak 0.6185 σ at τ = 1.89 τ_m). The turn-on bias is
/// `base`'s. Throws MissingTermError naming the term when ARW is not resolved, or when the
/// bias instability is given without the curve minimum's τ, or σ_GM without τ_m.
est::GyroErrorModel gyroModelFromMeasuredTerms(const MeasuredGyroTerms& terms, const est::GyroErrorModel& base);

}  // namespace nf::bench
