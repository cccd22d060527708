// Lever arm (docs/theory.md §6.6), the Monte-Carlo acceptance check (label `slow`): 600 s of fine
// alignment at 10 deg/s (two-position: its 18 s flip) with the accelerometers 0, 0.05, 0.1 and
// 0.2 m off the table axis, the filter compensating the known lever arm or not. The runs of one
// seed share every random number whatever the lever arm (monte_carlo.h), so the comparison with
// the no-lever-arm case is paired: the 5 % criterion is tested on the ratio of RMS values over the
// same draws, which the draws' own scatter (each RMS's 95 % χ² band, −12 %/+16 % at 100 runs) does
// not blur. An unpaired comparison would need about 770 runs per case for a 95 % half-width of
// 5 %. Seeds were fixed before the first run and are not to be changed to make a failure go away.
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>

#include "monte_carlo.h"

using namespace nf::est;
using namespace nf::est::testing;
using nf::units::kDegPerRad;
using nf::units::kMicroG;

namespace {

constexpr int kRuns = 100;
constexpr std::uint64_t kFirstSeed = 20261221;

MonteCarloSummary run(Algorithm a, double lever_arm_m, bool compensated) {
  Parameters p = Parameters::reference();
  const Eigen::Vector3d r(lever_arm_m, 0.0, 0.0);
  if (compensated) p.mounting.lever_arm = r;
  return runMonteCarlo(a, p, kRuns, kFirstSeed, 0.95, {}, r);
}

void print(Algorithm a, double lever_arm_m, const char* compensation, const MonteCarloSummary& s,
           const MonteCarloSummary& none) {
  std::printf("%-14s %4.2f m  %-4s  RMS %.4f° [%.4f, %.4f]  σ %.4f°  ratio %.3f  accel-bias x error RMS %.1f µg\n",
              std::string(algorithmName(a)).c_str(), lever_arm_m, compensation, s.rms * kDegPerRad,
              s.band.lo * kDegPerRad, s.band.hi * kDegPerRad, s.mean_sigma * kDegPerRad, s.rms / none.rms,
              s.accel_bias_rms.x() / kMicroG);
}

}  // namespace

TEST(LeverArmSlow, CompensatedFiltersAreWithinFivePercentOfNoLeverArm) {
  const double omega = Parameters::reference().schedule.rotation_rate;
  for (Algorithm a : {Algorithm::kContinuousExt, Algorithm::kContinuous, Algorithm::kTwoPosition}) {
    const MonteCarloSummary none = run(a, 0.0, false);
    print(a, 0.0, "-", none, none);
    // The no-lever-arm case is itself consistent: its band holds the filter's reported σ.
    EXPECT_LT(none.band.lo, none.mean_sigma) << algorithmName(a);
    EXPECT_GT(none.band.hi, none.mean_sigma) << algorithmName(a);
    MonteCarloSummary last_raw = none;
    for (double lever_arm_m : {0.05, 0.1, 0.2}) {
      const MonteCarloSummary comp = run(a, lever_arm_m, true);
      const MonteCarloSummary raw = run(a, lever_arm_m, false);
      print(a, lever_arm_m, "yes", comp, none);
      print(a, lever_arm_m, "no", raw, none);
      EXPECT_NEAR(comp.rms / none.rms, 1.0, 0.05) << algorithmName(a) << " " << lever_arm_m << " m";
      EXPECT_NEAR(comp.accel_bias_rms.x() / none.accel_bias_rms.x(), 1.0, 0.05) << algorithmName(a);
      if (a != Algorithm::kTwoPosition) {
        // Turning steadily, the uncompensated centripetal −ω² r is a constant body-x force: the
        // x accel-bias state takes it whole (ω² r = 311 µg at 0.1 m), far above its own error.
        const double centripetal = omega * omega * lever_arm_m;
        EXPECT_GT(raw.accel_bias_rms.x(), 0.9 * centripetal) << algorithmName(a) << " " << lever_arm_m << " m";
        EXPECT_LT(raw.accel_bias_rms.x(), 1.1 * centripetal + none.accel_bias_rms.x()) << algorithmName(a);
      } else {
        // The flip's tangential kicks (ω r = 1.7 cm/s at 0.1 m) and its 18 s of centripetal force
        // reach the velocity updates as a false tilt: the heading error grows with r, its band
        // clear of the previous one's.
        EXPECT_GT(raw.band.lo, last_raw.band.hi) << lever_arm_m << " m uncompensated";
      }
      last_raw = raw;
    }
  }
}
