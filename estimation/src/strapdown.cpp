#include "nf/estimation/strapdown.h"

#include <cmath>

#include "nf/estimation/earth.h"
#include "nf/estimation/rotation.h"

namespace nf::est {

namespace {

// Below this angle the series of cos(|v|/2) and sin(|v|/2)/|v| through |v|^4 is exact to double
// precision (first omitted term |v|^6/46080 < 1e-19). Every per-sample increment of this bench is
// far below it (10 deg/s at 100 Hz is 1.75e-3 rad; the Earth turns 7.3e-7 rad in 10 ms), so the
// hot path needs no trig and no caching on dt; larger angles fall back to the closed form.
constexpr double kSeriesAngleSq = 4e-3 * 4e-3;

Eigen::Quaterniond incrementQuat(const Eigen::Vector3d& v) {
  const double a2 = v.squaredNorm();
  if (a2 >= kSeriesAngleSq) return quatFromRotationVector(v);
  const double w = 1.0 - a2 * (1.0 / 8.0) + a2 * a2 * (1.0 / 384.0);
  const double k = 0.5 - a2 * (1.0 / 48.0) + a2 * a2 * (1.0 / 3840.0);
  return Eigen::Quaterniond(w, k * v.x(), k * v.y(), k * v.z());
}

}  // namespace

Strapdown::Strapdown(const Site& site, const Eigen::Quaterniond& q_b_n)
    : q_b_n_(q_b_n.normalized()), omega_ie_n_(earthRateNed(site.latitude)) {
  // ω_ie^n = Ω [cos L, 0, −sin L], so the Coriolis factor 2Ω sin L is −2 ω_D.
  two_omega_sin_lat_ = -2.0 * omega_ie_n_.z();
}

void Strapdown::update(const Eigen::Vector3d& dtheta, const Eigen::Vector3d& dv, double dt) {
  // Velocity first: §9.2 projects with Ĉ_b^n at the start of the interval.
  // ½Δθ×Δv brings Δv from the body frame at t_k to the body frame at ~mid-interval; the
  // −½[ζ×] term does the same for the nav frame, which turns by ζ = ω_ie^n Δt over the sample.
  // Without it a static IMU sees the fake east acceleration ½ (ω_ie × f^n) of §9.2.
  const Eigen::Vector3d dv_b = dv + 0.5 * dtheta.cross(dv);
  const Eigen::Vector3d dv_n0 = q_b_n_ * dv_b;
  const Eigen::Vector3d zeta = omega_ie_n_ * dt;
  const Eigen::Vector3d dv_n = dv_n0 - 0.5 * zeta.cross(dv_n0);
  // Coriolis uses the velocity at t_k; g^n has no horizontal component, V_D is not mechanized.
  const double coriolis = two_omega_sin_lat_ * dt;
  const double v_n = v_ne_.x();
  const double v_e = v_ne_.y();
  v_ne_.x() = v_n + dv_n.x() - coriolis * v_e;
  v_ne_.y() = v_e + dv_n.y() + coriolis * v_n;

  // Two-sample coning with the previous increment (exact for a linearly varying rate).
  Eigen::Vector3d phi = dtheta;
  if (has_prev_) phi += (1.0 / 12.0) * prev_dtheta_.cross(dtheta);
  prev_dtheta_ = dtheta;
  has_prev_ = true;

  // C_b^n(k+1) = C_{n(k)}^{n(k+1)} C_b^n(k) C_{b(k+1)}^{b(k)}: the nav frame turns by ζ.
  q_b_n_ = incrementQuat(-zeta) * q_b_n_ * incrementQuat(phi);
  q_b_n_.normalize();
}

void Strapdown::correctAttitude(const Eigen::Vector3d& phi) {
  // C ≈ (I + [φ×]) Ĉ (docs/theory.md §1.4): the correction multiplies on the nav (left) side.
  q_b_n_ = incrementQuat(phi) * q_b_n_;
  q_b_n_.normalize();
}

void Strapdown::correctVelocity(const Eigen::Vector2d& dv_ne) {
  v_ne_ -= dv_ne;
}

}  // namespace nf::est
