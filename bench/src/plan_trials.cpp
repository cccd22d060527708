// planTrials: the order of a campaign's trials (campaign_plan.h documents each rule).
#include <algorithm>
#include <vector>

#include "nf/bench/campaign_plan.h"
#include "nf/estimation/imu_simulator.h"

namespace nf::bench {

namespace {

// Fisher-Yates with our own generator: std::shuffle's use of the engine is implementation-defined,
// so it would give different campaigns on different standard libraries.
void shuffleIndices(std::vector<int>& v, est::NormalRng& rng) {
  for (std::size_t i = v.size(); i > 1; --i) {
    auto j = static_cast<std::size_t>(rng.uniform() * static_cast<double>(i));
    j = std::min(j, i - 1);
    std::swap(v[i - 1], v[j]);
  }
}

}  // namespace

std::vector<TrialSpec> planTrials(const CampaignPlan& plan) {
  const int n_az = static_cast<int>(plan.azimuths_deg.size());
  const int n_alg = static_cast<int>(plan.algorithms.size());
  std::vector<TrialSpec> trials;
  trials.reserve(static_cast<std::size_t>(n_az) * static_cast<std::size_t>(n_alg) *
                 static_cast<std::size_t>(std::max(plan.repeats, 0)));
  const auto add = [&](int repeat, int az, int alg) {
    TrialSpec t;
    t.index = static_cast<int>(trials.size());
    t.azimuth_index = az;
    t.azimuth_deg = plan.azimuths_deg[static_cast<std::size_t>(az)];
    t.algorithm = plan.algorithms[static_cast<std::size_t>(alg)];
    t.repeat = repeat;
    trials.push_back(t);
  };
  if (n_az == 0 || n_alg == 0) return trials;

  switch (plan.order.mode) {
    case OrderMode::kInterleaved:
      for (int r = 0; r < plan.repeats; ++r) {
        for (int a = 0; a < n_az; ++a) {
          const int k = (r + a) % n_alg;
          for (int j = 0; j < n_alg; ++j) add(r, a, (j + k) % n_alg);
        }
      }
      break;
    case OrderMode::kShuffled: {
      est::NormalRng rng(plan.order.seed);
      for (int r = 0; r < plan.repeats; ++r) {
        std::vector<int> az(static_cast<std::size_t>(n_az));
        for (int a = 0; a < n_az; ++a) az[static_cast<std::size_t>(a)] = a;
        shuffleIndices(az, rng);
        for (int a : az) {
          std::vector<int> alg(static_cast<std::size_t>(n_alg));
          for (int j = 0; j < n_alg; ++j) alg[static_cast<std::size_t>(j)] = j;
          shuffleIndices(alg, rng);
          for (int j : alg) add(r, a, j);
        }
      }
      break;
    }
    case OrderMode::kSequential:
      for (int j = 0; j < n_alg; ++j) {
        for (int r = 0; r < plan.repeats; ++r) {
          for (int a = 0; a < n_az; ++a) add(r, a, j);
        }
      }
      break;
  }
  return trials;
}

}  // namespace nf::bench
