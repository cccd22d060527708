#pragma once
// Generic Kalman-filter steps (docs/theory.md §7.2), for fixed-size and dynamic Eigen matrices.
// The gain comes from an LDLT solve of the innovation covariance (no explicit inverse) and the
// update uses the Joseph form, so P stays symmetric positive semi-definite with any gain.
#include <stdexcept>

#include <Eigen/Cholesky>
#include <Eigen/Core>

namespace nf::est {

/// P ← Φ P Φ^T + Q_d, symmetrized.
template <typename MatP, typename MatPhi, typename MatQ>
void kalmanPredict(MatP& p, const MatPhi& phi, const MatQ& q_d) {
  MatP next = phi * p * phi.transpose() + q_d;
  p = 0.5 * (next + next.transpose());
}

/// K = (P H^T) S^{-1} from P H^T and the innovation covariance S, solved with LDLT. Throws if S is
/// not positive definite, NaN included (a modelling bug, never a data condition). Every update of
/// the filters goes through this check.
template <typename MatPht, typename MatS>
Eigen::Matrix<double, MatPht::RowsAtCompileTime, MatPht::ColsAtCompileTime> checkedGain(const MatPht& pht,
                                                                                        const MatS& s) {
  using Innovation = Eigen::Matrix<double, MatS::RowsAtCompileTime, MatS::ColsAtCompileTime>;
  if constexpr (MatS::RowsAtCompileTime == 1) {
    // One measurement row: S is a number; "not > 0" also catches NaN. (Also spares GCC 12 the
    // 1×N LDLT solve it warns about with -Warray-bounds.)
    const double s11 = Innovation(s)(0, 0);
    if (!(s11 > 0.0)) throw std::runtime_error("Kalman update: innovation covariance is not positive definite");
    return pht / s11;
  } else {
    const Eigen::LDLT<Innovation> ldlt{Innovation(s)};
    // Written as "not all > 0" so that a NaN pivot fails too.
    if (ldlt.info() != Eigen::Success || !ldlt.isPositive() || !(ldlt.vectorD().array() > 0.0).all()) {
      throw std::runtime_error("Kalman update: innovation covariance is not positive definite");
    }
    // K^T = S^{-1} (P H^T)^T, S symmetric.
    const Eigen::Matrix<double, MatPht::ColsAtCompileTime, MatPht::RowsAtCompileTime> kt = ldlt.solve(pht.transpose());
    return kt.transpose();
  }
}

/// K = P H^T (H P H^T + R)^{-1} (checkedGain).
template <typename MatP, typename MatH, typename MatR>
Eigen::Matrix<double, MatP::RowsAtCompileTime, MatH::RowsAtCompileTime> kalmanGain(const MatP& p, const MatH& h,
                                                                                   const MatR& r) {
  using Gain = Eigen::Matrix<double, MatP::RowsAtCompileTime, MatH::RowsAtCompileTime>;
  const Gain pht = p * h.transpose();
  return checkedGain(pht, h * pht + r);
}

/// Joseph form P ← (I − K H) P (I − K H)^T + K R K^T, symmetrized.
template <typename MatP, typename MatK, typename MatH, typename MatR>
void josephUpdate(MatP& p, const MatK& k, const MatH& h, const MatR& r) {
  MatP i_kh = MatP::Identity(p.rows(), p.cols()) - k * h;
  MatP next = i_kh * p * i_kh.transpose() + k * r * k.transpose();
  p = 0.5 * (next + next.transpose());
}

}  // namespace nf::est
