// Closed-loop alignment filter: behaviour on error-free data, agreement of its fast propagation
// with the covariance analysis's dense Van Loan model, and a small fixed-seed Monte-Carlo (the
// ≥ 50-run version is in test_monte_carlo_slow.cpp).
#include <algorithm>
#include <cstdio>

#include <gtest/gtest.h>

#include "monte_carlo.h"
#include "nf/estimation/covariance_analysis.h"

using namespace nf::est;
using namespace nf::est::testing;
using nf::units::degToRad;
using nf::units::kDegPerRad;

namespace {

// Runs a filter on simulated data for `duration`; returns the filter for inspection.
std::unique_ptr<AlignmentFilter> runFilter(Algorithm a, const Parameters& filter_params, const ImuErrorModel& truth,
                                           double heading, const Eigen::Vector3d& phi0, double duration,
                                           std::uint64_t seed = 1, const AlignmentFilterOptions& options = {}) {
  SimulationConfig cfg;
  cfg.site = filter_params.site;
  cfg.errors = truth;
  cfg.motion = alignmentMotion(a, filter_params.schedule);
  cfg.table_heading = heading;
  cfg.table_pitch = degToRad(0.3);
  cfg.table_roll = degToRad(-0.2);
  ImuSimulator sim(cfg, seed);
  auto f = std::make_unique<AlignmentFilter>(a, filter_params, dcmFromRotationVector(-phi0) * sim.bodyToNav(), 0.0,
                                             cfg.motion.angle(0.0), options);
  const long n = std::lround(duration * cfg.sample_rate);
  for (long k = 0; k < n; ++k) f->addSample(sim.next());
  return f;
}

}  // namespace

// Started at the truth on perfect data, no algorithm may move away from it.
TEST(AlignmentFilter, StaysAtTheTruthOnErrorFreeData) {
  const Parameters p = Parameters::reference();
  for (Algorithm a : kAllAlgorithms) {
    const double heading = 2.0;
    auto f = runFilter(a, p, ImuErrorModel{}, heading, Eigen::Vector3d::Zero(), 600.0);
    EXPECT_LT(std::abs(wrapPi(f->tableHeading() - heading)), 1e-6) << algorithmName(a);
    EXPECT_LT(f->velocity().norm(), 1e-6) << algorithmName(a);
    if (a != Algorithm::kFixed) {
      EXPECT_LT(f->gyroDriftEstimate().norm(), 1e-3 * nf::units::kDegPerHour) << algorithmName(a);
    }
  }
}

// The fast block-structured propagation must give the Riccati P of the dense reference model: the
// reported σ of the closed-loop filter tracks analyzeCovariance's filter σ at every report time.
TEST(AlignmentFilter, ReportedSigmaMatchesTheCovarianceAnalysis) {
  const Parameters p = Parameters::reference();
  for (Algorithm a : kAllAlgorithms) {
    CovarianceOptions opt;
    opt.report_times = {60, 300, 600};
    opt.table_heading = 0.7;
    opt.table_pitch = degToRad(0.3);
    opt.table_roll = degToRad(-0.2);
    const auto expected = analyzeCovariance(filterVariantOf(a), p, opt);
    for (const auto& pt : expected) {
      auto f = runFilter(a, p, ImuErrorModel{}, 0.7, Eigen::Vector3d::Zero(), pt.time);
      EXPECT_NEAR(f->headingSigma(), pt.filter_heading_sigma, 0.01 * pt.filter_heading_sigma)
          << algorithmName(a) << " t=" << pt.time;
    }
  }
}

// With error-free sensors, a 1° initial heading error is removed as far as the linear analysis
// says: its residual is bounded by the covariance analysis's initial-attitude-only budget (for
// two-position 0.085°, docs/theory.md §13.1: before the flip part of it is taken as east drift).
TEST(AlignmentFilter, RemovesAnInitialHeadingErrorAsTheLinearAnalysisPredicts) {
  const Parameters p = Parameters::reference();
  for (Algorithm a : kAllAlgorithms) {
    CovarianceOptions opt;
    opt.report_times = {600};
    opt.truth_sources = ErrorSources::none();
    opt.truth_sources.initial_attitude = true;
    const double predicted = analyzeCovariance(filterVariantOf(a), p, opt).front().true_heading_sigma;
    auto f = runFilter(a, p, ImuErrorModel{}, -1.0, Eigen::Vector3d(0, 0, degToRad(1.0)), 600);
    const double residual = std::abs(wrapPi(f->tableHeading() + 1.0));
    // The injected error is the 1σ heading prior, so the residual is ≈ the heading part of
    // `predicted` (the level priors, 0.1°, add a little to it).
    EXPECT_LT(residual, 1.1 * predicted) << algorithmName(a);
    EXPECT_GT(residual, 0.3 * predicted) << algorithmName(a);
  }
}

// Small fixed-seed Monte-Carlo (20 runs per algorithm, 99 % band: a regression guard; the 95 %,
// ≥ 50-run acceptance test is test_monte_carlo_slow). The 16-state filters' RMS band contains
// their mean reported σ; the 5-state filter's contains its true σ (0.948°, §13.1) and lies far
// above what it reports. The drift errors of continuous-ext match the covariance analysis's true
// drift σ (0.134 / 0.138 deg/h), while velocity-only rotation leaves x/y drift unobserved (0.250).
TEST(AlignmentFilter, SmallMonteCarloIsConsistentWithThePrediction) {
  const Parameters p = Parameters::reference();
  const int runs = 20;
  for (Algorithm a : kAllAlgorithms) {
    const MonteCarloSummary s = runMonteCarlo(a, p, runs, 1000, 0.99);
    std::printf("%-15s RMS %.3f° [%.3f, %.3f]  mean σ %.3f°  drift RMS %.3f %.3f %.3f deg/h\n",
                std::string(algorithmName(a)).c_str(), s.rms * kDegPerRad, s.band.lo * kDegPerRad,
                s.band.hi * kDegPerRad, s.mean_sigma * kDegPerRad, s.drift_rms.x() / nf::units::kDegPerHour,
                s.drift_rms.y() / nf::units::kDegPerHour, s.drift_rms.z() / nf::units::kDegPerHour);
    if (a == Algorithm::kFixed) {
      EXPECT_GT(s.band.hi, degToRad(0.948));
      EXPECT_LT(s.band.lo, degToRad(0.948));
      EXPECT_GT(s.band.lo, 3.0 * s.mean_sigma);
    } else {
      EXPECT_GT(s.band.hi, s.mean_sigma) << algorithmName(a);
      EXPECT_LT(s.band.lo, s.mean_sigma) << algorithmName(a);
    }
    if (a == Algorithm::kContinuousExt || a == Algorithm::kContinuous) {
      CovarianceOptions opt;
      opt.report_times = {600};
      const CovariancePoint pt = analyzeCovariance(filterVariantOf(a), p, opt).front();
      // x and y pooled: 2·runs squared errors; z: runs.
      const Interval xy = rmsConfidenceFactors(2 * runs, 0.99);
      const Interval z = rmsConfidenceFactors(runs, 0.99);
      const double xy_rms = std::sqrt(0.5 * (s.drift_rms.x() * s.drift_rms.x() + s.drift_rms.y() * s.drift_rms.y()));
      EXPECT_LT(xy_rms * xy.lo, pt.true_drift_sigma.x()) << algorithmName(a);
      EXPECT_GT(xy_rms * xy.hi, pt.true_drift_sigma.x()) << algorithmName(a);
      EXPECT_LT(s.drift_rms.z() * z.lo, pt.true_drift_sigma.z()) << algorithmName(a);
      EXPECT_GT(s.drift_rms.z() * z.hi, pt.true_drift_sigma.z()) << algorithmName(a);
    }
  }
}

// The whole pipeline (simulator, mechanization, filter) is deterministic: the same seed gives
// bit-identical results, another seed does not.
TEST(AlignmentFilter, SameSeedGivesBitIdenticalResults) {
  const Parameters p = Parameters::reference();
  const TrialOutcome a = runTrial(Algorithm::kContinuousExt, p, 77);
  const TrialOutcome b = runTrial(Algorithm::kContinuousExt, p, 77);
  const TrialOutcome c = runTrial(Algorithm::kContinuousExt, p, 78);
  EXPECT_EQ(a.heading_error, b.heading_error);
  EXPECT_EQ(a.heading_sigma, b.heading_sigma);
  EXPECT_EQ(a.drift_error, b.drift_error);
  EXPECT_NE(a.heading_error, c.heading_error);
}

namespace {

struct MountedRun {
  double heading_error = 0.0;  ///< [rad]
  double max_speed = 0.0;      ///< largest |V̂_NE| after any step [m/s]
};

// Error-free data from an IMU mounted with `lever_arm` and `misalignment` (the truth), aligned by a
// filter that knows `params.mounting`; started at the true attitude.
MountedRun runMounted(Algorithm a, const Parameters& params, const Eigen::Vector3d& lever_arm,
                      const Eigen::Vector3d& misalignment, double duration) {
  SimulationConfig cfg;
  cfg.site = params.site;
  cfg.motion = alignmentMotion(a, params.schedule);
  cfg.table_heading = degToRad(35.0);
  cfg.lever_arm = lever_arm;
  cfg.mounting_misalignment = misalignment;
  ImuSimulator sim(cfg, 1);
  AlignmentFilter f(a, params, sim.bodyToNav(), 0.0, cfg.motion.angle(0.0));
  MountedRun out;
  const long n = std::lround(duration * cfg.sample_rate);
  for (long k = 0; k < n; ++k) {
    f.addSample(sim.next());
    out.max_speed = std::max(out.max_speed, f.velocity().norm());
  }
  out.heading_error = wrapPi(f.tableHeading() - sim.trueTableHeading());
  return out;
}

}  // namespace

// docs/theory.md §6.6: the known lever arm is removed before the zero-velocity update. Uncompensated,
// the accelerometers' circle (ω r = 1.7 cm/s at 10 deg/s and 0.1 m) reaches the strapdown velocity;
// compensated the velocity stays near the rounding level.
TEST(AlignmentFilterMounting, KnownLeverArmIsCompensatedWhileRotating) {
  const Eigen::Vector3d r(0.1, 0.0, 0.05);
  for (Algorithm a : {Algorithm::kContinuous, Algorithm::kContinuousExt, Algorithm::kTwoPosition}) {
    Parameters p = Parameters::reference();
    p.schedule.flip_time = 20.0;  // two-position: the flip inside the 60 s run
    const MountedRun raw = runMounted(a, p, r, Eigen::Vector3d::Zero(), 60.0);
    p.mounting.lever_arm = r;
    const MountedRun comp = runMounted(a, p, r, Eigen::Vector3d::Zero(), 60.0);
    // Uncompensated: the IMU's own speed ω r (1.7 cm/s) less what the 25 Hz velocity updates pull
    // back, over 1 mm/s — ten times the bound below.
    EXPECT_GT(raw.max_speed, 1e-3) << algorithmName(a);
    // Compensated: the encoder's per-sample mean rate leaves a residual only at rate steps (the
    // flip's two edge samples, a part of one sample's centripetal term): far below 1e-4 m/s.
    EXPECT_LT(comp.max_speed, 1e-4) << algorithmName(a);
    EXPECT_LT(std::abs(comp.heading_error), std::abs(raw.heading_error)) << algorithmName(a);
    EXPECT_LT(std::abs(comp.heading_error), degToRad(1e-3)) << algorithmName(a);
  }
}

// A known misalignment is the table axis the filter uses: the table zero's heading is taken through
// C_b^table, and the extended observation removes the table rate about u, not about body z.
TEST(AlignmentFilterMounting, KnownMisalignmentIsTakenOutOfTheTableHeading) {
  const Eigen::Vector3d mu(0.0, 0.0, degToRad(0.5));  // 0.5° of the IMU's yaw on the table
  Parameters p = Parameters::reference();
  const MountedRun unknown = runMounted(Algorithm::kFixed, p, Eigen::Vector3d::Zero(), mu, 20.0);
  EXPECT_NEAR(unknown.heading_error, degToRad(0.5), degToRad(1e-3));
  p.mounting.misalignment = mu;
  const MountedRun known = runMounted(Algorithm::kFixed, p, Eigen::Vector3d::Zero(), mu, 20.0);
  EXPECT_NEAR(known.heading_error, 0.0, degToRad(1e-3));

  // Tilted axis (60″ about x), continuous-ext: unknown, ω0 μ = 10 deg/h of fake x drift enters
  // the per-turn observation (§6.5); known, the observation sees no drift on error-free data.
  const Eigen::Vector3d tilt(degToRad(60.0 / 3600.0), 0.0, 0.0);
  Parameters q = Parameters::reference();
  const MountedRun tilt_unknown = runMounted(Algorithm::kContinuousExt, q, Eigen::Vector3d::Zero(), tilt, 180.0);
  q.mounting.misalignment = tilt;
  const MountedRun tilt_known = runMounted(Algorithm::kContinuousExt, q, Eigen::Vector3d::Zero(), tilt, 180.0);
  EXPECT_LT(std::abs(tilt_known.heading_error), degToRad(2e-3));
  EXPECT_LT(std::abs(tilt_known.heading_error), std::abs(tilt_unknown.heading_error));
}
