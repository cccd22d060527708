#include "nf/estimation/error_budget.h"

#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

#include "nf/estimation/earth.h"

namespace nf::est {
namespace {

// The printed closed forms cancel catastrophically in the limits the tests (and users with a
// slow table or a very long correlation time) reach: (2 − 2cos x)/ω0², T − sin(ω0T)/ω0 and
// 2u − 3 + 4e^{−u} − e^{−2u} all lose every digit as their argument goes to 0. The helpers
// below evaluate the same functions through series or expm1 where that happens.

// sin(y)/y
double sinc(double y) {
  if (std::abs(y) < 1e-4) return 1.0 - y * y / 6.0;
  return std::sin(y) / y;
}

// (x − sin x)/x³; the series error at |x| = 0.5 is ~1e-12 relative.
double xMinusSinOverCube(double x) {
  if (std::abs(x) < 0.5) {
    const double x2 = x * x;
    return 1.0 / 6.0 - x2 / 120.0 + x2 * x2 / 5040.0 - x2 * x2 * x2 / 362880.0 + x2 * x2 * x2 * x2 / 39916800.0;
  }
  return (x - std::sin(x)) / (x * x * x);
}

// f(u) = 2u − 3 + 4e^{−u} − e^{−2u} = Σ_{n≥3} (−1)^n (4 − 2^n) u^n / n!   (≈ 2u³/3 for small u).
double markovShape(double u) {
  if (u >= 1.0) return 2.0 * u - 3.0 + 4.0 * std::exp(-u) - std::exp(-2.0 * u);
  double un = u * u * u / 6.0;  // u^n / n!
  double two_un = 8.0 * un;     // (2u)^n / n!
  double sum = 0.0;
  for (int n = 3; n < 60; ++n) {
    const double term = (n % 2 == 0 ? 1.0 : -1.0) * (4.0 * un - two_un);
    sum += term;
    if (std::abs(term) <= 1e-18 * std::abs(sum)) break;
    un *= u / (n + 1);
    two_un *= 2.0 * u / (n + 1);
  }
  return sum;
}

void requirePositive(double value, const char* what) {
  if (!(value > 0.0) || !std::isfinite(value)) {
    throw std::invalid_argument(std::string("error budget: ") + what + " must be finite and > 0");
  }
}

void requireFinite(double value, const char* what) {
  if (!std::isfinite(value)) {
    throw std::invalid_argument(std::string("error budget: ") + what + " must be finite");
  }
}

double rss(double a, double b) {
  return std::sqrt(a * a + b * b);
}

BudgetLine rssLine(std::string source, const std::vector<const BudgetLine*>& parts) {
  BudgetLine out{std::move(source)};
  for (const BudgetLine* p : parts) {
    out.static_sigma = rss(out.static_sigma, p->static_sigma);
    out.rotating_sigma = rss(out.rotating_sigma, p->rotating_sigma);
    out.two_position_sigma = rss(out.two_position_sigma, p->two_position_sigma);
  }
  return out;
}

}  // namespace

namespace budget {

double staticBiasVariance(double bias_sigma, double duration) {
  return bias_sigma * bias_sigma * duration * duration;
}

double staticArwVariance(double arw, double duration) {
  return arw * arw * duration;
}

double staticRrwVariance(double rrw, double duration) {
  return rrw * rrw * duration * duration * duration / 3.0;
}

double staticMarkovDriveVariance(double driving_psd, double tau, double duration) {
  return 0.5 * driving_psd * tau * tau * tau * markovShape(duration / tau);
}

double staticMarkovInitVariance(double initial_variance, double tau, double duration) {
  const double one_minus_e = -std::expm1(-duration / tau);
  return initial_variance * tau * tau * one_minus_e * one_minus_e;
}

double rotatingBiasVariance(double bias_sigma, double rotation_rate, double duration) {
  // (2 − 2cos x)/ω0² = T² sinc²(x/2), x = ω0 T.
  const double s = sinc(0.5 * rotation_rate * duration);
  return bias_sigma * bias_sigma * duration * duration * s * s;
}

double rotatingArwVariance(double arw, double /*rotation_rate*/, double duration) {
  // White noise projected by a unit vector keeps its PSD: rotation does nothing to ARW.
  return arw * arw * duration;
}

double rotatingRrwVariance(double rrw, double rotation_rate, double duration) {
  // (2K²/ω0²)(T − sin x/ω0) = 2K² T³ (x − sin x)/x³.
  const double x = rotation_rate * duration;
  return 2.0 * rrw * rrw * duration * duration * duration * xMinusSinOverCube(x);
}

double rotatingMarkovDriveVariance(double driving_psd, double tau, double rotation_rate, double duration) {
  const double w = rotation_rate;
  const double x = w * duration;
  const double u = duration / tau;
  const double d = 1.0 + tau * tau * w * w;
  const double e1 = std::exp(-u);
  const double one_minus_e2 = -std::expm1(-2.0 * u);
  const double half_sin = std::sin(0.5 * x);
  // [B14] bracket regrouped as τ f(u) + (terms that vanish with ω0), so ω0 → 0 gives [A14]:
  // 2T − 3τ − τe^{−2u} + 4τe^{−u} cos x = τ f(u) − 4τ e^{−u}(1 − cos x).
  const double bracket = tau * markovShape(u) + 2.0 * duration * tau * tau * w * w +
                         tau * tau * tau * w * w * one_minus_e2 - 8.0 * tau * e1 * half_sin * half_sin -
                         4.0 * tau * tau * w * e1 * std::sin(x);
  return driving_psd * tau * tau / (2.0 * d * d) * bracket;
}

double rotatingMarkovInitVariance(double initial_variance, double tau, double rotation_rate, double duration) {
  const double u = duration / tau;
  const double d = 1.0 + tau * tau * rotation_rate * rotation_rate;
  const double one_minus_e = -std::expm1(-u);
  const double half_sin = std::sin(0.5 * rotation_rate * duration);
  // 1 + e^{−2u} − 2e^{−u} cos x = (1 − e^{−u})² + 4 e^{−u} sin²(x/2)
  const double shape = one_minus_e * one_minus_e + 4.0 * std::exp(-u) * half_sin * half_sin;
  return initial_variance * tau * tau / d * shape;
}

double twoPositionBiasVariance(double /*bias_sigma*/, double /*duration*/) {
  return 0.0;
}

double twoPositionArwVariance(double arw, double duration) {
  return arw * arw * duration;
}

double twoPositionRrwVariance(double rrw, double duration) {
  return rrw * rrw * duration * duration * duration / 12.0;
}

double twoPositionMarkovDriveVariance(double driving_psd, double tau, double duration) {
  // With α = e^{−h/τ} − 1 the bracket is τ²(2 f(h/τ) − α⁴): same-sign blocks give
  // 2·2τ²(h/τ + α), the two opposite-sign blocks −2τ²α², the initial-state correction −τ²α⁴.
  const double u = 0.5 * duration / tau;
  const double a4 = std::pow(std::expm1(-u), 4);
  return 0.5 * driving_psd * tau * tau * tau * (2.0 * markovShape(u) - a4);
}

double twoPositionMarkovInitVariance(double initial_variance, double tau, double duration) {
  return initial_variance * tau * tau * std::pow(std::expm1(-0.5 * duration / tau), 4);
}

double azimuthSigma(double integral_variance, double duration, double latitude) {
  const double cos_lat = std::cos(latitude);
  // cos(π/2) rounds to 6e-17, not 0: demand a margin so |L| = 90° is refused, not divided by.
  if (!(cos_lat > 1e-9)) throw std::invalid_argument("error budget: latitude must satisfy |L| < 90 deg");
  requirePositive(duration, "duration");
  return std::sqrt(integral_variance) / (duration * kEarthRate * cos_lat);
}

}  // namespace budget

std::vector<BudgetLine> ErrorBudget::lines() const {
  return {bias, arw, rrw, markov, total, markov_drive, markov_init, accel};
}

ErrorBudget azimuthErrorBudget(const ImuErrorModel& imu, const Site& site, double duration, double rotation_rate) {
  using namespace budget;
  const GyroErrorModel& gyro = imu.gyro;
  requirePositive(duration, "duration");
  requireFinite(rotation_rate, "rotation rate");
  requireFinite(site.latitude, "latitude");
  requireFinite(site.height, "height");
  validateErrorModel(imu, "error budget");
  requirePositive(gyro.markov_tau, "gyro Markov tau");  // the closed forms divide by τ even when σ_GM = 0

  const double t = duration;
  const double w = rotation_rate;
  const double lat = site.latitude;
  const double tau = gyro.markov_tau;
  const double q_m = gyro.markovDrivingPsd();
  const double p_m0 = gyro.markov_sigma * gyro.markov_sigma;  // stationary start, §2.1
  auto line = [&](const char* source, double p_static, double p_rotating, double p_two_position) {
    return BudgetLine{source, azimuthSigma(p_static, t, lat), azimuthSigma(p_rotating, t, lat),
                      azimuthSigma(p_two_position, t, lat)};
  };

  ErrorBudget b;
  b.bias = line("bias", staticBiasVariance(gyro.bias_sigma, t), rotatingBiasVariance(gyro.bias_sigma, w, t),
                twoPositionBiasVariance(gyro.bias_sigma, t));
  b.arw = line("arw", staticArwVariance(gyro.arw, t), rotatingArwVariance(gyro.arw, w, t),
               twoPositionArwVariance(gyro.arw, t));
  b.rrw = line("rrw", staticRrwVariance(gyro.rrw, t), rotatingRrwVariance(gyro.rrw, w, t),
               twoPositionRrwVariance(gyro.rrw, t));
  b.markov_drive = line("markov_drive", staticMarkovDriveVariance(q_m, tau, t),
                        rotatingMarkovDriveVariance(q_m, tau, w, t), twoPositionMarkovDriveVariance(q_m, tau, t));
  b.markov_init = line("markov_init", staticMarkovInitVariance(p_m0, tau, t),
                       rotatingMarkovInitVariance(p_m0, tau, w, t), twoPositionMarkovInitVariance(p_m0, tau, t));
  b.markov = rssLine("markov", {&b.markov_drive, &b.markov_init});
  b.total = rssLine("total", {&b.bias, &b.arw, &b.rrw, &b.markov});

  // φ_D = ε_E/(Ω cos L) − tan L ∇_E/g: under the averaging model ∇_E is averaged over T exactly
  // like a constant gyro bias, so rotation and the flip act on it through the same kernel.
  const double g = normalGravity(lat, site.height);
  const double accel_scale = std::abs(std::tan(lat)) / g;
  const double accel_bias = imu.accel.bias_sigma;
  b.accel =
      BudgetLine{"accel", accel_scale * accel_bias, accel_scale * std::sqrt(rotatingBiasVariance(accel_bias, w, t)) / t,
                 accel_scale * std::sqrt(twoPositionBiasVariance(accel_bias, t)) / t};
  return b;
}

ErrorBudget azimuthErrorBudget(const Parameters& params) {
  return azimuthErrorBudget(params.imu, params.site, params.schedule.duration, params.schedule.rotation_rate);
}

}  // namespace nf::est
