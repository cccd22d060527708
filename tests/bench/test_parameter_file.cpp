#include <cstdio>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "nf/bench/parameter_file.h"
#include "nf/core/units.h"

using nf::bench::ConfigError;
using nf::bench::parametersFromJson;
using nlohmann::json;

namespace {
std::string errorOf(const json& doc) {
  try {
    parametersFromJson(doc, "p.json");
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}
std::string fieldOf(const json& doc) {
  try {
    parametersFromJson(doc, "p.json");
  } catch (const ConfigError& e) {
    return e.field();
  }
  return "(accepted)";
}
}  // namespace

TEST(ParameterFile, EmptyDocumentIsTheReferenceSet) {
  const auto p = parametersFromJson(json::object());
  const auto r = nf::est::Parameters::reference();
  EXPECT_EQ(p.imu.gyro.arw, r.imu.gyro.arw);
  EXPECT_EQ(p.schedule.rotation_rate, r.schedule.rotation_rate);
  EXPECT_NEAR(r.imu.gyro.arw, 2.327e-6, 1e-9);  // Table 1R SI column
  EXPECT_NEAR(r.imu.gyro.rrw, 6.464e-8, 1e-11);
  EXPECT_NEAR(r.imu.gyro.markovDrivingPsd(), 7.835e-15, 1e-18);
}

TEST(ParameterFile, LabUnitsConvertToSi) {
  const auto p = parametersFromJson(json::parse(R"({"gyro": {"arw_deg_rt_h": 0.02}, "site": {"latitude_deg": 45}})"));
  EXPECT_NEAR(p.imu.gyro.arw, 0.02 * nf::units::kDegPerRootHour, 1e-18);
  EXPECT_NEAR(p.site.latitude, nf::units::kPi / 4, 1e-15);
}

TEST(ParameterFile, RoundTripKeepsEveryValue) {
  auto p = nf::est::Parameters::reference();
  p.imu.gyro.rrw *= 3.0;
  p.schedule.flip_time = 250;
  const auto doc = nf::bench::parametersToJson(p);
  const auto back = parametersFromJson(doc);
  EXPECT_NEAR(back.imu.gyro.rrw, p.imu.gyro.rrw, 1e-20);
  EXPECT_EQ(back.schedule.flip_time, 250);
  EXPECT_EQ(nf::bench::parametersToJson(back), doc);
}

TEST(ParameterFile, BadFieldsAreNamedWithTheirRange) {
  EXPECT_EQ(errorOf(json::parse(R"({"gyro": {"arw_deg_rt_h": -1}})")),
            "p.json: gyro.arw_deg_rt_h = -1 is out of range [0, 10]");
  EXPECT_EQ(errorOf(json::parse(R"({"gyro": {"markov_tau_s": 0}})")),
            "p.json: gyro.markov_tau_s = 0 is out of range (0, 1e+06]");
  EXPECT_NE(errorOf(json::parse(R"({"gyro": {"arw": 1}})")).find("unknown field 'gyro.arw'"), std::string::npos);
  EXPECT_NE(errorOf(json::parse(R"({"gyros": {}})")).find("unknown section 'gyros'"), std::string::npos);
  EXPECT_EQ(errorOf(json::parse(R"({"site": {"latitude_deg": "north"}})")),
            "p.json: site.latitude_deg must be a number, got \"north\"");
  EXPECT_NE(errorOf(json::parse(R"({"schedule": {"flip_time_s": 590}})")).find("flip_time_s"), std::string::npos);
}

TEST(ParameterFile, TheRefusedFieldRidesBesideTheMessage) {
  EXPECT_EQ(fieldOf(json::parse(R"({"gyro": {"arw_deg_rt_h": -1}})")), "gyro.arw_deg_rt_h");
  EXPECT_EQ(fieldOf(json::parse(R"({"gyro": {"arw": 1}})")), "gyro.arw");
  EXPECT_EQ(fieldOf(json::parse(R"({"gyros": {}})")), "gyros");
  EXPECT_EQ(fieldOf(json::parse(R"({"site": 3})")), "site");
  EXPECT_EQ(fieldOf(json::parse(R"({"site": {"latitude_deg": "north"}})")), "site.latitude_deg");
  EXPECT_EQ(fieldOf(json::parse(R"({"schedule": {"flip_time_s": 590}})")), "schedule.flip_time_s");
  EXPECT_EQ(fieldOf(json::array()), "");
}

TEST(ParameterFile, InvalidJsonNamesTheLine) {
  const std::string path = testing::TempDir() + "/bad_params.json";
  {
    std::ofstream out(path);
    out << "{\n  \"gyro\": {\n    \"arw_deg_rt_h\": 0.01,\n  }\n}\n";
  }
  try {
    nf::bench::loadParameterFile(path);
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_EQ(std::string(e.what()), path + ":4:3: invalid JSON (in gyro.arw_deg_rt_h)");
  }
  std::remove(path.c_str());
  EXPECT_THROW(nf::bench::loadParameterFile(path), ConfigError);
}

// The shipped example is the reference set, field for field (it documents the defaults).
TEST(ParameterFile, ShippedReferenceExampleEqualsTheBuiltInDefaults) {
  const auto from_file = nf::bench::loadParameterFile(std::string(NF_EXAMPLES_DIR) + "/reference-params.json");
  const json expected = nf::bench::parametersToJson(nf::est::Parameters::reference());
  const json got = nf::bench::parametersToJson(from_file);
  for (auto& [section, fields] : expected.items()) {
    for (auto& [name, value] : fields.items()) {
      EXPECT_NEAR(got[section][name].get<double>(), value.get<double>(), 1e-12 * std::abs(value.get<double>()))
          << section << "." << name;
    }
  }
}

// The fine filter's heading prior is the coarse alignment's prediction unless a file names one:
// then it is that value, marked as given, and only then written back.
TEST(ParameterFile, AHeadingPriorCountsOnlyWhenGiven) {
  const auto none = parametersFromJson(json::object());
  EXPECT_TRUE(none.tuning.heading_prior_from_coarse);
  EXPECT_FALSE(nf::bench::parametersToJson(none)["filter"].contains("init_heading_sigma_deg"));
  const auto given = parametersFromJson(json::parse(R"({"filter": {"init_heading_sigma_deg": 5}})"));
  EXPECT_FALSE(given.tuning.heading_prior_from_coarse);
  EXPECT_NEAR(given.tuning.init_heading_sigma, 5.0 * nf::units::kRadPerDeg, 1e-15);
  const json doc = nf::bench::parametersToJson(given);
  EXPECT_EQ(doc["filter"]["init_heading_sigma_deg"].get<double>(), 5.0);
  EXPECT_FALSE(parametersFromJson(doc).tuning.heading_prior_from_coarse);
  EXPECT_EQ(errorOf(json::parse(R"({"filter": {"init_heading_sigma_deg": 0}})")),
            "p.json: filter.init_heading_sigma_deg = 0 is out of range (0, 180]");
}
