// The campaign plan (docs/campaign-plan.md): the shipped examples, the documented defaults, every
// field round-tripping and taking part in equality, the unit under test and the operator, the
// strings without control characters, publish_to and bench_id, the verdicts' limits, and the
// fields' table against what the reader applies. Its refusals: test_plan_refusals.cpp; its trial
// order: test_plan_trials.cpp.
#include "nf/bench/campaign_plan.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <regex>
#include <string>
#include <vector>

#include "nf/bench/lab_link_pg.h"
#include "nf/bench/plan_fields.h"
#include "plan_json.h"

namespace nf::bench {
namespace {

using est::Algorithm;
using nlohmann::json;

const std::string kExamples = NF_EXAMPLES_DIR;

using testing::errorOf;
using testing::minimal;

json readJson(const std::string& path) {
  std::ifstream in(path);
  return json::parse(in);
}

TEST(CampaignPlan, PaperCampaignHasThePapersExperiment) {
  const CampaignPlan plan = loadCampaignPlan(kExamples + "/paper-campaign.json");
  EXPECT_EQ(plan.azimuths_deg, (std::vector<double>{0, 60, 120, 180, 240, 300}));
  EXPECT_EQ(plan.repeats, 5);
  EXPECT_EQ(plan.algorithms, (std::vector<Algorithm>{Algorithm::kFixed, Algorithm::kTwoPosition, Algorithm::kContinuous,
                                                     Algorithm::kContinuousExt}));
  EXPECT_EQ(plan.durations.fine_s, 600.0);
  EXPECT_EQ(plan.rotation_rate_deg_s, 10.0);
  EXPECT_EQ(plan.two_position.flip_time_s, 300.0);
  EXPECT_EQ(plan.devices.turntable.kind, TurntableKind::kSimulated);
  EXPECT_EQ(plan.devices.imu.kind, ImuKind::kSimulated);
  EXPECT_EQ(plan.devices.simulation.speed, 0.0);  // "max"
  EXPECT_EQ(planTrials(plan).size(), 6u * 5u * 4u);
}

TEST(CampaignPlan, PaperCampaignStatesEveryFieldSoToJsonGivesBackTheFile) {
  const json file = readJson(kExamples + "/paper-campaign.json");
  EXPECT_EQ(campaignPlanToJson(campaignPlanFromJson(file)), file);
}

TEST(CampaignPlan, DemoCampaignIsShortAndRoundTrips) {
  const CampaignPlan plan = loadCampaignPlan(kExamples + "/demo-campaign.json");
  const auto trials = planTrials(plan);
  EXPECT_EQ(trials.size(), 2u * 1u * 4u);
  // Total virtual time of the demo, well under an hour of IMU time (seconds at speed max).
  const double per_trial = plan.durations.settle_s + plan.durations.coarse_s + plan.durations.fine_s;
  EXPECT_LE(per_trial * static_cast<double>(trials.size()), 600.0);
  EXPECT_EQ(campaignPlanFromJson(campaignPlanToJson(plan)), plan);
}

// --- defaults and round trips ---------------------------------------------------------------

TEST(CampaignPlan, MinimalPlanGetsTheDocumentedDefaults) {
  const CampaignPlan plan = campaignPlanFromJson(minimal());
  EXPECT_EQ(plan.bench.latitude_deg, 28.22);
  EXPECT_EQ(plan.bench.reference, ReferenceSource::kTruth);
  EXPECT_EQ(plan.devices.turntable.url, "tcp://127.0.0.1:0");
  EXPECT_EQ(plan.devices.imu.sample_rate_hz, 100.0);
  EXPECT_EQ(plan.devices.simulation.seed, 1u);
  EXPECT_TRUE(plan.devices.simulation.parameters.is_null());
  EXPECT_EQ(plan.repeats, 1);
  EXPECT_EQ(plan.algorithms.size(), 4u);
  EXPECT_EQ(plan.durations.fine_s, 600.0);
  EXPECT_EQ(plan.order.mode, OrderMode::kInterleaved);
  EXPECT_EQ(plan.max_attempts, 3);
  ASSERT_EQ(plan.limits.size(), 4u);
  EXPECT_EQ(plan.limits.at(Algorithm::kFixed), (AcceptanceLimits{2.0, 3.0}));
  EXPECT_EQ(plan.limits.at(Algorithm::kContinuousExt), (AcceptanceLimits{0.2, 0.3}));
  EXPECT_EQ(plan.converge_threshold_deg, 0.1);
}

TEST(CampaignPlan, LimitsAreFilledOnlyForThePlansAlgorithmsUnlessGiven) {
  json doc = minimal();
  doc["algorithms"] = {"continuous"};
  doc["limits"] = {{"fixed", {{"pass_deg", 0.5}}}};
  const CampaignPlan plan = campaignPlanFromJson(doc);
  ASSERT_EQ(plan.limits.size(), 2u);
  EXPECT_EQ(plan.limits.at(Algorithm::kFixed), (AcceptanceLimits{0.5, 3.0}));  // marginal defaulted
  EXPECT_EQ(plan.limits.at(Algorithm::kContinuous), defaultLimits(Algorithm::kContinuous));
}

TEST(CampaignPlan, EveryNonDefaultChoiceRoundTrips) {
  json doc = minimal();
  doc["description"] = "lab bench, real devices";
  doc["bench"] = {{"latitude_deg", -33.5},     {"height_m", 512.25},
                  {"reference", "surveyed"},   {"surveyed_heading_deg", 359.75},
                  {"table_heading_deg", 12.5}, {"tilt", {{"pitch_deg", 0.25}, {"roll_deg", -0.5}}}};
  doc["devices"] = {{"turntable",
                     {{"kind", "modbus"},
                      {"url", "rtu:/dev/ttyUSB0?baud=19200&parity=E&unit=7"},
                      {"profile", "profiles/acme.json"},
                      {"response_timeout_ms", 250},
                      {"watchdog_timeout_ms", 0},
                      {"move_timeout_s", 30.5}}},
                    {"imu",
                     {{"kind", "slcan"},
                      {"port", "tcp://10.0.0.2:2000"},
                      {"bitrate", 500000},
                      {"sample_rate_hz", 200.0},
                      {"read_timeout_s", 0.5},
                      {"profile", "imu-profiles/float-imu.json"}}},
                    {"simulation",
                     {{"seed", 18446744073709551615ull},
                      {"speed", 10.0},
                      {"parameters", {{"gyro", {{"arw_deg_rt_h", 0.02}}}}},
                      {"lever_arm_m", {0.1, -0.025, 0.0}},
                      {"misalignment_deg", {0.0, 0.0, 0.5}}}}};
  doc["mounting"] = {{"lever_arm_m", {0.1, 0.0, 0.0}}, {"misalignment_deg", {0.005, 0.0, -1.0}}};
  doc["repeats"] = 3;
  doc["algorithms"] = {"continuous-ext", "fixed"};
  doc["durations"] = {{"settle_s", 0.0}, {"coarse_s", 30.0}, {"fine_s", 120.0}};
  doc["two_position"] = {{"flip_time_s", 100.0}, {"flip_duration_s", 5.0}};
  doc["rotation_rate_deg_s"] = 6.0;
  doc["order"] = {{"mode", "shuffled"}, {"seed", 42}};
  doc["max_attempts"] = 1;
  doc["gates"] = {
      {"max_tilt_deg", 0.5}, {"noise_ratio_max", 2.0}, {"max_missing_samples", 10}, {"max_timing_share", 0.25}};
  doc["limits"] = {{"fixed", {{"pass_deg", 1.0}, {"marginal_deg", 1.0}}},
                   {"continuous-ext", {{"pass_deg", 0.05}, {"marginal_deg", 0.1}}}};
  doc["converge_threshold_deg"] = 0.05;
  doc["version"] = 1;

  const CampaignPlan plan = campaignPlanFromJson(doc);
  EXPECT_EQ(plan.devices.simulation.seed, 18446744073709551615ull);
  EXPECT_EQ(plan.bench.surveyed_heading_deg, 359.75);
  const json out = campaignPlanToJson(plan);
  EXPECT_EQ(out, doc);  // every field was given, so the document comes back exactly
  EXPECT_EQ(campaignPlanFromJson(out), plan);

  // The other IMU kinds keep only their own connection field.
  for (const json& imu :
       {json{{"kind", "socketcan"}, {"interface", "can0"}}, json{{"kind", "candump"}, {"file", "run.log"}}}) {
    json d = doc;
    d["devices"]["imu"] = imu;
    const CampaignPlan p = campaignPlanFromJson(d);
    EXPECT_EQ(campaignPlanFromJson(campaignPlanToJson(p)), p) << imu.dump();
  }
}

TEST(CampaignPlan, ChangedFieldMakesPlansUnequal) {
  const CampaignPlan a = campaignPlanFromJson(minimal());
  CampaignPlan b = a;
  b.gates.max_missing_samples = 1;
  EXPECT_NE(a, b);
  b = a;
  b.devices.simulation.parameters = json{{"gyro", {{"arw_deg_rt_h", 0.01}}}};
  EXPECT_NE(a, b);
}

// Equality walks the plan's field table: a member the table missed would compare equal when it
// differs. Each member of each part, changed alone, must make the part and the plan unequal.
TEST(CampaignPlan, EveryMemberTakesPartInEquality) {
  const CampaignPlan base = campaignPlanFromJson(minimal());
  const std::vector<std::pair<const char*, void (*)(CampaignPlan&)>> changes = {
      {"version", [](CampaignPlan& p) { p.version = 2; }},
      {"name", [](CampaignPlan& p) { p.name = "u"; }},
      {"description", [](CampaignPlan& p) { p.description = "d"; }},
      {"unit_under_test.model", [](CampaignPlan& p) { p.unit_under_test.model = "m"; }},
      {"unit_under_test.serial", [](CampaignPlan& p) { p.unit_under_test.serial = "s"; }},
      {"operator", [](CampaignPlan& p) { p.operator_name = "o"; }},
      {"bench_id", [](CampaignPlan& p) { p.bench_id = "bench-3"; }},
      {"bench.latitude_deg", [](CampaignPlan& p) { p.bench.latitude_deg = 1.0; }},
      {"bench.height_m", [](CampaignPlan& p) { p.bench.height_m = 1.0; }},
      {"bench.reference", [](CampaignPlan& p) { p.bench.reference = ReferenceSource::kSurveyed; }},
      {"bench.surveyed_heading_deg", [](CampaignPlan& p) { p.bench.surveyed_heading_deg = 0.0; }},
      {"bench.table_heading_deg", [](CampaignPlan& p) { p.bench.table_heading_deg = 1.0; }},
      {"bench.tilt.pitch_deg", [](CampaignPlan& p) { p.bench.tilt_pitch_deg = 1.0; }},
      {"bench.tilt.roll_deg", [](CampaignPlan& p) { p.bench.tilt_roll_deg = 1.0; }},
      {"turntable.kind", [](CampaignPlan& p) { p.devices.turntable.kind = TurntableKind::kModbus; }},
      {"turntable.url", [](CampaignPlan& p) { p.devices.turntable.url = "tcp://h:1"; }},
      {"turntable.profile", [](CampaignPlan& p) { p.devices.turntable.profile = "x.json"; }},
      {"turntable.response_timeout_ms", [](CampaignPlan& p) { p.devices.turntable.response_timeout_ms = 1; }},
      {"turntable.watchdog_timeout_ms", [](CampaignPlan& p) { p.devices.turntable.watchdog_timeout_ms = 1; }},
      {"turntable.move_timeout_s", [](CampaignPlan& p) { p.devices.turntable.move_timeout_s = 1.0; }},
      {"imu.kind", [](CampaignPlan& p) { p.devices.imu.kind = ImuKind::kCandump; }},
      {"imu.interface", [](CampaignPlan& p) { p.devices.imu.interface = "can1"; }},
      {"imu.port", [](CampaignPlan& p) { p.devices.imu.port = "/dev/ttyACM0"; }},
      {"imu.bitrate", [](CampaignPlan& p) { p.devices.imu.bitrate = 250000; }},
      {"imu.file", [](CampaignPlan& p) { p.devices.imu.file = "f.log"; }},
      {"imu.sample_rate_hz", [](CampaignPlan& p) { p.devices.imu.sample_rate_hz = 1.0; }},
      {"imu.read_timeout_s", [](CampaignPlan& p) { p.devices.imu.read_timeout_s = 2.0; }},
      {"imu.warmup_s", [](CampaignPlan& p) { p.devices.imu.warmup_s = 1.0; }},
      {"imu.profile", [](CampaignPlan& p) { p.devices.imu.profile = "p.json"; }},
      {"simulation.seed", [](CampaignPlan& p) { p.devices.simulation.seed = 2; }},
      {"simulation.speed", [](CampaignPlan& p) { p.devices.simulation.speed = 1.0; }},
      {"simulation.parameters_file", [](CampaignPlan& p) { p.devices.simulation.parameters_file = "a.json"; }},
      {"simulation.parameters", [](CampaignPlan& p) { p.devices.simulation.parameters = json::object(); }},
      {"simulation.lever_arm_m", [](CampaignPlan& p) { p.devices.simulation.lever_arm_m[2] = 0.1; }},
      {"simulation.misalignment_deg", [](CampaignPlan& p) { p.devices.simulation.misalignment_deg[0] = 0.1; }},
      {"mounting.lever_arm_m", [](CampaignPlan& p) { p.mounting.lever_arm_m[1] = 0.1; }},
      {"mounting.misalignment_deg", [](CampaignPlan& p) { p.mounting.misalignment_deg[2] = 0.1; }},
      {"azimuths_deg", [](CampaignPlan& p) { p.azimuths_deg.push_back(180.0); }},
      {"repeats", [](CampaignPlan& p) { p.repeats = 2; }},
      {"algorithms", [](CampaignPlan& p) { p.algorithms.pop_back(); }},
      {"durations.settle_s", [](CampaignPlan& p) { p.durations.settle_s = 1.0; }},
      {"durations.coarse_s", [](CampaignPlan& p) { p.durations.coarse_s = 1.0; }},
      {"durations.fine_s", [](CampaignPlan& p) { p.durations.fine_s = 1.0; }},
      {"two_position.flip_time_s", [](CampaignPlan& p) { p.two_position.flip_time_s = 1.0; }},
      {"two_position.flip_duration_s", [](CampaignPlan& p) { p.two_position.flip_duration_s = 1.0; }},
      {"rotation_rate_deg_s", [](CampaignPlan& p) { p.rotation_rate_deg_s = 1.0; }},
      {"order.mode", [](CampaignPlan& p) { p.order.mode = OrderMode::kSequential; }},
      {"order.seed", [](CampaignPlan& p) { p.order.seed = 2; }},
      {"max_attempts", [](CampaignPlan& p) { p.max_attempts = 1; }},
      {"gates.max_tilt_deg", [](CampaignPlan& p) { p.gates.max_tilt_deg = 2.0; }},
      {"gates.noise_ratio_max", [](CampaignPlan& p) { p.gates.noise_ratio_max = 2.0; }},
      {"gates.max_missing_samples", [](CampaignPlan& p) { p.gates.max_missing_samples = 1; }},
      {"gates.max_timing_share", [](CampaignPlan& p) { p.gates.max_timing_share = 0.25; }},
      {"limits", [](CampaignPlan& p) { p.limits[Algorithm::kFixed].pass_deg = 0.5; }},
      {"converge_threshold_deg", [](CampaignPlan& p) { p.converge_threshold_deg = 1.0; }},
      {"publish_to", [](CampaignPlan& p) { p.publish_to = "postgresql://b@h/lab"; }},
  };
  for (const auto& [what, change] : changes) {
    CampaignPlan other = base;
    change(other);
    EXPECT_FALSE(other == base) << what;
    EXPECT_FALSE(other.bench == base.bench && other.devices == base.devices &&
                 other.devices.turntable == base.devices.turntable && other.devices.imu == base.devices.imu &&
                 other.devices.simulation == base.devices.simulation && other.durations == base.durations &&
                 other.two_position == base.two_position && other.order == base.order && other.gates == base.gates &&
                 other.mounting == base.mounting && other.version == base.version && other.name == base.name &&
                 other.description == base.description && other.unit_under_test == base.unit_under_test &&
                 other.operator_name == base.operator_name && other.bench_id == base.bench_id &&
                 other.azimuths_deg == base.azimuths_deg && other.repeats == base.repeats &&
                 other.algorithms == base.algorithms && other.rotation_rate_deg_s == base.rotation_rate_deg_s &&
                 other.max_attempts == base.max_attempts && other.limits == base.limits &&
                 other.converge_threshold_deg == base.converge_threshold_deg && other.publish_to == base.publish_to)
        << what << ": no part sees the change";
  }
  // Parts compare only their own members: a change elsewhere leaves them equal.
  CampaignPlan other = base;
  other.gates.noise_ratio_max = 2.0;
  EXPECT_TRUE(other.bench == base.bench && other.devices == base.devices && other.durations == base.durations);
}

TEST(CampaignPlan, TheUnitUnderTestAndTheOperatorRoundTripAndAreRefusedWhenUnprintable) {
  json doc = minimal();
  doc["unit_under_test"] = {{"model", "FOG \"3000\", rev B"}, {"serial", "SN-0042"}};
  doc["operator"] = "A. Lab";
  const CampaignPlan plan = campaignPlanFromJson(doc);
  EXPECT_EQ(plan.unit_under_test.model, "FOG \"3000\", rev B");
  EXPECT_EQ(plan.unit_under_test.serial, "SN-0042");
  EXPECT_EQ(plan.operator_name, "A. Lab");
  EXPECT_EQ(campaignPlanFromJson(campaignPlanToJson(plan)), plan);
  CampaignPlan other = plan;
  other.unit_under_test.serial = "SN-0043";  // another unit is another campaign (resume refuses it)
  EXPECT_NE(plan, other);
  // Not given: nothing written, so older plans keep their canonical JSON.
  EXPECT_FALSE(campaignPlanToJson(campaignPlanFromJson(minimal())).contains("unit_under_test"));
  EXPECT_FALSE(campaignPlanToJson(campaignPlanFromJson(minimal())).contains("operator"));

  json bad = doc;
  bad["unit_under_test"]["serial"] = "SN\n42";
  EXPECT_EQ(errorOf(bad), "campaign.unit_under_test.serial: control character at position 2 (printable text only)");
  bad = doc;
  bad["operator"] = std::string(201, 'x');
  EXPECT_EQ(errorOf(bad), "campaign.operator: length 201 is outside [0, 200]");
  bad = doc;
  bad["unit_under_test"]["sn"] = "1";
  EXPECT_EQ(errorOf(bad), "campaign.unit_under_test.sn: unknown field (known: model, serial)");
  bad = doc;
  bad["operator"] = 7;
  EXPECT_EQ(errorOf(bad), "campaign.operator: must be a string, got 7");
}

TEST(CampaignPlan, NoStringOfThePlanCarriesAControlCharacter) {
  // `nfbench run` prints the name to the terminal: an ESC in it is an escape sequence there, a BEL
  // rings. C0 (with DEL) and C1 (UTF-8 C2 80..C2 9F, CSI among them) are refused in every field;
  // printable UTF-8 (é, σ, a no-break space C2 A0) is text.
  json doc = minimal();
  doc["name"] = "lab \u00e9 \u03c3\u00a0";
  EXPECT_EQ(campaignPlanFromJson(doc).name, "lab \xc3\xa9 \xcf\x83\xc2\xa0");
  const std::pair<const char*, std::string> cases[] = {{"name", "ab\x1b[2J"},
                                                       {"name", "bell\a"},
                                                       {"name",
                                                        "csi\xc2\x9b"
                                                        "31m"},
                                                       {"description", "two\nlines"},
                                                       {"description", "del\x7f"},
                                                       {"bench_id", "\x1b]0;x\a"}};
  for (const auto& [field, value] : cases) {
    json bad = minimal();
    bad[field] = value;
    const std::size_t at = value.find_first_of("\x1b\a\n\x7f\xc2");
    EXPECT_EQ(errorOf(bad), "campaign." + std::string(field) + ": control character at position " + std::to_string(at) +
                                " (printable text only)")
        << field;
  }
  // A database written before this rule keeps its campaigns readable; the text arrives inert.
  json stored = minimal();
  stored["name"] =
      "ab\x1b[2J\xc2\x9b"
      "1m";
  stored["operator"] = "op\a";
  const CampaignPlan old = campaignPlanFromStoredJson(stored, "b.db: campaign 1 plan");
  EXPECT_EQ(old.name, "ab?[2J?1m");
  EXPECT_EQ(old.operator_name, "op?");
}

// The program's lab link for one test, and none again after it.
struct WithLabLink {
  WithLabLink() { setLabLink(postgresLabLink()); }
  ~WithLabLink() { setLabLink(nullptr); }
  WithLabLink(const WithLabLink&) = delete;
  WithLabLink& operator=(const WithLabLink&) = delete;
};

TEST(CampaignPlan, PublishToIsALabUriWithoutAPasswordAndRoundTrips) {
  const WithLabLink lab;
  json doc = minimal();
  doc["publish_to"] = "postgresql://bench-3@labserver:5433/nfbench_lab?sslmode=require";
  const CampaignPlan plan = campaignPlanFromJson(doc);
  EXPECT_EQ(plan.publish_to, "postgresql://bench-3@labserver:5433/nfbench_lab?sslmode=require");
  EXPECT_EQ(campaignPlanFromJson(campaignPlanToJson(plan)), plan);
  EXPECT_EQ(campaignPlanToJson(plan).at("publish_to"), doc["publish_to"]);
  // Not given: not written, so the plans stored before it keep their canonical JSON.
  EXPECT_FALSE(campaignPlanToJson(campaignPlanFromJson(minimal())).contains("publish_to"));

  json bad = doc;
  bad["publish_to"] = "postgresql://bench-3:hunter2@labserver/nfbench_lab";
  const std::string pw = errorOf(bad);
  EXPECT_EQ(pw,
            "campaign.publish_to: the connection string holds a password; give it in PGPASSFILE (~/.pgpass), a "
            "service file (PGSERVICEFILE) or PGPASSWORD instead, so it is never stored or shown");
  bad["publish_to"] = "postgresql://bench-3@labserver/nfbench_lab?password=hunter2";
  EXPECT_EQ(errorOf(bad), pw);
  // Keyword/value strings are connection strings too (libpq's rule): a password in one is refused
  // with the same words, and the client key's password as well.
  bad["publish_to"] = "host=labserver password=hunter2";
  EXPECT_EQ(errorOf(bad), pw);
  bad["publish_to"] = "host=labserver password='hunter 2'";
  EXPECT_EQ(errorOf(bad), pw);
  bad["publish_to"] = "postgresql://bench-3@labserver/nfbench_lab?sslpassword=hunter2";
  EXPECT_EQ(errorOf(bad),
            "campaign.publish_to: the connection string holds the client key's password (sslpassword); give it in "
            "a service file (PGSERVICEFILE) instead, so it is never stored or shown");
  doc["publish_to"] = "host=labserver dbname=nfbench_lab user=bench-3";
  EXPECT_EQ(campaignPlanFromJson(doc).publish_to, "host=labserver dbname=nfbench_lab user=bench-3");
  // Not a connection string: refused without echoing it, since it may still hold a password.
  const std::string not_one =
      "campaign.publish_to: must be a libpq connection string (a postgresql:// or postgres:// URI, or "
      "keyword=value) without a password (docs/lab-store.md)";
  bad["publish_to"] = "postgresq://bench-3:hunter2@labserver";
  EXPECT_EQ(errorOf(bad), not_one);
  bad["publish_to"] = "";
  EXPECT_EQ(errorOf(bad), not_one);
  bad["publish_to"] = 5;
  EXPECT_EQ(errorOf(bad), "campaign.publish_to: must be a string, got 5");
}

// nf::bench links no database client: a program that has not wired in the lab link cannot check a
// connection string, and refuses one without echoing it rather than store it unchecked.
TEST(CampaignPlan, PublishToIsRefusedWithoutALabLink) {
  ASSERT_EQ(labLink(), nullptr);
  json doc = minimal();
  doc["publish_to"] = "postgresql://bench-3:hunter2@labserver/nfbench_lab";
  const std::string e = errorOf(doc);
  EXPECT_EQ(e, "campaign.publish_to: this program has no lab store client, so it cannot publish");
  EXPECT_EQ(e.find("hunter2"), std::string::npos);
  // Without publish_to the plan reads as before.
  EXPECT_EQ(campaignPlanFromJson(minimal()).publish_to, "");
}

TEST(CampaignPlan, BenchIdIsARoleNameAndRoundTrips) {
  json doc = minimal();
  doc["bench_id"] = "bench-3.lab_A";
  const CampaignPlan plan = campaignPlanFromJson(doc);
  EXPECT_EQ(plan.bench_id, "bench-3.lab_A");
  EXPECT_EQ(campaignPlanFromJson(campaignPlanToJson(plan)), plan);
  EXPECT_FALSE(campaignPlanToJson(campaignPlanFromJson(minimal())).contains("bench_id"));
  const std::string refused =
      "campaign.bench_id: use 1..63 letters, digits, '-', '_' or '.' (a role name in the lab store)";
  for (const std::string& bad : {std::string(""), std::string("bench 3"), std::string("b\"3"), std::string(64, 'b')}) {
    json d = doc;
    d["bench_id"] = bad;
    EXPECT_EQ(errorOf(d), refused) << bad;
  }
  doc["bench_id"] = std::string(63, 'b');
  EXPECT_EQ(campaignPlanFromJson(doc).bench_id.size(), 63u);
  EXPECT_TRUE(isBenchId("a") && !isBenchId("a/b"));
}

// --- refusals: one line, the JSON path, the allowed range -----------------------------------

TEST(Verdicts, JudgeUsesInclusiveLimitsOnTheAbsoluteError) {
  const AcceptanceLimits lim{0.1, 0.2};
  EXPECT_EQ(judge(lim, 0.1), Verdict::kPass);
  EXPECT_EQ(judge(lim, -0.1), Verdict::kPass);
  EXPECT_EQ(judge(lim, 0.10001), Verdict::kMarginal);
  EXPECT_EQ(judge(lim, -0.2), Verdict::kMarginal);
  EXPECT_EQ(judge(lim, 0.2001), Verdict::kFail);
  EXPECT_EQ(judge(lim, std::nan("")), Verdict::kFail);
  EXPECT_EQ(verdictName(Verdict::kMarginal), "marginal");
}

// The published field list is the reader's own: each number's range is the one its refusal names
// (a value just outside is refused with that range, the bounds themselves are read back as given
// or refused as the open end says), and each default is what a plan without the field gets.
TEST(PlanFields, RangesAndDefaultsAreThoseTheReaderApplies) {
  const json defaults = campaignPlanToJson(campaignPlanFromJson(minimal()));
  int ranged = 0;
  for (const PlanFieldInfo& f : planFields()) {
    SCOPED_TRACE(f.path);
    const json::json_pointer at("/" + std::regex_replace(f.path, std::regex("\\."), "/"));
    if (!f.default_value.is_null() && defaults.contains(at) && f.path != "name" && f.path != "azimuths_deg") {
      EXPECT_EQ(defaults.at(at), f.default_value);
    }
    if (f.kind != PlanFieldKind::kNumber && f.kind != PlanFieldKind::kInteger) continue;
    ASSERT_TRUE(f.range.has_value());
    ++ranged;
    const PlanRange& r = *f.range;
    // A minimal plan with only this field changed; limits of the plan's algorithms, and the
    // two-position flip inside a long fine alignment so the cross-field rules stay quiet.
    auto with = [&](double v) {
      json doc = minimal();
      doc["durations"]["fine_s"] = 86400.0;
      doc[at] = v;
      if (f.path.rfind("limits.", 0) == 0 && f.path.find("pass_deg") != std::string::npos) {
        doc[json::json_pointer(at.parent_pointer().to_string() + "/marginal_deg")] = 180.0;
      }
      if (f.path == "durations.fine_s") doc["algorithms"] = {"fixed"};
      if (f.path == "two_position.flip_time_s" || f.path == "two_position.flip_duration_s")
        doc["algorithms"] = {"fixed"};
      if (f.path == "rotation_rate_deg_s") doc["algorithms"] = {"continuous"};
      // A burst needs both its fields, and holds back less than 0.5 s of samples.
      const json::json_pointer can("/devices/simulation/timing/can");
      if (f.path == "devices.simulation.timing.can.burst_period_s") doc[can / "burst_samples"] = v > 0.0 ? 1 : 0;
      if (f.path == "devices.simulation.timing.can.burst_samples") {
        doc[can / "burst_period_s"] = v > 0.0 ? 3600.0 : 0.0;
        doc["devices"]["imu"]["sample_rate_hz"] = 10000.0;
      }
      return doc;
    };
    const double step = f.kind == PlanFieldKind::kInteger ? 1.0 : std::max(1e-6, (r.hi - r.lo) * 1e-6);
    for (const auto& [value, open] : {std::pair{r.lo, r.lo_open}, std::pair{r.hi, r.hi_open}}) {
      const std::string bound = errorOf(with(value));
      if (open) {
        EXPECT_NE(bound.find("is outside " + r.text()), std::string::npos) << bound;
      } else {
        EXPECT_EQ(bound, "(accepted)");
      }
    }
    for (double outside : {r.lo - step, r.hi + step}) {
      const std::string refused = errorOf(with(outside));
      EXPECT_NE(refused.find("campaign." + f.path + ": "), std::string::npos) << refused;
      EXPECT_NE(refused.find("is outside " + r.text()), std::string::npos) << refused;
    }
  }
  EXPECT_GE(ranged, 30);  // every number and integer of the plan, limits per algorithm included
  EXPECT_EQ(findPlanField("campaign.durations.fine_s"), findPlanField("durations.fine_s"));
  ASSERT_NE(findPlanField("campaign.limits.continuous-ext.marginal_deg"), nullptr);
  EXPECT_EQ(findPlanField("campaign.limits.continuous-ext.marginal_deg")->default_value, 0.3);
  EXPECT_EQ(findPlanField("campaign.nonesuch"), nullptr);
}

}  // namespace
}  // namespace nf::bench
