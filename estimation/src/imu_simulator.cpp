#include "nf/estimation/imu_simulator.h"

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "nf/estimation/earth.h"
#include "nf/estimation/lever_arm.h"
#include "nf/estimation/rotation.h"

namespace nf::est {
namespace {

std::uint64_t splitmix64(std::uint64_t& x) {
  std::uint64_t z = (x += 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

std::uint64_t rotl(std::uint64_t x, int k) {
  return (x << k) | (x >> (64 - k));
}

// sin(x)/x; the quotient itself is accurate for any x != 0, only x = 0 needs the limit. The series
// below 1e-4 keeps the result smooth in x (the next term, x^4/120, is below 1e-18).
double sinc(double x) {
  if (std::abs(x) < 1e-4) return 1.0 - x * x / 6.0;
  return std::sin(x) / x;
}

}  // namespace

NormalRng::NormalRng(std::uint64_t seed) {
  std::uint64_t x = seed;
  for (std::uint64_t& s : s_) s = splitmix64(x);
}

std::uint64_t NormalRng::next() {
  // xoshiro256** (Blackman & Vigna 2018).
  const std::uint64_t result = rotl(s_[1] * 5, 7) * 9;
  const std::uint64_t t = s_[1] << 17;
  s_[2] ^= s_[0];
  s_[3] ^= s_[1];
  s_[1] ^= s_[2];
  s_[0] ^= s_[3];
  s_[2] ^= t;
  s_[3] = rotl(s_[3], 45);
  return result;
}

double NormalRng::uniform() {
  // The top 53 bits fill a double's mantissa exactly: a uniform grid on [0, 1).
  return static_cast<double>(next() >> 11) * 0x1.0p-53;
}

double NormalRng::normal() {
  // Marsaglia polar method: only +, *, log and sqrt, so the deviates do not depend on a
  // standard library's (implementation-defined) std::normal_distribution.
  if (has_spare_) {
    has_spare_ = false;
    return spare_;
  }
  double u = 0.0;
  double v = 0.0;
  double s = 0.0;
  do {
    u = 2.0 * uniform() - 1.0;
    v = 2.0 * uniform() - 1.0;
    s = u * u + v * v;
  } while (s >= 1.0 || s == 0.0);
  const double factor = std::sqrt(-2.0 * std::log(s) / s);
  spare_ = v * factor;
  has_spare_ = true;
  return u * factor;
}

ImuSimulator::ImuSimulator(const SimulationConfig& config, std::uint64_t seed) : config_(config), rng_(seed) {
  if (!(config.sample_rate > 0.0) || !std::isfinite(config.sample_rate)) {
    throw std::invalid_argument("ImuSimulator: sample_rate must be finite and > 0");
  }
  validateErrorModel(config.errors, "ImuSimulator");
  const GyroErrorModel& gyro = config.errors.gyro;
  const AccelErrorModel& accel = config.errors.accel;
  if (config.motion.profile == TableProfile::kTwoPosition && !(config.motion.flip_duration > 0.0)) {
    throw std::invalid_argument("ImuSimulator: two-position flip_duration must be > 0");
  }

  c_r_n_ = dcmFromEuler(config.table_heading, config.table_pitch, config.table_roll);
  c_b_table_ = dcmFromRotationVector(config.mounting_misalignment);
  omega_ie_n_ = earthRateNed(config.site.latitude);
  f_n_ = specificForceAtRestNed(config.site.latitude, config.site.height);

  // Body = table rotated by C_b^table, so C_b^n(t) = C_r^n C_b^table R_u(α) with u = C_table^b e_z:
  // the table turns the body about u, and M_k = ∫ R_u(α)^T dt applies to the α = 0 body vectors.
  const Eigen::Matrix3d c_table_b = c_b_table_.transpose();
  table_axis_b_ = c_table_b.col(2);
  const Eigen::Vector3d& u = table_axis_b_;
  const Eigen::Vector3d omega_b0 = c_table_b * (c_r_n_.transpose() * omega_ie_n_);
  const Eigen::Vector3d f_b0 = c_table_b * (c_r_n_.transpose() * f_n_);
  // Splitting along u once keeps each sample to scalar * vector sums; for u = e_z the split is
  // exact (no rounding), so an aligned IMU sees exactly Rz(α)^T C_n^r ω.
  omega_par_b_ = u.dot(omega_b0) * u;
  omega_perp_b_ = omega_b0 - omega_par_b_;
  omega_cross_b_ = u.cross(omega_b0);
  f_par_b_ = u.dot(f_b0) * u;
  f_perp_b_ = f_b0 - f_par_b_;
  f_cross_b_ = u.cross(f_b0);
  if (u == Eigen::Vector3d::UnitZ()) {
    omega_par_b_ = {0.0, 0.0, omega_b0.z()};
    omega_perp_b_ = {omega_b0.x(), omega_b0.y(), 0.0};
    f_par_b_ = {0.0, 0.0, f_b0.z()};
    f_perp_b_ = {f_b0.x(), f_b0.y(), 0.0};
  }

  const double dt = 1.0 / config.sample_rate;
  markov_a_ = gyro.markov_sigma > 0.0 ? std::exp(-dt / gyro.markov_tau) : 0.0;
  markov_step_ = gyro.markov_sigma * std::sqrt(1.0 - markov_a_ * markov_a_);
  rrw_step_ = gyro.rrw * std::sqrt(dt);
  arw_step_ = gyro.arw * std::sqrt(dt);
  vrw_step_ = accel.vrw * std::sqrt(dt);

  // Draw order is part of the determinism contract: gyro biases x,y,z, Markov start values x,y,z,
  // accel biases x,y,z; then per sample (GM, RRW, ARW) for gyro x,y,z and VRW for accel x,y,z.
  // Every deviate is drawn even when its sigma is zero, so switching one error source off leaves
  // the others' realisations unchanged (common random numbers across configurations).
  for (int i = 0; i < 3; ++i) errors_.gyro_bias[i] = gyro.bias_sigma * rng_.normal();
  for (int i = 0; i < 3; ++i) errors_.gyro_markov[i] = gyro.markov_sigma * rng_.normal();
  for (int i = 0; i < 3; ++i) errors_.accel_bias[i] = accel.bias_sigma * rng_.normal();
  errors_.gyro_rrw.setZero();
  last_alpha_ = config.motion.angle(0.0);
  // A profile that starts turning (continuous) turns from before t = 0: no tangential kick at the
  // first sample. A driven table starts from the static motion, at rest.
  last_rate_ = config.motion.rate(0.0);
}

Eigen::Matrix3d ImuSimulator::tableToNav() const {
  return c_r_n_;
}

Eigen::Matrix3d ImuSimulator::bodyToNav() const {
  return c_r_n_ * rotZ(last_alpha_) * c_b_table_;
}

ImuSample ImuSimulator::next() {
  const TableMotion& motion = config_.motion;
  // Timestamps from the counter, not by accumulation, so t does not drift over long records.
  const double t0 = static_cast<double>(seq_) / config_.sample_rate;
  const double t1 = static_cast<double>(seq_ + 1) / config_.sample_rate;
  const double dt = t1 - t0;
  const double alpha0 = motion.angle(t0);
  const double alpha1 = motion.angle(t1);

  // ∫ cos α dt and ∫ sin α dt over the sample; α is linear on each piece between breakpoints.
  // With ᾱ the piece's mid angle and δ its angle change, ∫cos = h cos ᾱ sinc(δ/2) and
  // ∫sin = h sin ᾱ sinc(δ/2): the closed form of §2.4 without its cancellation at small α̇ h,
  // and continuous into the α̇ = 0 case.
  double int_cos = 0.0;
  double int_sin = 0.0;
  // The rate is constant on each piece: ∫α̇² dt is Σ δ²/h, and the last piece's rate is the end rate.
  double int_rate_sq = 0.0;
  double end_rate = last_rate_;
  auto add_piece = [&](double ta, double tb, double aa, double ab) {
    const double h = tb - ta;
    const double mid = 0.5 * (aa + ab);
    const double k = h * sinc(0.5 * (ab - aa));
    int_cos += k * std::cos(mid);
    int_sin += k * std::sin(mid);
    if (h > 0.0) {
      end_rate = (ab - aa) / h;
      int_rate_sq += (ab - aa) * end_rate;
    }
  };
  if (motion.profile == TableProfile::kTwoPosition) {
    // Empty in all but the (at most two) samples that straddle a flip edge: no allocation then.
    const std::vector<double> breaks = motion.breakpoints(t0, t1);
    double ta = t0;
    double aa = alpha0;
    for (double tb : breaks) {
      const double ab = motion.angle(tb);
      add_piece(ta, tb, aa, ab);
      ta = tb;
      aa = ab;
    }
    add_piece(ta, t1, aa, alpha1);
  } else {
    add_piece(t0, t1, alpha0, alpha1);
  }
  return finishSample(t1, dt, int_cos, int_sin, alpha1 - alpha0, alpha1, int_rate_sq, end_rate);
}

ImuSample ImuSimulator::nextDriven(const AnglePoint* knots, std::size_t count) {
  const double t0 = static_cast<double>(seq_) / config_.sample_rate;
  const double t1 = static_cast<double>(seq_ + 1) / config_.sample_rate;
  if (count < 2 || knots[0].t > t0 + 1e-9 || std::abs(knots[count - 1].t - t1) > 1e-9) {
    throw std::invalid_argument("ImuSimulator::nextDriven: knots must span the sample interval [" + std::to_string(t0) +
                                ", " + std::to_string(t1) + "] s");
  }
  double int_cos = 0.0;
  double int_sin = 0.0;
  double int_rate_sq = 0.0;
  double end_rate = last_rate_;
  for (std::size_t i = 1; i < count; ++i) {
    // Clip the first piece at t0 (a knot may sit before the interval's start).
    double ta = knots[i - 1].t;
    double aa = knots[i - 1].alpha;
    const double tb = knots[i].t;
    const double ab = knots[i].alpha;
    if (tb <= t0) continue;
    if (ta < t0) {
      aa += (ab - aa) * (t0 - ta) / (tb - ta);
      ta = t0;
    }
    const double h = tb - ta;
    if (h <= 0.0) continue;
    const double k = h * sinc(0.5 * (ab - aa));
    int_cos += k * std::cos(0.5 * (aa + ab));
    int_sin += k * std::sin(0.5 * (aa + ab));
    end_rate = (ab - aa) / h;
    int_rate_sq += (ab - aa) * end_rate;
  }
  return finishSample(t1, t1 - t0, int_cos, int_sin, knots[count - 1].alpha - last_alpha_, knots[count - 1].alpha,
                      int_rate_sq, end_rate);
}

ImuSample ImuSimulator::finishSample(double t1, double dt, double int_cos, double int_sin, double delta_alpha,
                                     double alpha1, double int_rate_sq, double end_rate) {
  ImuSample sample;
  sample.t = t1;
  sample.dt = dt;
  sample.seq = seq_;
  sample.table_angle = alpha1;
  // M_k v = Ic v_perp − Is (u × v) + Δt v_par (§2.4, general axis u); table term Δα u.
  sample.dtheta = int_cos * omega_perp_b_ - int_sin * omega_cross_b_ + dt * omega_par_b_ + delta_alpha * table_axis_b_;
  sample.dv = int_cos * f_perp_b_ - int_sin * f_cross_b_ + dt * f_par_b_;
  // Earth rate's share of ω (Ω² r ≈ 5e-10 m/s², 2 α̇ Ω r ≈ 0.25 µg at 10 deg/s and 0.1 m) is left
  // out: the table rate is all that moves the accelerometers measurably.
  if (!config_.lever_arm.isZero()) {
    sample.dv += leverArmVelocityIncrement(table_axis_b_, config_.lever_arm, end_rate - last_rate_, int_rate_sq);
  }

  for (int i = 0; i < 3; ++i) {
    const double m0 = errors_.gyro_markov[i];
    const double r0 = errors_.gyro_rrw[i];
    const double m1 = markov_a_ * m0 + markov_step_ * rng_.normal();
    const double r1 = r0 + rrw_step_ * rng_.normal();
    const double white = arw_step_ * rng_.normal();
    // Trapezoid for ∫(r + m) dt over the sample (§2.4; accurate to O(Δt²/τ)).
    sample.dtheta[i] += errors_.gyro_bias[i] * dt + 0.5 * (r0 + r1) * dt + 0.5 * (m0 + m1) * dt + white;
    errors_.gyro_markov[i] = m1;
    errors_.gyro_rrw[i] = r1;
  }
  for (int i = 0; i < 3; ++i) {
    sample.dv[i] += errors_.accel_bias[i] * dt + vrw_step_ * rng_.normal();
  }

  t_ = t1;
  ++seq_;
  last_alpha_ = alpha1;
  last_rate_ = end_rate;
  return sample;
}

}  // namespace nf::est
