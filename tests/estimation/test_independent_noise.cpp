// The coverage benchmark's own noise generator (independent_noise.h) against the closed-form AVAR
// of each noise, before anything is trusted to it; and the analytic covariance of overlapping AVAR
// estimates (allan_covariance.h) against the scatter of many independent records of that
// generator, and against the white-rate EDF of SP 1065 (§12.2).
#include "independent_noise.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>

#include <cmath>
#include <cstdint>
#include <vector>

#include "nf/core/units.h"
#include "nf/estimation/allan.h"
#include "nf/estimation/allan_covariance.h"

namespace nf::est::allan {
namespace {

using nf::testing::closedFormAvar;
using nf::testing::generateNoise;
using nf::testing::NoiseSpec;

/// Mean AVAR over `records` independent records and its standard error, at cluster sizes ms.
struct Moments {
  std::vector<double> mean, se;
};
Moments avarMoments(const NoiseSpec& spec, std::int64_t samples, int records, const std::vector<std::int64_t>& ms) {
  std::vector<double> s(ms.size(), 0.0), s2(ms.size(), 0.0);
  for (int r = 0; r < records; ++r) {
    const std::vector<Point> c =
        deviation(generateNoise(spec, samples, 1000u + static_cast<std::uint64_t>(r)), spec.rate_hz, ms);
    for (std::size_t i = 0; i < ms.size(); ++i) {
      const double a = c[i].deviation * c[i].deviation;
      s[i] += a;
      s2[i] += a * a;
    }
  }
  Moments m;
  for (std::size_t i = 0; i < ms.size(); ++i) {
    const double mean = s[i] / records;
    const double var = (s2[i] - records * mean * mean) / (records - 1);
    m.mean.push_back(mean);
    m.se.push_back(std::sqrt(var / records));
  }
  return m;
}

// Each noise alone, 24 records of 2^17 samples at 100 Hz: the mean AVAR within 4 standard errors
// of the closed form (a 4σ band misses one time in 16 000 per point; a wrong scale of √2 or a
// wrong flicker normalisation, 2 ln 2 vs ln 2, is tens of standard errors off). The sampled
// sequences depart from the continuous forms at the shortest τ: a sampled random walk of rate
// (RRW, and Markov well below τ_m, whose rate walks with q = 2σ²/τ_m) adds q τ0²/(6τ), added to
// the truth here (3 % at m = 4, where it was measured first); the Kasdin flicker sequence lies 5 %
// above its floor at m = 4 and < 0.5 % from m = 16, where the comparison starts. White phase
// (quantization) has no such excess: its 3Q²/τ² is exact at every m.
TEST(IndependentNoise, EachNoiseFollowsItsClosedFormAvar) {
  const std::vector<std::int64_t> ms = {16, 64, 256, 1024, 4096};
  NoiseSpec white, flicker, walk, markov, quantized;
  white.arw = 2.0;
  flicker.flicker_b = 3.0;
  walk.rrw = 0.5;
  markov.gm_sigma = 1.5;
  markov.gm_tau_s = 5.0;
  quantized.quantization = 0.4;
  for (const NoiseSpec* spec : {&white, &flicker, &walk, &markov, &quantized}) {
    const Moments m = avarMoments(*spec, std::int64_t{1} << 17, 24, ms);
    for (std::size_t i = 0; i < ms.size(); ++i) {
      const double tau = static_cast<double>(ms[i]) / spec->rate_hz;
      const double tau0 = 1.0 / spec->rate_hz;
      const double q = spec->rrw * spec->rrw + 2.0 * spec->gm_sigma * spec->gm_sigma / spec->gm_tau_s;
      const double truth = closedFormAvar(*spec, tau) + q * tau0 * tau0 / (6.0 * tau);
      EXPECT_NEAR(m.mean[i], truth, 4.0 * m.se[i] + 0.005 * truth)
          << "arw " << spec->arw << " B " << spec->flicker_b << " K " << spec->rrw << " gm " << spec->gm_sigma << " Q "
          << spec->quantization << " at tau " << tau;
    }
  }
}

// The covariance of the estimates: 600 records of 4096 samples of a mixture of all four noises;
// the sample variance of σ̂² at each τ and the correlation of neighbouring τ against the analytic
// covariance. The sample variance's own relative error is sqrt((κ − 1)/R) with κ the kurtosis of
// σ̂² (measured here); 4 of those is the band. Correlations: ±4/sqrt(R) (Fisher).
TEST(AllanCovariance, MatchesTheScatterOfIndependentRecords) {
  NoiseSpec spec;
  spec.arw = 1.0;
  spec.flicker_b = 2.0;
  spec.rrw = 0.3;
  spec.gm_sigma = 3.0;
  spec.gm_tau_s = 0.5;
  constexpr std::int64_t kSamples = 4096;
  constexpr int kRecords = 600;
  const std::vector<std::int64_t> ms = {1, 2, 3, 5, 8, 13, 20, 32, 50, 80, 128, 200, 256};
  Eigen::MatrixXd x(kRecords, static_cast<Eigen::Index>(ms.size()));
  std::vector<Point> curve;
  for (int r = 0; r < kRecords; ++r) {
    curve = deviation(generateNoise(spec, kSamples, 77000u + static_cast<std::uint64_t>(r)), spec.rate_hz, ms);
    for (std::size_t i = 0; i < ms.size(); ++i)
      x(r, static_cast<Eigen::Index>(i)) = curve[i].deviation * curve[i].deviation;
  }
  const Eigen::RowVectorXd mean = x.colwise().mean();
  const Eigen::MatrixXd centred = x.rowwise() - mean;
  const Eigen::MatrixXd sample = centred.transpose() * centred / (kRecords - 1);
  AvarModel model;
  model.c_n = spec.arw * spec.arw;
  model.c_b = 2.0 * std::log(2.0) / units::kPi * spec.flicker_b * spec.flicker_b;
  model.c_k = spec.rrw * spec.rrw / 3.0;
  model.c_gm = spec.gm_sigma * spec.gm_sigma;
  model.tau_m = spec.gm_tau_s;
  const Eigen::MatrixXd analytic = avarCovariance(curve, kSamples, model);
  for (Eigen::Index i = 0; i < sample.rows(); ++i) {
    const double kurtosis = centred.col(i).array().pow(4).mean() / std::pow(sample(i, i), 2);
    const double rel = 4.0 * std::sqrt((kurtosis - 1.0) / kRecords);
    EXPECT_NEAR(sample(i, i) / analytic(i, i), 1.0, rel) << "m = " << ms[static_cast<std::size_t>(i)];
    if (i + 1 < sample.rows()) {
      const double rho_s = sample(i, i + 1) / std::sqrt(sample(i, i) * sample(i + 1, i + 1));
      const double rho_a = analytic(i, i + 1) / std::sqrt(analytic(i, i) * analytic(i + 1, i + 1));
      EXPECT_NEAR(rho_s, rho_a, 4.0 / std::sqrt(kRecords)) << "m = " << ms[static_cast<std::size_t>(i)];
    }
  }
}

// Pure white rate: Var(σ̂²)/σ⁴ = 2/edf with SP 1065's overlapping white-FM EDF, at every m from the
// term-by-term sum to the quadrature (m > 48); the EDF formula is itself an approximation good to a
// few percent (Howe, Allan & Barnes 1981), hence ±5 %.
TEST(AllanCovariance, WhiteRateVarianceMatchesTheEdf) {
  constexpr std::int64_t kSamples = 1000000;
  std::vector<Point> curve;
  for (std::int64_t m : {1, 7, 48, 49, 300, 5000, 60000}) {
    Point p;
    p.m = m;
    p.tau = static_cast<double>(m) / 100.0;
    curve.push_back(p);
  }
  AvarModel model;
  model.c_n = 4.0;
  const Eigen::MatrixXd cov = avarCovariance(curve, kSamples, model);
  for (std::size_t i = 0; i < curve.size(); ++i) {
    const double avar = model.c_n / curve[i].tau;
    const double edf = overlappingAllanEdf(NoiseType::kWhiteRate, kSamples + 1, curve[i].m);
    const auto ii = static_cast<Eigen::Index>(i);
    EXPECT_NEAR(cov(ii, ii) / (2.0 * avar * avar / edf), 1.0, 0.05) << "m = " << curve[i].m;
  }
}

// A rate ramp adds no variance of its own, but its cross term with the noise does (σ̂² holds
// (R/K) Σ_j e_j, which telescopes to the record's end blocks: with an RRW, the rate's drift from
// start to end). The scatter of σ̂² over 600 records of noise plus a ramp follows the covariance
// with the cross term at every m; without it the long-τ variances are several times too small.
TEST(AllanCovariance, RampCrossTermMatchesTheScatterOfIndependentRecords) {
  NoiseSpec spec;
  spec.arw = 1.0;
  spec.flicker_b = 0.5;
  spec.rrw = 0.3;
  constexpr double kRamp = 1.0;  // [u/s]: R²τ²/2 about 5× the noise AVAR at the last point (2.56 s)
  constexpr std::int64_t kSamples = 4096;
  constexpr int kRecords = 600;
  const std::vector<std::int64_t> ms = {1, 3, 8, 20, 50, 128, 256};
  Eigen::MatrixXd x(kRecords, static_cast<Eigen::Index>(ms.size()));
  std::vector<Point> curve;
  for (int r = 0; r < kRecords; ++r) {
    std::vector<double> y = generateNoise(spec, kSamples, 78000u + static_cast<std::uint64_t>(r));
    for (std::size_t k = 0; k < y.size(); ++k) y[k] += kRamp * static_cast<double>(k) / spec.rate_hz;
    curve = deviation(y, spec.rate_hz, ms);
    for (std::size_t i = 0; i < ms.size(); ++i)
      x(r, static_cast<Eigen::Index>(i)) = curve[i].deviation * curve[i].deviation;
  }
  const Eigen::RowVectorXd mean = x.colwise().mean();
  const Eigen::MatrixXd centred = x.rowwise() - mean;
  const Eigen::MatrixXd sample = centred.transpose() * centred / (kRecords - 1);
  AvarModel model;
  model.c_n = spec.arw * spec.arw;
  model.c_b = 2.0 * std::log(2.0) / units::kPi * spec.flicker_b * spec.flicker_b;
  model.c_k = spec.rrw * spec.rrw / 3.0;
  const Eigen::MatrixXd without = avarCovariance(curve, kSamples, model);
  model.c_r = 0.5 * kRamp * kRamp;
  const Eigen::MatrixXd with = avarCovariance(curve, kSamples, model);
  for (Eigen::Index i = 0; i < sample.rows(); ++i) {
    const double kurtosis = centred.col(i).array().pow(4).mean() / std::pow(sample(i, i), 2);
    const double rel = 4.0 * std::sqrt((kurtosis - 1.0) / kRecords);
    EXPECT_NEAR(sample(i, i) / with(i, i), 1.0, rel) << "m = " << ms[static_cast<std::size_t>(i)];
    if (i + 1 < sample.rows()) {
      const double rho_s = sample(i, i + 1) / std::sqrt(sample(i, i) * sample(i + 1, i + 1));
      const double rho_a = with(i, i + 1) / std::sqrt(with(i, i) * with(i + 1, i + 1));
      EXPECT_NEAR(rho_s, rho_a, 4.0 / std::sqrt(kRecords)) << "m = " << ms[static_cast<std::size_t>(i)];
    }
  }
  const auto last = sample.rows() - 1;
  EXPECT_GT(sample(last, last) / without(last, last), 2.0);  // the cross term is what holds it
}

}  // namespace
}  // namespace nf::est::allan
