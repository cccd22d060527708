#include "schema.h"

namespace nf::db::detail {

// Frozen once released: a change to the schema is a new step appended here, never an edit of an
// old one (tests/database/test_store_migration.cpp keeps its own copy of version 1).
const std::array<const char*, kSchemaVersion> kMigrations = {
    // 0 -> 1: the first released schema.
    R"sql(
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
)sql",
    // 1 -> 2: reprocessed results (a trial row derived from another, with its tuning; the plan
    // index stays unique among plan rows only) and the transport's bus log per trial.
    R"sql(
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
PRAGMA user_version = 2;
)sql",
    // 2 -> 3: ownership locks (one process runs a campaign and drives a bench's devices at a
    // time; the owner's pid, host and process start time tell a live owner from a stale lock) and
    // the transport's malformed-line counter among a trial's integrity counters.
    R"sql(
CREATE TABLE locks (
  resource      TEXT PRIMARY KEY,
  campaign_id   INTEGER REFERENCES campaigns(id) ON DELETE CASCADE,
  pid           INTEGER NOT NULL,
  host          TEXT NOT NULL,
  process_start TEXT NOT NULL,
  acquired_utc  TEXT NOT NULL
);
ALTER TABLE trials ADD COLUMN bad_lines INTEGER;
PRAGMA user_version = 3;
)sql",
    // 3 -> 4: who and what was tested, part of a campaign's provenance; the serial is indexed so
    // a unit's campaigns are found without a scan.
    R"sql(
ALTER TABLE campaigns ADD COLUMN uut_model TEXT NOT NULL DEFAULT '';
ALTER TABLE campaigns ADD COLUMN uut_serial TEXT NOT NULL DEFAULT '';
ALTER TABLE campaigns ADD COLUMN operator_name TEXT NOT NULL DEFAULT '';
CREATE INDEX campaigns_uut_serial ON campaigns(uut_serial);
PRAGMA user_version = 4;
)sql",
    // 4 -> 5: a lab of benches (docs/lab-store.md). Every campaign and trial gets a global id
    // (UUID v4; existing rows get one here from SQLite's randomblob, which the OS's random source
    // seeds) and the campaign its bench id (existing ones: their host), so a row published to the
    // lab store twice, from any bench, is recognised as the same row.
    R"sql(
ALTER TABLE campaigns ADD COLUMN uuid TEXT;
ALTER TABLE campaigns ADD COLUMN bench_id TEXT NOT NULL DEFAULT '';
ALTER TABLE trials ADD COLUMN uuid TEXT;
UPDATE campaigns SET bench_id = host, uuid =
  lower(hex(randomblob(4))) || '-' || lower(hex(randomblob(2))) || '-4' ||
  substr(lower(hex(randomblob(2))), 2) || '-' || substr('89ab', 1 + abs(random() % 4), 1) ||
  substr(lower(hex(randomblob(2))), 2) || '-' || lower(hex(randomblob(6)));
UPDATE trials SET uuid =
  lower(hex(randomblob(4))) || '-' || lower(hex(randomblob(2))) || '-4' ||
  substr(lower(hex(randomblob(2))), 2) || '-' || substr('89ab', 1 + abs(random() % 4), 1) ||
  substr(lower(hex(randomblob(2))), 2) || '-' || lower(hex(randomblob(6)));
CREATE UNIQUE INDEX campaigns_uuid ON campaigns(uuid);
CREATE UNIQUE INDEX trials_uuid ON trials(uuid);
PRAGMA user_version = 5;
)sql",
    // 5 -> 6: why a trial or a run stopped, as columns (docs/database.md "Stop causes"), on the
    // trial (its last failure; last_error stays its one line) and on the event that reported it,
    // and each event's severity. Rows written before have no cause; their severity is recovered
    // here, once, from what the desktop app used to look for in their text, so an old file's log
    // is coloured as it was.
    R"sql(
ALTER TABLE trials ADD COLUMN stop_kind TEXT;
ALTER TABLE trials ADD COLUMN stop_device TEXT;
ALTER TABLE trials ADD COLUMN stop_hal_error TEXT;
ALTER TABLE trials ADD COLUMN stop_modbus_exception INTEGER;
ALTER TABLE trials ADD COLUMN stop_fault_code INTEGER;
ALTER TABLE trials ADD COLUMN stop_action TEXT;
ALTER TABLE trials ADD COLUMN stop_unrecovered INTEGER;
ALTER TABLE events ADD COLUMN severity TEXT NOT NULL DEFAULT 'info' CHECK (severity IN ('info', 'alarm'));
ALTER TABLE events ADD COLUMN stop_kind TEXT;
ALTER TABLE events ADD COLUMN stop_device TEXT;
ALTER TABLE events ADD COLUMN stop_hal_error TEXT;
ALTER TABLE events ADD COLUMN stop_modbus_exception INTEGER;
ALTER TABLE events ADD COLUMN stop_fault_code INTEGER;
ALTER TABLE events ADD COLUMN stop_action TEXT;
ALTER TABLE events ADD COLUMN stop_unrecovered INTEGER;
ALTER TABLE events ADD COLUMN stop_detail TEXT;
UPDATE events SET severity = 'alarm'
  WHERE kind IN ('fault', 'estop', 'error') OR instr(message, 'verdict fail') > 0 OR instr(message, ' failed: ') > 0;
PRAGMA user_version = 6;
)sql",
    // 6 -> 7: a trial's timing without a latch (docs/bench.md "Timing without a latch"): how the
    // table angle was put on IMU time, the status polls' round trips, the IMU clock's rate error
    // and resyncs, the angle-on-time residual and the heading the timing may cost.
    R"sql(
ALTER TABLE trials ADD COLUMN timing_method TEXT NOT NULL DEFAULT '';
ALTER TABLE trials ADD COLUMN poll_rtt_median_ms REAL;
ALTER TABLE trials ADD COLUMN poll_rtt_p99_ms REAL;
ALTER TABLE trials ADD COLUMN poll_rtt_jitter_ms REAL;
ALTER TABLE trials ADD COLUMN poll_spikes INTEGER;
ALTER TABLE trials ADD COLUMN imu_clock_ppm REAL;
ALTER TABLE trials ADD COLUMN imu_clock_resyncs INTEGER;
ALTER TABLE trials ADD COLUMN angle_residual_deg REAL;
ALTER TABLE trials ADD COLUMN timing_cost_deg REAL;
PRAGMA user_version = 7;
)sql",
    // 7 -> 8: several units on one table (docs/database.md "Units"): a multi-unit campaign's units
    // (position, serial, model; the serial indexed for a unit's history), each trial row a unit's
    // (existing rows: unit 0, the single unit; the plan order is unique per unit), and the unit an
    // event is about.
    R"sql(
CREATE TABLE campaign_units (
  campaign_id INTEGER NOT NULL REFERENCES campaigns(id) ON DELETE CASCADE,
  unit        INTEGER NOT NULL CHECK (unit >= 0),
  serial      TEXT NOT NULL,
  model       TEXT NOT NULL DEFAULT '',
  PRIMARY KEY (campaign_id, unit),
  UNIQUE (campaign_id, serial)
);
CREATE INDEX campaign_units_serial ON campaign_units(serial);
ALTER TABLE trials ADD COLUMN unit INTEGER NOT NULL DEFAULT 0 CHECK (unit >= 0);
DROP INDEX trials_plan_order;
CREATE UNIQUE INDEX trials_plan_order ON trials(campaign_id, trial_index, unit)
  WHERE derived_from_trial_id IS NULL;
ALTER TABLE events ADD COLUMN unit INTEGER;
PRAGMA user_version = 8;
)sql",
};

}  // namespace nf::db::detail
