// The lab store's PostgreSQL schema and its migrations (docs/lab-store.md "Schema").
#include <array>

#include "lab_common.h"

namespace nf::db::pg {
namespace {

// Frozen once released: a change is a new step appended here, never an edit of an old one.
// kMigrations[v] takes the store from version v to v + 1.
const std::array<const char*, kLabSchemaVersion> kMigrations = {
    // 0 -> 1. Every table carries the bench id of its row, so row-level security can let a bench
    // role insert its own bench's rows and nothing else; no role but the owner may update or
    // delete, except a campaign's status (a campaign is published while it runs).
    R"sql(
DO $$
BEGIN
  IF NOT EXISTS (SELECT FROM pg_roles WHERE rolname = 'nfbench_bench') THEN
    CREATE ROLE nfbench_bench NOLOGIN;
  END IF;
  IF NOT EXISTS (SELECT FROM pg_roles WHERE rolname = 'nfbench_report') THEN
    CREATE ROLE nfbench_report NOLOGIN;
  END IF;
END
$$;
CREATE TABLE campaigns (
  id              bigserial PRIMARY KEY,
  uuid            uuid NOT NULL UNIQUE,
  bench_id        text NOT NULL,
  name            text NOT NULL,
  plan_json       text NOT NULL,
  parameters_json text NOT NULL,
  nfbench_version text NOT NULL,
  host            text NOT NULL,
  started_utc     text NOT NULL,
  created_utc     text NOT NULL,
  status          text NOT NULL
                  CHECK (status IN ('planned', 'running', 'paused', 'completed', 'aborted')),
  uut_model       text NOT NULL,
  uut_serial      text NOT NULL,
  operator_name   text NOT NULL,
  published_utc   timestamptz NOT NULL DEFAULT now()
);
CREATE INDEX campaigns_bench ON campaigns (bench_id, started_utc);
CREATE INDEX campaigns_uut_serial ON campaigns (uut_serial, started_utc);
CREATE INDEX campaigns_started ON campaigns (started_utc);
CREATE TABLE devices (
  campaign_id bigint NOT NULL REFERENCES campaigns (id),
  position    integer NOT NULL,
  bench_id    text NOT NULL,
  role        text NOT NULL,
  identity    text NOT NULL,
  PRIMARY KEY (campaign_id, position)
);
CREATE TABLE trials (
  id                    bigserial PRIMARY KEY,
  uuid                  uuid NOT NULL UNIQUE,
  bench_id              text NOT NULL,
  campaign_id           bigint NOT NULL REFERENCES campaigns (id),
  trial_index           integer NOT NULL,
  azimuth_deg           double precision NOT NULL,
  algorithm             text NOT NULL,
  repeat                integer NOT NULL,
  attempts              integer NOT NULL,
  derived_from_trial_id bigint REFERENCES trials (id),
  tuning_json           text NOT NULL,
  started_utc           text,
  finished_utc          text,
  duration_s            double precision,
  final_heading_deg     double precision,
  heading_sigma_deg     double precision,
  reference_heading_deg double precision,
  reference_source      text CHECK (reference_source IN ('truth', 'surveyed', 'mean-of-trials')),
  heading_error_deg     double precision,
  converge_time_s       double precision,
  predicted_sigma_deg   double precision,
  frames                bigint,
  samples               bigint,
  dropped               bigint,
  duplicated            bigint,
  out_of_order          bigint,
  crc_errors            bigint,
  bad_dlc               bigint,
  gaps                  bigint,
  bad_lines             bigint,
  max_gap_s             double precision,
  jitter_rms_s          double precision,
  gates_json            text,
  notes                 text,
  published_utc         timestamptz NOT NULL DEFAULT now()
);
CREATE INDEX trials_campaign ON trials (campaign_id, trial_index);
CREATE INDEX trials_derived ON trials (derived_from_trial_id) WHERE derived_from_trial_id IS NOT NULL;
CREATE TABLE trial_series (
  trial_id    bigint NOT NULL REFERENCES trials (id),
  bench_id    text NOT NULL,
  t_s         double precision NOT NULL,
  heading_deg double precision NOT NULL,
  sigma_deg   double precision NOT NULL
);
CREATE INDEX trial_series_trial ON trial_series (trial_id, t_s);
CREATE TABLE imu_recordings (
  trial_id            bigint NOT NULL REFERENCES trials (id),
  chunk_index         integer NOT NULL,
  bench_id            text NOT NULL,
  first_seq           bigint NOT NULL,
  sample_count        bigint NOT NULL,
  t0_s                double precision NOT NULL,
  sample_rate_hz      double precision NOT NULL,
  angle_lsb_rad       double precision NOT NULL,
  dv_lsb_m_s          double precision NOT NULL,
  table_angle_lsb_rad double precision NOT NULL,
  time_lsb_s          double precision NOT NULL,
  encoding            integer NOT NULL,
  crc32               bigint NOT NULL,
  data                bytea NOT NULL,
  PRIMARY KEY (trial_id, chunk_index)
);
CREATE TABLE trial_bus_logs (
  trial_id bigint PRIMARY KEY REFERENCES trials (id),
  bench_id text NOT NULL,
  format   text NOT NULL,
  data     bytea NOT NULL
);
CREATE TABLE events (
  id          bigserial PRIMARY KEY,
  campaign_id bigint NOT NULL REFERENCES campaigns (id),
  source_id   bigint NOT NULL,
  bench_id    text NOT NULL,
  trial_uuid  uuid,
  time_utc    text NOT NULL,
  kind        text NOT NULL,
  message     text NOT NULL,
  UNIQUE (campaign_id, source_id)
);
CREATE TABLE allan_curves (
  id          bigserial PRIMARY KEY,
  campaign_id bigint NOT NULL REFERENCES campaigns (id),
  source_id   bigint NOT NULL,
  bench_id    text NOT NULL,
  trial_uuid  uuid,
  dataset     text NOT NULL,
  unit        text NOT NULL,
  UNIQUE (campaign_id, source_id)
);
CREATE TABLE allan_points (
  curve_id bigint NOT NULL REFERENCES allan_curves (id),
  position integer NOT NULL,
  bench_id text NOT NULL,
  tau_s    double precision NOT NULL,
  adev     double precision NOT NULL,
  adev_lo  double precision NOT NULL,
  adev_hi  double precision NOT NULL,
  n        bigint NOT NULL,
  PRIMARY KEY (curve_id, position)
);
CREATE TABLE noise_fits (
  id          bigserial PRIMARY KEY,
  campaign_id bigint NOT NULL REFERENCES campaigns (id),
  source_id   bigint NOT NULL,
  bench_id    text NOT NULL,
  trial_uuid  uuid,
  dataset     text NOT NULL,
  UNIQUE (campaign_id, source_id)
);
CREATE TABLE noise_terms (
  fit_id   bigint NOT NULL REFERENCES noise_fits (id),
  position integer NOT NULL,
  bench_id text NOT NULL,
  term     text NOT NULL,
  value    double precision NOT NULL,
  lo       double precision NOT NULL,
  hi       double precision NOT NULL,
  unit     text NOT NULL,
  PRIMARY KEY (fit_id, position)
);
DO $$
DECLARE
  t text;
BEGIN
  FOREACH t IN ARRAY ARRAY['campaigns', 'devices', 'trials', 'trial_series', 'imu_recordings',
                           'trial_bus_logs', 'events', 'allan_curves', 'allan_points', 'noise_fits',
                           'noise_terms'] LOOP
    EXECUTE format('ALTER TABLE %I ENABLE ROW LEVEL SECURITY', t);
    EXECUTE format('CREATE POLICY everyone_reads ON %I FOR SELECT USING (true)', t);
    EXECUTE format('CREATE POLICY bench_inserts_its_own ON %I FOR INSERT TO nfbench_bench '
                   'WITH CHECK (bench_id = current_user)', t);
    EXECUTE format('GRANT SELECT, INSERT ON %I TO nfbench_bench', t);
    EXECUTE format('GRANT SELECT ON %I TO nfbench_report', t);
  END LOOP;
END
$$;
CREATE POLICY bench_sets_its_status ON campaigns FOR UPDATE TO nfbench_bench
  USING (bench_id = current_user) WITH CHECK (bench_id = current_user);
GRANT UPDATE (status) ON campaigns TO nfbench_bench;
GRANT USAGE ON ALL SEQUENCES IN SCHEMA public TO nfbench_bench;
GRANT SELECT ON schema_version TO nfbench_bench, nfbench_report;
)sql",
    // 1 -> 2. Each trial's timing without a latch (docs/bench.md "Timing without a latch"), as
    // the bench's SQLite file keeps it: NULL for trials published before, or stored without it.
    R"sql(
ALTER TABLE trials ADD COLUMN timing_method text CHECK (timing_method IN ('latch', 'timed', 'last-sample'));
ALTER TABLE trials ADD COLUMN poll_rtt_median_ms double precision;
ALTER TABLE trials ADD COLUMN poll_rtt_p99_ms double precision;
ALTER TABLE trials ADD COLUMN poll_rtt_jitter_ms double precision;
ALTER TABLE trials ADD COLUMN poll_spikes bigint;
ALTER TABLE trials ADD COLUMN imu_clock_ppm double precision;
ALTER TABLE trials ADD COLUMN imu_clock_resyncs bigint;
ALTER TABLE trials ADD COLUMN angle_residual_deg double precision;
ALTER TABLE trials ADD COLUMN timing_cost_deg double precision;
)sql",
    // 2 -> 3: several units on one table (docs/lab-store.md "Units"): a multi-unit campaign's
    // units (serial indexed, for a unit's history), the unit of each trial row (existing rows: 0,
    // the single unit) and of each event; the same row-level security as every table.
    R"sql(
CREATE TABLE campaign_units (
  campaign_id bigint NOT NULL REFERENCES campaigns (id),
  unit        integer NOT NULL CHECK (unit >= 0),
  bench_id    text NOT NULL,
  serial      text NOT NULL,
  model       text NOT NULL,
  PRIMARY KEY (campaign_id, unit)
);
CREATE INDEX campaign_units_serial ON campaign_units (serial);
ALTER TABLE trials ADD COLUMN unit integer NOT NULL DEFAULT 0 CHECK (unit >= 0);
ALTER TABLE events ADD COLUMN unit integer;
ALTER TABLE campaign_units ENABLE ROW LEVEL SECURITY;
CREATE POLICY everyone_reads ON campaign_units FOR SELECT USING (true);
CREATE POLICY bench_inserts_its_own ON campaign_units FOR INSERT TO nfbench_bench WITH CHECK (bench_id = current_user);
GRANT SELECT, INSERT ON campaign_units TO nfbench_bench;
GRANT SELECT ON campaign_units TO nfbench_report;
)sql",
};

// Serialises migrations of one lab store: two benches publishing to a fresh store at once must
// not both create the schema.
constexpr std::int64_t kMigrationLock = 0x4E464231;  // "NFB1"

}  // namespace

int migrate(const std::string& conninfo, double network_timeout_s) {
  auto c = detail::connect(conninfo, network_timeout_s);
  int before = 0;
  try {
    before = detail::schemaVersionOf(*c);
  } catch (const std::exception& e) {
    throw detail::labError(conninfo, "cannot read the schema version", e);
  }
  if (before > kLabSchemaVersion) {
    throw LabError("lab store '" + redactConninfo(conninfo) + "' has schema version " + std::to_string(before) +
                   ", newer than this nfbench's " + std::to_string(kLabSchemaVersion) + ": use a newer nfbench");
  }
  if (before == kLabSchemaVersion) return before;
  try {
    pqxx::work w(*c);
    w.exec_params("SELECT pg_advisory_xact_lock($1)", kMigrationLock);
    w.exec(
        "CREATE TABLE IF NOT EXISTS schema_version (version integer PRIMARY KEY, "
        "applied_utc timestamptz NOT NULL DEFAULT now())");
    // Read again under the lock: another process may have migrated meanwhile.
    int v = w.exec_params1("SELECT coalesce(max(version), 0) FROM schema_version")[0].as<int>();
    for (; v < kLabSchemaVersion; ++v) {
      w.exec(kMigrations[static_cast<std::size_t>(v)]);
      w.exec_params("INSERT INTO schema_version (version) VALUES ($1)", v + 1);
    }
    w.commit();
  } catch (const LabError&) {
    throw;
  } catch (const std::exception& e) {
    throw detail::labError(conninfo,
                           "cannot migrate the schema from version " + std::to_string(before) + " to " +
                               std::to_string(kLabSchemaVersion) + " (left unchanged)",
                           e);
  }
  return before;
}

}  // namespace nf::db::pg
