// Covariance analysis against docs/theory.md §13.1 (the reference check's numbers), within the
// 5 % the reference check allows, plus structural checks that do not depend on those numbers.
#include <cmath>
#include <map>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "nf/core/units.h"
#include "nf/estimation/covariance_analysis.h"
#include "nf/estimation/error_state_model.h"
#include "nf/estimation/rotation.h"

using namespace nf::est;
using nf::units::kDegPerRad;

namespace {

struct Expected {
  FilterVariant variant;
  double t;
  double filter_deg;
  double true_deg;
};

// docs/theory.md §13.1 table and "Figure 3" table (filter / true 1σ heading, deg).
const Expected kTable[] = {
    {FilterVariant::kFixed5, 60, 0.365, 0.667},
    {FilterVariant::kFixed5, 120, 0.215, 0.677},
    {FilterVariant::kFixed5, 300, 0.126, 0.773},
    {FilterVariant::kFixed5, 600, 0.087, 0.948},
    {FilterVariant::kFixed16, 60, 0.601, 0.601},
    {FilterVariant::kFixed16, 120, 0.568, 0.568},
    {FilterVariant::kFixed16, 300, 0.560, 0.560},
    {FilterVariant::kFixed16, 600, 0.560, 0.560},
    {FilterVariant::kTwoPosition, 60, 0.601, 0.601},
    {FilterVariant::kTwoPosition, 120, 0.568, 0.568},
    {FilterVariant::kTwoPosition, 300, 0.560, 0.560},
    {FilterVariant::kTwoPosition, 600, 0.293, 0.293},
    {FilterVariant::kContinuous, 60, 0.376, 0.376},
    {FilterVariant::kContinuous, 120, 0.224, 0.224},
    {FilterVariant::kContinuous, 300, 0.130, 0.130},
    {FilterVariant::kContinuous, 600, 0.092, 0.092},
    {FilterVariant::kContinuousExtPaper, 60, 0.375, 0.377},
    {FilterVariant::kContinuousExtPaper, 120, 0.223, 0.224},
    {FilterVariant::kContinuousExtPaper, 300, 0.130, 0.130},
    {FilterVariant::kContinuousExtPaper, 600, 0.090, 0.090},
    {FilterVariant::kContinuousExtExact, 60, 0.374, 0.374},
    {FilterVariant::kContinuousExtExact, 120, 0.223, 0.223},
    {FilterVariant::kContinuousExtExact, 300, 0.130, 0.130},
    {FilterVariant::kContinuousExtExact, 600, 0.090, 0.090},
};

// The reference-parameter runs are shared by several tests; each takes ~0.5 s.
std::map<double, CovariancePoint> analyze(FilterVariant v) {
  static std::map<FilterVariant, std::map<double, CovariancePoint>> memo;
  if (memo.count(v)) return memo[v];
  CovarianceOptions opt;
  opt.report_times = {30, 60, 120, 300, 330, 360, 600};
  std::map<double, CovariancePoint> out;
  for (const auto& pt : analyzeCovariance(v, Parameters::reference(), opt)) out[std::round(pt.time)] = pt;
  return memo[v] = out;
}

}  // namespace

// The §13.1 table within the acceptance's 5 % (filter-reported and true σ at 60, 120, 300, 600 s).
TEST(CovarianceAnalysis, ReproducesEstimationTable13_1) {
  std::map<FilterVariant, std::map<double, CovariancePoint>> results;
  for (const Expected& e : kTable) {
    if (!results.count(e.variant)) results[e.variant] = analyze(e.variant);
    const CovariancePoint& pt = results[e.variant].at(e.t);
    SCOPED_TRACE(std::string(filterVariantName(e.variant)) + " t=" + std::to_string(e.t));
    EXPECT_NEAR(pt.filter_heading_sigma * kDegPerRad, e.filter_deg, 0.05 * e.filter_deg);
    EXPECT_NEAR(pt.true_heading_sigma * kDegPerRad, e.true_deg, 0.05 * e.true_deg);
  }
}

// The two-position curve drops right after the turn (Figure 3 rows at 330 and 360 s).
TEST(CovarianceAnalysis, TwoPositionDropsAfterTheTurn) {
  const auto r = analyze(FilterVariant::kTwoPosition);
  EXPECT_NEAR(r.at(330).true_heading_sigma * kDegPerRad, 0.508, 0.05 * 0.508);
  EXPECT_NEAR(r.at(360).true_heading_sigma * kDegPerRad, 0.319, 0.05 * 0.319);
}

// A filter whose model is the truth (minus the turn integral it does not use) is consistent:
// its own P equals its true error covariance. The 5-state filter is not, by a factor ≈ 11 at 600 s.
TEST(CovarianceAnalysis, ConsistentFiltersReportTheirTrueErrorAndFixed5UnderReports) {
  for (FilterVariant v : {FilterVariant::kFixed16, FilterVariant::kTwoPosition, FilterVariant::kContinuous,
                          FilterVariant::kContinuousExtExact}) {
    for (const auto& [t, pt] : analyze(v)) {
      EXPECT_NEAR(pt.filter_heading_sigma, pt.true_heading_sigma, 1e-6 * pt.true_heading_sigma)
          << filterVariantName(v) << " t=" << t;
    }
  }
  const auto fixed5 = analyze(FilterVariant::kFixed5).at(600);
  EXPECT_GT(fixed5.true_heading_sigma / fixed5.filter_heading_sigma, 10.0);
}

TEST(CovarianceAnalysis, OrderingAt600s) {
  const double fixed = analyze(FilterVariant::kFixed5).at(600).true_heading_sigma;
  const double two = analyze(FilterVariant::kTwoPosition).at(600).true_heading_sigma;
  const double rot = analyze(FilterVariant::kContinuous).at(600).true_heading_sigma;
  const double ext = analyze(FilterVariant::kContinuousExtPaper).at(600).true_heading_sigma;
  EXPECT_GT(fixed, two);
  EXPECT_GT(two, rot);
  EXPECT_GE(rot, ext);
}

// Per-source true variances add up to the total (the analysis is linear in the source
// covariances, §7.4); the 5-state per-source figures sit near the closed-form Eqs 8–11 (§5).
TEST(CovarianceAnalysis, PerSourceVariancesAddUpToTheTotal) {
  const Parameters p = Parameters::reference();
  for (FilterVariant v : {FilterVariant::kFixed5, FilterVariant::kContinuousExtPaper}) {
    CovarianceOptions opt;
    opt.report_times = {600};
    const double total = analyzeCovariance(v, p, opt).front().true_heading_sigma;
    double sum_var = 0.0;
    std::map<std::string, double> by_source;
    const std::pair<const char*, bool ErrorSources::*> sources[] = {{"init_att", &ErrorSources::initial_attitude},
                                                                    {"init_vel", &ErrorSources::initial_velocity},
                                                                    {"accel_bias", &ErrorSources::accel_bias},
                                                                    {"vrw", &ErrorSources::accel_white},
                                                                    {"gyro_bias", &ErrorSources::gyro_bias},
                                                                    {"arw", &ErrorSources::gyro_white},
                                                                    {"rrw", &ErrorSources::gyro_rrw},
                                                                    {"markov_drive", &ErrorSources::markov_drive},
                                                                    {"markov_init", &ErrorSources::markov_initial},
                                                                    {"meas", &ErrorSources::measurement_noise}};
    for (const auto& [name, member] : sources) {
      opt.truth_sources = ErrorSources::none();
      opt.truth_sources.*member = true;
      const double s = analyzeCovariance(v, p, opt).front().true_heading_sigma;
      by_source[name] = s * kDegPerRad;
      sum_var += s * s;
    }
    EXPECT_NEAR(std::sqrt(sum_var), total, 1e-7 * total) << filterVariantName(v);
    if (v == FilterVariant::kFixed5) {
      // docs/theory.md §13.1 per-source column for the 5-state filter.
      EXPECT_NEAR(by_source["gyro_bias"], 0.429, 0.05 * 0.429);
      EXPECT_NEAR(by_source["arw"], 0.086, 0.05 * 0.086);
      EXPECT_NEAR(by_source["rrw"], 0.820, 0.05 * 0.820);
      EXPECT_NEAR(by_source["markov_drive"], 0.183, 0.05 * 0.183);
      EXPECT_NEAR(by_source["markov_init"], 0.035, 0.05 * 0.035);
    } else {
      EXPECT_NEAR(by_source["arw"], 0.086, 0.05 * 0.086);
      EXPECT_NEAR(by_source["rrw"], 0.014, 0.1 * 0.014);
    }
  }
}

// With a larger RRW the extended observation pays off on heading (docs/theory.md §13.1
// sensitivity, K = 3.2 deg/h/√h: 3.313 / 0.554 / 0.130 / 0.104).
TEST(CovarianceAnalysis, ExtendedObservationGainsWithLargeRrw) {
  Parameters p = Parameters::reference();
  p.imu.gyro.rrw = 3.2 * nf::units::kDegPerHourPerRootHour;
  const std::pair<FilterVariant, double> expected[] = {{FilterVariant::kFixed5, 3.313},
                                                       {FilterVariant::kTwoPosition, 0.554},
                                                       {FilterVariant::kContinuous, 0.130},
                                                       {FilterVariant::kContinuousExtPaper, 0.104}};
  for (const auto& [v, deg] : expected) {
    CovarianceOptions opt;
    opt.report_times = {600};
    EXPECT_NEAR(analyzeCovariance(v, p, opt).front().true_heading_sigma * kDegPerRad, deg, 0.05 * deg)
        << filterVariantName(v);
  }
}

// §6.5: the paper form is over-confident about the drift (reports 0.118/0.120 deg/h, achieves
// 0.134/0.138), the exact form is not (0.132/0.138 both); without ext the x/y drift stays at the
// unobservable level (0.250) and z near its unaided value (0.354).
TEST(CovarianceAnalysis, DriftKnowledgeOfTheExtendedForms) {
  const double dph = nf::units::kDegPerHour;
  const auto paper = analyze(FilterVariant::kContinuousExtPaper).at(600);
  EXPECT_NEAR(paper.filter_drift_sigma.x() / dph, 0.118, 0.005);
  EXPECT_NEAR(paper.true_drift_sigma.x() / dph, 0.134, 0.005);
  EXPECT_NEAR(paper.filter_drift_sigma.z() / dph, 0.120, 0.005);
  EXPECT_NEAR(paper.true_drift_sigma.z() / dph, 0.138, 0.005);
  const auto exact = analyze(FilterVariant::kContinuousExtExact).at(600);
  EXPECT_NEAR(exact.filter_drift_sigma.x(), exact.true_drift_sigma.x(), 1e-6 * exact.true_drift_sigma.x());
  EXPECT_NEAR(exact.true_drift_sigma.z() / dph, 0.138, 0.005);
  const auto rot = analyze(FilterVariant::kContinuous).at(600);
  EXPECT_NEAR(rot.filter_drift_sigma.x() / dph, 0.250, 0.005);
  EXPECT_NEAR(rot.filter_drift_sigma.z() / dph, 0.354, 0.005);
}

TEST(CovarianceAnalysis, RefusesReportTimesOutsideTheSchedule) {
  CovarianceOptions opt;
  opt.report_times = {700};
  EXPECT_THROW(analyzeCovariance(FilterVariant::kContinuous, Parameters::reference(), opt), std::invalid_argument);
}

// A recorded (sampled) motion that is the ideal profile, sampled at the IMU's 100 Hz, gives the
// ideal profile's figures: the sampled path and the angle buckets change nothing.
TEST(CovarianceAnalysis, ASampledMotionEqualToTheIdealProfileGivesTheSameSigma) {
  Parameters p = Parameters::reference();
  p.schedule.duration = 120.0;
  p.schedule.flip_time = 50.0;
  p.schedule.flip_duration = 10.0;
  p.schedule.rotation_rate = nf::units::degToRad(10.0);
  for (const FilterVariant v :
       {FilterVariant::kTwoPosition, FilterVariant::kContinuous, FilterVariant::kContinuousExtPaper}) {
    const TableMotion ideal = v == FilterVariant::kTwoPosition
                                  ? TableMotion::twoPosition(p.schedule.flip_time, p.schedule.flip_duration)
                                  : TableMotion::continuous(p.schedule.rotation_rate);
    std::vector<double> t, a;
    for (int k = 0; k <= 12000; ++k) {
      t.push_back(k * 0.01);
      a.push_back(ideal.angle(k * 0.01));
    }
    CovarianceOptions ideal_opt;
    ideal_opt.report_times = {120.0};
    CovarianceOptions sampled_opt = ideal_opt;
    sampled_opt.motion = TableMotion::sampled(t, a);
    const CovariancePoint want = analyzeCovariance(v, p, ideal_opt).back();
    const CovariancePoint got = analyzeCovariance(v, p, sampled_opt).back();
    EXPECT_NEAR(got.true_heading_sigma, want.true_heading_sigma, 1e-6 * want.true_heading_sigma)
        << filterVariantName(v);
    EXPECT_NEAR(got.filter_heading_sigma, want.filter_heading_sigma, 1e-6 * want.filter_heading_sigma)
        << filterVariantName(v);
  }
}

// The rate random walk's initial value after `age` seconds has variance K²·age and, like the
// turn-on bias, is constant unless driven: to every filter (whose drift states are integrators
// summed by the same observation) and to the truth it is the same as a turn-on bias of variance
// σ_b² + K²·age. An independent route to the same figures.
TEST(CovarianceAnalysis, TheRandomWalksAgeActsAsExtraTurnOnBias) {
  const double age = 3600.0;
  for (const FilterVariant v : {FilterVariant::kFixed5, FilterVariant::kTwoPosition, FilterVariant::kContinuous}) {
    Parameters aged = Parameters::reference();
    aged.schedule.duration = 120.0;
    aged.schedule.flip_time = 60.0;
    aged.schedule.gyro_rrw_age = age;
    Parameters biased = aged;
    biased.schedule.gyro_rrw_age = 0.0;
    biased.imu.gyro.bias_sigma = std::hypot(aged.imu.gyro.bias_sigma, aged.imu.gyro.rrw * std::sqrt(age));
    CovarianceOptions opt;
    opt.report_times = {120.0};
    const CovariancePoint a = analyzeCovariance(v, aged, opt).back();
    const CovariancePoint b = analyzeCovariance(v, biased, opt).back();
    // 1e-7: the two routes round differently over thousands of steps (seen: 2e-9 relative).
    EXPECT_NEAR(a.true_heading_sigma, b.true_heading_sigma, 1e-7 * b.true_heading_sigma) << filterVariantName(v);
    EXPECT_NEAR(a.filter_heading_sigma, b.filter_heading_sigma, 1e-7 * b.filter_heading_sigma) << filterVariantName(v);
    // And an hour of walk matters: the fixed filter's true error grows with the drift it ignores.
    Parameters fresh = aged;
    fresh.schedule.gyro_rrw_age = 0.0;
    if (v == FilterVariant::kFixed5) {
      EXPECT_GT(a.true_heading_sigma, 1.2 * analyzeCovariance(v, fresh, opt).back().true_heading_sigma);
    }
  }
}

TEST(TableMotion, SampledMotionInterpolatesAndHoldsItsEnds) {
  const TableMotion m = TableMotion::sampled({0.0, 1.0, 3.0}, {0.0, 0.5, 0.5});
  EXPECT_DOUBLE_EQ(m.angle(-1.0), 0.0);
  EXPECT_DOUBLE_EQ(m.angle(0.5), 0.25);
  EXPECT_DOUBLE_EQ(m.angle(2.0), 0.5);
  EXPECT_DOUBLE_EQ(m.angle(9.0), 0.5);
  EXPECT_DOUBLE_EQ(m.rate(0.5), 0.5);
  EXPECT_DOUBLE_EQ(m.rate(2.0), 0.0);
  EXPECT_EQ(m.breakpoints(0.5, 3.0), std::vector<double>({1.0}));
  EXPECT_THROW(TableMotion::sampled({0.0, 0.0}, {0.0, 1.0}), std::invalid_argument);
  EXPECT_THROW(TableMotion::sampled({0.0, 1.0}, {0.0}), std::invalid_argument);
  EXPECT_THROW(TableMotion::sampled({}, {}), std::invalid_argument);
}

// The analysis discretises once at table angle 0 and rotates (docs/theory.md §7.1). The identity
// is exact, so the rotated Φ and Q_d must equal an independent Van Loan discretisation at each
// angle, for every model, on a tilted table, to rounding.
TEST(CovarianceAnalysis, RotatedDiscretisationEqualsVanLoanAtEveryTableAngle) {
  const Parameters p = Parameters::reference();
  const double deg = nf::units::kRadPerDeg;
  const Eigen::Matrix3d c_r_n = dcmFromEuler(30.0 * deg, 1.0 * deg, -0.5 * deg);
  for (ErrorModel model : {ErrorModel::kNav5, ErrorModel::kFull16, ErrorModel::kExact19}) {
    const DiscreteModel at_zero = discretizeVanLoan(continuousModel(model, p, c_r_n), 0.04);
    for (double alpha_deg : {0.0, 17.0, 90.0, 181.5, -123.0}) {
      const double alpha = alpha_deg * deg;
      const DiscreteModel direct = discretizeVanLoan(continuousModel(model, p, c_r_n * rotZ(alpha)), 0.04);
      const Eigen::MatrixXd phi = rotatedToTableAngle(at_zero.phi, alpha);
      const Eigen::MatrixXd q_d = rotatedToTableAngle(at_zero.q_d, alpha);
      EXPECT_LT((phi - direct.phi).cwiseAbs().maxCoeff(), 1e-12 * direct.phi.cwiseAbs().maxCoeff())
          << "model with " << stateCount(model) << " states at " << alpha_deg << " deg";
      EXPECT_LT((q_d - direct.q_d).cwiseAbs().maxCoeff(), 1e-12 * direct.q_d.cwiseAbs().maxCoeff())
          << "model with " << stateCount(model) << " states at " << alpha_deg << " deg";
      if (alpha_deg != 0.0 && model != ErrorModel::kNav5) {
        // Not vacuous: the angle does change the sensor blocks of Φ.
        EXPECT_GT((direct.phi - at_zero.phi).cwiseAbs().maxCoeff(), 1e-6 * direct.phi.cwiseAbs().maxCoeff());
      }
    }
  }
}
