#include "nf/estimation/covariance_analysis.h"

#include <array>
#include <cmath>
#include <limits>
#include <memory>
#include <stdexcept>
#include <type_traits>

#include "nf/core/enum_names.h"
#include "nf/core/units.h"
#include "nf/estimation/earth.h"
#include "nf/estimation/kalman.h"
#include "nf/estimation/rotation.h"
#include "nf/estimation/table_motion.h"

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

template <typename Mat>
void zeroRowsCols(Mat& p, Eigen::Index first, Eigen::Index count) {
  p.middleRows(first, count).setZero();
  p.middleCols(first, count).setZero();
}

constexpr int kTruthStates = state::kExact;

// A transition matrix stored by rows, exact zeros left out. Φ = expm(F dt) keeps F's block
// structure (constant biases, random walks and Markov states are identity or diagonal rows, only
// the attitude, velocity and integral rows are dense), so about a quarter of its entries are
// non-zero: Φ P Φᵀ through this form costs about a quarter of the dense product, which is what
// the analysis spends its time on (docs/theory.md, "Covariance analysis").
template <int N>
struct RowSparse {
  std::array<int, N + 1> start{};
  std::array<int, N * N> col{};
  std::array<double, N * N> val{};

  template <typename Dense>
  static RowSparse from(const Dense& m) {
    RowSparse s;
    int n = 0;
    for (int r = 0; r < N; ++r) {
      s.start[r] = n;
      for (int c = 0; c < N; ++c) {
        if (m(r, c) != 0.0) {
          s.col[n] = c;
          s.val[n] = m(r, c);
          ++n;
        }
      }
    }
    s.start[N] = n;
    return s;
  }

  /// out = this · b (b has N rows).
  template <typename In, typename Out>
  void leftMultiply(const In& b, Out& out) const {
    for (int r = 0; r < N; ++r) {
      out.row(r).setZero();
      for (int k = start[r]; k < start[r + 1]; ++k) out.row(r) += val[k] * b.row(col[k]);
    }
  }

  /// out = a · thisᵀ (a has N columns).
  template <typename In, typename Out>
  void rightMultiplyTransposed(const In& a, Out& out) const {
    for (int r = 0; r < N; ++r) {
      out.col(r).setZero();
      for (int k = start[r]; k < start[r + 1]; ++k) out.col(r) += val[k] * a.col(col[k]);
    }
  }
};

/// left · p · rightᵀ for row-sparse left (L rows) and right (R rows).
template <int L, int R, typename Block>
Eigen::Matrix<double, L, R> sandwich(const RowSparse<L>& left, const Block& p, const RowSparse<R>& right) {
  Eigen::Matrix<double, L, R> a;
  left.leftMultiply(p, a);
  Eigen::Matrix<double, L, R> out;
  right.rightMultiplyTransposed(a, out);
  return out;
}

// The analysis runs once per trial (its own motion and random-walk age) and hundreds of times per
// design grid, so its matrices are fixed-size: with the filter's state count known at compile time
// Eigen neither allocates nor blocks the small products, which made the dynamic version about
// twice as slow (docs/theory.md, "Covariance analysis").
template <int NF>
struct Analysis {
  static constexpr int kNt = kTruthStates;
  static constexpr int kNz = kNt + NF;
  using TruthMatrix = Eigen::Matrix<double, kNt, kNt>;
  using FilterMatrix = Eigen::Matrix<double, NF, NF>;
  using JointMatrix = Eigen::Matrix<double, kNz, kNz>;

  // Discretised truth and filter models at one table angle.
  struct StepModels {
    RowSparse<kNt> truth_phi;
    TruthMatrix truth_q;
    RowSparse<NF> filter_phi;
    FilterMatrix filter_q;
  };

  static std::vector<CovariancePoint> run(FilterVariant variant, const Parameters& params,
                                          const CovarianceOptions& options) {
    using namespace state;
    const AlignmentSchedule& sched = params.schedule;
    const double dt = sched.filter_dt;
    const auto steps = static_cast<long>(std::llround(sched.duration / dt));

    const ErrorModel truth_model = ErrorModel::kExact19;
    const ErrorModel filter_model = filterErrorModel(variant);
    const TableMotion motion = options.motion ? *options.motion : motionOf(variant, sched);
    const bool with_ext = usesExtendedObservation(variant);
    const Eigen::Matrix3d c_r_n = dcmFromEuler(options.table_heading, options.table_pitch, options.table_roll);
    const Eigen::Vector3d omega_ie = earthRateNed(params.site.latitude);
    const Eigen::Matrix3d omega_skew = skew(omega_ie);
    const Eigen::RowVector3d heading_row = headingErrorRow(options.table_heading, options.table_pitch);

    // P_z = cov([x_truth; x_hat]); the filter starts from x_hat = 0, so only the truth block is set.
    // Heap-held: the joint matrix of the exact variant is 11 kB, too big to copy around the stack.
    auto p_z_storage = std::make_unique<JointMatrix>(JointMatrix::Zero());
    JointMatrix& p_z = *p_z_storage;
    p_z.template topLeftCorner<kNt, kNt>() = initialCovariance(truth_model, params, options.truth_sources);
    FilterMatrix p_f = initialCovariance(filter_model, params);

    const double r_vel = std::pow(params.tuning.velocity_meas_sigma, 2);
    const double r_vel_true = options.truth_sources.measurement_noise ? r_vel : 0.0;
    const Eigen::Matrix2d r_vel_f = r_vel * Eigen::Matrix2d::Identity();
    const Eigen::Matrix2d r_vel_t = r_vel_true * Eigen::Matrix2d::Identity();
    Eigen::Matrix<double, 2, kNt> h_vel_t = Eigen::Matrix<double, 2, kNt>::Zero();
    h_vel_t.template block<2, 2>(0, kVelocity).setIdentity();
    Eigen::Matrix<double, 2, NF> h_vel_f = Eigen::Matrix<double, 2, NF>::Zero();
    h_vel_f.template block<2, 2>(0, kVelocity).setIdentity();

    // Augmented update: x_hat ← (I − K H_f) x_hat + K (H_t x_t + v), i.e. z ← U z with
    // U = I + E M, E = [0; K] (NZ × M), M = [H_t, −H_f] (M × NZ). With M = 2 or 3 measurements
    // U P Uᵀ = P + E (M P) + (M P)ᵀ Eᵀ + E (M P Mᵀ) Eᵀ costs O(M NZ²) instead of the O(NZ³) of
    // the dense product.
    auto augmented_update = [&](const auto& k, const auto& h_t, const auto& h_f, const auto& r_true) {
      constexpr int kM = std::decay_t<decltype(h_t)>::RowsAtCompileTime;
      const Eigen::Matrix<double, kM, kNz> mp =
          h_t * p_z.template topRows<kNt>() - h_f * p_z.template bottomRows<NF>();  // M P
      const Eigen::Matrix<double, kM, kM> mpm =
          mp.template leftCols<kNt>() * h_t.transpose() - mp.template rightCols<NF>() * h_f.transpose();
      const Eigen::Matrix<double, NF, kNz> kmp = k * mp;  // the non-zero rows of E M P
      p_z.template bottomRows<NF>() += kmp;
      p_z.template rightCols<NF>() += kmp.transpose();
      p_z.template bottomRightCorner<NF, NF>() += k * (mpm + r_true) * k.transpose();
      symmetrize(p_z);
    };

    // One Van Loan discretisation per model, at table angle 0, rotated to each step's angle
    // (rotatedToTableAngle, docs/theory.md §7.1): a rotating table costs two small rotations per
    // step instead of a 2n×2n matrix exponential.
    const DiscreteModel truth0 =
        discretizeVanLoan(continuousModel(truth_model, params, c_r_n, options.truth_sources), dt);
    const DiscreteModel filter0 = discretizeVanLoan(continuousModel(filter_model, params, c_r_n), dt);
    const TruthMatrix truth_phi0 = truth0.phi;
    const TruthMatrix truth_q0 = truth0.q_d;
    const FilterMatrix filter_phi0 = filter0.phi;
    const FilterMatrix filter_q0 = filter0.q_d;
    StepModels models;
    double models_alpha = std::numeric_limits<double>::quiet_NaN();
    auto models_at = [&](double alpha) -> const StepModels& {
      if (alpha == models_alpha) return models;  // at rest, or between the two positions' flip
      models.truth_phi = RowSparse<kNt>::from(rotatedToTableAngle(truth_phi0, alpha));
      models.truth_q = rotatedToTableAngle(truth_q0, alpha);
      models.filter_phi = RowSparse<NF>::from(rotatedToTableAngle(filter_phi0, alpha));
      models.filter_q = rotatedToTableAngle(filter_q0, alpha);
      models_alpha = alpha;
      return models;
    };

    auto record_point = [&](double t) {
      CovariancePoint pt;
      pt.time = t;
      pt.filter_heading_sigma =
          std::sqrt(heading_row * p_f.template block<3, 3>(kAttitude, kAttitude) * heading_row.transpose());
      // The filter's heading error minus the truth's, selected out of P_z.
      Eigen::Matrix<double, 1, kNz> vh = Eigen::Matrix<double, 1, kNz>::Zero();
      vh.template segment<3>(kAttitude) -= heading_row;
      vh.template segment<3>(kNt + kAttitude) += heading_row;
      pt.true_heading_sigma = std::sqrt(vh * p_z * vh.transpose());
      if constexpr (NF > kNav) {
        for (int axis = 0; axis < 3; ++axis) {
          Eigen::Matrix<double, 1, NF> sel_f = Eigen::Matrix<double, 1, NF>::Zero();
          Eigen::Matrix<double, 1, kNz> v = Eigen::Matrix<double, 1, kNz>::Zero();
          for (int block : {kGyroBias, kGyroRrw, kGyroMarkov}) {
            sel_f(block + axis) = 1.0;
            v(block + axis) -= 1.0;
            v(kNt + block + axis) += 1.0;
          }
          pt.filter_drift_sigma(axis) = std::sqrt(sel_f * p_f * sel_f.transpose());
          pt.true_drift_sigma(axis) = std::sqrt(v * p_z * v.transpose());
        }
      }
      return pt;
    };

    std::vector<CovariancePoint> out;
    out.reserve(options.report_times.size());
    auto report_if_due = [&](long k) {
      for (double t : options.report_times) {
        if (std::llround(t / dt) == k) out.push_back(record_point(k * dt));
      }
    };
    report_if_due(0);

    // Extended observation bookkeeping for the turn in progress.
    Eigen::Matrix3d h_phi_acc = Eigen::Matrix3d::Zero();
    double turn_time = 0.0;
    const double arw_psd = std::pow(params.imu.gyro.arw, 2);
    const double exact_frac_sq = std::pow(params.tuning.ext_exact_noise_fraction, 2);

    for (long k = 0; k < steps; ++k) {
      const double t0 = k * dt;
      const double t1 = (k + 1) * dt;
      const double alpha_mid = motion.angle(t0 + 0.5 * dt);
      const StepModels& m = models_at(alpha_mid);

      // Predict.
      const FilterMatrix p_f_next = sandwich(m.filter_phi, p_f, m.filter_phi) + m.filter_q;
      p_f = 0.5 * (p_f_next + p_f_next.transpose());
      p_z.template topLeftCorner<kNt, kNt>() =
          sandwich(m.truth_phi, p_z.template topLeftCorner<kNt, kNt>(), m.truth_phi) + m.truth_q;
      p_z.template topRightCorner<kNt, NF>() =
          sandwich(m.truth_phi, p_z.template topRightCorner<kNt, NF>(), m.filter_phi);
      p_z.template bottomLeftCorner<NF, kNt>() = p_z.template topRightCorner<kNt, NF>().transpose();
      p_z.template bottomRightCorner<NF, NF>() =
          sandwich(m.filter_phi, p_z.template bottomRightCorner<NF, NF>(), m.filter_phi);

      // Zero-velocity update every step.
      const Eigen::Matrix<double, NF, 2> k_vel = kalmanGain(p_f, h_vel_f, r_vel_f);
      {
        // Joseph form as josephUpdate, with I − K H row-sparse: H picks the two velocity states.
        const FilterMatrix i_kh = FilterMatrix::Identity() - k_vel * h_vel_f;
        const RowSparse<NF> s = RowSparse<NF>::from(i_kh);
        const FilterMatrix next = sandwich(s, p_f, s) + k_vel * r_vel_f * k_vel.transpose();
        p_f = 0.5 * (next + next.transpose());
      }
      augmented_update(k_vel, h_vel_t, h_vel_f, r_vel_t);

      if (with_ext) {
        const Eigen::Matrix3d c_b_n_mid = c_r_n * rotZ(alpha_mid);
        h_phi_acc += c_b_n_mid.transpose() * omega_skew * dt;
        turn_time += dt;
        const bool turn_done =
            std::floor(motion.angle(t1) / units::kTwoPi + 1e-9) > std::floor(motion.angle(t0) / units::kTwoPi + 1e-9);
        if (turn_done) {
          const Eigen::Matrix3d h_phi = h_phi_acc / turn_time;
          Eigen::Matrix<double, 3, kNt> h_t = Eigen::Matrix<double, 3, kNt>::Zero();
          h_t.template block<3, 3>(0, kAttitude) = h_phi;
          h_t.template block<3, 3>(0, kGyroIntegral) = Eigen::Matrix3d::Identity() / turn_time;
          const Eigen::Matrix3d r_true =
              (options.truth_sources.measurement_noise ? exact_frac_sq * arw_psd / turn_time : 0.0) *
              Eigen::Matrix3d::Identity();
          Eigen::Matrix<double, 3, NF> h_f = Eigen::Matrix<double, 3, NF>::Zero();
          Eigen::Matrix3d r_f;
          if constexpr (NF == kNt) {
            if (variant == FilterVariant::kContinuousExtExact) {
              h_f = h_t;
              r_f = exact_frac_sq * arw_psd / turn_time * Eigen::Matrix3d::Identity();
            }
          }
          if (variant != FilterVariant::kContinuousExtExact) {
            if constexpr (NF >= kFull) {
              // Paper form: the cycle-mean drift is taken as the drift states at the turn's end, and
              // the cycle-mean ARW as independent measurement noise (assumptions A1, A2 of §6.3).
              h_f.template block<3, 3>(0, kAttitude) = h_phi;
              for (int block : {kGyroBias, kGyroRrw, kGyroMarkov}) h_f.template block<3, 3>(0, block).setIdentity();
              r_f = arw_psd / turn_time * Eigen::Matrix3d::Identity();
            } else {
              throw std::logic_error("analyzeCovariance: the extended observation needs the drift states");
            }
          }
          const Eigen::Matrix<double, NF, 3> k_ext = kalmanGain(p_f, h_f, r_f);
          josephUpdate(p_f, k_ext, h_f, r_f);
          augmented_update(k_ext, h_t, h_f, r_true);
          // A new turn starts: the true integral restarts from zero, and so does the exact filter's.
          zeroRowsCols(p_z, kGyroIntegral, 3);
          if constexpr (NF == kNt) {
            zeroRowsCols(p_z, kNt + kGyroIntegral, 3);
            zeroRowsCols(p_f, kGyroIntegral, 3);
          }
          h_phi_acc.setZero();
          turn_time = 0.0;
        }
      } else {
        // Without ext the truth S is irrelevant; keep it bounded by restarting it every step.
        zeroRowsCols(p_z, kGyroIntegral, 3);
      }
      report_if_due(k + 1);
    }
    return out;
  }

  static void symmetrize(JointMatrix& p) {
    // In place: the transpose of p aliases p, so the average is taken over the strict upper triangle.
    for (int c = 0; c < kNz; ++c) {
      for (int r = 0; r < c; ++r) {
        const double mean = 0.5 * (p(r, c) + p(c, r));
        p(r, c) = mean;
        p(c, r) = mean;
      }
    }
  }
};

}  // namespace

std::vector<CovariancePoint> analyzeCovariance(FilterVariant variant, const Parameters& params,
                                               const CovarianceOptions& options) {
  const AlignmentSchedule& sched = params.schedule;
  for (double t : options.report_times) {
    if (t < 0.0 || t > sched.duration + 0.5 * sched.filter_dt) {
      throw std::invalid_argument("analyzeCovariance: report time outside [0, duration]");
    }
  }
  switch (stateCount(filterErrorModel(variant))) {
    case state::kNav:
      return Analysis<state::kNav>::run(variant, params, options);
    case state::kFull:
      return Analysis<state::kFull>::run(variant, params, options);
    case state::kExact:
      return Analysis<state::kExact>::run(variant, params, options);
    default:
      throw std::logic_error("analyzeCovariance: unexpected filter state count");
  }
}

}  // namespace nf::est
