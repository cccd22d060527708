// The Allan analysis the CLI and the Allan tab share (bench/allan_analysis.h): the unit a header
// names, the record read, the spike words, and the terms in datasheet units against conversions
// written out here from the definitions (1 deg = π/180 rad, 1 h = 3600 s), not from units.h.
#include <cmath>
#include <fstream>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "nf/bench/allan_analysis.h"
#include "nf/bench/rate_file.h"

using namespace nf::bench;
namespace allan = nf::est::allan;

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;  // rad

std::string write(const std::string& name, const std::string& text) {
  const std::string path = testing::TempDir() + "/" + name;
  std::ofstream(path, std::ios::binary) << text;
  return path;
}

allan::Term resolvedTerm(double value) {
  allan::Term t;
  t.fitted = true;
  t.resolved = true;
  t.value = value;
  t.lo = 0.5 * value;
  t.hi = 2.0 * value;
  return t;
}

const DatasheetTerm* find(const std::vector<DatasheetTerm>& terms, const std::string& key) {
  for (const DatasheetTerm& t : terms)
    if (key == t.key) return &t;
  return nullptr;
}

}  // namespace

TEST(AllanAnalysis, HeaderNamesTheUnitOrNone) {
  EXPECT_EQ(rateUnitFromHeader("rate_deg_h", false), RateUnit::kDegPerHour);
  EXPECT_EQ(rateUnitFromHeader("gyro_x [deg/s]", false), RateUnit::kDegPerSecond);
  EXPECT_EQ(rateUnitFromHeader("WZ_RAD_S", false), RateUnit::kRadPerSecond);
  EXPECT_EQ(rateUnitFromHeader("gyro dph", false), RateUnit::kDegPerHour);
  // An increment per sample is an angle: the rate is per second once multiplied by the rate.
  EXPECT_EQ(rateUnitFromHeader("dtheta_x_rad", true), RateUnit::kRadPerSecond);
  EXPECT_EQ(rateUnitFromHeader("dangle_deg", true), RateUnit::kDegPerSecond);
  EXPECT_EQ(rateUnitFromHeader("dtheta_x_rad", false), std::nullopt);
  // A suffix counts only as a whole word: "gradeg_h" is no "deg_h".
  EXPECT_EQ(rateUnitFromHeader("gradeg_h", false), std::nullopt);
  EXPECT_EQ(rateUnitFromHeader("", false), std::nullopt);
}

TEST(AllanAnalysis, IncrementsBecomeRatesAndAShortRecordIsRefusedByName) {
  const std::string path = write("increments.csv", [] {
    std::string s = "dtheta_rad\n";
    for (int i = 0; i < 20; ++i) s += std::to_string(0.001 * i) + "\n";
    return s;
  }());
  RateRecordSource source;
  source.path = path;
  source.increments = true;
  const std::vector<double> rate = readRateRecord(source, 50.0);
  ASSERT_EQ(rate.size(), 20u);
  EXPECT_DOUBLE_EQ(rate[3], 0.003 * 50.0);
  const std::string short_path = write("short.csv", "rate_deg_h\n1\n2\n3\n");
  try {
    readRateRecord({short_path}, 10.0);
    FAIL() << "a 3-sample record was accepted";
  } catch (const RateFileError& e) {
    EXPECT_EQ(std::string(e.what()).rfind(short_path + ": 3 samples; at least 18", 0), 0u) << e.what();
  }
}

TEST(AllanAnalysis, SpikesAreCountedAndSaidOrReplaced) {
  std::mt19937_64 rng(3);
  std::normal_distribution<double> g(0.0, 1.0);
  std::vector<double> rate(4000);
  for (double& v : rate) v = g(rng);
  rate[100] = rate[2000] = rate[3000] = 1000.0;  // 1000σ: spikes whatever the block median
  std::vector<double> counted = rate;
  AllanCurveOptions options;
  const AllanCurve a = allanCurve(counted, 10.0, options);
  EXPECT_EQ(a.spikes.count, 3);
  EXPECT_EQ(counted, rate);  // counted, not replaced
  EXPECT_EQ(spikeWarning(a, "g.csv"),
            "g.csv: 3 samples beyond 10 robust sigma (spikes; they inflate the ARW); --despike 10 replaces them");
  options.despike_k_sigma = 8.0;
  std::vector<double> replaced = rate;
  const AllanCurve b = allanCurve(replaced, 10.0, options);
  EXPECT_EQ(spikeWarning(b, "g.csv"), "g.csv: 3 samples beyond 8 robust sigma replaced by their block median");
  EXPECT_LT(std::abs(replaced[2000]), 10.0);
  // Replacing the spikes is what lowers the short-τ deviation: 3 × 1000² over 4000 samples of σ 1.
  EXPECT_LT(b.points.front().deviation, 0.5 * a.points.front().deviation);
  std::vector<double> clean(4000);
  for (double& v : clean) v = g(rng);
  EXPECT_EQ(spikeWarning(allanCurve(clean, 10.0, {}), "g.csv"), "");
}

TEST(AllanAnalysis, TermsInDatasheetUnitsFromAnyRateUnit) {
  allan::ModelFit model;
  model.fit.quantization = resolvedTerm(2e-6);
  model.fit.white_rate = resolvedTerm(3e-6);
  model.fit.bias_instability = resolvedTerm(4e-6);
  model.fit.rate_random_walk = resolvedTerm(5e-8);
  model.fit.rate_ramp.fitted = true;
  model.fit.rate_ramp.resolved = false;
  model.fit.rate_ramp.hi = 1e-9;
  // markov terms not fitted: not listed
  {
    // The fit in rad/s: Q in rad, N in rad/√s, B in rad/s, K in rad/s/√s, R in rad/s².
    const std::vector<DatasheetTerm> t = datasheetTerms(model, RateUnit::kRadPerSecond);
    ASSERT_EQ(t.size(), 5u);
    EXPECT_STREQ(t[0].key, "quantization");
    EXPECT_STREQ(t[4].key, "rate_ramp");
    EXPECT_EQ(find(t, "markov_sigma"), nullptr);
    const double rel = 1e-14;
    EXPECT_NEAR(find(t, "quantization")->value, 2e-6 / kDeg, rel * 2e-6 / kDeg);
    EXPECT_NEAR(find(t, "arw")->value, 3e-6 / kDeg * 60.0, rel * 3e-6 / kDeg * 60.0);
    EXPECT_NEAR(find(t, "arw")->hi, 6e-6 / kDeg * 60.0, rel * 6e-6 / kDeg * 60.0);
    EXPECT_NEAR(find(t, "bias_instability")->value, 4e-6 / kDeg * 3600.0, rel * 4e-6 / kDeg * 3600.0);
    EXPECT_NEAR(find(t, "rrw")->value, 5e-8 / kDeg * 3600.0 * 60.0, rel * 5e-8 / kDeg * 3600.0 * 60.0);
    EXPECT_NEAR(find(t, "rate_ramp")->hi, 1e-9 / kDeg * 3600.0 * 3600.0, rel * 1e-9 / kDeg * 3600.0 * 3600.0);
    EXPECT_FALSE(find(t, "rate_ramp")->resolved);
    EXPECT_STREQ(termStatusText(*find(t, "rate_ramp")), "not resolved");
    EXPECT_STREQ(termStatusText(*find(t, "arw")), "");
    EXPECT_STREQ(find(t, "arw")->unit, "deg/sqrt(h)");
  }
  {
    // The same numbers in deg/h (the tab's curves): N in (deg/h)·√s is 1/60 deg/√h, Q in
    // (deg/h)·s is 1/3600 deg, shown as 1 arcsec.
    model.record_too_short = true;
    const std::vector<DatasheetTerm> t = datasheetTerms(model, RateUnit::kDegPerHour);
    EXPECT_NEAR(find(t, "arw")->value, 3e-6 / 60.0, 1e-14 * 3e-6 / 60.0);
    EXPECT_NEAR(find(t, "quantization")->value, 2e-6 / 3600.0, 1e-14 * 2e-6 / 3600.0);
    EXPECT_STREQ(find(t, "quantization")->shown_unit, "arcsec");
    EXPECT_NEAR(find(t, "quantization")->value * find(t, "quantization")->shown_per_unit, 2e-6, 1e-14 * 2e-6);
    // A record too short for a minimum: the RRW says so, whatever its fit gave.
    EXPECT_TRUE(find(t, "rrw")->record_too_short);
    EXPECT_FALSE(find(t, "arw")->record_too_short);
    EXPECT_STREQ(termStatusText(*find(t, "rrw")), "record too short");
    AllanFit fit{model, {}};
    fit.readings.tau_min = 42.0;
    MeasuredGyroTerms measured;
    std::string why;
    ASSERT_TRUE(measuredGyroTerms(fit, RateUnit::kDegPerHour, measured, why)) << why;
    EXPECT_EQ(measured.arw_deg_rt_h, find(t, "arw")->value);
    EXPECT_EQ(measured.rrw_deg_h_rt_h, 0.0);  // too short: not measured
    EXPECT_EQ(measured.curve_minimum_tau_s, 42.0);
    fit.model.fit.white_rate.resolved = false;
    EXPECT_FALSE(measuredGyroTerms(fit, RateUnit::kDegPerHour, measured, why));
    EXPECT_NE(why.find("angle random walk"), std::string::npos) << why;
  }
}

TEST(AllanAnalysis, ANonFiniteCurveOrTermIsRefusedNamingTheInput) {
  AllanCurve curve;
  allan::Point p;
  p.tau = 0.5;
  p.deviation = 1.0;
  p.lo = 0.5;
  p.hi = std::nan("");
  curve.points.push_back(p);
  try {
    requireFiniteCurve(curve, "big.csv");
    FAIL() << "a NaN bound passed";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()).rfind("big.csv: the upper bound of the Allan deviation at tau = 0.5 s", 0), 0u)
        << e.what();
  }
  DatasheetTerm t{"arw", "angle random walk N", "deg/sqrt(h)", "deg/√h", 1.0};
  t.value = 1.0;
  t.hi = INFINITY;  // unbounded above: allowed
  EXPECT_NO_THROW(requireFiniteTerms({t}, "big.csv"));
  t.lo = std::nan("");
  EXPECT_THROW(requireFiniteTerms({t}, "big.csv"), std::runtime_error);
}

// Every condition a fit warns of has one line in the operator's words: what the curve shows and
// what follows for the terms, without the fit's own vocabulary (tau =, chi-square, the keys); a
// clean fit has none.
TEST(AllanAnalysis, EveryFitWarningHasItsOwnOperatorLine) {
  allan::ModelFit clean;
  EXPECT_TRUE(allanFitNotes(clean).empty());

  allan::ModelFit model;
  model.fit.bias_instability = resolvedTerm(1e-6);
  model.fit.bias_instability.resolved = false;
  model.first = 2;
  model.misfit = true;
  model.demoted = {"bias_instability"};
  model.record_too_short = true;
  model.tau_hi = 12.5;
  model.value_outside_interval = {"rrw", "markov_sigma", "markov_tau"};
  model.fit.rate_random_walk = resolvedTerm(1e-7);  // a value outside its interval is a resolved term's
  model.fit.markov_sigma = resolvedTerm(1e-6);
  model.fit.markov_tau = resolvedTerm(30.0);
  model.markov_not_ruled_out = true;
  model.zero_bound = {"bias_instability"};
  const std::vector<std::string> notes = allanFitNotes(model);
  ASSERT_EQ(notes.size(), 8u);
  EXPECT_NE(notes[0].find("2 shortest averaging times"), std::string::npos) << notes[0];
  EXPECT_NE(notes[1].find("does not follow this curve"), std::string::npos) << notes[1];
  EXPECT_NE(notes[2].find("bias instability B"), std::string::npos) << notes[2];
  EXPECT_NE(notes[3].find("rate random walk K of the drawn model lies outside its range"), std::string::npos)
      << notes[3];
  EXPECT_NE(notes[3].find("bias instability's floor"), std::string::npos) << notes[3];
  // One bump's σ and τ share a line.
  EXPECT_NE(notes[4].find("Gauss-Markov σ and Gauss-Markov τ of the drawn model lie outside their ranges"),
            std::string::npos)
      << notes[4];
  EXPECT_NE(notes[4].find("bump from the bias instability's floor"), std::string::npos) << notes[4];
  EXPECT_NE(notes[5].find("bump may hide between the floor and the rise"), std::string::npos) << notes[5];
  EXPECT_NE(notes[6].find("bias instability B has an upper limit of 0"), std::string::npos) << notes[6];
  EXPECT_NE(notes[6].find("does not show there is none"), std::string::npos) << notes[6];
  EXPECT_NE(notes[7].find("too short to show the rate random walk"), std::string::npos) << notes[7];
  EXPECT_NE(notes[7].find("still falls at 12.5 s)"), std::string::npos) << notes[7];
  for (const std::string& n : notes) {
    for (const char* developer : {"tau =", "chi-square", "bias_instability", "rrw", "misfit:", "dof"}) {
      EXPECT_EQ(n.find(developer), std::string::npos) << developer << " in: " << n;
    }
  }
  model.first = 1;
  model.misfit = false;
  model.demoted.clear();
  model.record_too_short = false;
  model.value_outside_interval.clear();
  model.markov_not_ruled_out = false;
  model.zero_bound.clear();
  ASSERT_EQ(allanFitNotes(model).size(), 1u);
  EXPECT_NE(allanFitNotes(model)[0].find("The 1 shortest averaging time is left out"), std::string::npos);
}
