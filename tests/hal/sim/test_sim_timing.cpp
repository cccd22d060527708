// The simulated lab's timing (hal/sim_timing.h) against closed forms: the IMU's oscillator error
// in the samples' true times, the Modbus legs and an RTU line's characters, the receive delays'
// statistics and the bursts, the encoder sampled when the request arrives, and the refusals.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>

#include "nf/hal/sim/sim_world.h"
#include "nf/hal/sim_timing.h"

namespace nf::hal::sim {
namespace {

constexpr double kDeg = 0.017453292519943295;

SimWorldConfig timed(const SimTimingConfig& t, std::uint64_t seed = 3) {
  SimWorldConfig c = SimWorldConfig::reference(seed);
  c.errors = est::ImuErrorModel{};
  c.timing = t;
  return c;
}

std::string refusal(const SimTimingConfig& t) {
  try {
    t.validate(0.1);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "(accepted)";
}

TEST(SimTiming, TheDefaultIsTheIdealLabAndLeavesTheWorldUntimed) {
  EXPECT_FALSE(SimTimingConfig{}.enabled());
  SimTimingConfig t;
  t.latch = false;
  EXPECT_TRUE(t.enabled());
}

TEST(SimTiming, AnOscillatorFastByEpsilonEndsSampleKAtCounterTimeOverOnePlusEpsilon) {
  SimTimingConfig t;
  t.imu_clock_offset_ppm = 50.0;
  SimWorld world(timed(t));
  // The table's clock is true time: after N samples of counter time N/rate it stands at
  // N/rate/(1 + 50e-6), i.e. 74.4 s of counter time is 3.72 ms less of true time.
  const int n = 2000;
  for (int k = 0; k < n; ++k) world.nextSample();
  const double counter = n / 100.0;
  EXPECT_NEAR(world.tableState().time, counter / (1.0 + 50e-6), 1e-12);
  EXPECT_NEAR(world.trueTimeOfCounter(744.0), 744.0 / (1.0 + 50e-6), 1e-12);
}

TEST(SimTiming, ADriftingOscillatorIntegratesItsRateError) {
  SimTimingConfig t;
  t.imu_clock_drift_ppm_h = 36.0;  // 1e-8 per second
  SimWorld world(timed(t));
  // c(τ) = τ + ε1·τ²/2: at τ = 1000 s the counter is 5 ms ahead.
  const double tau = 1000.0;
  const double c = tau + 0.5 * 36e-6 / 3600.0 * tau * tau;
  EXPECT_NEAR(world.trueTimeOfCounter(c), tau, 1e-10);
}

TEST(SimTiming, TheTableTurnsInTrueTimeWhileTheImuLabelsItsIntervalsInCounterTime) {
  SimTimingConfig t;
  t.imu_clock_offset_ppm = 1000.0;  // exaggerated so the difference stands out of the noise
  SimWorld world(timed(t));
  world.withTable([](TableModel& m) { return m.commandRate(10.0 * kDeg); });
  for (int k = 0; k < 4000; ++k) world.nextSample();
  // 10 s of counter time after spin-up at a constant 10 deg/s: (10 / 1.001) s of true turning.
  const double before = world.tableState().alpha;
  for (int k = 0; k < 1000; ++k) world.nextSample();
  EXPECT_NEAR(world.tableState().alpha - before, 10.0 * kDeg * 10.0 / 1.001, 1e-9);
}

TEST(SimTiming, ARequestsLegsMoveTheHostClockAndTheEncoderIsSampledWhenItArrives) {
  SimTimingConfig t;
  t.request = {0.012, 0.0};
  t.response = {0.008, 0.0};
  SimWorld world(timed(t));
  world.withTable([](TableModel& m) { return m.commandRate(10.0 * kDeg); });
  for (int k = 0; k < 800; ++k) world.nextSample();  // at rate by now
  const double r = world.noteReceived(700);
  EXPECT_DOUBLE_EQ(r, world.trueTimeOfCounter(7.01));  // no CAN delay: received as it ends
  EXPECT_DOUBLE_EQ(world.hostNow(), r);
  const double sampled = world.beginRequest(8, 15);
  EXPECT_DOUBLE_EQ(sampled, r + 0.012);
  EXPECT_DOUBLE_EQ(world.hostNow(), r + 0.020);
  // The encoder 12 ms after sample 700 ended: 0.12 deg further on, not the lockstep point's angle.
  const TableState at = world.tableStateAt(sampled);
  const TableState end = world.tableStateAt(r);
  EXPECT_NEAR(at.alpha - end.alpha, 10.0 * kDeg * 0.012, 1e-9);
  EXPECT_EQ(world.timingClamps(), 0u);
}

TEST(SimTiming, AnRtuLineAddsItsFramesCharactersAtElevenBitsEach) {
  SimTimingConfig t;
  t.rtu_baud = 19200;
  SimWorld world(timed(t));
  world.nextSample();
  world.noteReceived(0);
  const double h0 = world.hostNow();
  // A read of 12 input registers: 8 request bytes, 5 + 24 reply bytes, each + 3.5 of silence.
  world.beginRequest(8, 29);
  EXPECT_NEAR(world.hostNow() - h0, (8 + 3.5 + 29 + 3.5) * 11.0 / 19200.0, 1e-15);
  EXPECT_NEAR((8 + 3.5 + 29 + 3.5) * 11.0 / 19200.0, 0.0252, 1e-4);  // "about 10 ms a read" and more
}

TEST(SimTiming, ReceiveDelaysHaveTheirMeanAndNeverReorderTheFrames) {
  SimTimingConfig t;
  t.can_latency_s = 0.0005;
  t.can_jitter_s = 0.002;
  SimWorld world(timed(t));
  const int n = 4000;
  double sum = 0.0;
  double previous = -1.0;
  for (int k = 0; k < n; ++k) {
    world.nextSample();
    const double r = world.noteReceived(static_cast<std::uint64_t>(k));
    const double end = world.trueTimeOfCounter((k + 1) / 100.0);
    ASSERT_GE(r - end, 0.0005 - 1e-15);
    ASSERT_GE(r, previous);
    previous = r;
    sum += r - end;
  }
  // Exponential delays of mean 2 ms (in-order delivery adds little at 10 ms spacing): the mean of
  // 4000 has a standard error of 2/sqrt(4000) = 0.032 ms; ±0.15 ms is 4.7 of them.
  EXPECT_NEAR(sum / n, 0.0025, 0.00015);
}

TEST(SimTiming, ABurstHoldsItsSamplesUntilItsEnd) {
  SimTimingConfig t;
  t.burst_period_s = 1.0;
  t.burst_samples = 20;
  SimWorld world(timed(t));
  for (int k = 0; k < 150; ++k) world.nextSample();
  // Samples ending in (1.0, 1.2] are received together at 1.2 s.
  for (std::uint64_t k = 100; k < 120; ++k) EXPECT_NEAR(world.noteReceived(k), 1.2, 1e-12) << k;
  EXPECT_NEAR(world.noteReceived(120), 1.21, 1e-12);
  EXPECT_NEAR(world.noteReceived(99), 1.0, 1e-12);
}

TEST(SimTiming, TheSameSeedDrawsTheSameTimingAndAnotherSeedAnother) {
  SimTimingConfig t;
  t.request = {0.010, 0.003};
  t.response = {0.010, 0.003};
  t.spike_probability = 0.1;
  t.spike_s = 0.05;
  t.can_jitter_s = 0.001;
  auto run = [&](std::uint64_t seed) {
    SimWorld world(timed(t, seed));
    double acc = 0.0;
    for (int k = 0; k < 300; ++k) {
      world.nextSample();
      world.noteReceived(static_cast<std::uint64_t>(k));
      if (k % 10 == 0) acc += world.beginRequest(8, 29);
    }
    return acc + world.hostNow();
  };
  EXPECT_EQ(run(5), run(5));
  EXPECT_NE(run(5), run(6));
}

TEST(SimTiming, ImpossibleLatencyModelsAreRefusedNamingTheField) {
  SimTimingConfig t;
  t.request.mean_s = -0.001;
  EXPECT_EQ(refusal(t), "request_mean: must be >= 0 (a latency cannot be negative)");
  t = {};
  t.response.jitter_s = 0.2;
  EXPECT_EQ(refusal(t), "response_jitter: must be below the poll period 100.000000 ms");
  t = {};
  t.imu_clock_offset_ppm = 1500.0;
  EXPECT_EQ(refusal(t), "imu_clock_offset: must be within ±1000 ppm");
  t = {};
  t.burst_samples = 3;
  EXPECT_EQ(refusal(t), "burst_samples: bursts need both burst_period_s > 0 and burst_samples > 0");
  t = {};
  t.imu_clock_offset_ppm = 1500.0;
  EXPECT_THROW(SimWorld world(timed(t)), std::invalid_argument);
}

}  // namespace
}  // namespace nf::hal::sim
