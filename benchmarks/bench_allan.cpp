// Allan deviation of 1e7 rate samples (rate random walk + white noise), docs/theory.md §12:
// ~110 log-spaced τ (20 per decade) and the octave set, with per-τ noise identification and EDF.
// And the noise-term fit of a 1e6-sample record (docs/allan.md; its budget: ≤ 1 s wall): the fit
// alone on its 10-per-decade curve, and curve plus fit.
#include <benchmark/benchmark.h>

#include <cstdint>
#include <vector>

#include "nf/core/units.h"
#include "nf/estimation/allan.h"
#include "nf/estimation/allan_fit.h"
#include "nf/estimation/gyro_record.h"
#include "nf/estimation/imu_simulator.h"

namespace {

using namespace nf::est;

const std::vector<double>& rateData() {
  static const std::vector<double> data = [] {
    constexpr std::int64_t kSamples = 10'000'000;
    NormalRng rng(42);
    std::vector<double> y(kSamples);
    double r = 0.0;
    for (double& v : y) {
      r += 1e-3 * rng.normal();
      v = 5.0 + r + rng.normal();
    }
    return y;
  }();
  return data;
}

void run(benchmark::State& state, const std::vector<std::int64_t>& ms, allan::Estimator estimator) {
  const std::vector<double>& y = rateData();
  allan::Options options;
  options.estimator = estimator;
  for (auto _ : state) {
    auto points = allan::deviation(y, 10.0, ms, options);
    benchmark::DoNotOptimize(points.data());
  }
  state.counters["samples"] = static_cast<double>(y.size());
  state.counters["taus"] = static_cast<double>(ms.size());
}

void BM_OadevPerDecade20(benchmark::State& state) {
  run(state, allan::perDecadeClusterSizes(static_cast<std::int64_t>(rateData().size()), 20),
      allan::Estimator::kOverlappingAllan);
}
void BM_OadevOctave(benchmark::State& state) {
  run(state, allan::octaveClusterSizes(static_cast<std::int64_t>(rateData().size())),
      allan::Estimator::kOverlappingAllan);
}
void BM_OhdevPerDecade20(benchmark::State& state) {
  run(state, allan::perDecadeClusterSizes(static_cast<std::int64_t>(rateData().size()), 20),
      allan::Estimator::kOverlappingHadamard);
}

/// An ADIS16405-like axis, 1e6 samples at 100 Hz: N 2 deg/√h, B 30 deg/h, K 60 deg/h/√h.
const std::vector<double>& fitRecord() {
  static const std::vector<double> data = [] {
    GyroRecordConfig c;
    c.sample_rate_hz = 100.0;
    c.duration_s = 10000.0;
    c.arw = 2.0 * nf::units::kDegPerRootHour;
    c.bias_instability = 30.0 * nf::units::kDegPerHour;
    c.rrw = 60.0 * nf::units::kDegPerHourPerRootHour;
    return simulateGyroRecord(c, 23).rate;
  }();
  return data;
}

std::vector<allan::Point> fitCurve() {
  const std::vector<double>& y = fitRecord();
  return allan::deviation(y, 100.0, allan::perDecadeClusterSizes(static_cast<std::int64_t>(y.size()), 10));
}

void BM_FitNoiseModel1e6(benchmark::State& state) {
  const std::vector<allan::Point> curve = fitCurve();
  for (auto _ : state) {
    auto fit = allan::fitNoiseModel(curve);
    benchmark::DoNotOptimize(fit.fit.white_rate.value);
  }
  state.counters["taus"] = static_cast<double>(curve.size());
}

void BM_DeviationAndFit1e6(benchmark::State& state) {
  const std::vector<double>& y = fitRecord();
  for (auto _ : state) {
    const auto curve =
        allan::deviation(y, 100.0, allan::perDecadeClusterSizes(static_cast<std::int64_t>(y.size()), 10));
    auto fit = allan::fitNoiseModel(curve);
    benchmark::DoNotOptimize(fit.fit.white_rate.value);
  }
}

}  // namespace

BENCHMARK(BM_FitNoiseModel1e6)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_DeviationAndFit1e6)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_OadevPerDecade20)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_OadevOctave)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_OhdevPerDecade20)->Unit(benchmark::kMillisecond)->UseRealTime();
