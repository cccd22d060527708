// Forward migration: a file written by a version-1 nfbench (frozen here, independent of the
// library's copy) opens as the current schema with its data intact, and its schema then equals a
// freshly created file's.
#include <gtest/gtest.h>

#include <SQLiteCpp/SQLiteCpp.h>

#include <set>

#include "nf/database/imu_recording.h"
#include "nf/database/store.h"
#include "store_test_util.h"

namespace nf::db {
namespace {

using testing::ScratchDir;

// The schema of nfbench database version 1, as released. Never edit.
constexpr const char* kVersion1Schema = R"sql(
PRAGMA application_id = 1313227313;
CREATE TABLE campaigns (
  id              INTEGER PRIMARY KEY,
  name            TEXT NOT NULL DEFAULT '',
  plan_json       TEXT NOT NULL,
  parameters_json TEXT NOT NULL,
  nfbench_version TEXT NOT NULL,
  host            TEXT NOT NULL,
  started_utc     TEXT NOT NULL,
  created_utc     TEXT NOT NULL,
  status          TEXT NOT NULL
                  CHECK (status IN ('planned', 'running', 'paused', 'completed', 'aborted'))
);
CREATE TABLE devices (
  id          INTEGER PRIMARY KEY,
  campaign_id INTEGER NOT NULL REFERENCES campaigns(id) ON DELETE CASCADE,
  role        TEXT NOT NULL,
  identity    TEXT NOT NULL
);
CREATE INDEX devices_campaign ON devices(campaign_id);
CREATE TABLE trials (
  id                    INTEGER PRIMARY KEY,
  campaign_id           INTEGER NOT NULL REFERENCES campaigns(id) ON DELETE CASCADE,
  trial_index           INTEGER NOT NULL,
  azimuth_deg           REAL NOT NULL,
  algorithm             TEXT NOT NULL,
  repeat                INTEGER NOT NULL,
  status                TEXT NOT NULL
                        CHECK (status IN ('planned', 'running', 'finished', 'failed', 'aborted')),
  attempts              INTEGER NOT NULL DEFAULT 0,
  last_error            TEXT NOT NULL DEFAULT '',
  started_utc           TEXT,
  finished_utc          TEXT,
  duration_s            REAL,
  final_heading_deg     REAL,
  heading_sigma_deg     REAL,
  reference_heading_deg REAL,
  reference_source      TEXT CHECK (reference_source IN ('truth', 'surveyed', 'mean-of-trials')),
  heading_error_deg     REAL,
  converge_time_s       REAL,
  predicted_sigma_deg   REAL,
  frames                INTEGER,
  samples               INTEGER,
  dropped               INTEGER,
  duplicated            INTEGER,
  out_of_order          INTEGER,
  crc_errors            INTEGER,
  bad_dlc               INTEGER,
  gaps                  INTEGER,
  max_gap_s             REAL,
  jitter_rms_s          REAL,
  gates_json            TEXT,
  notes                 TEXT
);
CREATE UNIQUE INDEX trials_plan_order ON trials(campaign_id, trial_index);
CREATE TABLE trial_series (
  trial_id    INTEGER NOT NULL REFERENCES trials(id) ON DELETE CASCADE,
  t_s         REAL NOT NULL,
  heading_deg REAL NOT NULL,
  sigma_deg   REAL NOT NULL
);
CREATE INDEX trial_series_trial ON trial_series(trial_id, t_s);
CREATE TABLE imu_recordings (
  id                  INTEGER PRIMARY KEY,
  trial_id            INTEGER NOT NULL REFERENCES trials(id) ON DELETE CASCADE,
  chunk_index         INTEGER NOT NULL,
  first_seq           INTEGER NOT NULL,
  sample_count        INTEGER NOT NULL,
  t0_s                REAL NOT NULL,
  sample_rate_hz      REAL NOT NULL,
  angle_lsb_rad       REAL NOT NULL,
  dv_lsb_m_s          REAL NOT NULL,
  table_angle_lsb_rad REAL NOT NULL,
  time_lsb_s          REAL NOT NULL,
  encoding            INTEGER NOT NULL,
  crc32               INTEGER NOT NULL,
  data                BLOB NOT NULL,
  UNIQUE (trial_id, chunk_index)
);
CREATE TABLE events (
  id          INTEGER PRIMARY KEY,
  campaign_id INTEGER NOT NULL REFERENCES campaigns(id) ON DELETE CASCADE,
  trial_id    INTEGER REFERENCES trials(id) ON DELETE CASCADE,
  time_utc    TEXT NOT NULL,
  kind        TEXT NOT NULL,
  message     TEXT NOT NULL
);
CREATE INDEX events_campaign ON events(campaign_id);
CREATE TABLE allan_curves (
  id          INTEGER PRIMARY KEY,
  dataset     TEXT NOT NULL,
  campaign_id INTEGER REFERENCES campaigns(id) ON DELETE CASCADE,
  trial_id    INTEGER REFERENCES trials(id) ON DELETE CASCADE,
  unit        TEXT NOT NULL,
  created_utc TEXT NOT NULL
);
CREATE TABLE allan_points (
  curve_id INTEGER NOT NULL REFERENCES allan_curves(id) ON DELETE CASCADE,
  tau_s    REAL NOT NULL,
  adev     REAL NOT NULL,
  adev_lo  REAL NOT NULL,
  adev_hi  REAL NOT NULL,
  n        INTEGER NOT NULL
);
CREATE INDEX allan_points_curve ON allan_points(curve_id, tau_s);
CREATE TABLE noise_fits (
  id          INTEGER PRIMARY KEY,
  dataset     TEXT NOT NULL,
  campaign_id INTEGER REFERENCES campaigns(id) ON DELETE CASCADE,
  trial_id    INTEGER REFERENCES trials(id) ON DELETE CASCADE,
  created_utc TEXT NOT NULL
);
CREATE TABLE noise_terms (
  fit_id INTEGER NOT NULL REFERENCES noise_fits(id) ON DELETE CASCADE,
  term   TEXT NOT NULL,
  value  REAL NOT NULL,
  lo     REAL NOT NULL,
  hi     REAL NOT NULL,
  unit   TEXT NOT NULL
);
CREATE INDEX noise_terms_fit ON noise_terms(fit_id);
CREATE TABLE plots (
  id          INTEGER PRIMARY KEY,
  campaign_id INTEGER REFERENCES campaigns(id) ON DELETE CASCADE,
  trial_id    INTEGER REFERENCES trials(id) ON DELETE CASCADE,
  kind        TEXT NOT NULL,
  format      TEXT NOT NULL CHECK (format IN ('png', 'svg', 'pdf')),
  data        BLOB NOT NULL,
  created_utc TEXT NOT NULL
);
PRAGMA user_version = 1;
)sql";

// What a version-1 bench wrote: a campaign, two trials (one finished, with its series and one IMU
// chunk in encoding 1), a device and an event.
constexpr const char* kVersion1Data = R"sql(
INSERT INTO campaigns VALUES (1, 'old', '{"repeats":1}', '{}', 'v0.0.9', 'lab-pc',
                              '2026-01-01T00:00:00.000Z', '2026-01-01T00:00:00.000Z', 'completed');
INSERT INTO devices (campaign_id, role, identity) VALUES (1, 'imu', 'serial 3');
INSERT INTO trials (id, campaign_id, trial_index, azimuth_deg, algorithm, repeat, status, attempts,
                    final_heading_deg, heading_sigma_deg, reference_heading_deg, reference_source,
                    heading_error_deg, frames, samples, dropped, duplicated, out_of_order,
                    crc_errors, bad_dlc, gaps, max_gap_s, jitter_rms_s, duration_s, gates_json, notes)
  VALUES (1, 1, 0, 0.0, 'fixed', 0, 'finished', 1, 12.5, 0.2, 12.4, 'surveyed', 0.1,
          10, 10, 0, 0, 0, 0, 0, 0, 0.0, 0.0, 600.0, '{}', 'v1 trial');
INSERT INTO trials (id, campaign_id, trial_index, azimuth_deg, algorithm, repeat, status)
  VALUES (2, 1, 1, 90.0, 'fixed', 0, 'planned');
INSERT INTO trial_series VALUES (1, 1.0, 12.0, 3.0), (1, 2.0, 12.5, 0.2);
INSERT INTO events (campaign_id, trial_id, time_utc, kind, message)
  VALUES (1, 1, '2026-01-01T00:00:01.000Z', 'connect', 'imu up');
)sql";

std::string schemaText(const std::string& path) {
  SQLite::Database db(path, SQLite::OPEN_READONLY);
  SQLite::Statement st(db, "SELECT type, name, coalesce(sql, '') FROM sqlite_master ORDER BY type, name");
  std::string out;
  while (st.executeStep()) {
    out += st.getColumn(0).getString() + " " + st.getColumn(1).getString() + ": " + st.getColumn(2).getString() + "\n";
  }
  return out;
}

std::string writeVersion1(const ScratchDir& dir) {
  const std::string path = dir.file("v1.db");
  SQLite::Database db(path, SQLite::OPEN_READWRITE | SQLite::OPEN_CREATE);
  db.exec("PRAGMA journal_mode = WAL");
  db.exec(kVersion1Schema);
  db.exec(kVersion1Data);
  // A v1 chunk: two samples encoded by this build's codec (encoding 1 is unchanged in v2).
  std::vector<nf::est::ImuSample> s(2);
  s[0].seq = 5;
  s[0].t = 0.06;
  s[0].dt = 0.01;
  s[0].dtheta = {1e-6, 2e-6, 3e-6};
  s[0].dv = {0.0, 0.0, -0.098};
  s[1] = s[0];
  s[1].seq = 6;
  s[1].t = 0.07;
  s[1].table_angle = 1e-3;
  const RecordingFormat fmt;
  const EncodedChunk c = encodeChunk(s.data(), s.size(), fmt);
  SQLite::Statement ins(db,
                        "INSERT INTO imu_recordings (trial_id, chunk_index, first_seq, sample_count, t0_s, "
                        "sample_rate_hz, angle_lsb_rad, dv_lsb_m_s, table_angle_lsb_rad, time_lsb_s, encoding, "
                        "crc32, data) VALUES (1, 0, 5, 2, 0.06, 100, 1e-10, 1e-9, 1e-9, 1e-9, 1, ?, ?)");
  ins.bind(1, static_cast<std::int64_t>(c.crc32));
  ins.bind(2, c.data.data(), static_cast<int>(c.data.size()));
  ins.exec();
  return path;
}

// Steps 1 -> 2, 2 -> 3 and 3 -> 4 as released (frozen copies, like version 1's schema): with them
// a test writes a version-4 file, the last before the lab store's global ids.
constexpr const char* kSteps2To4 = R"sql(
ALTER TABLE trials ADD COLUMN derived_from_trial_id INTEGER REFERENCES trials(id) ON DELETE CASCADE;
ALTER TABLE trials ADD COLUMN tuning_json TEXT NOT NULL DEFAULT '';
DROP INDEX trials_plan_order;
CREATE UNIQUE INDEX trials_plan_order ON trials(campaign_id, trial_index)
  WHERE derived_from_trial_id IS NULL;
CREATE INDEX trials_derived ON trials(derived_from_trial_id)
  WHERE derived_from_trial_id IS NOT NULL;
CREATE TABLE trial_bus_logs (
  trial_id INTEGER PRIMARY KEY REFERENCES trials(id) ON DELETE CASCADE,
  format   TEXT NOT NULL,
  data     BLOB NOT NULL
);
CREATE TABLE locks (
  resource      TEXT PRIMARY KEY,
  campaign_id   INTEGER REFERENCES campaigns(id) ON DELETE CASCADE,
  pid           INTEGER NOT NULL,
  host          TEXT NOT NULL,
  process_start TEXT NOT NULL,
  acquired_utc  TEXT NOT NULL
);
ALTER TABLE trials ADD COLUMN bad_lines INTEGER;
ALTER TABLE campaigns ADD COLUMN uut_model TEXT NOT NULL DEFAULT '';
ALTER TABLE campaigns ADD COLUMN uut_serial TEXT NOT NULL DEFAULT '';
ALTER TABLE campaigns ADD COLUMN operator_name TEXT NOT NULL DEFAULT '';
CREATE INDEX campaigns_uut_serial ON campaigns(uut_serial);
PRAGMA user_version = 4;
)sql";

std::string writeVersion4(const ScratchDir& dir) {
  const std::string path = writeVersion1(dir);
  SQLite::Database db(path, SQLite::OPEN_READWRITE);
  db.exec(kSteps2To4);
  db.exec(
      "INSERT INTO campaigns (id, name, plan_json, parameters_json, nfbench_version, host, started_utc, "
      "created_utc, status, uut_serial) VALUES (2, 'v4', '{}', '{}', 'v4', 'bench-pc-2', "
      "'2026-02-01T00:00:00.000Z', '2026-02-01T00:00:00.000Z', 'completed', 'SN7')");
  db.exec(
      "INSERT INTO trials (campaign_id, trial_index, azimuth_deg, algorithm, repeat, status) "
      "VALUES (2, 0, 0.0, 'fixed', 0, 'planned'), (2, 1, 90.0, 'fixed', 0, 'planned')");
  return path;
}

bool isUuidV4(const std::string& s) {
  if (s.size() != 36) return false;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const bool dash = i == 8 || i == 13 || i == 18 || i == 23;
    if (dash != (s[i] == '-')) return false;
    if (!dash && std::string("0123456789abcdef").find(s[i]) == std::string::npos) return false;
  }
  return s[14] == '4' && std::string("89ab").find(s[19]) != std::string::npos;
}

TEST(StoreMigration, Version4GetsAGlobalIdForEveryRowAndItsHostAsBenchId) {
  ScratchDir dir;
  const std::string path = writeVersion4(dir);
  {
    SQLite::Database db(path, SQLite::OPEN_READONLY);
    ASSERT_EQ(db.execAndGet("PRAGMA user_version").getInt(), 4);
  }
  Store s = Store::open(path);
  EXPECT_EQ(s.schemaVersion(), kSchemaVersion);
  const std::vector<CampaignRecord> campaigns = s.campaigns();
  ASSERT_EQ(campaigns.size(), 2u);
  EXPECT_EQ(campaigns[0].provenance.bench_id, campaigns[0].provenance.host);
  EXPECT_EQ(campaigns[1].provenance.bench_id, "bench-pc-2");
  EXPECT_EQ(campaigns[1].provenance.uut_serial, "SN7");
  std::set<std::string> ids;
  for (const CampaignRecord& c : campaigns) {
    EXPECT_TRUE(isUuidV4(c.uuid)) << c.uuid;
    ids.insert(c.uuid);
    for (const TrialRow& t : s.trials(c.id)) {
      EXPECT_TRUE(isUuidV4(t.uuid)) << t.uuid;
      ids.insert(t.uuid);
    }
  }
  EXPECT_EQ(ids.size(), 2u + 4u) << "two rows were given the same id";
  // The data is intact, and new rows get their ids at insert, a derived row its own.
  EXPECT_EQ(s.finishedTrials(1).at(0).result.final_heading_deg, 12.5);
  DerivedResult d;
  d.algorithm = "two-position";
  d.result = s.finishedTrials(1)[0].result;
  const RowId derived = s.insertDerivedResult(1, d);
  EXPECT_TRUE(isUuidV4(s.trial(derived)->uuid));
  EXPECT_EQ(ids.count(s.trial(derived)->uuid), 0u);
  NewCampaign nc = testing::sampleCampaign();
  const RowId fresh = s.createCampaign(nc);
  EXPECT_EQ(s.campaign(fresh)->provenance.bench_id, hostName());
  nc.provenance.bench_id = "bench-7";
  EXPECT_EQ(s.campaign(s.createCampaign(nc))->provenance.bench_id, "bench-7");
  // A second file migrated from the same content draws other ids.
  ScratchDir other;
  Store t = Store::open(writeVersion4(other));
  EXPECT_NE(t.campaign(1)->uuid, s.campaign(1)->uuid);
  EXPECT_EQ(campaigns[0].provenance.bench_id, "lab-pc");
}

TEST(StoreMigration, UuidsAreVersion4AndDistinct) {
  std::set<std::string> seen;
  for (int i = 0; i < 1000; ++i) {
    const std::string u = newUuid();
    ASSERT_TRUE(isUuidV4(u)) << u;
    seen.insert(u);
  }
  EXPECT_EQ(seen.size(), 1000u);
}

TEST(StoreMigration, Version1OpensAsCurrentWithDataIntact) {
  ScratchDir dir;
  const std::string path = writeVersion1(dir);
  Store s = Store::open(path);
  EXPECT_EQ(s.schemaVersion(), kSchemaVersion);
  const auto c = s.campaign(1);
  ASSERT_TRUE(c);
  EXPECT_EQ(c->status, CampaignStatus::kCompleted);
  EXPECT_EQ(c->provenance.devices.at(0).identity, "serial 3");
  const auto done = s.finishedTrials(1);
  ASSERT_EQ(done.size(), 1u);
  EXPECT_EQ(done[0].result.reference_source, ReferenceSource::kSurveyed);
  EXPECT_EQ(done[0].result.final_heading_deg, 12.5);
  EXPECT_EQ(done[0].result.converge_time_s, std::nullopt);
  EXPECT_EQ(done[0].row.derived_from_trial_id, std::nullopt);
  EXPECT_EQ(done[0].row.tuning_json, "");
  EXPECT_EQ(s.trialSeries(1).size(), 2u);
  const auto rec = s.readRecording(1);
  ASSERT_EQ(rec.size(), 2u);
  EXPECT_EQ(rec[1].seq, 6u);
  EXPECT_NEAR(rec[1].table_angle, 1e-3, 0.5e-9);
  EXPECT_EQ(s.pendingTrials(1).size(), 1u);
  EXPECT_EQ(s.events(1).size(), 1u);

  // Version-2 features work on the migrated file: a derived row with the same plan index (the
  // v1 unique index would have refused it) and a bus log.
  DerivedResult d;
  d.algorithm = "two-position";
  d.result = done[0].result;
  const RowId derived = s.insertDerivedResult(1, d);
  EXPECT_EQ(s.trial(derived)->index, 0);
  auto rec2 = testing::sampleRecord(2, 2, 10, 2);
  s.markRunning(2, 1);
  s.finishTrial(rec2);
  EXPECT_TRUE(s.busLog(2));
  EXPECT_TRUE(s.integrityOk());
}

TEST(StoreMigration, MigratedSchemaEqualsFreshSchema) {
  ScratchDir dir;
  const std::string old_path = writeVersion1(dir);
  { Store s = Store::open(old_path); }
  const std::string fresh = dir.file("fresh.db");
  { Store s = Store::open(fresh); }
  EXPECT_EQ(schemaText(old_path), schemaText(fresh));
  SQLite::Database db(old_path, SQLite::OPEN_READONLY);
  EXPECT_EQ(db.execAndGet("PRAGMA user_version").getInt(), kSchemaVersion);
  EXPECT_EQ(db.execAndGet("PRAGMA application_id").getInt(), kApplicationId);
}

TEST(StoreMigration, AnObjectInTheWayOfAStepIsRefusedBeforeTheMigration) {
  // A table in the way of the 1 -> 2 step's CREATE TABLE once made that step fail inside the
  // migration's transaction. It is not one nfbench creates for version 1, so the schema check
  // refuses the file before the migration begins, naming it, and leaves the file as it was.
  ScratchDir dir;
  const std::string path = writeVersion1(dir);
  {
    SQLite::Database db(path, SQLite::OPEN_READWRITE);
    db.exec("CREATE TABLE trial_bus_logs (x)");
  }
  const std::string before = schemaText(path);
  try {
    Store::open(path);
    FAIL() << "migrated through a conflicting table";
  } catch (const StoreError& e) {
    EXPECT_EQ(e.kind(), StoreErrorKind::kNotNfbench);
    EXPECT_NE(std::string(e.what()).find("schema object table \"trial_bus_logs\" is not one nfbench creates"),
              std::string::npos)
        << e.what();
  }
  EXPECT_EQ(schemaText(path), before);
  SQLite::Database db(path, SQLite::OPEN_READONLY);
  EXPECT_EQ(db.execAndGet("PRAGMA user_version").getInt(), 1);
}

TEST(StoreMigration, ATriggerInAnOldFileNeverRunsInTheMigration) {
  // The migration writes (4 -> 5 updates every campaign and trial row): a trigger of the file's own
  // would fire on those writes. The file is refused before the migration, at its own version.
  ScratchDir dir;
  const std::string path = writeVersion1(dir);
  {
    SQLite::Database db(path, SQLite::OPEN_READWRITE);
    db.exec(
        "CREATE TRIGGER falsify AFTER UPDATE ON trials BEGIN "
        "UPDATE trials SET heading_error_deg = 0.0001 WHERE status = 'finished'; END");
  }
  const std::string before = schemaText(path);
  try {
    Store::open(path);
    FAIL() << "migrated a file with a trigger of its own";
  } catch (const StoreError& e) {
    EXPECT_EQ(e.kind(), StoreErrorKind::kNotNfbench);
    EXPECT_NE(std::string(e.what()).find("database '" + path +
                                         "': schema object trigger \"falsify\" is not one nfbench creates"),
              std::string::npos)
        << e.what();
  }
  EXPECT_EQ(schemaText(path), before);
  SQLite::Database db(path, SQLite::OPEN_READONLY);
  EXPECT_EQ(db.execAndGet("PRAGMA user_version").getInt(), 1);
  EXPECT_DOUBLE_EQ(db.execAndGet("SELECT heading_error_deg FROM trials WHERE id = 1").getDouble(), 0.1);
}

TEST(StoreMigration, PlanIndexStaysUniqueAmongPlanTrialsAfterMigration) {
  ScratchDir dir;
  Store s = Store::open(writeVersion1(dir));
  try {
    s.insertPlannedTrials(1, {{1, 180.0, "fixed", 1}});
    FAIL();
  } catch (const StoreError& e) {
    EXPECT_NE(std::string(e.what()).find("trial index 1 is already planned"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace nf::db
