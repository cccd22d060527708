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

/// K = P H^T (H P H^T + R)^{-1}, solved with LDLT. Throws if the innovation covariance is not
/// positive definite (a modelling bug, never a data condition).
template <typename MatP, typename MatH, typename MatR>
Eigen::Matrix<double, MatP::RowsAtCompileTime, MatH::RowsAtCompileTime> kalmanGain(const MatP& p, const MatH& h,
                                                                                   const MatR& r) {
  using Gain = Eigen::Matrix<double, MatP::RowsAtCompileTime, MatH::RowsAtCompileTime>;
  using Innovation = Eigen::Matrix<double, MatH::RowsAtCompileTime, MatH::RowsAtCompileTime>;
  const Gain pht = p * h.transpose();
  const Innovation s = h * pht + r;
  const Eigen::LDLT<Innovation> ldlt(s);
  if (ldlt.info() != Eigen::Success || !ldlt.isPositive() || (ldlt.vectorD().array() <= 0.0).any()) {
    throw std::runtime_error("kalmanGain: innovation covariance is not positive definite");
  }
  // K^T = S^{-1} (P H^T)^T, S symmetric.
  const Eigen::Matrix<double, MatH::RowsAtCompileTime, MatP::RowsAtCompileTime> kt = ldlt.solve(pht.transpose());
  return kt.transpose();
}

/// Joseph form P ← (I − K H) P (I − K H)^T + K R K^T, symmetrized.
template <typename MatP, typename MatK, typename MatH, typename MatR>
void josephUpdate(MatP& p, const MatK& k, const MatH& h, const MatR& r) {
  MatP i_kh = MatP::Identity(p.rows(), p.cols()) - k * h;
  MatP next = i_kh * p * i_kh.transpose() + k * r * k.transpose();
  p = 0.5 * (next + next.transpose());
}

}  // namespace nf::est
