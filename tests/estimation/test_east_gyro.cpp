// Equivalent east gyro before and after compensation (docs/theory.md §11, the paper's Fig. 4):
// 3 h at 10 Hz with the reference error model. Static and uncompensated, the east channel shows
// the whole gyro error (ARW, Markov floor, RRW rise); rotating with continuous-ext, after the
// filter's drift estimates are removed, the floor and the rise are gone while the ARW line stays.
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <utility>

#include <gtest/gtest.h>

#include "nf/core/units.h"
#include "nf/estimation/alignment_filter.h"
#include "nf/estimation/allan.h"
#include "nf/estimation/east_gyro.h"
#include "nf/estimation/imu_simulator.h"
#include "nf/estimation/rotation.h"

using namespace nf::est;
using nf::units::degToRad;
using nf::units::kDegPerHour;

namespace {

constexpr double kRateHz = 10.0;
constexpr double kRecordS = 3.0 * 3600.0;

SimulationConfig config(const Parameters& p, TableMotion motion) {
  SimulationConfig c;
  c.site = p.site;
  c.errors = p.imu;
  c.motion = std::move(motion);
  c.sample_rate = kRateHz;
  c.table_heading = degToRad(40.0);
  c.table_pitch = degToRad(0.2);
  c.table_roll = degToRad(-0.3);
  return c;
}

// OADEV at octave cluster sizes in deg/h, with 95 % bounds.
std::vector<allan::Point> oadevDegH(const std::vector<double>& rate_rad_s) {
  std::vector<double> deg_h(rate_rad_s.size());
  for (std::size_t i = 0; i < deg_h.size(); ++i) deg_h[i] = rate_rad_s[i] / kDegPerHour;
  allan::Options options;
  options.confidence = 0.95;
  return allan::deviation(deg_h, kRateHz, allan::octaveClusterSizes(static_cast<std::int64_t>(deg_h.size())), options);
}

const allan::Point& pointAt(const std::vector<allan::Point>& curve, double tau) {
  for (const auto& p : curve) {
    if (std::abs(p.tau - tau) < 1e-6 * tau) return p;
  }
  throw std::runtime_error("no point at tau " + std::to_string(tau));
}

// Analytic ADEV [deg/h] of one axis of the Table 1R gyro (§2.3): ARW N²/τ + RRW K²τ/3 + the
// Gauss-Markov closed form (the constant bias does not show).
double referenceAdevDegH(double tau) {
  const double n = 0.008 * 60.0;    // deg/h·√s
  const double k = 0.8 / 60.0;      // deg/h/√s
  const double s = 0.1, tm = 60.0;  // deg/h, s
  const double gm =
      2.0 * s * s * tm / tau * (1.0 - tm / (2.0 * tau) * (3.0 - 4.0 * std::exp(-tau / tm) + std::exp(-2.0 * tau / tm)));
  return std::sqrt(n * n / tau + k * k * tau / 3.0 + gm);
}

double at(const std::vector<allan::Point>& curve, double tau) {
  for (const auto& p : curve) {
    if (std::abs(p.tau - tau) < 1e-6 * tau) return p.deviation;
  }
  ADD_FAILURE() << "no point at tau " << tau;
  return NAN;
}

}  // namespace

TEST(EastGyro, CompensationRemovesTheDriftFloorAndKeepsArw) {
  Parameters p = Parameters::reference();
  p.schedule.filter_dt = 1.0 / kRateHz;  // the filter runs at the data rate, as in §11
  const auto samples = static_cast<long>(kRecordS * kRateHz);

  // Static, uncompensated [P48], through the true attitude (a heading error only adds a constant).
  ImuSimulator static_sim(config(p, TableMotion::fixed()), 11);
  std::vector<ImuSample> static_samples;
  static_samples.reserve(static_cast<std::size_t>(samples));
  for (long k = 0; k < samples; ++k) static_samples.push_back(static_sim.next());
  const auto before = oadevDegH(uncompensatedEastRate(static_samples, static_sim.bodyToNav()));

  // Rotating, compensated [P49], the first 600 s (convergence) skipped.
  ImuSimulator rot_sim(config(p, TableMotion::continuous(p.schedule.rotation_rate)), 12);
  AlignmentFilter filter(Algorithm::kContinuousExt, p, rot_sim.bodyToNav(), 0.0, 0.0);
  CompensatedEastGyro east(600.0);
  double previous_angle = 0.0;
  for (long k = 0; k < samples; ++k) {
    const ImuSample s = rot_sim.next();
    const Eigen::Matrix3d c_before = filter.bodyToNav();
    const Eigen::Vector3d drift = filter.gyroDriftEstimate();  // the estimate that compensates this sample
    filter.addSample(s);
    east.add(s, previous_angle, c_before, filter.bodyToNav(), drift);
    previous_angle = s.table_angle;
  }
  const auto after = oadevDegH(east.eastRate());

  for (double tau : {0.8, 6.4, 51.2, 204.8, 819.2}) {
    std::printf("tau %7.1f s  static %.4f  compensated %.4f  model %.4f deg/h\n", tau, at(before, tau), at(after, tau),
                referenceAdevDegH(tau));
  }
  // ARW line: N/√τ = 0.48 deg/h at 1 s (0.008 deg/√h). At τ = 0.8 s the estimate averages
  // ~1e5 terms (relative σ ≈ 0.3 %), so ±5 % is loose for the right N and tight for a wrong one.
  const double arw_deg_h_at_1s = 0.008 * 60.0;
  EXPECT_NEAR(at(before, 0.8), arw_deg_h_at_1s / std::sqrt(0.8), 0.05 * arw_deg_h_at_1s / std::sqrt(0.8));
  EXPECT_NEAR(at(after, 0.8), arw_deg_h_at_1s / std::sqrt(0.8), 0.05 * arw_deg_h_at_1s / std::sqrt(0.8));

  // Floor near 50 s: static ≈ 0.103 deg/h (ARW 0.067 ⊕ Markov ⊕ RRW, §2.4); compensated follows
  // the ARW line (0.067). Relative 1σ of an estimate here ≈ 1/sqrt(2(M/m−1)) ≈ 7 %.
  const double arw_at_51 = arw_deg_h_at_1s / std::sqrt(51.2);
  EXPECT_GT(at(before, 51.2), 1.3 * arw_at_51);
  EXPECT_LT(at(after, 51.2), 1.25 * arw_at_51);
  EXPECT_GT(at(after, 51.2), 0.75 * arw_at_51);

  // The static east channel is the raw gyro error: its 95 % bounds contain the analytic ADEV of
  // the error model at every τ from the floor to the RRW rise (0.224 deg/h at 819 s).
  for (double tau : {6.4, 51.2, 204.8, 819.2}) {
    const allan::Point& pt = pointAt(before, tau);
    EXPECT_LT(pt.lo, referenceAdevDegH(tau)) << "tau " << tau;
    EXPECT_GT(pt.hi, referenceAdevDegH(tau)) << "tau " << tau;
  }
  // Long τ: the compensated curve keeps falling (≈ 0.02 deg/h, §11) while the static one rises;
  // at 819 s the compensated upper bound stays below the static lower bound.
  EXPECT_LT(pointAt(after, 819.2).hi, pointAt(before, 819.2).lo);
  EXPECT_LT(at(after, 819.2), at(before, 819.2) / 5.0);
  EXPECT_LT(at(after, 819.2), at(after, 51.2));
}
