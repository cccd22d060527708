// Inertial-frame coarse alignment (docs/theory.md §8) against the simulator's truth.
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

#include <Eigen/LU>

#include <gtest/gtest.h>

#include "nf/core/units.h"
#include "nf/estimation/coarse_alignment.h"
#include "nf/estimation/earth.h"
#include "nf/estimation/imu_simulator.h"
#include "nf/estimation/rotation.h"
#include "nf/estimation/statistics.h"

using namespace nf::est;
using nf::units::degToRad;
using nf::units::radToDeg;

namespace {

constexpr double kDuration = 144.0;  // 4 turns at 10 deg/s

SimulationConfig benchConfig(const Parameters& p, bool rotating, double heading, double pitch, double roll) {
  SimulationConfig c;
  c.site = p.site;
  c.motion = rotating ? TableMotion::continuous(p.schedule.rotation_rate, 0.3) : TableMotion::fixed(0.3);
  c.sample_rate = 100.0;
  c.table_heading = heading;
  c.table_pitch = pitch;
  c.table_roll = roll;
  return c;
}

struct AlignmentResult {
  Eigen::Vector3d phi;   ///< φ of the estimate at the end (§1.4)
  double heading_error;  ///< wrap(ψ̂0 − ψ0), table-zero heading (§10) [rad]
};

AlignmentResult align(const SimulationConfig& config, std::uint64_t seed, double duration, int epochs = 12,
                      int skip_samples = 0) {
  ImuSimulator sim(config, seed);
  for (int k = 0; k < skip_samples; ++k) sim.next();
  InertialCoarseAlignment alignment(config.site, duration, epochs);
  ImuSample last;
  while (!alignment.complete()) {
    last = sim.next();
    alignment.addSample(last);
  }
  const Eigen::Matrix3d c_est = alignment.bodyToNav();
  AlignmentResult r;
  r.phi = veeSkewPart(sim.bodyToNav() * c_est.transpose());
  const Eigen::Matrix3d c_r_n_est = c_est * rotZ(last.table_angle).transpose();
  r.heading_error = wrapPi(yawOf(c_r_n_est) - config.table_heading);
  return r;
}

// Interval for the true σ given an RMS over n independent zero-mean Gaussian errors (docs/theory.md
// §10), from the shared χ² quantiles.
struct Band {
  double lo, hi;
  bool contains(double x) const { return x >= lo && x <= hi; }
};
Band rmsBand(double rms, int n, double confidence) {
  const nf::est::Interval f = nf::est::rmsConfidenceFactors(n, confidence);
  return {rms * f.lo, rms * f.hi};
}
constexpr double kConfidence95 = 0.95;
// Assertions use the 99.9 % band: a fixed-seed Monte-Carlo check at 95 % fails for one seed set in
// twenty even when the estimator is right (the first 400-run set here sat 2.2 σ high, static), so
// any change of the simulator's random streams would be a coin toss. 95 % bands are recorded.
constexpr double kConfidence999 = 0.999;

struct MonteCarlo {
  double heading_rms;  ///< [rad]
  double tilt_rms;     ///< per axis, over φ_N and φ_E [rad]
};

// Random table heading U(−π, π], tilt N(0, 0.5°) per axis, reference error model; fixed seeds.
MonteCarlo monteCarlo(bool rotating, int runs, double duration = kDuration, std::uint64_t setup_seed = 0) {
  const Parameters p = Parameters::reference();
  NormalRng setup(setup_seed != 0 ? setup_seed : rotating ? 8101 : 8102);
  double sum_heading = 0.0;
  double sum_tilt = 0.0;
  for (int r = 0; r < runs; ++r) {
    const double heading = wrapPi(2.0 * nf::units::kPi * setup.uniform());
    const double pitch = degToRad(0.5) * setup.normal();
    const double roll = degToRad(0.5) * setup.normal();
    SimulationConfig c = benchConfig(p, rotating, heading, pitch, roll);
    c.errors = p.imu;
    const AlignmentResult a = align(c, 5000 + static_cast<std::uint64_t>(r), duration);
    sum_heading += a.heading_error * a.heading_error;
    sum_tilt += a.phi.x() * a.phi.x() + a.phi.y() * a.phi.y();
  }
  return {std::sqrt(sum_heading / runs), std::sqrt(sum_tilt / (2.0 * runs))};
}

// Per case; ~3 s each in RelWithDebInfo. The standard error of an n-run RMS is 1/sqrt(2n) = 3.5 %.
constexpr int kRuns = 400;

// What the §8 estimator should give with Table 1R (derived, not fitted). To first order the
// heading comes from the north component of the Wahba residual at the 12 epochs,
//   δV_N(t_j) = −g t_j δθ_E − (g Ω cosL t_j²/2) δψ + n_j ,
// a two-parameter least-squares fit with equal weights (the SVD solution linearized). Propagating
// each error source through that fit:
//   gyro ARW (integrated Brownian motion, g N ∫W): 0.197°;
//   VRW (n = VRW·W(t)): 0.038°;
//   static only: constant east bias σ_b/(Ω cosL) = 0.432°, RRW 0.404°, Gauss–Markov 0.337°;
//   rotating only: accel x/y bias 0.197° — it rotates with the table, so δV carries
//     ∫R(α̇s)∇ds ≠ 0 at epochs spaced 1/3 turn apart (it cancels only at whole turns);
//     RRW 0.033°, Gauss–Markov 0.040°, gyro constant bias 0.007° (per-source simulations,
//     300 runs; ARW, VRW and accel bias reproduce their closed forms to 2 %).
// Totals: rotating 0.286°, static 0.710°. docs/theory.md §8 quotes 0.25° and 0.74°. 1000-run checks
// (other seeds) gave rotating 0.280° [0.269°, 0.293°] and static 0.693° [0.664°, 0.724°]: both
// contain the derived figures and exclude the quoted ones. The static gap is 4 %; the rotating
// one (13 %) is of the size of the accel-bias term, but without it the total would be 0.207°, so
// the quoted 0.25° comes from a variant of §8 we could not reconstruct.
constexpr double kExpectedRotatingDeg = 0.286;
constexpr double kExpectedStaticDeg = 0.710;
constexpr double kDocRotatingDeg = 0.25;
constexpr double kDocStaticDeg = 0.74;

}  // namespace

TEST(CoarseAlignment, ErrorFreeDataRecoverTheTrueAttitudeStaticAndRotating) {
  const Parameters p = Parameters::reference();
  // Residual model errors: the ½Δθ×Δv sculling truncation on the rotating table is a constant
  // nav-frame acceleration ≈ α̇² Δt² g sinτ/12 ≈ 2e-8 m/s² (τ ≤ 0.6° here), i.e. a tilt-like error
  // of ≈ 2e-9 rad against g; static, only rounding (~1e-14). Bound 1e-7 rad.
  constexpr double kBound = 1e-7;
  for (bool rotating : {false, true}) {
    for (double heading_deg : {0.0, 37.0, 95.0, -135.0, 179.95, -179.95}) {
      SCOPED_TRACE(testing::Message() << "rotating=" << rotating << " heading=" << heading_deg);
      const SimulationConfig c = benchConfig(p, rotating, degToRad(heading_deg), degToRad(0.4), degToRad(-0.3));
      const AlignmentResult a = align(c, 1, kDuration);
      EXPECT_LT(a.phi.norm(), kBound);
      EXPECT_LT(std::abs(a.heading_error), kBound);  // across the ±180° wrap
    }
  }
}

// Epoch and end times come from the samples actually fed: a record that starts mid-way (t0 = 12.3 s)
// at 10 Hz, with a duration and epoch count whose targets j·T/7 fall 7–79 ms before the next
// sample boundary. Static, so error-free data leave only rounding (~1e-14). Taking T instead of
// the actual last-epoch time (+50 ms) in C_{n0}^n costs Ω·50 ms = 3.6e-6 rad; taking j·T/epochs
// instead of the boundary time in V^{n0}(t) tilts each vector by ≈ Ω cosL δt/2 ≈ 1e-6 rad.
TEST(CoarseAlignment, EpochsLandOnSampleBoundariesOfTheSamplesFed) {
  const Parameters p = Parameters::reference();
  SimulationConfig c = benchConfig(p, false, degToRad(-60.0), degToRad(0.2), degToRad(0.1));
  c.sample_rate = 10.0;
  const AlignmentResult a = align(c, 1, 143.95, 7, 123);
  EXPECT_LT(a.phi.norm(), 1e-9);
}

// Ten 0.1-s samples sum to 0.9999999999999999 s: the epoch at T = 1 s must still close on the
// tenth sample, not wait for an eleventh that lies past T.
TEST(CoarseAlignment, AccumulatedTimeRoundingDoesNotDelayAnEpoch) {
  const Parameters p = Parameters::reference();
  SimulationConfig c = benchConfig(p, false, 0.0, 0.0, 0.0);
  c.sample_rate = 10.0;
  ImuSimulator sim(c, 1);
  InertialCoarseAlignment alignment(p.site, 1.0, 2);
  int samples = 0;
  while (!alignment.complete() && samples < 20) {
    ImuSample sample = sim.next();
    sample.dt = 0.1;  // the simulator's t1 − t0 differences happen to sum exactly; a device's need not
    alignment.addSample(sample);
    ++samples;
  }
  EXPECT_EQ(samples, 10);
}

TEST(CoarseAlignment, IgnoresSamplesAfterCompletionAndRefusesEarlyQueries) {
  const Parameters p = Parameters::reference();
  SimulationConfig c = benchConfig(p, true, degToRad(10.0), 0.0, 0.0);
  c.errors = p.imu;
  ImuSimulator sim(c, 3);
  InertialCoarseAlignment alignment(p.site, 36.0);
  EXPECT_THROW(alignment.bodyToNav(), std::logic_error);
  while (!alignment.complete()) alignment.addSample(sim.next());
  EXPECT_NEAR(alignment.elapsed(), 36.0, 1e-9);
  const Eigen::Matrix3d at_end = alignment.bodyToNav();
  for (int k = 0; k < 100; ++k) alignment.addSample(sim.next());
  EXPECT_EQ(alignment.bodyToNav(), at_end);
  EXPECT_NEAR(alignment.elapsed(), 36.0, 1e-9);
  EXPECT_THROW(InertialCoarseAlignment(p.site, 36.0, 1), std::invalid_argument);
  EXPECT_THROW(InertialCoarseAlignment(p.site, 0.0), std::invalid_argument);
}

TEST(CoarseAlignment, RotatingTableHeadingAndTiltMatchTheErrorBudget) {
  const MonteCarlo mc = monteCarlo(true, kRuns);
  const Band band = rmsBand(radToDeg(mc.heading_rms), kRuns, kConfidence999);
  const Band band95 = rmsBand(radToDeg(mc.heading_rms), kRuns, kConfidence95);
  RecordProperty("heading_band95_deg", std::to_string(band95.lo) + " " + std::to_string(band95.hi));
  RecordProperty("heading_rms_deg", std::to_string(radToDeg(mc.heading_rms)));
  RecordProperty("tilt_rms_deg", std::to_string(radToDeg(mc.tilt_rms)));
  EXPECT_TRUE(band.contains(kExpectedRotatingDeg))
      << "RMS " << radToDeg(mc.heading_rms) << "°, band [" << band.lo << ", " << band.hi << "]";
  // The fine filter's prior (§8.1) is this prediction: the estimator's own RMS must agree with it.
  const Parameters p = Parameters::reference();
  CoarseSchedule sch;
  sch.duration = kDuration;
  sch.rotation_rate = p.schedule.rotation_rate;
  const double predicted = radToDeg(coarseHeadingBudget(p.imu, p.site, sch).total);
  RecordProperty("predicted_deg", std::to_string(predicted));
  EXPECT_TRUE(band.contains(predicted)) << predicted << "°, band [" << band.lo << ", " << band.hi << "]";
  // Not asserted: docs/theory.md §8's 0.25° lies outside the 95 % band of this and of larger
  // samples (1000 runs: 0.280° [0.269°, 0.293°]); the derivation above puts the gap in the
  // accel-bias term.
  RecordProperty("doc_figure_in_band95", band95.contains(kDocRotatingDeg) ? "yes" : "no");
  // §8: tilt ≈ 0.001° rotating (x/y accel biases average out over the turns). 1000 runs give
  // 0.0012° per axis; the 95 % band of 2·kRuns components is ±5 %, so [0.0008°, 0.0016°] is
  // generous while still catching a tilt that is wrong by a factor 1.5.
  EXPECT_GT(radToDeg(mc.tilt_rms), 0.0008);
  EXPECT_LT(radToDeg(mc.tilt_rms), 0.0016);
}

TEST(CoarseAlignment, StaticTableHeadingAndTiltMatchTheErrorBudget) {
  const MonteCarlo mc = monteCarlo(false, kRuns);
  const Band band = rmsBand(radToDeg(mc.heading_rms), kRuns, kConfidence999);
  const Band band95 = rmsBand(radToDeg(mc.heading_rms), kRuns, kConfidence95);
  RecordProperty("heading_band95_deg", std::to_string(band95.lo) + " " + std::to_string(band95.hi));
  RecordProperty("heading_rms_deg", std::to_string(radToDeg(mc.heading_rms)));
  RecordProperty("tilt_rms_deg", std::to_string(radToDeg(mc.tilt_rms)));
  EXPECT_TRUE(band.contains(kExpectedStaticDeg))
      << "RMS " << radToDeg(mc.heading_rms) << "°, band [" << band.lo << ", " << band.hi << "]";
  const Parameters p = Parameters::reference();
  CoarseSchedule sch;
  sch.duration = kDuration;
  const double predicted = radToDeg(coarseHeadingBudget(p.imu, p.site, sch).total);
  RecordProperty("predicted_deg", std::to_string(predicted));
  EXPECT_TRUE(band.contains(predicted)) << predicted << "°, band [" << band.lo << ", " << band.hi << "]";
  // "Near 0.74°" (§8): the derived 0.710° is 4 % below it; ±15 % leaves ≥ 3 standard errors
  // (3.5 %) on either side of the derived value.
  EXPECT_NEAR(radToDeg(mc.heading_rms), kDocStaticDeg, 0.15 * kDocStaticDeg);
  // Static tilt is the accel bias seen as a level error, ∇/g = 0.00574° per axis, plus the gyro
  // terms (≈ 0.003°): ≈ 0.0066° (§8: 0.007°). ±25 % is 10 standard errors of 2·kRuns components.
  EXPECT_NEAR(radToDeg(mc.tilt_rms), 0.0066, 0.25 * 0.0066);
}

// ---- The predicted σ of coarseHeadingBudget (docs/theory.md §8.1) against closed forms. ----
namespace {

// The heading is the t² coefficient b of a least-squares fit [t, t²] to the north residual at the
// epochs t_j = jT/n, scaled by 2/(g Ω cos L): the weights of b.
std::vector<double> fitWeights(double duration, int n) {
  Eigen::Matrix2d normal = Eigen::Matrix2d::Zero();
  for (int j = 1; j <= n; ++j) {
    const double t = duration * j / n;
    normal += Eigen::Vector2d(t, t * t) * Eigen::RowVector2d(t, t * t);
  }
  std::vector<double> w;
  for (int j = 1; j <= n; ++j) {
    const double t = duration * j / n;
    w.push_back(normal.inverse().row(1).dot(Eigen::Vector2d(t, t * t)));
  }
  return w;
}

// σ of δψ when the epochs' residuals have covariance cov(s, t) (s ≤ t), for a unit source.
template <class Cov>
double throughTheFit(double duration, int n, double latitude, Cov cov) {
  const std::vector<double> w = fitWeights(duration, n);
  double var = 0.0;
  for (int i = 1; i <= n; ++i) {
    for (int j = 1; j <= n; ++j) {
      const double s = duration * std::min(i, j) / n;
      const double t = duration * std::max(i, j) / n;
      var += w[static_cast<std::size_t>(i - 1)] * w[static_cast<std::size_t>(j - 1)] * cov(s, t);
    }
  }
  const double g = normalGravity(latitude, 0.0);
  return std::sqrt(var) / (0.5 * g * kEarthRate * std::cos(latitude));
}

Site siteAt(double latitude_deg) {
  Site s;
  s.latitude = degToRad(latitude_deg);
  return s;
}

}  // namespace

// White rate noise N on the horizontal gyros tilts the b0 frame by N·B(u), which integrates into
// δV_N(t) = g N ∫_0^t (t − u) dB(u): Cov(s, t) = g² N² (s² t/2 − s³/6) for s ≤ t. Propagated through
// the 12-epoch fit by hand (not through the code's kernel), it must be the code's ARW line; the z
// gyro adds N√T. The information bound N/(Ω cos L √T) (the best a gyrocompass can do with white
// noise over T) lies below it: the equal-weight fit spends some of the data on the tilt.
TEST(CoarseAlignmentPrediction, WhiteNoiseGyroIsIntegratedBrownianMotionThroughTheFit) {
  for (double lat : {0.0, 28.22, 48.1, 70.0}) {
    for (double duration : {36.0, 60.0, 144.0, 600.0}) {
      SCOPED_TRACE(testing::Message() << "lat " << lat << " T " << duration);
      ImuErrorModel m;
      m.gyro.arw = 0.008 * nf::units::kDegPerRootHour;
      const Site site = siteAt(lat);
      const double g = normalGravity(site.latitude, 0.0);
      const double n = m.gyro.arw;
      const double by_hand = throughTheFit(duration, 12, site.latitude, [&](double s, double t) {
        return g * g * n * n * (s * s * t / 2.0 - s * s * s / 6.0);
      });
      CoarseSchedule sch;
      sch.duration = duration;
      const CoarseHeadingBudget b = coarseHeadingBudget(m, site, sch);
      // The kernel is integrated by the midpoint rule over ≥ 4096 cells: O(1e-7) relative.
      EXPECT_NEAR(b.gyro_arw, by_hand, 1e-6 * by_hand);
      EXPECT_NEAR(b.vertical_gyro, n * std::sqrt(duration), 1e-12);
      EXPECT_NEAR(b.total, std::hypot(by_hand, n * std::sqrt(duration)), 1e-6 * b.total);
      const double bound = n / (std::sqrt(duration) * kEarthRate * std::cos(site.latitude));
      EXPECT_GT(b.gyro_arw, bound);
      // The excess is the fit's alone (12 equal-weight epochs, a tilt beside the heading), the
      // same factor for every T and latitude: 1.137.
      EXPECT_NEAR(b.gyro_arw / bound, 1.137, 0.001);
    }
  }
}

// A constant east drift σ_b reads as σ_b/(Ω cos L) of heading (§3.1) whatever the fit; with white
// noise beside it the two add in quadrature (independent sources). Turning through whole turns
// modulates the bias away.
TEST(CoarseAlignmentPrediction, TurnOnBiasIsTheGyrocompassFormulaAtRestAndCancelsTurning) {
  const Site site = siteAt(48.1);
  ImuErrorModel m;
  m.gyro.bias_sigma = 25.0 * nf::units::kDegPerHour;
  m.gyro.arw = 2.4 * nf::units::kDegPerRootHour;
  CoarseSchedule sch;
  sch.duration = 60.0;
  const CoarseHeadingBudget b = coarseHeadingBudget(m, site, sch);
  const double omega_h = kEarthRate * std::cos(site.latitude);
  EXPECT_NEAR(b.gyro_bias, m.gyro.bias_sigma / omega_h, 1e-9 * b.gyro_bias);
  EXPECT_NEAR(b.vertical_gyro, std::hypot(m.gyro.bias_sigma * 60.0, m.gyro.arw * std::sqrt(60.0)), 1e-12);
  const double g = normalGravity(site.latitude, 0.0);
  const double arw = throughTheFit(60.0, 12, site.latitude, [&](double s, double t) {
    return g * g * m.gyro.arw * m.gyro.arw * (s * s * t / 2.0 - s * s * s / 6.0);
  });
  EXPECT_NEAR(b.total, std::sqrt(arw * arw + std::pow(m.gyro.bias_sigma / omega_h, 2) + std::pow(b.vertical_gyro, 2)),
              1e-6 * b.total);
  // Such a gyro (an ADIS16405's figures) knows nothing of north after 60 s: far above π/√3.
  EXPECT_GT(b.total, noHeadingInformationSigma());

  sch.duration = 144.0;
  sch.rotation_rate = degToRad(10.0);  // four whole turns
  const CoarseHeadingBudget turning = coarseHeadingBudget(m, site, sch);
  sch.rotation_rate = 0.0;
  const CoarseHeadingBudget resting = coarseHeadingBudget(m, site, sch);
  EXPECT_LT(turning.gyro_bias, 0.05 * resting.gyro_bias);
  // White noise does not care how the table turns.
  EXPECT_NEAR(turning.gyro_arw, resting.gyro_arw, 1e-6 * resting.gyro_arw);
}

// Rate random walk: δV_N(t) = g K ∫_0^t (t−v)²/2 dB(v), so Cov(s, t) = g² K²/4 ∫_0^s a² (a + t − s)² da
// = g² K²/4 [s⁵/5 + (t − s) s⁴/2 + (t − s)² s³/3]. The walk's age at the coarse start is a constant
// of variance K²·age: it adds to the turn-on bias.
TEST(CoarseAlignmentPrediction, RateRandomWalkIsTheTripleIntegralThroughTheFit) {
  const Site site = siteAt(28.22);
  ImuErrorModel m;
  m.gyro.rrw = 0.8 * nf::units::kDegPerHourPerRootHour;
  const double g = normalGravity(site.latitude, 0.0);
  const double k = m.gyro.rrw;
  for (double duration : {60.0, 144.0}) {
    const double by_hand = throughTheFit(duration, 12, site.latitude, [&](double s, double t) {
      const double d = t - s;
      return g * g * k * k / 4.0 * (std::pow(s, 5) / 5.0 + d * std::pow(s, 4) / 2.0 + d * d * std::pow(s, 3) / 3.0);
    });
    CoarseSchedule sch;
    sch.duration = duration;
    sch.gyro_rrw_age = 80.0;
    const CoarseHeadingBudget b = coarseHeadingBudget(m, site, sch);
    EXPECT_NEAR(b.gyro_rrw, by_hand, 1e-5 * by_hand) << duration;
    EXPECT_NEAR(b.gyro_bias, k * std::sqrt(80.0) / (kEarthRate * std::cos(site.latitude)), 1e-9 * b.gyro_bias);
  }
}

// The Gauss–Markov line in its two limits: τ ≫ T is a turn-on bias of σ_GM, τ ≪ a cell is white noise
// of PSD 2σ²τ (the cell-exact kernel keeps it right even when τ is far below the cell width).
TEST(CoarseAlignmentPrediction, GaussMarkovTendsToBiasAndToWhiteNoise) {
  const Site site = siteAt(28.22);
  CoarseSchedule sch;
  sch.duration = 144.0;
  ImuErrorModel slow;
  slow.gyro.markov_sigma = 0.1 * nf::units::kDegPerHour;
  slow.gyro.markov_tau = 1e9;
  ImuErrorModel bias;
  bias.gyro.bias_sigma = slow.gyro.markov_sigma;
  EXPECT_NEAR(coarseHeadingBudget(slow, site, sch).gyro_markov, coarseHeadingBudget(bias, site, sch).gyro_bias,
              1e-5 * coarseHeadingBudget(bias, site, sch).gyro_bias);
  ImuErrorModel fast;
  fast.gyro.markov_tau = 1e-4;
  fast.gyro.markov_sigma = 0.008 * nf::units::kDegPerRootHour / std::sqrt(2.0 * fast.gyro.markov_tau);
  ImuErrorModel white;
  white.gyro.arw = 0.008 * nf::units::kDegPerRootHour;
  EXPECT_NEAR(coarseHeadingBudget(fast, site, sch).gyro_markov, coarseHeadingBudget(white, site, sch).gyro_arw,
              1e-3 * coarseHeadingBudget(white, site, sch).gyro_arw);
}

TEST(CoarseAlignmentPrediction, RefusesWhatHasNoAnswer) {
  const Parameters p = Parameters::reference();
  CoarseSchedule sch;
  sch.duration = 0.0;
  EXPECT_THROW(coarseHeadingBudget(p.imu, p.site, sch), std::invalid_argument);
  sch.duration = 60.0;
  sch.epochs = 1;
  EXPECT_THROW(coarseHeadingBudget(p.imu, p.site, sch), std::invalid_argument);
  sch.epochs = 12;
  EXPECT_THROW(coarseHeadingBudget(p.imu, siteAt(90.0), sch), std::invalid_argument);
  EXPECT_NEAR(noHeadingInformationSigma(), degToRad(103.923), degToRad(0.001));  // π/√3 = 103.923°
}

// The paper campaign's coarse alignment: 60 s at rest (fewer than three turns at 10 deg/s, so the
// bench does not turn during it). Its prediction, 0.72°, is what the campaign's fine filters now
// start from instead of the reference set's 1°; the real estimator's RMS must agree (400 runs,
// seeds fixed before the first run).
TEST(CoarseAlignment, SixtySecondsAtRestMatchTheirPrediction) {
  constexpr double kSixty = 60.0;
  const MonteCarlo mc = monteCarlo(false, kRuns, kSixty, 8103);
  const Band band = rmsBand(radToDeg(mc.heading_rms), kRuns, kConfidence999);
  const Band band95 = rmsBand(radToDeg(mc.heading_rms), kRuns, kConfidence95);
  RecordProperty("heading_band95_deg", std::to_string(band95.lo) + " " + std::to_string(band95.hi));
  RecordProperty("heading_rms_deg", std::to_string(radToDeg(mc.heading_rms)));
  const Parameters p = Parameters::reference();
  CoarseSchedule sch;
  sch.duration = kSixty;
  const double predicted = radToDeg(coarseHeadingBudget(p.imu, p.site, sch).total);
  RecordProperty("predicted_deg", std::to_string(predicted));
  EXPECT_TRUE(band.contains(predicted)) << predicted << "°, band [" << band.lo << ", " << band.hi << "]";
  // Not the 1° the fine filter assumed before: the band excludes it.
  EXPECT_FALSE(band.contains(1.0));
}
