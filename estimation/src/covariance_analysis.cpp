#include "nf/estimation/covariance_analysis.h"

#include <cmath>
#include <map>
#include <stdexcept>

#include "nf/estimation/earth.h"
#include "nf/estimation/enum_names.h"
#include "nf/estimation/kalman.h"
#include "nf/estimation/rotation.h"
#include "nf/estimation/table_motion.h"
#include "nf/estimation/units.h"

namespace nf::est {

FilterVariant filterVariantOf(Algorithm algorithm) {
  switch (algorithm) {
    case Algorithm::kFixed:
      return FilterVariant::kFixed5;
    case Algorithm::kTwoPosition:
      return FilterVariant::kTwoPosition;
    case Algorithm::kContinuous:
      return FilterVariant::kContinuous;
    case Algorithm::kContinuousExt:
      return FilterVariant::kContinuousExtPaper;
  }
  throw std::logic_error("filterVariantOf: unknown algorithm");
}

std::string_view filterVariantName(FilterVariant variant) {
  static constexpr EnumNames<FilterVariant, 6> kNames = {
      {{FilterVariant::kFixed5, "fixed"},
       {FilterVariant::kFixed16, "fixed-16"},
       {FilterVariant::kTwoPosition, "two-position"},
       {FilterVariant::kContinuous, "continuous"},
       {FilterVariant::kContinuousExtPaper, "continuous-ext"},
       {FilterVariant::kContinuousExtExact, "continuous-ext-exact"}}};
  static_assert(namesAreUnique(kNames));
  return nameOf(kNames, variant);
}

ErrorModel filterErrorModel(FilterVariant variant) {
  switch (variant) {
    case FilterVariant::kFixed5:
      return ErrorModel::kNav5;
    case FilterVariant::kContinuousExtExact:
      return ErrorModel::kExact19;
    default:
      return ErrorModel::kFull16;
  }
}

namespace {

TableMotion motionOf(FilterVariant variant, const AlignmentSchedule& s) {
  switch (variant) {
    case FilterVariant::kFixed5:
    case FilterVariant::kFixed16:
      return TableMotion::fixed();
    case FilterVariant::kTwoPosition:
      return TableMotion::twoPosition(s.flip_time, s.flip_duration);
    default:
      return TableMotion::continuous(s.rotation_rate);
  }
}

bool usesExtendedObservation(FilterVariant v) {
  return v == FilterVariant::kContinuousExtPaper || v == FilterVariant::kContinuousExtExact;
}

void zeroRowsCols(Eigen::MatrixXd& p, Eigen::Index first, Eigen::Index count) {
  p.middleRows(first, count).setZero();
  p.middleCols(first, count).setZero();
}

// Discretised truth and filter models at one table angle. The table angle repeats (every turn,
// or is constant at rest), so caching by angle makes the Van Loan cost one turn's worth.
struct StepModels {
  DiscreteModel truth;
  DiscreteModel filter;
};

}  // namespace

std::vector<CovariancePoint> analyzeCovariance(FilterVariant variant, const Parameters& params,
                                               const CovarianceOptions& options) {
  using namespace state;
  const AlignmentSchedule& sched = params.schedule;
  const double dt = sched.filter_dt;
  const auto steps = static_cast<long>(std::llround(sched.duration / dt));
  for (double t : options.report_times) {
    if (t < 0.0 || t > sched.duration + 0.5 * dt) {
      throw std::invalid_argument("analyzeCovariance: report time outside [0, duration]");
    }
  }

  const ErrorModel truth_model = ErrorModel::kExact19;
  const ErrorModel filter_model = filterErrorModel(variant);
  const int nt = stateCount(truth_model);
  const int nf = stateCount(filter_model);
  const int nz = nt + nf;
  const TableMotion motion = options.motion ? *options.motion : motionOf(variant, sched);
  const bool with_ext = usesExtendedObservation(variant);
  const Eigen::Matrix3d c_r_n = dcmFromEuler(options.table_heading, options.table_pitch, options.table_roll);
  const Eigen::Vector3d omega_ie = earthRateNed(params.site.latitude);
  const Eigen::Matrix3d omega_skew = skew(omega_ie);
  const Eigen::RowVector3d heading_row = headingErrorRow(options.table_heading, options.table_pitch);

  // P_z = cov([x_truth; x_hat]); the filter starts from x_hat = 0, so only the truth block is set.
  Eigen::MatrixXd p_z = Eigen::MatrixXd::Zero(nz, nz);
  p_z.topLeftCorner(nt, nt) = initialCovariance(truth_model, params, options.truth_sources);
  Eigen::MatrixXd p_f = initialCovariance(filter_model, params);

  const double r_vel = std::pow(params.tuning.velocity_meas_sigma, 2);
  const double r_vel_true = options.truth_sources.measurement_noise ? r_vel : 0.0;
  const Eigen::Matrix2d r_vel_f = r_vel * Eigen::Matrix2d::Identity();
  const Eigen::Matrix2d r_vel_t = r_vel_true * Eigen::Matrix2d::Identity();
  Eigen::MatrixXd h_vel_t = Eigen::MatrixXd::Zero(2, nt);
  h_vel_t.block<2, 2>(0, kVelocity).setIdentity();
  Eigen::MatrixXd h_vel_f = Eigen::MatrixXd::Zero(2, nf);
  h_vel_f.block<2, 2>(0, kVelocity).setIdentity();

  // Augmented update: x_hat ← (I − K H_f) x_hat + K (H_t x_t + v), i.e. z ← U z with
  // U = I + E M, E = [0; K] (nz × m), M = [H_t, −H_f] (m × nz). With m = 2 or 3 measurements
  // U P Uᵀ = P + E (M P) + (M P)ᵀ Eᵀ + E (M P Mᵀ) Eᵀ costs O(m nz²) instead of the O(nz³) of the
  // dense product, which dominated the analysis (a trial's prediction runs one per trial).
  auto augmentedUpdate = [&](const Eigen::MatrixXd& k, const Eigen::MatrixXd& h_t, const Eigen::MatrixXd& h_f,
                             const Eigen::MatrixXd& r_true) {
    const Eigen::MatrixXd mp = h_t * p_z.topRows(nt) - h_f * p_z.bottomRows(nf);  // M P (m × nz)
    const Eigen::MatrixXd mpm = mp.leftCols(nt) * h_t.transpose() - mp.rightCols(nf) * h_f.transpose();
    const Eigen::MatrixXd kmp = k * mp;  // the non-zero rows of E M P (nf × nz)
    p_z.bottomRows(nf) += kmp;
    p_z.rightCols(nf) += kmp.transpose();
    p_z.bottomRightCorner(nf, nf) += k * (mpm + r_true) * k.transpose();
    p_z = 0.5 * (p_z + p_z.transpose()).eval();
  };

  std::map<long long, StepModels> cache;
  auto modelsAt = [&](double alpha) -> const StepModels& {
    // 10 µrad buckets: a recorded (sampled) motion repeats its angles only to the encoder's and
    // the latch interpolation's resolution (about 0.1 µrad), and 10 µrad of attitude changes F and
    // Q far below anything the analysis reports, while a turn at constant rate keeps its cache.
    const long long key = std::llround(wrapTwoPi(alpha) * 1e5);
    auto it = cache.find(key);
    if (it != cache.end()) return it->second;
    const Eigen::Matrix3d c_b_n = c_r_n * rotZ(alpha);
    StepModels m;
    m.truth = discretizeVanLoan(continuousModel(truth_model, params, c_b_n, options.truth_sources), dt);
    m.filter = discretizeVanLoan(continuousModel(filter_model, params, c_b_n), dt);
    return cache.emplace(key, std::move(m)).first->second;
  };

  // Vectors selecting heading and total drift errors of the filter out of P_z.
  auto errorRow = [&](int truth_col, int filter_col, const Eigen::RowVectorXd& row_block) {
    Eigen::RowVectorXd v = Eigen::RowVectorXd::Zero(nz);
    v.segment(truth_col, row_block.size()) -= row_block;
    v.segment(nt + filter_col, row_block.size()) += row_block;
    return v;
  };
  auto recordPoint = [&](double t) {
    CovariancePoint pt;
    pt.time = t;
    pt.filter_heading_sigma = std::sqrt(heading_row * p_f.block<3, 3>(kAttitude, kAttitude) * heading_row.transpose());
    const Eigen::RowVectorXd vh = errorRow(kAttitude, kAttitude, heading_row);
    pt.true_heading_sigma = std::sqrt(vh * p_z * vh.transpose());
    if (nf > kNav) {
      for (int axis = 0; axis < 3; ++axis) {
        Eigen::RowVectorXd sel_f = Eigen::RowVectorXd::Zero(nf);
        Eigen::RowVectorXd v = Eigen::RowVectorXd::Zero(nz);
        for (int block : {kGyroBias, kGyroRrw, kGyroMarkov}) {
          sel_f(block + axis) = 1.0;
          v(block + axis) -= 1.0;
          v(nt + block + axis) += 1.0;
        }
        pt.filter_drift_sigma(axis) = std::sqrt(sel_f * p_f * sel_f.transpose());
        pt.true_drift_sigma(axis) = std::sqrt(v * p_z * v.transpose());
      }
    }
    return pt;
  };

  std::vector<CovariancePoint> out;
  out.reserve(options.report_times.size());
  auto reportIfDue = [&](long k) {
    for (double t : options.report_times) {
      if (std::llround(t / dt) == k) out.push_back(recordPoint(k * dt));
    }
  };
  reportIfDue(0);

  // Extended observation bookkeeping for the turn in progress.
  Eigen::Matrix3d h_phi_acc = Eigen::Matrix3d::Zero();
  double turn_time = 0.0;
  const double two_pi = 2.0 * units::kPi;
  const double arw_psd = std::pow(params.imu.gyro.arw, 2);
  const double exact_frac_sq = std::pow(params.tuning.ext_exact_noise_fraction, 2);

  for (long k = 0; k < steps; ++k) {
    const double t0 = k * dt;
    const double t1 = (k + 1) * dt;
    const double alpha_mid = motion.angle(t0 + 0.5 * dt);
    const StepModels& m = modelsAt(alpha_mid);

    // Predict.
    kalmanPredict(p_f, m.filter.phi, m.filter.q_d);
    p_z.topLeftCorner(nt, nt) = m.truth.phi * p_z.topLeftCorner(nt, nt) * m.truth.phi.transpose() + m.truth.q_d;
    p_z.topRightCorner(nt, nf) = m.truth.phi * p_z.topRightCorner(nt, nf) * m.filter.phi.transpose();
    p_z.bottomLeftCorner(nf, nt) = p_z.topRightCorner(nt, nf).transpose();
    p_z.bottomRightCorner(nf, nf) = m.filter.phi * p_z.bottomRightCorner(nf, nf) * m.filter.phi.transpose();

    // Zero-velocity update every step.
    const Eigen::MatrixXd k_vel = kalmanGain(p_f, h_vel_f, r_vel_f);
    josephUpdate(p_f, k_vel, h_vel_f, r_vel_f);
    augmentedUpdate(k_vel, h_vel_t, h_vel_f, r_vel_t);

    if (with_ext) {
      const Eigen::Matrix3d c_b_n_mid = c_r_n * rotZ(alpha_mid);
      h_phi_acc += c_b_n_mid.transpose() * omega_skew * dt;
      turn_time += dt;
      const bool turn_done =
          std::floor(motion.angle(t1) / two_pi + 1e-9) > std::floor(motion.angle(t0) / two_pi + 1e-9);
      if (turn_done) {
        const Eigen::Matrix3d h_phi = h_phi_acc / turn_time;
        Eigen::MatrixXd h_t = Eigen::MatrixXd::Zero(3, nt);
        h_t.block<3, 3>(0, kAttitude) = h_phi;
        h_t.block<3, 3>(0, kGyroIntegral) = Eigen::Matrix3d::Identity() / turn_time;
        const Eigen::Matrix3d r_true =
            (options.truth_sources.measurement_noise ? exact_frac_sq * arw_psd / turn_time : 0.0) *
            Eigen::Matrix3d::Identity();
        Eigen::MatrixXd h_f;
        Eigen::Matrix3d r_f;
        if (variant == FilterVariant::kContinuousExtExact) {
          h_f = h_t;
          r_f = exact_frac_sq * arw_psd / turn_time * Eigen::Matrix3d::Identity();
        } else {
          // Paper form: the cycle-mean drift is taken as the drift states at the turn's end, and
          // the cycle-mean ARW as independent measurement noise (assumptions A1, A2 of §6.3).
          h_f = Eigen::MatrixXd::Zero(3, nf);
          h_f.block<3, 3>(0, kAttitude) = h_phi;
          for (int block : {kGyroBias, kGyroRrw, kGyroMarkov}) h_f.block<3, 3>(0, block).setIdentity();
          r_f = arw_psd / turn_time * Eigen::Matrix3d::Identity();
        }
        const Eigen::MatrixXd k_ext = kalmanGain(p_f, h_f, r_f);
        josephUpdate(p_f, k_ext, h_f, r_f);
        augmentedUpdate(k_ext, h_t, h_f, r_true);
        // A new turn starts: the true integral restarts from zero, and so does the exact filter's.
        zeroRowsCols(p_z, kGyroIntegral, 3);
        if (filter_model == ErrorModel::kExact19) {
          zeroRowsCols(p_z, nt + kGyroIntegral, 3);
          zeroRowsCols(p_f, kGyroIntegral, 3);
        }
        h_phi_acc.setZero();
        turn_time = 0.0;
      }
    } else {
      // Without ext the truth S is irrelevant; keep it bounded by restarting it every step.
      zeroRowsCols(p_z, kGyroIntegral, 3);
    }
    reportIfDue(k + 1);
  }
  return out;
}

}  // namespace nf::est
