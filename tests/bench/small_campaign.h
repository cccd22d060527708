#pragma once
// The small campaign of the runner's, the session's and the several-units tests
// (test_campaign_runner.cpp, test_campaign_session.cpp, test_multi_unit.cpp): two azimuths, one
// repeat, seconds long, at speed max.
#include <string>
#include <vector>

#include "nf/bench/campaign_plan.h"
#include "nf/estimation/algorithm.h"

namespace nf::bench::testing {

/// Azimuths 0 and 90 deg, one repeat of each of `algorithms`, a 1 s settle, an 18 s coarse
/// alignment (one turn at 20 deg/s), a 20 s fine alignment, the flip at 10 s taking up to 5 s, the
/// table's zero mark at 30 deg, speed max; with its defaults filled in as a plan file has them.
inline CampaignPlan smallPlan(const std::string& name, std::vector<est::Algorithm> algorithms, int max_attempts) {
  CampaignPlan p;
  p.name = name;
  p.azimuths_deg = {0.0, 90.0};
  p.repeats = 1;
  p.algorithms = std::move(algorithms);
  p.durations.settle_s = 1.0;
  p.durations.coarse_s = 18.0;
  p.durations.fine_s = 20.0;
  p.rotation_rate_deg_s = 20.0;
  p.two_position.flip_time_s = 10.0;
  p.two_position.flip_duration_s = 5.0;
  p.max_attempts = max_attempts;
  p.bench.table_heading_deg = 30.0;
  p.devices.simulation.speed = 0.0;
  return campaignPlanFromJson(campaignPlanToJson(p));
}

}  // namespace nf::bench::testing
