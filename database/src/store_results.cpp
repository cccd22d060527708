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
    "gaps, bad_lines, max_gap_s, jitter_rms_s, gates_json, notes, timing_method, poll_rtt_median_ms, "
    "poll_rtt_p99_ms, poll_rtt_jitter_ms, poll_spikes, imu_clock_ppm, imu_clock_resyncs, angle_residual_deg, "
    "timing_cost_deg";

StoredResult readResult(SQLite::Statement& st, int first, const std::string& path, RowId trial_id) {
  const RowReader row(st, path, "trials", trial_id);
  StoredResult r;
  int i = first;
  r.started_utc = text(st.getColumn(i++));
  r.finished_utc = text(st.getColumn(i++));
  r.duration_s = row.realOrNaN(i++);
  r.final_heading_deg = row.realOrNaN(i++);
  r.heading_sigma_deg = row.realOrNaN(i++);
  r.reference_heading_deg = row.realOrNaN(i++);
  r.reference_source = referenceSourceFromString(text(st.getColumn(i++)));
  r.heading_error_deg = row.realOrNaN(i++);
  r.converge_time_s = row.optReal(i++);
  r.predicted_sigma_deg = row.optReal(i++);
  IntegrityCounters& c = r.integrity;
  for (std::int64_t* v : {&c.frames, &c.samples, &c.dropped, &c.duplicated, &c.out_of_order, &c.crc_errors, &c.bad_dlc,
                          &c.gaps, &c.bad_lines}) {
    *v = row.integerOrZero(i++);
  }
  c.max_gap_s = row.realOrZero(i++);
  c.jitter_rms_s = row.realOrZero(i++);
  r.gates_json = text(st.getColumn(i++));
  r.notes = text(st.getColumn(i++));
  TimingColumns& t = r.timing;
  t.method = text(st.getColumn(i++));
  t.poll_rtt_median_ms = row.optReal(i++);
  t.poll_rtt_p99_ms = row.optReal(i++);
  t.poll_rtt_jitter_ms = row.optReal(i++);
  t.poll_spikes = row.optInteger(i++);
  t.imu_clock_ppm = row.optReal(i++);
  t.imu_clock_resyncs = row.optInteger(i++);
  t.angle_residual_deg = row.optReal(i++);
  t.timing_cost_deg = row.optReal(i++);
  return r;
}

constexpr int kTrialColumnCount = 13 + kStopCauseColumnCount;  // with unit (v8)

// The trial whose raw data serves `trial_id`: itself, or the original of a derived row.
RowId recordingOwner(Store::Impl& impl, RowId trial_id) {
  SQLite::Statement st(impl.db, "SELECT coalesce(derived_from_trial_id, id) FROM trials WHERE id = ?");
  st.bind(1, static_cast<std::int64_t>(trial_id));
  if (!st.executeStep()) {
    throw StoreError(StoreErrorKind::kNoSuchRow,
                     "database '" + impl.path + "': no trial with id " + std::to_string(trial_id));
  }
  return RowReader(st, impl.path, "trials", trial_id).integer(0);
}

}  // namespace

std::vector<FinishedTrial> Store::finishedTrials(RowId campaign_id, bool include_derived) const {
  return impl_->guarded("list finished trials", [&] {
    // Derived rows sort right after their original: same plan index, then by id.
    SQLite::Statement st(impl_->db,
                         std::string("SELECT id, campaign_id, trial_index, azimuth_deg, algorithm, repeat, "
                                     "status, attempts, last_error, derived_from_trial_id, tuning_json, uuid, ") +
                             kStopCauseColumns + ", unit, " + kResultColumns +
                             " FROM trials WHERE campaign_id = ? AND status = 'finished' AND "
                             "(? OR derived_from_trial_id IS NULL) "
                             "ORDER BY trial_index, unit, derived_from_trial_id IS NOT NULL, id");
    st.bind(1, static_cast<std::int64_t>(campaign_id));
    st.bind(2, include_derived ? 1 : 0);
    std::vector<FinishedTrial> out;
    while (st.executeStep()) {
      TrialRow t = readTrial(st, impl_->path);
      StoredResult r = readResult(st, kTrialColumnCount, impl_->path, t.id);
      out.push_back({std::move(t), std::move(r)});
    }
    return out;
  });
}

std::optional<StoredResult> Store::trialResult(RowId trial_id) const {
  return impl_->guarded("read trial result", [&]() -> std::optional<StoredResult> {
    SQLite::Statement st(impl_->db,
                         std::string("SELECT ") + kResultColumns + " FROM trials WHERE id = ? AND status = 'finished'");
    st.bind(1, static_cast<std::int64_t>(trial_id));
    if (!st.executeStep()) return std::nullopt;
    return readResult(st, 0, impl_->path, trial_id);
  });
}

std::vector<SeriesRow> Store::trialSeries(RowId trial_id) const {
  return impl_->guarded("read trial series", [&] {
    SQLite::Statement st(impl_->db,
                         "SELECT t_s, heading_deg, sigma_deg, rowid FROM trial_series WHERE trial_id = ? "
                         "ORDER BY t_s, rowid");
    st.bind(1, static_cast<std::int64_t>(trial_id));
    std::vector<SeriesRow> out;
    while (st.executeStep()) {
      const RowReader row(st, impl_->path, "trial_series", rowIdAt(st, 3));
      out.push_back({row.real(0), row.real(1), row.real(2)});
    }
    return out;
  });
}

std::vector<nf::est::ImuSample> Store::readRecording(RowId trial_id) const {
  return impl_->guarded("read recording of trial " + std::to_string(trial_id), [&] {
    const RowId owner = recordingOwner(*impl_, trial_id);
    SQLite::Statement st(impl_->db,
                         "SELECT chunk_index, sample_count, sample_rate_hz, angle_lsb_rad, dv_lsb_m_s, "
                         "table_angle_lsb_rad, time_lsb_s, encoding, crc32, data, id FROM imu_recordings "
                         "WHERE trial_id = ? ORDER BY chunk_index");
    st.bind(1, static_cast<std::int64_t>(owner));
    std::vector<nf::est::ImuSample> out;
    std::int64_t expected_chunk = 0;
    while (st.executeStep()) {
      const RowReader row(st, impl_->path, "imu_recordings", rowIdAt(st, 10));
      const std::int64_t chunk = row.integer(0);
      const std::string context = "database '" + impl_->path + "': trial " + std::to_string(owner) +
                                  " recording chunk " + std::to_string(chunk);
      if (chunk != expected_chunk) {
        throw StoreError(StoreErrorKind::kCorrupt, "database '" + impl_->path + "': trial " + std::to_string(owner) +
                                                       " recording: chunk " + std::to_string(expected_chunk) +
                                                       " is missing");
      }
      ++expected_chunk;
      // The column says how to read the BLOB; a value this build does not know is refused here,
      // not left to whatever the BLOB's first byte happens to say.
      const SQLite::Column encoding = st.getColumn(7);
      if (!encoding.isInteger() || encoding.getInt64() != kRecordingEncoding) {
        throw StoreError(StoreErrorKind::kCorrupt,
                         context + ": encoding column " +
                             (encoding.isNull() ? std::string("NULL") : encoding.getString()) +
                             " is not one this nfbench reads (" + std::to_string(kRecordingEncoding) + ")");
      }
      RecordingFormat fmt;
      fmt.sample_rate_hz = row.real(2);
      fmt.angle_lsb_rad = row.real(3);
      fmt.dv_lsb_m_s = row.real(4);
      fmt.table_angle_lsb_rad = row.real(5);
      fmt.time_lsb_s = row.real(6);
      const std::int64_t count = row.integer(1);
      if (count < 0)
        throw StoreError(StoreErrorKind::kCorrupt,
                         context + ": sample_count " + std::to_string(count) + " is negative");
      const auto crc = static_cast<std::uint32_t>(row.integer(8));
      out.reserve(out.size() + static_cast<std::size_t>(count));
      decodeChunk(blob(st.getColumn(9)), static_cast<std::size_t>(count), crc, fmt, context, out);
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
    // Aggregates of the trial's chunks: a sum over text or a BLOB is not an integer.
    const RowReader row(st, impl_->path, "imu_recordings of trial", owner);
    RecordingInfo info;
    info.chunks = static_cast<std::size_t>(row.integer(0));
    info.samples = static_cast<std::size_t>(row.integer(1));
    info.blob_bytes = static_cast<std::size_t>(row.integer(2));
    return info;
  });
}

std::vector<RecordingChunk> Store::recordingChunks(RowId trial_id) const {
  return impl_->guarded("read recording chunks of trial " + std::to_string(trial_id), [&] {
    SQLite::Statement st(impl_->db,
                         "SELECT chunk_index, first_seq, sample_count, t0_s, sample_rate_hz, angle_lsb_rad, "
                         "dv_lsb_m_s, table_angle_lsb_rad, time_lsb_s, encoding, crc32, data, id FROM imu_recordings "
                         "WHERE trial_id = ? ORDER BY chunk_index");
    st.bind(1, static_cast<std::int64_t>(trial_id));
    std::vector<RecordingChunk> out;
    while (st.executeStep()) {
      const RowReader row(st, impl_->path, "imu_recordings", rowIdAt(st, 12));
      RecordingChunk c;
      c.chunk_index = row.integer(0);
      c.first_seq = row.integer(1);
      c.sample_count = row.integer(2);
      c.t0_s = row.real(3);
      c.format.sample_rate_hz = row.real(4);
      c.format.angle_lsb_rad = row.real(5);
      c.format.dv_lsb_m_s = row.real(6);
      c.format.table_angle_lsb_rad = row.real(7);
      c.format.time_lsb_s = row.real(8);
      c.encoding = row.integer(9);
      c.crc32 = static_cast<std::uint32_t>(row.integer(10));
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
  if (d.algorithm.empty()) throw StoreError(StoreErrorKind::kInvalidArgument, "derived result: algorithm is empty");
  return impl_->guarded("store derived result of trial " + std::to_string(original_trial_id), [&] {
    SQLite::Transaction tx(impl_->db, SQLite::TransactionBehavior::IMMEDIATE);
    SQLite::Statement find(impl_->db,
                           "SELECT campaign_id, trial_index, azimuth_deg, repeat, derived_from_trial_id, unit "
                           "FROM trials WHERE id = ?");
    find.bind(1, static_cast<std::int64_t>(original_trial_id));
    if (!find.executeStep()) {
      throw StoreError(StoreErrorKind::kNoSuchRow,
                       "database '" + impl_->path + "': no trial with id " + std::to_string(original_trial_id));
    }
    const RowReader original(find, impl_->path, "trials", original_trial_id);
    if (const std::optional<std::int64_t> derived_from = original.optInteger(4)) {
      throw StoreError(StoreErrorKind::kInvalidArgument, "trial " + std::to_string(original_trial_id) +
                                                             " is itself derived: reprocess its original, trial " +
                                                             std::to_string(*derived_from));
    }
    SQLite::Statement ins(impl_->db,
                          "INSERT INTO trials (campaign_id, trial_index, azimuth_deg, algorithm, repeat, status, "
                          "attempts, derived_from_trial_id, tuning_json, started_utc, uuid, unit) "
                          "VALUES (?, ?, ?, ?, ?, 'finished', 1, ?, ?, ?, ?, ?)");
    ins.bind(1, original.integer(0));
    ins.bind(2, original.smallInteger(1));
    ins.bind(3, original.real(2));
    ins.bind(4, d.algorithm);
    ins.bind(5, original.smallInteger(3));
    ins.bind(6, static_cast<std::int64_t>(original_trial_id));
    ins.bind(7, d.tuning_json);
    ins.bind(8, nowUtc());
    ins.bind(9, newUuid());
    ins.bind(10, original.smallInteger(5));  // a unit's trial is reprocessed as that unit's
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
    while (st.executeStep()) out.push_back(readTrial(st, impl_->path));
    return out;
  });
}

}  // namespace nf::db
