// The steady rotation's line fit against an independent batch least squares (Eigen's QR on the
// raw design), at a host clock and angles far from zero; and its standard error against Monte
// Carlo: the error of the line's angle at its newest poll, over many fits, has the variance the
// formula gives, and the residual's variance is the polls' (chi-square bands, fixed seeds).
#include "nf/bench/steady_rotation_fit.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <random>
#include <vector>

#include "nf/estimation/statistics.h"

namespace nf::bench {
namespace {

TEST(SteadyRotationFit, AgreesWithABatchLeastSquaresFarFromZero) {
  std::mt19937_64 rng(5);
  std::normal_distribution<double> noise(0.0, 0.003);
  std::uniform_real_distribution<double> gap(1.5, 2.0);
  const double rate = 0.785;  // 45 deg/s
  SteadyRotationFit fit;
  std::vector<double> t, a;
  double tk = 86400.0 * 3.0;  // three days since boot
  for (int k = 0; k < 300; ++k) {
    tk += gap(rng);
    t.push_back(tk);
    a.push_back(250.0 + rate * (tk - t.front()) + noise(rng));
    fit.add(t.back(), a.back());
  }
  const auto n = static_cast<Eigen::Index>(t.size());
  Eigen::MatrixXd x(n, 2);
  Eigen::VectorXd y(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    // Centred on the first poll only for the conditioning of the reference; the fit sees raw times.
    x(i, 0) = 1.0;
    x(i, 1) = t[static_cast<std::size_t>(i)] - t.front();
    y(i) = a[static_cast<std::size_t>(i)];
  }
  const Eigen::Vector2d beta = x.colPivHouseholderQr().solve(y);
  const Eigen::VectorXd e = y - x * beta;
  const double s = std::sqrt(e.squaredNorm() / static_cast<double>(n - 2));
  const Eigen::Matrix2d cov = s * s * (x.transpose() * x).inverse();
  const Eigen::Vector2d at_end(1.0, t.back() - t.front());
  EXPECT_NEAR(fit.rate(), beta(1), 1e-10);
  EXPECT_NEAR(fit.angleAt(t.back()), at_end.dot(beta), 1e-9);
  EXPECT_NEAR(fit.residualSd(), s, 1e-9);
  EXPECT_NEAR(fit.angleSe(t.back()), std::sqrt(at_end.dot(cov * at_end)), 1e-9);
  EXPECT_EQ(fit.size(), 300u);
}

TEST(SteadyRotationFit, BelowThreePollsThereIsNoResidual) {
  SteadyRotationFit fit;
  fit.add(10.0, 1.0);
  EXPECT_EQ(fit.rate(), 0.0);
  EXPECT_EQ(fit.angleAt(12.0), 1.0);
  fit.add(12.0, 2.0);
  EXPECT_DOUBLE_EQ(fit.rate(), 0.5);
  EXPECT_DOUBLE_EQ(fit.angleAt(14.0), 3.0);
  EXPECT_EQ(fit.residualSd(), 0.0);
  EXPECT_EQ(fit.angleSe(14.0), 0.0);
}

TEST(SteadyRotationFit, ItsStandardErrorAtTheNewestPollHoldsOverManyFits) {
  // n polls 2 s apart with independent placement errors of σ: the error of the line at the newest
  // poll is normal with variance σ²(1/n + (t_n − t̄)²/Stt), so the sum of squared errors over
  // `fits` fits, each divided by that variance, is χ²(fits); and (n − 2)s²/σ² summed is
  // χ²(fits·(n − 2)). Two-sided 0.1 % bands: a wrong formula (the 1/n of a mean alone, a
  // missing n − 2) is far outside them.
  constexpr int kFits = 2000;
  constexpr int kPolls = 40;
  const double sigma = 0.002;
  std::mt19937_64 rng(26);
  std::normal_distribution<double> noise(0.0, sigma);
  double z2 = 0.0, s2 = 0.0, se2 = 0.0;
  for (int f = 0; f < kFits; ++f) {
    SteadyRotationFit fit;
    for (int k = 0; k < kPolls; ++k) fit.add(100.0 + 2.0 * k, 0.17 * 2.0 * k + noise(rng));
    const double t_end = 100.0 + 2.0 * (kPolls - 1);
    const double truth = 0.17 * 2.0 * (kPolls - 1);
    const double mean_t = 100.0 + (kPolls - 1);
    double stt = 0.0;
    for (int k = 0; k < kPolls; ++k) stt += (2.0 * k + 100.0 - mean_t) * (2.0 * k + 100.0 - mean_t);
    const double var = sigma * sigma * (1.0 / kPolls + (t_end - mean_t) * (t_end - mean_t) / stt);
    const double err = fit.angleAt(t_end) - truth;
    z2 += err * err / var;
    s2 += (kPolls - 2) * fit.residualSd() * fit.residualSd() / (sigma * sigma);
    se2 += fit.angleSe(t_end) * fit.angleSe(t_end) / var;
  }
  EXPECT_GT(z2, est::chiSquareQuantile(0.0005, kFits));
  EXPECT_LT(z2, est::chiSquareQuantile(0.9995, kFits));
  const double dof = static_cast<double>(kFits) * (kPolls - 2);
  EXPECT_GT(s2, est::chiSquareQuantile(0.0005, dof));
  EXPECT_LT(s2, est::chiSquareQuantile(0.9995, dof));
  // The standard error is s times the same factor as the variance's, fit by fit.
  EXPECT_NEAR(se2, s2 / (kPolls - 2), 1e-9 * s2);
}

}  // namespace
}  // namespace nf::bench
