#include "nf/estimation/coarse_alignment.h"

#include <algorithm>
#include <cmath>
#include <complex>
#include <stdexcept>

#include <Eigen/LU>
#include <Eigen/SVD>

#include "nf/estimation/earth.h"
#include "nf/estimation/rotation.h"

namespace nf::est {

namespace {

// An epoch target j·T/epochs counts as reached when the accumulated time is within this fraction of
// a sample of it: the sum of dt drifts by rounding and must not push an epoch one sample late (or
// the last epoch past T, where samples are ignored).
constexpr double kEpochTolerance = 1e-6;

// ∫_0^t C_n^{n0}(s) f^n ds with C_n^{n0}(s) = exp([u×] Ω s) (docs/theory.md §8 step 3), written
// without the cancellations of 1 − cos x and t − sin(x)/Ω (x = Ωt ≈ 0.01 over a short alignment).
Eigen::Vector3d gravityVelocityN0(const Eigen::Vector3d& u, const Eigen::Vector3d& f_n, double t) {
  const double x = kEarthRate * t;
  const double s = std::sin(0.5 * x);
  const double one_minus_cos = 2.0 * s * s;
  const double x2 = x * x;
  // x − sin x; below x = 0.05 the first omitted series term (x^11/11!) is < 1e-17 relative.
  const double x_minus_sin =
      x < 0.05 ? x * x2 * (1.0 / 6.0 - x2 * (1.0 / 120.0 - x2 * (1.0 / 5040.0 - x2 * (1.0 / 362880.0))))
               : x - std::sin(x);
  return f_n * (std::sin(x) / kEarthRate) + u.cross(f_n) * (one_minus_cos / kEarthRate) +
         u * (u.dot(f_n) * x_minus_sin / kEarthRate);
}

}  // namespace

InertialCoarseAlignment::InertialCoarseAlignment(const Site& site, double duration, int epochs)
    : site_(site), duration_(duration), epochs_(epochs) {
  if (!(duration > 0.0)) throw std::invalid_argument("InertialCoarseAlignment: duration must be > 0");
  // Two non-parallel vector pairs are the minimum for Wahba's problem.
  if (epochs < 2) throw std::invalid_argument("InertialCoarseAlignment: need at least 2 epochs");
  v_b0_epochs_.reserve(static_cast<std::size_t>(epochs));
  t_epochs_.reserve(static_cast<std::size_t>(epochs));
}

void InertialCoarseAlignment::addSample(const ImuSample& sample) {
  if (complete()) return;

  // §8 step 2: rotate the sculling-corrected increment with C_b^{b0} at the start of the sample.
  v_b0_ += q_b_b0_ * (sample.dv + 0.5 * sample.dtheta.cross(sample.dv));

  // §8 step 1: body attitude in the inertial-frozen b0 frame from raw gyros, two-sample coning.
  Eigen::Vector3d phi = sample.dtheta;
  if (has_prev_) phi += (1.0 / 12.0) * prev_dtheta_.cross(sample.dtheta);
  prev_dtheta_ = sample.dtheta;
  has_prev_ = true;
  q_b_b0_ = q_b_b0_ * quatFromRotationVector(phi);
  q_b_b0_.normalize();

  // Time runs from the start of the first sample, so elapsed_ is the end of this sample.
  elapsed_ += sample.dt;
  const double tolerance = kEpochTolerance * sample.dt;
  while (next_epoch_ <= epochs_ && elapsed_ + tolerance >= duration_ * next_epoch_ / static_cast<double>(epochs_)) {
    v_b0_epochs_.push_back(v_b0_);
    t_epochs_.push_back(elapsed_);
    ++next_epoch_;
  }
}

bool InertialCoarseAlignment::complete() const {
  return next_epoch_ > epochs_;
}

Eigen::Matrix3d InertialCoarseAlignment::bodyToNav() const {
  if (!complete()) throw std::logic_error("InertialCoarseAlignment::bodyToNav before complete()");

  const Eigen::Vector3d omega_ie_n = earthRateNed(site_.latitude);
  const Eigen::Vector3d u = omega_ie_n / kEarthRate;
  const Eigen::Vector3d f_n = specificForceAtRestNed(site_.latitude, site_.height);

  // §8 step 4: Wahba's problem, C_{b0}^{n0} = argmin Σ |V^{n0}_j − C V^{b0}_j|².
  Eigen::Matrix3d b = Eigen::Matrix3d::Zero();
  for (std::size_t j = 0; j < t_epochs_.size(); ++j) {
    b += gravityVelocityN0(u, f_n, t_epochs_[j]) * v_b0_epochs_[j].transpose();
  }
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(b, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Matrix3d& uu = svd.matrixU();
  const Eigen::Matrix3d& vv = svd.matrixV();
  // The determinant correction keeps the solution a proper rotation (no reflection).
  const Eigen::Vector3d d(1.0, 1.0, uu.determinant() * vv.determinant());
  const Eigen::Matrix3d c_b0_n0 = uu * d.asDiagonal() * vv.transpose();

  // §8 step 5, at the actual time of the last epoch (the sample boundary at or after T).
  const double t_end = t_epochs_.back();
  const Eigen::Matrix3d c_n0_n = dcmFromRotationVector(-omega_ie_n * t_end);
  return c_n0_n * c_b0_n0 * q_b_b0_.toRotationMatrix();
}

CoarseHeadingBudget coarseHeadingBudget(const ImuErrorModel& model, const Site& site, const CoarseSchedule& schedule) {
  const double t_total = schedule.duration;
  const int n = schedule.epochs;
  if (!(t_total > 0.0)) throw std::invalid_argument("coarseHeadingBudget: duration must be > 0");
  if (n < 2) throw std::invalid_argument("coarseHeadingBudget: need at least 2 epochs");
  const double omega_h = kEarthRate * std::cos(site.latitude);
  if (!(omega_h > 1e-3 * kEarthRate)) throw std::invalid_argument("coarseHeadingBudget: no horizontal Earth rate");
  const double g = normalGravity(site.latitude, site.height);

  // To first order the heading is the t² coefficient of the north Wahba residual over the epochs,
  // δV_N(t_j) = a t_j + b t_j² + e_j with b = (g Ω cos L / 2) δψ (§8.1): w are the least-squares
  // weights of b for the regressors [t, t²] at the epoch times, all weighted alike as in Wahba's sum.
  std::vector<double> t_epoch(static_cast<std::size_t>(n));
  Eigen::Matrix2d normal = Eigen::Matrix2d::Zero();
  for (int j = 0; j < n; ++j) {
    const double t = t_total * (j + 1) / n;
    t_epoch[static_cast<std::size_t>(j)] = t;
    const Eigen::Vector2d x(t, t * t);
    normal += x * x.transpose();
  }
  const Eigen::RowVector2d b_row = normal.inverse().row(1);
  std::vector<double> w(static_cast<std::size_t>(n));
  for (int j = 0; j < n; ++j) {
    const double t = t_epoch[static_cast<std::size_t>(j)];
    w[static_cast<std::size_t>(j)] = b_row.dot(Eigen::Vector2d(t, t * t));
  }

  // δψ = ∫ h(u) ε_E(u) du + ∫ h_a(u) ∇_N(u) du: an east gyro error at u tilts the b0 frame, which
  // integrates into δV_N(t_j) with weight g (t_j − u); an accelerometer error enters δV_N(t_j) for
  // u < t_j. On a turning table the east and north components of body x/y errors carry the phase
  // e^{iωu}, so every gyro and accelerometer source is a quadratic form in k(u) = h(u) e^{iωu}.
  // Cells: ≥ 4096 and ≥ 64 per turn, a multiple of the epochs so each epoch is a cell boundary.
  const double turns = t_total * std::abs(schedule.rotation_rate) / (2.0 * units::kPi);
  int cells = std::max(4096, static_cast<int>(std::ceil(64.0 * turns)));
  cells = std::min(cells, 1 << 22);
  cells = (cells + n - 1) / n * n;
  const double d = t_total / cells;
  std::vector<std::complex<double>> k(static_cast<std::size_t>(cells));
  std::vector<std::complex<double>> ka(static_cast<std::size_t>(cells));
  for (int i = 0; i < cells; ++i) {
    const double u = (i + 0.5) * d;
    double h = 0.0;
    double ha = 0.0;
    for (int j = 0; j < n; ++j) {
      const double tj = t_epoch[static_cast<std::size_t>(j)];
      if (u < tj) {
        h += w[static_cast<std::size_t>(j)] * (tj - u);
        ha += w[static_cast<std::size_t>(j)];
      }
    }
    const std::complex<double> phase = std::polar(1.0, schedule.rotation_rate * u);
    k[static_cast<std::size_t>(i)] = (2.0 / omega_h) * h * phase;
    ka[static_cast<std::size_t>(i)] = (2.0 / (g * omega_h)) * ha * phase;
  }

  const GyroErrorModel& gy = model.gyro;
  const double bias_var = gy.bias_sigma * gy.bias_sigma + gy.rrw * gy.rrw * schedule.gyro_rrw_age;
  std::complex<double> sum_k = 0.0;
  std::complex<double> sum_ka = 0.0;
  double sum_k2 = 0.0;
  double sum_ka2 = 0.0;
  for (int i = 0; i < cells; ++i) {
    sum_k += k[static_cast<std::size_t>(i)] * d;
    sum_ka += ka[static_cast<std::size_t>(i)] * d;
    sum_k2 += std::norm(k[static_cast<std::size_t>(i)]) * d;
    sum_ka2 += std::norm(ka[static_cast<std::size_t>(i)]) * d;
  }
  // Random walk: Cov(W(u), W(v)) = min(u, v) = ∫ 1(s<u) 1(s<v) ds, so the form is ∫ |∫_s^T k|² ds.
  double rrw_form = 0.0;
  std::complex<double> tail = 0.0;
  for (int i = cells - 1; i >= 0; --i) {
    const std::complex<double> cell = k[static_cast<std::size_t>(i)] * d;
    rrw_form += std::norm(tail + 0.5 * cell) * d;
    tail += cell;
  }
  // Gauss–Markov, stationary: R = σ² e^{−|u−v|/τ}, integrated exactly over each pair of cells (k
  // constant on a cell), so a τ shorter than a cell is still right; the off-diagonal sum by recursion.
  double markov_form = 0.0;
  if (gy.markov_sigma > 0.0) {
    const double tau = gy.markov_tau;
    const double one_minus_rho = -std::expm1(-d / tau);
    const double rho = 1.0 - one_minus_rho;
    // Cells i > l: ∫∫ e^{−(u−v)/τ} = τ² (1 − ρ)² ρ^{i−l−1}; one cell with itself: 2τ (d − τ (1 − ρ)).
    const double off = tau * tau * one_minus_rho * one_minus_rho;
    const double diag = 2.0 * tau * (d - tau * one_minus_rho);
    std::complex<double> s = 0.0;  // Σ_{l<i} conj(k_l) ρ^{i−1−l}
    double cross = 0.0;
    for (int i = 0; i < cells; ++i) {
      const std::complex<double> ki = k[static_cast<std::size_t>(i)];
      cross += (ki * s).real();
      s = rho * s + std::conj(ki);
    }
    markov_form = diag * sum_k2 / d + 2.0 * off * cross;
  }

  CoarseHeadingBudget b;
  b.gyro_bias = std::sqrt(bias_var) * std::abs(sum_k);
  b.gyro_arw = gy.arw * std::sqrt(sum_k2);
  b.gyro_rrw = gy.rrw * std::sqrt(rrw_form);
  b.gyro_markov = gy.markov_sigma * std::sqrt(std::max(0.0, markov_form));
  // The z gyro turns C_b^{b0}(T) about the vertical by ∫_0^T ε_z: one axis, not modulated.
  const double tau = gy.markov_tau;
  const double z_var =
      bias_var * t_total * t_total + gy.arw * gy.arw * t_total + gy.rrw * gy.rrw * t_total * t_total * t_total / 3.0 +
      (gy.markov_sigma > 0.0
           ? gy.markov_sigma * gy.markov_sigma * 2.0 * tau * (t_total + tau * std::expm1(-t_total / tau))
           : 0.0);
  b.vertical_gyro = std::sqrt(z_var);
  // At rest a constant ∇ is a tilt (the t regressor takes it), except that b0 turns with the Earth:
  // the east bias then grows a t² term, the gyrocompass's tan L ∇_E/g (§3.1). Turning, the x/y
  // bias is modulated and what the epochs do not cancel is in k_a.
  b.accel_bias = schedule.rotation_rate == 0.0 ? model.accel.bias_sigma * std::tan(site.latitude) / g
                                               : model.accel.bias_sigma * std::abs(sum_ka);
  b.accel_vrw = model.accel.vrw * std::sqrt(sum_ka2);
  b.total = std::sqrt(b.gyro_bias * b.gyro_bias + b.gyro_arw * b.gyro_arw + b.gyro_rrw * b.gyro_rrw +
                      b.gyro_markov * b.gyro_markov + b.vertical_gyro * b.vertical_gyro + b.accel_bias * b.accel_bias +
                      b.accel_vrw * b.accel_vrw);
  return b;
}

}  // namespace nf::est
