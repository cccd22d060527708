#include "nf/estimation/coarse_alignment.h"

#include <cmath>
#include <stdexcept>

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

}  // namespace nf::est
