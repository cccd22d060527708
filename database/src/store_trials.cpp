// Plan trials and their life cycle (planned, running, finished, failed, aborted): the trial row
// reader, and finishTrial, which writes a trial's result, series, raw chunks, bus log and events in
// one transaction.
#include "store_internal.h"

#include <algorithm>

#include "nf/database/imu_recording.h"

namespace nf::db {

using namespace detail;  // the shared helpers of store_internal.h

// ---- trials -------------------------------------------------------------------------------------
namespace detail {

TrialRow readTrial(SQLite::Statement& st, const std::string& path) {
  TrialRow t;
  t.id = rowIdAt(st, 0);
  const RowReader row(st, path, "trials", t.id);
  t.campaign_id = row.integer(1);
  t.index = row.smallInteger(2);
  t.azimuth_deg = row.real(3);
  t.algorithm = text(st.getColumn(4));
  t.repeat = row.smallInteger(5);
  t.status = trialStatusFromString(text(st.getColumn(6)));
  t.attempts = row.smallInteger(7);
  t.last_error = text(st.getColumn(8));
  t.derived_from_trial_id = row.optInteger(9);
  t.tuning_json = text(st.getColumn(10));
  t.uuid = text(st.getColumn(11));
  t.stop_cause = readStopCause(st, 12, path, "trials", t.id);
  if (t.stop_cause) t.stop_cause->detail = t.last_error;
  t.unit = row.smallInteger(12 + kStopCauseColumnCount);  // (v8), after the stop cause
  return t;
}

void bindStopCause(SQLite::Statement& st, int first, const std::optional<StoredStopCause>& cause) {
  if (!cause) {
    for (int i = 0; i < kStopCauseColumnCount; ++i) st.bind(first + i);
    return;
  }
  st.bind(first, cause->kind);
  st.bind(first + 1, cause->device);
  st.bind(first + 2, cause->hal_error);
  st.bind(first + 3, cause->modbus_exception);
  st.bind(first + 4, cause->fault_code);
  st.bind(first + 5, cause->action);
  st.bind(first + 6, cause->unrecovered ? 1 : 0);
}

std::optional<StoredStopCause> readStopCause(SQLite::Statement& st, int first, const std::string& path,
                                             const char* table, RowId id) {
  if (st.getColumn(first).isNull()) return std::nullopt;
  const RowReader row(st, path, table, id);
  StoredStopCause c;
  c.kind = text(st.getColumn(first));
  c.device = text(st.getColumn(first + 1));
  c.hal_error = text(st.getColumn(first + 2));
  c.modbus_exception = row.smallInteger(first + 3);
  c.fault_code = row.smallInteger(first + 4);
  c.action = text(st.getColumn(first + 5));
  c.unrecovered = row.integer(first + 6) != 0;
  return c;
}

// The current status of a trial, or NoSuchRow.
TrialStatus statusOf(Store::Impl& impl, RowId trial_id) {
  SQLite::Statement st(impl.db, "SELECT status FROM trials WHERE id = ?");
  st.bind(1, static_cast<std::int64_t>(trial_id));
  if (!st.executeStep()) {
    throw StoreError(StoreErrorKind::kNoSuchRow,
                     "database '" + impl.path + "': no trial with id " + std::to_string(trial_id));
  }
  return trialStatusFromString(text(st.getColumn(0)));
}

void requireNotFinished(Store::Impl& impl, RowId trial_id, const char* what) {
  if (statusOf(impl, trial_id) == TrialStatus::kFinished) {
    throw StoreError(StoreErrorKind::kConflict, "database '" + impl.path + "': trial " + std::to_string(trial_id) +
                                                    " is already finished: cannot " + what);
  }
}

void validateResult(const StoredResult& r) {
  requireFinite(r.final_heading_deg, "final_heading_deg");
  requireFinite(r.heading_sigma_deg, "heading_sigma_deg");
  requireFinite(r.reference_heading_deg, "reference_heading_deg");
  requireFinite(r.heading_error_deg, "heading_error_deg");
  requireFinite(r.duration_s, "duration_s");
  if (r.converge_time_s) requireFinite(*r.converge_time_s, "converge_time_s");
  if (r.predicted_sigma_deg) requireFinite(*r.predicted_sigma_deg, "predicted_sigma_deg");
  requireJson(r.gates_json, "gates_json", true);
}

void bindResult(SQLite::Statement& st, int first, const StoredResult& r) {
  int i = first;
  // An empty start time keeps the one markRunning() recorded.
  if (r.started_utc.empty()) {
    st.bind(i++);
  } else {
    st.bind(i++, r.started_utc);
  }
  st.bind(i++, orNow(r.finished_utc));
  st.bind(i++, r.duration_s);
  st.bind(i++, r.final_heading_deg);
  st.bind(i++, r.heading_sigma_deg);
  st.bind(i++, r.reference_heading_deg);
  st.bind(i++, toString(r.reference_source));
  st.bind(i++, r.heading_error_deg);
  bindOpt(st, i++, r.converge_time_s);
  bindOpt(st, i++, r.predicted_sigma_deg);
  const IntegrityCounters& c = r.integrity;
  for (const std::int64_t v :
       {c.frames, c.samples, c.dropped, c.duplicated, c.out_of_order, c.crc_errors, c.bad_dlc, c.gaps, c.bad_lines}) {
    st.bind(i++, static_cast<std::int64_t>(v));
  }
  st.bind(i++, c.max_gap_s);
  st.bind(i++, c.jitter_rms_s);
  st.bind(i++, r.gates_json);
  st.bind(i++, r.notes);
  const TimingColumns& t = r.timing;
  st.bind(i++, t.method);
  for (const std::optional<double>& v : {t.poll_rtt_median_ms, t.poll_rtt_p99_ms, t.poll_rtt_jitter_ms}) {
    bindOpt(st, i++, v);
  }
  bindOpt(st, i++, t.poll_spikes);
  bindOpt(st, i++, t.imu_clock_ppm);
  bindOpt(st, i++, t.imu_clock_resyncs);
  bindOpt(st, i++, t.angle_residual_deg);
  bindOpt(st, i++, t.timing_cost_deg);
}

void insertSeries(SQLite::Database& db, RowId trial_id, const std::vector<SeriesRow>& series) {
  SQLite::Statement st(db, "INSERT INTO trial_series (trial_id, t_s, heading_deg, sigma_deg) VALUES (?, ?, ?, ?)");
  for (const SeriesRow& p : series) {
    st.bind(1, static_cast<std::int64_t>(trial_id));
    st.bind(2, p.t_s);
    st.bind(3, p.heading_deg);
    st.bind(4, p.sigma_deg);
    st.exec();
    st.reset();
  }
}

void insertEvent(SQLite::Database& db, RowId campaign_id, std::optional<RowId> trial_id, const EventRecord& e) {
  SQLite::Statement st(db, std::string("INSERT INTO events (campaign_id, trial_id, time_utc, kind, message, "
                                       "severity, stop_detail, ") +
                               kStopCauseColumns + ", unit) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)");
  st.bind(1, static_cast<std::int64_t>(campaign_id));
  bindOpt(st, 2, trial_id);
  st.bind(3, orNow(e.time_utc));
  st.bind(4, e.kind);
  st.bind(5, e.message);
  st.bind(6, std::string(nameOf(kEventSeverityNames, e.severity)));
  if (e.cause) {
    st.bind(7, e.cause->detail);
  } else {
    st.bind(7);
  }
  bindStopCause(st, 8, e.cause);
  if (e.unit) {
    st.bind(8 + kStopCauseColumnCount, *e.unit);
  } else {
    st.bind(8 + kStopCauseColumnCount);
  }
  st.exec();
}

void validateSeries(const std::vector<SeriesRow>& series) {
  for (std::size_t i = 0; i < series.size(); ++i) {
    const SeriesRow& p = series[i];
    if (!std::isfinite(p.t_s) || !std::isfinite(p.heading_deg) || !std::isfinite(p.sigma_deg)) {
      throw StoreError(StoreErrorKind::kInvalidArgument, "series point " + std::to_string(i) + " is not finite");
    }
  }
}

}  // namespace detail

std::vector<RowId> Store::insertPlannedTrials(RowId campaign_id, const std::vector<PlannedTrial>& trials) {
  impl_->requireWritable("insert trials");
  for (const auto& t : trials) {
    requireFinite(t.azimuth_deg, "azimuth_deg");
    if (t.algorithm.empty()) {
      throw StoreError(StoreErrorKind::kInvalidArgument,
                       "trial index " + std::to_string(t.index) + ": algorithm is empty");
    }
  }
  return impl_->guarded("insert planned trials", [&] {
    SQLite::Transaction tx(impl_->db, SQLite::TransactionBehavior::IMMEDIATE);
    impl_->requireCampaign(campaign_id);
    SQLite::Statement st(
        impl_->db,
        "INSERT INTO trials (campaign_id, trial_index, azimuth_deg, algorithm, repeat, status, uuid, unit) "
        "VALUES (?, ?, ?, ?, ?, 'planned', ?, ?)");
    std::vector<RowId> ids;
    ids.reserve(trials.size());
    for (const auto& t : trials) {
      st.bind(1, static_cast<std::int64_t>(campaign_id));
      st.bind(2, t.index);
      st.bind(3, t.azimuth_deg);
      st.bind(4, t.algorithm);
      st.bind(5, t.repeat);
      st.bind(6, newUuid());
      st.bind(7, t.unit);
      try {
        st.exec();
      } catch (const SQLite::Exception& e) {
        if ((e.getErrorCode() & 0xFF) == SQLITE_CONSTRAINT) {
          throw StoreError(StoreErrorKind::kInvalidArgument,
                           "campaign " + std::to_string(campaign_id) + ": trial index " + std::to_string(t.index) +
                               (t.unit != 0 ? " of unit " + std::to_string(t.unit) : "") + " is already planned");
        }
        throw;
      }
      st.reset();
      ids.push_back(impl_->db.getLastInsertRowid());
    }
    tx.commit();
    return ids;
  });
}

void Store::markRunning(RowId trial_id, int attempt) {
  impl_->requireWritable("mark a trial running");
  if (attempt < 1) {
    throw StoreError(StoreErrorKind::kInvalidArgument, "attempt must be >= 1, got " + std::to_string(attempt));
  }
  impl_->guarded("mark trial running", [&] {
    SQLite::Transaction tx(impl_->db, SQLite::TransactionBehavior::IMMEDIATE);
    requireNotFinished(*impl_, trial_id, "mark it running");
    SQLite::Statement st(impl_->db, "UPDATE trials SET status = 'running', attempts = ?, started_utc = ? WHERE id = ?");
    st.bind(1, attempt);
    st.bind(2, nowUtc());
    st.bind(3, static_cast<std::int64_t>(trial_id));
    st.exec();
    tx.commit();
  });
}

void Store::finishTrial(const TrialResultRecord& record) {
  impl_->requireWritable("finish a trial");
  validateResult(record.result);
  validateSeries(record.series);
  // Encode outside the transaction: the write lock is held only for the inserts.
  std::vector<EncodedChunk> chunks;
  const RecordingFormat& fmt = record.recording_format;
  const std::size_t n = record.raw_samples.size();
  for (std::size_t begin = 0; begin < n; begin += fmt.chunk_samples) {
    const std::size_t count = std::min(fmt.chunk_samples, n - begin);
    try {
      chunks.push_back(encodeChunk(record.raw_samples.data() + begin, count, fmt));
    } catch (const StoreError& e) {
      throw StoreError(e.kind(), "trial " + std::to_string(record.trial_id) + ": " + e.what() + " (chunk " +
                                     std::to_string(chunks.size()) + ")");
    }
  }
  // SQLite's default SQLITE_MAX_LENGTH: a longer BLOB would fail inside the transaction.
  constexpr std::size_t kMaxBlobBytes = 1000000000;
  if (record.bus_log && record.bus_log->data.size() > kMaxBlobBytes) {
    throw StoreError(StoreErrorKind::kInvalidArgument, "trial " + std::to_string(record.trial_id) + ": bus log is " +
                                                           std::to_string(record.bus_log->data.size()) +
                                                           " bytes, over SQLite's 1e9-byte BLOB limit");
  }
  impl_->guarded("finish trial " + std::to_string(record.trial_id), [&] {
    SQLite::Transaction tx(impl_->db, SQLite::TransactionBehavior::IMMEDIATE);
    SQLite::Statement find(impl_->db, "SELECT campaign_id, status, derived_from_trial_id FROM trials WHERE id = ?");
    find.bind(1, static_cast<std::int64_t>(record.trial_id));
    if (!find.executeStep()) {
      throw StoreError(StoreErrorKind::kNoSuchRow,
                       "database '" + impl_->path + "': no trial with id " + std::to_string(record.trial_id));
    }
    const RowId campaign_id = RowReader(find, impl_->path, "trials", record.trial_id).integer(0);
    if (trialStatusFromString(text(find.getColumn(1))) == TrialStatus::kFinished) {
      throw StoreError(StoreErrorKind::kConflict, "database '" + impl_->path + "': trial " +
                                                      std::to_string(record.trial_id) +
                                                      " is already finished: it is stored once");
    }
    if (!find.getColumn(2).isNull()) {
      throw StoreError(StoreErrorKind::kConflict,
                       "trial " + std::to_string(record.trial_id) + " is a derived result: use insertDerivedResult");
    }
    find.reset();

    SQLite::Statement up(impl_->db,
                         std::string("UPDATE trials SET status = 'finished', ") + kResultAssignments + " WHERE id = ?");
    bindResult(up, 1, record.result);
    up.bind(kResultBindCount + 1, static_cast<std::int64_t>(record.trial_id));
    up.exec();

    insertSeries(impl_->db, record.trial_id, record.series);

    SQLite::Statement ins(impl_->db,
                          "INSERT INTO imu_recordings (trial_id, chunk_index, first_seq, sample_count, t0_s, "
                          "sample_rate_hz, angle_lsb_rad, dv_lsb_m_s, table_angle_lsb_rad, time_lsb_s, "
                          "encoding, crc32, data) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)");
    for (std::size_t k = 0; k < chunks.size(); ++k) {
      const EncodedChunk& c = chunks[k];
      ins.bind(1, static_cast<std::int64_t>(record.trial_id));
      ins.bind(2, static_cast<std::int64_t>(k));
      ins.bind(3, static_cast<std::int64_t>(c.first_seq));
      ins.bind(4, static_cast<std::int64_t>(c.count));
      ins.bind(5, c.t0_s);
      ins.bind(6, fmt.sample_rate_hz);
      ins.bind(7, fmt.angle_lsb_rad);
      ins.bind(8, fmt.dv_lsb_m_s);
      ins.bind(9, fmt.table_angle_lsb_rad);
      ins.bind(10, fmt.time_lsb_s);
      ins.bind(11, kRecordingEncoding);
      ins.bind(12, static_cast<std::int64_t>(c.crc32));
      ins.bindNoCopy(13, c.data.data(), static_cast<int>(c.data.size()));
      ins.exec();
      ins.reset();
    }

    if (record.bus_log) {
      SQLite::Statement bl(impl_->db, "INSERT INTO trial_bus_logs (trial_id, format, data) VALUES (?, ?, ?)");
      bl.bind(1, static_cast<std::int64_t>(record.trial_id));
      bl.bind(2, record.bus_log->format);
      bl.bindNoCopy(3, record.bus_log->data.data(), static_cast<int>(record.bus_log->data.size()));
      bl.exec();
    }
    for (const EventRecord& e : record.events) insertEvent(impl_->db, campaign_id, record.trial_id, e);
    tx.commit();
  });
}

namespace {

void markEnded(Store::Impl& impl, RowId trial_id, const char* status, const std::string& reason,
               const std::optional<StoredStopCause>& cause) {
  impl.guarded(std::string("mark trial ") + status, [&] {
    SQLite::Transaction tx(impl.db, SQLite::TransactionBehavior::IMMEDIATE);
    requireNotFinished(impl, trial_id, (std::string("mark it ") + status).c_str());
    SQLite::Statement st(impl.db,
                         "UPDATE trials SET status = ?, last_error = ?, stop_kind = ?, stop_device = ?, "
                         "stop_hal_error = ?, stop_modbus_exception = ?, stop_fault_code = ?, stop_action = ?, "
                         "stop_unrecovered = ? WHERE id = ?");
    st.bind(1, status);
    st.bind(2, reason);
    bindStopCause(st, 3, cause);
    st.bind(3 + kStopCauseColumnCount, static_cast<std::int64_t>(trial_id));
    st.exec();
    tx.commit();
  });
}

}  // namespace

void Store::markFailed(RowId trial_id, const std::string& reason) {
  impl_->requireWritable("mark a trial failed");
  markEnded(*impl_, trial_id, "failed", reason, std::nullopt);
}

void Store::markFailed(RowId trial_id, const StoredStopCause& cause) {
  impl_->requireWritable("mark a trial failed");
  markEnded(*impl_, trial_id, "failed", cause.detail, cause);
}

void Store::markAborted(RowId trial_id, const StoredStopCause& cause) {
  impl_->requireWritable("mark a trial aborted");
  markEnded(*impl_, trial_id, "aborted", cause.detail, cause);
}

void Store::markAborted(RowId trial_id, const std::string& reason) {
  impl_->requireWritable("mark a trial aborted");
  markEnded(*impl_, trial_id, "aborted", reason, std::nullopt);
}

std::vector<TrialRow> Store::pendingTrials(RowId campaign_id, int max_attempts) const {
  return impl_->guarded("list pending trials", [&] {
    SQLite::Statement st(impl_->db, std::string(kTrialColumns) +
                                        " WHERE campaign_id = ? AND derived_from_trial_id IS NULL AND "
                                        "(status IN ('planned', 'running', 'aborted') OR "
                                        "(status = 'failed' AND attempts < ?)) ORDER BY trial_index, unit");
    st.bind(1, static_cast<std::int64_t>(campaign_id));
    st.bind(2, max_attempts);
    std::vector<TrialRow> out;
    while (st.executeStep()) out.push_back(readTrial(st, impl_->path));
    return out;
  });
}

std::vector<TrialRow> Store::trials(RowId campaign_id) const {
  return impl_->guarded("list trials", [&] {
    SQLite::Statement st(impl_->db, std::string(kTrialColumns) +
                                        " WHERE campaign_id = ? AND derived_from_trial_id IS NULL "
                                        "ORDER BY trial_index, unit");
    st.bind(1, static_cast<std::int64_t>(campaign_id));
    std::vector<TrialRow> out;
    while (st.executeStep()) out.push_back(readTrial(st, impl_->path));
    return out;
  });
}

std::optional<TrialRow> Store::trial(RowId trial_id) const {
  return impl_->guarded("read trial", [&]() -> std::optional<TrialRow> {
    SQLite::Statement st(impl_->db, std::string(kTrialColumns) + " WHERE id = ?");
    st.bind(1, static_cast<std::int64_t>(trial_id));
    if (!st.executeStep()) return std::nullopt;
    return readTrial(st, impl_->path);
  });
}

}  // namespace nf::db
