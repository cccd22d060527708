#pragma once
// Private to bench/: the runner's cache of the trials' predicted heading sigma. The covariance
// analysis behind a prediction costs far more than a trial's bookkeeping, and in a simulated
// campaign most trials drive the same motion at the same age, so they share one analysis.
#include <map>
#include <vector>

#include "nf/bench/trial_procedure.h"
#include "nf/estimation/algorithm.h"

namespace nf::bench::run_detail {

class PredictionCache {
 public:
  /// The trial's own prediction [rad] (its motion as driven, its random walk's age). Trials that
  /// drove the same motion at the same age share one covariance analysis: in a simulated campaign
  /// that is one per algorithm and move length; on real hardware each trial gets its own.
  double predicted(const TrialSettings& settings, const TrialResult& result);

 private:
  // What a trial's prediction depends on beyond the plan: the algorithm, the random walk's age at
  // fine start (to 0.1 s: K² × 0.1 s is far below what a report shows) and the motion as driven.
  struct Key {
    est::Algorithm algorithm;
    long long age_ds;  ///< age at fine start [0.1 s]
    bool operator<(const Key& o) const;
  };
  struct Cached {
    std::vector<double> profile;  ///< fine-alignment table angle every kMotionStepS
    double sigma = 0.0;
  };
  std::map<Key, std::vector<Cached>> cached_;
};

}  // namespace nf::bench::run_detail
