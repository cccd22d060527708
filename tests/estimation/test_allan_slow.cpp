// Precision of the overlapping Allan/Hadamard variance on 1e7 samples of rate random walk
// against a binary128 (__float128) evaluation of the definition (docs/theory.md §12.1), and the
// same against the textbook double phase array (cumulative sum, then second differences).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "nf/estimation/allan.h"
#include "nf/estimation/imu_simulator.h"

using namespace nf::est;
using namespace nf::est::allan;

namespace {
__extension__ typedef __float128 Quad;
}

TEST(AllanSlow, TenMillionSampleRandomWalkAgainstBinary128) {
  constexpr std::int64_t kN = 10'000'000;
  NormalRng rng(2024);
  std::vector<double> y(kN);
  double r = 0.0;
  for (double& v : y) {
    r += 1e-3 * rng.normal();
    v = 3.0 + r;  // RRW on top of a bias, as a gyro shows it
  }
  std::vector<Quad> theta(kN + 1);
  std::vector<double> naive(kN + 1);  // the usual double phase array
  theta[0] = 0;
  naive[0] = 0.0;
  for (std::int64_t i = 1; i <= kN; ++i) {
    theta[i] = theta[i - 1] + static_cast<Quad>(y[i - 1]);
    naive[i] = naive[i - 1] + y[i - 1];
  }
  const std::vector<std::int64_t> ms = {1, 10, 1000, 100000};
  for (Estimator e : {Estimator::kOverlappingAllan, Estimator::kOverlappingHadamard}) {
    Options o;
    o.estimator = e;
    o.noise = NoiseType::kRandomWalkRate;
    const auto pts = deviation(y, 1.0, ms, o);
    for (std::size_t i = 0; i < ms.size(); ++i) {
      const std::int64_t m = ms[i];
      const bool had = e == Estimator::kOverlappingHadamard;
      const std::int64_t terms = kN + 1 - (had ? 3 : 2) * m;
      Quad ref = 0;
      double naive_sum = 0.0;
      for (std::int64_t j = 0; j < terms; ++j) {
        const Quad d = had ? theta[j + 3 * m] - 3 * theta[j + 2 * m] + 3 * theta[j + m] - theta[j]
                           : theta[j + 2 * m] - 2 * theta[j + m] + theta[j];
        ref += d * d;
        const double dn = had ? naive[j + 3 * m] - 3 * naive[j + 2 * m] + 3 * naive[j + m] - naive[j]
                              : naive[j + 2 * m] - 2 * naive[j + m] + naive[j];
        naive_sum += dn * dn;
      }
      const double scale = (had ? 6.0 : 2.0) * static_cast<double>(m) * static_cast<double>(m) * terms;
      const double ref_var = static_cast<double>(ref) / scale;
      const double ours = pts[i].deviation * pts[i].deviation;
      const double err = std::abs(ours - ref_var) / ref_var;
      const double naive_err = std::abs(naive_sum / scale - ref_var) / ref_var;
      RecordProperty("m" + std::to_string(m) + (had ? "_hadamard" : "_allan") + "_rel_err", std::to_string(err));
      std::printf("%s m=%lld: relative error %.2e (naive double phase %.2e)\n", had ? "OHVAR" : "OAVAR",
                  static_cast<long long>(m), err, naive_err);
      EXPECT_LT(err, 1e-9) << "m=" << m;
      EXPECT_GT(naive_err, 10.0 * std::max(err, 1e-16)) << "m=" << m;  // the naive route is far worse
    }
  }
}
