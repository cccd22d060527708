// The design grid against independent covariance runs, its cancellation, and the gyro model built
// from measured terms against the closed form of the flicker-to-Gauss-Markov stand-in.
#include <atomic>
#include <cmath>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "nf/bench/campaign_design.h"
#include "nf/estimation/covariance_analysis.h"
#include "nf/estimation/units.h"

using namespace nf;

namespace {

bench::DesignGridOptions smallGrid() {
  bench::DesignGridOptions o;
  o.rates_deg_s = {5.0, 20.0};
  o.max_fine_s = 120.0;
  o.step_s = 60.0;
  o.threads = 2;
  return o;
}

double directSigmaDeg(est::Algorithm a, double fine_s, double rate_deg_s) {
  est::Parameters p = est::Parameters::reference();
  p.schedule.duration = fine_s;
  p.schedule.rotation_rate = rate_deg_s * units::kRadPerDeg;
  if (a == est::Algorithm::kTwoPosition) p.schedule.flip_time = 0.5 * fine_s;
  est::CovarianceOptions o;
  o.report_times = {fine_s};
  return units::radToDeg(est::analyzeCovariance(est::filterVariantOf(a), p, o).back().true_heading_sigma);
}

}  // namespace

TEST(CampaignDesign, EveryCellIsTheCovarianceAnalysisOfItsOwnSchedule) {
  const bench::CampaignDesign d = bench::designCampaign(est::Parameters::reference(), 0.5, smallGrid());
  // fixed and two-position: 2 durations each; the rotating two: 2 rates x 2 durations.
  ASSERT_EQ(d.grid.size(), 2u + 2u + 4u + 4u);
  EXPECT_FALSE(d.cancelled);
  for (const bench::DesignCell& c : d.grid) {
    // The grid reports a long run at every duration; a run of exactly that length must agree.
    EXPECT_NEAR(c.sigma_deg, directSigmaDeg(c.algorithm, c.fine_s, c.rate_deg_s), 1e-9 * c.sigma_deg)
        << est::algorithmName(c.algorithm) << " at " << c.fine_s << " s, " << c.rate_deg_s << " deg/s";
  }
  ASSERT_EQ(d.recommendations.size(), 4u);
  for (const bench::DesignRecommendation& r : d.recommendations) {
    for (const bench::DesignCell& c : d.grid) {
      if (c.algorithm != r.algorithm) continue;
      EXPECT_LE(r.best.sigma_deg, c.sigma_deg);
      if (r.meets && c.sigma_deg <= 0.5) {
        EXPECT_LE(r.meets->fine_s, c.fine_s);
      }
    }
    if (r.meets) {
      EXPECT_LE(r.meets->sigma_deg, 0.5);
    }
  }
}

TEST(CampaignDesign, ACancelledDesignSaysSoAndRunsNoFurtherAnalysis) {
  std::atomic<bool> cancel{true};
  bench::DesignGridOptions o = smallGrid();
  o.cancel = &cancel;
  int calls = 0;
  o.progress = [&](int, int) { ++calls; };
  const bench::CampaignDesign d = bench::designCampaign(est::Parameters::reference(), 0.5, o);
  EXPECT_TRUE(d.cancelled);
  EXPECT_TRUE(d.grid.empty());
  EXPECT_EQ(calls, 0);
}

TEST(CampaignDesign, RefusesAnEmptyGrid) {
  bench::DesignGridOptions o = smallGrid();
  o.rates_deg_s.clear();
  EXPECT_THROW(bench::designCampaign(est::Parameters::reference(), 0.5, o), std::invalid_argument);
  o = smallGrid();
  EXPECT_THROW(bench::designCampaign(est::Parameters::reference(), 0.0, o), std::invalid_argument);
}

TEST(CampaignDesign, MeasuredTermsBecomeTheFiltersGyroModel) {
  est::GyroErrorModel base = est::Parameters::reference().imu.gyro;
  bench::MeasuredGyroTerms t;
  t.arw_deg_rt_h = 0.02;
  t.rrw_deg_h_rt_h = 0.5;
  t.bias_instability_deg_h = 0.05;
  t.curve_minimum_tau_s = 200.0;
  const est::GyroErrorModel g = bench::gyroModelFromMeasuredTerms(t, base);
  EXPECT_DOUBLE_EQ(g.arw, 0.02 * units::kDegPerRootHour);
  EXPECT_DOUBLE_EQ(g.rrw, 0.5 * units::kDegPerHourPerRootHour);
  // Flicker floor 0.664 B equals the Gauss-Markov AVAR peak 0.6185 sigma at tau = 1.89 tau_m.
  EXPECT_NEAR(g.markov_sigma * 0.6185, 0.664 * 0.05 * units::kDegPerHour, 1e-15);
  EXPECT_NEAR(g.markov_tau * 1.89, 200.0, 1e-12);
  EXPECT_DOUBLE_EQ(g.bias_sigma, base.bias_sigma);

  // A fitted Gauss-Markov term wins over B.
  t.markov_sigma_deg_h = 0.03;
  t.markov_tau_s = 40.0;
  const est::GyroErrorModel gm = bench::gyroModelFromMeasuredTerms(t, base);
  EXPECT_DOUBLE_EQ(gm.markov_sigma, 0.03 * units::kDegPerHour);
  EXPECT_DOUBLE_EQ(gm.markov_tau, 40.0);

  bench::MeasuredGyroTerms no_arw = t;
  no_arw.arw_deg_rt_h = 0.0;
  try {
    bench::gyroModelFromMeasuredTerms(no_arw, base);
    FAIL() << "no ARW accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()), "arw: the model needs a resolved ARW");
  }
  bench::MeasuredGyroTerms no_tau;
  no_tau.arw_deg_rt_h = 0.02;
  no_tau.bias_instability_deg_h = 0.05;
  EXPECT_THROW(bench::gyroModelFromMeasuredTerms(no_tau, base), std::invalid_argument);
}
