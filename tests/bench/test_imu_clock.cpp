// The IMU clock's estimate against closed forms: a known oscillator error gives its rate within
// the estimator's band, bursts and one-sided jitter do not bend it (a least-squares line would
// be bent), and a jump of the timing is a named resync, never absorbed.
#include "nf/bench/imu_clock.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>

namespace nf::bench {
namespace {

constexpr double kRate = 100.0;

// Host receive time of sample k from an IMU fast by `ppm`: its end (k + 1)/rate/(1 + ε) plus a
// delay (exponential, mean `jitter_s`) and, for held samples, the burst's hold.
struct Stream {
  double ppm = 50.0;
  double jitter_s = 0.002;
  double origin_s = 1234.5;  // the host clock's reading at the IMU's counter zero
  std::mt19937_64 rng{17};
  double end(std::uint64_t k) const { return origin_s + (k + 1) / kRate / (1.0 + ppm * 1e-6); }
  double receive(std::uint64_t k) {
    std::exponential_distribution<double> d(1.0 / jitter_s);
    return end(k) + d(rng);
  }
};

TEST(ImuClock, AKnownOscillatorErrorIsEstimatedWithinItsBand) {
  for (double ppm : {0.0, 50.0, -100.0, 1000.0}) {
    Stream s;
    s.ppm = ppm;
    ImuClockEstimator clock(kRate);
    const std::uint64_t n = 74400;  // a 744-s trial
    for (std::uint64_t k = 0; k < n; ++k) ASSERT_FALSE(clock.add(k, s.receive(k)));
    // The envelope rests on the fastest deliveries: over 744 s with exponential delays of 2 ms the
    // minimum of each stretch of m samples is about 2 ms/m above the true line, so its slope errs
    // by well under 2 ms/(100 × 372 s), 5e-11. 0.05 ppm is loose for that and tight for a wrong
    // sign or a counter off by one sample (1/74400 = 13 ppm).
    EXPECT_NEAR(clock.rateError() * 1e6, ppm, 0.05) << ppm;
    // The host time of a sample's end, to within the fastest delivery (well under the jitter).
    EXPECT_NEAR(clock.hostTimeOf(37000.0) - s.end(37000), 0.0, 2e-4) << ppm;
    EXPECT_NEAR(clock.seqAt(clock.hostTimeOf(123.25)), 123.25, 1e-6);
  }
}

TEST(ImuClock, BurstsAndJitterDoNotBendTheEstimateWhereALeastSquaresLineIsBent) {
  Stream s;
  s.ppm = 50.0;
  ImuClockEstimator clock(kRate);
  double sx = 0.0, sy = 0.0, sxx = 0.0, sxy = 0.0;
  const std::uint64_t n = 60000;
  for (std::uint64_t k = 0; k < n; ++k) {
    double r = s.receive(k);
    // The second half's host is busy: every second, 30 samples wait for the end of their window.
    const double t = s.end(k) - s.origin_s;
    if (k > n / 2 && std::fmod(t, 1.0) < 0.3) r = std::max(r, s.origin_s + std::floor(t) + 0.3);
    ASSERT_FALSE(clock.add(k, r)) << k;
    const double x = static_cast<double>(k) / kRate;
    sx += x;
    sy += r - s.origin_s - x;
    sxx += x * x;
    sxy += x * (r - s.origin_s - x);
  }
  const double ls_slope = (n * sxy - sx * sy) / (n * sxx - sx * sx);
  // The held samples wait 0.15 s on average, 30 % of the second half: a least-squares line tilts
  // by about 0.045 s over 300 s, 1.5e-4 — a 150 ppm error, three times the oscillator's.
  EXPECT_GT(std::abs(-ls_slope * 1e6 - 50.0), 50.0);
  EXPECT_NEAR(clock.rateError() * 1e6, 50.0, 0.05);
}

TEST(ImuClock, ATimestampJumpIsANamedResyncAndTheClockIsNotBent) {
  Stream s;
  ImuClockEstimator clock(kRate);
  std::uint64_t k = 0;
  for (; k < 3000; ++k) clock.add(k, s.receive(k));
  // The host's time stamps jump 0.5 s ahead for good (a clock stepped under the receiver).
  std::optional<std::string> event;
  for (; k < 6000 && !event; ++k) event = clock.add(k, s.receive(k) + 0.5);
  ASSERT_TRUE(event);
  EXPECT_EQ(event->rfind("IMU clock resync: every sample for 1.0 s arrived at least 50 ms late", 0), 0u) << *event;
  EXPECT_EQ(clock.resyncs(), 1u);
  for (; k < 9000; ++k) ASSERT_FALSE(clock.add(k, s.receive(k) + 0.5));
  EXPECT_NEAR(clock.rateError() * 1e6, 50.0, 0.5);  // the new line, not a bent one
  // A sample earlier than the clock allows, and a counter that goes back, resync at once.
  event = clock.add(k, s.receive(k) + 0.5 - 0.2);
  ASSERT_TRUE(event);
  EXPECT_NE(event->find("before the IMU's clock allows"), std::string::npos) << *event;
  event = clock.add(10, s.receive(10));
  ASSERT_TRUE(event);
  EXPECT_EQ(*event, "IMU clock resync: the sample counter went back from 9000 to 10");
  EXPECT_EQ(clock.resyncs(), 3u);
}

}  // namespace
}  // namespace nf::bench
