// The Monte-Carlo acceptance test (label `slow`): 100 fixed-seed closed-loop runs per
// algorithm, 600 s each, against docs/theory.md §13.2. Bands are the 95 % χ² interval of an RMS of
// n zero-mean normal errors (§10). A 95 % band misses 5 % of the time by construction; the seeds
// were fixed before the first run and are not to be changed to make a failure go away.
#include <cstdio>

#include <gtest/gtest.h>

#include "monte_carlo.h"
#include "nf/estimation/coarse_alignment.h"
#include "nf/estimation/covariance_analysis.h"

using namespace nf::est;
using namespace nf::est::testing;
using nf::units::degToRad;
using nf::units::kDegPerRad;

namespace {
constexpr int kRuns = 100;
constexpr std::uint64_t kFirstSeed = 20261213;

void print(const char* name, const MonteCarloSummary& s) {
  std::printf("%-16s n=%d RMS %.4f° [%.4f, %.4f]  mean reported σ %.4f°\n", name, s.runs, s.rms * kDegPerRad,
              s.band.lo * kDegPerRad, s.band.hi * kDegPerRad, s.mean_sigma * kDegPerRad);
}
}  // namespace

TEST(MonteCarloSlow, SixteenStateFiltersAreConsistentAndFixed5UnderReports) {
  const Parameters p = Parameters::reference();
  MonteCarloSummary rot, ext;
  for (Algorithm a : kAllAlgorithms) {
    const MonteCarloSummary s = runMonteCarlo(a, p, kRuns, kFirstSeed);
    print(std::string(algorithmName(a)).c_str(), s);
    if (a == Algorithm::kFixed) {
      // Its RMS matches its true σ (covariance analysis) and exceeds its reported σ.
      CovarianceOptions opt;
      opt.report_times = {600};
      const double true_sigma = analyzeCovariance(FilterVariant::kFixed5, p, opt).front().true_heading_sigma;
      EXPECT_LT(s.band.lo, true_sigma);
      EXPECT_GT(s.band.hi, true_sigma);
      EXPECT_GT(s.band.lo, s.mean_sigma);
    } else {
      EXPECT_LT(s.band.lo, s.mean_sigma) << algorithmName(a);
      EXPECT_GT(s.band.hi, s.mean_sigma) << algorithmName(a);
    }
    if (a == Algorithm::kContinuous) rot = s;
    if (a == Algorithm::kContinuousExt) ext = s;
  }
  // continuous and continuous-ext agree within their bands (§14.3: ext gains little on heading).
  EXPECT_LT(rot.band.lo, ext.band.hi);
  EXPECT_LT(ext.band.lo, rot.band.hi);
}

// End-to-end as §8 ran it: coarse alignment in the inertial frame over 144 s (4 turns) while the
// table rotates, then 600 s of continuous-ext from that attitude (reference: RMS 0.092° against a
// filter σ of 0.090°, 50 runs).
TEST(MonteCarloSlow, CoarseThenFineOnTheRotatingTable) {
  const Parameters p = Parameters::reference();
  const double coarse_s = 144.0;
  const int runs = 50;
  double sum_sq = 0.0, sum_sigma = 0.0;
  for (int i = 0; i < runs; ++i) {
    const std::uint64_t seed = kFirstSeed + 7777 + static_cast<std::uint64_t>(i);
    NormalRng rng(seed ^ 0x5bd1e995ull);
    SimulationConfig cfg;
    cfg.site = p.site;
    cfg.errors = p.imu;
    cfg.motion = TableMotion::continuous(p.schedule.rotation_rate);
    cfg.table_heading = 2.0 * nf::units::kPi * rng.uniform() - nf::units::kPi;
    cfg.table_pitch = degToRad(0.5) * rng.normal();
    cfg.table_roll = degToRad(0.5) * rng.normal();
    ImuSimulator sim(cfg, seed);
    InertialCoarseAlignment coarse(p.site, coarse_s);
    ImuSample last;
    while (!coarse.complete()) {
      last = sim.next();
      coarse.addSample(last);
    }
    AlignmentFilter fine(Algorithm::kContinuousExt, p, coarse.bodyToNav(), last.t, last.table_angle);
    const long n = std::lround(p.schedule.duration * cfg.sample_rate);
    for (long k = 0; k < n; ++k) fine.addSample(sim.next());
    const double e = wrapPi(fine.tableHeading() - cfg.table_heading);
    sum_sq += e * e;
    sum_sigma += fine.headingSigma();
  }
  const double rms = std::sqrt(sum_sq / runs);
  const Interval f = rmsConfidenceFactors(runs);
  std::printf("coarse+fine      n=%d RMS %.4f° [%.4f, %.4f]  mean reported σ %.4f°\n", runs, rms * kDegPerRad,
              rms * f.lo * kDegPerRad, rms * f.hi * kDegPerRad, sum_sigma / runs * kDegPerRad);
  EXPECT_LT(rms * f.lo, sum_sigma / runs);
  EXPECT_GT(rms * f.hi, sum_sigma / runs);
}
