// The plan's devices.simulation.timing: read, written back, converted to SI for the rig, and every
// impossible model refused in one line that names its field.
#include <gtest/gtest.h>

#include <string>

#include "nf/bench/campaign_plan.h"
#include "nf/bench/device_factory.h"
#include "nf/bench/report.h"

namespace nf::bench {
namespace {

using nlohmann::json;

json withTiming(const json& timing) {
  return json{{"name", "t"}, {"azimuths_deg", {0.0}}, {"devices", {{"simulation", {{"timing", timing}}}}}};
}

std::string errorOf(const json& doc) {
  try {
    campaignPlanFromJson(doc, "p.json");
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "(accepted)";
}

TEST(SimTimingPlan, EveryFieldRoundTripsAndReachesTheRigInSi) {
  const json timing = {
      {"latch", false},
      {"modbus",
       {{"request_mean_ms", 12.0},
        {"request_jitter_ms", 3.0},
        {"response_mean_ms", 8.0},
        {"response_jitter_ms", 2.0},
        {"spike_probability", 0.01},
        {"spike_ms", 40.0},
        {"rtu_baud", 19200}}},
      {"imu_clock", {{"offset_ppm", 50.0}, {"drift_ppm_h", -2.5}}},
      {"can", {{"latency_ms", 0.5}, {"jitter_ms", 1.5}, {"burst_period_s", 2.0}, {"burst_samples", 5}}}};
  const CampaignPlan plan = campaignPlanFromJson(withTiming(timing));
  EXPECT_EQ(campaignPlanToJson(plan)["devices"]["simulation"]["timing"], timing);
  EXPECT_EQ(campaignPlanFromJson(campaignPlanToJson(plan)), plan);
  CampaignPlan other = plan;
  other.devices.simulation.timing.can_jitter_ms = 1.0;
  EXPECT_FALSE(other == plan);

  const hal::sim::SimTimingConfig si = simulatedTiming(plan.devices.simulation.timing);
  EXPECT_FALSE(si.latch);
  EXPECT_DOUBLE_EQ(si.request.mean_s, 0.012);
  EXPECT_DOUBLE_EQ(si.response.jitter_s, 0.002);
  EXPECT_DOUBLE_EQ(si.spike_s, 0.040);
  EXPECT_EQ(si.rtu_baud, 19200);
  EXPECT_DOUBLE_EQ(si.imu_clock_drift_ppm_h, -2.5);
  EXPECT_DOUBLE_EQ(si.can_latency_s, 0.0005);
  EXPECT_EQ(si.burst_samples, 5u);
  EXPECT_NO_THROW(si.validate(0.1));  // what the plan accepts, the world accepts
  // A plan without the section is the ideal lab, and writes none.
  const CampaignPlan ideal = campaignPlanFromJson(withTiming(json::object()));
  EXPECT_FALSE(simulatedTiming(ideal.devices.simulation.timing).enabled());
  EXPECT_FALSE(campaignPlanToJson(ideal)["devices"]["simulation"].contains("timing"));
}

TEST(SimTimingPlan, ImpossibleModelsGetOneLineNamingTheField) {
  const std::string at = "p.json: campaign.devices.simulation.timing.";
  EXPECT_EQ(errorOf(withTiming({{"modbus", {{"request_mean_ms", -1.0}}}})),
            at + "modbus.request_mean_ms: -1 is outside [0, 250]");
  EXPECT_EQ(errorOf(withTiming({{"modbus", {{"response_jitter_ms", 150.0}}}})),
            at +
                "modbus.response_jitter_ms: 150 is outside [0, 100) ms: a jitter is never negative and stays below the "
                "bench's shortest poll period");
  EXPECT_EQ(errorOf(withTiming({{"can", {{"jitter_ms", 100.0}}}})),
            at + "can.jitter_ms: 100 is outside [0, 100) ms: a jitter is never negative and stays below the bench's "
                 "shortest poll period");
  EXPECT_EQ(errorOf(withTiming({{"imu_clock", {{"offset_ppm", 1200.0}}}})),
            at + "imu_clock.offset_ppm: 1200 is outside [-1000, 1000]");
  EXPECT_EQ(errorOf(withTiming({{"imu_clock", {{"drift_ppm_h", -1e4}}}})),
            at + "imu_clock.drift_ppm_h: -10000 is outside [-1000, 1000]");
  EXPECT_EQ(errorOf(withTiming({{"modbus", {{"rtu_baud", 300}}}})),
            at + "modbus.rtu_baud: 300 is neither 0 (TCP) nor in [1200, 1000000]");
  EXPECT_EQ(errorOf(withTiming({{"latch", "no"}})), at + "latch: must be true or false, got \"no\"");
  EXPECT_EQ(errorOf(withTiming({{"can", {{"burst_samples", 4}}}})),
            at + "can.burst_samples: bursts need both burst_period_s > 0 and burst_samples > 0");
  EXPECT_EQ(errorOf(withTiming({{"can", {{"burst_samples", 80}, {"burst_period_s", 5.0}}}})),
            at + "can.burst_samples: 80 samples hold 0.8 s, more than 0.5 s or than burst_period_s 5");
  EXPECT_EQ(errorOf(withTiming({{"modbus", {{"mean_ms", 1.0}}}})).rfind(at + "modbus.mean_ms: unknown field", 0), 0u);
}

}  // namespace
}  // namespace nf::bench

namespace nf::bench {
namespace {

TEST(TimingReport, TrialsWithoutTheLatchGetATimingTableAndLatchedOnesDoNot) {
  TrialOutcome latched;
  latched.index = 0;
  latched.algorithm = est::Algorithm::kContinuous;
  latched.timing.method = "latch";
  TrialOutcome timed = latched;
  timed.index = 1;
  timed.timing.method = "timed";
  timed.timing.poll_rtt_median_ms = 40.25;
  timed.timing.poll_rtt_jitter_ms = 7.0;
  timed.timing.imu_clock_ppm = 49.9;
  timed.timing.timing_cost_deg = 0.0352;
  const std::string without = formatMarkdown(computeReport({latched}, {}));
  EXPECT_EQ(without.find("Timing without a latch"), std::string::npos);
  const std::string with = formatMarkdown(computeReport({latched, timed}, {}));
  ASSERT_NE(with.find("## Timing without a latch"), std::string::npos) << with;
  EXPECT_NE(with.find("| 2 | continuous | timed | 40.2 | 7.0 |"), std::string::npos) << with;
  EXPECT_NE(with.find("| 49.9 |"), std::string::npos);
  EXPECT_NE(with.find("| 0.0352 |"), std::string::npos);
  EXPECT_EQ(with.find("| 1 | continuous | latch"), std::string::npos);
}

}  // namespace
}  // namespace nf::bench
