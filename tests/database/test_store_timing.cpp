// A trial's timing columns (schema 6) are stored with its result and read back as written; a
// trial without them reads back as not recorded, not as zeros.
#include <gtest/gtest.h>

#include "nf/database/store.h"
#include "store_test_util.h"

namespace nf::db {
namespace {

TEST(StoreTiming, TheTimingColumnsRoundTripAndAbsentOnesStayAbsent) {
  Store s = Store::open(":memory:");
  const RowId c = s.createCampaign(testing::sampleCampaign());
  const auto ids = s.insertPlannedTrials(c, testing::samplePlan(2));
  TrialResultRecord timed = testing::sampleRecord(ids[0], 0, 10, 3);
  TimingColumns& t = timed.result.timing;
  t.method = "timed";
  t.poll_rtt_median_ms = 40.25;
  t.poll_rtt_p99_ms = 61.5;
  t.poll_rtt_jitter_ms = 7.125;
  t.poll_spikes = 3;
  t.imu_clock_ppm = 49.875;
  t.imu_clock_resyncs = 1;
  t.angle_residual_deg = 0.0123;
  t.timing_cost_deg = 0.0356;
  s.markRunning(ids[0], 1);
  s.finishTrial(timed);
  s.markRunning(ids[1], 1);
  s.finishTrial(testing::sampleRecord(ids[1], 1, 10, 3));

  const TimingColumns back = s.trialResult(ids[0])->timing;
  EXPECT_EQ(back.method, "timed");
  EXPECT_EQ(back.poll_rtt_median_ms, 40.25);
  EXPECT_EQ(back.poll_rtt_p99_ms, 61.5);
  EXPECT_EQ(back.poll_rtt_jitter_ms, 7.125);
  EXPECT_EQ(back.poll_spikes, 3);
  EXPECT_EQ(back.imu_clock_ppm, 49.875);
  EXPECT_EQ(back.imu_clock_resyncs, 1);
  EXPECT_EQ(back.angle_residual_deg, 0.0123);
  EXPECT_EQ(back.timing_cost_deg, 0.0356);
  const TimingColumns none = s.trialResult(ids[1])->timing;
  EXPECT_EQ(none.method, "");
  EXPECT_FALSE(none.poll_rtt_median_ms);
  EXPECT_FALSE(none.imu_clock_ppm);
  EXPECT_FALSE(none.timing_cost_deg);
}

}  // namespace
}  // namespace nf::db
