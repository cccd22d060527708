// Store behaviour: create/open/reopen, campaigns, trial life cycle, pendingTrials, the atomicity of
// finishTrial, derived (reprocessed) results, and the side tables.
#include <gtest/gtest.h>

#include <cmath>

#include <SQLiteCpp/SQLiteCpp.h>
#include <signal.h>  // NOLINT(modernize-deprecated-headers): kill() is POSIX, declared by <signal.h> only
#include <sys/wait.h>
#include <unistd.h>

#include <fstream>
#include <stdexcept>

#include "nf/database/store.h"
#include "store_test_util.h"

namespace nf::db {
namespace {

using testing::samplePlan;
using testing::sampleRecord;
using testing::ScratchDir;

std::int64_t count(const std::string& path, const char* sql, std::int64_t id) {
  SQLite::Database db(path, SQLite::OPEN_READONLY);
  SQLite::Statement st(db, sql);
  st.bind(1, id);
  st.executeStep();
  return st.getColumn(0).getInt64();
}

TEST(Store, CreateSetsWalForeignKeysApplicationIdAndVersion) {
  ScratchDir dir;
  const std::string path = dir.file("bench.db");
  {
    Store s = Store::open(path);
    EXPECT_EQ(s.schemaVersion(), kSchemaVersion);
  }
  SQLite::Database raw(path, SQLite::OPEN_READONLY);
  EXPECT_EQ(raw.execAndGet("PRAGMA journal_mode").getString(), "wal");
  EXPECT_EQ(raw.execAndGet("PRAGMA application_id").getInt(), kApplicationId);
  EXPECT_EQ(raw.execAndGet("PRAGMA user_version").getInt(), kSchemaVersion);
  // "NFB1" at offset 68 of the header (sqlite.org/fileformat.html §1.3): what file(1) would see.
  const auto bytes = testing::readBytes(path);
  ASSERT_GE(bytes.size(), 72u);
  EXPECT_EQ(std::string(bytes.begin() + 68, bytes.begin() + 72), "NFB1");
}

TEST(Store, ReopenKeepsCampaignProvenanceAndDevices) {
  ScratchDir dir;
  const std::string path = dir.file("bench.db");
  RowId id = 0;
  {
    Store s = Store::open(path);
    id = s.createCampaign(testing::sampleCampaign());
    s.setCampaignStatus(id, CampaignStatus::kRunning);
  }
  Store s = Store::open(path, {false, true, 1000});
  EXPECT_TRUE(s.readOnly());
  const auto c = s.campaign(id);
  ASSERT_TRUE(c);
  EXPECT_EQ(c->name, "bench A");
  EXPECT_EQ(c->plan_json, testing::sampleCampaign().plan_json);
  EXPECT_EQ(c->parameters_json, R"({"imu":"reference"})");
  EXPECT_EQ(c->provenance.nfbench_version, "v0.1.0-42-gdeadbee");
  EXPECT_EQ(c->provenance.host, "bench-pc");
  EXPECT_EQ(c->provenance.started_utc, "2026-12-13T10:00:00.000Z");
  ASSERT_EQ(c->provenance.devices.size(), 2u);
  EXPECT_EQ(c->provenance.devices[1].role, "imu");
  EXPECT_EQ(c->provenance.devices[1].identity, "sim CAN IMU serial 7");
  EXPECT_EQ(c->status, CampaignStatus::kRunning);
  EXPECT_EQ(c->created_utc.size(), std::string("2026-12-13T10:00:00.000Z").size());
  EXPECT_EQ(s.latestCampaignId(), id);
  EXPECT_FALSE(s.campaign(id + 1));
}

TEST(Store, CampaignListAndLatest) {
  Store s = Store::open(":memory:");
  EXPECT_FALSE(s.latestCampaignId());
  const RowId a = s.createCampaign(testing::sampleCampaign("a"));
  const RowId b = s.createCampaign(testing::sampleCampaign("b"));
  const auto all = s.campaigns();
  ASSERT_EQ(all.size(), 2u);
  EXPECT_EQ(all[0].id, a);
  EXPECT_EQ(all[1].name, "b");
  EXPECT_EQ(s.latestCampaignId(), b);
  EXPECT_THROW(s.setCampaignStatus(b + 7, CampaignStatus::kPaused), StoreError);
}

TEST(Store, BadJsonNamesTheField) {
  Store s = Store::open(":memory:");
  NewCampaign c = testing::sampleCampaign();
  c.plan_json = "{\"azimuths_deg\": [0, 90";
  try {
    s.createCampaign(c);
    FAIL() << "accepted bad JSON";
  } catch (const StoreError& e) {
    EXPECT_EQ(e.kind(), StoreErrorKind::kInvalidArgument);
    EXPECT_STREQ(e.what(), "plan_json is not valid JSON");
  }
  EXPECT_TRUE(s.campaigns().empty());
}

TEST(Store, StatusNamesRoundTripAndRefuseUnknown) {
  for (auto st : {CampaignStatus::kPlanned, CampaignStatus::kRunning, CampaignStatus::kPaused,
                  CampaignStatus::kCompleted, CampaignStatus::kAborted}) {
    EXPECT_EQ(campaignStatusFromString(toString(st)), st);
  }
  EXPECT_STREQ(toString(ReferenceSource::kMeanOfTrials), "mean-of-trials");
  try {
    trialStatusFromString("done");
    FAIL();
  } catch (const StoreError& e) {
    EXPECT_STREQ(e.what(), "trial status 'done' is not one of planned, running, finished, failed, aborted");
  }
}

TEST(Store, PlannedTrialsInOneTransactionRefuseDuplicateIndex) {
  Store s = Store::open(":memory:");
  const RowId c = s.createCampaign(testing::sampleCampaign());
  auto plan = samplePlan(4);
  plan.push_back(plan[1]);  // index 1 twice
  try {
    s.insertPlannedTrials(c, plan);
    FAIL();
  } catch (const StoreError& e) {
    EXPECT_EQ(e.kind(), StoreErrorKind::kInvalidArgument);
    EXPECT_NE(std::string(e.what()).find("trial index 1 is already planned"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(s.trials(c).empty()) << "the first four rows must have been rolled back";
  const auto ids = s.insertPlannedTrials(c, samplePlan(4));
  ASSERT_EQ(ids.size(), 4u);
  const auto rows = s.trials(c);
  ASSERT_EQ(rows.size(), 4u);
  EXPECT_EQ(rows[3].id, ids[3]);
  EXPECT_EQ(rows[3].algorithm, "continuous");
  EXPECT_DOUBLE_EQ(rows[3].azimuth_deg, 270.0);
  EXPECT_EQ(rows[3].status, TrialStatus::kPlanned);
  EXPECT_EQ(rows[3].attempts, 0);
  EXPECT_THROW(s.insertPlannedTrials(c + 1, samplePlan(1)), StoreError);
}

TEST(Store, PendingTrialsSemantics) {
  Store s = Store::open(":memory:");
  const RowId c = s.createCampaign(testing::sampleCampaign());
  const auto ids = s.insertPlannedTrials(c, samplePlan(6));
  s.markRunning(ids[0], 1);
  s.finishTrial(sampleRecord(ids[0], 0, 10, 3));
  s.markRunning(ids[1], 1);
  s.markFailed(ids[1], "CAN timeout");
  s.markRunning(ids[2], 3);
  s.markFailed(ids[2], "turntable fault 2");
  s.markRunning(ids[3], 1);
  s.markAborted(ids[3], "operator abort");
  s.markRunning(ids[4], 2);  // the process died here: still 'running'

  auto ids_of = [](const std::vector<TrialRow>& rows) {
    std::vector<RowId> out;
    for (const auto& r : rows) out.push_back(r.id);
    return out;
  };
  EXPECT_EQ(ids_of(s.pendingTrials(c, 3)), (std::vector<RowId>{ids[1], ids[3], ids[4], ids[5]}));
  EXPECT_EQ(ids_of(s.pendingTrials(c)), (std::vector<RowId>{ids[1], ids[2], ids[3], ids[4], ids[5]}));
  EXPECT_EQ(ids_of(s.pendingTrials(c, 1)), (std::vector<RowId>{ids[3], ids[4], ids[5]}));
  const auto pending = s.pendingTrials(c, 3);
  EXPECT_EQ(pending[0].status, TrialStatus::kFailed);
  EXPECT_EQ(pending[0].attempts, 1);
  EXPECT_EQ(pending[0].last_error, "CAN timeout");
  EXPECT_EQ(pending[2].status, TrialStatus::kRunning);
  EXPECT_EQ(pending[2].attempts, 2);
  EXPECT_EQ(s.trial(ids[2])->attempts, 3);
}

TEST(Store, FinishedTrialIsStoredOnceAndCannotBeReopened) {
  ScratchDir dir;
  const std::string path = dir.file("bench.db");
  Store s = Store::open(path);
  const RowId c = s.createCampaign(testing::sampleCampaign());
  const RowId t = s.insertPlannedTrials(c, samplePlan(1))[0];
  s.markRunning(t, 1);
  s.finishTrial(sampleRecord(t, 1));
  for (auto attempt : {0, 1}) {
    try {
      if (attempt == 0) s.finishTrial(sampleRecord(t, 1));
      if (attempt == 1) s.markRunning(t, 2);
      FAIL();
    } catch (const StoreError& e) {
      EXPECT_EQ(e.kind(), StoreErrorKind::kConflict);
      EXPECT_NE(std::string(e.what()).find("trial " + std::to_string(t) + " is already finished"), std::string::npos);
    }
  }
  EXPECT_THROW(s.markFailed(t, "x"), StoreError);
  EXPECT_EQ(s.trialResult(t)->started_utc, "2026-12-13T10:00:00.000Z");
  EXPECT_EQ(count(path, "SELECT count(*) FROM trial_series WHERE trial_id = ?", t), 60);
  EXPECT_EQ(count(path, "SELECT count(*) FROM imu_recordings WHERE trial_id = ?", t), 3);
  EXPECT_EQ(s.trial(t)->status, TrialStatus::kFinished);
}

TEST(Store, ResultColumnsSeriesBusLogAndEventsRoundTrip) {
  Store s = Store::open(":memory:");
  const RowId c = s.createCampaign(testing::sampleCampaign());
  const auto ids = s.insertPlannedTrials(c, samplePlan(3));
  for (int k = 0; k < 3; ++k) {
    s.markRunning(ids[static_cast<std::size_t>(k)], 1);
    s.finishTrial(sampleRecord(ids[static_cast<std::size_t>(k)], k + 1));  // k+1 = 3: no converge time
  }
  const auto rows = s.finishedTrials(c);
  ASSERT_EQ(rows.size(), 3u);
  const TrialResultRecord want = sampleRecord(ids[1], 2);
  const StoredResult& r = rows[1].result;
  EXPECT_EQ(rows[1].row.id, ids[1]);
  EXPECT_EQ(r.final_heading_deg, want.result.final_heading_deg);
  EXPECT_EQ(r.heading_sigma_deg, want.result.heading_sigma_deg);
  EXPECT_EQ(r.reference_heading_deg, 40.0);
  EXPECT_EQ(r.reference_source, ReferenceSource::kTruth);
  EXPECT_EQ(r.heading_error_deg, want.result.heading_error_deg);
  EXPECT_EQ(r.converge_time_s, std::optional<double>(102.0));
  EXPECT_EQ(rows[2].result.converge_time_s, std::nullopt);
  EXPECT_EQ(r.predicted_sigma_deg, std::optional<double>(0.07));
  EXPECT_EQ(r.integrity.frames, 1002);
  EXPECT_EQ(r.integrity.samples, 902);
  EXPECT_EQ(r.integrity.gaps, 6);
  EXPECT_EQ(r.integrity.max_gap_s, 0.25);
  EXPECT_EQ(r.integrity.jitter_rms_s, 1e-4);
  EXPECT_EQ(r.integrity.bad_lines, 72);  // (v3) malformed transport lines
  EXPECT_EQ(r.started_utc, "2026-12-13T10:00:00.000Z");
  EXPECT_EQ(r.duration_s, 600.0);
  EXPECT_EQ(r.gates_json, want.result.gates_json);
  EXPECT_EQ(r.notes, "trial 2");
  EXPECT_EQ(s.trialResult(ids[1])->final_heading_deg, want.result.final_heading_deg);

  const auto series = s.trialSeries(ids[1]);
  ASSERT_EQ(series.size(), want.series.size());
  EXPECT_EQ(series[9].t_s, 10.0);
  EXPECT_EQ(series[9].heading_deg, want.series[9].heading_deg);
  EXPECT_EQ(series[9].sigma_deg, 1.0);

  const auto log = s.busLog(ids[1]);
  ASSERT_TRUE(log);
  EXPECT_EQ(log->format, "candump-l");
  EXPECT_EQ(log->data, want.bus_log->data);

  const auto ev = s.events(c);
  ASSERT_EQ(ev.size(), 3u);
  EXPECT_EQ(ev[1].trial_id, ids[1]);
  EXPECT_EQ(ev[1].event.kind, "info");
  EXPECT_EQ(ev[1].event.message, "trial 2 done");
  EXPECT_EQ(s.recordingInfo(ids[1]).samples, 1500u);
}

// A database file at `path` holding one campaign with one finished trial; returns the trial's id.
RowId fileWithOneFinishedTrial(const std::string& path) {
  Store s = Store::open(path);
  const RowId c = s.createCampaign(testing::sampleCampaign());
  const RowId trial = s.insertPlannedTrials(c, samplePlan(1)).front();
  s.markRunning(trial, 1);
  s.finishTrial(sampleRecord(trial, 1));
  return trial;
}

TEST(Store, NullResultNumbersReadAsNaNNotZero) {
  // A damaged or hand-edited file: SQLite would give 0.0 for NULL, a perfect heading error.
  testing::ScratchDir dir;
  const std::string path = dir.file("null.db");
  const RowId trial = fileWithOneFinishedTrial(path);
  {
    SQLite::Database db(path, SQLite::OPEN_READWRITE);
    db.exec("UPDATE trials SET heading_error_deg = NULL, final_heading_deg = NULL, heading_sigma_deg = NULL");
  }
  const Store s = Store::open(path, {false, true, 100});
  const std::optional<StoredResult> r = s.trialResult(trial);
  ASSERT_TRUE(r);
  EXPECT_TRUE(std::isnan(r->heading_error_deg));
  EXPECT_TRUE(std::isnan(r->final_heading_deg));
  EXPECT_TRUE(std::isnan(r->heading_sigma_deg));
  EXPECT_EQ(r->reference_heading_deg, 40.0);
}

TEST(Store, UnknownRecordingEncodingIsRefused) {
  testing::ScratchDir dir;
  const std::string path = dir.file("enc.db");
  const RowId trial = fileWithOneFinishedTrial(path);
  ASSERT_FALSE(Store::open(path, {false, true, 100}).readRecording(trial).empty());
  {
    SQLite::Database db(path, SQLite::OPEN_READWRITE);
    db.exec("UPDATE imu_recordings SET encoding = 2 WHERE chunk_index = 0");
  }
  const Store s = Store::open(path, {false, true, 100});
  try {
    (void)s.readRecording(trial);
    FAIL() << "read a chunk of encoding 2";
  } catch (const StoreError& e) {
    EXPECT_EQ(e.kind(), StoreErrorKind::kCorrupt);
    EXPECT_EQ(std::string(e.what()), "database '" + path + "': trial " + std::to_string(trial) +
                                         " recording chunk 0: encoding column 2 is not one this nfbench reads (1)");
  }
}

TEST(Store, EmptyStartTimeKeepsTheOneOfMarkRunning) {
  Store s = Store::open(":memory:");
  const RowId c = s.createCampaign(testing::sampleCampaign());
  const RowId t = s.insertPlannedTrials(c, samplePlan(1))[0];
  s.markRunning(t, 1);
  auto rec = sampleRecord(t, 1, 10, 2);
  rec.result.started_utc.clear();
  s.finishTrial(rec);
  const std::string started = s.trialResult(t)->started_utc;
  EXPECT_EQ(started.size(), 24u) << started;
  EXPECT_NE(started, "2026-12-13T10:00:00.000Z");
  EXPECT_LE(started, nowUtc());
}

TEST(Store, FinishTrialIsAllOrNothing) {
  ScratchDir dir;
  const std::string path = dir.file("bench.db");
  Store s = Store::open(path);
  const RowId c = s.createCampaign(testing::sampleCampaign());
  const RowId t = s.insertPlannedTrials(c, samplePlan(1))[0];
  s.markRunning(t, 1);
  {
    // The event insert is finishTrial's last statement: make SQLite itself fail it, after the
    // result row, series, IMU chunks and bus log were written in the same transaction.
    SQLite::Database raw(path, SQLite::OPEN_READWRITE);
    raw.exec("CREATE TRIGGER fail_events BEFORE INSERT ON events BEGIN SELECT RAISE(ABORT, 'injected'); END");
  }
  try {
    s.finishTrial(sampleRecord(t, 5));
    FAIL() << "the injected failure did not surface";
  } catch (const StoreError& e) {
    EXPECT_NE(std::string(e.what()).find("injected"), std::string::npos) << e.what();
  }
  EXPECT_EQ(s.trial(t)->status, TrialStatus::kRunning);
  EXPECT_FALSE(s.trialResult(t));
  EXPECT_EQ(count(path, "SELECT count(*) FROM trial_series WHERE trial_id = ?", t), 0);
  EXPECT_EQ(count(path, "SELECT count(*) FROM imu_recordings WHERE trial_id = ?", t), 0);
  EXPECT_EQ(count(path, "SELECT count(*) FROM trial_bus_logs WHERE trial_id = ?", t), 0);
  EXPECT_EQ(count(path, "SELECT count(*) FROM trials WHERE id = ? AND final_heading_deg IS NOT NULL", t), 0);

  // A bad sample is refused before the transaction: nothing either.
  auto bad = sampleRecord(t, 5);
  bad.raw_samples[1234].dtheta.y() = std::numeric_limits<double>::quiet_NaN();
  try {
    s.finishTrial(bad);
    FAIL();
  } catch (const StoreError& e) {
    EXPECT_EQ(e.kind(), StoreErrorKind::kInvalidArgument);
    EXPECT_NE(std::string(e.what()).find("dtheta.y is not finite"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("chunk 2"), std::string::npos) << e.what();
  }

  {
    SQLite::Database raw(path, SQLite::OPEN_READWRITE);
    raw.exec("DROP TRIGGER fail_events");
  }
  s.finishTrial(sampleRecord(t, 5));
  EXPECT_EQ(s.trialSeries(t).size(), 60u);
  EXPECT_EQ(s.readRecording(t).size(), 1500u);
  EXPECT_TRUE(s.integrityOk());
}

// An auditor reads the trail in the order things happened: a line stored late with its own earlier
// time (the desktop app's held operator lines) comes before what it caused; equal times keep the
// order they were stored in.
TEST(Store, EventsComeInTimeOrderWhateverOrderTheyWereStoredIn) {
  Store s = Store::open(":memory:");
  const RowId c = s.createCampaign(testing::sampleCampaign());
  s.addEvent(c, std::nullopt, {"2026-12-25T00:20:54.599Z", "abort", "aborted by SIGHUP sent to the program"});
  s.addEvent(c, std::nullopt, {"2026-12-25T00:20:55.000Z", "campaign", "second at the same time"});
  s.addEvent(c, std::nullopt, {"2026-12-25T00:20:54.597Z", "abort", "SIGHUP received"});
  s.addEvent(c, std::nullopt, {"2026-12-25T00:20:55.000Z", "campaign", "third at the same time"});
  std::vector<std::string> order;
  for (const StoredEvent& e : s.events(c)) order.push_back(e.event.message);
  const std::vector<std::string> want = {"SIGHUP received", "aborted by SIGHUP sent to the program",
                                         "second at the same time", "third at the same time"};
  EXPECT_EQ(order, want);
}

TEST(Store, ForeignKeysAreEnforced) {
  Store s = Store::open(":memory:");
  const RowId c = s.createCampaign(testing::sampleCampaign());
  try {
    s.addEvent(c, RowId{999}, {"", "fault", "no such trial"});
    FAIL();
  } catch (const StoreError& e) {
    EXPECT_EQ(e.kind(), StoreErrorKind::kConflict);
    EXPECT_NE(std::string(e.what()).find("FOREIGN KEY"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(s.events(c).empty());
  try {
    s.addEvent(c + 1, std::nullopt, {"", "fault", "x"});
    FAIL();
  } catch (const StoreError& e) {
    EXPECT_EQ(e.kind(), StoreErrorKind::kNoSuchRow);
  }
}

TEST(Store, DerivedResultLinksToOriginalAndSharesItsRawData) {
  Store s = Store::open(":memory:");
  const RowId c = s.createCampaign(testing::sampleCampaign());
  const auto ids = s.insertPlannedTrials(c, samplePlan(2));
  s.markRunning(ids[0], 1);
  s.finishTrial(sampleRecord(ids[0], 0));

  DerivedResult d;
  d.algorithm = "continuous-ext";
  d.tuning_json = R"({"velocity_meas_sigma":0.002})";
  d.result = sampleRecord(ids[0], 9).result;
  d.series = {{1.0, 1.0, 1.0}, {2.0, 2.0, 0.5}};
  const RowId derived = s.insertDerivedResult(ids[0], d);

  const auto row = s.trial(derived);
  ASSERT_TRUE(row);
  EXPECT_EQ(row->derived_from_trial_id, ids[0]);
  EXPECT_EQ(row->index, 0);
  EXPECT_EQ(row->algorithm, "continuous-ext");
  EXPECT_EQ(row->tuning_json, d.tuning_json);
  EXPECT_EQ(row->status, TrialStatus::kFinished);
  EXPECT_EQ(s.trialSeries(derived).size(), 2u);

  const auto a = s.readRecording(ids[0]);
  const auto b = s.readRecording(derived);
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(a.back().dtheta, b.back().dtheta);

  EXPECT_EQ(s.finishedTrials(c).size(), 1u);
  const auto with = s.finishedTrials(c, true);
  ASSERT_EQ(with.size(), 2u);
  EXPECT_EQ(with[1].row.id, derived);
  EXPECT_EQ(with[1].result.final_heading_deg, d.result.final_heading_deg);
  EXPECT_EQ(s.trials(c).size(), 2u) << "derived rows are not plan trials";
  EXPECT_EQ(s.pendingTrials(c).size(), 1u);
  ASSERT_EQ(s.derivedTrials(ids[0]).size(), 1u);
  EXPECT_THROW(s.insertDerivedResult(derived, d), StoreError);
  EXPECT_THROW(s.insertDerivedResult(12345, d), StoreError);
}

TEST(Store, AllanCurvesNoiseFitsAndPlots) {
  Store s = Store::open(":memory:");
  const RowId c = s.createCampaign(testing::sampleCampaign());
  AllanCurveRecord curve{
      "east gyro raw", c, std::nullopt, "deg/h", {{0.01, 3.0, 2.5, 3.6, 59999}, {0.02, 2.1, 1.8, 2.5, 29998}}};
  s.storeAllanCurve(curve);
  s.storeAllanCurve({"global", std::nullopt, std::nullopt, "deg/h", {{1.0, 0.1, 0.09, 0.11, 10}}});
  const auto curves = s.allanCurves(c);
  ASSERT_EQ(curves.size(), 1u);
  EXPECT_EQ(curves[0].dataset, "east gyro raw");
  ASSERT_EQ(curves[0].points.size(), 2u);
  EXPECT_EQ(curves[0].points[1].n, 29998);
  EXPECT_EQ(curves[0].points[1].adev_hi, 2.5);
  EXPECT_EQ(s.allanCurves(std::nullopt).size(), 2u);

  s.storeNoiseFit({"east gyro raw",
                   c,
                   std::nullopt,
                   {{"arw", 0.005, 0.004, 0.006, "deg/sqrt(h)"}, {"rrw", 0.01, 0.0, 0.02, "deg/h/sqrt(h)"}}});
  const auto fits = s.noiseFits(c);
  ASSERT_EQ(fits.size(), 1u);
  ASSERT_EQ(fits[0].terms.size(), 2u);
  EXPECT_EQ(fits[0].terms[1].term, "rrw");
  EXPECT_EQ(fits[0].terms[0].unit, "deg/sqrt(h)");

  PlotRecord plot;
  plot.campaign_id = c;
  plot.kind = "allan";
  plot.format = "svg";
  plot.data = {'<', 's', 'v', 'g', '/', '>'};
  s.storePlot(plot);
  const auto plots = s.plots(c);
  ASSERT_EQ(plots.size(), 1u);
  EXPECT_EQ(plots[0].data, plot.data);
  plot.format = "gif";
  try {
    s.storePlot(plot);
    FAIL();
  } catch (const StoreError& e) {
    EXPECT_STREQ(e.what(), "plot format 'gif' is not one of png, svg, pdf");
  }
}

TEST(Store, ReadOnlyStoreRefusesEveryWriteAndLeavesTheFile) {
  ScratchDir dir;
  const std::string path = dir.file("bench.db");
  RowId c = 0;
  RowId t = 0;
  {
    Store s = Store::open(path);
    c = s.createCampaign(testing::sampleCampaign());
    t = s.insertPlannedTrials(c, samplePlan(1))[0];
  }
  const auto before = testing::snapshot(path);
  Store s = Store::open(path, {false, true, 1000});
  EXPECT_EQ(s.campaigns().size(), 1u);
  const auto expect_read_only = [&](auto&& write) {
    try {
      write();
      FAIL() << "a write went through a read-only store";
    } catch (const StoreError& e) {
      EXPECT_EQ(e.kind(), StoreErrorKind::kReadOnly);
      EXPECT_NE(std::string(e.what()).find("is open read-only"), std::string::npos) << e.what();
    }
  };
  expect_read_only([&] { s.createCampaign(testing::sampleCampaign()); });
  expect_read_only([&] { s.setCampaignStatus(c, CampaignStatus::kAborted); });
  expect_read_only([&] { s.insertPlannedTrials(c, samplePlan(1)); });
  expect_read_only([&] { s.markRunning(t, 1); });
  expect_read_only([&] { s.finishTrial(sampleRecord(t, 1, 10, 2)); });
  expect_read_only([&] { s.markFailed(t, "x"); });
  expect_read_only([&] { s.addEvent(c, std::nullopt, {"", "info", "x"}); });
  expect_read_only([&] { s.storePlot({0, c, std::nullopt, "allan", "png", {1}}); });
  EXPECT_TRUE(testing::snapshot(path) == before);
}

TEST(Store, NowUtcIsIso8601) {
  const std::string t = nowUtc();
  ASSERT_EQ(t.size(), 24u) << t;
  EXPECT_EQ(t[4], '-');
  EXPECT_EQ(t[10], 'T');
  EXPECT_EQ(t[19], '.');
  EXPECT_EQ(t.back(), 'Z');
  EXPECT_FALSE(hostName().empty());
}

// A child process that takes `resource` in `path` and waits on a pipe (closed by the parent to let
// it go, or killed); the parent learns it holds the lock when it reads one byte.
struct LockingChild {
  pid_t pid = -1;
  int release_fd = -1;
  LockingChild(const std::string& path, const std::string& resource) {
    int ready[2];
    int release[2];
    if (pipe(ready) != 0 || pipe(release) != 0) throw std::runtime_error("pipe");
    pid = fork();
    if (pid == 0) {
      close(ready[0]);
      close(release[1]);
      Store child = Store::open(path);
      const bool taken = !child.tryLock(resource).has_value();
      const char c = taken ? 'y' : 'n';
      if (write(ready[1], &c, 1) != 1) _exit(3);
      char x;
      (void)!read(release[0], &x, 1);
      child.unlock(resource);
      _exit(0);
    }
    close(ready[1]);
    close(release[0]);
    release_fd = release[1];
    char c = 0;
    if (read(ready[0], &c, 1) != 1 || c != 'y') throw std::runtime_error("child did not take the lock");
    close(ready[0]);
  }
  void release() {
    close(release_fd);
    waitpid(pid, nullptr, 0);
  }
  void kill9() {
    ::kill(pid, SIGKILL);
    waitpid(pid, nullptr, 0);
    close(release_fd);
  }
};

TEST(Store, ALockIsOwnedByOneLiveProcessAtATime) {
  ScratchDir dir;
  const std::string path = dir.file("lock.db");
  Store s = Store::open(path);
  const RowId c = s.createCampaign(testing::sampleCampaign());
  LockingChild child(path, "campaign:1");
  const std::optional<LockHolder> holder = s.tryLock("campaign:1", c);
  ASSERT_TRUE(holder);
  EXPECT_EQ(holder->pid, child.pid);
  EXPECT_EQ(holder->host, hostName());
  EXPECT_FALSE(holder->process_start.empty());
  EXPECT_FALSE(s.tryLock("turntable:tcp://10.0.0.1:502"));  // another resource is free
  child.release();                                          // it unlocks on its way out
  EXPECT_FALSE(s.tryLock("campaign:1", c));
  EXPECT_FALSE(s.tryLock("campaign:1", c)) << "taking a lock this process holds again";
  ASSERT_EQ(s.locks().size(), 2u);
  EXPECT_EQ(s.locks()[0].pid, static_cast<std::int64_t>(getpid()));
  s.unlock("campaign:1");
  EXPECT_EQ(s.locks().size(), 1u);
}

TEST(Store, AStaleLockOfThisHostIsTakenOver) {
  ScratchDir dir;
  const std::string path = dir.file("stale.db");
  Store s = Store::open(path);
  LockingChild child(path, "campaign:7");
  ASSERT_TRUE(s.tryLock("campaign:7"));
  child.kill9();  // dies holding it
  EXPECT_FALSE(s.tryLock("campaign:7"));
  EXPECT_EQ(s.locks().at(0).pid, static_cast<std::int64_t>(getpid()));

  // A pid in use by a later process (the holder's pid recycled, or a reboot): its start differs.
  LockHolder recycled = thisProcess();
  recycled.process_start = "other-boot:1";
  EXPECT_TRUE(holderIsGone(recycled));
  EXPECT_FALSE(holderIsGone(thisProcess()));
  LockHolder remote = thisProcess();
  remote.host = hostName() + "-elsewhere";
  remote.process_start = "another-boot:1:another-machine";
  remote.pid = 999999999;
  EXPECT_FALSE(holderIsGone(remote)) << "another machine's process cannot be checked from here";
}

std::string firstLine(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  return line;
}

// A pid that ran and is gone: a child that exits at once, reaped.
std::int64_t deadPid() {
  const pid_t pid = fork();
  if (pid == 0) _exit(0);
  waitpid(pid, nullptr, 0);
  return pid;
}

// A lock row as a crashed nfbench of some machine, boot and host name left it.
void insertLock(const std::string& path, const std::string& resource, std::int64_t pid, const std::string& host,
                const std::string& process_start) {
  SQLite::Database raw(path, SQLite::OPEN_READWRITE);
  SQLite::Statement st(raw,
                       "INSERT INTO locks (resource, campaign_id, pid, host, process_start, acquired_utc) "
                       "VALUES (?, NULL, ?, ?, ?, '2026-12-16T10:00:00.000Z')");
  st.bind(1, resource);
  st.bind(2, pid);
  st.bind(3, host);
  st.bind(4, process_start);
  st.exec();
}

// Regression: the holder is this machine's by its machine id and boot id, whatever the host
// was called when it took the lock, so a crashed run's lock does not outlive a rename.
TEST(Store, AStaleLockOfThisMachineIsTakenOverWhateverTheHostWasCalled) {
  const std::string boot = firstLine("/proc/sys/kernel/random/boot_id");
  const std::string machine = firstLine("/etc/machine-id");
  if (boot.empty() || machine.empty()) GTEST_SKIP() << "no boot id or /etc/machine-id here";
  ScratchDir dir;
  const std::string path = dir.file("renamed.db");
  { Store::open(path); }
  // This boot, a dead pid, the host's old name.
  const std::int64_t dead = deadPid();
  insertLock(path, "turntable:tcp:local:502", dead, "bench-pc-old-name", boot + ":12345:" + machine);
  // An earlier boot of this machine under its old name: the pid is alive now (this test), but it
  // is not the process that took the lock.
  insertLock(path, "campaign:1", getpid(), "bench-pc-old-name", "00000000-0000-0000-0000-000000000000:1:" + machine);
  // Another machine that happens to share the host name, its process not checkable from here.
  insertLock(path, "imu:slcan:char:166:0", dead, hostName(), "11111111-1111-1111-1111-111111111111:1:0123abcd");
  Store s = Store::open(path);
  const std::vector<LockHolder> held = s.locks();
  ASSERT_EQ(held.size(), 3u);
  EXPECT_EQ(staleReason(held[2]), "pid " + std::to_string(dead) + " is not running");  // turntable:…
  EXPECT_EQ(staleReason(held[0]), "this host has restarted since (another boot id)");  // campaign:1
  EXPECT_EQ(staleReason(held[1]), "");                                                 // imu:…
  EXPECT_FALSE(s.tryLock("turntable:tcp:local:502")) << "the renamed host's dead lock held";
  EXPECT_FALSE(s.tryLock("campaign:1")) << "the lock of an earlier boot held";
  const std::optional<LockHolder> other = s.tryLock("imu:slcan:char:166:0");
  ASSERT_TRUE(other) << "another machine's lock was broken";
  EXPECT_EQ(other->pid, dead);
  // Taken by this process under this host's name, released by it whatever the name is by then.
  EXPECT_EQ(s.locks()[2].host, hostName());
  s.unlock("turntable:tcp:local:502");
  s.unlock("campaign:1");
  EXPECT_EQ(s.locks().size(), 1u);
}

TEST(Store, AnotherHostsLockHoldsUntilBroken) {
  ScratchDir dir;
  const std::string path = dir.file("remote.db");
  {
    Store s = Store::open(path);
    s.createCampaign(testing::sampleCampaign());
  }
  {
    SQLite::Database raw(path, SQLite::OPEN_READWRITE);
    raw.exec(
        "INSERT INTO locks (resource, campaign_id, pid, host, process_start, acquired_utc) "
        "VALUES ('campaign:1', 1, 4242, 'lab-pc-2', 'x:1', '2026-12-16T10:00:00.000Z')");
  }
  Store s = Store::open(path);
  const std::optional<LockHolder> holder = s.tryLock("campaign:1", 1);
  ASSERT_TRUE(holder);
  EXPECT_EQ(holder->host, "lab-pc-2");
  EXPECT_EQ(holder->pid, 4242);
  EXPECT_EQ(holder->acquired_utc, "2026-12-16T10:00:00.000Z");
  s.unlock("campaign:1");  // not ours: left alone
  EXPECT_TRUE(s.tryLock("campaign:1", 1));
  s.breakLock("campaign:1");
  EXPECT_FALSE(s.tryLock("campaign:1", 1));
}

}  // namespace
}  // namespace nf::db
