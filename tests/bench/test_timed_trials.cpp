// Trials on the simulated rig without a latch, error-free sensors, against closed forms: a poll
// put on the last sample read is late by the request leg L, so at rate ω the heading is biased
// by −ω·L; placed at its round trip's middle on the estimated IMU clock, the bias is gone, and the
// trial's timing record measures what the lab was told to be.
#include <gtest/gtest.h>

#include <cmath>

#include "nf/bench/campaign_plan.h"
#include "nf/bench/campaign_runner.h"
#include "nf/bench/device_factory.h"
#include "nf/bench/device_session.h"
#include "nf/bench/trial_procedure.h"
#include "nf/core/units.h"
#include "nf/estimation/statistics.h"

namespace nf::bench {
namespace {

struct Outcome {
  TrialResult result;
  double error_deg = 0.0;
};

Outcome runTimed(const hal::sim::SimTimingConfig& timing, bool place, est::Algorithm algorithm, double rate_deg_s,
                 double share = 0.0, std::uint64_t seed = 0) {
  CampaignPlan plan =
      campaignPlanFromJson(nlohmann::json{{"name", "t"},
                                          {"azimuths_deg", {30.0}},
                                          {"algorithms", {std::string(est::algorithmName(algorithm))}},
                                          {"rotation_rate_deg_s", rate_deg_s},
                                          {"bench", {{"table_heading_deg", 37.0}}},
                                          {"durations", {{"settle_s", 1.0}, {"coarse_s", 20.0}, {"fine_s", 120.0}}}});
  const est::Parameters params = planParameters(plan, ".");
  const TrialSpec spec = planTrials(plan).front();
  SimulatedRigConfig c = simulatedRigConfig(plan, params, spec, 1);
  c.errors = est::ImuErrorModel{};  // error-free sensors: the heading error is the timing's alone
  c.driver = TurntableUse::kTrial;
  c.timing = timing;
  if (seed != 0) c.seed = seed;
  SimulatedRig rig(c);
  TrialSettings s = trialSettings(plan, params, spec);
  s.record_raw = false;
  s.reference_table_heading = plan.bench.table_heading_deg * units::kRadPerDeg;
  s.place_polls_on_imu_clock = place;
  s.max_timing_share = share;
  Outcome o;
  o.result = runTrial(s, rig.turntable(), rig.imu());
  if (o.result.heading_error) o.error_deg = *o.result.heading_error * units::kDegPerRad;
  return o;
}

hal::sim::SimTimingConfig noLatch(double leg_s, double ppm) {
  hal::sim::SimTimingConfig t;
  t.latch = false;
  t.request = {leg_s, 0.0};
  t.response = {leg_s, 0.0};
  t.imu_clock_offset_ppm = ppm;
  return t;
}

TEST(TimedTrials, APollOnTheLastSampleIsBiasedByRateTimesLatencyAndAPlacedOneIsNot) {
  const hal::sim::SimTimingConfig t = noLatch(0.020, 50.0);
  const Outcome late = runTimed(t, false, est::Algorithm::kContinuous, 10.0);
  ASSERT_EQ(late.result.status, RunStatus::kFinished) << late.result.cause.detail;
  EXPECT_EQ(late.result.timing.method, "last-sample");
  // −ω·L = −10 deg/s × 20 ms = −0.2 deg; the error-free filter's own error is below 0.005 deg
  // (the placed trial's below), the encoder's quantum 2e-5 deg.
  EXPECT_NEAR(late.error_deg, -0.2, 0.01);
  EXPECT_NEAR(late.result.timing.heading_cost_rad * units::kDegPerRad, 0.2, 0.01);

  const Outcome placed = runTimed(t, true, est::Algorithm::kContinuous, 10.0);
  ASSERT_EQ(placed.result.status, RunStatus::kFinished) << placed.result.cause.detail;
  EXPECT_EQ(placed.result.timing.method, "timed");
  EXPECT_NEAR(placed.error_deg, 0.0, 0.005);
  // The record: a 40 ms round trip without jitter, and the IMU 50 ppm fast.
  EXPECT_NEAR(placed.result.timing.poll_rtt_median_s, 0.040, 1e-9);
  EXPECT_NEAR(placed.result.timing.poll_rtt_jitter_s, 0.0, 1e-9);
  EXPECT_NEAR(placed.result.timing.imu_clock_rate_error * 1e6, 50.0, 0.1);
  EXPECT_EQ(placed.result.timing.imu_clock_resyncs, 0u);
}

// At 45 deg/s with 5 ms of jitter on each leg one placed poll is off by ω·σ_rtt/2 = 0.16 deg (1σ).
// The line through the steady rotation's polls knows the angle at its newest poll to about
// 2/√n of that, and the trial's timing cost says so: over six seeds the RMS of the heading error
// (error-free sensors, so the timing's alone) over the RMS of the costs is inside the χ² band of
// six degrees of freedom, 0.1 % each side, where a cost of one poll's error (4 times the fit's
// here) is far below it. The residual is what the round trips explain.
TEST(TimedTrials, TheLineFitAveragesThePollsJitterAndItsCostCoversTheError) {
  for (const double spike_probability : {0.0, 0.05}) {
    hal::sim::SimTimingConfig t = noLatch(0.020, 50.0);
    t.request.jitter_s = 0.005;
    t.response.jitter_s = 0.005;
    // Spikes of 100 ms on one leg: each would move its point by 50 ms, 2.2 deg; they stay out of the fit.
    t.spike_probability = spike_probability;
    t.spike_s = 0.100;
    double e2 = 0.0, c2 = 0.0;
    constexpr int kSeeds = 6;
    for (int k = 0; k < kSeeds; ++k) {
      const Outcome o = runTimed(t, true, est::Algorithm::kContinuous, 45.0, 0.0, 100 + static_cast<std::uint64_t>(k));
      ASSERT_EQ(o.result.status, RunStatus::kFinished) << o.result.cause.detail;
      const TimingRecord& r = o.result.timing;
      EXPECT_EQ(r.method, "timed");
      e2 += o.error_deg * o.error_deg;
      c2 += std::pow(r.heading_cost_rad * units::kDegPerRad, 2);
      // The residual against σ_p = ω·σ_rtt/2 from the same trial's round trips (spikes aside):
      // about 60 steady polls give s/σ_p within ±0.1 (1σ); ±40 % is 4σ.
      const double sigma_p = 45.0 * units::kRadPerDeg * 0.5 * std::sqrt(2.0) * 0.005;
      EXPECT_NEAR(r.angle_residual_rad / sigma_p, 1.0, 0.4) << "seed " << k;
      // The cost is the fit's error at its end, a fraction of one poll's.
      EXPECT_LT(r.heading_cost_rad, 0.5 * sigma_p) << "seed " << k;
      EXPECT_GT(r.heading_cost_rad, 0.1 * sigma_p) << "seed " << k;
      if (spike_probability > 0.0) {
        EXPECT_GT(r.poll_spikes, 0u);
      }
    }
    const double ratio = std::sqrt(e2 / c2);
    EXPECT_GT(ratio, std::sqrt(est::chiSquareQuantile(0.0005, kSeeds) / kSeeds)) << "spikes " << spike_probability;
    EXPECT_LT(ratio, std::sqrt(est::chiSquareQuantile(0.9995, kSeeds) / kSeeds)) << "spikes " << spike_probability;
  }
}

TEST(TimedTrials, TheLatchStaysPreferredWhereTheControllerHasIt) {
  hal::sim::SimTimingConfig t = noLatch(0.020, 50.0);
  t.latch = true;
  const Outcome o = runTimed(t, true, est::Algorithm::kContinuous, 10.0);
  ASSERT_EQ(o.result.status, RunStatus::kFinished) << o.result.cause.detail;
  EXPECT_EQ(o.result.timing.method, "latch");
  EXPECT_NEAR(o.error_deg, 0.0, 0.005);
  EXPECT_EQ(o.result.timing.heading_cost_rad, 0.0);
}

TEST(TimedTrials, TheTimingGateRefusesACostlyTrialWithItsShareInTheMessage) {
  const Outcome o = runTimed(noLatch(0.020, 0.0), false, est::Algorithm::kContinuous, 10.0, 0.5);
  EXPECT_EQ(o.result.status, RunStatus::kFailed);
  EXPECT_EQ(o.result.cause.kind, FailureKind::kGate);
  EXPECT_NE(o.result.cause.detail.find("gate timing failed"), std::string::npos) << o.result.cause.detail;
  EXPECT_NE(o.result.cause.detail.find("(limit 50 %, gates.max_timing_share)"), std::string::npos)
      << o.result.cause.detail;
  // The same lab, compensated, passes the same gate.
  const Outcome ok = runTimed(noLatch(0.020, 0.0), true, est::Algorithm::kContinuous, 10.0, 0.5);
  EXPECT_EQ(ok.result.status, RunStatus::kFinished) << ok.result.cause.detail;
}

}  // namespace
}  // namespace nf::bench
