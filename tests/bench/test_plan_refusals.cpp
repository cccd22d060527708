// A plan's refusals (docs/campaign-plan.md): every bad field names its path and its allowed range,
// the cross-field rules, a missing field, a file's errors with its line, a parameters file relative
// to the plan, and the refused field beside the message for an editor to mark.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "nf/bench/campaign_plan.h"
#include "nf/bench/parameter_file.h"
#include "nf/core/units.h"
#include "plan_json.h"
#include "temp_dir.h"

namespace nf::bench {
namespace {

using nlohmann::json;
using testing::errorOf;
using testing::minimal;

std::string fieldOf(const json& doc) {
  try {
    campaignPlanFromJson(doc);
  } catch (const ConfigError& e) {
    return e.field();
  }
  return "(accepted)";
}

// --- the examples ---------------------------------------------------------------------------

struct Refusal {
  const char* pointer;  ///< JSON pointer to set
  json value;
  const char* message;
};

TEST(CampaignPlan, BadFieldsNameTheirPathAndAllowedRange) {
  const std::vector<Refusal> cases = {
      {"/azimuths_deg", {0, 60, 400}, "campaign.azimuths_deg[2]: 400 is outside [0, 360)"},
      {"/azimuths_deg", {360}, "campaign.azimuths_deg[0]: 360 is outside [0, 360)"},
      {"/azimuths_deg", {0, 60, 0}, "campaign.azimuths_deg[2]: 0 repeats campaign.azimuths_deg[0] (use repeats)"},
      {"/azimuths_deg",
       {0, 60, 60.0000001},
       "campaign.azimuths_deg[2]: 60.0000001 repeats campaign.azimuths_deg[1] (use repeats)"},
      {"/azimuths_deg", json::array(),
       "campaign.azimuths_deg: must be a non-empty list of numbers in [0, 360), got []"},
      {"/azimuths_deg", {"north"}, "campaign.azimuths_deg[0]: must be a number, got \"north\""},
      {"/repeats", 0, "campaign.repeats: 0 is outside [1, 1000]"},
      {"/mounting/lever_arm_m",
       {0.1, 0.0},
       "campaign.mounting.lever_arm_m: must be a list of 3 numbers (body x, y, z), got [0.1,0.0]"},
      {"/mounting/lever_arm_m", {0.1, 0.0, 1.5}, "campaign.mounting.lever_arm_m[2]: 1.5 is outside [-1, 1]"},
      {"/devices/simulation/misalignment_deg",
       {0.0, "x", 0.0},
       "campaign.devices.simulation.misalignment_deg[1]: must be a number, got \"x\""},
      {"/devices/simulation/lever_arm_m", 0.1,
       "campaign.devices.simulation.lever_arm_m: must be a list of 3 numbers (body x, y, z), got 0.1"},
      {"/devices/imu/profile", "", "campaign.devices.imu.profile: must not be empty"},
      {"/repeats", 2.5, "campaign.repeats: must be an integer, got 2.5"},
      {"/repeats", "5", "campaign.repeats: must be an integer in [1, 1000], got \"5\""},
      {"/version", 2, "campaign.version: 2 is outside [1, 1]"},
      {"/name", "", "campaign.name: length 0 is outside [1, 200]"},
      {"/algorithms",
       {"fixed", "gyrocompass"},
       "campaign.algorithms[1]: 'gyrocompass' is not one of fixed, two-position, continuous, continuous-ext"},
      {"/algorithms", {"fixed", "fixed"}, "campaign.algorithms[1]: 'fixed' is listed twice"},
      {"/bench/latitude_deg", 90, "campaign.bench.latitude_deg: 90 is outside [-89, 89]"},
      {"/bench/latitude_deg", "north", "campaign.bench.latitude_deg: must be a number, got \"north\""},
      {"/bench/reference", "gps", "campaign.bench.reference: 'gps' is not one of truth, surveyed, mean-of-trials"},
      {"/bench/tilt", {{"pitch_deg", 11}}, "campaign.bench.tilt.pitch_deg: 11 is outside [-10, 10]"},
      {"/bench/surveyed_heading_deg", 10,
       "campaign.bench.surveyed_heading_deg: only allowed with reference 'surveyed'"},
      {"/bench/colour", "red",
       "campaign.bench.colour: unknown field (known: latitude_deg, height_m, reference, surveyed_heading_deg, "
       "table_heading_deg, tilt)"},
      {"/durations/fine_s", 0.5, "campaign.durations.fine_s: 0.5 is outside [1, 86400]"},
      {"/durations/fine_s", 310,
       "campaign.two_position.flip_time_s: 300 + flip_duration_s 18 must end before durations.fine_s 310"},
      {"/rotation_rate_deg_s", 0.5,
       "campaign.rotation_rate_deg_s: 0.5 deg/s turns once in 720 s, longer than durations.fine_s 600 "
       "(continuous-ext needs at least one full turn)"},
      {"/order/mode", "random", "campaign.order.mode: 'random' is not one of interleaved, shuffled, sequential"},
      {"/order/seed", -1, "campaign.order.seed: must be an integer in [0, 18446744073709551615], got -1"},
      {"/max_attempts", 0, "campaign.max_attempts: 0 is outside [1, 100]"},
      {"/gates/noise_ratio_max", 0.5, "campaign.gates.noise_ratio_max: 0.5 is outside [1, 1000]"},
      {"/gates/max_tilt_deg", 0, "campaign.gates.max_tilt_deg: 0 is outside (0, 90]"},
      {"/limits/fixed",
       {{"pass_deg", 2}, {"marginal_deg", 1}},
       "campaign.limits.fixed.marginal_deg: 1 is below pass_deg 2"},
      {"/limits/kalman",
       {{"pass_deg", 2}},
       "campaign.limits.kalman: unknown field (known: fixed, two-position, continuous, continuous-ext)"},
      {"/converge_threshold_deg", 0, "campaign.converge_threshold_deg: 0 is outside (0, 180]"},
      {"/devices/turntable/kind", "stepper",
       "campaign.devices.turntable.kind: 'stepper' is not one of simulated, modbus"},
      // The simulated turntable's URL is where its server listens (docs/device-urls.md); the
      // driver-side forms are compared with the drivers in test_device_urls.cpp.
      {"/devices/turntable/url", "http://x:1",
       "campaign.devices.turntable.url: url 'http://x:1': unknown scheme (expected tcp://HOST[:PORT][?unit=N] or "
       "rtu:DEVICE[?baud=N&parity=N|E|O&data_bits=7|8&stop_bits=1|2&unit=N])"},
      {"/devices/turntable/url", "tcp://host:70000",
       "campaign.devices.turntable.url: url 'tcp://host:70000': port '70000' is not an integer in [0, 65535]"},
      {"/devices/turntable/url", "tcp://h:1?unit=248",
       "campaign.devices.turntable.url: url 'tcp://h:1?unit=248': unit '248' is not an integer in [1, 247] (expected "
       "tcp://HOST[:PORT][?unit=N] or rtu:DEVICE[?baud=N&parity=N|E|O&data_bits=7|8&stop_bits=1|2&unit=N])"},
      {"/devices/turntable/url", "rtu:/dev/ttyS0?parity=E",
       "campaign.devices.turntable.url: url 'rtu:/dev/ttyS0?parity=E': a simulated turntable listens on "
       "tcp://HOST:PORT "
       "only (expected tcp://HOST[:PORT][?unit=N] or "
       "rtu:DEVICE[?baud=N&parity=N|E|O&data_bits=7|8&stop_bits=1|2&unit=N])"},
      {"/devices/turntable/url", "tcp://h:1?speed=9600",
       "campaign.devices.turntable.url: url 'tcp://h:1?speed=9600': unknown query key 'speed' (known: unit) (expected "
       "tcp://HOST[:PORT][?unit=N] or rtu:DEVICE[?baud=N&parity=N|E|O&data_bits=7|8&stop_bits=1|2&unit=N])"},
      {"/devices/turntable/response_timeout_ms", 0,
       "campaign.devices.turntable.response_timeout_ms: 0 is outside [1, 60000]"},
      {"/devices/imu/interface", "can0", "campaign.devices.imu.interface: only for kind 'socketcan'"},
      {"/devices/imu/sample_rate_hz", 0, "campaign.devices.imu.sample_rate_hz: 0 is outside [1, 10000]"},
      {"/devices/simulation/speed", 0, "campaign.devices.simulation.speed: 0 is outside (0, 1000000]"},
      {"/devices/simulation/speed", "fast",
       "campaign.devices.simulation.speed: must be \"max\" or a number in (0, 1e6], got \"fast\""},
      {"/devices/simulation/parameters",
       {{"gyro", {{"arw_deg_rt_h", -1}}}},
       "campaign.devices.simulation.parameters: gyro.arw_deg_rt_h = -1 is out of range [0, 10]"},
      {"/devices/simulation/parameters",
       {{"site", {{"latitude_deg", 10}}}},
       "campaign.devices.simulation.parameters.site: not allowed here: set the site in campaign.bench"},
      {"/devices/simulation/parameters",
       {{"schedule", {{"duration_s", 10}}}},
       "campaign.devices.simulation.parameters.schedule: not allowed here: set the schedule in campaign.durations, "
       "two_position and rotation_rate_deg_s"},
      {"/azimuth", 0,
       "campaign.azimuth: unknown field (known: version, name, description, unit_under_test, operator, bench_id, "
       "bench, devices, mounting, units, azimuths_deg, repeats, "
       "algorithms, durations, two_position, rotation_rate_deg_s, order, max_attempts, gates, limits, "
       "converge_threshold_deg, publish_to)"},
  };
  for (const Refusal& c : cases) {
    json doc = minimal();
    doc[json::json_pointer(c.pointer)] = c.value;
    EXPECT_EQ(errorOf(doc), c.message) << c.pointer << " = " << c.value.dump();
  }
}

TEST(CampaignPlan, CrossFieldRefusals) {
  json doc = minimal();
  doc["bench"]["reference"] = "surveyed";
  EXPECT_EQ(errorOf(doc), "campaign.bench.surveyed_heading_deg: required with reference 'surveyed', in [0, 360)");

  doc = minimal();
  doc["devices"]["turntable"] = {{"kind", "modbus"}, {"url", "tcp://192.168.1.5:502"}};
  EXPECT_EQ(errorOf(doc), "campaign.devices.imu.kind: 'simulated' needs a simulated turntable too");
  doc["devices"]["imu"] = {{"kind", "socketcan"}, {"interface", "can0"}};
  EXPECT_EQ(errorOf(doc),
            "campaign.bench.reference: 'truth' needs simulated turntable and imu; use 'surveyed' or 'mean-of-trials'");
  doc["bench"]["reference"] = "mean-of-trials";
  EXPECT_EQ(errorOf(doc), "(accepted)");
  doc["devices"]["turntable"]["url"] = "tcp://192.168.1.5:0";
  EXPECT_EQ(errorOf(doc),
            "campaign.devices.turntable.url: url 'tcp://192.168.1.5:0': port '0' is not an integer in [1, 65535] (port "
            "0, a free port, is only for listening)");
  doc["devices"]["turntable"].erase("url");
  EXPECT_EQ(
      errorOf(doc),
      "campaign.devices.turntable.url: required for kind 'modbus' (tcp://HOST[:PORT] or rtu:DEVICE[?baud=N&...])");

  doc = minimal();
  doc["bench"]["reference"] = "mean-of-trials";
  doc["devices"]["imu"] = {{"kind", "socketcan"}};
  EXPECT_EQ(errorOf(doc), "campaign.devices.imu.interface: required for kind 'socketcan'");
  doc["devices"]["imu"] = {{"kind", "slcan"}, {"port", "/dev/ttyACM0"}, {"bitrate", 300000}};
  EXPECT_EQ(errorOf(doc),
            "campaign.devices.imu.bitrate: SLCAN bitrate 300000: not one of 10000, 20000, 50000, 100000, 125000, "
            "250000, 500000, 800000, 1000000");

  doc = minimal();
  doc["devices"]["simulation"] = {{"parameters_file", "p.json"}, {"parameters", json::object()}};
  EXPECT_EQ(errorOf(doc),
            "campaign.devices.simulation.parameters: give either parameters or parameters_file, not both");

  // Schedule checks apply only to the algorithms that use the schedule.
  doc = minimal();
  doc["durations"] = {{"fine_s", 60.0}};
  doc["algorithms"] = {"fixed", "continuous"};
  EXPECT_EQ(errorOf(doc), "(accepted)");
}

TEST(CampaignPlan, MissingRequiredFieldsAndWrongTopLevel) {
  EXPECT_EQ(errorOf(json{{"azimuths_deg", {0}}}), "campaign.name: required: a name of 1..200 characters");
  EXPECT_EQ(errorOf(json{{"name", "x"}}), "campaign.azimuths_deg: required: a list of 1..360 azimuths in [0, 360)");
  EXPECT_EQ(errorOf(json::array()), "campaign: must be an object, got []");
  EXPECT_EQ(errorOf(json{{"name", "x"}, {"azimuths_deg", {400}}}, "lab.json"),
            "lab.json: campaign.azimuths_deg[0]: 400 is outside [0, 360)");
}

TEST(CampaignPlan, FileErrorsNameTheFileAndLine) {
  testing::TempDir dir;
  const std::string bad = dir.write("bad.json", "{\n  \"name\": \"x\",\n  \"azimuths_deg\": [0,,]\n}\n");
  try {
    loadCampaignPlan(bad);
    FAIL() << "accepted invalid JSON";
  } catch (const ConfigError& e) {
    EXPECT_EQ(std::string(e.what()), bad + ":3:22: invalid JSON (in azimuths_deg[1])");
  }
  EXPECT_THROW(loadCampaignPlan(dir.write("x", "") + ".missing"), ConfigError);
}

// --- parameters ------------------------------------------------------------------------------

TEST(CampaignPlan, ParametersFileIsRelativeToThePlanAndCheckedOnLoad) {
  testing::TempDir dir;
  dir.write("params.json", R"({"gyro": {"arw_deg_rt_h": 0.02}, "site": {"latitude_deg": 10},
                               "schedule": {"duration_s": 400, "filter_dt_s": 0.02}})");
  json doc = minimal();
  doc["bench"] = {{"latitude_deg", 45.0}, {"height_m", 100.0}};
  doc["devices"]["simulation"] = {{"parameters_file", "params.json"}};
  doc["rotation_rate_deg_s"] = 5.0;
  const std::string plan_path = dir.write("plan.json", doc.dump());
  const CampaignPlan plan = loadCampaignPlan(plan_path);
  const est::Parameters p = planParameters(plan, std::filesystem::path(plan_path).parent_path().string());
  EXPECT_DOUBLE_EQ(p.imu.gyro.arw, 0.02 * units::kDegPerRootHour);  // from the file
  EXPECT_DOUBLE_EQ(p.site.latitude, 45.0 * units::kRadPerDeg);      // bench wins over the file
  EXPECT_EQ(p.site.height, 100.0);
  EXPECT_EQ(p.schedule.duration, 600.0);  // durations.fine_s wins
  EXPECT_EQ(p.schedule.filter_dt, 0.02);  // not a plan field: kept
  EXPECT_DOUBLE_EQ(p.schedule.rotation_rate, 5.0 * units::kRadPerDeg);
  EXPECT_EQ(p.schedule.flip_time, 300.0);
  EXPECT_EQ(p.schedule.flip_duration, 18.0);

  dir.write("params.json", R"({"gyro": {"arw_deg_rt_h": -1}})");
  try {
    loadCampaignPlan(plan_path);
    FAIL() << "accepted a bad parameter file";
  } catch (const ConfigError& e) {
    const std::string msg = e.what();
    EXPECT_EQ(msg.rfind(plan_path + ": campaign.devices.simulation.parameters_file: ", 0), 0u) << msg;
    EXPECT_NE(msg.find("gyro.arw_deg_rt_h = -1 is out of range [0, 10]"), std::string::npos) << msg;
  }
}

TEST(CampaignPlan, TheRefusedFieldRidesBesideTheMessage) {
  json doc = minimal();
  doc["azimuths_deg"] = {0, 60, 400};
  EXPECT_EQ(fieldOf(doc), "campaign.azimuths_deg[2]");
  doc = minimal();
  doc["durations"]["fine_s"] = -1.0;
  EXPECT_EQ(fieldOf(doc), "campaign.durations.fine_s");
  // A field of the embedded parameter document: the message names the document, the field is the
  // one inside it.
  doc = minimal();
  doc["devices"]["simulation"]["parameters"] = {{"gyro", {{"arw_deg_rt_h", -1.0}}}};
  EXPECT_EQ(fieldOf(doc), "campaign.devices.simulation.parameters.gyro.arw_deg_rt_h");
  EXPECT_EQ(errorOf(doc).rfind("campaign.devices.simulation.parameters: gyro.arw_deg_rt_h = -1 is out of range", 0), 0U)
      << errorOf(doc);
  // Not about one field: a file that does not parse.
  testing::TempDir dir;
  try {
    loadCampaignPlan(dir.write("bad.json", "{ \"name\": "));
    ADD_FAILURE() << "accepted";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "") << e.what();
  }
}

TEST(CampaignPlan, InlineParametersOrReferenceSet) {
  json doc = minimal();
  EXPECT_EQ(planParameters(campaignPlanFromJson(doc)).imu.gyro.arw, est::Parameters::reference().imu.gyro.arw);
  doc["devices"]["simulation"]["parameters"] = {{"gyro", {{"bias_sigma_deg_h", 0.5}}}};
  EXPECT_DOUBLE_EQ(planParameters(campaignPlanFromJson(doc)).imu.gyro.bias_sigma, 0.5 * units::kDegPerHour);
}

// --- trial order -----------------------------------------------------------------------------

}  // namespace
}  // namespace nf::bench
