#include "nf/estimation/error_state_model.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <unsupported/Eigen/MatrixFunctions>

#include "nf/estimation/earth.h"
#include "nf/estimation/rotation.h"

namespace nf::est {

int stateCount(ErrorModel model) {
  switch (model) {
    case ErrorModel::kNav5:
      return state::kNav;
    case ErrorModel::kFull16:
      return state::kFull;
    case ErrorModel::kExact19:
      return state::kExact;
  }
  throw std::logic_error("stateCount: unknown model");
}

ErrorSources ErrorSources::none() {
  ErrorSources s;
  s.initial_attitude = s.initial_velocity = s.accel_bias = s.accel_white = s.gyro_bias = false;
  s.gyro_white = s.gyro_rrw = s.markov_drive = s.markov_initial = s.measurement_noise = false;
  return s;
}

ContinuousModel continuousModel(ErrorModel model, const Parameters& params, const Eigen::Matrix3d& c_b_n,
                                const ErrorSources& sources) {
  using namespace state;
  const int n = stateCount(model);
  const bool has_sensors = model != ErrorModel::kNav5;
  const Eigen::Vector3d omega_ie = earthRateNed(params.site.latitude);
  const Eigen::Vector3d f_n = specificForceAtRestNed(params.site.latitude, params.site.height);
  const Eigen::Matrix2d c2 = c_b_n.topLeftCorner<2, 2>();

  ContinuousModel m;
  m.f = Eigen::MatrixXd::Zero(n, n);
  m.g = Eigen::MatrixXd::Zero(n, noise::kCount);
  m.q = Eigen::MatrixXd::Zero(noise::kCount, noise::kCount);

  m.f.block<3, 3>(kAttitude, kAttitude) = -skew(omega_ie);
  m.f.block<2, 3>(kVelocity, kAttitude) = skew(f_n).topRows<2>();
  m.f.block<2, 2>(kVelocity, kVelocity) = -2.0 * skew(omega_ie).topLeftCorner<2, 2>();
  m.g.block<3, 3>(kAttitude, noise::kGyroWhite) = -c_b_n;
  m.g.block<2, 2>(kVelocity, noise::kAccelWhite) = c2;
  if (has_sensors) {
    m.f.block<2, 2>(kVelocity, kAccelBias) = c2;
    for (int block : {kGyroBias, kGyroRrw, kGyroMarkov}) m.f.block<3, 3>(kAttitude, block) = -c_b_n;
    m.f.block<3, 3>(kGyroMarkov, kGyroMarkov) = -Eigen::Matrix3d::Identity() / params.imu.gyro.markov_tau;
    m.g.block<3, 3>(kGyroRrw, noise::kGyroRrw) = Eigen::Matrix3d::Identity();
    m.g.block<3, 3>(kGyroMarkov, noise::kGyroMarkov) = Eigen::Matrix3d::Identity();
  }
  if (model == ErrorModel::kExact19) {
    // Ṡ = ε_b + ε_r + ε_m + w_g: the same w_g drives φ, so process noise is correlated (exact).
    for (int block : {kGyroBias, kGyroRrw, kGyroMarkov}) {
      m.f.block<3, 3>(kGyroIntegral, block) = Eigen::Matrix3d::Identity();
    }
    m.g.block<3, 3>(kGyroIntegral, noise::kGyroWhite) = Eigen::Matrix3d::Identity();
  }

  const auto& gyro = params.imu.gyro;
  const auto set = [&m](int first, int count, double value, bool on) {
    for (int i = 0; i < count; ++i) m.q(first + i, first + i) = on ? value : 0.0;
  };
  set(noise::kAccelWhite, 2, params.imu.accel.vrw * params.imu.accel.vrw, sources.accel_white);
  set(noise::kGyroWhite, 3, gyro.arw * gyro.arw, sources.gyro_white);
  set(noise::kGyroRrw, 3, has_sensors ? gyro.rrw * gyro.rrw : 0.0, sources.gyro_rrw);
  set(noise::kGyroMarkov, 3, has_sensors ? gyro.markovDrivingPsd() : 0.0, sources.markov_drive);
  return m;
}

Eigen::MatrixXd initialCovariance(ErrorModel model, const Parameters& params, const ErrorSources& sources) {
  using namespace state;
  const int n = stateCount(model);
  Eigen::VectorXd d = Eigen::VectorXd::Zero(n);
  const auto sq = [](double x) { return x * x; };
  const auto& tuning = params.tuning;
  if (sources.initial_attitude) {
    d.segment<3>(kAttitude) << sq(tuning.init_level_sigma), sq(tuning.init_level_sigma), sq(tuning.init_heading_sigma);
  }
  if (sources.initial_velocity) d.segment<2>(kVelocity).setConstant(sq(tuning.init_velocity_sigma));
  if (model != ErrorModel::kNav5) {
    if (sources.accel_bias) d.segment<2>(kAccelBias).setConstant(sq(params.imu.accel.bias_sigma));
    if (sources.gyro_bias) d.segment<3>(kGyroBias).setConstant(sq(params.imu.gyro.bias_sigma));
    // ε_r starts at zero at power-on (its turn-on value is lumped into ε_b) and has walked for
    // schedule.gyro_rrw_age by the start of fine alignment; ε_m starts stationary.
    if (sources.gyro_rrw) {
      d.segment<3>(kGyroRrw).setConstant(sq(params.imu.gyro.rrw) * std::max(0.0, params.schedule.gyro_rrw_age));
    }
    if (sources.markov_initial) d.segment<3>(kGyroMarkov).setConstant(sq(params.imu.gyro.markov_sigma));
  }
  return d.asDiagonal();
}

DiscreteModel discretizeVanLoan(const ContinuousModel& model, double dt) {
  const Eigen::Index n = model.f.rows();
  Eigen::MatrixXd m = Eigen::MatrixXd::Zero(2 * n, 2 * n);
  m.topLeftCorner(n, n) = -model.f * dt;
  m.topRightCorner(n, n) = model.g * model.q * model.g.transpose() * dt;
  m.bottomRightCorner(n, n) = model.f.transpose() * dt;
  const Eigen::MatrixXd e = m.exp();
  DiscreteModel d;
  d.phi = e.bottomRightCorner(n, n).transpose();
  d.q_d = d.phi * e.topRightCorner(n, n);
  d.q_d = 0.5 * (d.q_d + d.q_d.transpose()).eval();
  return d;
}

Eigen::RowVector3d headingErrorRow(double yaw, double pitch) {
  const double t = std::tan(pitch);
  return {-t * std::cos(yaw), -t * std::sin(yaw), -1.0};
}

}  // namespace nf::est
