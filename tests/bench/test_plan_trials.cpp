// The plan's trial order (docs/campaign-plan.md "order"): interleaved blocks rotating the
// algorithms and balanced per azimuth and repeat, sequential, seeded shuffles, and the degenerate
// single-algorithm and single-azimuth plans; every design complete.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <map>
#include <set>
#include <string>
#include <tuple>
#include <vector>

#include "nf/bench/campaign_plan.h"
#include "nf/bench/plan_file.h"
#include "plan_json.h"

namespace nf::bench {
namespace {

using est::Algorithm;
using nlohmann::json;
using testing::minimal;

const std::string kExamples = NF_EXAMPLES_DIR;

// --- trial order -----------------------------------------------------------------------------

CampaignPlan paperPlan(OrderMode mode, std::uint64_t seed = 1) {
  CampaignPlan plan = loadCampaignPlan(kExamples + "/paper-campaign.json");
  plan.order.mode = mode;
  plan.order.seed = seed;
  return plan;
}

// Every (repeat, azimuth, algorithm) exactly once, indices 0..n-1 in order, fields consistent.
void expectCompleteDesign(const CampaignPlan& plan, const std::vector<TrialSpec>& trials) {
  ASSERT_EQ(trials.size(), plan.azimuths_deg.size() * plan.algorithms.size() * static_cast<std::size_t>(plan.repeats));
  std::set<std::tuple<int, int, Algorithm>> seen;
  for (std::size_t i = 0; i < trials.size(); ++i) {
    const TrialSpec& t = trials[i];
    EXPECT_EQ(t.index, static_cast<int>(i));
    EXPECT_EQ(t.azimuth_deg, plan.azimuths_deg[static_cast<std::size_t>(t.azimuth_index)]);
    EXPECT_TRUE(seen.insert({t.repeat, t.azimuth_index, t.algorithm}).second) << "duplicate trial " << i;
  }
}

TEST(PlanTrials, InterleavedBlocksRotateTheAlgorithmOrder) {
  const CampaignPlan plan = paperPlan(OrderMode::kInterleaved);
  const auto trials = planTrials(plan);
  expectCompleteDesign(plan, trials);
  const int n_alg = 4;
  const int n_az = 6;
  for (std::size_t b = 0; b < trials.size() / n_alg; ++b) {
    const int r = static_cast<int>(b) / n_az;
    const int a = static_cast<int>(b) % n_az;
    for (int j = 0; j < n_alg; ++j) {
      const TrialSpec& t = trials[b * n_alg + static_cast<std::size_t>(j)];
      EXPECT_EQ(t.repeat, r);
      EXPECT_EQ(t.azimuth_index, a);  // one move per block
      EXPECT_EQ(t.algorithm, plan.algorithms[static_cast<std::size_t>((j + r + a) % n_alg)]) << "block " << b;
    }
  }
  // Spelled out: repeat 0 azimuth 1 starts with two-position, repeat 1 azimuth 0 too.
  EXPECT_EQ(trials[4].algorithm, Algorithm::kTwoPosition);
  EXPECT_EQ(trials[24].algorithm, Algorithm::kTwoPosition);
}

TEST(PlanTrials, InterleavedIsBalancedPerAzimuthAndPerRepeat) {
  for (int repeats : {1, 4, 5, 7}) {
    CampaignPlan plan = paperPlan(OrderMode::kInterleaved);
    plan.repeats = repeats;
    const auto trials = planTrials(plan);
    // count[azimuth][algorithm][position within block]
    std::map<std::tuple<int, Algorithm, int>, int> per_azimuth;
    std::map<std::tuple<int, Algorithm, int>, int> per_repeat;
    for (const TrialSpec& t : trials) {
      const int pos = t.index % 4;
      ++per_azimuth[{t.azimuth_index, t.algorithm, pos}];
      ++per_repeat[{t.repeat, t.algorithm, pos}];
    }
    for (int a = 0; a < 6; ++a) {
      for (int pos = 0; pos < 4; ++pos) {
        int lo = 1 << 30, hi = 0;
        for (Algorithm alg : plan.algorithms) {
          const int c = per_azimuth[{a, alg, pos}];
          lo = std::min(lo, c);
          hi = std::max(hi, c);
        }
        EXPECT_LE(hi - lo, 1) << "azimuth " << a << " position " << pos << " repeats " << repeats;
      }
    }
    for (int r = 0; r < repeats; ++r) {
      for (int pos = 0; pos < 4; ++pos) {
        int lo = 1 << 30, hi = 0;
        for (Algorithm alg : plan.algorithms) {
          const int c = per_repeat[{r, alg, pos}];
          lo = std::min(lo, c);
          hi = std::max(hi, c);
        }
        EXPECT_LE(hi - lo, 1) << "repeat " << r << " position " << pos;
      }
    }
  }
  // With 4 repeats at each azimuth every algorithm is first exactly once.
  CampaignPlan plan = paperPlan(OrderMode::kInterleaved);
  plan.repeats = 4;
  std::map<std::pair<int, Algorithm>, int> first;
  for (const TrialSpec& t : planTrials(plan)) {
    if (t.index % 4 == 0) ++first[{t.azimuth_index, t.algorithm}];
  }
  for (const auto& [key, count] : first) EXPECT_EQ(count, 1);
  EXPECT_EQ(first.size(), 24u);
}

TEST(PlanTrials, SequentialIsAlgorithmMajor) {
  const CampaignPlan plan = paperPlan(OrderMode::kSequential);
  const auto trials = planTrials(plan);
  expectCompleteDesign(plan, trials);
  for (const TrialSpec& t : trials) {
    const int per_alg = 6 * 5;
    EXPECT_EQ(t.algorithm, plan.algorithms[static_cast<std::size_t>(t.index / per_alg)]);
    EXPECT_EQ(t.repeat, (t.index % per_alg) / 6);
    EXPECT_EQ(t.azimuth_index, t.index % 6);
  }
}

TEST(PlanTrials, ShuffledIsSeededAndKeepsRepeatsAndBlocksTogether) {
  const CampaignPlan plan = paperPlan(OrderMode::kShuffled, 7);
  const auto a = planTrials(plan);
  expectCompleteDesign(plan, a);
  EXPECT_EQ(planTrials(plan), a);  // same seed, same campaign
  const auto b = planTrials(paperPlan(OrderMode::kShuffled, 8));
  EXPECT_NE(a, b);
  const auto interleaved = planTrials(paperPlan(OrderMode::kInterleaved));
  EXPECT_NE(a, interleaved);

  std::set<std::vector<Algorithm>> block_orders;
  std::set<std::vector<int>> azimuth_orders;
  for (std::size_t r = 0; r < 5; ++r) {
    std::vector<int> az_order;
    for (std::size_t blk = 0; blk < 6; ++blk) {
      std::vector<Algorithm> order;
      for (std::size_t j = 0; j < 4; ++j) {
        const TrialSpec& t = a[(r * 6 + blk) * 4 + j];
        EXPECT_EQ(t.repeat, static_cast<int>(r));                        // repeat-major: drift protection kept
        EXPECT_EQ(t.azimuth_index, a[(r * 6 + blk) * 4].azimuth_index);  // one move per block
        order.push_back(t.algorithm);
      }
      block_orders.insert(order);
      az_order.push_back(a[(r * 6 + blk) * 4].azimuth_index);
    }
    azimuth_orders.insert(az_order);
  }
  // 30 blocks drawn from 24 permutations: a working shuffle gives many distinct ones.
  EXPECT_GE(block_orders.size(), 10u);
  EXPECT_GE(azimuth_orders.size(), 3u);
}

TEST(PlanTrials, SingleAlgorithmAndSingleAzimuth) {
  json doc = minimal();
  doc["azimuths_deg"] = {45.0};
  doc["algorithms"] = {"continuous"};
  doc["repeats"] = 3;
  for (const char* mode : {"interleaved", "shuffled", "sequential"}) {
    doc["order"]["mode"] = mode;
    const auto trials = planTrials(campaignPlanFromJson(doc));
    ASSERT_EQ(trials.size(), 3u) << mode;
    for (int i = 0; i < 3; ++i) {
      EXPECT_EQ(trials[static_cast<std::size_t>(i)].repeat, i) << mode;
      EXPECT_EQ(trials[static_cast<std::size_t>(i)].azimuth_deg, 45.0);
    }
  }
}

}  // namespace
}  // namespace nf::bench
