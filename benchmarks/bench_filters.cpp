// Filter throughput: IMU samples per second for each algorithm at a 100 Hz IMU with the Kalman
// filter at 25 Hz (the target: >= 1e6 samples/s for continuous-ext on one core). The
// samples are simulated once, outside the timed loop, so only mechanization + filter are timed;
// BM_Simulator times the simulator itself.
#include <vector>

#include <benchmark/benchmark.h>

#include "nf/estimation/alignment_filter.h"
#include "nf/estimation/covariance_analysis.h"
#include "nf/estimation/imu_simulator.h"

using namespace nf::est;

namespace {

const std::vector<ImuSample>& samplesFor(Algorithm a) {
  static std::vector<ImuSample> cache[4];
  auto& s = cache[static_cast<int>(a)];
  if (s.empty()) {
    const Parameters p = Parameters::reference();
    SimulationConfig cfg;
    cfg.site = p.site;
    cfg.errors = p.imu;
    cfg.motion = alignmentMotion(a, p.schedule);
    cfg.table_heading = 0.4;
    ImuSimulator sim(cfg, 42);
    s.reserve(60000);
    for (int k = 0; k < 60000; ++k) s.push_back(sim.next());  // 600 s at 100 Hz
  }
  return s;
}

void BM_Filter(benchmark::State& state) {
  const auto algorithm = static_cast<Algorithm>(state.range(0));
  const Parameters p = Parameters::reference();
  const auto& samples = samplesFor(algorithm);
  for (auto _ : state) {
    AlignmentFilter f(algorithm, p, Eigen::Matrix3d::Identity(), 0.0, 0.0);
    for (const ImuSample& s : samples) f.addSample(s);
    benchmark::DoNotOptimize(f.tableHeading());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(samples.size()));
  state.SetLabel(std::string(algorithmName(algorithm)));
}
BENCHMARK(BM_Filter)->DenseRange(0, 3)->Unit(benchmark::kMillisecond);

void BM_Simulator(benchmark::State& state) {
  const Parameters p = Parameters::reference();
  SimulationConfig cfg;
  cfg.site = p.site;
  cfg.errors = p.imu;
  cfg.motion = TableMotion::continuous(p.schedule.rotation_rate);
  ImuSimulator sim(cfg, 7);
  for (auto _ : state) benchmark::DoNotOptimize(sim.next());
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_Simulator);

void BM_CovarianceAnalysis(benchmark::State& state) {
  const auto variant = static_cast<FilterVariant>(state.range(0));
  CovarianceOptions opt;
  opt.report_times = {600};
  for (auto _ : state) benchmark::DoNotOptimize(analyzeCovariance(variant, Parameters::reference(), opt));
  state.SetLabel(std::string(filterVariantName(variant)));
}
BENCHMARK(BM_CovarianceAnalysis)->DenseRange(0, 5)->Unit(benchmark::kMillisecond);

}  // namespace
