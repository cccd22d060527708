// Every refusal of Store::open: the error kind, a one-line message naming the file and the reason,
// and the file left byte-for-byte (and mtime) as it was.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <SQLiteCpp/SQLiteCpp.h>

#include <cstring>
#include <filesystem>
#include <functional>
#include <random>

#include "nf/database/store.h"
#include "store_test_util.h"

namespace nf::db {
namespace {

using testing::ScratchDir;
using testing::snapshot;

struct Outcome {
  bool threw = false;
  StoreErrorKind kind = StoreErrorKind::kSql;
  std::string message;
};

Outcome tryOpen(const std::string& path, OpenMode mode = {}) {
  try {
    Store s = Store::open(path, mode);
    (void)s.campaigns();
    return {};
  } catch (const StoreError& e) {
    return {true, e.kind(), e.what()};
  }
}

void expectRefusal(const Outcome& o, StoreErrorKind kind, const std::string& path,
                   const std::vector<std::string>& phrases) {
  ASSERT_TRUE(o.threw) << "opened without complaint";
  EXPECT_EQ(o.kind, kind) << o.message;
  EXPECT_EQ(o.message.find('\n'), std::string::npos) << "not one line: " << o.message;
  EXPECT_NE(o.message.find(path), std::string::npos) << o.message;
  for (const auto& p : phrases) EXPECT_NE(o.message.find(p), std::string::npos) << o.message;
}

std::string makeNfbenchFile(const ScratchDir& dir, const std::string& name) {
  const std::string path = dir.file(name);
  Store s = Store::open(path);
  s.createCampaign(testing::sampleCampaign());
  return path;
}

TEST(StoreRefusal, RandomBytes) {
  ScratchDir dir;
  const std::string path = dir.file("random.db");
  std::mt19937 gen(12345);
  std::vector<char> bytes(8192);
  for (auto& b : bytes) b = static_cast<char>(gen() & 0xFF);
  testing::writeBytes(path, bytes);
  const auto before = snapshot(path);
  for (bool ro : {false, true}) {
    expectRefusal(tryOpen(path, {true, ro, 100}), StoreErrorKind::kNotSqlite, path, {"is not an SQLite database"});
  }
  EXPECT_TRUE(snapshot(path) == before);
  EXPECT_FALSE(std::filesystem::exists(path + "-wal"));
}

TEST(StoreRefusal, ShortTextFileAndDirectory) {
  ScratchDir dir;
  const std::string path = dir.file("notes.txt");
  testing::writeBytes(path, {'h', 'e', 'l', 'l', 'o', '\n'});
  const auto before = snapshot(path);
  expectRefusal(tryOpen(path), StoreErrorKind::kNotSqlite, path, {"not an SQLite database"});
  EXPECT_TRUE(snapshot(path) == before);
  expectRefusal(tryOpen(dir.path()), StoreErrorKind::kNotSqlite, dir.path(), {"is a directory"});
}

TEST(StoreRefusal, SqliteHeaderButGarbageAfterIt) {
  ScratchDir dir;
  const std::string path = dir.file("garbage.db");
  std::vector<char> bytes(4096, '\x5A');
  const char magic[] = "SQLite format 3";
  std::memcpy(bytes.data(), magic, sizeof magic);
  testing::writeBytes(path, bytes);
  const auto before = snapshot(path);
  const Outcome o = tryOpen(path);
  ASSERT_TRUE(o.threw);
  EXPECT_TRUE(o.kind == StoreErrorKind::kNotSqlite || o.kind == StoreErrorKind::kCorrupt) << o.message;
  EXPECT_NE(o.message.find(path), std::string::npos) << o.message;
  EXPECT_TRUE(snapshot(path) == before);
}

TEST(StoreRefusal, SqliteFileOfAnotherApplication) {
  ScratchDir dir;
  const std::string plain = dir.file("other.db");
  {
    SQLite::Database db(plain, SQLite::OPEN_READWRITE | SQLite::OPEN_CREATE);
    db.exec("CREATE TABLE contacts (name TEXT); INSERT INTO contacts VALUES ('Ada')");
  }
  const std::string fossil = dir.file("fossil.db");
  {
    SQLite::Database db(fossil, SQLite::OPEN_READWRITE | SQLite::OPEN_CREATE);
    db.exec("PRAGMA application_id = 252006674; CREATE TABLE blob (rid INTEGER PRIMARY KEY)");  // 0x0F055112
  }
  for (const auto& [path, id] : {std::pair<std::string, std::string>{plain, "0x00000000"}, {fossil, "0x0F055112"}}) {
    const auto before = snapshot(path);
    for (bool ro : {false, true}) {
      expectRefusal(tryOpen(path, {true, ro, 100}), StoreErrorKind::kNotNfbench, path,
                    {"SQLite database of another application", "application_id " + id, "0x4E464231"});
    }
    EXPECT_TRUE(snapshot(path) == before) << path;
  }
}

TEST(StoreRefusal, NewerSchemaNamesBothVersions) {
  ScratchDir dir;
  const std::string path = makeNfbenchFile(dir, "future.db");
  {
    SQLite::Database db(path, SQLite::OPEN_READWRITE);
    db.exec("PRAGMA user_version = " + std::to_string(kSchemaVersion + 1));
  }
  const auto before = snapshot(path);
  for (bool ro : {false, true}) {
    expectRefusal(tryOpen(path, {true, ro, 100}), StoreErrorKind::kSchemaTooNew, path,
                  {"schema version " + std::to_string(kSchemaVersion + 1),
                   "newer than this nfbench's " + std::to_string(kSchemaVersion)});
  }
  EXPECT_TRUE(snapshot(path) == before);
}

TEST(StoreRefusal, MissingFileWithoutCreateCreatesNothing) {
  ScratchDir dir;
  const std::string path = dir.file("absent.db");
  expectRefusal(tryOpen(path, {false, false, 100}), StoreErrorKind::kNotFound, path, {"no such file"});
  expectRefusal(tryOpen(path, {true, true, 100}), StoreErrorKind::kNotFound, path, {"no such file"});
  EXPECT_FALSE(std::filesystem::exists(path));
}

TEST(StoreRefusal, EmptyFileOpenedReadOnly) {
  ScratchDir dir;
  const std::string path = dir.file("empty.db");
  testing::writeBytes(path, {});
  expectRefusal(tryOpen(path, {true, true, 100}), StoreErrorKind::kNotNfbench, path, {"is empty"});
  EXPECT_EQ(std::filesystem::file_size(path), 0u);
  // Writable, an empty file is a new database (as SQLite itself treats it).
  EXPECT_FALSE(tryOpen(path).threw);
  EXPECT_EQ(Store::open(path, {false, true, 100}).schemaVersion(), kSchemaVersion);
}

TEST(StoreRefusal, ReaderNeverInitialisesAnEmptyOrSchemalessFile) {
  // create_if_missing = false is a reader (report, reprocess): it must not turn a 0-byte file, or
  // an SQLite file without a schema, into a database, even when it opens writable.
  ScratchDir dir;
  const std::string empty = dir.file("empty.db");
  testing::writeBytes(empty, {});
  expectRefusal(tryOpen(empty, {false, false, 100}), StoreErrorKind::kNotNfbench, empty, {"is empty"});
  EXPECT_EQ(std::filesystem::file_size(empty), 0u);
  EXPECT_FALSE(std::filesystem::exists(empty + "-wal"));

  const std::string bare = dir.file("bare.db");
  {
    SQLite::Database db(bare, SQLite::OPEN_READWRITE | SQLite::OPEN_CREATE);
    db.exec("CREATE TABLE t (x); DROP TABLE t");
  }
  const auto before = snapshot(bare);
  expectRefusal(tryOpen(bare, {false, false, 100}), StoreErrorKind::kNotNfbench, bare, {"is empty"});
  EXPECT_EQ(snapshot(bare).bytes, before.bytes);
}

TEST(StoreRefusal, EmptyFileName) {
  // SQLite opens "" as a private temporary database: results written there would vanish.
  for (const OpenMode mode : {OpenMode{}, OpenMode{false, false, 100}, OpenMode{false, true, 100}}) {
    const Outcome o = tryOpen("", mode);
    ASSERT_TRUE(o.threw);
    EXPECT_EQ(o.kind, StoreErrorKind::kInvalidArgument);
    EXPECT_EQ(o.message, "database '': the file name is empty");
  }
}

TEST(StoreRefusal, LockedByAnotherWriterIsBusy) {
  ScratchDir dir;
  const std::string path = makeNfbenchFile(dir, "locked.db");
  SQLite::Database other(path, SQLite::OPEN_READWRITE);
  other.exec("BEGIN IMMEDIATE");
  Store s = Store::open(path, {false, false, 50});
  EXPECT_EQ(s.campaigns().size(), 1u) << "WAL readers are not blocked by a writer";
  try {
    s.createCampaign(testing::sampleCampaign());
    FAIL() << "wrote through another writer's lock";
  } catch (const StoreError& e) {
    EXPECT_EQ(e.kind(), StoreErrorKind::kBusy) << e.what();
    EXPECT_NE(std::string(e.what()).find("database is locked"), std::string::npos) << e.what();
  }
  other.exec("ROLLBACK");
  s.createCampaign(testing::sampleCampaign());
  EXPECT_EQ(s.campaigns().size(), 2u);
}

// chmod does not stop root, so as root the permission refusals run in a child that drops to the
// unprivileged 'nobody' (65534) first; the child reports its outcome through a pipe.
constexpr uid_t kNobody = 65534;

Outcome asUnprivileged(const std::function<Outcome()>& body) {
  if (::geteuid() != 0) return body();
  int fds[2];
  if (::pipe(fds) != 0) throw std::runtime_error("pipe failed");
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::close(fds[0]);
    std::string report;
    if (::setgid(kNobody) != 0 || ::setuid(kNobody) != 0) {
      report = "E" + std::string("cannot drop privileges: ") + std::strerror(errno);
    } else {
      const Outcome o = body();
      report = (o.threw ? "T" : "N") + std::to_string(static_cast<int>(o.kind)) + ":" + o.message;
    }
    const ssize_t w = ::write(fds[1], report.data(), report.size());
    ::_exit(w == static_cast<ssize_t>(report.size()) ? 0 : 1);
  }
  ::close(fds[1]);
  std::string report;
  char buf[512];
  for (ssize_t n; (n = ::read(fds[0], buf, sizeof buf)) > 0;) report.append(buf, static_cast<std::size_t>(n));
  ::close(fds[0]);
  int status = 0;
  ::waitpid(pid, &status, 0);
  if (report.empty() || report[0] == 'E') throw std::runtime_error("unprivileged child: " + report);
  Outcome o;
  o.threw = report[0] == 'T';
  const auto colon = report.find(':');
  o.kind = static_cast<StoreErrorKind>(std::stoi(report.substr(1, colon - 1)));
  o.message = report.substr(colon + 1);
  return o;
}

void chownForChild(const std::string& path) {
  if (::geteuid() == 0 && ::chown(path.c_str(), kNobody, kNobody) != 0) {
    throw std::runtime_error("chown failed: " + path);
  }
}

TEST(StoreRefusal, ReadOnlyFileWhenWritingIsNeeded) {
  ScratchDir dir;
  const std::string path = makeNfbenchFile(dir, "ro.db");
  ::chmod(dir.path().c_str(), 0755);
  ::chmod(path.c_str(), 0444);
  const auto before = snapshot(path);
  const Outcome o = asUnprivileged([&] { return tryOpen(path); });
  expectRefusal(o, StoreErrorKind::kReadOnly, path, {"is not writable", "Permission denied", "open it read-only"});
  EXPECT_TRUE(snapshot(path) == before);
  EXPECT_FALSE(std::filesystem::exists(path + "-wal"));
  // Read-only, the same file opens and reads.
  const Outcome ro = asUnprivileged([&] { return tryOpen(path, {false, true, 100}); });
  EXPECT_FALSE(ro.threw) << ro.message;
  EXPECT_TRUE(snapshot(path) == before);
}

TEST(StoreRefusal, ReadOnlyDirectoryWhenWritingIsNeeded) {
  ScratchDir dir;
  const std::string sub = dir.file("locked-dir");
  std::filesystem::create_directory(sub);
  const std::string path = sub + "/bench.db";
  {
    Store s = Store::open(path);
    s.createCampaign(testing::sampleCampaign());
  }
  ASSERT_FALSE(std::filesystem::exists(path + "-wal")) << "a clean close removes the WAL";
  ::chmod(dir.path().c_str(), 0755);
  chownForChild(path);  // the file itself stays writable for the child: only its directory is not
  ::chmod(sub.c_str(), 0555);
  const auto before = snapshot(path);
  expectRefusal(asUnprivileged([&] { return tryOpen(path); }), StoreErrorKind::kReadOnly, path,
                {"directory '" + sub + "' is not writable", "WAL"});
  expectRefusal(asUnprivileged([&] { return tryOpen(sub + "/new.db"); }), StoreErrorKind::kReadOnly, sub + "/new.db",
                {"cannot create it", "not writable"});
  EXPECT_TRUE(snapshot(path) == before);
  EXPECT_FALSE(std::filesystem::exists(sub + "/new.db"));
  // Reading still works: with no -wal file the database is opened immutable (no -shm needed).
  const Outcome ro = asUnprivileged([&] { return tryOpen(path, {false, true, 100}); });
  EXPECT_FALSE(ro.threw) << ro.message;
  EXPECT_TRUE(snapshot(path) == before);
}

// An older file read read-only is read through a migrated copy (test_store_older.cpp); one that is
// not what its version's nfbench created is refused at that version first, unchanged.
TEST(StoreRefusal, AnOlderFileReadReadOnlyIsCheckedAtItsOwnVersionFirst) {
  ScratchDir dir;
  const std::string path = dir.file("v1.db");
  {
    SQLite::Database db(path, SQLite::OPEN_READWRITE | SQLite::OPEN_CREATE);
    db.exec(
        "PRAGMA application_id = 1313227313; CREATE TABLE campaigns (id INTEGER PRIMARY KEY); PRAGMA user_version = 1");
  }
  const auto before = snapshot(path);
  expectRefusal(tryOpen(path, {false, true, 100}), StoreErrorKind::kNotNfbench, path,
                {"schema object table \"campaigns\"", "schema version 1 (altered)"});
  EXPECT_TRUE(snapshot(path) == before);
}

}  // namespace
}  // namespace nf::db
