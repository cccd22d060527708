// kalman.h on its own: the Joseph-form update against the textbook form on a well-conditioned
// problem, the gain's check of the innovation covariance, and the symmetry of the prediction.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>

#include <Eigen/Dense>

#include "nf/estimation/kalman.h"

namespace nf::est {
namespace {

template <int N>
Eigen::Matrix<double, N, N> randomCovariance(std::mt19937_64& rng) {
  std::normal_distribution<double> g(0.0, 1.0);
  Eigen::Matrix<double, N, N> a;
  for (int i = 0; i < N; ++i) {
    for (int j = 0; j < N; ++j) a(i, j) = g(rng);
  }
  return a * a.transpose() + 0.1 * Eigen::Matrix<double, N, N>::Identity();
}

TEST(Kalman, JosephUpdateEqualsTheStandardFormWithTheOptimalGain) {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> g(0.0, 1.0);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::Matrix<double, 6, 6> p0 = randomCovariance<6>(rng);
    Eigen::Matrix<double, 2, 6> h;
    for (int i = 0; i < 2; ++i) {
      for (int j = 0; j < 6; ++j) h(i, j) = g(rng);
    }
    const Eigen::Matrix2d r = randomCovariance<2>(rng);
    const Eigen::Matrix<double, 6, 2> k = kalmanGain(p0, h, r);
    // The gain is the textbook one.
    const Eigen::Matrix<double, 6, 2> k_ref = p0 * h.transpose() * (h * p0 * h.transpose() + r).inverse();
    EXPECT_LT((k - k_ref).norm(), 1e-10 * k_ref.norm());
    Eigen::Matrix<double, 6, 6> p = p0;
    josephUpdate(p, k, h, r);
    const Eigen::Matrix<double, 6, 6> standard = (Eigen::Matrix<double, 6, 6>::Identity() - k * h) * p0;
    EXPECT_LT((p - standard).norm(), 1e-10 * p0.norm()) << "trial " << trial;
    EXPECT_EQ((p - p.transpose()).norm(), 0.0);
  }
}

TEST(Kalman, JosephUpdateStaysPositiveDefiniteWithASuboptimalGain) {
  // Where the standard form (I − KH)P is wrong (any gain but the optimal one), the Joseph form is
  // still the covariance of the updated error, and positive definite.
  std::mt19937_64 rng(8);
  const Eigen::Matrix4d p0 = randomCovariance<4>(rng);
  Eigen::Matrix<double, 1, 4> h;
  h << 1.0, 0.5, 0.0, -0.25;
  const Eigen::Matrix<double, 1, 1> r(0.3);
  const Eigen::Matrix<double, 4, 1> k = 3.0 * kalmanGain(p0, h, r);
  Eigen::Matrix4d p = p0;
  josephUpdate(p, k, h, r);
  const Eigen::Matrix4d i_kh = Eigen::Matrix4d::Identity() - k * h;
  const Eigen::Matrix4d expected = i_kh * p0 * i_kh.transpose() + k * r * k.transpose();
  EXPECT_LT((p - expected).norm(), 1e-12 * expected.norm());
  EXPECT_GT(Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d>(p).eigenvalues().minCoeff(), 0.0);
}

TEST(Kalman, AnInnovationCovarianceThatIsNotPositiveDefiniteThrows) {
  const Eigen::Matrix3d p = Eigen::Vector3d(1.0, 2.0, 3.0).asDiagonal();
  Eigen::Matrix<double, 1, 3> h;
  h << 1.0, 0.0, 0.0;
  EXPECT_NO_THROW(kalmanGain(p, h, Eigen::Matrix<double, 1, 1>(0.0)));                    // S = P_11 > 0
  EXPECT_THROW(kalmanGain(p, h, Eigen::Matrix<double, 1, 1>(-1.0)), std::runtime_error);  // S = 0
  EXPECT_THROW(kalmanGain(p, h, Eigen::Matrix<double, 1, 1>(-2.0)), std::runtime_error);  // S < 0
  EXPECT_THROW(kalmanGain(p, h, Eigen::Matrix<double, 1, 1>(std::nan(""))), std::runtime_error);
  // Indefinite 2×2: the positive diagonal alone would pass a naive check.
  Eigen::Matrix2d s;
  s << 1.0, 2.0, 2.0, 1.0;
  EXPECT_THROW(checkedGain(Eigen::Matrix<double, 3, 2>::Ones().eval(), s), std::runtime_error);
  s << 2.0, 1.0, 1.0, 2.0;
  EXPECT_NO_THROW(checkedGain(Eigen::Matrix<double, 3, 2>::Ones().eval(), s));
}

TEST(Kalman, PredictionIsPhiPPhiTPlusQAndSymmetric) {
  std::mt19937_64 rng(9);
  const Eigen::Matrix3d p0 = randomCovariance<3>(rng);
  Eigen::Matrix3d phi;
  phi << 1.0, 0.1, 0.0, 0.0, 1.0, 0.1, 0.0, 0.0, 0.9;
  const Eigen::Matrix3d q = Eigen::Vector3d(1e-3, 2e-3, 3e-3).asDiagonal();
  Eigen::Matrix3d p = p0;
  kalmanPredict(p, phi, q);
  EXPECT_LT((p - (phi * p0 * phi.transpose() + q)).norm(), 1e-14 * p.norm());
  EXPECT_EQ((p - p.transpose()).norm(), 0.0);
}

}  // namespace
}  // namespace nf::est
