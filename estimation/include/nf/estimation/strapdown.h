#pragma once
// Strapdown mechanization at a fixed site (docs/theory.md §9.1, §9.2): quaternion attitude from
// angle increments with two-sample coning, horizontal NED velocity with Earth rate and Coriolis
// (V_D ≡ 0: the vertical channel is not mechanized). Inputs are increments already compensated for
// the estimated sensor errors; error feedback (§9.3 step 7) goes through correctAttitude /
// correctVelocity.
#include <Eigen/Core>
#include <Eigen/Geometry>

#include "nf/estimation/parameters.h"

namespace nf::est {

class Strapdown {
 public:
  /// [in] site: latitude/height (Earth rate, gravity); [in] q_b_n: initial attitude C_b^n.
  Strapdown(const Site& site, const Eigen::Quaterniond& q_b_n);

  /// Advance by one sample: dtheta [rad], dv [m/s] over dt [s], body frame, compensated.
  void update(const Eigen::Vector3d& dtheta, const Eigen::Vector3d& dv, double dt);

  const Eigen::Quaterniond& attitude() const { return q_b_n_; }            ///< q_b^n
  Eigen::Matrix3d bodyToNav() const { return q_b_n_.toRotationMatrix(); }  ///< C_b^n
  const Eigen::Vector2d& velocityNe() const { return v_ne_; }              ///< [V_N, V_E] [m/s]

  /// Apply an estimated attitude error φ (phi-angle, nav frame): Ĉ ← exp([φ×]) Ĉ.
  void correctAttitude(const Eigen::Vector3d& phi);
  /// Apply an estimated velocity error: V̂ ← V̂ − δV.
  void correctVelocity(const Eigen::Vector2d& dv_ne);
  void setAttitude(const Eigen::Quaterniond& q_b_n) { q_b_n_ = q_b_n.normalized(); }

 private:
  Eigen::Quaterniond q_b_n_;
  Eigen::Vector2d v_ne_ = Eigen::Vector2d::Zero();
  Eigen::Vector3d omega_ie_n_;
  Eigen::Vector3d prev_dtheta_ = Eigen::Vector3d::Zero();
  bool has_prev_ = false;
  double two_omega_sin_lat_ = 0.0;
};

}  // namespace nf::est
