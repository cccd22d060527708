// The SQLite store (docs/database.md): opening a file (every refusal before anything is written),
// the migrations, the names of the enums, the host/time/UUID helpers and the integrity check. The
// tables' readers and writers are in store_campaigns.cpp, store_trials.cpp, store_results.cpp,
// store_events.cpp and store_locks.cpp, sharing store_internal.h.
#include <sys/random.h>
#include <sys/stat.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <ctime>
#include <fstream>

#include <fmt/format.h>

#include "schema.h"
#include "store_internal.h"

namespace nf::db {

using namespace detail;  // the shared helpers of store_internal.h

// ---- names --------------------------------------------------------------------------------------
namespace {

// One name table per enum (enum_names.h), read both ways: the stored text and its parse cannot
// drift apart.
constexpr EnumNames<CampaignStatus, 5> kCampaignStatusNames = {{{CampaignStatus::Planned, "planned"},
                                                                {CampaignStatus::Running, "running"},
                                                                {CampaignStatus::Paused, "paused"},
                                                                {CampaignStatus::Completed, "completed"},
                                                                {CampaignStatus::Aborted, "aborted"}}};
constexpr EnumNames<TrialStatus, 5> kTrialStatusNames = {{{TrialStatus::Planned, "planned"},
                                                          {TrialStatus::Running, "running"},
                                                          {TrialStatus::Finished, "finished"},
                                                          {TrialStatus::Failed, "failed"},
                                                          {TrialStatus::Aborted, "aborted"}}};
constexpr EnumNames<StoreErrorKind, 12> kStoreErrorKindNames = {{{StoreErrorKind::NotFound, "not-found"},
                                                                 {StoreErrorKind::NotSqlite, "not-sqlite"},
                                                                 {StoreErrorKind::NotNfbench, "not-nfbench"},
                                                                 {StoreErrorKind::SchemaTooNew, "schema-too-new"},
                                                                 {StoreErrorKind::NeedsMigration, "needs-migration"},
                                                                 {StoreErrorKind::ReadOnly, "read-only"},
                                                                 {StoreErrorKind::Busy, "busy"},
                                                                 {StoreErrorKind::Corrupt, "corrupt"},
                                                                 {StoreErrorKind::InvalidArgument, "invalid-argument"},
                                                                 {StoreErrorKind::NoSuchRow, "no-such-row"},
                                                                 {StoreErrorKind::Conflict, "conflict"},
                                                                 {StoreErrorKind::Sql, "sql"}}};
static_assert(namesAreUnique(kCampaignStatusNames) && namesAreUnique(kTrialStatusNames) &&
              namesAreUnique(kStoreErrorKindNames));

// A stored name that is not in the table: the file was written by something else.
template <class Enum, std::size_t N>
Enum fromStored(const EnumNames<Enum, N>& names, const std::string& text, const char* what) {
  if (const std::optional<Enum> e = fromName(names, text)) return *e;
  throw StoreError(StoreErrorKind::InvalidArgument,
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
      throw StoreError(StoreErrorKind::Sql, std::string("cannot draw a UUID: getrandom: ") + std::strerror(errno));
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

// SQLite URI filenames percent-decode the path: escape what would otherwise be read as syntax.
std::string uriOf(const std::string& path) {
  std::string uri = "file:";
  for (const char c : path) {
    if (c == '%' || c == '?' || c == '#') {
      uri += fmt::format("%{:02X}", static_cast<unsigned char>(c));
    } else {
      uri += c;
    }
  }
  return uri;
}

}  // namespace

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
      throw StoreError(StoreErrorKind::NotNfbench,
                       quoted + fmt::format(" is an SQLite database of another application (application_id 0x{:08X}, "
                                            "nfbench's is 0x{:08X})",
                                            static_cast<unsigned>(app_id), static_cast<unsigned>(kApplicationId)));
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

std::string Store::integrityCheck() const {
  return impl_->guarded("integrity check", [&] {
    SQLite::Statement st(impl_->db, "PRAGMA integrity_check");
    std::string out;
    while (st.executeStep()) out += (out.empty() ? "" : "; ") + text(st.getColumn(0));
    return out;
  });
}

}  // namespace nf::db
