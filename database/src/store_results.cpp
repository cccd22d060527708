// Results and raw data: the result columns' reader, finished trials, series, raw recordings
// (decoded, or as stored chunks), bus logs, and reprocessed (derived) results.
#include "store_internal.h"

#include "nf/database/imu_recording.h"

namespace nf::db {

using namespace detail;  // the shared helpers of store_internal.h

// ---- results ------------------------------------------------------------------------------------
namespace {

constexpr const char* kResultColumns =
    "started_utc, finished_utc, duration_s, final_heading_deg, heading_sigma_deg, "
    "reference_heading_deg, reference_source, heading_error_deg, converge_time_s, "
    "predicted_sigma_deg, frames, samples, dropped, duplicated, out_of_order, crc_errors, bad_dlc, "
    "gaps, bad_lines, max_gap_s, jitter_rms_s, gates_json, notes";

StoredResult readResult(SQLite::Statement& st, int first) {
  StoredResult r;
  int i = first;
  r.started_utc = text(st.getColumn(i++));
  r.finished_utc = text(st.getColumn(i++));
  r.duration_s = numberOrNaN(st.getColumn(i++));
  r.final_heading_deg = numberOrNaN(st.getColumn(i++));
  r.heading_sigma_deg = numberOrNaN(st.getColumn(i++));
  r.reference_heading_deg = numberOrNaN(st.getColumn(i++));
  r.reference_source = referenceSourceFromString(text(st.getColumn(i++)));
  r.heading_error_deg = numberOrNaN(st.getColumn(i++));
  r.converge_time_s = optDouble(st.getColumn(i++));
  r.predicted_sigma_deg = optDouble(st.getColumn(i++));
  IntegrityCounters& c = r.integrity;
  for (std::int64_t* v : {&c.frames, &c.samples, &c.dropped, &c.duplicated, &c.out_of_order, &c.crc_errors, &c.bad_dlc,
                          &c.gaps, &c.bad_lines}) {
    *v = st.getColumn(i++).getInt64();
  }
  c.max_gap_s = st.getColumn(i++).getDouble();
  c.jitter_rms_s = st.getColumn(i++).getDouble();
  r.gates_json = text(st.getColumn(i++));
  r.notes = text(st.getColumn(i++));
  return r;
}

constexpr int kTrialColumnCount = 12;

// The trial whose raw data serves `trial_id`: itself, or the original of a derived row.
RowId recordingOwner(Store::Impl& impl, RowId trial_id) {
  SQLite::Statement st(impl.db, "SELECT coalesce(derived_from_trial_id, id) FROM trials WHERE id = ?");
  st.bind(1, static_cast<std::int64_t>(trial_id));
  if (!st.executeStep()) {
    throw StoreError(StoreErrorKind::NoSuchRow,
                     "database '" + impl.path + "': no trial with id " + std::to_string(trial_id));
  }
  return st.getColumn(0).getInt64();
}

}  // namespace

std::vector<FinishedTrial> Store::finishedTrials(RowId campaign_id, bool include_derived) const {
  return impl_->guarded("list finished trials", [&] {
    // Derived rows sort right after their original: same plan index, then by id.
    SQLite::Statement st(impl_->db,
                         std::string("SELECT id, campaign_id, trial_index, azimuth_deg, algorithm, repeat, "
                                     "status, attempts, last_error, derived_from_trial_id, tuning_json, uuid, ") +
                             kResultColumns +
                             " FROM trials WHERE campaign_id = ? AND status = 'finished' AND "
                             "(? OR derived_from_trial_id IS NULL) "
                             "ORDER BY trial_index, derived_from_trial_id IS NOT NULL, id");
    st.bind(1, static_cast<std::int64_t>(campaign_id));
    st.bind(2, include_derived ? 1 : 0);
    std::vector<FinishedTrial> out;
    while (st.executeStep()) out.push_back({readTrial(st), readResult(st, kTrialColumnCount)});
    return out;
  });
}

std::optional<StoredResult> Store::trialResult(RowId trial_id) const {
  return impl_->guarded("read trial result", [&]() -> std::optional<StoredResult> {
    SQLite::Statement st(impl_->db,
                         std::string("SELECT ") + kResultColumns + " FROM trials WHERE id = ? AND status = 'finished'");
    st.bind(1, static_cast<std::int64_t>(trial_id));
    if (!st.executeStep()) return std::nullopt;
    return readResult(st, 0);
  });
}

std::vector<SeriesRow> Store::trialSeries(RowId trial_id) const {
  return impl_->guarded("read trial series", [&] {
    SQLite::Statement st(impl_->db,
                         "SELECT t_s, heading_deg, sigma_deg FROM trial_series WHERE trial_id = ? ORDER BY t_s, rowid");
    st.bind(1, static_cast<std::int64_t>(trial_id));
    std::vector<SeriesRow> out;
    while (st.executeStep()) {
      out.push_back({st.getColumn(0).getDouble(), st.getColumn(1).getDouble(), st.getColumn(2).getDouble()});
    }
    return out;
  });
}

std::vector<nf::est::ImuSample> Store::readRecording(RowId trial_id) const {
  return impl_->guarded("read recording of trial " + std::to_string(trial_id), [&] {
    const RowId owner = recordingOwner(*impl_, trial_id);
    SQLite::Statement st(impl_->db,
                         "SELECT chunk_index, sample_count, sample_rate_hz, angle_lsb_rad, dv_lsb_m_s, "
                         "table_angle_lsb_rad, time_lsb_s, encoding, crc32, data FROM imu_recordings "
                         "WHERE trial_id = ? ORDER BY chunk_index");
    st.bind(1, static_cast<std::int64_t>(owner));
    std::vector<nf::est::ImuSample> out;
    std::int64_t expected_chunk = 0;
    while (st.executeStep()) {
      const std::int64_t chunk = st.getColumn(0).getInt64();
      const std::string context = "database '" + impl_->path + "': trial " + std::to_string(owner) +
                                  " recording chunk " + std::to_string(chunk);
      if (chunk != expected_chunk) {
        throw StoreError(StoreErrorKind::Corrupt, "database '" + impl_->path + "': trial " + std::to_string(owner) +
                                                      " recording: chunk " + std::to_string(expected_chunk) +
                                                      " is missing");
      }
      ++expected_chunk;
      // The column says how to read the BLOB; a value this build does not know is refused here,
      // not left to whatever the BLOB's first byte happens to say.
      const SQLite::Column encoding = st.getColumn(7);
      if (encoding.isNull() || encoding.getInt64() != kRecordingEncoding) {
        throw StoreError(StoreErrorKind::Corrupt, context + ": encoding column " +
                                                      (encoding.isNull() ? std::string("NULL") : encoding.getString()) +
                                                      " is not one this nfbench reads (" +
                                                      std::to_string(kRecordingEncoding) + ")");
      }
      RecordingFormat fmt;
      fmt.sample_rate_hz = st.getColumn(2).getDouble();
      fmt.angle_lsb_rad = st.getColumn(3).getDouble();
      fmt.dv_lsb_m_s = st.getColumn(4).getDouble();
      fmt.table_angle_lsb_rad = st.getColumn(5).getDouble();
      fmt.time_lsb_s = st.getColumn(6).getDouble();
      const auto count = static_cast<std::size_t>(st.getColumn(1).getInt64());
      out.reserve(out.size() + count);
      decodeChunk(blob(st.getColumn(9)), count, static_cast<std::uint32_t>(st.getColumn(8).getInt64()), fmt, context,
                  out);
    }
    return out;
  });
}

RecordingInfo Store::recordingInfo(RowId trial_id) const {
  return impl_->guarded("read recording info", [&] {
    const RowId owner = recordingOwner(*impl_, trial_id);
    SQLite::Statement st(impl_->db,
                         "SELECT count(*), coalesce(sum(sample_count), 0), coalesce(sum(length(data)), 0) "
                         "FROM imu_recordings WHERE trial_id = ?");
    st.bind(1, static_cast<std::int64_t>(owner));
    st.executeStep();
    RecordingInfo info;
    info.chunks = static_cast<std::size_t>(st.getColumn(0).getInt64());
    info.samples = static_cast<std::size_t>(st.getColumn(1).getInt64());
    info.blob_bytes = static_cast<std::size_t>(st.getColumn(2).getInt64());
    return info;
  });
}

std::vector<RecordingChunk> Store::recordingChunks(RowId trial_id) const {
  return impl_->guarded("read recording chunks of trial " + std::to_string(trial_id), [&] {
    SQLite::Statement st(impl_->db,
                         "SELECT chunk_index, first_seq, sample_count, t0_s, sample_rate_hz, angle_lsb_rad, "
                         "dv_lsb_m_s, table_angle_lsb_rad, time_lsb_s, encoding, crc32, data FROM imu_recordings "
                         "WHERE trial_id = ? ORDER BY chunk_index");
    st.bind(1, static_cast<std::int64_t>(trial_id));
    std::vector<RecordingChunk> out;
    while (st.executeStep()) {
      RecordingChunk c;
      c.chunk_index = st.getColumn(0).getInt64();
      c.first_seq = st.getColumn(1).getInt64();
      c.sample_count = st.getColumn(2).getInt64();
      c.t0_s = st.getColumn(3).getDouble();
      c.format.sample_rate_hz = st.getColumn(4).getDouble();
      c.format.angle_lsb_rad = st.getColumn(5).getDouble();
      c.format.dv_lsb_m_s = st.getColumn(6).getDouble();
      c.format.table_angle_lsb_rad = st.getColumn(7).getDouble();
      c.format.time_lsb_s = st.getColumn(8).getDouble();
      c.encoding = st.getColumn(9).getInt64();
      c.crc32 = static_cast<std::uint32_t>(st.getColumn(10).getInt64());
      c.data = blob(st.getColumn(11));
      out.push_back(std::move(c));
    }
    return out;
  });
}

std::optional<BusLog> Store::busLog(RowId trial_id) const {
  return impl_->guarded("read bus log", [&]() -> std::optional<BusLog> {
    const RowId owner = recordingOwner(*impl_, trial_id);
    SQLite::Statement st(impl_->db, "SELECT format, data FROM trial_bus_logs WHERE trial_id = ?");
    st.bind(1, static_cast<std::int64_t>(owner));
    if (!st.executeStep()) return std::nullopt;
    return BusLog{text(st.getColumn(0)), blob(st.getColumn(1))};
  });
}

RowId Store::insertDerivedResult(RowId original_trial_id, const DerivedResult& d) {
  impl_->requireWritable("store a derived result");
  validateResult(d.result);
  validateSeries(d.series);
  requireJson(d.tuning_json, "tuning_json", true);
  if (d.algorithm.empty()) throw StoreError(StoreErrorKind::InvalidArgument, "derived result: algorithm is empty");
  return impl_->guarded("store derived result of trial " + std::to_string(original_trial_id), [&] {
    SQLite::Transaction tx(impl_->db, SQLite::TransactionBehavior::IMMEDIATE);
    SQLite::Statement find(impl_->db,
                           "SELECT campaign_id, trial_index, azimuth_deg, repeat, derived_from_trial_id "
                           "FROM trials WHERE id = ?");
    find.bind(1, static_cast<std::int64_t>(original_trial_id));
    if (!find.executeStep()) {
      throw StoreError(StoreErrorKind::NoSuchRow,
                       "database '" + impl_->path + "': no trial with id " + std::to_string(original_trial_id));
    }
    if (!find.getColumn(4).isNull()) {
      throw StoreError(StoreErrorKind::InvalidArgument, "trial " + std::to_string(original_trial_id) +
                                                            " is itself derived: reprocess its original, trial " +
                                                            std::to_string(find.getColumn(4).getInt64()));
    }
    SQLite::Statement ins(impl_->db,
                          "INSERT INTO trials (campaign_id, trial_index, azimuth_deg, algorithm, repeat, status, "
                          "attempts, derived_from_trial_id, tuning_json, started_utc, uuid) "
                          "VALUES (?, ?, ?, ?, ?, 'finished', 1, ?, ?, ?, ?)");
    ins.bind(1, find.getColumn(0).getInt64());
    ins.bind(2, find.getColumn(1).getInt());
    ins.bind(3, find.getColumn(2).getDouble());
    ins.bind(4, d.algorithm);
    ins.bind(5, find.getColumn(3).getInt());
    ins.bind(6, static_cast<std::int64_t>(original_trial_id));
    ins.bind(7, d.tuning_json);
    ins.bind(8, nowUtc());
    ins.bind(9, newUuid());
    ins.exec();
    const RowId id = impl_->db.getLastInsertRowid();
    SQLite::Statement up(impl_->db, std::string("UPDATE trials SET ") + kResultAssignments + " WHERE id = ?");
    bindResult(up, 1, d.result);
    up.bind(kResultBindCount + 1, static_cast<std::int64_t>(id));
    up.exec();
    insertSeries(impl_->db, id, d.series);
    tx.commit();
    return id;
  });
}

std::vector<TrialRow> Store::derivedTrials(RowId original_trial_id) const {
  return impl_->guarded("list derived trials", [&] {
    SQLite::Statement st(impl_->db, std::string(kTrialColumns) + " WHERE derived_from_trial_id = ? ORDER BY id");
    st.bind(1, static_cast<std::int64_t>(original_trial_id));
    std::vector<TrialRow> out;
    while (st.executeStep()) out.push_back(readTrial(st));
    return out;
  });
}

}  // namespace nf::db
