// Strapdown mechanization (docs/theory.md §9.1, §9.2) against the simulator's exact truth.
#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>

#include "nf/core/units.h"
#include "nf/estimation/earth.h"
#include "nf/estimation/imu_simulator.h"
#include "nf/estimation/rotation.h"
#include "nf/estimation/strapdown.h"

using namespace nf::est;
using nf::units::degToRad;

namespace {

constexpr double kLatitude = 28.22 * nf::units::kRadPerDeg;
constexpr double kRate = 100.0;  // Hz
constexpr double kDt = 1.0 / kRate;
constexpr double kTableRate = 10.0 * nf::units::kDegPerSecond;
constexpr double kPitch = 0.3 * nf::units::kRadPerDeg;
constexpr double kRoll = -0.2 * nf::units::kRadPerDeg;

SimulationConfig benchConfig(const TableMotion& motion) {
  SimulationConfig c;  // default ImuErrorModel: every error source zero
  c.site.latitude = kLatitude;
  c.motion = motion;
  c.sample_rate = kRate;
  c.table_heading = degToRad(37.0);
  c.table_pitch = kPitch;
  c.table_roll = kRoll;
  return c;
}

// φ from E = C_true Ĉ^T (docs/theory.md §1.4).
Eigen::Vector3d attitudeError(const Eigen::Matrix3d& c_true, const Eigen::Matrix3d& c_est) {
  return veeSkewPart(c_true * c_est.transpose());
}

struct RunResult {
  double max_phi = 0.0;  ///< max over the run of |φ| [rad]
  double max_v = 0.0;    ///< max over the run of |V_NE| [m/s]
  Eigen::Vector2d final_v = Eigen::Vector2d::Zero();
};

// Error-free data, mechanization started at the true attitude: every deviation is the algorithm's.
RunResult runErrorFree(const SimulationConfig& config, double duration) {
  ImuSimulator sim(config, 1);
  Strapdown sd(config.site, Eigen::Quaterniond(sim.bodyToNav()));
  RunResult r;
  const long n = std::lround(duration * config.sample_rate);
  for (long k = 0; k < n; ++k) {
    const ImuSample s = sim.next();
    sd.update(s.dtheta, s.dv, s.dt);
    r.max_phi = std::max(r.max_phi, attitudeError(sim.bodyToNav(), sd.bodyToNav()).norm());
    r.max_v = std::max(r.max_v, sd.velocityNe().norm());
  }
  r.final_v = sd.velocityNe();
  return r;
}

// The first angle increments are exact to rounding; 6e4 quaternion products and normalizations
// accumulate at worst ~1e-16 each, i.e. ~1e-11 rad in 600 s. The coning correction itself is much
// larger: (1/12)|Δθ_{k−1}×Δθ_k| ≈ α̇² Ω cosL Δt³/12 per sample, ≈ 1e-8 rad over 600 s on the
// rotating table (dropping it gives 9.8e-9, checked), so this bound sees a missing/wrong-sign
// coning term and wrong-side Earth-rate rotation, which the 1e-6 acceptance bound would not.
constexpr double kAttitudeRoundingBound = 1e-9;

}  // namespace

// Issue acceptance: rotating table, error-free data, 600 s, |φ| < 1e-6 rad.
TEST(Strapdown, ErrorFreeRotatingTableKeepsTheTrueAttitudeAndZeroVelocity) {
  const RunResult r = runErrorFree(benchConfig(TableMotion::continuous(kTableRate, 0.4)), 600.0);
  EXPECT_LT(r.max_phi, 1e-6);
  EXPECT_LT(r.max_phi, kAttitudeRoundingBound);
  // Velocity: the ½Δθ×Δv form truncates the rotation of Δv at second order. For a body turning at
  // α̇ about the table axis with f^b rotating in the body, the residual per sample is
  // (Δt³/12) α̇ (α̇ g sinτ + ~Ω cosL g), τ = tilt of the table axis (0.36°), i.e. a constant
  // nav-frame acceleration of ≈ 1.66e-8 m/s²: ≈ 1.0e-5 m/s after 600 s (Coriolis turns it by only
  // 2Ω sinL T = 0.04 rad). Bound: 2× that. The attitude error adds g·|φ|·T < 6e-8 m/s.
  const double tilt = std::acos(std::cos(kPitch) * std::cos(kRoll));
  const double g = normalGravity(kLatitude, 0.0);
  const double sculling_residual =
      kDt * kDt / 12.0 * kTableRate * (kTableRate * std::sin(tilt) + kEarthRate * std::cos(kLatitude)) * g * 600.0;
  EXPECT_LT(r.max_v, 2.0 * sculling_residual);
  EXPECT_LT(r.max_v, 2.0e-5);  // the same bound in numbers (sculling_residual = 9.93e-6 m/s)
}

TEST(Strapdown, ErrorFreeStaticTableKeepsTheTrueAttitudeAndZeroVelocity) {
  const RunResult r = runErrorFree(benchConfig(TableMotion::fixed(0.4)), 600.0);
  EXPECT_LT(r.max_phi, kAttitudeRoundingBound);
  // Static: the body does not turn in n, so the only velocity residual is the O((ΩΔt)²) part of the
  // ζ/Δθ rotations, ~Ω² Δt² g/12 ≈ 4e-13 m/s² (≈ 3e-10 m/s in 600 s), plus rounding of the
  // 0.1 m/s vertical increments (≈ 1e-17 per sample). Bound 1e-8 m/s: margin ~20 here and five
  // decades below the missing −½[ζ×] error (next test).
  EXPECT_LT(r.max_v, 1e-8);
}

TEST(Strapdown, ErrorFreeTwoPositionProfileKeepsTheTrueAttitudeAndZeroVelocity) {
  const RunResult r = runErrorFree(benchConfig(TableMotion::twoPosition(300.0, 18.0, 0.4)), 600.0);
  EXPECT_LT(r.max_phi, kAttitudeRoundingBound);
  // The 18-s flip turns at π/18 rad/s = 10 deg/s, so it collects the rotating-table sculling
  // residual for 18 s only: ≈ 1.0e-5 · 18/600 = 3e-7 m/s, plus the rate steps at the flip edges
  // (the two-sample coning/sculling sees one sample of rate discontinuity each). Bound 1e-6 m/s.
  EXPECT_LT(r.max_v, 1e-6);
}

// Regression for §9.2: without −½[ζ×] the ½Δθ×Δv term leaves ½(ω_ie × f^n)Δt per sample, a fake
// east acceleration Ω cosL g Δt/2 = 3.1e-6 m/s² at 100 Hz, i.e. V_E ≈ 1.9e-3 m/s after 600 s
// (confirmed by deleting the term: V_E = 1.887e-3 m/s static, 1.896e-3 m/s rotating). The bounds
// are those of the error-free tests above: 1e-8 m/s static, the 2e-5 m/s sculling bound rotating.
TEST(Strapdown, NavFrameRotationTermCancelsTheFakeEastAcceleration) {
  const double g = normalGravity(kLatitude, 0.0);
  const double fake_east_velocity = kEarthRate * std::cos(kLatitude) * g * kDt / 2.0 * 600.0;
  ASSERT_GT(fake_east_velocity, 1.8e-3);  // the effect the bounds below must exclude

  const RunResult fixed = runErrorFree(benchConfig(TableMotion::fixed(0.4)), 600.0);
  EXPECT_LT(std::abs(fixed.final_v.y()), 1e-8);
  const RunResult rotating = runErrorFree(benchConfig(TableMotion::continuous(kTableRate)), 600.0);
  EXPECT_LT(std::abs(rotating.final_v.y()), 2.0e-5);
}

// §1.4: Ĉ = (I − [φ×]) C, so the correction Ĉ ← exp([φ×]) Ĉ restores C.
TEST(Strapdown, CorrectAttitudeAppliesThePhiAngleOnTheNavSide) {
  const Eigen::Matrix3d c_true = dcmFromEuler(degToRad(123.0), degToRad(1.5), degToRad(-2.0));
  const Eigen::Vector3d phi(2e-3, -1e-3, 5e-3);
  const Eigen::Matrix3d c_est = dcmFromRotationVector(-phi) * c_true;
  // The error read back with the §1.4 recipe is φ (to second order in |φ|).
  ASSERT_LT((attitudeError(c_true, c_est) - phi).norm(), phi.squaredNorm());

  Strapdown sd(Site{kLatitude, 0.0}, Eigen::Quaterniond(c_est));
  sd.correctAttitude(phi);
  EXPECT_LT((sd.bodyToNav() - c_true).norm(), 1e-14);
  EXPECT_LT(attitudeError(c_true, sd.bodyToNav()).norm(), 1e-14);

  // With the opposite sign convention the "correction" would double the error instead.
  Strapdown wrong_sign(Site{kLatitude, 0.0}, Eigen::Quaterniond(c_est));
  wrong_sign.correctAttitude(-phi);
  EXPECT_NEAR(attitudeError(c_true, wrong_sign.bodyToNav()).norm(), 2.0 * phi.norm(), 1e-4 * phi.norm());
}

TEST(Strapdown, CorrectVelocitySubtractsTheEstimatedError) {
  Strapdown sd(Site{kLatitude, 0.0}, Eigen::Quaterniond::Identity());
  sd.correctVelocity(Eigen::Vector2d(0.25, -0.5));
  EXPECT_EQ(sd.velocityNe(), Eigen::Vector2d(-0.25, 0.5));
}

// A constant gyro bias ε on a static IMU: the linear error model φ̇ = −ω_ie^n × φ − C ε (§4.1 with
// the §1.4 sign) has, for φ(0) = 0, b = C ε, ω = Ω u, the closed form
//   φ(t) = −[ t b − (1 − cos Ωt)/Ω (u × b) + (t − sin Ωt/Ω) u × (u × b) ].
TEST(Strapdown, ConstantGyroBiasDriftsAsTheLinearErrorModelPredicts) {
  const SimulationConfig config = benchConfig(TableMotion::fixed(0.4));
  ImuSimulator sim(config, 1);
  const Eigen::Matrix3d c_b_n = sim.bodyToNav();
  Strapdown sd(config.site, Eigen::Quaterniond(c_b_n));
  // Small against the Earth rate (Ω/|ε| ≈ 40), so the Earth-rate coupling (≈ ΩT/2 |φ|) stands
  // far above the terms the linear model neglects (below).
  const Eigen::Vector3d eps = Eigen::Vector3d(0.1, -0.2, 0.3) * nf::units::kDegPerHour;
  const Eigen::Vector3d b = c_b_n * eps;
  const Eigen::Vector3d u = earthRateNed(kLatitude) / kEarthRate;

  const double duration = 600.0;
  const long n = std::lround(duration * kRate);
  for (long k = 0; k < n; ++k) {
    ImuSample s = sim.next();
    sd.update(s.dtheta + eps * s.dt, s.dv, s.dt);
  }
  const double t = sim.time();
  const double x = kEarthRate * t;
  const Eigen::Vector3d predicted =
      -(t * b - (1.0 - std::cos(x)) / kEarthRate * u.cross(b) + (t - std::sin(x) / kEarthRate) * u.cross(u.cross(b)));
  const Eigen::Vector3d phi = attitudeError(sim.bodyToNav(), sd.bodyToNav());

  // What the linear model neglects: here E = exp(−[ω^n×]t) C exp([ω^b×]t) exp(−[(ω^b+ε)×]t) C^T
  // exp([ω^n×]t), and the first term of exp(X)exp(Y) (Baker–Campbell–Hausdorff) that is quadratic
  // in ε is t³/12 [ε,[ε,ω^b]], at most |ε|² Ω t³/12 ≈ 4.3e-9 rad; reading φ off E with vee(skew)
  // costs |φ|³/6 ≈ 2e-10 rad. Measured difference 4.28e-9 rad; bound 2× their sum.
  const double nonlinear = eps.squaredNorm() * kEarthRate * t * t * t / 12.0 + std::pow(predicted.norm(), 3) / 6.0;
  EXPECT_LT((phi - predicted).norm(), 2.0 * nonlinear);
  // The Earth-rate coupling matters: the plain −b t misses it by ≈ ΩT/2 |b t| ≈ 2.4e-5 rad.
  EXPECT_GT((phi + b * t).norm(), 1e3 * nonlinear);
}
