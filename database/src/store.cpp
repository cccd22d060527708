// The SQLite store (docs/database.md): opening a file (every refusal before anything is written),
// the migrations, the names of the enums, the host/time/UUID helpers and the integrity check. The
// tables' readers and writers are in store_campaigns.cpp, store_trials.cpp, store_results.cpp,
// store_events.cpp and store_locks.cpp, sharing store_internal.h.
#include <fcntl.h>
#include <sys/random.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <ctime>
#include <fstream>
#include <limits>

#include <fmt/format.h>

#include "nf/input/input_file.h"
#include "schema.h"
#include "store_internal.h"

namespace nf::db {

using namespace detail;  // the shared helpers of store_internal.h

// ---- names --------------------------------------------------------------------------------------
namespace {

// One name table per enum (enum_names.h), read both ways: the stored text and its parse cannot
// drift apart.
constexpr EnumNames<CampaignStatus, 5> kCampaignStatusNames = {{{CampaignStatus::kPlanned, "planned"},
                                                                {CampaignStatus::kRunning, "running"},
                                                                {CampaignStatus::kPaused, "paused"},
                                                                {CampaignStatus::kCompleted, "completed"},
                                                                {CampaignStatus::kAborted, "aborted"}}};
constexpr EnumNames<TrialStatus, 5> kTrialStatusNames = {{{TrialStatus::kPlanned, "planned"},
                                                          {TrialStatus::kRunning, "running"},
                                                          {TrialStatus::kFinished, "finished"},
                                                          {TrialStatus::kFailed, "failed"},
                                                          {TrialStatus::kAborted, "aborted"}}};
constexpr EnumNames<StoreErrorKind, 12> kStoreErrorKindNames = {{{StoreErrorKind::kNotFound, "not-found"},
                                                                 {StoreErrorKind::kNotSqlite, "not-sqlite"},
                                                                 {StoreErrorKind::kNotNfbench, "not-nfbench"},
                                                                 {StoreErrorKind::kSchemaTooNew, "schema-too-new"},
                                                                 {StoreErrorKind::kNeedsMigration, "needs-migration"},
                                                                 {StoreErrorKind::kReadOnly, "read-only"},
                                                                 {StoreErrorKind::kBusy, "busy"},
                                                                 {StoreErrorKind::kCorrupt, "corrupt"},
                                                                 {StoreErrorKind::kInvalidArgument, "invalid-argument"},
                                                                 {StoreErrorKind::kNoSuchRow, "no-such-row"},
                                                                 {StoreErrorKind::kConflict, "conflict"},
                                                                 {StoreErrorKind::kSql, "sql"}}};
static_assert(namesAreUnique(kCampaignStatusNames) && namesAreUnique(kTrialStatusNames) &&
              namesAreUnique(kStoreErrorKindNames));

// A stored name that is not in the table: the file was written by something else.
template <class Enum, std::size_t N>
Enum fromStored(const EnumNames<Enum, N>& names, const std::string& text, const char* what) {
  if (const std::optional<Enum> e = fromName(names, text)) return *e;
  throw StoreError(StoreErrorKind::kInvalidArgument,
                   std::string(what) + " '" + text + "' is not one of " + nameList(names));
}

}  // namespace

const char* toString(CampaignStatus s) {
  return nameOf(kCampaignStatusNames, s).data();
}
CampaignStatus campaignStatusFromString(const std::string& t) {
  return fromStored(kCampaignStatusNames, t, "campaign status");
}
const char* toString(TrialStatus s) {
  return nameOf(kTrialStatusNames, s).data();
}
TrialStatus trialStatusFromString(const std::string& t) {
  return fromStored(kTrialStatusNames, t, "trial status");
}
const char* toString(ReferenceSource s) {
  return nameOf(kReferenceSourceNames, s).data();
}
ReferenceSource referenceSourceFromString(const std::string& t) {
  return fromStored(kReferenceSourceNames, t, "reference_source");
}

const char* toString(StoreErrorKind kind) {
  return nameOf(kStoreErrorKindNames, kind).data();
}

std::string hostName() {
  char buf[256] = {};
  if (gethostname(buf, sizeof buf - 1) != 0) return "unknown";
  return buf;
}

std::string newUuid() {
  std::array<unsigned char, 16> b{};
  std::size_t got = 0;
  while (got < b.size()) {
    const ssize_t n = ::getrandom(b.data() + got, b.size() - got, 0);
    if (n < 0) {
      if (errno == EINTR) continue;
      throw StoreError(StoreErrorKind::kSql, std::string("cannot draw a UUID: getrandom: ") + std::strerror(errno));
    }
    got += static_cast<std::size_t>(n);
  }
  b[6] = static_cast<unsigned char>((b[6] & 0x0F) | 0x40);  // version 4
  b[8] = static_cast<unsigned char>((b[8] & 0x3F) | 0x80);  // RFC 4122 variant
  return fmt::format(
      "{:02x}{:02x}{:02x}{:02x}-{:02x}{:02x}-{:02x}{:02x}-{:02x}{:02x}-{:02x}{:02x}{:02x}{:02x}{:02x}{:02x}", b[0],
      b[1], b[2], b[3], b[4], b[5], b[6], b[7], b[8], b[9], b[10], b[11], b[12], b[13], b[14], b[15]);
}

std::string nowUtc() {
  const auto now = std::chrono::system_clock::now();
  const std::time_t secs = std::chrono::system_clock::to_time_t(now);
  const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(now.time_since_epoch()).count() % 1000;
  std::tm tm{};
  gmtime_r(&secs, &tm);
  char buf[40];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%S", &tm);
  return fmt::format("{}.{:03}Z", buf, static_cast<int>(ms));
}

// ---- opening ------------------------------------------------------------------------------------
namespace {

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

// Debian's SQLite is built with SQLITE_USE_URI=1: a name starting "file:" is read as a URI
// (`file:x.db?mode=memory` is a private in-memory database, `?vfs=`, `?immutable=1` change how the
// file is read) whatever the open flags say. "./" in front names the same file and is no URI, so
// what the checks below looked at is what SQLite opens.
std::string plainName(const std::string& path) {
  return path.rfind("file:", 0) == 0 ? "./" + path : path;
}

// A URI for the one case nfbench asks for one (immutable). URI filenames percent-decode the path:
// escape what would otherwise be read as syntax; an absolute path gets the empty authority
// ("file://" + "/…"), so a path starting "//" is not read as a host name.
std::string uriOf(const std::string& path) {
  std::string uri = path.rfind('/', 0) == 0 ? "file://" : "file:";
  for (const char c : path) {
    if (c == '%' || c == '?' || c == '#') {
      uri += fmt::format("%{:02X}", static_cast<unsigned char>(c));
    } else {
      uri += c;
    }
  }
  return uri;
}

// The input guard (docs/input-files.md) for the database and the two files SQLite opens beside it:
// a FIFO would block the open (report, run and publish hung on one), a device never ends.
void requireRegular(const std::string& path, const char* role) {
  try {
    input::checkInputFile(path, role, std::numeric_limits<std::uint64_t>::max());
  } catch (const input::InputError& e) {
    throw StoreError(StoreErrorKind::kNotSqlite, e.what());
  }
}

void requireRegularIfPresent(const std::string& path, const char* role) {
  try {
    input::checkInputFileIfPresent(path, role, std::numeric_limits<std::uint64_t>::max());
  } catch (const input::InputError& e) {
    throw StoreError(StoreErrorKind::kNotSqlite, e.what());
  }
}

std::atomic<const std::atomic<bool>*> g_stop_flag{nullptr};
// How long a statement may go on once the stop flag is set: the few short writes that record a stop
// (trial aborted, events) take milliseconds; only a hung statement is still running after this.
constexpr auto kStopGrace = std::chrono::milliseconds(500);
// The progress handler runs every this many virtual-machine instructions: well under a millisecond.
constexpr int kProgressInstructions = 1000;

extern "C" int onProgress(void* context) {
  auto* impl = static_cast<Store::Impl*>(context);
  const auto ran = std::chrono::steady_clock::now() - impl->statement_start;
  const std::atomic<bool>* stop = g_stop_flag.load();
  if (stop != nullptr && stop->load() && ran > kStopGrace) {
    impl->stopped = Store::Impl::Stopped::kSignal;
    return 1;
  }
  if (ran > impl->budget) {
    impl->stopped = Store::Impl::Stopped::kBudget;
    return 1;
  }
  return 0;
}

// SQLITE_TRACE_STMT marks the start of each statement's run (and of each trigger program, whose
// text is an SQL comment: those do not restart the clock).
extern "C" int onTrace(unsigned type, void* context, void* /*statement*/, void* sql) {
  if (type != SQLITE_TRACE_STMT) return 0;
  const char* text = static_cast<const char*>(sql);
  if (text != nullptr && text[0] == '-' && text[1] == '-') return 0;
  auto* impl = static_cast<Store::Impl*>(context);
  impl->statement_start = std::chrono::steady_clock::now();
  impl->stopped = Store::Impl::Stopped::kNo;
  return 0;
}

// Before the first statement on a connection: defensive mode (no writable_schema, no direct
// writes to shadow tables or the schema), trusted_schema off (a view or trigger may not call a
// function or virtual table not marked harmless), no checkpoint on close until the file is
// accepted (a refused file keeps its -wal as it was), and the query guard.
void installGuards(Store::Impl& impl) {
  sqlite3* h = impl.db.getHandle();
  int on = 0;
  const bool ok = sqlite3_db_config(h, SQLITE_DBCONFIG_DEFENSIVE, 1, &on) == SQLITE_OK && on == 1 &&
                  sqlite3_db_config(h, SQLITE_DBCONFIG_TRUSTED_SCHEMA, 0, &on) == SQLITE_OK && on == 0 &&
                  sqlite3_db_config(h, SQLITE_DBCONFIG_NO_CKPT_ON_CLOSE, 1, &on) == SQLITE_OK && on == 1;
  if (!ok) {
    throw StoreError(StoreErrorKind::kSql,
                     "database '" + impl.path + "': this SQLite cannot open a connection in defensive mode");
  }
  impl.statement_start = std::chrono::steady_clock::now();
  sqlite3_progress_handler(h, kProgressInstructions, onProgress, &impl);
  sqlite3_trace_v2(h, SQLITE_TRACE_STMT, onTrace, &impl);
}

// One schema object as sqlite_master lists it.
struct SchemaObject {
  std::string type, name, tbl_name, sql;
};

std::vector<SchemaObject> schemaObjects(SQLite::Database& db) {
  SQLite::Statement st(db, "SELECT type, name, tbl_name, sql FROM sqlite_master ORDER BY rowid");
  std::vector<SchemaObject> out;
  while (st.executeStep()) {
    out.push_back({text(st.getColumn(0)), text(st.getColumn(1)), text(st.getColumn(2)), text(st.getColumn(3))});
  }
  return out;
}

// Exactly what nfbench creates for each schema version: the migrations run into a private
// in-memory database, so the list cannot drift from the migrations themselves.
const std::vector<SchemaObject>& expectedSchema(int version) {
  static const std::array<std::vector<SchemaObject>, kSchemaVersion + 1> expected_by_version = [] {
    std::array<std::vector<SchemaObject>, kSchemaVersion + 1> all;
    SQLite::Database db(":memory:", SQLite::OPEN_READWRITE | SQLite::OPEN_CREATE);
    for (int v = 1; v <= kSchemaVersion; ++v) {
      db.exec(kMigrations[static_cast<std::size_t>(v - 1)]);
      all[static_cast<std::size_t>(v)] = schemaObjects(db);
    }
    return all;
  }();
  return expected_by_version[static_cast<std::size_t>(version)];
}

// A file from someone else may carry a trigger that fires on nfbench's own writes, a view that
// never ends, a virtual table: refuse every object that is not exactly one nfbench creates for the
// file's schema version, and every one missing, before anything else is read or written.
void checkSchema(Store::Impl& impl, int version) {
  const std::vector<SchemaObject>& expected = expectedSchema(version);
  const std::vector<SchemaObject> found = schemaObjects(impl.db);
  const std::string quoted = "database '" + impl.path + "': schema object ";
  auto label = [](const SchemaObject& o) { return o.type + " \"" + input::excerpt(o.name) + "\""; };
  for (const SchemaObject& o : found) {
    const auto it =
        std::find_if(expected.begin(), expected.end(), [&](const SchemaObject& e) { return e.name == o.name; });
    if (it == expected.end()) {
      throw StoreError(StoreErrorKind::kNotNfbench, quoted + label(o) + " is not one nfbench creates");
    }
    if (it->type != o.type || it->tbl_name != o.tbl_name || it->sql != o.sql) {
      throw StoreError(StoreErrorKind::kNotNfbench, quoted + label(o) +
                                                        " is not the one nfbench creates for schema version " +
                                                        std::to_string(version) + " (altered)");
    }
  }
  for (const SchemaObject& e : expected) {
    if (std::none_of(found.begin(), found.end(), [&](const SchemaObject& o) { return o.name == e.name; })) {
      throw StoreError(StoreErrorKind::kNotNfbench,
                       quoted + label(e) + " of schema version " + std::to_string(version) + " is missing");
    }
  }
}

void applyMigrations(Store::Impl& impl, int from) {
  // BEGIN IMMEDIATE takes the write lock first, so two processes opening the same old file
  // cannot both migrate it: the second sees the new version once it gets the lock.
  SQLite::Transaction tx(impl.db, SQLite::TransactionBehavior::IMMEDIATE);
  int v = impl.db.execAndGet("PRAGMA user_version").getInt();
  if (v != from && v > kSchemaVersion) {
    throw StoreError(StoreErrorKind::kSchemaTooNew, "database '" + impl.path + "' has schema version " +
                                                        std::to_string(v) + ", newer than this nfbench's " +
                                                        std::to_string(kSchemaVersion));
  }
  // Another process may have migrated (or altered) the file while this one waited for the lock:
  // what is migrated is checked under the lock.
  if (v != from) checkSchema(impl, v);
  for (; v < kSchemaVersion; ++v) impl.db.exec(detail::kMigrations[static_cast<std::size_t>(v)]);
  tx.commit();
}

}  // namespace

void setStopFlag(const std::atomic<bool>* flag) {
  g_stop_flag.store(flag);
}

StoreError Store::Impl::translate(const SQLite::Exception& e, const std::string& what) const {
  if ((e.getErrorCode() & 0xFF) == SQLITE_INTERRUPT && stopped == Stopped::kBudget) {
    return StoreError(StoreErrorKind::kSql, fmt::format("database '{}': {}: a statement ran beyond its time budget of "
                                                        "{:g} s and was stopped",
                                                        path, what, static_cast<double>(budget.count()) / 1000.0));
  }
  if ((e.getErrorCode() & 0xFF) == SQLITE_INTERRUPT && stopped == Stopped::kSignal) {
    return StoreError(StoreErrorKind::kSql, "database '" + path + "': " + what +
                                                ": a statement still running at the stop signal was stopped");
  }
  return detail::translate(e, path, what);
}

Store::Impl::~Impl() {
  if (read_only || memory || !accepted) return;
  // A read-only connection cannot checkpoint, and SQLite checkpoints at close only from the last
  // connection to the file: a writer closing while the desktop app or a report still reads left
  // every commit in the -wal file, and a copy of the .db alone was empty. TRUNCATE copies the WAL
  // into the main file and empties it; it waits (busy_timeout) for a reader in mid-read.
  try {
    db.exec("PRAGMA wal_checkpoint(TRUNCATE)");
  } catch (const SQLite::Exception&) {
    // A destructor cannot refuse: what was not copied stays committed in the -wal file.
  }
}

namespace {

// A private copy of the accepted older file `original`, brought to kSchemaVersion: SQLite's backup
// API into a temporary database (the empty name: on disk under SQLite's temporary directory,
// removed at close, mostly in the page cache), the copy's schema checked again (the file may have
// changed since its check), then the migrations run on the copy. The file is only read.
std::unique_ptr<Store::Impl> migratedCopy(std::unique_ptr<Store::Impl> original, const OpenMode& mode) {
  const int from = original->version;
  std::unique_ptr<Store::Impl> copy;
  try {
    copy = std::make_unique<Store::Impl>(original->path, false, false,
                                         SQLite::Database("", SQLite::OPEN_READWRITE | SQLite::OPEN_CREATE),
                                         mode.query_budget_ms);
  } catch (const SQLite::Exception& e) {
    throw detail::translate(e, original->path, "cannot make a private copy to migrate");
  }
  installGuards(*copy);
  const std::string what = "cannot read it through a copy migrated from schema version " + std::to_string(from) +
                           " to " + std::to_string(kSchemaVersion) + " (the file is left unchanged)";
  sqlite3* dest = copy->db.getHandle();
  sqlite3_backup* backup = sqlite3_backup_init(dest, "main", original->db.getHandle(), "main");
  if (backup == nullptr) {
    throw StoreError(kindOf(sqlite3_errcode(dest)),
                     "database '" + original->path + "': " + what + ": " + sqlite3_errmsg(dest));
  }
  // All pages in one step: one read transaction on the file, so the copy is one state of it.
  const int rc = sqlite3_backup_step(backup, -1);
  sqlite3_backup_finish(backup);
  if (rc != SQLITE_DONE) {
    throw StoreError(kindOf(sqlite3_errcode(dest)),
                     "database '" + original->path + "': " + what + ": " + sqlite3_errmsg(dest));
  }
  try {
    const int copied = copy->db.execAndGet("PRAGMA user_version").getInt();
    if (copied > kSchemaVersion) {
      throw StoreError(StoreErrorKind::kSchemaTooNew, "database '" + original->path + "' has schema version " +
                                                          std::to_string(copied) + ", newer than this nfbench's " +
                                                          std::to_string(kSchemaVersion));
    }
    checkSchema(*copy, copied);
    if (copied < kSchemaVersion) applyMigrations(*copy, copied);
  } catch (const SQLite::Exception& e) {
    throw copy->translate(e, what);
  }
  // Read-only from here: every write refuses, as on the file itself.
  copy->read_only = true;
  copy->version = from;
  copy->original = std::move(original);
  return copy;
}

}  // namespace

Store Store::open(const std::string& path, OpenMode mode) {
  return Store(openChecked(path, mode, true));
}

std::unique_ptr<Store::Impl> Store::openChecked(const std::string& path, const OpenMode& mode, bool copy_older) {
  const bool memory = path == ":memory:";
  const std::string dir = directoryOf(path);
  const std::string quoted = "database '" + path + "'";
  bool fresh = false;
  bool immutable = false;

  // Every refusal below happens before SQLite has the file open for writing, so a refused file
  // is left byte-for-byte as it was.
  if (path.empty()) {
    // SQLite would open a private temporary database, and the run's results would vanish.
    throw StoreError(StoreErrorKind::kInvalidArgument, "database '': the file name is empty");
  }
  if (mode.query_budget_ms <= 0) {
    throw StoreError(StoreErrorKind::kInvalidArgument, quoted + ": the query time budget must be positive");
  }
  struct stat st {};
  const bool present = !memory && ::stat(path.c_str(), &st) == 0;
  if (!memory) {
    // SQLite opens these beside the database, and would block on a FIFO there just the same. Each
    // in one look: a writer that closes its last connection deletes both files, and a reader
    // that looked twice was refused a file that had only just gone.
    requireRegularIfPresent(path + "-wal", "the database's WAL file");
    requireRegularIfPresent(path + "-shm", "the database's shared-memory file");
  }
  if (!memory && !present) {
    if (mode.read_only || !mode.create_if_missing) {
      throw StoreError(StoreErrorKind::kNotFound, quoted + ": no such file");
    }
    if (::access(dir.c_str(), W_OK | X_OK) != 0) {
      throw StoreError(StoreErrorKind::kReadOnly, quoted + ": cannot create it: directory '" + dir +
                                                      "' is not writable (" + std::strerror(errno) + ")");
    }
    fresh = true;
  } else if (!memory) {
    if (S_ISDIR(st.st_mode)) {
      throw StoreError(StoreErrorKind::kNotSqlite, quoted + " is a directory, not an SQLite database");
    }
    requireRegular(path, "the database");
    std::ifstream in(path, std::ios::binary);
    if (!in) {
      throw StoreError(StoreErrorKind::kNotFound,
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
      throw StoreError(StoreErrorKind::kNotSqlite, quoted + " is not an SQLite database (no SQLite header)");
    }
    if (!mode.read_only) {
      if (::access(path.c_str(), W_OK) != 0) {
        throw StoreError(StoreErrorKind::kReadOnly, quoted + " is not writable (" + std::string(std::strerror(errno)) +
                                                        "); open it read-only to read it");
      }
      if (::access(dir.c_str(), W_OK | X_OK) != 0) {
        throw StoreError(StoreErrorKind::kReadOnly, quoted + ": directory '" + dir + "' is not writable (" +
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
    throw StoreError(StoreErrorKind::kNotNfbench, quoted + " is empty, not an nfbench database");
  }

  // No SQLITE_OPEN_URI: only the immutable name below is a URI, and one nfbench wrote.
  int flags = mode.read_only ? SQLite::OPEN_READONLY : SQLite::OPEN_READWRITE;
  if (!mode.read_only && (fresh || memory)) flags |= SQLite::OPEN_CREATE;
  std::string name = memory ? path : plainName(path);
  if (immutable) {
    flags |= SQLite::OPEN_URI;
    name = uriOf(path) + "?immutable=1";
  }

  std::unique_ptr<Impl> impl;
  try {
    impl = std::make_unique<Impl>(path, mode.read_only, memory, SQLite::Database(name, flags, mode.busy_timeout_ms),
                                  mode.query_budget_ms);
  } catch (const SQLite::Exception& e) {
    throw detail::translate(e, path, "cannot open it");
  }
  installGuards(*impl);

  try {
    const auto app_id = impl->db.execAndGet("PRAGMA application_id").getInt();
    const int version = impl->db.execAndGet("PRAGMA user_version").getInt();
    const int objects = impl->db.execAndGet("SELECT count(*) FROM sqlite_master").getInt();
    if (app_id == 0 && version == 0 && objects == 0) {
      // No schema at all: an empty file, or one whose creation was interrupted before its first
      // commit. Either way there is nothing to lose by creating the schema in it.
      if (mode.read_only || !mode.create_if_missing) {
        throw StoreError(StoreErrorKind::kNotNfbench, quoted + " is empty, not an nfbench database");
      }
      fresh = true;
    } else if (app_id != kApplicationId) {
      throw StoreError(StoreErrorKind::kNotNfbench,
                       quoted + fmt::format(" is an SQLite database of another application (application_id 0x{:08X}, "
                                            "nfbench's is 0x{:08X})",
                                            static_cast<unsigned>(app_id), static_cast<unsigned>(kApplicationId)));
    } else if (version > kSchemaVersion) {
      throw StoreError(StoreErrorKind::kSchemaTooNew, quoted + " has schema version " + std::to_string(version) +
                                                          ", newer than this nfbench's " +
                                                          std::to_string(kSchemaVersion) + ": use a newer nfbench");
    } else {
      // Before anything else, also before a copy is migrated: a file from someone else is refused
      // at its own version.
      checkSchema(*impl, version);
      if (version < kSchemaVersion && mode.read_only && copy_older) {
        // A reader of an older file reads a migrated private copy: every reader sees one schema,
        // and the file keeps its bytes (a writer migrates the file itself, below).
        impl->version = version;
        impl = migratedCopy(std::move(impl), mode);
      }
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
        throw StoreError(StoreErrorKind::kSql, quoted + ": cannot switch to WAL mode (got '" + journal + "')");
      }
      impl->db.exec("PRAGMA synchronous = NORMAL");
      if (fresh || version < kSchemaVersion) {
        const int from = fresh ? 0 : version;
        try {
          applyMigrations(*impl, from);
        } catch (const SQLite::Exception& e) {
          throw impl->translate(e, (fresh ? std::string("cannot create the schema")
                                          : "cannot migrate it from schema version " + std::to_string(from) + " to " +
                                                std::to_string(kSchemaVersion) + " (left unchanged)"));
        }
      }
    }
    if (!impl->original) impl->version = impl->db.execAndGet("PRAGMA user_version").getInt();
  } catch (const SQLite::Exception& e) {
    throw impl->translate(e, "cannot read its header");
  }
  // Accepted: from now on the writer's close checkpoints (Impl::~Impl), and SQLite's own
  // checkpoint at the last close may run again.
  impl->accepted = true;
  if (!mode.read_only) sqlite3_db_config(impl->db.getHandle(), SQLITE_DBCONFIG_NO_CKPT_ON_CLOSE, 0, nullptr);
  return impl;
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
bool Store::readsMigratedCopy() const {
  return impl_->original != nullptr;
}
std::string Store::migratedCopyNotice() const {
  if (!impl_->original) return "";
  return "database '" + impl_->path + "' has schema version " + std::to_string(impl_->version) +
         ": read through a private copy migrated to " + std::to_string(kSchemaVersion) +
         ", the file left as it is (nfbench db migrate --db FILE upgrades it in place, with a backup)";
}

std::string Store::integrityCheck() const {
  return impl_->guarded("integrity check", [&] {
    SQLite::Statement st(impl_->db, "PRAGMA integrity_check");
    std::string out;
    while (st.executeStep()) out += (out.empty() ? "" : "; ") + text(st.getColumn(0));
    return out;
  });
}

namespace {

// The destination of a backup: an sqlite3 handle closed on every path.
struct RawConnection {
  sqlite3* db = nullptr;
  RawConnection() = default;
  RawConnection(const RawConnection&) = delete;
  RawConnection& operator=(const RawConnection&) = delete;
  ~RawConnection() { sqlite3_close_v2(db); }
};

}  // namespace

namespace {

// The copy of Store::backupTo and of migrateFile's backup, from the connection `source` to the
// file `source_path` is.
void backupConnection(sqlite3* source, const std::string& source_path, const std::string& out_path) {
  const std::string quoted = "backup of database '" + source_path + "' to '" + out_path + "'";
  if (out_path.empty()) throw StoreError(StoreErrorKind::kInvalidArgument, quoted + ": the file name is empty");
  struct stat st {};
  if (::lstat(out_path.c_str(), &st) == 0) {
    throw StoreError(StoreErrorKind::kConflict,
                     quoted + ": '" + out_path + "' exists; a backup never overwrites a file");
  }
  const std::string dir = directoryOf(out_path);
  if (::access(dir.c_str(), W_OK | X_OK) != 0) {
    throw StoreError(StoreErrorKind::kReadOnly,
                     quoted + ": directory '" + dir + "' is not writable (" + std::strerror(errno) + ")");
  }
  // Written under a temporary name in the same directory and linked to its name once complete: a
  // failed or interrupted backup leaves no half copy under the name, and link() refuses, where
  // rename() would replace, a file that appeared meanwhile.
  std::string tmp = out_path + ".tmp-XXXXXX";
  const int fd = ::mkstemp(tmp.data());
  if (fd < 0)
    throw StoreError(StoreErrorKind::kReadOnly, quoted + ": cannot create a temporary file: " + std::strerror(errno));
  // mkstemp makes it 0600: the copy gets the original's permissions instead, as cp would give.
  struct stat mode {};
  if (::stat(source_path.c_str(), &mode) == 0) ::fchmod(fd, mode.st_mode & 0777);
  ::close(fd);  // an empty file is an empty database to SQLite
  // Removes only the mkstemp name made just above (after link() the copy also has its own name).
  struct Unlink {
    const std::string& name;
    ~Unlink() { ::unlink(name.c_str()); }
  } remove_tmp{tmp};

  auto fail = [&](sqlite3* db, const char* step) {
    return StoreError(kindOf(sqlite3_errcode(db)), quoted + ": " + step + ": " + sqlite3_errmsg(db));
  };
  {
    RawConnection dest;
    if (sqlite3_open_v2(plainName(tmp).c_str(), &dest.db, SQLITE_OPEN_READWRITE, nullptr) != SQLITE_OK) {
      throw fail(dest.db, "cannot open the copy");
    }
    sqlite3_backup* backup = sqlite3_backup_init(dest.db, "main", source, "main");
    if (backup == nullptr) throw fail(dest.db, "cannot start the copy");
    // All pages in one step: one read transaction on the source, so the copy is one consistent
    // state even while a campaign commits (a reader does not block the WAL writer).
    const int rc = sqlite3_backup_step(backup, -1);
    sqlite3_backup_finish(backup);
    if (rc != SQLITE_DONE) throw fail(dest.db, "copy");
    // One self-contained file to carry away: the copy's header says rollback journal, not WAL.
    char* error = nullptr;
    if (sqlite3_exec(dest.db, "PRAGMA journal_mode = DELETE", nullptr, nullptr, &error) != SQLITE_OK) {
      const std::string message = error != nullptr ? error : "unknown error";
      sqlite3_free(error);
      throw StoreError(StoreErrorKind::kSql, quoted + ": cannot set the copy's journal mode: " + message);
    }
    if (sqlite3_close(dest.db) != SQLITE_OK) throw fail(dest.db, "close the copy");
    dest.db = nullptr;
  }
  const int copy = ::open(tmp.c_str(), O_RDONLY | O_CLOEXEC);
  const bool synced = copy >= 0 && ::fsync(copy) == 0;
  if (copy >= 0) ::close(copy);
  if (!synced) throw StoreError(StoreErrorKind::kSql, quoted + ": cannot sync the copy: " + std::strerror(errno));
  if (::link(tmp.c_str(), out_path.c_str()) != 0) {
    if (errno == EEXIST) {
      throw StoreError(StoreErrorKind::kConflict,
                       quoted + ": '" + out_path + "' appeared during the copy; a backup never overwrites a file");
    }
    throw StoreError(StoreErrorKind::kReadOnly, quoted + ": cannot name the copy: " + std::strerror(errno));
  }
}

}  // namespace

void Store::backupTo(const std::string& out_path) const {
  if (impl_->memory) {
    throw StoreError(StoreErrorKind::kInvalidArgument, "backup of database '" + impl_->path + "' to '" + out_path +
                                                           "': an in-memory database has no file");
  }
  // Of the file as it is: a migrated copy's original, at its own schema version.
  const Impl& file = impl_->original ? *impl_->original : *impl_;
  backupConnection(file.db.getHandle(), impl_->path, out_path);
}

MigrationOutcome Store::migrateFile(const std::string& path, const std::string& backup_path) {
  OpenMode mode;
  mode.create_if_missing = false;
  mode.read_only = true;
  MigrationOutcome out;
  {
    // Every check of a reader first, the schema trust check at the file's own version included.
    const std::unique_ptr<Impl> file = openChecked(path, mode, false);
    out.from = file->version;
    out.to = file->version;
    if (out.from == kSchemaVersion) return out;
    const std::string quoted = "database '" + path + "'";
    const std::string dir = directoryOf(path);
    // Refused before the backup is written: a migration that cannot follow leaves no new file.
    if (::access(path.c_str(), W_OK) != 0) {
      throw StoreError(StoreErrorKind::kReadOnly,
                       quoted + " is not writable (" + std::string(std::strerror(errno)) + "): cannot migrate it");
    }
    if (::access(dir.c_str(), W_OK | X_OK) != 0) {
      throw StoreError(StoreErrorKind::kReadOnly, quoted + ": directory '" + dir + "' is not writable (" +
                                                      std::strerror(errno) + "): cannot migrate it");
    }
    out.backup = backup_path.empty() ? path + ".schema-" + std::to_string(out.from) + ".bak" : backup_path;
    backupConnection(file->db.getHandle(), path, out.backup);
  }
  // The writer's open migrates the file in one transaction (and checks it again under its lock).
  OpenMode writer;
  writer.create_if_missing = false;
  out.to = Store::open(path, writer).schemaVersion();
  return out;
}

}  // namespace nf::db
