#pragma once
// Inside the SQLite store (not installed): the connection and transaction guard behind db::Store,
// the statement helpers every table's code shares, and the trial rows' reader and writers that the
// results and events code reuse. One file per record type includes it: store.cpp (opening,
// migrations), store_campaigns.cpp, store_trials.cpp, store_results.cpp, store_events.cpp (events,
// Allan curves, noise fits, plots), store_locks.cpp.
#include <sqlite3.h>

#include <SQLiteCpp/SQLiteCpp.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "nf/database/store.h"

namespace nf::db {
namespace detail {
inline StoreErrorKind kindOf(int sqlite_code) {
  switch (sqlite_code & 0xFF) {
    case SQLITE_BUSY:
    case SQLITE_LOCKED:
      return StoreErrorKind::Busy;
    case SQLITE_READONLY:
      return StoreErrorKind::ReadOnly;
    case SQLITE_NOTADB:
      return StoreErrorKind::NotSqlite;
    case SQLITE_CORRUPT:
      return StoreErrorKind::Corrupt;
    case SQLITE_CONSTRAINT:
      return StoreErrorKind::Conflict;
    case SQLITE_CANTOPEN:
      return StoreErrorKind::NotFound;
    default:
      return StoreErrorKind::Sql;
  }
}

inline StoreError translate(const SQLite::Exception& e, const std::string& path, const std::string& what) {
  return StoreError(kindOf(e.getErrorCode()), "database '" + path + "': " + what + ": " + e.what());
}

inline void requireJson(const std::string& text, const char* field, bool allow_empty) {
  if (allow_empty && text.empty()) return;
  if (!nlohmann::json::accept(text)) {
    throw StoreError(StoreErrorKind::InvalidArgument, std::string(field) + " is not valid JSON");
  }
}

inline void requireFinite(double v, const char* field) {
  if (!std::isfinite(v)) {
    throw StoreError(StoreErrorKind::InvalidArgument, std::string(field) + " is not finite");
  }
}

inline std::string orNow(const std::string& t) {
  return t.empty() ? nowUtc() : t;
}

inline std::optional<RowId> optId(const SQLite::Column& c) {
  if (c.isNull()) return std::nullopt;
  return c.getInt64();
}
inline std::optional<double> optDouble(const SQLite::Column& c) {
  if (c.isNull()) return std::nullopt;
  return c.getDouble();
}
// A result column that must hold a number: NULL (a damaged or hand-edited file) reads as NaN,
// never as the 0.0 SQLite would give, so a missing heading error cannot pass as a perfect one.
inline double numberOrNaN(const SQLite::Column& c) {
  return c.isNull() ? std::numeric_limits<double>::quiet_NaN() : c.getDouble();
}
inline std::string text(const SQLite::Column& c) {
  return c.isNull() ? std::string() : c.getString();
}

inline void bindOpt(SQLite::Statement& st, int index, const std::optional<RowId>& v) {
  if (v) {
    st.bind(index, static_cast<std::int64_t>(*v));
  } else {
    st.bind(index);
  }
}
inline void bindOpt(SQLite::Statement& st, int index, const std::optional<double>& v) {
  if (v) {
    st.bind(index, *v);
  } else {
    st.bind(index);
  }
}

inline std::vector<std::uint8_t> blob(const SQLite::Column& c) {
  const auto* p = static_cast<const std::uint8_t*>(c.getBlob());
  return std::vector<std::uint8_t>(p, p + c.getBytes());
}

}  // namespace detail

struct Store::Impl {
  Impl(std::string p, bool ro, SQLite::Database&& d) : path(std::move(p)), read_only(ro), db(std::move(d)) {}
  std::string path;
  bool read_only;
  int version = 0;
  SQLite::Database db;

  void requireWritable(const char* what) const {
    if (read_only) {
      throw StoreError(StoreErrorKind::ReadOnly, "database '" + path + "' is open read-only: cannot " + what);
    }
  }

  template <class F>
  auto guarded(const std::string& what, F&& f) const -> decltype(f()) {
    try {
      return f();
    } catch (const SQLite::Exception& e) {
      throw detail::translate(e, path, what);
    }
  }

  void requireCampaign(RowId id) {
    SQLite::Statement st(db, "SELECT 1 FROM campaigns WHERE id = ?");
    st.bind(1, static_cast<std::int64_t>(id));
    if (!st.executeStep()) {
      throw StoreError(StoreErrorKind::NoSuchRow, "database '" + path + "': no campaign with id " + std::to_string(id));
    }
  }
};
namespace detail {

inline constexpr const char* kTrialColumns =
    "SELECT id, campaign_id, trial_index, azimuth_deg, algorithm, repeat, status, attempts, "
    "last_error, derived_from_trial_id, tuning_json, uuid FROM trials";
// Binds the result columns at indices first..first+24 of the UPDATE/INSERT below.
inline constexpr const char* kResultAssignments =
    "started_utc = coalesce(?, started_utc), finished_utc = ?, duration_s = ?, final_heading_deg = ?, "
    "heading_sigma_deg = ?, reference_heading_deg = ?, reference_source = ?, heading_error_deg = ?, "
    "converge_time_s = ?, predicted_sigma_deg = ?, frames = ?, samples = ?, dropped = ?, "
    "duplicated = ?, out_of_order = ?, crc_errors = ?, bad_dlc = ?, gaps = ?, bad_lines = ?, max_gap_s = ?, "
    "jitter_rms_s = ?, gates_json = ?, notes = ?";
inline constexpr int kResultBindCount = 23;

TrialRow readTrial(SQLite::Statement& st);
void validateResult(const StoredResult& r);
void validateSeries(const std::vector<SeriesRow>& series);
/// Binds the result columns of kResultAssignments at indices first..first+kResultBindCount-1.
void bindResult(SQLite::Statement& st, int first, const StoredResult& r);
void insertSeries(SQLite::Database& db, RowId trial_id, const std::vector<SeriesRow>& series);
void insertEvent(SQLite::Database& db, RowId campaign_id, std::optional<RowId> trial_id, const EventRecord& e);

}  // namespace detail
}  // namespace nf::db
