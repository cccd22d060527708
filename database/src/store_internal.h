#pragma once
// Inside the SQLite store (not installed): the connection and transaction guard behind db::Store,
// the statement helpers every table's code shares, and the trial rows' reader and writers that the
// results and events code reuse. One file per record type includes it: store.cpp (opening,
// migrations), store_campaigns.cpp, store_trials.cpp, store_results.cpp, store_events.cpp (events,
// Allan curves, noise fits, plots), store_locks.cpp.
#include <sqlite3.h>

#include <SQLiteCpp/SQLiteCpp.h>

#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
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
      return StoreErrorKind::kBusy;
    case SQLITE_READONLY:
      return StoreErrorKind::kReadOnly;
    case SQLITE_NOTADB:
      return StoreErrorKind::kNotSqlite;
    case SQLITE_CORRUPT:
      return StoreErrorKind::kCorrupt;
    case SQLITE_CONSTRAINT:
      return StoreErrorKind::kConflict;
    case SQLITE_CANTOPEN:
      return StoreErrorKind::kNotFound;
    default:
      return StoreErrorKind::kSql;
  }
}

inline StoreError translate(const SQLite::Exception& e, const std::string& path, const std::string& what) {
  return StoreError(kindOf(e.getErrorCode()), "database '" + path + "': " + what + ": " + e.what());
}

inline void requireJson(const std::string& text, const char* field, bool allow_empty) {
  if (allow_empty && text.empty()) return;
  if (!nlohmann::json::accept(text)) {
    throw StoreError(StoreErrorKind::kInvalidArgument, std::string(field) + " is not valid JSON");
  }
}

inline void requireFinite(double v, const char* field) {
  if (!std::isfinite(v)) {
    throw StoreError(StoreErrorKind::kInvalidArgument, std::string(field) + " is not finite");
  }
}

inline std::string orNow(const std::string& t) {
  return t.empty() ? nowUtc() : t;
}

inline std::optional<RowId> optId(const SQLite::Column& c) {
  if (c.isNull()) return std::nullopt;
  return c.getInt64();
}

/// The numeric columns of one row read back. SQLite converts silently (text 'NaN' or a BLOB reads
/// as 0.0, a REAL 2.5 as the integer 2), so every read looks at the value's storage type first and
/// refuses, naming the database, table, row id and column, what is not the number it should be
/// (docs/database.md "Reading back what is stored").
class RowReader {
 public:
  RowReader(SQLite::Statement& st, const std::string& path, const char* table, std::int64_t rowid)
      : st_(st), path_(path), table_(table), rowid_(rowid) {}

  /// A REAL column that must hold a finite number (an integer is one too).
  double real(int i) const { return finite(i, realValue(i)); }
  /// A result column that must hold a number: NULL (a damaged or hand-edited file) reads as NaN,
  /// never as the 0.0 SQLite would give, so a missing heading error cannot pass as a perfect one.
  double realOrNaN(int i) const { return isNull(i) ? std::numeric_limits<double>::quiet_NaN() : real(i); }
  std::optional<double> optReal(int i) const {
    if (isNull(i)) return std::nullopt;
    return real(i);
  }
  /// A nullable REAL that older rows may lack (the integrity counters' times): NULL reads as 0.
  double realOrZero(int i) const { return isNull(i) ? 0.0 : real(i); }
  std::int64_t integer(int i) const {
    const int type = st_.getColumn(i).getType();
    if (type != SQLITE_INTEGER) refuse(i, "holds " + typeName(type) + ", not an integer");
    return st_.getColumn(i).getInt64();
  }
  /// A counter that rows stored before its schema version lack (bad_lines): NULL reads as 0.
  std::int64_t integerOrZero(int i) const { return isNull(i) ? 0 : integer(i); }
  std::optional<std::int64_t> optInteger(int i) const {
    if (isNull(i)) return std::nullopt;
    return integer(i);
  }
  /// An INTEGER column that must fit an int (indices, repeats, attempts).
  int smallInteger(int i) const {
    const std::int64_t v = integer(i);
    if (v < std::numeric_limits<int>::min() || v > std::numeric_limits<int>::max()) {
      refuse(i, "holds " + std::to_string(v) + ", beyond the range of an index");
    }
    return static_cast<int>(v);
  }

 private:
  bool isNull(int i) const { return st_.getColumn(i).getType() == SQLITE_NULL; }
  double realValue(int i) const {
    const int type = st_.getColumn(i).getType();
    if (type != SQLITE_FLOAT && type != SQLITE_INTEGER) refuse(i, "holds " + typeName(type) + ", not a number");
    return st_.getColumn(i).getDouble();
  }
  double finite(int i, double v) const {
    if (!std::isfinite(v)) refuse(i, "holds " + std::to_string(v) + ", not a finite number");
    return v;
  }
  static std::string typeName(int type) {
    switch (type) {
      case SQLITE_NULL:
        return "NULL";
      case SQLITE_TEXT:
        return "text";
      case SQLITE_BLOB:
        return "a BLOB";
      case SQLITE_FLOAT:
        return "a real number";
      default:
        return "an integer";
    }
  }
  [[noreturn]] void refuse(int i, const std::string& why) const {
    throw StoreError(StoreErrorKind::kCorrupt, "database '" + path_ + "': " + table_ + " row " +
                                                   std::to_string(rowid_) + ": column " + st_.getColumn(i).getName() +
                                                   " " + why);
  }

  SQLite::Statement& st_;
  const std::string& path_;
  const char* table_;
  std::int64_t rowid_;
};

/// The row id a reader names in its refusals: column `i` of an INTEGER PRIMARY KEY (or rowid),
/// which SQLite keeps an integer whatever the file says.
inline std::int64_t rowIdAt(SQLite::Statement& st, int i) {
  return st.getColumn(i).getInt64();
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
  Impl(std::string p, bool ro, bool mem, SQLite::Database&& d, int query_budget_ms)
      : path(std::move(p)), read_only(ro), memory(mem), budget(query_budget_ms), db(std::move(d)) {}
  /// A writer's clean close checkpoints the WAL into the main file and truncates it (see store.cpp).
  ~Impl();
  Impl(const Impl&) = delete;
  Impl& operator=(const Impl&) = delete;

  std::string path;
  bool read_only;
  bool memory;
  int version = 0;
  bool accepted = false;  ///< open() finished: the file passed every check
  /// A read-only open of an older file: `db` is a private migrated copy, and this the file's own
  /// connection, kept for backupTo (store.cpp, migratedCopy).
  std::unique_ptr<Impl> original;
  // The query guard (installGuards in store.cpp): when the running statement began, and why the
  // progress handler stopped it, so the refusal can say so.
  std::chrono::milliseconds budget;
  std::chrono::steady_clock::time_point statement_start{};
  enum class Stopped { kNo, kBudget, kSignal } stopped = Stopped::kNo;
  SQLite::Database db;

  /// A failed statement as one line naming the file: a statement the guard stopped says why.
  StoreError translate(const SQLite::Exception& e, const std::string& what) const;

  void requireWritable(const char* what) const {
    if (read_only) {
      throw StoreError(StoreErrorKind::kReadOnly, "database '" + path + "' is open read-only: cannot " + what);
    }
  }

  template <class F>
  auto guarded(const std::string& what, F&& f) const -> decltype(f()) {
    try {
      return f();
    } catch (const SQLite::Exception& e) {
      throw translate(e, what);
    }
  }

  void requireCampaign(RowId id) {
    SQLite::Statement st(db, "SELECT 1 FROM campaigns WHERE id = ?");
    st.bind(1, static_cast<std::int64_t>(id));
    if (!st.executeStep()) {
      throw StoreError(StoreErrorKind::kNoSuchRow,
                       "database '" + path + "': no campaign with id " + std::to_string(id));
    }
  }
};
namespace detail {

inline constexpr const char* kTrialColumns =
    "SELECT id, campaign_id, trial_index, azimuth_deg, algorithm, repeat, status, attempts, "
    "last_error, derived_from_trial_id, tuning_json, uuid, stop_kind, stop_device, stop_hal_error, "
    "stop_modbus_exception, stop_fault_code, stop_action, stop_unrecovered, unit FROM trials";
/// The stop-cause columns (v6) of trials and events, in the order bindStopCause and readStopCause use.
inline constexpr const char* kStopCauseColumns =
    "stop_kind, stop_device, stop_hal_error, stop_modbus_exception, stop_fault_code, stop_action, stop_unrecovered";
inline constexpr int kStopCauseColumnCount = 7;
// Binds the result columns at indices first..first+24 of the UPDATE/INSERT below.
inline constexpr const char* kResultAssignments =
    "started_utc = coalesce(?, started_utc), finished_utc = ?, duration_s = ?, final_heading_deg = ?, "
    "heading_sigma_deg = ?, reference_heading_deg = ?, reference_source = ?, heading_error_deg = ?, "
    "converge_time_s = ?, predicted_sigma_deg = ?, frames = ?, samples = ?, dropped = ?, "
    "duplicated = ?, out_of_order = ?, crc_errors = ?, bad_dlc = ?, gaps = ?, bad_lines = ?, max_gap_s = ?, "
    "jitter_rms_s = ?, gates_json = ?, notes = ?, timing_method = ?, poll_rtt_median_ms = ?, "
    "poll_rtt_p99_ms = ?, poll_rtt_jitter_ms = ?, poll_spikes = ?, imu_clock_ppm = ?, imu_clock_resyncs = ?, "
    "angle_residual_deg = ?, timing_cost_deg = ?";
inline constexpr int kResultBindCount = 32;

TrialRow readTrial(SQLite::Statement& st, const std::string& path);
/// Binds kStopCauseColumns at first..first+6 (NULLs for none).
void bindStopCause(SQLite::Statement& st, int first, const std::optional<StoredStopCause>& cause);
/// Reads kStopCauseColumns from column `first`; none when stop_kind is NULL (a row before v6).
/// The detail is the caller's to fill.
std::optional<StoredStopCause> readStopCause(SQLite::Statement& st, int first, const std::string& path,
                                             const char* table, RowId id);
void validateResult(const StoredResult& r);
void validateSeries(const std::vector<SeriesRow>& series);
/// Binds the result columns of kResultAssignments at indices first..first+kResultBindCount-1.
void bindResult(SQLite::Statement& st, int first, const StoredResult& r);
void insertSeries(SQLite::Database& db, RowId trial_id, const std::vector<SeriesRow>& series);
void insertEvent(SQLite::Database& db, RowId campaign_id, std::optional<RowId> trial_id, const EventRecord& e);

}  // namespace detail
}  // namespace nf::db
