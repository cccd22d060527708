// Allan deviation of 1e7 rate samples (rate random walk + white noise), docs/theory.md §12:
// ~110 log-spaced τ (20 per decade) and the octave set, with per-τ noise identification and EDF.
#include <benchmark/benchmark.h>

#include <cstdint>
#include <vector>

#include "nf/estimation/allan.h"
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

}  // namespace

BENCHMARK(BM_OadevPerDecade20)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_OadevOctave)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_OhdevPerDecade20)->Unit(benchmark::kMillisecond)->UseRealTime();
