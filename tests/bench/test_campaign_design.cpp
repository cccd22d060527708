// The design grid against independent covariance runs, its cancellation, and the gyro model built
// from measured terms against the closed form of the flicker-to-Gauss-Markov stand-in.
#include <atomic>
#include <cmath>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "nf/bench/campaign_design.h"
#include "nf/core/units.h"
#include "nf/estimation/coarse_alignment.h"
#include "nf/estimation/covariance_analysis.h"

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

double directSigmaDeg(est::Algorithm a, double fine_s, double rate_deg_s, double prior_sigma) {
  est::Parameters p = est::Parameters::reference();
  p.tuning.init_heading_sigma = prior_sigma;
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
    EXPECT_NEAR(c.sigma_deg, directSigmaDeg(c.algorithm, c.fine_s, c.rate_deg_s, c.prior.sigma), 1e-9 * c.sigma_deg)
        << est::algorithmName(c.algorithm) << " at " << c.fine_s << " s, " << c.rate_deg_s << " deg/s";
    // The prior is the 60-s coarse alignment's prediction for this algorithm and rate (turning
    // during coarse only with three turns in the window: 20 deg/s, not 5), not the reference's 1°.
    const est::Parameters ref = est::Parameters::reference();
    const bench::HeadingPrior prior = bench::fineHeadingPrior(ref, c.algorithm, 60.0, c.rate_deg_s * units::kRadPerDeg);
    EXPECT_EQ(c.prior.sigma, prior.sigma);
    EXPECT_EQ(c.prior.coarse_rotating, c.rate_deg_s == 20.0);
    EXPECT_NE(c.prior.sigma, ref.tuning.init_heading_sigma);
  }
  ASSERT_EQ(d.recommendations.size(), 4u);
  for (const bench::DesignRecommendation& r : d.recommendations) {
    for (const bench::DesignCell& c : d.grid) {
      if (c.algorithm != r.algorithm || !c.north_findable) continue;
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

namespace {

// An ADIS16405's Allan fit (ARW 2.4 deg/sqrt(h), B 25 deg/h with its curve minimum near 100 s) with
// the turn-on bias an Allan curve cannot show: the reference set's, as `nfbench design` assumes.
est::Parameters adis16405AtMunich() {
  est::Parameters p = est::Parameters::reference();
  bench::MeasuredGyroTerms t;
  t.arw_deg_rt_h = 2.4;
  t.bias_instability_deg_h = 25.0;
  t.curve_minimum_tau_s = 100.0;
  p.imu.gyro = bench::gyroModelFromMeasuredTerms(t, p.imu.gyro);
  p.site.latitude = 48.1 * units::kRadPerDeg;
  return p;
}

}  // namespace

// Two horizontal gyros with white noise N cannot find heading better than N/(Ω cos L √T), with the
// prior's information added at most: 1/σ² ≤ (Ω cos L)² T/N² + 1/σ_0². The ADIS's is 27° at 900 s,
// and its 60-s coarse alignment knows nothing (σ far above π/√3), so every output must say that
// north cannot be found, and no σ may beat the bound.
TEST(CampaignDesign, AMemsGyroFindsNoNorthAndNoSigmaBeatsTheInformationBound) {
  const est::Parameters p = adis16405AtMunich();
  bench::DesignGridOptions o;
  o.rates_deg_s = {10.0, 45.0};
  o.max_fine_s = 900.0;
  o.step_s = 300.0;
  const bench::CampaignDesign d = bench::designCampaign(p, 1.0, o);
  ASSERT_FALSE(d.grid.empty());
  const double omega_h = 7.292115e-5 * std::cos(p.site.latitude);  // WGS-84 Earth rate
  for (const bench::DesignCell& c : d.grid) {
    SCOPED_TRACE(testing::Message() << est::algorithmName(c.algorithm) << " " << c.fine_s << " s " << c.rate_deg_s);
    EXPECT_TRUE(c.prior.no_information);
    EXPECT_NEAR(c.prior.sigma, units::kPi / std::sqrt(3.0), 1e-12);
    const double info =
        omega_h * omega_h * c.fine_s / (p.imu.gyro.arw * p.imu.gyro.arw) + 1.0 / (c.prior.sigma * c.prior.sigma);
    EXPECT_GE(c.sigma_deg, units::radToDeg(1.0 / std::sqrt(info)));
    EXPECT_FALSE(c.north_findable);
    EXPECT_NE(c.reason.find("north cannot be found with this gyro in <= "), std::string::npos) << c.reason;
  }
  for (const bench::DesignRecommendation& r : d.recommendations) {
    EXPECT_FALSE(r.north_findable);
    EXPECT_FALSE(r.meets.has_value());
    EXPECT_NE(r.reason.find("north cannot be found with this gyro in <= 900 s"), std::string::npos) << r.reason;
    EXPECT_NE(r.reason.find("no heading information"), std::string::npos) << r.reason;
  }
}

// A navigation-grade FOG (ARW 0.005 deg/sqrt(h), 0.01 deg/h bias, 0.01 deg/h/sqrt(h) RRW) at the
// same site: a 60-s coarse alignment gives a sub-degree prior and the rotating filters find north
// to 0.1° within the grid, as before.
TEST(CampaignDesign, AFogGyroStillGetsANormalDesign) {
  est::Parameters p = est::Parameters::reference();
  p.imu.gyro.arw = 0.005 * units::kDegPerRootHour;
  p.imu.gyro.bias_sigma = 0.01 * units::kDegPerHour;
  p.imu.gyro.rrw = 0.01 * units::kDegPerHourPerRootHour;
  p.imu.gyro.markov_sigma = 0.0;
  p.site.latitude = 48.1 * units::kRadPerDeg;
  bench::DesignGridOptions o;
  o.rates_deg_s = {10.0};
  o.max_fine_s = 600.0;
  o.step_s = 300.0;
  const bench::CampaignDesign d = bench::designCampaign(p, 0.1, o);
  for (const bench::DesignRecommendation& r : d.recommendations) {
    SCOPED_TRACE(est::algorithmName(r.algorithm));
    EXPECT_LT(units::radToDeg(r.best.prior.sigma), 1.0);
    EXPECT_FALSE(r.best.prior.no_information);
    if (r.algorithm == est::Algorithm::kContinuous || r.algorithm == est::Algorithm::kContinuousExt) {
      EXPECT_TRUE(r.north_findable) << r.reason;
      ASSERT_TRUE(r.meets.has_value());
      EXPECT_LE(r.meets->sigma_deg, 0.1);
      EXPECT_TRUE(r.reason.empty());
    }
  }
}

// The verdict's three reasons, each at its threshold.
TEST(HeadingPrior, TheVerdictSaysWhyNorthIsNotFound) {
  bench::HeadingPrior prior;
  prior.coarse_s = 60.0;
  prior.sigma = prior.coarse_sigma = 2.0 * units::kRadPerDeg;
  EXPECT_TRUE(bench::northVerdict(1.79 * units::kRadPerDeg, prior, 600.0).findable);
  const bench::NorthVerdict near_prior = bench::northVerdict(1.81 * units::kRadPerDeg, prior, 600.0);
  EXPECT_FALSE(near_prior.findable);
  EXPECT_NE(near_prior.reason.find("in <= 600 s"), std::string::npos) << near_prior.reason;
  EXPECT_NE(near_prior.reason.find("adds nothing"), std::string::npos) << near_prior.reason;
  prior.sigma = prior.coarse_sigma = 60.0 * units::kRadPerDeg;
  EXPECT_TRUE(bench::northVerdict(29.9 * units::kRadPerDeg, prior, 600.0).findable);
  const bench::NorthVerdict coarse = bench::northVerdict(30.1 * units::kRadPerDeg, prior, 600.0);
  EXPECT_FALSE(coarse.findable);
  EXPECT_NE(coarse.reason.find("worse than 30 deg"), std::string::npos) << coarse.reason;
  prior.no_information = true;
  EXPECT_FALSE(bench::northVerdict(1.0 * units::kRadPerDeg, prior, 600.0).findable);
}

// The prior is the coarse prediction (est::coarseHeadingBudget), capped at π/√3; a parameter file
// that names filter.init_heading_sigma_deg overrides it.
TEST(HeadingPrior, IsTheCoarsePredictionCappedOrTheGivenValue) {
  est::Parameters p = est::Parameters::reference();
  est::CoarseSchedule sch;
  sch.duration = 60.0;
  sch.gyro_rrw_age = 30.0;
  const bench::HeadingPrior rest =
      bench::fineHeadingPrior(p, est::Algorithm::kContinuous, 60.0, p.schedule.rotation_rate, 30.0);
  EXPECT_FALSE(rest.coarse_rotating);  // 600° in 60 s: fewer than three turns
  EXPECT_EQ(rest.sigma, est::coarseHeadingBudget(p.imu, p.site, sch).total);
  sch.duration = 144.0;
  sch.rotation_rate = p.schedule.rotation_rate;
  const bench::HeadingPrior turning =
      bench::fineHeadingPrior(p, est::Algorithm::kContinuous, 144.0, p.schedule.rotation_rate, 30.0);
  EXPECT_TRUE(turning.coarse_rotating);
  EXPECT_EQ(turning.sigma, est::coarseHeadingBudget(p.imu, p.site, sch).total);
  p.imu.gyro.arw = 3.0 * units::kDegPerRootHour;
  const bench::HeadingPrior capped = bench::fineHeadingPrior(p, est::Algorithm::kFixed, 60.0, 0.0);
  EXPECT_TRUE(capped.no_information);
  EXPECT_GT(capped.coarse_sigma, capped.sigma);
  EXPECT_DOUBLE_EQ(capped.sigma, est::noHeadingInformationSigma());
  p.tuning.heading_prior_from_coarse = false;
  p.tuning.init_heading_sigma = 5.0 * units::kRadPerDeg;
  const bench::HeadingPrior given = bench::fineHeadingPrior(p, est::Algorithm::kFixed, 60.0, 0.0);
  EXPECT_FALSE(given.from_coarse);
  EXPECT_EQ(given.sigma, 5.0 * units::kRadPerDeg);
}
