// Every campaign-plan field does something (docs/campaign-plan.md "Every field has an effect"):
// a field that is parsed, documented and round-tripped but read by nothing is worse than none, since
// the operator believes it was applied. The test walks every leaf of the plan as the writer emits
// it, so a field added later is covered without anyone remembering this file: it changes the leaf
// to another valid value and requires that what a trial runs with changes — the trial list, the
// trial's settings and filter parameters, the simulated rig it runs on, the turntable's register
// map, or the verdict limits. Fields that act elsewhere (the devices' kinds, the retry loop, the
// campaign's provenance) are listed with the test that shows their effect; a leaf in neither
// class fails.
#include <gtest/gtest.h>

#include <fstream>
#include <iterator>
#include <map>
#include <string>
#include <vector>

#include "nf/bench/campaign_plan.h"
#include "nf/bench/campaign_runner.h"
#include "nf/bench/device_session.h"
#include "nf/bench/lab_link_pg.h"
#include "nf/bench/parameter_file.h"
#include "nf/bench/trial_procedure.h"
#include "nf/hal/modbus/register_profile.h"

namespace nf::bench {
namespace {

using nlohmann::json;

// Every optional field present with a value other than its default, so that no leaf is hidden by
// the writer's "omit when default" rule. publish_to is checked through the programs' lab link
// (nf/bench/lab_link.h).
json fullPlan() {
  setLabLink(postgresLabLink());
  return json::parse(R"({
    "name": "audit",
    "description": "every field present",
    "unit_under_test": {"model": "FOG-IMU 3000", "serial": "SN-17"},
    "operator": "A. Operator",
    "bench_id": "bench-3",
    "bench": {"latitude_deg": 40.0, "height_m": 120.0, "reference": "truth", "table_heading_deg": 30.0,
              "tilt": {"pitch_deg": 0.2, "roll_deg": -0.1}},
    "devices": {
      "turntable": {"kind": "simulated", "move_timeout_s": 90.0},
      "imu": {"kind": "simulated", "sample_rate_hz": 100.0, "read_timeout_s": 3.0, "warmup_s": 20.0},
      "simulation": {"seed": 7, "speed": 4.0, "lever_arm_m": [0.1, -0.02, 0.05], "misalignment_deg": [0.01, -0.02, 0.03]}
    },
    "mounting": {"lever_arm_m": [0.09, -0.01, 0.04], "misalignment_deg": [0.02, 0.01, -0.01]},
    "azimuths_deg": [0.0, 90.0],
    "repeats": 2,
    "algorithms": ["fixed", "two-position", "continuous"],
    "durations": {"settle_s": 2.0, "coarse_s": 10.0, "fine_s": 60.0},
    "two_position": {"flip_time_s": 30.0, "flip_duration_s": 9.0},
    "rotation_rate_deg_s": 10.0,
    "order": {"mode": "shuffled", "seed": 3},
    "max_attempts": 2,
    "gates": {"max_tilt_deg": 0.5, "noise_ratio_max": 2.0, "max_missing_samples": 10, "max_timing_share": 0.25},
    "limits": {"fixed": {"pass_deg": 3.0, "marginal_deg": 5.0},
               "two-position": {"pass_deg": 3.0, "marginal_deg": 5.0},
               "continuous": {"pass_deg": 1.0, "marginal_deg": 2.0},
               "continuous-ext": {"pass_deg": 1.0, "marginal_deg": 2.0}},
    "converge_threshold_deg": 0.5,
    "publish_to": "postgresql://bench-3@labserver/nfbench_lab"
  })");
}

// Fields whose effect is outside what this file can fingerprint: why, and the test that shows the
// effect ("file: Suite.Name", checked below to exist) or, where none does yet, an empty string.
// Keys are JSON pointers; a key ending in "/" covers the subtree.
struct Elsewhere {
  const char* why;
  const char* shown_by;
};
const std::map<std::string, Elsewhere>& actsElsewhere() {
  static const std::map<std::string, Elsewhere> table{
      {"/version", {"the format version; only 1 exists, and the reader refuses another", ""}},
      {"/name", {"provenance: campaigns.name, printed in every report", ""}},
      {"/description",
       {"provenance: stored with the campaign",
        "tests/database/test_store.cpp: Store.ReopenKeepsCampaignProvenanceAndDevices"}},
      {"/unit_under_test/",
       {"provenance: campaigns.uut_model / uut_serial, in every report's header",
        "tests/bench/test_report.cpp: Report.EveryFormatNamesTheUnitUnderTestAndTheOperator"}},
      {"/operator",
       {"provenance: campaigns.operator_name, in every report's header",
        "tests/bench/test_report.cpp: Report.EveryFormatNamesTheUnitUnderTestAndTheOperator"}},
      {"/bench/reference",
       {"what a trial is scored against: truth, surveyed, or the mean of trials",
        "tests/bench/test_campaign_runner.cpp: "
        "ScoreTrials.MeanOfTrialsIsTheInverseVarianceWeightedMeanOfTheTableZeroEstimates"}},
      {"/devices/turntable/kind",
       {"which turntable is opened",
        "tests/bench/test_device_session.cpp: DeviceSession.RealDevicesAreRefusedWhenOnlyOneSideIsSimulated"}},
      {"/devices/imu/kind",
       {"which IMU is opened",
        "tests/bench/test_device_session.cpp: DeviceSession.RealDevicesAreRefusedWhenOnlyOneSideIsSimulated"}},
      {"/max_attempts",
       {"retries of a failed trial",
        "tests/bench/test_campaign_runner.cpp: CampaignRunner.AFailedGateIsRetriedAndCounted"}},
      // The turntable driver's options: what the device factory opens the table with.
      {"/devices/turntable/profile",
       {"the table's register map (a file; the audit has no second one to switch to)",
        "tests/bench/test_device_factory.cpp: "
        "DeviceFactory.TheTrialUseWritesThePlansWatchdogAndTheOthersKeepTheProfiles"}},
      {"/devices/turntable/response_timeout_ms", {"the Modbus reply timeout the factory gives the driver", ""}},
      {"/bench_id",
       {"provenance: campaigns.bench_id, the lab store's row-level-security key",
        "tests/database/pg/test_lab_publish_to.cpp: "
        "LabPublishTo.WithTheServerDownTheCampaignCompletesAndNfbenchPublishCompletesItLater"}},
      {"/publish_to",
       {"where the runner's background publisher copies each stored trial (the lab store)",
        "tests/database/pg/test_lab_publish_to.cpp: "
        "LabPublishTo.ASimulatedCampaignLandsEveryTrialOnceAndTheLabReportEqualsTheBenchs"}},
  };
  return table;
}

bool isListedElsewhere(const std::string& pointer) {
  for (const auto& [key, entry] : actsElsewhere()) {
    if (key.back() == '/' ? pointer.rfind(key, 0) == 0 : pointer == key) return true;
  }
  return false;
}

// What the runner hands a trial, and how it judges the result: the fingerprint of a plan's effect.
json fingerprint(const CampaignPlan& plan) {
  const est::Parameters params = planParameters(plan);
  json trials = json::array();
  for (const TrialSpec& spec : planTrials(plan)) {
    const TrialSettings s = trialSettings(plan, params, spec);
    // The world of the trial's first two attempts (a retry is its own draw).
    json rigs = json::array();
    for (int attempt = 1; attempt <= 2; ++attempt) {
      const SimulatedRigConfig r = simulatedRigConfig(plan, params, spec, attempt);
      rigs.push_back({{"sample_rate_hz", r.sample_rate_hz},
                      {"table_heading_deg", r.table_heading_deg},
                      {"tilt_pitch_deg", r.tilt_pitch_deg},
                      {"tilt_roll_deg", r.tilt_roll_deg},
                      {"seed", r.seed},
                      {"speed", r.speed},
                      {"listen", r.listen_host + ":" + std::to_string(r.listen_port)},
                      {"lever_arm_m", r.lever_arm_m},
                      {"misalignment_deg", r.misalignment_deg},
                      {"site", {r.site.latitude, r.site.height}}});
    }
    trials.push_back(
        {{"rigs", rigs},
         {"index", spec.index},
         {"azimuth_deg", spec.azimuth_deg},
         {"algorithm", std::string(est::algorithmName(spec.algorithm))},
         {"repeat", spec.repeat},
         {"azimuth", s.azimuth},
         {"settle_s", s.settle_s},
         {"coarse_s", s.coarse_s},
         {"fine_s", s.fine_s},
         {"flip_time_s", s.flip_time_s},
         {"flip_duration_s", s.flip_duration_s},
         {"rotation_rate", s.rotation_rate},
         {"params", parametersToJson(s.params)},
         // The parameter file has no mounting; the filter gets it from the plan.
         {"mounting",
          {std::vector<double>(s.params.mounting.lever_arm.data(), s.params.mounting.lever_arm.data() + 3),
           std::vector<double>(s.params.mounting.misalignment.data(), s.params.mounting.misalignment.data() + 3)}},
         {"max_tilt", s.max_tilt},
         {"noise_ratio_max", s.noise_ratio_max},
         {"max_missing_samples", s.max_missing_samples},
         {"max_timing_share", s.max_timing_share},
         {"converge_threshold", s.converge_threshold},
         {"motion_timeout_s", s.motion_timeout_s},
         {"imu_timeout_s", s.imu_timeout_s},
         {"imu_warmup_s", s.imu_warmup_s}});
  }
  // The verdict of every error on a fine grid, per algorithm: a limit that moves changes one.
  json verdicts = json::object();
  for (const auto& [algorithm, limits] : plan.limits) {
    std::string v;
    for (int i = 0; i <= 2000; ++i) v += std::string(verdictName(judge(limits, i * 0.005)))[0];
    verdicts[std::string(est::algorithmName(algorithm))] = v;
  }
  const auto profile = loadRegisterProfile(plan.devices.turntable, TurntableUse::kTrial);
  return {
      {"trials", trials},
      {"verdicts", verdicts},
      {"register_profile",
       {{"watchdog_timeout_ms", profile->watchdog_timeout_ms}, {"heartbeat_period_ms", profile->heartbeat_period_ms}}}};
}

void collectLeaves(const json& node, const std::string& pointer, std::vector<std::string>& out) {
  if (node.is_object()) {
    for (auto it = node.begin(); it != node.end(); ++it) collectLeaves(it.value(), pointer + "/" + it.key(), out);
  } else if (node.is_array()) {
    for (std::size_t i = 0; i < node.size(); ++i) collectLeaves(node[i], pointer + "/" + std::to_string(i), out);
  } else {
    out.push_back(pointer);
  }
}

// Other values a leaf may take, tried in order until the plan accepts one.
std::vector<json> alternatives(const std::string& pointer, const json& value) {
  static const std::map<std::string, std::vector<json>> strings{
      {"/order/mode", {"interleaved", "sequential"}},
      {"/devices/turntable/url", {"tcp://127.0.0.1:15020"}},
      {"/bench/reference", {"mean-of-trials"}},
      // The plan refuses a repeated algorithm: swap in the one it leaves out.
      {"/algorithms/0", {"continuous-ext"}},
      {"/algorithms/1", {"continuous-ext"}},
      {"/algorithms/2", {"continuous-ext"}},
  };
  if (auto it = strings.find(pointer); it != strings.end()) return it->second;
  if (value.is_boolean()) return {!value.get<bool>()};
  if (value.is_string()) return {value.get<std::string>() + "-changed"};
  if (value.is_number_integer() || value.is_number_unsigned()) {
    const long long v = value.get<long long>();
    return {v + 1, v - 1, v * 2, v + 100};
  }
  if (value.is_number()) {
    const double v = value.get<double>();
    return {v * 1.5 + 0.25, v * 0.5, v + 1.0, v - 1.0};
  }
  return {};
}

TEST(PlanFieldEffects, EveryFieldChangesWhatTheTrialRunsWithOrIsListedWithItsEffect) {
  const json base_doc = campaignPlanToJson(campaignPlanFromJson(fullPlan(), "audit.json"));
  const json base_print = fingerprint(campaignPlanFromJson(base_doc, "audit.json"));
  std::vector<std::string> leaves;
  collectLeaves(base_doc, "", leaves);
  ASSERT_GT(leaves.size(), 40u) << "the full plan lost fields: the audit would prove little";

  for (const std::string& pointer : leaves) {
    const json::json_pointer ptr(pointer);
    bool accepted = false;
    bool changed = false;
    for (const json& other : alternatives(pointer, base_doc.at(ptr))) {
      json doc = base_doc;
      doc[ptr] = other;
      CampaignPlan plan;
      try {
        plan = campaignPlanFromJson(doc, "audit.json");
      } catch (const ConfigError&) {
        continue;  // out of range or inconsistent: try the next value
      }
      json print;
      try {
        print = fingerprint(plan);
      } catch (const std::exception&) {
        continue;  // the plan takes it, the devices do not (a profile file that does not exist)
      }
      accepted = true;
      if (print != base_print) {
        changed = true;
        break;
      }
    }
    if (isListedElsewhere(pointer)) continue;
    EXPECT_TRUE(accepted) << pointer << ": no other value was accepted, so the audit cannot test it";
    EXPECT_TRUE(changed) << pointer
                         << ": changing it changes neither the trial list, the trial settings, the filter "
                            "parameters nor the verdict limits, and it is not listed in actsElsewhere()";
  }
}

// The table itself must not go stale: every entry names a leaf the writer still emits, and every
// test it cites exists.
TEST(PlanFieldEffects, EveryEntryOfTheElsewhereTableIsAFieldOfThePlanAndItsTestExists) {
  const json doc = campaignPlanToJson(campaignPlanFromJson(fullPlan(), "audit.json"));
  std::vector<std::string> leaves;
  collectLeaves(doc, "", leaves);
  for (const auto& [key, entry] : actsElsewhere()) {
    bool found = false;
    for (const std::string& leaf : leaves) {
      if (key.back() == '/' ? leaf.rfind(key, 0) == 0 : leaf == key) found = true;
    }
    EXPECT_TRUE(found) << key << " (" << entry.why << ") is no longer a field of the plan";
    const std::string shown_by = entry.shown_by;
    if (shown_by.empty()) continue;
    const std::size_t colon = shown_by.find(": ");
    const std::size_t dot = shown_by.find('.', colon);
    ASSERT_TRUE(colon != std::string::npos && dot != std::string::npos) << key << ": '" << shown_by << "'";
    std::ifstream in(std::string(NF_SOURCE_DIR) + "/" + shown_by.substr(0, colon));
    ASSERT_TRUE(in) << key << ": " << shown_by.substr(0, colon) << " does not exist";
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    // A plain test or one of a fixture (the lab store's tests share a server).
    const std::string declaration = shown_by.substr(colon + 2, dot - colon - 2) + ", " + shown_by.substr(dot + 1) + ")";
    EXPECT_TRUE(text.find("TEST(" + declaration) != std::string::npos ||
                text.find("TEST_F(" + declaration) != std::string::npos)
        << key << ": TEST(" << declaration << " is not in " << shown_by.substr(0, colon);
  }
}

}  // namespace
}  // namespace nf::bench
