#include "nf/estimation/alignment_filter.h"

#include <algorithm>
#include <cmath>

#include "nf/core/units.h"
#include "nf/estimation/earth.h"
#include "nf/estimation/error_state_model.h"
#include "nf/estimation/kalman.h"
#include "nf/estimation/lever_arm.h"
#include "nf/estimation/rotation.h"
#include "nf/estimation/strapdown.h"

namespace nf::est {
namespace {

using Mat3 = Eigen::Matrix3d;
using Vec3 = Eigen::Vector3d;
constexpr int kNav = state::kNav;

// Error-state filter with N states (5 or 16). The first five states are the nav block [φ, δV];
// the rest are sensor states whose own dynamics are diagonal (random constants and first-order
// Markov), which the propagation exploits.
template <int N>
class ErrorStateFilter {
 public:
  static constexpr int kSensors = N - kNav;
  using MatN = Eigen::Matrix<double, N, N>;
  using VecN = Eigen::Matrix<double, N, 1>;

  ErrorStateFilter(const Parameters& params, ErrorModel model)
      : params_(params),
        p_(initialCovariance(model, params)),
        x_(VecN::Zero()),
        omega_ie_(earthRateNed(params.site.latitude)),
        gravity_(normalGravity(params.site.latitude, params.site.height)) {}

  /// One step of Φ ≈ I + FΔt + ½F²Δt², Q_d ≈ ½(Φ GQG^T Φ^T + GQG^T)Δt (§7.1 real-time form) at the
  /// mid-interval attitude c_mid.
  void predict(const Mat3& c_mid, double dt) {
    using namespace state;
    // Nav block A (5×5) and nav-sensor coupling B (5×(N−5)) of F.
    Eigen::Matrix<double, kNav, kNav> a = Eigen::Matrix<double, kNav, kNav>::Zero();
    a.template block<3, 3>(0, 0) = -skew(omega_ie_);
    a(3, 1) = gravity_;
    a(4, 0) = -gravity_;
    // F_vv = −2[ω_ie×] (horizontal part); Ω_D = −ΩsinL.
    a(3, 4) = 2.0 * omega_ie_.z();
    a(4, 3) = -2.0 * omega_ie_.z();
    const Eigen::Matrix<double, kNav, kNav> phi_nn =
        Eigen::Matrix<double, kNav, kNav>::Identity() + a * dt + 0.5 * a * a * dt * dt;
    const auto& gyro = params_.imu.gyro;
    // GQG^T of the nav block: gyro white noise through −C, accel white noise through C_2.
    Eigen::Matrix<double, kNav, kNav> q_nn = Eigen::Matrix<double, kNav, kNav>::Zero();
    q_nn.template block<3, 3>(0, 0) = gyro.arw * gyro.arw * (c_mid * c_mid.transpose());
    const Eigen::Matrix2d c2 = c_mid.template topLeftCorner<2, 2>();
    q_nn.template block<2, 2>(3, 3) = params_.imu.accel.vrw * params_.imu.accel.vrw * (c2 * c2.transpose());

    if constexpr (kSensors == 0) {
      MatN q_d = 0.5 * (phi_nn * q_nn * phi_nn.transpose() + q_nn) * dt;
      kalmanPredict(p_, phi_nn, q_d);
    } else {
      using MatNS = Eigen::Matrix<double, kNav, kSensors>;
      using VecS = Eigen::Matrix<double, kSensors, 1>;
      MatNS b = MatNS::Zero();
      b.template block<2, 2>(3, kAccelBias - kNav) = c2;
      for (int blk : {kGyroBias, kGyroRrw, kGyroMarkov}) b.template block<3, 3>(0, blk - kNav) = -c_mid;
      VecS d = VecS::Zero();  // diagonal of the sensor block of F
      d.template segment<3>(kGyroMarkov - kNav).setConstant(-1.0 / gyro.markov_tau);
      const VecS phi_ss = (d * dt).array().exp().matrix();
      const MatNS phi_ns = b * dt + 0.5 * (a * b + b * d.asDiagonal()) * dt * dt;
      VecS q_ss = VecS::Zero();  // sensor-block GQG^T (diagonal)
      q_ss.template segment<3>(kGyroRrw - kNav).setConstant(gyro.rrw * gyro.rrw);
      q_ss.template segment<3>(kGyroMarkov - kNav).setConstant(gyro.markovDrivingPsd());

      // Φ P Φ^T by blocks: Φ = [[Φnn, Φns], [0, diag(Φss)]].
      const auto p_nn = p_.template topLeftCorner<kNav, kNav>();
      const auto p_ns = p_.template topRightCorner<kNav, kSensors>();
      const auto p_ss = p_.template bottomRightCorner<kSensors, kSensors>();
      const MatNS top = phi_nn * p_ns + phi_ns * p_ss;  // (Φ P)_ns
      const Eigen::Matrix<double, kNav, kNav> top_nn = phi_nn * p_nn + phi_ns * p_ns.transpose();
      Eigen::Matrix<double, kNav, kNav> new_nn = top_nn * phi_nn.transpose() + top * phi_ns.transpose();
      MatNS new_ns = top * phi_ss.asDiagonal();
      Eigen::Matrix<double, kSensors, kSensors> new_ss = phi_ss.asDiagonal() * p_ss * phi_ss.asDiagonal();
      // Q_d trapezoid: ½(Φ Qc Φ^T + Qc) Δt with Qc = blkdiag(q_nn, diag(q_ss)).
      new_nn +=
          0.5 * dt * (phi_nn * q_nn * phi_nn.transpose() + phi_ns * q_ss.asDiagonal() * phi_ns.transpose() + q_nn);
      new_ns += 0.5 * dt * (phi_ns * (q_ss.cwiseProduct(phi_ss)).asDiagonal());
      new_ss.diagonal() += 0.5 * dt * (q_ss.cwiseProduct(phi_ss.cwiseProduct(phi_ss)) + q_ss);
      p_.template topLeftCorner<kNav, kNav>() = 0.5 * (new_nn + new_nn.transpose());
      p_.template topRightCorner<kNav, kSensors>() = new_ns;
      p_.template bottomLeftCorner<kSensors, kNav>() = new_ns.transpose();
      p_.template bottomRightCorner<kSensors, kSensors>() = new_ss;
      // State: φ, δV are zero after feedback, so only the Markov estimate moves.
      x_.template segment<3>(kGyroMarkov) *= std::exp(-dt / gyro.markov_tau);
    }
  }

  /// Zero-velocity update: z = V̂_NE (true V = 0), H selects δV. Joseph form expanded for the
  /// selection matrix: P − K(HP) − (HP)^T K^T + K S K^T.
  void velocityUpdate(const Eigen::Vector2d& v_ne, double r) {
    const Eigen::Matrix<double, 2, N> hp = p_.template middleRows<2>(state::kVelocity);
    Eigen::Matrix2d s = hp.template middleCols<2>(state::kVelocity);
    s.diagonal().array() += r;
    const Eigen::Matrix<double, N, 2> k = checkedGain(Eigen::Matrix<double, N, 2>(hp.transpose()), s);
    const Eigen::Vector2d innovation = v_ne - x_.template segment<2>(state::kVelocity);
    x_ += k * innovation;
    const MatN khp = k * hp;
    MatN next = p_ - khp - khp.transpose() + k * s * k.transpose();
    p_ = 0.5 * (next + next.transpose());
  }

  /// Generic update (used for the per-turn extended observation).
  template <int M>
  void update(const Eigen::Matrix<double, M, 1>& innovation, const Eigen::Matrix<double, M, N>& h,
              const Eigen::Matrix<double, M, M>& r) {
    const Eigen::Matrix<double, N, M> k = kalmanGain(p_, h, r);
    x_ += k * innovation;
    josephUpdate(p_, k, h, r);
  }

  /// Scalar update (one measurement row), Joseph form.
  void scalarUpdate(double innovation, const Eigen::Matrix<double, N, 1>& h_col, double r) {
    const VecN pht = p_ * h_col;
    const Eigen::Matrix<double, 1, 1> s(h_col.dot(pht) + r);
    const VecN k = checkedGain(pht, s);
    x_ += k * innovation;
    const MatN i_kh = MatN::Identity() - k * h_col.transpose();
    MatN next = i_kh * p_ * i_kh.transpose() + r * k * k.transpose();
    p_ = 0.5 * (next + next.transpose());
  }

  Vec3 driftEstimate() const {
    if constexpr (kSensors == 0) {
      return Vec3::Zero();
    } else {
      return x_.template segment<3>(state::kGyroBias) + x_.template segment<3>(state::kGyroRrw) +
             x_.template segment<3>(state::kGyroMarkov);
    }
  }
  Eigen::Vector2d accelBiasEstimate() const {
    if constexpr (kSensors == 0) {
      return Eigen::Vector2d::Zero();
    } else {
      return x_.template segment<2>(state::kAccelBias);
    }
  }
  /// Hand the attitude and velocity estimates to the mechanization and zero them (§9.3 step 7).
  void takeNavCorrections(Vec3& phi, Eigen::Vector2d& dv) {
    phi = x_.template segment<3>(state::kAttitude);
    dv = x_.template segment<2>(state::kVelocity);
    x_.template head<kNav>().setZero();
  }

  const MatN& covariance() const { return p_; }
  const VecN& state() const { return x_; }

 private:
  Parameters params_;
  MatN p_;
  VecN x_;
  Vec3 omega_ie_;
  double gravity_;
};

}  // namespace

TableMotion alignmentMotion(Algorithm algorithm, const AlignmentSchedule& schedule, double start_angle) {
  switch (algorithm) {
    case Algorithm::kFixed:
      return TableMotion::fixed(start_angle);
    case Algorithm::kTwoPosition:
      return TableMotion::twoPosition(schedule.flip_time, schedule.flip_duration, start_angle);
    case Algorithm::kContinuous:
    case Algorithm::kContinuousExt:
      return TableMotion::continuous(schedule.rotation_rate, start_angle);
  }
  return TableMotion::fixed(start_angle);
}

struct AlignmentFilter::Impl {
  Impl(Algorithm algorithm_in, const Parameters& params_in, const Mat3& c_b_n, double start_time, double start_angle,
       const AlignmentFilterOptions& options_in)
      : algorithm(algorithm_in),
        params(params_in),
        options(options_in),
        strapdown(params_in.site, Eigen::Quaterniond(c_b_n)),
        omega_ie(earthRateNed(params_in.site.latitude)),
        omega_skew(skew(omega_ie)),
        t(start_time),
        table_angle(start_angle),
        c_b_table(dcmFromRotationVector(params_in.mounting.misalignment)),
        table_axis_b(c_b_table.transpose().col(2)),
        turn_start_angle(start_angle) {
    if (algorithm == Algorithm::kFixed) {
      fixed = std::make_unique<ErrorStateFilter<5>>(params, ErrorModel::kNav5);
    } else {
      full = std::make_unique<ErrorStateFilter<16>>(params, ErrorModel::kFull16);
    }
    c_current = strapdown.bodyToNav();
    c_step_start = c_current;
  }

  void addSample(const ImuSample& s) {
    const Vec3 drift = full ? full->driftEstimate() : Vec3::Zero();
    Vec3 accel_bias = Vec3::Zero();
    if (full) accel_bias.head<2>() = full->accelBiasEstimate();
    const Mat3 c_before = c_current;
    strapdown.update(s.dtheta - drift * s.dt, s.dv - leverArmIncrement(s) - accel_bias * s.dt, s.dt);
    c_current = strapdown.bodyToNav();
    const Mat3& c_after = c_current;
    if (algorithm == Algorithm::kContinuousExt) accumulateTurn(s, 0.5 * (c_before + c_after));
    t = s.t;
    table_angle = s.table_angle;
    step_time += s.dt;
    if (step_time >= params.schedule.filter_dt * (1.0 - 1e-6)) filterStep(c_after);
  }

  // §6.6: the predicted lever-arm velocity increment, from the encoder rate of the sample (its
  // mean over the sample; the tangential term is the change of that mean from the last sample, so
  // over a flip or a spin-up the kicks sum to the true rate change). The first sample only sets
  // the rate: the strapdown starts at rest with the axis point, whatever the table is doing.
  Vec3 leverArmIncrement(const ImuSample& s) {
    if (params.mounting.lever_arm.isZero() || !(s.dt > 0.0)) return Vec3::Zero();
    const double rate = (s.table_angle - table_angle) / s.dt;
    const double rate_change = have_rate ? rate - last_rate : 0.0;
    last_rate = rate;
    have_rate = true;
    return leverArmVelocityIncrement(table_axis_b, params.mounting.lever_arm, rate_change, rate * rate * s.dt);
  }

  // §6.4: integrate raw gyro minus table rate minus predicted Earth rate over each full turn,
  // splitting a sample at the boundary in proportion to the encoder angle.
  void accumulateTurn(const ImuSample& s, const Mat3& c_mid) {
    const double d_alpha = s.table_angle - table_angle;
    const double boundary = turn_start_angle + units::kTwoPi * (turn_count + 1);
    double fraction = 1.0;
    const bool crosses = d_alpha != 0.0 && s.table_angle >= boundary;
    if (crosses) fraction = std::clamp((boundary - table_angle) / d_alpha, 0.0, 1.0);
    addToTurn(s, c_mid, fraction, d_alpha);
    if (crosses) {
      pending_ext = true;
      ext_z = turn_z;
      ext_h_phi_acc = turn_h_phi_acc;
      ext_time = turn_time;
      turn_z.setZero();
      turn_h_phi_acc.setZero();
      turn_time = 0.0;
      ++turn_count;
      addToTurn(s, c_mid, 1.0 - fraction, d_alpha);
    }
  }

  void addToTurn(const ImuSample& s, const Mat3& c_mid, double fraction, double d_alpha) {
    if (fraction <= 0.0) return;
    const double dt = fraction * s.dt;
    // The table turns the body about the known axis u (e_z unless a misalignment is known, §6.5).
    turn_z += fraction * s.dtheta - fraction * d_alpha * table_axis_b - c_mid.transpose() * omega_ie * dt;
    turn_h_phi_acc += c_mid.transpose() * omega_skew * dt;
    turn_time += dt;
  }

  void filterStep(const Mat3& c_now) {
    const Mat3 c_mid = 0.5 * (c_step_start + c_now);
    const double dt = step_time;
    const double r_vel = params.tuning.velocity_meas_sigma * params.tuning.velocity_meas_sigma;
    Vec3 phi;
    Eigen::Vector2d dv;
    if (fixed) {
      fixed->predict(c_mid, dt);
      fixed->velocityUpdate(strapdown.velocityNe(), r_vel);
      fixed->takeNavCorrections(phi, dv);
    } else {
      full->predict(c_mid, dt);
      full->velocityUpdate(strapdown.velocityNe(), r_vel);
      if (pending_ext) extendedUpdate();
      full->takeNavCorrections(phi, dv);
    }
    strapdown.correctAttitude(phi);
    strapdown.correctVelocity(dv);
    c_current = strapdown.bodyToNav();
    c_step_start = c_current;
    step_time = 0.0;
  }

  // §6.3 paper form: z = ε̄ + H_φ φ + w̄, R = N²/T_c. φ̂ = 0 between feedbacks except for the
  // velocity update just applied, which H_φ x̂(φ) accounts for.
  void extendedUpdate() {
    using namespace state;
    pending_ext = false;
    ++ext_updates;
    const Vec3 z = ext_z / ext_time;
    const Mat3 h_phi = ext_h_phi_acc / ext_time;
    Eigen::Matrix<double, 3, 16> h = Eigen::Matrix<double, 3, 16>::Zero();
    h.block<3, 3>(0, kAttitude) = h_phi;
    for (int blk : {kGyroBias, kGyroRrw, kGyroMarkov}) h.block<3, 3>(0, blk).setIdentity();
    const double r = params.imu.gyro.arw * params.imu.gyro.arw / ext_time;
    const Vec3 innovation = z - h * full->state();
    if (options.extended_z_row_only) {
      full->scalarUpdate(innovation.z(), h.bottomRows<1>().transpose(), r);
    } else {
      full->update<3>(innovation, h, r * Mat3::Identity());
    }
  }

  Mat3 tableToNav() const;

  Algorithm algorithm;
  Parameters params;
  AlignmentFilterOptions options;
  Strapdown strapdown;
  std::unique_ptr<ErrorStateFilter<5>> fixed;
  std::unique_ptr<ErrorStateFilter<16>> full;
  Vec3 omega_ie;
  Mat3 omega_skew;
  double t;
  double table_angle;
  Mat3 c_b_table;     // the known mounting C_b^table (identity: none known)
  Vec3 table_axis_b;  // u = C_table^b e_z, the table axis in body coordinates
  double last_rate = 0.0;
  bool have_rate = false;
  double step_time = 0.0;
  Mat3 c_current;     // Ĉ_b^n after the last sample or correction (saves a quaternion-to-DCM per sample)
  Mat3 c_step_start;  // Ĉ_b^n at the start of the current Kalman step
  // Extended observation: the turn in progress, and the last completed one awaiting its update.
  double turn_start_angle;
  int turn_count = 0;
  Vec3 turn_z = Vec3::Zero();
  Mat3 turn_h_phi_acc = Mat3::Zero();
  double turn_time = 0.0;
  bool pending_ext = false;
  Vec3 ext_z = Vec3::Zero();
  Mat3 ext_h_phi_acc = Mat3::Zero();
  double ext_time = 0.0;
  int ext_updates = 0;
};

AlignmentFilter::AlignmentFilter(Algorithm algorithm, const Parameters& params, const Eigen::Matrix3d& c_b_n,
                                 double start_time, double start_table_angle, const AlignmentFilterOptions& options)
    : impl_(std::make_unique<Impl>(algorithm, params, c_b_n, start_time, start_table_angle, options)) {}

AlignmentFilter::~AlignmentFilter() = default;

void AlignmentFilter::addSample(const ImuSample& sample) {
  impl_->addSample(sample);
}
Algorithm AlignmentFilter::algorithm() const {
  return impl_->algorithm;
}
double AlignmentFilter::time() const {
  return impl_->t;
}
Eigen::Matrix3d AlignmentFilter::bodyToNav() const {
  return impl_->strapdown.bodyToNav();
}

// C_b^n = C_r^n Rz(α) C_b^table, so the table zero's attitude is C_b^n C_table^b Rz(α)^T.
Eigen::Matrix3d AlignmentFilter::Impl::tableToNav() const {
  return strapdown.bodyToNav() * c_b_table.transpose() * rotZ(table_angle).transpose();
}

double AlignmentFilter::tableHeading() const {
  return wrapPi(yawOf(impl_->tableToNav()));
}

Eigen::Vector3d AlignmentFilter::attitudeSigma() const {
  const auto p = impl_->fixed ? Eigen::Matrix3d(impl_->fixed->covariance().topLeftCorner<3, 3>())
                              : Eigen::Matrix3d(impl_->full->covariance().topLeftCorner<3, 3>());
  return p.diagonal().cwiseSqrt();
}

double AlignmentFilter::headingSigma() const {
  const Eigen::Matrix3d c_r_n = impl_->tableToNav();
  const Eigen::RowVector3d h = headingErrorRow(yawOf(c_r_n), pitchOf(c_r_n));
  const auto p = impl_->fixed ? Eigen::Matrix3d(impl_->fixed->covariance().topLeftCorner<3, 3>())
                              : Eigen::Matrix3d(impl_->full->covariance().topLeftCorner<3, 3>());
  return std::sqrt(h * p * h.transpose());
}

Eigen::Vector3d AlignmentFilter::gyroDriftEstimate() const {
  return impl_->full ? impl_->full->driftEstimate() : Eigen::Vector3d::Zero();
}
Eigen::Vector2d AlignmentFilter::accelBiasEstimate() const {
  return impl_->full ? impl_->full->accelBiasEstimate() : Eigen::Vector2d::Zero();
}
Eigen::Vector2d AlignmentFilter::velocity() const {
  return impl_->strapdown.velocityNe();
}
int AlignmentFilter::extendedUpdates() const {
  return impl_->ext_updates;
}

}  // namespace nf::est
