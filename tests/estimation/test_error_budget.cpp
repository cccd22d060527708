// The closed-form azimuth error budget (docs/theory.md §3) against three independent things:
//  (a) a direct covariance propagation of the same single noise source through its state-space
//      form (App. A; [B5], [B12] for rotation; the flip of §3.5), Van Loan discretisation per
//      0.04 s step with A(t), G(t) at mid-step and Eigen's matrix exponential;
//  (b) the numbers docs/theory.md prints (Table 2R, §3.4, §3.5, §3.1), at their printed precision;
//  (c) limits: ω0 → 0, τ → ∞ and τ → 0 of the Markov process, zero noise.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Core>
#include <unsupported/Eigen/MatrixFunctions>

#include "nf/core/units.h"
#include "nf/estimation/earth.h"
#include "nf/estimation/error_budget.h"
#include "nf/estimation/parameters.h"

using namespace nf::est;
using namespace nf::est::budget;
using nf::units::degToRad;
using nf::units::radToDeg;

namespace {

// dx/dt = A(t) x + G(t) w,  E[w(t) w(s)^T] = Q δ(t − s),  x(0) ~ N(0, P0); state 0 is θ_E.
struct LinearSde {
  std::function<Eigen::MatrixXd(double)> a;
  std::function<Eigen::MatrixXd(double)> g;
  Eigen::MatrixXd q;
  Eigen::MatrixXd p0;
};

constexpr double kStep = 0.04;  // s, the filter step of Table 1R

// P_θθ at each of `times` (multiples of kStep). Van Loan: exp([[−A, GQGᵀ], [0, Aᵀ]] dt) holds
// Φ⁻¹Q_d top right and Φᵀ bottom right.
std::map<double, double> propagateIntegralVariance(const LinearSde& sde, const std::vector<double>& times) {
  const Eigen::Index n = sde.p0.rows();
  Eigen::MatrixXd p = sde.p0;
  std::map<double, double> out;
  double t_end = 0.0;
  for (double t : times) t_end = std::max(t_end, t);
  const long steps = std::lround(t_end / kStep);
  for (long k = 0; k < steps; ++k) {
    const double t_mid = (static_cast<double>(k) + 0.5) * kStep;
    const Eigen::MatrixXd a = sde.a(t_mid);
    const Eigen::MatrixXd g = sde.g(t_mid);
    Eigen::MatrixXd c = Eigen::MatrixXd::Zero(2 * n, 2 * n);
    c.topLeftCorner(n, n) = -a * kStep;
    c.topRightCorner(n, n) = g * sde.q * g.transpose() * kStep;
    c.bottomRightCorner(n, n) = a.transpose() * kStep;
    const Eigen::MatrixXd e = c.exp();
    const Eigen::MatrixXd phi = e.bottomRightCorner(n, n).transpose();
    const Eigen::MatrixXd q_d = phi * e.topRightCorner(n, n);
    p = phi * p * phi.transpose() + q_d;
    for (double t : times) {
      if (std::lround(t / kStep) == k + 1) out[t] = p(0, 0);
    }
  }
  return out;
}

// East-projection weights of a level table turning at ω0 from heading ψ0 ([B1]). ψ0 ≠ 0 on
// purpose: the closed forms claim it drops out.
constexpr double kPsi0 = 0.7;
double eastSin(double w, double t) {
  return std::sin(kPsi0 + w * t);
}
double eastCos(double w, double t) {
  return std::cos(kPsi0 + w * t);
}

Eigen::MatrixXd diag(std::initializer_list<double> v) {
  Eigen::VectorXd d(static_cast<Eigen::Index>(v.size()));
  Eigen::Index i = 0;
  for (double x : v) d(i++) = x;
  return d.asDiagonal();
}

// Rotating x/y gyro with a two-state-per-axis-free error: θ̇ = sinψ ε_x + cosψ ε_y,
// ε̇ = −ε/τ + w (τ = ∞ gives RRW / constant bias).  [B5], [B12]
LinearSde rotatingSde(double w, double inv_tau, double driving_psd, double initial_variance) {
  LinearSde sde;
  sde.a = [w, inv_tau](double t) {
    Eigen::MatrixXd a = Eigen::MatrixXd::Zero(3, 3);
    a(0, 1) = eastSin(w, t);
    a(0, 2) = eastCos(w, t);
    a(1, 1) = -inv_tau;
    a(2, 2) = -inv_tau;
    return a;
  };
  sde.g = [](double) {
    Eigen::MatrixXd g = Eigen::MatrixXd::Zero(3, 2);
    g(1, 0) = 1.0;
    g(2, 1) = 1.0;
    return g;
  };
  sde.q = driving_psd * Eigen::MatrixXd::Identity(2, 2);
  sde.p0 = diag({0.0, initial_variance, initial_variance});
  return sde;
}

// One east gyro whose projection is s(t) (1 static, ±1 two-position): θ̇ = s ε, ε̇ = −ε/τ + w. [A5, A11]
LinearSde singleAxisSde(const std::function<double(double)>& s, double inv_tau, double driving_psd,
                        double initial_variance) {
  LinearSde sde;
  sde.a = [s, inv_tau](double t) {
    Eigen::MatrixXd a = Eigen::MatrixXd::Zero(2, 2);
    a(0, 1) = s(t);
    a(1, 1) = -inv_tau;
    return a;
  };
  sde.g = [](double) {
    Eigen::MatrixXd g = Eigen::MatrixXd::Zero(2, 1);
    g(1, 0) = 1.0;
    return g;
  };
  sde.q = Eigen::MatrixXd::Constant(1, 1, driving_psd);
  sde.p0 = diag({0.0, initial_variance});
  return sde;
}

// White rate noise through the rotating projection: θ̇ = sinψ w_x + cosψ w_y. [B2]
LinearSde rotatingArwSde(double w, double arw) {
  LinearSde sde;
  sde.a = [](double) { return Eigen::MatrixXd::Zero(1, 1).eval(); };
  sde.g = [w](double t) {
    Eigen::MatrixXd g(1, 2);
    g << eastSin(w, t), eastCos(w, t);
    return g;
  };
  sde.q = arw * arw * Eigen::MatrixXd::Identity(2, 2);
  sde.p0 = Eigen::MatrixXd::Zero(1, 1);
  return sde;
}

const Parameters kRef = Parameters::reference();
const double kTau = kRef.imu.gyro.markov_tau;
const double kQm = kRef.imu.gyro.markovDrivingPsd();
const double kPm0 = kRef.imu.gyro.markov_sigma * kRef.imu.gyro.markov_sigma;
const double kSigmaB = kRef.imu.gyro.bias_sigma;
const double kN = kRef.imu.gyro.arw;
const double kK = kRef.imu.gyro.rrw;
const double kOmega0 = kRef.schedule.rotation_rate;  // 10 deg/s

// T/τ = 0.12 … 10 and 0.2 … 16.7 table turns: both branches of the series/closed evaluations
// and durations that are not whole turns, where the sin/cos terms of App. B matter.
const std::vector<double> kTimes = {7.2, 30.0, 100.0, 333.32, 600.0};

// The acceptance criterion is 1 %; the discretisation error of mid-step A(t) at
// ω0 dt = 0.007 rad is ~1e-5, so a much tighter bound still cannot fail spuriously and does
// catch dropped e^{−T/τ} or sin terms.
constexpr double kPropagationTol = 2e-4;

void expectRatios(const char* what, const std::map<double, double>& propagated,
                  const std::function<double(double)>& closed) {
  for (const auto& [t, p] : propagated) {
    const double c = closed(t);
    ASSERT_GT(p, 0.0) << what << " T=" << t;
    const double ratio = c / p;
    EXPECT_NEAR(ratio, 1.0, kPropagationTol) << what << " T=" << t << " closed=" << c << " propagated=" << p;
    std::printf("  %-28s T=%7.2f s  closed/propagated = %.8f\n", what, t, ratio);
  }
}

}  // namespace

// ---------------------------------------------------------------- (a) closed form vs propagation

TEST(ErrorBudgetPropagation, StaticFormsMatchAppendixAStateSpace) {
  const auto one = [](double) { return 1.0; };
  expectRatios("static bias", propagateIntegralVariance(singleAxisSde(one, 0.0, 0.0, kSigmaB * kSigmaB), kTimes),
               [](double t) { return staticBiasVariance(kSigmaB, t); });
  LinearSde arw;
  arw.a = [](double) { return Eigen::MatrixXd::Zero(1, 1).eval(); };
  arw.g = [](double) { return Eigen::MatrixXd::Ones(1, 1).eval(); };
  arw.q = Eigen::MatrixXd::Constant(1, 1, kN * kN);
  arw.p0 = Eigen::MatrixXd::Zero(1, 1);
  expectRatios("static arw", propagateIntegralVariance(arw, kTimes), [](double t) { return staticArwVariance(kN, t); });
  expectRatios("static rrw", propagateIntegralVariance(singleAxisSde(one, 0.0, kK * kK, 0.0), kTimes),
               [](double t) { return staticRrwVariance(kK, t); });
  expectRatios("static markov drive", propagateIntegralVariance(singleAxisSde(one, 1.0 / kTau, kQm, 0.0), kTimes),
               [](double t) { return staticMarkovDriveVariance(kQm, kTau, t); });
  expectRatios("static markov init", propagateIntegralVariance(singleAxisSde(one, 1.0 / kTau, 0.0, kPm0), kTimes),
               [](double t) { return staticMarkovInitVariance(kPm0, kTau, t); });
}

TEST(ErrorBudgetPropagation, RotatingFormsMatchB5AndB12StateSpace) {
  for (double w : {kOmega0, 5e-4}) {  // 10 deg/s, and a crawl where ω0 T ≤ 0.3 (series branch)
    SCOPED_TRACE(w);
    expectRatios("rotating bias", propagateIntegralVariance(rotatingSde(w, 0.0, 0.0, kSigmaB * kSigmaB), kTimes),
                 [w](double t) { return rotatingBiasVariance(kSigmaB, w, t); });
    expectRatios("rotating arw", propagateIntegralVariance(rotatingArwSde(w, kN), kTimes),
                 [w](double t) { return rotatingArwVariance(kN, w, t); });
    expectRatios("rotating rrw", propagateIntegralVariance(rotatingSde(w, 0.0, kK * kK, 0.0), kTimes),
                 [w](double t) { return rotatingRrwVariance(kK, w, t); });
    expectRatios("rotating markov drive", propagateIntegralVariance(rotatingSde(w, 1.0 / kTau, kQm, 0.0), kTimes),
                 [w](double t) { return rotatingMarkovDriveVariance(kQm, kTau, w, t); });
    expectRatios("rotating markov init", propagateIntegralVariance(rotatingSde(w, 1.0 / kTau, 0.0, kPm0), kTimes),
                 [w](double t) { return rotatingMarkovInitVariance(kPm0, kTau, w, t); });
  }
}

TEST(ErrorBudgetPropagation, TwoPositionFormsMatchFlippedStateSpace) {
  // The flip time depends on T, so one propagation per duration; T = 60 s has h = τ/2, where
  // the Markov forms are far from their T ≫ τ asymptotes.
  for (double t_total : {60.0, 600.0}) {
    const auto flip = [t_total](double t) { return t < 0.5 * t_total ? 1.0 : -1.0; };
    const std::vector<double> at_end = {t_total};
    expectRatios("two-position rrw", propagateIntegralVariance(singleAxisSde(flip, 0.0, kK * kK, 0.0), at_end),
                 [](double t) { return twoPositionRrwVariance(kK, t); });
    expectRatios("two-position markov drive",
                 propagateIntegralVariance(singleAxisSde(flip, 1.0 / kTau, kQm, 0.0), at_end),
                 [](double t) { return twoPositionMarkovDriveVariance(kQm, kTau, t); });
    expectRatios("two-position markov init",
                 propagateIntegralVariance(singleAxisSde(flip, 1.0 / kTau, 0.0, kPm0), at_end),
                 [](double t) { return twoPositionMarkovInitVariance(kPm0, kTau, t); });
    // The bias must cancel to rounding, not merely be small.
    const double p_bias =
        propagateIntegralVariance(singleAxisSde(flip, 0.0, 0.0, kSigmaB * kSigmaB), at_end).at(t_total);
    EXPECT_LT(p_bias, 1e-12 * staticBiasVariance(kSigmaB, t_total));
    EXPECT_EQ(twoPositionBiasVariance(kSigmaB, t_total), 0.0);
    EXPECT_DOUBLE_EQ(twoPositionArwVariance(kN, t_total), kN * kN * t_total);
  }
}

// ---------------------------------------------------------------- (b) docs/theory.md numbers

// Half a unit in the last printed digit.
#define EXPECT_PRINTED(value_rad, printed_deg, decimals) \
  EXPECT_NEAR(radToDeg(value_rad), printed_deg, 0.5 * std::pow(10.0, -(decimals)))

TEST(ErrorBudgetReference, Table2RStaticNumbers) {
  const ErrorBudget b = azimuthErrorBudget(kRef);
  EXPECT_PRINTED(b.bias.static_sigma, 0.432, 3);
  EXPECT_PRINTED(b.arw.static_sigma, 0.085, 3);
  EXPECT_PRINTED(b.rrw.static_sigma, 0.815, 3);
  EXPECT_PRINTED(b.markov_drive.static_sigma, 0.178, 3);
  EXPECT_PRINTED(b.markov_init.static_sigma, 0.043, 3);
  EXPECT_PRINTED(b.markov.static_sigma, 0.183, 3);
  EXPECT_PRINTED(b.total.static_sigma, 0.945, 3);
}

TEST(ErrorBudgetReference, Section34RotatingNumbers) {
  const ErrorBudget b = azimuthErrorBudget(kRef);
  EXPECT_PRINTED(b.rrw.rotating_sigma, 0.0191, 4);
  EXPECT_PRINTED(b.markov.rotating_sigma, 0.0193, 4);
  EXPECT_PRINTED(b.bias.rotating_sigma, 0.0072, 4);
  EXPECT_PRINTED(b.arw.rotating_sigma, 0.085, 3);
  EXPECT_PRINTED(b.total.rotating_sigma, 0.089, 3);
  // [B8]: rotation turns RRW into white noise of level sqrt(2) K/ω0 = 0.0018 deg/√h.
  EXPECT_NEAR(std::sqrt(2.0) * kK / kOmega0 / nf::units::kDegPerRootHour, 0.0018, 0.00005);
  const double b8 =
      std::sqrt(2.0) * kK / (kOmega0 * std::sqrt(kRef.schedule.duration) * kEarthRate * std::cos(kRef.site.latitude));
  EXPECT_NEAR(b.rrw.rotating_sigma / b8, 1.0, 0.01);
}

TEST(ErrorBudgetReference, TwoPositionAndAccelerometerNumbers) {
  const ErrorBudget b = azimuthErrorBudget(kRef);
  EXPECT_PRINTED(b.rrw.two_position_sigma, 0.408, 3);  // §3.5: half the static σ
  EXPECT_NEAR(b.rrw.two_position_sigma / b.rrw.static_sigma, 0.5, 1e-12);
  EXPECT_EQ(b.bias.two_position_sigma, 0.0);
  // §14.2 quotes "≈ 0.46°" for the averaging estimator, using §3.5's "Markov ≈ unchanged":
  // that recipe gives 0.455° (an "≈", so ±0.01 here). The exact flip form (checked against
  // propagation above) is smaller, 0.447°: the Markov correlation across the flip subtracts.
  const double recipe = std::sqrt(std::pow(b.arw.two_position_sigma, 2) + std::pow(b.rrw.two_position_sigma, 2) +
                                  std::pow(b.markov.static_sigma, 2));
  EXPECT_NEAR(radToDeg(recipe), 0.46, 0.01);
  EXPECT_NEAR(radToDeg(b.total.two_position_sigma), 0.46, 0.015);
  EXPECT_LT(b.markov.two_position_sigma, b.markov.static_sigma);
  EXPECT_GT(b.markov.two_position_sigma, 0.8 * b.markov.static_sigma);
  EXPECT_LT(b.total.two_position_sigma, recipe);
  // §3.1: 100 µg → 0.003°; not part of the gyro total.
  EXPECT_PRINTED(b.accel.static_sigma, 0.003, 3);
  EXPECT_NEAR(b.accel.static_sigma,
              std::tan(kRef.site.latitude) * kRef.imu.accel.bias_sigma / normalGravity(kRef.site.latitude, 0.0), 1e-15);
  const double gyro_rss = std::sqrt(std::pow(b.bias.static_sigma, 2) + std::pow(b.arw.static_sigma, 2) +
                                    std::pow(b.rrw.static_sigma, 2) + std::pow(b.markov.static_sigma, 2));
  EXPECT_NEAR(b.total.static_sigma, gyro_rss, 1e-15);
}

TEST(ErrorBudgetReference, RotatingAccelTermIsTheMeanOfTheModulatedBias) {
  // Independent of the closed form: average the east projection of a constant ∇ = σ_∇ per axis
  // by the trapezoid rule; the RMS of the mean over the x and y axes is what the line reports.
  const ErrorBudget b = azimuthErrorBudget(kRef);
  const double t_total = kRef.schedule.duration;
  const int n = 600000;
  double sum_sin = 0.0, sum_cos = 0.0;
  for (int i = 0; i <= n; ++i) {
    const double weight = (i == 0 || i == n) ? 0.5 : 1.0;
    const double t = t_total * i / n;
    sum_sin += weight * eastSin(kOmega0, t);
    sum_cos += weight * eastCos(kOmega0, t);
  }
  const double mean_projection = std::hypot(sum_sin, sum_cos) / n;
  const double expected = std::tan(kRef.site.latitude) * kRef.imu.accel.bias_sigma /
                          normalGravity(kRef.site.latitude, 0.0) * mean_projection;
  EXPECT_NEAR(b.accel.rotating_sigma / expected, 1.0, 1e-6);
  EXPECT_EQ(b.accel.two_position_sigma, 0.0);
}

TEST(ErrorBudgetReference, LinesComeInReportOrderWithTheirNames) {
  const std::vector<BudgetLine> lines = azimuthErrorBudget(kRef).lines();
  const std::vector<std::string> names = {"bias",  "arw",          "rrw",         "markov",
                                          "total", "markov_drive", "markov_init", "accel"};
  ASSERT_EQ(lines.size(), names.size());
  for (std::size_t i = 0; i < names.size(); ++i) EXPECT_EQ(lines[i].source, names[i]);
}

// ---------------------------------------------------------------- (c) limits

TEST(ErrorBudgetLimits, RotatingFormsTendToStaticFormsAsRateGoesToZero) {
  for (double t : kTimes) {
    for (double w : {1e-9, 0.0}) {
      SCOPED_TRACE(testing::Message() << "T=" << t << " w=" << w);
      EXPECT_NEAR(rotatingBiasVariance(kSigmaB, w, t) / staticBiasVariance(kSigmaB, t), 1.0, 1e-9);
      EXPECT_NEAR(rotatingRrwVariance(kK, w, t) / staticRrwVariance(kK, t), 1.0, 1e-9);
      EXPECT_NEAR(rotatingMarkovDriveVariance(kQm, kTau, w, t) / staticMarkovDriveVariance(kQm, kTau, t), 1.0, 1e-9);
      EXPECT_NEAR(rotatingMarkovInitVariance(kPm0, kTau, w, t) / staticMarkovInitVariance(kPm0, kTau, t), 1.0, 1e-9);
    }
  }
  Parameters slow = kRef;
  slow.schedule.rotation_rate = 1e-9;
  const ErrorBudget b = azimuthErrorBudget(slow);
  for (const BudgetLine& line : b.lines()) {
    EXPECT_NEAR(line.rotating_sigma, line.static_sigma, 1e-9 * line.static_sigma) << line.source;
  }
}

TEST(ErrorBudgetLimits, MarkovWithLongCorrelationTimeBecomesRrwAndBias) {
  // τ → ∞ at fixed q_m: the driven part is a rate random walk with K² = q_m; at fixed P_m0 the
  // initial value is a constant bias of σ² = P_m0.
  const double tau = 1e9;
  for (double t : kTimes) {
    SCOPED_TRACE(t);
    const double k = std::sqrt(kQm);
    const double s = std::sqrt(kPm0);
    EXPECT_NEAR(staticMarkovDriveVariance(kQm, tau, t) / staticRrwVariance(k, t), 1.0, 1e-5);
    EXPECT_NEAR(rotatingMarkovDriveVariance(kQm, tau, kOmega0, t) / rotatingRrwVariance(k, kOmega0, t), 1.0, 1e-5);
    EXPECT_NEAR(twoPositionMarkovDriveVariance(kQm, tau, t) / twoPositionRrwVariance(k, t), 1.0, 1e-5);
    EXPECT_NEAR(staticMarkovInitVariance(kPm0, tau, t) / staticBiasVariance(s, t), 1.0, 1e-5);
    EXPECT_NEAR(rotatingMarkovInitVariance(kPm0, tau, kOmega0, t) / rotatingBiasVariance(s, kOmega0, t), 1.0, 1e-5);
    EXPECT_LT(twoPositionMarkovInitVariance(kPm0, tau, t), 1e-12 * staticBiasVariance(s, t));
  }
}

TEST(ErrorBudgetLimits, MarkovWithShortCorrelationTimeBecomesArw) {
  // τ → 0 at fixed N_eq = sqrt(q_m) τ: white rate noise, insensitive to rotation and flips.
  const double tau = 1e-3;
  const double n_eq = kN;
  const double q = n_eq * n_eq / (tau * tau);
  for (double t : kTimes) {
    SCOPED_TRACE(t);
    const double arw = staticArwVariance(n_eq, t);
    EXPECT_NEAR(staticMarkovDriveVariance(q, tau, t) / arw, 1.0, 1e-3);
    EXPECT_NEAR(rotatingMarkovDriveVariance(q, tau, kOmega0, t) / arw, 1.0, 1e-3);
    EXPECT_NEAR(twoPositionMarkovDriveVariance(q, tau, t) / arw, 1.0, 1e-3);
  }
}

TEST(ErrorBudgetLimits, ZeroNoiseGivesZero) {
  ImuErrorModel quiet;  // all magnitudes 0, τ = 60 s
  const ErrorBudget b = azimuthErrorBudget(quiet, kRef.site, 600.0, kOmega0);
  for (const BudgetLine& line : b.lines()) {
    EXPECT_EQ(line.static_sigma, 0.0) << line.source;
    EXPECT_EQ(line.rotating_sigma, 0.0) << line.source;
    EXPECT_EQ(line.two_position_sigma, 0.0) << line.source;
  }
}

TEST(ErrorBudgetLimits, SigmaScalesLinearlyWithEachNoiseMagnitude) {
  Parameters doubled = kRef;
  doubled.imu.gyro.bias_sigma *= 2.0;
  doubled.imu.gyro.arw *= 2.0;
  doubled.imu.gyro.rrw *= 2.0;
  doubled.imu.gyro.markov_sigma *= 2.0;
  doubled.imu.accel.bias_sigma *= 2.0;
  const std::vector<BudgetLine> base = azimuthErrorBudget(kRef).lines();
  const std::vector<BudgetLine> twice = azimuthErrorBudget(doubled).lines();
  for (std::size_t i = 0; i < base.size(); ++i) {
    EXPECT_NEAR(twice[i].static_sigma, 2.0 * base[i].static_sigma, 1e-14) << base[i].source;
    EXPECT_NEAR(twice[i].rotating_sigma, 2.0 * base[i].rotating_sigma, 1e-14) << base[i].source;
  }
}

TEST(ErrorBudgetLimits, RefusesInputsOutsideTheDomain) {
  EXPECT_THROW(azimuthErrorBudget(kRef.imu, kRef.site, 0.0, kOmega0), std::invalid_argument);
  EXPECT_THROW(azimuthErrorBudget(kRef.imu, kRef.site, -5.0, kOmega0), std::invalid_argument);
  EXPECT_THROW(azimuthErrorBudget(kRef.imu, kRef.site, NAN, kOmega0), std::invalid_argument);
  EXPECT_THROW(azimuthErrorBudget(kRef.imu, Site{degToRad(90.0), 0.0}, 600.0, kOmega0), std::invalid_argument);
  ImuErrorModel no_tau = kRef.imu;
  no_tau.gyro.markov_tau = 0.0;
  EXPECT_THROW(azimuthErrorBudget(no_tau, kRef.site, 600.0, kOmega0), std::invalid_argument);
  ImuErrorModel negative = kRef.imu;
  negative.gyro.rrw = -1e-8;
  EXPECT_THROW(azimuthErrorBudget(negative, kRef.site, 600.0, kOmega0), std::invalid_argument);
}
