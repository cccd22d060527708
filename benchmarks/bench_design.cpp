// nfbench design's cost: what one grid cell costs. The default grid (4 algorithms × 10 rates ×
// durations 60 … 900 s) is 20 continuous/continuous-ext runs of 900 s, each reported at the 15
// durations in one pass, one fixed run, and 15 two-position runs (the flip is at T/2, so a run per
// duration); the CLI spreads them over 2 threads. The budget lines (limiting source) are closed
// forms and cost nothing beside these.
#include <vector>

#include <benchmark/benchmark.h>

#include "nf/core/units.h"
#include "nf/estimation/covariance_analysis.h"
#include "nf/estimation/error_budget.h"

using namespace nf::est;

namespace {

std::vector<double> grid() {
  std::vector<double> t;
  for (double d = 60.0; d <= 900.0; d += 60.0) t.push_back(d);
  return t;
}

void BM_CovarianceRun900(benchmark::State& state) {
  const auto variant = static_cast<FilterVariant>(state.range(0));
  Parameters p = Parameters::reference();
  p.schedule.duration = 900.0;
  CovarianceOptions o;
  o.report_times = grid();
  for (auto _ : state) benchmark::DoNotOptimize(analyzeCovariance(variant, p, o));
}
BENCHMARK(BM_CovarianceRun900)
    ->Arg(static_cast<int>(FilterVariant::kFixed5))
    ->Arg(static_cast<int>(FilterVariant::kContinuous))
    ->Arg(static_cast<int>(FilterVariant::kContinuousExtPaper))
    ->Unit(benchmark::kMillisecond);

void BM_TwoPositionPerDuration(benchmark::State& state) {
  for (auto _ : state) {
    for (double t : grid()) {
      Parameters p = Parameters::reference();
      p.schedule.duration = t;
      p.schedule.flip_time = 0.5 * t;
      CovarianceOptions o;
      o.report_times = {t};
      benchmark::DoNotOptimize(analyzeCovariance(FilterVariant::kTwoPosition, p, o));
    }
  }
}
BENCHMARK(BM_TwoPositionPerDuration)->Unit(benchmark::kMillisecond);

void BM_BudgetLine(benchmark::State& state) {
  const Parameters p = Parameters::reference();
  for (auto _ : state) benchmark::DoNotOptimize(azimuthErrorBudget(p.imu, p.site, 600.0, 10.0 * nf::units::kRadPerDeg));
}
BENCHMARK(BM_BudgetLine);

}  // namespace
