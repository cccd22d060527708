// ImuSimulator (docs/theory.md §2.4): exact truth increments checked against closed forms and an
// independent quadrature; stochastic error terms checked against their statistics with bounds
// derived in each test; determinism of the seeded generator.
#include "nf/estimation/imu_simulator.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <vector>

#include "nf/core/units.h"
#include "nf/estimation/earth.h"
#include "nf/estimation/lever_arm.h"
#include "nf/estimation/parameters.h"
#include "nf/estimation/rotation.h"

namespace nf::est {
namespace {

constexpr double kPi = units::kPi;

SimulationConfig errorFreeConfig(double rate_hz) {
  SimulationConfig c;
  c.site.latitude = units::degToRad(28.22);
  c.site.height = 120.0;
  c.sample_rate = rate_hz;
  return c;  // ImuErrorModel defaults are all zero
}

std::vector<ImuSample> simulate(const SimulationConfig& config, std::uint64_t seed, int n) {
  ImuSimulator sim(config, seed);
  std::vector<ImuSample> out;
  out.reserve(static_cast<std::size_t>(n));
  for (int k = 0; k < n; ++k) out.push_back(sim.next());
  return out;
}

// ---------------------------------------------------------------------------------------------
// (a) Error-free static level IMU.

TEST(ImuSimulatorTruth, StaticLevelMatchesEarthRateAndGravityClosedForm) {
  const double lat = units::degToRad(28.22);
  for (double heading_deg : {0.0, 37.0, -120.0}) {
    SimulationConfig c = errorFreeConfig(25.0);
    c.table_heading = units::degToRad(heading_deg);
    const double psi = c.table_heading;
    // Level table at heading ψ: C_n^b = Rz(ψ)^T, so ω^b = Ω [cosL cosψ, −cosL sinψ, −sinL].
    const double w_x = kEarthRate * std::cos(lat) * std::cos(psi);
    const double w_y = -kEarthRate * std::cos(lat) * std::sin(psi);
    const double w_z = -kEarthRate * std::sin(lat);
    const double g = normalGravity(lat, c.site.height);
    ImuSimulator sim(c, 7);
    for (int k = 0; k < 500; ++k) {
      const ImuSample s = sim.next();
      const Eigen::Vector3d rate = s.dtheta / s.dt;
      EXPECT_NEAR(rate.x(), w_x, 1e-19);
      EXPECT_NEAR(rate.y(), w_y, 1e-19);
      EXPECT_NEAR(rate.z(), w_z, 1e-19);
      const Eigen::Vector3d f = s.dv / s.dt;
      EXPECT_NEAR(f.x(), 0.0, 1e-15);
      EXPECT_NEAR(f.y(), 0.0, 1e-15);
      EXPECT_NEAR(f.z(), -g, 1e-14);  // specific force points up: −g along the down axis
      EXPECT_EQ(s.table_angle, 0.0);
    }
  }
  // Independent anchor for g at the reference latitude (docs/theory.md §1.3, 6 decimals).
  EXPECT_NEAR(normalGravity(lat, 0.0), 9.791881, 1e-6);
}

TEST(ImuSimulatorTruth, SampleTimingSequenceAndUnwrappedTableAngle) {
  SimulationConfig c = errorFreeConfig(25.0);
  const double w0 = units::degToRad(10.0);
  c.motion = TableMotion::continuous(w0, 0.3);
  ImuSimulator sim(c, 1);
  for (std::uint64_t k = 0; k < 2500; ++k) {  // 100 s: almost three turns
    const ImuSample s = sim.next();
    EXPECT_EQ(s.seq, k);
    EXPECT_EQ(s.t, static_cast<double>(k + 1) / 25.0);
    EXPECT_NEAR(s.dt, 0.04, 1e-13);
    EXPECT_NEAR(s.table_angle, 0.3 + w0 * s.t, 1e-12);  // unwrapped: grows past 2π
    EXPECT_EQ(sim.time(), s.t);
  }
  EXPECT_GT(sim.config().motion.angle(sim.time()), 4.0 * kPi);
}

// ---------------------------------------------------------------------------------------------
// (b) Rotating table.

// docs/theory.md §6.1: over one full turn at constant rate ∫Rz(α)^T dt = T_c diag(0,0,1), so
// ΣΔθ = [0,0,2π] + T_c (a·ω_ie) e_z with a the table axis in NED (§1.2 closed form).
TEST(ImuSimulatorTruth, FullTurnSumMatchesExtendedObservationClosedForm) {
  SimulationConfig c = errorFreeConfig(100.0);
  const double psi0 = units::degToRad(40.0);
  const double theta0 = units::degToRad(3.0);
  const double gamma0 = units::degToRad(-2.0);
  c.table_heading = psi0;
  c.table_pitch = theta0;
  c.table_roll = gamma0;
  const double w0 = units::degToRad(10.0);
  c.motion = TableMotion::continuous(w0);
  const double t_c = 2.0 * kPi / w0;  // 36 s = 3600 samples
  const std::vector<ImuSample> samples = simulate(c, 3, 3600);

  const double lat = c.site.latitude;
  const Eigen::Vector3d a(std::cos(psi0) * std::sin(theta0) * std::cos(gamma0) + std::sin(psi0) * std::sin(gamma0),
                          std::sin(psi0) * std::sin(theta0) * std::cos(gamma0) - std::cos(psi0) * std::sin(gamma0),
                          std::cos(theta0) * std::cos(gamma0));
  const double a_dot_w = kEarthRate * (std::cos(lat) * a.x() - std::sin(lat) * a.z());
  const double a_dot_f = -normalGravity(lat, c.site.height) * a.z();

  Eigen::Vector3d sum_dtheta = Eigen::Vector3d::Zero();
  Eigen::Vector3d sum_dv = Eigen::Vector3d::Zero();
  for (const ImuSample& s : samples) {
    sum_dtheta += s.dtheta;
    sum_dv += s.dv;
  }
  EXPECT_NEAR(samples.back().t, t_c, 1e-12);
  EXPECT_NEAR(sum_dtheta.x(), 0.0, 1e-12);
  EXPECT_NEAR(sum_dtheta.y(), 0.0, 1e-12);
  EXPECT_NEAR(sum_dtheta.z(), 2.0 * kPi + t_c * a_dot_w, 1e-12);
  EXPECT_NEAR(sum_dv.x(), 0.0, 1e-10);
  EXPECT_NEAR(sum_dv.y(), 0.0, 1e-10);
  EXPECT_NEAR(sum_dv.z(), t_c * a_dot_f, 1e-10);
}

// Table angle of the two-position profile, written out from docs/theory.md §4.3 (not TableMotion).
struct FlipProfile {
  double t1;
  double duration;
  double angle(double t) const {
    if (t <= t1) return 0.0;
    if (t >= t1 + duration) return kPi;
    return kPi * (t - t1) / duration;
  }
  double rate(double t) const { return (t > t1 && t < t1 + duration) ? kPi / duration : 0.0; }
};

// ω_ib^b(t) and f^b(t) straight from C_b^n(t) = C_r^n Rz(α) C_b^table (§4.3 with a mounting
// rotation); the table rate α̇ e_z acts in the table frame.
struct BodyRates {
  Eigen::Vector3d omega;
  Eigen::Vector3d f;
};

BodyRates bodyRates(const SimulationConfig& c, const FlipProfile& p, double t) {
  const Eigen::Matrix3d c_r_n = dcmFromEuler(c.table_heading, c.table_pitch, c.table_roll);
  const Eigen::Matrix3d c_b_table = dcmFromRotationVector(c.mounting_misalignment);
  const Eigen::Matrix3d c_b_n = c_r_n * rotZ(p.angle(t)) * c_b_table;
  const Eigen::Vector3d w_ie = earthRateNed(c.site.latitude);
  const Eigen::Vector3d f_n = specificForceAtRestNed(c.site.latitude, c.site.height);
  return {c_b_n.transpose() * w_ie + c_b_table.transpose() * Eigen::Vector3d(0.0, 0.0, p.rate(t)),
          c_b_n.transpose() * f_n};
}

// Composite Simpson with `intervals` (even) sub-intervals on [a, b], accumulated in long double.
template <typename F>
Eigen::Matrix<long double, 3, 1> simpson(F f, double a, double b, int intervals) {
  const long double h = (static_cast<long double>(b) - a) / intervals;
  Eigen::Matrix<long double, 3, 1> acc = Eigen::Matrix<long double, 3, 1>::Zero();
  for (int i = 0; i <= intervals; ++i) {
    const double t = static_cast<double>(a + i * h);
    const long double w = (i == 0 || i == intervals) ? 1.0L : (i % 2 == 1 ? 4.0L : 2.0L);
    acc += w * f(t).template cast<long double>();
  }
  return acc * (h / 3.0L);
}

// Integrate over (t0, t1], splitting at the flip edges so that every piece is smooth.
void quadrature(const SimulationConfig& c, const FlipProfile& p, double t0, double t1, Eigen::Vector3d& dtheta,
                Eigen::Vector3d& dv) {
  std::vector<double> edges{t0};
  for (double e : {p.t1, p.t1 + p.duration}) {
    if (e > t0 && e < t1) edges.push_back(e);
  }
  edges.push_back(t1);
  Eigen::Matrix<long double, 3, 1> th = Eigen::Matrix<long double, 3, 1>::Zero();
  Eigen::Matrix<long double, 3, 1> v = Eigen::Matrix<long double, 3, 1>::Zero();
  for (std::size_t i = 0; i + 1 < edges.size(); ++i) {
    // Evaluate inside the piece only, so the rate discontinuity at the edges is never sampled.
    const double lo = edges[i];
    const double hi = edges[i + 1];
    const FlipProfile q = p;
    auto omega = [&](double t) { return bodyRates(c, q, std::min(std::max(t, lo + 1e-15), hi - 1e-15)).omega; };
    auto force = [&](double t) { return bodyRates(c, q, t).f; };
    th += simpson(omega, lo, hi, 1000);
    v += simpson(force, lo, hi, 1000);
  }
  dtheta = th.cast<double>();
  dv = v.cast<double>();
}

void expectMatchesQuadrature(const SimulationConfig& c, const FlipProfile& p, int first, int last) {
  ImuSimulator sim(c, 11);
  for (int k = 0; k <= last; ++k) {
    const ImuSample s = sim.next();
    if (k < first) continue;
    Eigen::Vector3d dtheta_ref;
    Eigen::Vector3d dv_ref;
    quadrature(c, p, s.t - s.dt, s.t, dtheta_ref, dv_ref);
    // The Earth-rate part is ~7e-7 rad per sample and the sinc factor of a first-order scheme
    // would err by ~1e-10: 2e-15 leaves room only for rounding. The reference's flip edges are
    // doubles (t1 + duration rounds by ~ulp(t)), which moves its table term by up to α̇·ulp(t).
    const double edge_rounding = 2.0 * (kPi / p.duration) * std::numeric_limits<double>::epsilon() * s.t;
    for (int i = 0; i < 3; ++i) {
      EXPECT_NEAR(s.dtheta[i], dtheta_ref[i], 2e-15 + edge_rounding) << "sample " << k << " axis " << i;
      EXPECT_NEAR(s.dv[i], dv_ref[i], 2e-14) << "sample " << k << " axis " << i;
    }
    EXPECT_NEAR(s.table_angle, p.angle(s.t), 1e-15);
  }
}

SimulationConfig tiltedMisalignedFlip(double flip_time, double flip_duration) {
  SimulationConfig c = errorFreeConfig(100.0);
  c.table_heading = units::degToRad(-65.0);
  c.table_pitch = units::degToRad(4.0);
  c.table_roll = units::degToRad(-2.5);
  c.mounting_misalignment = Eigen::Vector3d(0.02, -0.03, 0.01);
  c.motion = TableMotion::twoPosition(flip_time, flip_duration);
  return c;
}

TEST(ImuSimulatorTruth, TwoPositionFlipMatchesQuadratureAcrossBreakpoints) {
  // The flip starts inside sample 100 ([1.00, 1.01]) and ends inside sample 150; a fast flip
  // (2π rad/s) makes the within-sample rotation large enough to expose any approximation.
  const FlipProfile p{1.0037, 0.5};
  expectMatchesQuadrature(tiltedMisalignedFlip(p.t1, p.duration), p, 97, 153);
}

TEST(ImuSimulatorTruth, FlipEntirelyInsideOneSampleMatchesQuadrature) {
  const FlipProfile p{1.0021, 0.0051};  // both edges inside sample 100
  expectMatchesQuadrature(tiltedMisalignedFlip(p.t1, p.duration), p, 98, 102);
}

TEST(ImuSimulatorTruth, AlignedLevelFlipMatchesQuadrature) {
  SimulationConfig c = errorFreeConfig(100.0);
  c.table_heading = units::degToRad(12.0);
  const FlipProfile p{0.2549, 0.3};
  c.motion = TableMotion::twoPosition(p.t1, p.duration);
  expectMatchesQuadrature(c, p, 20, 60);
}

TEST(ImuSimulatorTruth, BodyToNavFollowsTableAngle) {
  SimulationConfig c = tiltedMisalignedFlip(0.5, 1.0);
  ImuSimulator sim(c, 5);
  for (int k = 0; k < 80; ++k) sim.next();  // t = 0.8 s: mid-flip, α = 0.3π
  const Eigen::Matrix3d expected = dcmFromEuler(c.table_heading, c.table_pitch, c.table_roll) * rotZ(0.3 * kPi) *
                                   dcmFromRotationVector(c.mounting_misalignment);
  EXPECT_LT((sim.bodyToNav() - expected).cwiseAbs().maxCoeff(), 1e-14);
  EXPECT_LT((sim.tableToNav() - dcmFromEuler(c.table_heading, c.table_pitch, c.table_roll)).norm(), 1e-15);
  EXPECT_EQ(sim.trueTableHeading(), c.table_heading);
}

// ---------------------------------------------------------------------------------------------
// (c) Statistics. Errors are the difference to an error-free twin (whose truth is tested above).

std::vector<Eigen::Vector3d> gyroErrors(const SimulationConfig& noisy, std::uint64_t seed, int n,
                                        std::vector<Eigen::Vector3d>* dv_errors = nullptr) {
  SimulationConfig clean = noisy;
  clean.errors = ImuErrorModel{};
  ImuSimulator a(noisy, seed);
  ImuSimulator b(clean, seed);
  std::vector<Eigen::Vector3d> out;
  for (int k = 0; k < n; ++k) {
    const ImuSample s = a.next();
    const ImuSample t = b.next();
    out.emplace_back(s.dtheta - t.dtheta);
    if (dv_errors) dv_errors->push_back(s.dv - t.dv);
  }
  return out;
}

// For n iid N(0, σ²) values, the mean square over σ² is χ²_n/n: mean 1, std sqrt(2/n). A 5σ
// bound fails by chance with probability ~6e-7, yet catches any wrong scale factor (√Δt vs Δt).
double chiSquareBound(std::size_t n) {
  return 5.0 * std::sqrt(2.0 / static_cast<double>(n));
}

// Lever arm (docs/theory.md §6.6) against the closed forms: the same world with and without r, so
// everything else cancels exactly and the difference is the lever-arm term alone.
TEST(ImuSimulatorLeverArm, ContinuousRotationAddsTheCentripetalOmegaSquaredR) {
  const double omega = units::degToRad(10.0);
  SimulationConfig c = errorFreeConfig(100.0);
  c.motion = TableMotion::continuous(omega, 0.3);
  c.table_pitch = units::degToRad(0.4);
  const std::vector<ImuSample> base = simulate(c, 1, 500);
  c.lever_arm = Eigen::Vector3d(0.1, -0.05, 0.2);
  const std::vector<ImuSample> arm = simulate(c, 1, 500);
  // −ω² r⊥ (r's component along the axis z feels nothing); 0.1 m at 10 deg/s is 3.05 mm/s² in x.
  const Eigen::Vector3d expected = -omega * omega * Eigen::Vector3d(0.1, -0.05, 0.0);
  EXPECT_NEAR(expected.x(), -3.0462e-3, 1e-7);
  for (std::size_t k = 0; k < base.size(); ++k) {
    const Eigen::Vector3d f = (arm[k].dv - base[k].dv) / arm[k].dt;
    // Rounding of the sums only: ~1e-16 m/s per increment against 3e-5 m/s.
    EXPECT_NEAR((f - expected).norm(), 0.0, 1e-9) << "sample " << k;
    EXPECT_EQ(arm[k].dtheta, base[k].dtheta);  // a lever arm does not turn the gyros
  }
}

TEST(ImuSimulatorLeverArm, FlipStartAndEndKickTheVelocityByTheRateStepTimesR) {
  // Flip of 180° in 18 s starting at 1.005 s (inside a sample): rate steps 0 → π/18 → 0.
  const double flip_time = 1.005;
  const double flip_duration = 18.0;
  const double rate = kPi / flip_duration;
  SimulationConfig c = errorFreeConfig(100.0);
  c.motion = TableMotion::twoPosition(flip_time, flip_duration);
  const int n = 2100;
  const std::vector<ImuSample> base = simulate(c, 1, n);
  const Eigen::Vector3d r(0.1, 0.0, 0.0);
  c.lever_arm = r;
  const std::vector<ImuSample> arm = simulate(c, 1, n);
  // Tangential ω̇ u × r: the step up gives +rate·r along y (u = z), the step down the opposite;
  // centripetal −ω² r while turning, ∫ = ω² · flip_duration.
  Eigen::Vector3d up = Eigen::Vector3d::Zero();
  Eigen::Vector3d total = Eigen::Vector3d::Zero();
  for (int k = 0; k < n; ++k) {
    const Eigen::Vector3d d = arm[static_cast<std::size_t>(k)].dv - base[static_cast<std::size_t>(k)].dv;
    if (k <= 100) up += d;  // through t = 1.01 s: the start edge and 5 ms of turning
    total += d;
  }
  EXPECT_NEAR(up.y(), rate * r.x(), 1e-12);
  EXPECT_NEAR(up.x(), -rate * rate * r.x() * 0.005, 1e-12);
  EXPECT_NEAR(total.y(), 0.0, 1e-12);
  EXPECT_NEAR(total.x(), -rate * rate * r.x() * flip_duration, 1e-10);
}

TEST(ImuSimulatorLeverArm, DrivenTableSeesTheSameTermsFromItsKnots) {
  // Spin-up at constant ω̇ sampled by knots: the sum of the tangential kicks is the final rate
  // times u × r, the centripetal ∫ω² dt of a linear ramp is ω_end² T / 3.
  SimulationConfig c = errorFreeConfig(100.0);
  const Eigen::Vector3d r(0.0, 0.2, 0.0);
  auto run = [&](const Eigen::Vector3d& lever) {
    c.lever_arm = lever;
    ImuSimulator sim(c, 1);
    const double acc = units::degToRad(5.0);  // rad/s²
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    double alpha = 0.0;
    for (int k = 0; k < 200; ++k) {
      // Ten knots per sample: α of the ramp at each (linear between them, as the simulator takes).
      std::vector<AnglePoint> knots;
      for (int j = 0; j <= 10; ++j) {
        const double t = (k + j / 10.0) / 100.0;
        knots.push_back({t, 0.5 * acc * t * t});
      }
      sum += sim.nextDriven(knots.data(), knots.size()).dv;
      alpha = knots.back().alpha;
    }
    return std::make_pair(sum, alpha);
  };
  const auto [base, a0] = run(Eigen::Vector3d::Zero());
  const auto [arm, a1] = run(r);
  // The knots make ω a staircase of 1 ms steps at the steps' mid times: the last step's rate is
  // ω̇ (T − h/2), and Σ ω² h is the midpoint rule of ∫ω̇² t² dt = ω̇² (T³/3 − h² T/12).
  const double acc = units::degToRad(5.0);
  const double t_end = 2.0;
  const double h = 0.001;
  const double rate_end = acc * (t_end - 0.5 * h);
  const double int_rate_sq = acc * acc * (t_end * t_end * t_end / 3.0 - h * h * t_end / 12.0);
  const Eigen::Vector3d d = arm - base;
  EXPECT_EQ(a0, a1);
  // u × r = z × 0.2 y = −0.2 x; u × (u × r) = −r.
  EXPECT_NEAR(d.x(), -rate_end * 0.2, 1e-12);
  EXPECT_NEAR(d.y(), -0.2 * int_rate_sq, 1e-12);
  EXPECT_NEAR(d.z(), 0.0, 1e-15);
}

TEST(ImuSimulatorLeverArm, TheTermFunctionsAreTheClosedForms) {
  const Eigen::Vector3d u = Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d r(0.1, 0.0, 0.3);
  const Eigen::Vector3d f = leverArmSpecificForce(u, r, 0.2, 0.5);
  EXPECT_NEAR(f.x(), -0.2 * 0.2 * 0.1, 1e-15);  // centripetal ω² r toward the axis
  EXPECT_NEAR(f.y(), 0.5 * 0.1, 1e-15);         // tangential ω̇ r
  EXPECT_NEAR(f.z(), 0.0, 1e-15);
  const Eigen::Vector3d dv = leverArmVelocityIncrement(u, r, 0.5, 0.04 * 2.0);
  EXPECT_NEAR(dv.x(), -0.08 * 0.1, 1e-15);
  EXPECT_NEAR(dv.y(), 0.05, 1e-15);
}

TEST(ImuSimulatorStatistics, ArwIncrementsHaveStdNRootDt) {
  SimulationConfig c = errorFreeConfig(100.0);
  c.errors.gyro.arw = Parameters::reference().imu.gyro.arw;
  const double sigma = c.errors.gyro.arw * std::sqrt(0.01);
  std::vector<double> v;
  for (const Eigen::Vector3d& e : gyroErrors(c, 2024, 60000)) {
    for (int i = 0; i < 3; ++i) v.push_back(e[i]);
  }
  double sum = 0.0, sum_sq = 0.0, lag1 = 0.0;
  for (std::size_t k = 0; k < v.size(); ++k) {
    sum += v[k];
    sum_sq += v[k] * v[k];
    if (k + 3 < v.size()) lag1 += v[k] * v[k + 3];  // same axis, next sample
  }
  const double n = static_cast<double>(v.size());
  EXPECT_NEAR(sum_sq / n / (sigma * sigma), 1.0, chiSquareBound(v.size()));
  // Mean of n N(0,σ²): std σ/√n; sample lag-1 correlation of white noise: std 1/√n.
  EXPECT_LT(std::abs(sum / n), 5.0 * sigma / std::sqrt(n));
  EXPECT_LT(std::abs(lag1 / sum_sq), 5.0 / std::sqrt(n));
}

TEST(ImuSimulatorStatistics, VrwIncrementsHaveStdVrwRootDt) {
  SimulationConfig c = errorFreeConfig(25.0);
  c.errors.accel.vrw = Parameters::reference().imu.accel.vrw;
  const double sigma = c.errors.accel.vrw * std::sqrt(0.04);
  std::vector<Eigen::Vector3d> dv;
  const std::vector<Eigen::Vector3d> dtheta = gyroErrors(c, 99, 40000, &dv);
  double sum_sq = 0.0;
  for (const Eigen::Vector3d& e : dv) sum_sq += e.squaredNorm();
  const std::size_t n = 3 * dv.size();
  EXPECT_NEAR(sum_sq / static_cast<double>(n) / (sigma * sigma), 1.0, chiSquareBound(n));
  for (const Eigen::Vector3d& e : dtheta) ASSERT_EQ(e, Eigen::Vector3d::Zero());  // gyro untouched
}

TEST(ImuSimulatorStatistics, RrwMeanSquareGrowsAsKSquaredT) {
  SimulationConfig c = errorFreeConfig(10.0);
  c.errors.gyro.rrw = Parameters::reference().imu.gyro.rrw;
  const double k_rrw = c.errors.gyro.rrw;
  const int steps = 500;  // t = 50 s
  const double t = steps / 10.0;
  double sum_sq = 0.0;
  std::size_t n = 0;
  for (std::uint64_t seed = 1; seed <= 2000; ++seed) {
    ImuSimulator sim(c, seed);
    for (int k = 0; k < steps; ++k) sim.next();
    ASSERT_TRUE(sim.sensorErrors().gyro_rrw.allFinite());
    sum_sq += sim.sensorErrors().gyro_rrw.squaredNorm();
    n += 3;
  }
  // ε_r(t) is a sum of iid normal steps, so ε_r(t) ~ N(0, K² t) exactly: χ² bound.
  EXPECT_NEAR(sum_sq / static_cast<double>(n) / (k_rrw * k_rrw * t), 1.0, chiSquareBound(n));
}

TEST(ImuSimulatorStatistics, RrwAndMarkovEnterIncrementsAsTrapezoid) {
  SimulationConfig c = errorFreeConfig(10.0);
  c.errors.gyro.rrw = 1e-6;
  c.errors.gyro.markov_sigma = 1e-5;
  c.errors.gyro.markov_tau = 2.0;
  SimulationConfig clean = c;
  clean.errors = ImuErrorModel{};
  ImuSimulator sim(c, 8);
  ImuSimulator truth(clean, 8);
  // The Markov start value is drawn at construction (stationary start), the RRW starts at 0.
  Eigen::Vector3d r_prev = sim.sensorErrors().gyro_rrw;
  Eigen::Vector3d m_prev = sim.sensorErrors().gyro_markov;
  EXPECT_EQ(r_prev, Eigen::Vector3d::Zero());
  EXPECT_NE(m_prev.x(), 0.0);
  for (int k = 0; k < 200; ++k) {
    const ImuSample s = sim.next();
    const ImuSample t = truth.next();
    const Eigen::Vector3d r = sim.sensorErrors().gyro_rrw;
    const Eigen::Vector3d m = sim.sensorErrors().gyro_markov;
    const Eigen::Vector3d expected = 0.5 * (r_prev + r) * s.dt + 0.5 * (m_prev + m) * s.dt;
    for (int i = 0; i < 3; ++i) {
      EXPECT_NEAR(s.dtheta[i] - t.dtheta[i], expected[i], 1e-20);
    }
    r_prev = r;
    m_prev = m;
  }
}

TEST(ImuSimulatorStatistics, MarkovHasExactLag1CorrelationAndStationaryVariance) {
  SimulationConfig c = errorFreeConfig(10.0);
  c.errors.gyro.markov_sigma = Parameters::reference().imu.gyro.markov_sigma;
  c.errors.gyro.markov_tau = 0.5;  // Δt/τ = 0.2: the first-order a = 1 − Δt/τ = 0.8 is far off
  const double sigma = c.errors.gyro.markov_sigma;
  const double a = std::exp(-0.1 / 0.5);
  ImuSimulator sim(c, 31337);
  const int n = 60000;
  double sum_sq = 0.0, lag1 = 0.0;
  Eigen::Vector3d prev = sim.sensorErrors().gyro_markov;
  for (int k = 0; k < n; ++k) {
    sim.next();
    const Eigen::Vector3d m = sim.sensorErrors().gyro_markov;
    sum_sq += m.squaredNorm();
    lag1 += m.dot(prev);
    prev = m;
  }
  const double count = 3.0 * n;
  // AR(1) with coefficient a: the sample variance has relative std sqrt(2(1+a²)/(n(1−a²)))
  // (≈ 0.0075 here; the first-order driving noise would give +11 %), and the lag-1 estimator
  // Σ m_k m_{k−1} / Σ m_k² has std sqrt((1−a²)/n) (≈ 0.00135; the first-order a is 0.019 away).
  const double var_bound = 5.0 * std::sqrt(2.0 * (1.0 + a * a) / (count * (1.0 - a * a)));
  EXPECT_NEAR(sum_sq / count / (sigma * sigma), 1.0, var_bound);
  EXPECT_NEAR(lag1 / sum_sq, a, 5.0 * std::sqrt((1.0 - a * a) / count));
}

TEST(ImuSimulatorStatistics, MarkovStartsStationary) {
  SimulationConfig c = errorFreeConfig(10.0);
  c.errors.gyro.markov_sigma = 3e-7;
  c.errors.gyro.markov_tau = 60.0;
  double sum_sq = 0.0;
  std::size_t n = 0;
  for (std::uint64_t seed = 100; seed < 2100; ++seed) {
    ImuSimulator sim(c, seed);
    sum_sq += sim.sensorErrors().gyro_markov.squaredNorm();
    n += 3;
  }
  EXPECT_NEAR(sum_sq / static_cast<double>(n) / (3e-7 * 3e-7), 1.0, chiSquareBound(n));
}

TEST(ImuSimulatorStatistics, BiasIsConstantRateErrorWithStdSigmaAcrossSeeds) {
  SimulationConfig c = errorFreeConfig(100.0);
  c.errors.gyro.bias_sigma = Parameters::reference().imu.gyro.bias_sigma;
  c.errors.accel.bias_sigma = Parameters::reference().imu.accel.bias_sigma;
  c.motion = TableMotion::continuous(units::degToRad(10.0));
  const double sg = c.errors.gyro.bias_sigma;
  const double sa = c.errors.accel.bias_sigma;
  double gyro_sq = 0.0, accel_sq = 0.0;
  std::size_t n = 0;
  for (std::uint64_t seed = 1; seed <= 2000; ++seed) {
    std::vector<Eigen::Vector3d> dv;
    const std::vector<Eigen::Vector3d> dtheta = gyroErrors(c, seed, 20, &dv);
    const Eigen::Vector3d rate0 = dtheta.front() / 0.01;
    const Eigen::Vector3d accel0 = dv.front() / 0.01;
    for (std::size_t k = 1; k < dtheta.size(); ++k) {
      // Constant: only rounding of the difference to the twin remains (~1e-22 rad on ~6e-5 rad).
      ASSERT_LT((dtheta[k] / 0.01 - rate0).cwiseAbs().maxCoeff(), 1e-6 * sg) << "seed " << seed;
      ASSERT_LT((dv[k] / 0.01 - accel0).cwiseAbs().maxCoeff(), 1e-6 * sa) << "seed " << seed;
    }
    ImuSimulator sim(c, seed);
    ASSERT_LT((sim.sensorErrors().gyro_bias - rate0).cwiseAbs().maxCoeff(), 1e-6 * sg);
    ASSERT_LT((sim.sensorErrors().accel_bias - accel0).cwiseAbs().maxCoeff(), 1e-6 * sa);
    gyro_sq += rate0.squaredNorm();
    accel_sq += accel0.squaredNorm();
    n += 3;
  }
  EXPECT_NEAR(gyro_sq / static_cast<double>(n) / (sg * sg), 1.0, chiSquareBound(n));
  EXPECT_NEAR(accel_sq / static_cast<double>(n) / (sa * sa), 1.0, chiSquareBound(n));
}

TEST(ImuSimulatorStatistics, NormalRngMomentsAndTails) {
  NormalRng rng(12345);
  const int n = 1000000;
  double sum = 0.0, sum_sq = 0.0, sum_4 = 0.0;
  int beyond_2 = 0;
  for (int k = 0; k < n; ++k) {
    const double x = rng.normal();
    sum += x;
    sum_sq += x * x;
    sum_4 += x * x * x * x;
    beyond_2 += std::abs(x) > 2.0;
  }
  // Moments of N(0,1): mean 0 (std 1/√n), variance 1 (std √(2/n)), E x⁴ = 3 (std √(96/n)),
  // P(|x| > 2) = 0.0455003 (binomial std √(p(1−p)/n)); all at 5σ.
  EXPECT_LT(std::abs(sum / n), 5.0 / std::sqrt(n));
  EXPECT_NEAR(sum_sq / n, 1.0, 5.0 * std::sqrt(2.0 / n));
  EXPECT_NEAR(sum_4 / n, 3.0, 5.0 * std::sqrt(96.0 / n));
  const double p = 0.0455003;
  EXPECT_NEAR(static_cast<double>(beyond_2) / n, p, 5.0 * std::sqrt(p * (1 - p) / n));
}

TEST(ImuSimulatorStatistics, UniformIsXoshiro256StarStarSeededBySplitmix64) {
  // splitmix64 from state 0 gives the published sequence e220a8397b1dcdaf, 6e789e6aa1b965f4,
  // 06c45d188009454f, f88bb8a8724c81ec; xoshiro256** is run here from its reference definition.
  std::uint64_t s[4] = {0xe220a8397b1dcdafULL, 0x6e789e6aa1b965f4ULL, 0x06c45d188009454fULL, 0xf88bb8a8724c81ecULL};
  auto rotl = [](std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); };
  NormalRng rng(0);
  for (int k = 0; k < 5; ++k) {
    const std::uint64_t result = rotl(s[1] * 5, 7) * 9;
    const std::uint64_t t = s[1] << 17;
    s[2] ^= s[0];
    s[3] ^= s[1];
    s[1] ^= s[2];
    s[0] ^= s[3];
    s[2] ^= t;
    s[3] = rotl(s[3], 45);
    EXPECT_EQ(rng.uniform(), static_cast<double>(result >> 11) / 9007199254740992.0);
  }
}

// ---------------------------------------------------------------------------------------------
// (d) Determinism.

bool bitIdentical(const ImuSample& a, const ImuSample& b) {
  static_assert(sizeof(double) == sizeof(std::uint64_t));
  auto same = [](double x, double y) {
    std::uint64_t bx = 0, by = 0;
    std::memcpy(&bx, &x, sizeof x);
    std::memcpy(&by, &y, sizeof y);
    return bx == by;
  };
  for (int i = 0; i < 3; ++i) {
    if (!same(a.dtheta[i], b.dtheta[i]) || !same(a.dv[i], b.dv[i])) return false;
  }
  return same(a.t, b.t) && same(a.dt, b.dt) && a.seq == b.seq && same(a.table_angle, b.table_angle);
}

SimulationConfig referenceConfig() {
  const Parameters p = Parameters::reference();
  SimulationConfig c;
  c.site = p.site;
  c.errors = p.imu;
  c.sample_rate = 25.0;
  c.motion = TableMotion::continuous(p.schedule.rotation_rate);
  c.table_heading = 0.7;
  return c;
}

TEST(ImuSimulatorDeterminism, SameSeedIsBitIdenticalDifferentSeedDiffers) {
  const SimulationConfig c = referenceConfig();
  ImuSimulator a(c, 42), b(c, 42), other(c, 43);
  int differing = 0;
  for (int k = 0; k < 5000; ++k) {
    const ImuSample sa = a.next();
    const ImuSample sb = b.next();
    const ImuSample so = other.next();
    ASSERT_TRUE(bitIdentical(sa, sb)) << "sample " << k;
    differing += (sa.dtheta.x() != so.dtheta.x() && sa.dv.z() != so.dv.z());
  }
  EXPECT_EQ(differing, 5000);
}

TEST(ImuSimulatorDeterminism, ErrorFreeDataDoesNotDependOnSeed) {
  // Zero sigmas must make every error term exactly zero, so no trace of the seed remains.
  SimulationConfig c = referenceConfig();
  c.errors = ImuErrorModel{};
  c.table_pitch = 0.01;
  ImuSimulator a(c, 1), b(c, 987654321);
  for (int k = 0; k < 2000; ++k) ASSERT_TRUE(bitIdentical(a.next(), b.next())) << "sample " << k;
}

TEST(ImuSimulatorDeterminism, SwitchingOffOneSourceKeepsTheOthers) {
  // Every deviate is drawn regardless of its sigma: the ARW realisation must not change when the
  // accelerometer noise is switched off (common random numbers across configurations).
  SimulationConfig with = errorFreeConfig(25.0);
  with.errors.gyro.arw = 1e-6;
  with.errors.accel.vrw = 1e-4;
  SimulationConfig without = with;
  without.errors.accel.vrw = 0.0;
  ImuSimulator a(with, 5), b(without, 5);
  for (int k = 0; k < 100; ++k) ASSERT_EQ(a.next().dtheta, b.next().dtheta);
}

TEST(ImuSimulatorConfig, RejectsInvalidConfiguration) {
  SimulationConfig c = errorFreeConfig(0.0);
  EXPECT_THROW(ImuSimulator(c, 1), std::invalid_argument);
  c = errorFreeConfig(25.0);
  c.errors.gyro.arw = -1.0;
  EXPECT_THROW(ImuSimulator(c, 1), std::invalid_argument);
  c = errorFreeConfig(25.0);
  c.errors.gyro.markov_sigma = 1e-6;
  c.errors.gyro.markov_tau = 0.0;
  EXPECT_THROW(ImuSimulator(c, 1), std::invalid_argument);
}

}  // namespace
}  // namespace nf::est
