#pragma once
// An nfbench database at an older schema version, written by the library's own migrations
// (database/src/schema.h) run up to that version, as every nfbench that released it left its
// files: a campaign and its trials written at version 1, then each later step in turn. So every
// version the migrations know can be tested, also the ones a later change adds.
#include <SQLiteCpp/SQLiteCpp.h>

#include <stdexcept>
#include <string>

#include "schema.h"

namespace nf::db::testing {

/// Writes a new file `path` at schema `version` (1 .. kSchemaVersion) holding one completed
/// campaign (name "old", plan `plan_json`) of two trials: trial 1 finished (fixed at 0 deg,
/// heading error 0.1 deg, a two-row series) and trial 2 planned, with a device and an event.
/// `wal` writes it in WAL mode, as nfbench does; else in rollback-journal mode.
inline void writeAtSchemaVersion(const std::string& path, int version, const std::string& plan_json, bool wal) {
  if (version < 1 || version > kSchemaVersion)
    throw std::invalid_argument("no schema version " + std::to_string(version));
  SQLite::Database db(path, SQLite::OPEN_READWRITE | SQLite::OPEN_CREATE);
  if (wal) db.exec("PRAGMA journal_mode = WAL");
  db.exec(detail::kMigrations[0]);
  SQLite::Statement campaign(db,
                             "INSERT INTO campaigns VALUES (1, 'old', ?, '{}', 'v0.0.9', 'lab-pc', "
                             "'2026-01-01T00:00:00.000Z', '2026-01-01T00:00:00.000Z', 'completed')");
  campaign.bind(1, plan_json);
  campaign.exec();
  db.exec(R"sql(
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
  VALUES (1, 1, '2026-01-01T00:00:01.000Z', 'fault', 'trial 1 (fixed at 0 deg, attempt 1) failed: IMU silent');
)sql");
  for (int v = 1; v < version; ++v) db.exec(detail::kMigrations[static_cast<std::size_t>(v)]);
}

}  // namespace nf::db::testing
