// The SQLite store: every table's writer and reader, the migrations, the locks and the integrity
// checks behind db::Store. Over 800 lines, and not split yet: the statement helpers, the
// transaction guard and the row readers are file-local and shared by every table, so a split by
// record type first needs them in an internal header; that split (one row reader per record type)
// is open work of the "one way to do each thing" issue, not done in this change.
#include "nf/database/store.h"

#include <signal.h>
#include <sqlite3.h>
#include <sys/stat.h>
#include <unistd.h>

#include <SQLiteCpp/SQLiteCpp.h>

#include <array>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>

#include "nf/database/imu_recording.h"
#include "schema.h"

namespace nf::db {

// ---- names --------------------------------------------------------------------------------------
namespace {

template <class Enum, std::size_t N>
Enum fromString(const std::array<const char*, N>& names, const std::string& text, const char* what) {
  for (std::size_t i = 0; i < N; ++i) {
    if (text == names[i]) return static_cast<Enum>(i);
  }
  std::string allowed;
  for (const char* n : names) allowed += (allowed.empty() ? "" : ", ") + std::string(n);
  throw StoreError(StoreErrorKind::InvalidArgument, std::string(what) + " '" + text + "' is not one of " + allowed);
}

constexpr std::array<const char*, 5> kCampaignStatus = {"planned", "running", "paused", "completed", "aborted"};
constexpr std::array<const char*, 5> kTrialStatus = {"planned", "running", "finished", "failed", "aborted"};
constexpr std::array<const char*, 3> kReferenceSource = {"truth", "surveyed", "mean-of-trials"};

}  // namespace

const char* toString(CampaignStatus s) {
  return kCampaignStatus[static_cast<std::size_t>(s)];
}
CampaignStatus campaignStatusFromString(const std::string& t) {
  return fromString<CampaignStatus>(kCampaignStatus, t, "campaign status");
}
const char* toString(TrialStatus s) {
  return kTrialStatus[static_cast<std::size_t>(s)];
}
TrialStatus trialStatusFromString(const std::string& t) {
  return fromString<TrialStatus>(kTrialStatus, t, "trial status");
}
const char* toString(ReferenceSource s) {
  return kReferenceSource[static_cast<std::size_t>(s)];
}
ReferenceSource referenceSourceFromString(const std::string& t) {
  return fromString<ReferenceSource>(kReferenceSource, t, "reference_source");
}

const char* toString(StoreErrorKind kind) {
  switch (kind) {
    case StoreErrorKind::NotFound:
      return "not-found";
    case StoreErrorKind::NotSqlite:
      return "not-sqlite";
    case StoreErrorKind::NotNfbench:
      return "not-nfbench";
    case StoreErrorKind::SchemaTooNew:
      return "schema-too-new";
    case StoreErrorKind::NeedsMigration:
      return "needs-migration";
    case StoreErrorKind::ReadOnly:
      return "read-only";
    case StoreErrorKind::Busy:
      return "busy";
    case StoreErrorKind::Corrupt:
      return "corrupt";
    case StoreErrorKind::InvalidArgument:
      return "invalid-argument";
    case StoreErrorKind::NoSuchRow:
      return "no-such-row";
    case StoreErrorKind::Conflict:
      return "conflict";
    case StoreErrorKind::Sql:
      return "sql";
  }
  return "unknown";
}

std::string hostName() {
  char buf[256] = {};
  if (gethostname(buf, sizeof buf - 1) != 0) return "unknown";
  return buf;
}

std::string nowUtc() {
  const auto now = std::chrono::system_clock::now();
  const std::time_t secs = std::chrono::system_clock::to_time_t(now);
  const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(now.time_since_epoch()).count() % 1000;
  std::tm tm{};
  gmtime_r(&secs, &tm);
  char buf[40];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%S", &tm);
  char out[48];
  std::snprintf(out, sizeof out, "%s.%03dZ", buf, static_cast<int>(ms));
  return out;
}

// ---- errors -------------------------------------------------------------------------------------
namespace {

StoreErrorKind kindOf(int sqlite_code) {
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

StoreError translate(const SQLite::Exception& e, const std::string& path, const std::string& what) {
  return StoreError(kindOf(e.getErrorCode()), "database '" + path + "': " + what + ": " + e.what());
}

void requireJson(const std::string& text, const char* field, bool allow_empty) {
  if (allow_empty && text.empty()) return;
  if (!nlohmann::json::accept(text)) {
    throw StoreError(StoreErrorKind::InvalidArgument, std::string(field) + " is not valid JSON");
  }
}

void requireFinite(double v, const char* field) {
  if (!std::isfinite(v)) {
    throw StoreError(StoreErrorKind::InvalidArgument, std::string(field) + " is not finite");
  }
}

std::string orNow(const std::string& t) {
  return t.empty() ? nowUtc() : t;
}

std::string directoryOf(const std::string& path) {
  const auto slash = path.find_last_of('/');
  if (slash == std::string::npos) return ".";
  if (slash == 0) return "/";
  return path.substr(0, slash);
}

bool exists(const std::string& path) {
  struct stat st {};
  return ::stat(path.c_str(), &st) == 0;
}

// SQLite URI filenames percent-decode the path: escape what would otherwise be read as syntax.
std::string uriOf(const std::string& path) {
  std::string uri = "file:";
  for (const char c : path) {
    if (c == '%' || c == '?' || c == '#') {
      char buf[4];
      std::snprintf(buf, sizeof buf, "%%%02X", static_cast<unsigned char>(c));
      uri += buf;
    } else {
      uri += c;
    }
  }
  return uri;
}

std::optional<RowId> optId(const SQLite::Column& c) {
  if (c.isNull()) return std::nullopt;
  return c.getInt64();
}
std::optional<double> optDouble(const SQLite::Column& c) {
  if (c.isNull()) return std::nullopt;
  return c.getDouble();
}
// A result column that must hold a number: NULL (a damaged or hand-edited file) reads as NaN,
// never as the 0.0 SQLite would give, so a missing heading error cannot pass as a perfect one.
double numberOrNaN(const SQLite::Column& c) {
  return c.isNull() ? std::numeric_limits<double>::quiet_NaN() : c.getDouble();
}
std::string text(const SQLite::Column& c) {
  return c.isNull() ? std::string() : c.getString();
}

void bindOpt(SQLite::Statement& st, int index, const std::optional<RowId>& v) {
  if (v) {
    st.bind(index, static_cast<std::int64_t>(*v));
  } else {
    st.bind(index);
  }
}
void bindOpt(SQLite::Statement& st, int index, const std::optional<double>& v) {
  if (v) {
    st.bind(index, *v);
  } else {
    st.bind(index);
  }
}

std::vector<std::uint8_t> blob(const SQLite::Column& c) {
  const auto* p = static_cast<const std::uint8_t*>(c.getBlob());
  return std::vector<std::uint8_t>(p, p + c.getBytes());
}

}  // namespace

// ---- Impl ---------------------------------------------------------------------------------------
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
      throw translate(e, path, what);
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

namespace {

void applyMigrations(Store::Impl& impl, int from) {
  // BEGIN IMMEDIATE takes the write lock first, so two processes opening the same old file
  // cannot both migrate it: the second sees the new version once it gets the lock.
  SQLite::Transaction tx(impl.db, SQLite::TransactionBehavior::IMMEDIATE);
  int v = impl.db.execAndGet("PRAGMA user_version").getInt();
  if (v != from && v > kSchemaVersion) {
    throw StoreError(StoreErrorKind::SchemaTooNew, "database '" + impl.path + "' has schema version " +
                                                       std::to_string(v) + ", newer than this nfbench's " +
                                                       std::to_string(kSchemaVersion));
  }
  for (; v < kSchemaVersion; ++v) impl.db.exec(detail::kMigrations[static_cast<std::size_t>(v)]);
  tx.commit();
}

}  // namespace

Store Store::open(const std::string& path, OpenMode mode) {
  const bool memory = path == ":memory:";
  const bool present = memory ? false : exists(path);
  const std::string dir = directoryOf(path);
  const std::string quoted = "database '" + path + "'";
  bool fresh = false;
  bool immutable = false;

  // Every refusal below happens before SQLite has the file open for writing, so a refused file
  // is left byte-for-byte as it was.
  if (path.empty()) {
    // SQLite would open a private temporary database, and the run's results would vanish.
    throw StoreError(StoreErrorKind::InvalidArgument, "database '': the file name is empty");
  }
  if (!memory && !present) {
    if (mode.read_only || !mode.create_if_missing) {
      throw StoreError(StoreErrorKind::NotFound, quoted + ": no such file");
    }
    if (::access(dir.c_str(), W_OK | X_OK) != 0) {
      throw StoreError(StoreErrorKind::ReadOnly, quoted + ": cannot create it: directory '" + dir +
                                                     "' is not writable (" + std::strerror(errno) + ")");
    }
    fresh = true;
  } else if (!memory) {
    struct stat st {};
    ::stat(path.c_str(), &st);
    if (S_ISDIR(st.st_mode)) {
      throw StoreError(StoreErrorKind::NotSqlite, quoted + " is a directory, not an SQLite database");
    }
    std::ifstream in(path, std::ios::binary);
    if (!in) {
      throw StoreError(StoreErrorKind::NotFound,
                       quoted + ": cannot read it (" + std::string(std::strerror(errno)) + ")");
    }
    // The SQLite file format begins with this 16-byte string (sqlite.org/fileformat.html §1.3).
    static constexpr char kMagic[16] = {'S', 'Q', 'L', 'i', 't', 'e', ' ', 'f',
                                        'o', 'r', 'm', 'a', 't', ' ', '3', '\0'};
    char header[100] = {};
    in.read(header, sizeof header);
    const auto got = in.gcount();
    if (got == 0) {
      fresh = true;  // an empty file is an empty database to SQLite too
    } else if (got < static_cast<std::streamsize>(sizeof header) || std::memcmp(header, kMagic, sizeof kMagic) != 0) {
      throw StoreError(StoreErrorKind::NotSqlite, quoted + " is not an SQLite database (no SQLite header)");
    }
    if (!mode.read_only) {
      if (::access(path.c_str(), W_OK) != 0) {
        throw StoreError(StoreErrorKind::ReadOnly, quoted + " is not writable (" + std::string(std::strerror(errno)) +
                                                       "); open it read-only to read it");
      }
      if (::access(dir.c_str(), W_OK | X_OK) != 0) {
        throw StoreError(StoreErrorKind::ReadOnly, quoted + ": directory '" + dir + "' is not writable (" +
                                                       std::strerror(errno) +
                                                       "), and SQLite needs it for the WAL and journal files");
      }
    } else if (::access(dir.c_str(), W_OK) != 0 && !exists(path + "-wal")) {
      // Reading a WAL database needs its -shm file, which cannot be created here; with no -wal
      // file there is nothing beyond the main file to read, so open it as immutable.
      immutable = true;
    }
  }
  if (fresh && (mode.read_only || !mode.create_if_missing)) {
    // A reader (report, reprocess) never turns an empty file into a database.
    throw StoreError(StoreErrorKind::NotNfbench, quoted + " is empty, not an nfbench database");
  }

  int flags = mode.read_only ? SQLite::OPEN_READONLY : SQLite::OPEN_READWRITE;
  if (!mode.read_only && (fresh || memory)) flags |= SQLite::OPEN_CREATE;
  std::string name = path;
  if (immutable) {
    flags |= SQLite::OPEN_URI;
    name = uriOf(path) + "?immutable=1";
  }

  std::unique_ptr<Impl> impl;
  try {
    impl = std::make_unique<Impl>(path, mode.read_only, SQLite::Database(name, flags, mode.busy_timeout_ms));
  } catch (const SQLite::Exception& e) {
    throw translate(e, path, "cannot open it");
  }

  try {
    const auto app_id = impl->db.execAndGet("PRAGMA application_id").getInt();
    const int version = impl->db.execAndGet("PRAGMA user_version").getInt();
    const int objects = impl->db.execAndGet("SELECT count(*) FROM sqlite_master").getInt();
    if (app_id == 0 && version == 0 && objects == 0) {
      // No schema at all: an empty file, or one whose creation was interrupted before its first
      // commit. Either way there is nothing to lose by creating the schema in it.
      if (mode.read_only || !mode.create_if_missing) {
        throw StoreError(StoreErrorKind::NotNfbench, quoted + " is empty, not an nfbench database");
      }
      fresh = true;
    } else if (app_id != kApplicationId) {
      char buf[160];
      std::snprintf(buf, sizeof buf,
                    " is an SQLite database of another application (application_id 0x%08X, "
                    "nfbench's is 0x%08X)",
                    static_cast<unsigned>(app_id), static_cast<unsigned>(kApplicationId));
      throw StoreError(StoreErrorKind::NotNfbench, quoted + buf);
    } else if (version > kSchemaVersion) {
      throw StoreError(StoreErrorKind::SchemaTooNew, quoted + " has schema version " + std::to_string(version) +
                                                         ", newer than this nfbench's " +
                                                         std::to_string(kSchemaVersion) + ": use a newer nfbench");
    } else if (version < kSchemaVersion && mode.read_only) {
      throw StoreError(StoreErrorKind::NeedsMigration, quoted + " has schema version " + std::to_string(version) +
                                                           "; this nfbench would migrate it to " +
                                                           std::to_string(kSchemaVersion) +
                                                           " but it is opened read-only");
    }

    impl->db.exec("PRAGMA foreign_keys = ON");
    if (!mode.read_only) {
      // WAL: readers (a report, the GUI) never block the runner's writer, and one commit is one
      // append to the -wal file. synchronous=NORMAL in WAL mode syncs at checkpoints, not at every
      // commit: a power cut may lose the last commits but never corrupts the file or splits a
      // transaction, and a process crash (kill -9) loses nothing committed. Each trial is one
      // transaction, so the worst case is re-running the last trial or two after a power loss.
      const std::string journal = impl->db.execAndGet("PRAGMA journal_mode = WAL").getString();
      if (journal != "wal" && !memory) {
        throw StoreError(StoreErrorKind::Sql, quoted + ": cannot switch to WAL mode (got '" + journal + "')");
      }
      impl->db.exec("PRAGMA synchronous = NORMAL");
      if (fresh || version < kSchemaVersion) {
        const int from = fresh ? 0 : version;
        try {
          applyMigrations(*impl, from);
        } catch (const SQLite::Exception& e) {
          throw translate(e, path,
                          (fresh ? std::string("cannot create the schema")
                                 : "cannot migrate it from schema version " + std::to_string(from) + " to " +
                                       std::to_string(kSchemaVersion) + " (left unchanged)"));
        }
      }
    }
    impl->version = impl->db.execAndGet("PRAGMA user_version").getInt();
  } catch (const SQLite::Exception& e) {
    throw translate(e, path, "cannot read its header");
  }
  return Store(std::move(impl));
}

Store::Store(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Store::Store(Store&&) noexcept = default;
Store& Store::operator=(Store&&) noexcept = default;
Store::~Store() = default;

const std::string& Store::path() const {
  return impl_->path;
}
bool Store::readOnly() const {
  return impl_->read_only;
}
int Store::schemaVersion() const {
  return impl_->version;
}

// ---- campaigns ----------------------------------------------------------------------------------
namespace {

constexpr const char* kCampaignColumns =
    "SELECT id, name, plan_json, parameters_json, nfbench_version, host, started_utc, created_utc, "
    "status, uut_model, uut_serial, operator_name FROM campaigns";

CampaignRecord readCampaign(SQLite::Statement& st) {
  CampaignRecord c;
  c.id = st.getColumn(0).getInt64();
  c.name = text(st.getColumn(1));
  c.plan_json = text(st.getColumn(2));
  c.parameters_json = text(st.getColumn(3));
  c.provenance.nfbench_version = text(st.getColumn(4));
  c.provenance.host = text(st.getColumn(5));
  c.provenance.started_utc = text(st.getColumn(6));
  c.created_utc = text(st.getColumn(7));
  c.status = campaignStatusFromString(text(st.getColumn(8)));
  c.provenance.uut_model = text(st.getColumn(9));
  c.provenance.uut_serial = text(st.getColumn(10));
  c.provenance.operator_name = text(st.getColumn(11));
  return c;
}

void readDevices(SQLite::Database& db, CampaignRecord& c) {
  SQLite::Statement st(db, "SELECT role, identity FROM devices WHERE campaign_id = ? ORDER BY id");
  st.bind(1, static_cast<std::int64_t>(c.id));
  while (st.executeStep()) c.provenance.devices.push_back({text(st.getColumn(0)), text(st.getColumn(1))});
}

void insertDevice(SQLite::Database& db, RowId campaign_id, const DeviceIdentity& d) {
  SQLite::Statement st(db, "INSERT INTO devices (campaign_id, role, identity) VALUES (?, ?, ?)");
  st.bind(1, static_cast<std::int64_t>(campaign_id));
  st.bind(2, d.role);
  st.bind(3, d.identity);
  st.exec();
}

}  // namespace

RowId Store::createCampaign(const NewCampaign& c) {
  impl_->requireWritable("create a campaign");
  requireJson(c.plan_json, "plan_json", false);
  requireJson(c.parameters_json, "parameters_json", false);
  return impl_->guarded("create campaign", [&] {
    SQLite::Transaction tx(impl_->db, SQLite::TransactionBehavior::IMMEDIATE);
    SQLite::Statement st(impl_->db,
                         "INSERT INTO campaigns (name, plan_json, parameters_json, nfbench_version, host, "
                         "started_utc, created_utc, status, uut_model, uut_serial, operator_name) "
                         "VALUES (?, ?, ?, ?, ?, ?, ?, 'planned', ?, ?, ?)");
    const std::string now = nowUtc();
    st.bind(1, c.name);
    st.bind(2, c.plan_json);
    st.bind(3, c.parameters_json);
    st.bind(4, c.provenance.nfbench_version);
    st.bind(5, c.provenance.host);
    st.bind(6, c.provenance.started_utc.empty() ? now : c.provenance.started_utc);
    st.bind(7, now);
    st.bind(8, c.provenance.uut_model);
    st.bind(9, c.provenance.uut_serial);
    st.bind(10, c.provenance.operator_name);
    st.exec();
    const RowId id = impl_->db.getLastInsertRowid();
    for (const auto& d : c.provenance.devices) insertDevice(impl_->db, id, d);
    tx.commit();
    return id;
  });
}

void Store::setCampaignStatus(RowId id, CampaignStatus status) {
  impl_->requireWritable("set a campaign status");
  impl_->guarded("set campaign status", [&] {
    SQLite::Statement st(impl_->db, "UPDATE campaigns SET status = ? WHERE id = ?");
    st.bind(1, toString(status));
    st.bind(2, static_cast<std::int64_t>(id));
    if (st.exec() != 1) {
      throw StoreError(StoreErrorKind::NoSuchRow,
                       "database '" + impl_->path + "': no campaign with id " + std::to_string(id));
    }
  });
}

std::optional<CampaignRecord> Store::campaign(RowId id) const {
  return impl_->guarded("read campaign", [&]() -> std::optional<CampaignRecord> {
    SQLite::Statement st(impl_->db, std::string(kCampaignColumns) + " WHERE id = ?");
    st.bind(1, static_cast<std::int64_t>(id));
    if (!st.executeStep()) return std::nullopt;
    CampaignRecord c = readCampaign(st);
    readDevices(impl_->db, c);
    return c;
  });
}

std::vector<CampaignRecord> Store::campaigns() const {
  return impl_->guarded("list campaigns", [&] {
    std::vector<CampaignRecord> out;
    SQLite::Statement st(impl_->db, std::string(kCampaignColumns) + " ORDER BY id");
    while (st.executeStep()) out.push_back(readCampaign(st));
    for (auto& c : out) readDevices(impl_->db, c);
    return out;
  });
}

std::optional<RowId> Store::latestCampaignId() const {
  return impl_->guarded("find latest campaign", [&]() -> std::optional<RowId> {
    SQLite::Statement st(impl_->db, "SELECT max(id) FROM campaigns");
    st.executeStep();
    return optId(st.getColumn(0));
  });
}

void Store::addDevice(RowId campaign_id, const DeviceIdentity& device) {
  impl_->requireWritable("add a device");
  impl_->guarded("add device", [&] {
    impl_->requireCampaign(campaign_id);
    insertDevice(impl_->db, campaign_id, device);
  });
}

// ---- trials -------------------------------------------------------------------------------------
namespace {

constexpr const char* kTrialColumns =
    "SELECT id, campaign_id, trial_index, azimuth_deg, algorithm, repeat, status, attempts, "
    "last_error, derived_from_trial_id, tuning_json FROM trials";

TrialRow readTrial(SQLite::Statement& st) {
  TrialRow t;
  t.id = st.getColumn(0).getInt64();
  t.campaign_id = st.getColumn(1).getInt64();
  t.index = st.getColumn(2).getInt();
  t.azimuth_deg = st.getColumn(3).getDouble();
  t.algorithm = text(st.getColumn(4));
  t.repeat = st.getColumn(5).getInt();
  t.status = trialStatusFromString(text(st.getColumn(6)));
  t.attempts = st.getColumn(7).getInt();
  t.last_error = text(st.getColumn(8));
  t.derived_from_trial_id = optId(st.getColumn(9));
  t.tuning_json = text(st.getColumn(10));
  return t;
}

// The current status of a trial, or NoSuchRow.
TrialStatus statusOf(Store::Impl& impl, RowId trial_id) {
  SQLite::Statement st(impl.db, "SELECT status FROM trials WHERE id = ?");
  st.bind(1, static_cast<std::int64_t>(trial_id));
  if (!st.executeStep()) {
    throw StoreError(StoreErrorKind::NoSuchRow,
                     "database '" + impl.path + "': no trial with id " + std::to_string(trial_id));
  }
  return trialStatusFromString(text(st.getColumn(0)));
}

void requireNotFinished(Store::Impl& impl, RowId trial_id, const char* what) {
  if (statusOf(impl, trial_id) == TrialStatus::Finished) {
    throw StoreError(StoreErrorKind::Conflict, "database '" + impl.path + "': trial " + std::to_string(trial_id) +
                                                   " is already finished: cannot " + what);
  }
}

void validateResult(const TrialResult& r) {
  requireFinite(r.final_heading_deg, "final_heading_deg");
  requireFinite(r.heading_sigma_deg, "heading_sigma_deg");
  requireFinite(r.reference_heading_deg, "reference_heading_deg");
  requireFinite(r.heading_error_deg, "heading_error_deg");
  requireFinite(r.duration_s, "duration_s");
  if (r.converge_time_s) requireFinite(*r.converge_time_s, "converge_time_s");
  if (r.predicted_sigma_deg) requireFinite(*r.predicted_sigma_deg, "predicted_sigma_deg");
  requireJson(r.gates_json, "gates_json", true);
}

// Binds the result columns at indices first..first+24 of the UPDATE/INSERT below.
constexpr const char* kResultAssignments =
    "started_utc = coalesce(?, started_utc), finished_utc = ?, duration_s = ?, final_heading_deg = ?, "
    "heading_sigma_deg = ?, reference_heading_deg = ?, reference_source = ?, heading_error_deg = ?, "
    "converge_time_s = ?, predicted_sigma_deg = ?, frames = ?, samples = ?, dropped = ?, "
    "duplicated = ?, out_of_order = ?, crc_errors = ?, bad_dlc = ?, gaps = ?, bad_lines = ?, max_gap_s = ?, "
    "jitter_rms_s = ?, gates_json = ?, notes = ?";
constexpr int kResultBindCount = 23;

void bindResult(SQLite::Statement& st, int first, const TrialResult& r) {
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
}

void insertSeries(SQLite::Database& db, RowId trial_id, const std::vector<SeriesPoint>& series) {
  SQLite::Statement st(db, "INSERT INTO trial_series (trial_id, t_s, heading_deg, sigma_deg) VALUES (?, ?, ?, ?)");
  for (const SeriesPoint& p : series) {
    st.bind(1, static_cast<std::int64_t>(trial_id));
    st.bind(2, p.t_s);
    st.bind(3, p.heading_deg);
    st.bind(4, p.sigma_deg);
    st.exec();
    st.reset();
  }
}

void insertEvent(SQLite::Database& db, RowId campaign_id, std::optional<RowId> trial_id, const EventRecord& e) {
  SQLite::Statement st(db,
                       "INSERT INTO events (campaign_id, trial_id, time_utc, kind, message) VALUES (?, ?, ?, ?, ?)");
  st.bind(1, static_cast<std::int64_t>(campaign_id));
  bindOpt(st, 2, trial_id);
  st.bind(3, orNow(e.time_utc));
  st.bind(4, e.kind);
  st.bind(5, e.message);
  st.exec();
}

void validateSeries(const std::vector<SeriesPoint>& series) {
  for (std::size_t i = 0; i < series.size(); ++i) {
    const SeriesPoint& p = series[i];
    if (!std::isfinite(p.t_s) || !std::isfinite(p.heading_deg) || !std::isfinite(p.sigma_deg)) {
      throw StoreError(StoreErrorKind::InvalidArgument, "series point " + std::to_string(i) + " is not finite");
    }
  }
}

}  // namespace

std::vector<RowId> Store::insertPlannedTrials(RowId campaign_id, const std::vector<PlannedTrial>& trials) {
  impl_->requireWritable("insert trials");
  for (const auto& t : trials) {
    requireFinite(t.azimuth_deg, "azimuth_deg");
    if (t.algorithm.empty()) {
      throw StoreError(StoreErrorKind::InvalidArgument,
                       "trial index " + std::to_string(t.index) + ": algorithm is empty");
    }
  }
  return impl_->guarded("insert planned trials", [&] {
    SQLite::Transaction tx(impl_->db, SQLite::TransactionBehavior::IMMEDIATE);
    impl_->requireCampaign(campaign_id);
    SQLite::Statement st(impl_->db,
                         "INSERT INTO trials (campaign_id, trial_index, azimuth_deg, algorithm, repeat, status) "
                         "VALUES (?, ?, ?, ?, ?, 'planned')");
    std::vector<RowId> ids;
    ids.reserve(trials.size());
    for (const auto& t : trials) {
      st.bind(1, static_cast<std::int64_t>(campaign_id));
      st.bind(2, t.index);
      st.bind(3, t.azimuth_deg);
      st.bind(4, t.algorithm);
      st.bind(5, t.repeat);
      try {
        st.exec();
      } catch (const SQLite::Exception& e) {
        if ((e.getErrorCode() & 0xFF) == SQLITE_CONSTRAINT) {
          throw StoreError(StoreErrorKind::InvalidArgument, "campaign " + std::to_string(campaign_id) +
                                                                ": trial index " + std::to_string(t.index) +
                                                                " is already planned");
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
    throw StoreError(StoreErrorKind::InvalidArgument, "attempt must be >= 1, got " + std::to_string(attempt));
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
    throw StoreError(StoreErrorKind::InvalidArgument, "trial " + std::to_string(record.trial_id) + ": bus log is " +
                                                          std::to_string(record.bus_log->data.size()) +
                                                          " bytes, over SQLite's 1e9-byte BLOB limit");
  }
  impl_->guarded("finish trial " + std::to_string(record.trial_id), [&] {
    SQLite::Transaction tx(impl_->db, SQLite::TransactionBehavior::IMMEDIATE);
    SQLite::Statement find(impl_->db, "SELECT campaign_id, status, derived_from_trial_id FROM trials WHERE id = ?");
    find.bind(1, static_cast<std::int64_t>(record.trial_id));
    if (!find.executeStep()) {
      throw StoreError(StoreErrorKind::NoSuchRow,
                       "database '" + impl_->path + "': no trial with id " + std::to_string(record.trial_id));
    }
    const RowId campaign_id = find.getColumn(0).getInt64();
    if (trialStatusFromString(text(find.getColumn(1))) == TrialStatus::Finished) {
      throw StoreError(StoreErrorKind::Conflict, "database '" + impl_->path + "': trial " +
                                                     std::to_string(record.trial_id) +
                                                     " is already finished: it is stored once");
    }
    if (!find.getColumn(2).isNull()) {
      throw StoreError(StoreErrorKind::Conflict,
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

void markEnded(Store::Impl& impl, RowId trial_id, const char* status, const std::string& reason) {
  impl.guarded(std::string("mark trial ") + status, [&] {
    SQLite::Transaction tx(impl.db, SQLite::TransactionBehavior::IMMEDIATE);
    requireNotFinished(impl, trial_id, (std::string("mark it ") + status).c_str());
    SQLite::Statement st(impl.db, "UPDATE trials SET status = ?, last_error = ? WHERE id = ?");
    st.bind(1, status);
    st.bind(2, reason);
    st.bind(3, static_cast<std::int64_t>(trial_id));
    st.exec();
    tx.commit();
  });
}

}  // namespace

void Store::markFailed(RowId trial_id, const std::string& reason) {
  impl_->requireWritable("mark a trial failed");
  markEnded(*impl_, trial_id, "failed", reason);
}

void Store::markAborted(RowId trial_id, const std::string& reason) {
  impl_->requireWritable("mark a trial aborted");
  markEnded(*impl_, trial_id, "aborted", reason);
}

std::vector<TrialRow> Store::pendingTrials(RowId campaign_id, int max_attempts) const {
  return impl_->guarded("list pending trials", [&] {
    SQLite::Statement st(impl_->db, std::string(kTrialColumns) +
                                        " WHERE campaign_id = ? AND derived_from_trial_id IS NULL AND "
                                        "(status IN ('planned', 'running', 'aborted') OR "
                                        "(status = 'failed' AND attempts < ?)) ORDER BY trial_index");
    st.bind(1, static_cast<std::int64_t>(campaign_id));
    st.bind(2, max_attempts);
    std::vector<TrialRow> out;
    while (st.executeStep()) out.push_back(readTrial(st));
    return out;
  });
}

std::vector<TrialRow> Store::trials(RowId campaign_id) const {
  return impl_->guarded("list trials", [&] {
    SQLite::Statement st(impl_->db, std::string(kTrialColumns) +
                                        " WHERE campaign_id = ? AND derived_from_trial_id IS NULL "
                                        "ORDER BY trial_index");
    st.bind(1, static_cast<std::int64_t>(campaign_id));
    std::vector<TrialRow> out;
    while (st.executeStep()) out.push_back(readTrial(st));
    return out;
  });
}

std::optional<TrialRow> Store::trial(RowId trial_id) const {
  return impl_->guarded("read trial", [&]() -> std::optional<TrialRow> {
    SQLite::Statement st(impl_->db, std::string(kTrialColumns) + " WHERE id = ?");
    st.bind(1, static_cast<std::int64_t>(trial_id));
    if (!st.executeStep()) return std::nullopt;
    return readTrial(st);
  });
}

// ---- results ------------------------------------------------------------------------------------
namespace {

constexpr const char* kResultColumns =
    "started_utc, finished_utc, duration_s, final_heading_deg, heading_sigma_deg, "
    "reference_heading_deg, reference_source, heading_error_deg, converge_time_s, "
    "predicted_sigma_deg, frames, samples, dropped, duplicated, out_of_order, crc_errors, bad_dlc, "
    "gaps, bad_lines, max_gap_s, jitter_rms_s, gates_json, notes";

TrialResult readResult(SQLite::Statement& st, int first) {
  TrialResult r;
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

constexpr int kTrialColumnCount = 11;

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
    SQLite::Statement st(impl_->db, std::string("SELECT id, campaign_id, trial_index, azimuth_deg, algorithm, repeat, "
                                                "status, attempts, last_error, derived_from_trial_id, tuning_json, ") +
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

std::optional<TrialResult> Store::trialResult(RowId trial_id) const {
  return impl_->guarded("read trial result", [&]() -> std::optional<TrialResult> {
    SQLite::Statement st(impl_->db,
                         std::string("SELECT ") + kResultColumns + " FROM trials WHERE id = ? AND status = 'finished'");
    st.bind(1, static_cast<std::int64_t>(trial_id));
    if (!st.executeStep()) return std::nullopt;
    return readResult(st, 0);
  });
}

std::vector<SeriesPoint> Store::trialSeries(RowId trial_id) const {
  return impl_->guarded("read trial series", [&] {
    SQLite::Statement st(impl_->db,
                         "SELECT t_s, heading_deg, sigma_deg FROM trial_series WHERE trial_id = ? ORDER BY t_s, rowid");
    st.bind(1, static_cast<std::int64_t>(trial_id));
    std::vector<SeriesPoint> out;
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
                          "attempts, derived_from_trial_id, tuning_json, started_utc) "
                          "VALUES (?, ?, ?, ?, ?, 'finished', 1, ?, ?, ?)");
    ins.bind(1, find.getColumn(0).getInt64());
    ins.bind(2, find.getColumn(1).getInt());
    ins.bind(3, find.getColumn(2).getDouble());
    ins.bind(4, d.algorithm);
    ins.bind(5, find.getColumn(3).getInt());
    ins.bind(6, static_cast<std::int64_t>(original_trial_id));
    ins.bind(7, d.tuning_json);
    ins.bind(8, nowUtc());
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

// ---- events, Allan, noise fits, plots -----------------------------------------------------------
RowId Store::addEvent(RowId campaign_id, std::optional<RowId> trial_id, const EventRecord& event) {
  impl_->requireWritable("add an event");
  return impl_->guarded("add event", [&] {
    impl_->requireCampaign(campaign_id);
    insertEvent(impl_->db, campaign_id, trial_id, event);
    return impl_->db.getLastInsertRowid();
  });
}

std::vector<StoredEvent> Store::events(RowId campaign_id) const {
  return impl_->guarded("list events", [&] {
    SQLite::Statement st(impl_->db,
                         "SELECT id, campaign_id, trial_id, time_utc, kind, message FROM events "
                         "WHERE campaign_id = ? ORDER BY id");
    st.bind(1, static_cast<std::int64_t>(campaign_id));
    std::vector<StoredEvent> out;
    while (st.executeStep()) {
      out.push_back({st.getColumn(0).getInt64(),
                     st.getColumn(1).getInt64(),
                     optId(st.getColumn(2)),
                     {text(st.getColumn(3)), text(st.getColumn(4)), text(st.getColumn(5))}});
    }
    return out;
  });
}

// ---- ownership locks ----------------------------------------------------------------------------
namespace {

std::string readFirstLine(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  return line;
}

// Field 22 of /proc/PID/stat (start time in clock ticks after boot); "" when the process is gone
// or a zombie (killed, not yet reaped: it holds nothing any more).
std::string startTicks(std::int64_t pid) {
  const std::string stat = readFirstLine("/proc/" + std::to_string(pid) + "/stat");
  const auto close = stat.rfind(')');  // the command name may hold spaces and parentheses
  if (close == std::string::npos) return "";
  std::istringstream rest(stat.substr(close + 2));
  std::string field;
  for (int i = 3; i <= 22 && rest >> field; ++i) {
    if (i == 3 && (field == "Z" || field == "X")) return "";
    if (i == 22) return field;
  }
  return "";
}

std::string processStart(std::int64_t pid) {
  const std::string ticks = startTicks(pid);
  if (ticks.empty()) return "";
  return readFirstLine("/proc/sys/kernel/random/boot_id") + ":" + ticks;
}

LockHolder readLock(SQLite::Statement& st) {
  LockHolder h;
  h.resource = text(st.getColumn(0));
  h.campaign_id = optId(st.getColumn(1));
  h.pid = st.getColumn(2).getInt64();
  h.host = text(st.getColumn(3));
  h.process_start = text(st.getColumn(4));
  h.acquired_utc = text(st.getColumn(5));
  return h;
}

constexpr const char* kLockColumns = "SELECT resource, campaign_id, pid, host, process_start, acquired_utc FROM locks";

}  // namespace

LockHolder thisProcess() {
  LockHolder h;
  h.pid = static_cast<std::int64_t>(::getpid());
  h.host = hostName();
  h.process_start = processStart(h.pid);
  return h;
}

bool holderIsGone(const LockHolder& holder) {
  if (holder.host != hostName()) return false;  // another host's process cannot be checked from here
  if (holder.pid <= 0) return true;
  if (::kill(static_cast<pid_t>(holder.pid), 0) != 0 && errno == ESRCH) return true;
  // The pid is in use: by the holder, or by a later process that was given the same pid (after
  // the holder died, or after a reboot).
  const std::string now = processStart(holder.pid);
  return now.empty() || (!holder.process_start.empty() && now != holder.process_start);
}

std::optional<LockHolder> Store::tryLock(const std::string& resource, std::optional<RowId> campaign_id) {
  impl_->requireWritable("take a lock");
  return impl_->guarded("take lock '" + resource + "'", [&]() -> std::optional<LockHolder> {
    SQLite::Transaction tx(impl_->db, SQLite::TransactionBehavior::IMMEDIATE);
    const LockHolder me = thisProcess();
    SQLite::Statement get(impl_->db, std::string(kLockColumns) + " WHERE resource = ?");
    get.bind(1, resource);
    if (get.executeStep()) {
      const LockHolder held = readLock(get);
      const bool mine = held.host == me.host && held.pid == me.pid && held.process_start == me.process_start;
      if (!mine && !holderIsGone(held)) return held;
    }
    get.reset();
    SQLite::Statement put(impl_->db,
                          "INSERT OR REPLACE INTO locks (resource, campaign_id, pid, host, process_start, "
                          "acquired_utc) VALUES (?, ?, ?, ?, ?, ?)");
    put.bind(1, resource);
    bindOpt(put, 2, campaign_id);
    put.bind(3, me.pid);
    put.bind(4, me.host);
    put.bind(5, me.process_start);
    put.bind(6, nowUtc());
    put.exec();
    tx.commit();
    return std::nullopt;
  });
}

void Store::unlock(const std::string& resource) {
  impl_->requireWritable("release a lock");
  impl_->guarded("release lock '" + resource + "'", [&] {
    const LockHolder me = thisProcess();
    SQLite::Statement st(impl_->db, "DELETE FROM locks WHERE resource = ? AND pid = ? AND host = ?");
    st.bind(1, resource);
    st.bind(2, me.pid);
    st.bind(3, me.host);
    st.exec();
  });
}

void Store::breakLock(const std::string& resource) {
  impl_->requireWritable("break a lock");
  impl_->guarded("break lock '" + resource + "'", [&] {
    SQLite::Statement st(impl_->db, "DELETE FROM locks WHERE resource = ?");
    st.bind(1, resource);
    st.exec();
  });
}

std::vector<LockHolder> Store::locks() const {
  return impl_->guarded("list locks", [&] {
    std::vector<LockHolder> out;
    SQLite::Statement st(impl_->db, std::string(kLockColumns) + " ORDER BY resource");
    while (st.executeStep()) out.push_back(readLock(st));
    return out;
  });
}

RowId Store::storeAllanCurve(const AllanCurveRecord& curve) {
  impl_->requireWritable("store an Allan curve");
  for (std::size_t i = 0; i < curve.points.size(); ++i) {
    const AllanPoint& p = curve.points[i];
    if (!std::isfinite(p.tau_s) || !std::isfinite(p.adev) || !std::isfinite(p.adev_lo) || !std::isfinite(p.adev_hi)) {
      throw StoreError(StoreErrorKind::InvalidArgument,
                       "Allan curve '" + curve.dataset + "' point " + std::to_string(i) + " is not finite");
    }
  }
  return impl_->guarded("store Allan curve", [&] {
    SQLite::Transaction tx(impl_->db, SQLite::TransactionBehavior::IMMEDIATE);
    SQLite::Statement st(
        impl_->db,
        "INSERT INTO allan_curves (dataset, campaign_id, trial_id, unit, created_utc) VALUES (?, ?, ?, ?, ?)");
    st.bind(1, curve.dataset);
    bindOpt(st, 2, curve.campaign_id);
    bindOpt(st, 3, curve.trial_id);
    st.bind(4, curve.unit);
    st.bind(5, nowUtc());
    st.exec();
    const RowId id = impl_->db.getLastInsertRowid();
    SQLite::Statement pt(
        impl_->db, "INSERT INTO allan_points (curve_id, tau_s, adev, adev_lo, adev_hi, n) VALUES (?, ?, ?, ?, ?, ?)");
    for (const AllanPoint& p : curve.points) {
      pt.bind(1, static_cast<std::int64_t>(id));
      pt.bind(2, p.tau_s);
      pt.bind(3, p.adev);
      pt.bind(4, p.adev_lo);
      pt.bind(5, p.adev_hi);
      pt.bind(6, static_cast<std::int64_t>(p.n));
      pt.exec();
      pt.reset();
    }
    tx.commit();
    return id;
  });
}

std::vector<AllanCurveRecord> Store::allanCurves(std::optional<RowId> campaign_id) const {
  return impl_->guarded("list Allan curves", [&] {
    SQLite::Statement st(impl_->db,
                         "SELECT id, dataset, campaign_id, trial_id, unit FROM allan_curves "
                         "WHERE ? IS NULL OR campaign_id = ? ORDER BY id");
    bindOpt(st, 1, campaign_id);
    bindOpt(st, 2, campaign_id);
    std::vector<std::pair<RowId, AllanCurveRecord>> curves;
    while (st.executeStep()) {
      AllanCurveRecord c;
      c.dataset = text(st.getColumn(1));
      c.campaign_id = optId(st.getColumn(2));
      c.trial_id = optId(st.getColumn(3));
      c.unit = text(st.getColumn(4));
      curves.emplace_back(st.getColumn(0).getInt64(), std::move(c));
    }
    SQLite::Statement pt(impl_->db,
                         "SELECT tau_s, adev, adev_lo, adev_hi, n FROM allan_points WHERE curve_id = ? ORDER BY tau_s");
    std::vector<AllanCurveRecord> out;
    for (auto& [id, c] : curves) {
      pt.bind(1, static_cast<std::int64_t>(id));
      while (pt.executeStep()) {
        c.points.push_back({pt.getColumn(0).getDouble(), pt.getColumn(1).getDouble(), pt.getColumn(2).getDouble(),
                            pt.getColumn(3).getDouble(), pt.getColumn(4).getInt64()});
      }
      pt.reset();
      out.push_back(std::move(c));
    }
    return out;
  });
}

RowId Store::storeNoiseFit(const NoiseFitRecord& fit) {
  impl_->requireWritable("store a noise fit");
  for (const auto& t : fit.terms) {
    if (!std::isfinite(t.value) || !std::isfinite(t.lo) || !std::isfinite(t.hi)) {
      throw StoreError(StoreErrorKind::InvalidArgument,
                       "noise fit '" + fit.dataset + "' term '" + t.term + "' is not finite");
    }
  }
  return impl_->guarded("store noise fit", [&] {
    SQLite::Transaction tx(impl_->db, SQLite::TransactionBehavior::IMMEDIATE);
    SQLite::Statement st(impl_->db,
                         "INSERT INTO noise_fits (dataset, campaign_id, trial_id, created_utc) VALUES (?, ?, ?, ?)");
    st.bind(1, fit.dataset);
    bindOpt(st, 2, fit.campaign_id);
    bindOpt(st, 3, fit.trial_id);
    st.bind(4, nowUtc());
    st.exec();
    const RowId id = impl_->db.getLastInsertRowid();
    SQLite::Statement tt(impl_->db,
                         "INSERT INTO noise_terms (fit_id, term, value, lo, hi, unit) VALUES (?, ?, ?, ?, ?, ?)");
    for (const auto& t : fit.terms) {
      tt.bind(1, static_cast<std::int64_t>(id));
      tt.bind(2, t.term);
      tt.bind(3, t.value);
      tt.bind(4, t.lo);
      tt.bind(5, t.hi);
      tt.bind(6, t.unit);
      tt.exec();
      tt.reset();
    }
    tx.commit();
    return id;
  });
}

std::vector<NoiseFitRecord> Store::noiseFits(std::optional<RowId> campaign_id) const {
  return impl_->guarded("list noise fits", [&] {
    SQLite::Statement st(impl_->db,
                         "SELECT id, dataset, campaign_id, trial_id FROM noise_fits "
                         "WHERE ? IS NULL OR campaign_id = ? ORDER BY id");
    bindOpt(st, 1, campaign_id);
    bindOpt(st, 2, campaign_id);
    std::vector<std::pair<RowId, NoiseFitRecord>> fits;
    while (st.executeStep()) {
      NoiseFitRecord f;
      f.dataset = text(st.getColumn(1));
      f.campaign_id = optId(st.getColumn(2));
      f.trial_id = optId(st.getColumn(3));
      fits.emplace_back(st.getColumn(0).getInt64(), std::move(f));
    }
    SQLite::Statement tt(impl_->db,
                         "SELECT term, value, lo, hi, unit FROM noise_terms WHERE fit_id = ? ORDER BY rowid");
    std::vector<NoiseFitRecord> out;
    for (auto& [id, f] : fits) {
      tt.bind(1, static_cast<std::int64_t>(id));
      while (tt.executeStep()) {
        f.terms.push_back({text(tt.getColumn(0)), tt.getColumn(1).getDouble(), tt.getColumn(2).getDouble(),
                           tt.getColumn(3).getDouble(), text(tt.getColumn(4))});
      }
      tt.reset();
      out.push_back(std::move(f));
    }
    return out;
  });
}

RowId Store::storePlot(const PlotRecord& plot) {
  impl_->requireWritable("store a plot");
  if (plot.format != "png" && plot.format != "svg" && plot.format != "pdf") {
    throw StoreError(StoreErrorKind::InvalidArgument, "plot format '" + plot.format + "' is not one of png, svg, pdf");
  }
  return impl_->guarded("store plot", [&] {
    SQLite::Statement st(
        impl_->db,
        "INSERT INTO plots (campaign_id, trial_id, kind, format, data, created_utc) VALUES (?, ?, ?, ?, ?, ?)");
    bindOpt(st, 1, plot.campaign_id);
    bindOpt(st, 2, plot.trial_id);
    st.bind(3, plot.kind);
    st.bind(4, plot.format);
    st.bindNoCopy(5, plot.data.data(), static_cast<int>(plot.data.size()));
    st.bind(6, nowUtc());
    st.exec();
    return impl_->db.getLastInsertRowid();
  });
}

std::vector<PlotRecord> Store::plots(std::optional<RowId> campaign_id) const {
  return impl_->guarded("list plots", [&] {
    SQLite::Statement st(impl_->db,
                         "SELECT id, campaign_id, trial_id, kind, format, data FROM plots "
                         "WHERE ? IS NULL OR campaign_id = ? ORDER BY id");
    bindOpt(st, 1, campaign_id);
    bindOpt(st, 2, campaign_id);
    std::vector<PlotRecord> out;
    while (st.executeStep()) {
      PlotRecord p;
      p.id = st.getColumn(0).getInt64();
      p.campaign_id = optId(st.getColumn(1));
      p.trial_id = optId(st.getColumn(2));
      p.kind = text(st.getColumn(3));
      p.format = text(st.getColumn(4));
      p.data = blob(st.getColumn(5));
      out.push_back(std::move(p));
    }
    return out;
  });
}

std::string Store::integrityCheck() const {
  return impl_->guarded("integrity check", [&] {
    SQLite::Statement st(impl_->db, "PRAGMA integrity_check");
    std::string out;
    while (st.executeStep()) out += (out.empty() ? "" : "; ") + text(st.getColumn(0));
    return out;
  });
}

}  // namespace nf::db
