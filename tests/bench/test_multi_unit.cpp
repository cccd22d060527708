// Several units on one table (docs/bench.md "Several units"): the plan's units list and its
// refusals, the buses' identifiers and load, every unit's own results bit for bit (run twice, and
// against a single-unit run of the same seed and mounting), a silent unit failing alone, per-unit
// reports, every callback naming its unit, and an older database opening with its campaign as one
// unit.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include <SQLiteCpp/SQLiteCpp.h>

#include "nf/bench/campaign_report.h"
#include "nf/bench/campaign_session.h"
#include "nf/bench/device_factory.h"
#include "nf/bench/parameter_file.h"
#include "nf/bench/plan_file.h"
#include "nf/bench/report.h"
#include "nf/database/store.h"
#include "small_campaign.h"
#include "temp_dir.h"

namespace nf::bench {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// The runner's small campaign (small_campaign.h) with the fixed filter and continuous-ext (at rest
// and rotating, so the shared table's moves, spin-up and stop are all exercised), one attempt, and
// the simulation's seed 7, from which the units' own seeds count.
json basePlan() {
  json doc =
      campaignPlanToJson(testing::smallPlan("units test", {est::Algorithm::kFixed, est::Algorithm::kContinuousExt}, 1));
  doc["devices"]["simulation"]["seed"] = 7;
  // The IMU's read timeout is wall time. In one of three sanitizer runs beside other tests the
  // four-unit run failed once, in 5.1 s against its usual 3.5 s, which a reader left 1 s (the
  // default) without a sample would explain. These tests compare results, not timeouts; the
  // silent unit's test sets its own.
  doc["devices"]["imu"]["read_timeout_s"] = 10.0;
  return doc;
}

json withUnits(int n) {
  json doc = basePlan();
  doc["units"] = json::array();
  for (int i = 0; i < n; ++i) {
    json u = {{"serial", "SN-" + std::to_string(100 + i)}, {"model", "FOG-3000"}};
    // The third unit draws from the plan's own seed with a mounting of its own.
    if (i == 2) {
      u["simulation"] = {{"seed", 7}, {"lever_arm_m", {0.1, 0.0, 0.05}}};
      u["mounting"] = {{"lever_arm_m", {0.1, 0.0, 0.05}}};
    }
    doc["units"].push_back(u);
  }
  return doc;
}

std::string refusal(const json& doc) {
  try {
    (void)campaignPlanFromJson(doc);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "(accepted)";
}

std::string busRefusal(const json& doc) {
  try {
    checkUnitBuses(campaignPlanFromJson(doc), NF_EXAMPLES_DIR);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "(accepted)";
}

RunOptions quickOptions() {
  RunOptions o;
  o.suspend_poll_s = 0.001;
  o.store_allan = false;
  return o;
}

RunSummary runInto(const json& doc, const std::string& db, const std::vector<std::string>& faults = {}) {
  CampaignSession session(PlanFile{campaignPlanFromJson(doc), NF_EXAMPLES_DIR, ""});
  for (const std::string& f : faults) session.addSimFault(f);
  session.open(db);
  return session.run(quickOptions());
}

/// Every finished row's result, by (unit, trial index).
std::map<std::pair<int, int>, db::StoredResult> results(const std::string& db_path) {
  db::Store store = db::Store::open(db_path, db::OpenMode{false});
  std::map<std::pair<int, int>, db::StoredResult> out;
  for (const db::FinishedTrial& t : store.finishedTrials(*store.latestCampaignId())) {
    out[{t.row.unit, t.row.index}] = t.result;
  }
  return out;
}

void expectSameResult(const db::StoredResult& a, const db::StoredResult& b, const std::string& what) {
  // Bit for bit: the same draws through the same motion and the same filter.
  EXPECT_EQ(a.final_heading_deg, b.final_heading_deg) << what;
  EXPECT_EQ(a.heading_sigma_deg, b.heading_sigma_deg) << what;
  EXPECT_EQ(a.heading_error_deg, b.heading_error_deg) << what;
  EXPECT_EQ(a.predicted_sigma_deg, b.predicted_sigma_deg) << what;
  EXPECT_EQ(a.converge_time_s, b.converge_time_s) << what;
  EXPECT_EQ(a.integrity.samples, b.integrity.samples) << what;
}

TEST(UnitsPlan, APlanWithoutUnitsIsWrittenAsBeforeAndUnitsResolveAgainstThePlan) {
  const json written = campaignPlanToJson(campaignPlanFromJson(basePlan()));
  EXPECT_FALSE(written.contains("units"));
  EXPECT_EQ(planUnits(campaignPlanFromJson(basePlan())).size(), 1u);

  json doc = withUnits(3);
  doc["mounting"] = {{"misalignment_deg", {0.0, 0.0, 1.0}}};
  const CampaignPlan plan = campaignPlanFromJson(doc);
  ASSERT_EQ(plan.units.size(), 3u);
  // Unset fields come from the plan: seed + position, its known mounting, its IMU.
  EXPECT_EQ(plan.units[0].seed, 7u);
  EXPECT_EQ(plan.units[1].seed, 8u);
  EXPECT_EQ(plan.units[2].seed, 7u);  // given
  EXPECT_EQ(plan.units[1].mounting.misalignment_deg[2], 1.0);
  EXPECT_EQ(plan.units[2].mounting.lever_arm_m[0], 0.1);
  EXPECT_EQ(plan.units[2].mounting.misalignment_deg[2], 1.0);
  EXPECT_EQ(plan.units[0].imu.sample_rate_hz, plan.devices.imu.sample_rate_hz);
  EXPECT_EQ(plan.units[0].imu.bitrate, 1000000);
  // A plan with units round-trips, and what it writes reads back as itself.
  EXPECT_EQ(campaignPlanFromJson(campaignPlanToJson(plan)), plan);
  EXPECT_EQ(campaignPlanToJson(campaignPlanFromJson(campaignPlanToJson(plan))), campaignPlanToJson(plan));
}

TEST(UnitsPlan, EveryRefusalIsOneLineNamingTheField) {
  struct Case {
    std::string what;
    json doc;
    std::string field;
  };
  std::vector<Case> cases;
  cases.push_back({"nine units", withUnits(9), "campaign.units: 9 units: at most 8"});
  json dup = withUnits(3);
  dup["units"][2]["serial"] = "SN-100";
  cases.push_back({"a duplicate serial", dup, "campaign.units[2].serial: 'SN-100' is also the serial of units[0]"});
  json none = withUnits(2);
  none["units"][1].erase("serial");
  cases.push_back({"no serial", none, "campaign.units[1].serial: required"});
  json empty = basePlan();
  empty["units"] = json::array();
  cases.push_back({"an empty list", empty, "campaign.units: must be a list of 1 to 8 units"});
  json both = withUnits(2);
  both["unit_under_test"] = {{"serial", "X"}};
  cases.push_back({"a single serial too", both, "campaign.unit_under_test.serial: not with units"});
  json candump = withUnits(2);
  candump["units"][1]["imu"] = {{"kind", "candump"}};
  cases.push_back({"a replayed unit", candump, "campaign.units[1].imu.kind: 'candump' is not for units"});
  json offset = withUnits(2);
  offset["units"][1]["imu"] = {{"id_offset", -1}};
  cases.push_back({"a negative offset", offset, "campaign.units[1].imu.id_offset: must be an integer"});
  json unknown = withUnits(2);
  unknown["units"][0]["colour"] = "red";
  cases.push_back({"an unknown field", unknown, "campaign.units[0].colour: unknown field"});
  for (const Case& c : cases) {
    const std::string e = refusal(c.doc);
    EXPECT_EQ(e.rfind(c.field, 0), 0u) << c.what << ": " << e;
    EXPECT_EQ(e.find('\n'), std::string::npos) << c.what << ": " << e;
  }
  EXPECT_EQ(refusal(withUnits(8)), "(accepted)");
}

TEST(UnitBuses, IdentifiersOnOneBusMustNotOverlapAndFitTheirFormat) {
  // Two native-protocol units on the shared simulated bus: the same identifiers.
  json doc = withUnits(2);
  std::string e = busRefusal(doc);
  EXPECT_EQ(e.rfind("campaign.units[1].imu.id_offset: identifier 0x101 on the simulated bus '' is also units[0]'s", 0),
            0u)
      << e;
  // Apart by an offset, or each on its own bus: accepted.
  doc["units"][1]["imu"] = {{"id_offset", 16}};
  EXPECT_EQ(busRefusal(doc), "(accepted)");
  doc["units"][1]["imu"] = {{"id_offset", 4}};  // 0x105..0x10B meets 0x105..0x107
  e = busRefusal(doc);
  EXPECT_EQ(e.rfind("campaign.units[1].imu.id_offset: identifier 0x105", 0), 0u) << e;
  doc["units"][1]["imu"] = {{"interface", "bus-b"}};
  EXPECT_EQ(busRefusal(doc), "(accepted)");
  // An 11-bit identifier pushed beyond 0x7FF.
  doc["units"][1]["imu"] = {{"id_offset", 0x700}};
  e = busRefusal(doc);
  EXPECT_EQ(e.rfind("campaign.units[1].imu.id_offset: 0x700 moves identifier 0x101 beyond the 11-bit range", 0), 0u)
      << e;
}

TEST(UnitBuses, AUnitWhoseProfileRunsAtAnotherRateIsRefusedNamingItsProfile) {
  json doc = withUnits(2);
  doc["units"][1]["imu"] = {{"interface", "bus-b"}, {"profile", "imu-profiles/float-imu.json"}};
  const std::string e = busRefusal(doc);
  EXPECT_EQ(
      e.rfind("campaign.units[1].imu.profile: 100 Hz, but the IMU profile imu-profiles/float-imu.json says 200 Hz", 0),
      0u)
      << e;
  EXPECT_EQ(e.find('\n'), std::string::npos);
}

TEST(UnitBuses, AnOverloadedSharedBusIsRefusedWithItsLoadAndWhatToDo) {
  // N × frames per sample × rate × 130 bits against the bit rate, each count independent of the
  // code: 6 data frames a sample and one status frame a second (docs/can-imu-protocol.md).
  json doc = withUnits(4);
  doc["devices"]["imu"]["sample_rate_hz"] = 400;
  for (int i = 0; i < 4; ++i) doc["units"][i]["imu"] = {{"id_offset", 16 * i}};
  const double frames = 4 * (6.0 + 1.0 / 400.0);
  const double load = frames * 400.0 * 130.0 / 1e6;
  ASSERT_GT(load, 0.8);
  const std::string e = busRefusal(doc);
  EXPECT_EQ(e.rfind("campaign.units[3].imu.interface: the simulated bus '' would be loaded " +
                        std::to_string(static_cast<int>(std::lround(100 * load))) + " %",
                    0),
            0u)
      << e;
  EXPECT_NE(e.find("CAN FD"), std::string::npos) << e;
  EXPECT_NE(e.find("buses of their own"), std::string::npos) << e;
  // The same units on two buses carry half each: below the limit.
  doc["units"][2]["imu"]["interface"] = "bus-b";
  doc["units"][3]["imu"]["interface"] = "bus-b";
  ASSERT_LT(load / 2, 0.8);
  EXPECT_EQ(busRefusal(doc), "(accepted)");
  // A slower bus takes fewer units.
  json slow = withUnits(2);
  slow["units"][1]["imu"] = {{"id_offset", 16}, {"bitrate", 125000}};
  slow["units"][0]["imu"] = {{"bitrate", 125000}};
  ASSERT_GT(2 * (6.0 + 0.01) * 100 * 130 / 125000.0, 0.8);
  EXPECT_NE(busRefusal(slow).find("of 125 kbit/s"), std::string::npos) << busRefusal(slow);
}

// Four units twice with the same seeds: every unit's every result the same, bit for bit; and the
// third unit, which draws from the plan's seed with its own mounting, gives exactly what a
// single-unit campaign of that seed and mounting gives.
TEST(Units, EveryUnitsResultsAreBitIdenticalAndAUnitEqualsItsSingleUnitRun) {
  testing::TempDir dir;
  json doc = withUnits(4);
  for (int i = 0; i < 4; ++i) doc["units"][i]["imu"] = {{"id_offset", 16 * i}};
  const RunSummary a = runInto(doc, dir / "a.db");
  ASSERT_TRUE(a.completed) << a.stop.detail;
  EXPECT_EQ(a.outcome, RunOutcome::kAllFinished);
  ASSERT_EQ(a.units.size(), 4u);
  for (const RunSummary::Unit& u : a.units) EXPECT_EQ(u.finished_total, 4) << u.serial;
  const RunSummary b = runInto(doc, dir / "b.db");
  ASSERT_TRUE(b.completed) << b.stop.detail;
  const auto ra = results(dir / "a.db");
  const auto rb = results(dir / "b.db");
  ASSERT_EQ(ra.size(), 16u);
  ASSERT_EQ(rb.size(), 16u);
  for (const auto& [key, r] : ra) expectSameResult(r, rb.at(key), "unit " + std::to_string(key.first));
  // The units draw independently: units of other seeds than unit 1's (7; the third unit has 7
  // too) do not agree with it.
  for (int u : {1, 3}) EXPECT_NE(ra.at({u, 0}).final_heading_deg, ra.at({0, 0}).final_heading_deg);

  json single = basePlan();
  single["mounting"] = {{"lever_arm_m", {0.1, 0.0, 0.05}}};
  single["devices"]["simulation"]["lever_arm_m"] = {0.1, 0.0, 0.05};
  const RunSummary s = runInto(single, dir / "single.db");
  ASSERT_TRUE(s.completed) << s.stop.detail;
  const auto rs = results(dir / "single.db");
  ASSERT_EQ(rs.size(), 4u);
  for (const auto& [key, r] : rs) expectSameResult(ra.at({2, key.second}), r, "trial " + std::to_string(key.second));
}

// Unit 2's IMU goes silent in the first trial: that unit's trial fails (one attempt) with the IMU's
// silence, the other units finish it, and every unit runs the second trial.
TEST(Units, ASilentUnitFailsAloneAndTheOthersGoOn) {
  testing::TempDir dir;
  json doc = withUnits(3);
  doc["devices"]["imu"]["read_timeout_s"] = 0.5;
  for (int i = 0; i < 3; ++i) doc["units"][i]["imu"] = {{"interface", "bus-" + std::to_string(i)}};
  const RunSummary s = runInto(doc, dir / "c.db", {"imu-stall:0:25:3:2"});
  ASSERT_TRUE(s.completed) << s.stop.detail;
  EXPECT_EQ(s.outcome, RunOutcome::kSomeFailed);
  db::Store store = db::Store::open(dir / "c.db", db::OpenMode{false});
  const db::RowId id = *store.latestCampaignId();
  int failed = 0;
  for (const db::TrialRow& r : store.trials(id)) {
    const bool silent_one = r.index == 0 && r.unit == 1;
    EXPECT_EQ(r.status, silent_one ? db::TrialStatus::kFailed : db::TrialStatus::kFinished)
        << "unit " << r.unit << " trial " << r.index;
    if (silent_one) {
      ++failed;
      ASSERT_TRUE(r.stop_cause);
      EXPECT_EQ(r.stop_cause->kind, "imu-silent");
    }
  }
  EXPECT_EQ(failed, 1);
  // The event log says which unit.
  bool named = false;
  for (const db::StoredEvent& e : store.events(id)) {
    if (e.event.unit == 1 && e.event.message.find("unit 2 (SN-101): trial 1") == 0 &&
        e.event.message.find("failed: IMU silent") != std::string::npos) {
      named = true;
    }
  }
  EXPECT_TRUE(named);
  // Its report: unit 2 has a trial without a result, the others none.
  const StoredReport report = loadStoredReport(store, id);
  ASSERT_EQ(report.units.size(), 3u);
  EXPECT_EQ(report.units[1].verdict.without_result, 1);
  EXPECT_EQ(report.units[0].verdict.without_result, 0);
  EXPECT_EQ(report.units[2].verdict.without_result, 0);
}

// Every callback of a several-units run, which the units' trials make from their own threads (the
// ThreadSanitizer run, label threaded, checks they come one at a time): each live sample names a
// unit of the plan, every unit's every trial is shown live, each progress report lists the units
// in order, trial_done comes once for each stored row with that row's unit, and the events a
// display receives are the events the store keeps.
TEST(Units, EveryCallbackNamesItsUnitAndTheEventsShownAreTheEventsStored) {
  testing::TempDir dir;
  json doc = withUnits(3);
  doc["azimuths_deg"] = {0};
  for (int i = 0; i < 3; ++i) doc["units"][i]["imu"] = {{"interface", "bus-" + std::to_string(i)}};
  std::map<std::pair<int, int>, int> live;  // samples by (unit, trial index)
  std::vector<db::EventRecord> shown;
  std::vector<std::pair<db::RowId, int>> done;  // (trial row, unit)
  int reports = 0;
  std::vector<std::string> wrong;
  RunOptions o = quickOptions();
  o.live = [&](const RunProgress& where, const LiveSample& sample) {
    if (sample.unit < 0 || sample.unit >= 3) wrong.push_back("live sample of unit " + std::to_string(sample.unit));
    ++live[{sample.unit, where.spec.index}];
  };
  o.progress = [&](const RunProgress& p) {
    ++reports;
    if (p.units.size() != 3) wrong.push_back("progress with " + std::to_string(p.units.size()) + " units");
    for (std::size_t u = 0; u < p.units.size(); ++u) {
      if (p.units[u].unit != static_cast<int>(u)) wrong.push_back("progress unit " + std::to_string(p.units[u].unit));
    }
  };
  o.event = [&](const db::EventRecord& e) { shown.push_back(e); };
  o.trial_done = [&](db::RowId trial, const TrialResult& r) { done.emplace_back(trial, r.unit); };
  CampaignSession session(PlanFile{campaignPlanFromJson(doc), NF_EXAMPLES_DIR, ""});
  session.open(dir / "callbacks.db");
  const RunSummary s = session.run(o);
  ASSERT_TRUE(s.completed) << s.stop.detail;
  EXPECT_EQ(wrong, std::vector<std::string>{});
  EXPECT_GT(reports, 0);

  db::Store store = db::Store::open(dir / "callbacks.db", db::OpenMode{false});
  const db::RowId id = *store.latestCampaignId();
  std::map<db::RowId, int> unit_of;
  for (const db::TrialRow& r : store.trials(id)) unit_of[r.id] = r.unit;
  ASSERT_EQ(unit_of.size(), 6u);  // 3 units × (1 azimuth × 2 algorithms)
  std::map<db::RowId, int> times_done;
  for (const auto& [trial, unit] : done) {
    ASSERT_EQ(unit_of.count(trial), 1u) << "trial_done for row " << trial << ", not one of the campaign's";
    EXPECT_EQ(unit, unit_of.at(trial)) << "row " << trial;
    ++times_done[trial];
  }
  EXPECT_EQ(times_done.size(), unit_of.size());
  for (const auto& [trial, n] : times_done) EXPECT_EQ(n, 1) << "row " << trial;
  for (int u = 0; u < 3; ++u) {
    for (int t = 0; t < 2; ++t) EXPECT_GT(live[std::make_pair(u, t)], 0) << "unit " << u << " trial " << t;
  }
  // What a display was told against what `nfbench report --events` reads: the same events (the
  // units' own ones are stored with their trial, so the order across units may differ).
  using Line = std::tuple<int, std::string, std::string, bool>;
  const auto line = [](const db::EventRecord& e) {
    return Line{e.unit.value_or(-1), e.kind, e.message, e.severity == db::EventSeverity::kAlarm};
  };
  std::vector<Line> told;
  for (const db::EventRecord& e : shown) told.push_back(line(e));
  std::vector<Line> kept;
  for (const db::StoredEvent& e : store.events(id)) kept.push_back(line(e.event));
  std::sort(told.begin(), told.end());
  std::sort(kept.begin(), kept.end());
  EXPECT_EQ(told, kept);
  EXPECT_GT(std::count_if(kept.begin(), kept.end(), [](const Line& l) { return std::get<0>(l) == 2; }), 0)
      << "no event names unit 3";
}

TEST(Units, TheReportHasEachUnitsOwnTablesAndTheirComparison) {
  testing::TempDir dir;
  json doc = withUnits(2);
  doc["units"][1]["imu"] = {{"id_offset", 16}};
  doc["azimuths_deg"] = {0};
  ASSERT_TRUE(runInto(doc, dir / "r.db").completed);
  db::Store store = db::Store::open(dir / "r.db", db::OpenMode{false});
  const StoredReport r = loadStoredReport(store, std::nullopt, 1);
  ASSERT_EQ(r.units.size(), 2u);
  const auto rows = results(dir / "r.db");
  for (const UnitReport& u : r.units) {
    EXPECT_EQ(u.report.info.unit_under_test.serial, u.unit.serial);
    ASSERT_EQ(u.report.trials.size(), 2u);
    for (const TrialOutcome& t : u.report.trials) {
      EXPECT_EQ(t.final_heading_deg, rows.at({u.unit.unit, t.index}).final_heading_deg);
    }
  }
  // `report` is the chosen unit's.
  EXPECT_EQ(r.report.info.unit_under_test.serial, "SN-101");
  const std::string table = formatUnitComparison(r);
  EXPECT_NE(table.find("1 SN-100"), std::string::npos) << table;
  EXPECT_NE(table.find("2 SN-101"), std::string::npos) << table;
  for (const UnitReport& u : r.units) EXPECT_NE(table.find(u.verdict.word), std::string::npos) << table;
  EXPECT_THROW(loadStoredReport(store, std::nullopt, 2), std::runtime_error);
}

// A database of the previous schema (7) opens, is migrated, and reports its campaign as before:
// one unit, every trial unit 0.
TEST(UnitsStore, ADatabaseOfThePreviousSchemaOpensAndReportsItsCampaignAsOneUnit) {
  testing::TempDir dir;
  json doc = basePlan();
  doc["unit_under_test"] = {{"serial", "OLD-1"}};
  ASSERT_TRUE(runInto(doc, dir / "old.db").completed);
  std::string before;
  {
    db::Store store = db::Store::open(dir / "old.db", db::OpenMode{false});
    before = formatMarkdown(loadStoredReport(store).report);
  }
  {
    // What schema 7 had: no units table, no unit columns, the plan order unique per campaign.
    SQLite::Database db(dir / "old.db", SQLite::OPEN_READWRITE);
    db.exec(R"sql(
DROP INDEX trials_plan_order;
CREATE UNIQUE INDEX trials_plan_order ON trials(campaign_id, trial_index)
  WHERE derived_from_trial_id IS NULL;
DROP TABLE campaign_units;
ALTER TABLE trials DROP COLUMN unit;
ALTER TABLE events DROP COLUMN unit;
)sql");
    db.exec("PRAGMA user_version = " + std::to_string(db::kSchemaVersion - 1));
  }
  db::Store store = db::Store::open(dir / "old.db");
  EXPECT_EQ(store.schemaVersion(), db::kSchemaVersion);
  const StoredReport after = loadStoredReport(store);
  EXPECT_TRUE(after.units.empty());
  EXPECT_EQ(formatMarkdown(after.report), before);
  for (const db::TrialRow& r : store.trials(after.campaign_id)) EXPECT_EQ(r.unit, 0);
}

}  // namespace
}  // namespace nf::bench
