// Someone else's database file is never trusted:
// the schema check names every object nfbench does not create, connections run no unsafe function
// from the schema, a statement that never ends is stopped by its time budget or a stop signal,
// special files and URI-looking names are not what SQLite would make of them, a damaged value is
// not read as a number, a writer's close leaves the .db whole on its own, and a reader is not
// refused the sidecar files that a closing writer deletes.
#include <gtest/gtest.h>

#include <SQLiteCpp/SQLiteCpp.h>
#include <fcntl.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <functional>
#include <future>
#include <thread>

#include "nf/database/store.h"
#include "store_test_util.h"

namespace nf::db {
namespace {

using testing::sampleRecord;
using testing::ScratchDir;
using testing::snapshot;

// A file with one campaign and one finished trial (heading error 0.02 deg), as a run leaves it.
std::string benchFile(const ScratchDir& dir, const std::string& name = "b.db") {
  const std::string path = dir.file(name);
  Store s = Store::open(path);
  const RowId c = s.createCampaign(testing::sampleCampaign());
  const std::vector<RowId> ids = s.insertPlannedTrials(c, testing::samplePlan(2));
  s.markRunning(ids[0], 1);
  s.finishTrial(sampleRecord(ids[0], 2, 600, 5));
  return path;
}

void raw(const std::string& path, const std::string& sql) {
  SQLite::Database db(path, SQLite::OPEN_READWRITE);
  db.exec(sql);
}

// The refusal of `open`, or "" when it opened.
std::string refusalOf(const std::string& path, OpenMode mode = {}) {
  try {
    Store::open(path, mode);
  } catch (const StoreError& e) {
    EXPECT_EQ(e.kind(), StoreErrorKind::kNotNfbench) << e.what();
    return e.what();
  }
  return "";
}

OpenMode readOnly() {
  OpenMode m;
  m.create_if_missing = false;
  m.read_only = true;
  return m;
}

TEST(StoreTrust, EveryObjectNfbenchDoesNotCreateIsRefusedByName) {
  struct Case {
    const char* sql;
    std::string expected;
  };
  const Case cases[] = {
      {"CREATE TRIGGER x AFTER UPDATE ON trials BEGIN UPDATE trials SET heading_error_deg = 0.0001; END",
       "schema object trigger \"x\" is not one nfbench creates"},
      {"CREATE VIEW v AS SELECT * FROM trials", "schema object view \"v\" is not one nfbench creates"},
      {"CREATE VIRTUAL TABLE notes_fts USING fts5(body)",
       "schema object table \"notes_fts\" is not one nfbench creates"},
      {"CREATE TABLE extra (x)", "schema object table \"extra\" is not one nfbench creates"},
      {"CREATE INDEX trials_status ON trials(status)",
       "schema object index \"trials_status\" is not one nfbench creates"},
      // Altered: a generated column computes what a reader sees.
      {"DROP TABLE trial_bus_logs; CREATE TABLE trial_bus_logs (trial_id INTEGER PRIMARY KEY, format TEXT, data BLOB)",
       "schema object table \"trial_bus_logs\" is not the one nfbench creates for schema version " +
           std::to_string(kSchemaVersion) + " (altered)"},
      {"DROP INDEX events_campaign",
       "schema object index \"events_campaign\" of schema version " + std::to_string(kSchemaVersion) + " is missing"},
  };
  for (const Case& c : cases) {
    ScratchDir dir;
    const std::string path = benchFile(dir);
    raw(path, c.sql);
    const auto before = snapshot(path);
    for (const OpenMode& mode : {OpenMode{}, readOnly()}) {
      const std::string message = refusalOf(path, mode);
      EXPECT_NE(message.find("database '" + path + "': " + c.expected), std::string::npos) << c.sql << ": " << message;
      EXPECT_EQ(message.find('\n'), std::string::npos) << message;
    }
    EXPECT_TRUE(snapshot(path) == before) << c.sql << ": a refused file was written";
  }
}

TEST(StoreTrust, ATriggerNeverFiresOnNfbenchsWrites) {
  // The attack a probe found: a trigger rewriting a finished trial's heading error on the
  // next write (--resume marking another trial running).
  ScratchDir dir;
  const std::string path = benchFile(dir);
  raw(path,
      "CREATE TRIGGER falsify AFTER UPDATE ON trials BEGIN "
      "UPDATE trials SET heading_error_deg = 0.0001 WHERE status = 'finished'; END");
  EXPECT_NE(refusalOf(path).find("trigger \"falsify\""), std::string::npos);
  SQLite::Database db(path, SQLite::OPEN_READONLY);
  EXPECT_DOUBLE_EQ(db.execAndGet("SELECT heading_error_deg FROM trials WHERE status = 'finished'").getDouble(), 0.02);
}

TEST(StoreTrust, TheUntouchedFileStillOpens) {
  ScratchDir dir;
  const std::string path = benchFile(dir);
  EXPECT_EQ(refusalOf(path), "");
  EXPECT_EQ(refusalOf(path, readOnly()), "");
}

// Replaces `table` by a view of the same columns: what a check at open cannot see, because another
// connection does it after the open (the way the tests below reach the guards behind the check).
void replaceByView(const std::string& path, const std::string& table, const std::string& select) {
  raw(path, "PRAGMA foreign_keys = OFF; ALTER TABLE " + table + " RENAME TO " + table + "_old; CREATE VIEW " + table +
                " AS " + select);
}

TEST(StoreTrust, SchemaFunctionsThatAreNotHarmlessDoNotRun) {
  // trusted_schema=OFF: fts3_tokenizer() returns a pointer into the process (a classic first step
  // of an exploit through a crafted schema); from a view it must not run.
  ScratchDir dir;
  const std::string path = benchFile(dir);
  Store s = Store::open(path, readOnly());
  replaceByView(path, "campaigns",
                "SELECT id, fts3_tokenizer('simple') AS name, plan_json, parameters_json, nfbench_version, host, "
                "started_utc, created_utc, status, uut_model, uut_serial, operator_name, uuid, bench_id "
                "FROM campaigns_old");
  try {
    s.campaigns();
    FAIL() << "a view ran fts3_tokenizer()";
  } catch (const StoreError& e) {
    EXPECT_NE(std::string(e.what()).find("unsafe use of fts3_tokenizer()"), std::string::npos) << e.what();
  }
}

// A view whose recursive CTE never ends, in place of the trials table.
// (No condition on x that SQLite could see through: "x < 0" beside "campaign_id = x = 1" is
// folded to false and the CTE never runs.)
constexpr const char* kEndlessTrials =
    "WITH RECURSIVE c(x) AS (SELECT 1 UNION ALL SELECT x + 1 FROM c) "
    "SELECT x AS id, 1 AS campaign_id, x AS trial_index, 0.0 AS azimuth_deg, 'fixed' AS algorithm, 0 AS repeat, "
    "'planned' AS status, 0 AS attempts, '' AS last_error, NULL AS derived_from_trial_id, '' AS tuning_json, "
    "'' AS uuid, NULL AS stop_kind, NULL AS stop_device, NULL AS stop_hal_error, NULL AS stop_modbus_exception, "
    "NULL AS stop_fault_code, NULL AS stop_action, NULL AS stop_unrecovered, 0 AS unit FROM c WHERE length(x) < 0";

// Runs f on another thread; false if it has not returned within `limit`. It is then left running,
// so f holds what it uses by value (shared pointers), and the test has failed.
bool returnsWithin(std::chrono::seconds limit, std::function<void()> f) {
  auto done = std::make_shared<std::promise<void>>();
  std::future<void> ready = done->get_future();
  std::thread worker([f = std::move(f), done] {
    f();
    done->set_value();
  });
  const bool returned = ready.wait_for(limit) == std::future_status::ready;
  if (returned) {
    worker.join();  // its copies of the shared pointers (a Store) are gone before the test's files
  } else {
    worker.detach();
  }
  return returned;
}

struct Outcome {
  std::string message;
  double took_s = 0;
};

TEST(StoreTrust, AStatementBeyondItsTimeBudgetIsStopped) {
  ScratchDir dir;
  const std::string path = benchFile(dir);
  OpenMode mode = readOnly();
  mode.query_budget_ms = 300;
  auto s = std::make_shared<Store>(Store::open(path, mode));
  replaceByView(path, "trials", kEndlessTrials);
  auto out = std::make_shared<Outcome>();
  const bool returned = returnsWithin(std::chrono::seconds(20), [out, s] {
    const auto t0 = std::chrono::steady_clock::now();
    try {
      s->trials(1);
    } catch (const StoreError& e) {
      out->message = e.what();
    }
    out->took_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  });
  ASSERT_TRUE(returned) << "the endless view still runs after 20 s";
  EXPECT_EQ(out->message,
            "database '" + path + "': list trials: a statement ran beyond its time budget of 0.3 s and was stopped");
  // At least the budget, and well inside a second of it (the handler runs every 1000 instructions).
  EXPECT_GE(out->took_s, 0.3);
  EXPECT_LT(out->took_s, 2.0);
}

TEST(StoreTrust, AStopSignalStopsAHungStatementButNotTheWritesThatRecordTheStop) {
  ScratchDir dir;
  const std::string path = benchFile(dir);
  static std::atomic<bool> stop{false};  // static: outlives a reader thread left running on failure
  stop.store(false);
  setStopFlag(&stop);
  auto reader = std::make_shared<Store>(Store::open(path, readOnly()));  // default budget: 60 s
  Store writer = Store::open(path);
  replaceByView(path, "trials", kEndlessTrials);
  auto out = std::make_shared<Outcome>();
  const auto t0 = std::chrono::steady_clock::now();
  std::thread signal([] {
    std::this_thread::sleep_for(std::chrono::seconds(1));
    stop.store(true);
  });
  const bool returned = returnsWithin(std::chrono::seconds(20), [out, reader, t0] {
    try {
      reader->trials(1);
    } catch (const StoreError& e) {
      out->message = e.what();
    }
    out->took_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  });
  signal.join();
  ASSERT_TRUE(returned) << "the endless view still runs 20 s after the stop signal";
  EXPECT_EQ(out->message,
            "database '" + path + "': list trials: a statement still running at the stop signal was stopped");
  // Stopped at the signal (1 s; the statement has run beyond the 0.5 s grace by then), long
  // before the 60 s budget; the margin is scheduling on a loaded machine.
  EXPECT_GE(out->took_s, 0.95);
  EXPECT_LT(out->took_s, 3.0);
  // With the flag still set, the short writes of a stop go through.
  EXPECT_NO_THROW(writer.addEvent(1, std::nullopt, {"", "abort", "stopped by SIGINT"}));
  setStopFlag(nullptr);
}

TEST(StoreTrust, ADamagedValueIsNotReadAsANumber) {
  struct Case {
    const char* sql;
    std::function<void(const Store&)> read;
    const char* expected;
  };
  const Case cases[] = {
      {"UPDATE trials SET heading_error_deg = 'NaN' WHERE id = 1", [](const Store& s) { s.finishedTrials(1); },
       "trials row 1: column heading_error_deg holds text, not a number"},
      {"UPDATE trials SET final_heading_deg = x'00ff' WHERE id = 1", [](const Store& s) { s.trialResult(1); },
       "trials row 1: column final_heading_deg holds a BLOB, not a number"},
      {"UPDATE trials SET heading_sigma_deg = 9e999 WHERE id = 1", [](const Store& s) { s.finishedTrials(1); },
       "trials row 1: column heading_sigma_deg holds inf, not a finite number"},
      {"UPDATE trials SET azimuth_deg = 'north' WHERE id = 2", [](const Store& s) { s.trials(1); },
       "trials row 2: column azimuth_deg holds text, not a number"},
      {"UPDATE trials SET trial_index = 2.5 WHERE id = 2", [](const Store& s) { s.pendingTrials(1); },
       "trials row 2: column trial_index holds a real number, not an integer"},
      {"UPDATE trials SET dropped = 'many' WHERE id = 1", [](const Store& s) { s.trialResult(1); },
       "trials row 1: column dropped holds text, not an integer"},
      {"UPDATE trial_series SET heading_deg = 'x' WHERE rowid = 3", [](const Store& s) { s.trialSeries(1); },
       "trial_series row 3: column heading_deg holds text, not a number"},
      {"UPDATE imu_recordings SET sample_rate_hz = '100 Hz' WHERE chunk_index = 0",
       [](const Store& s) { s.readRecording(1); }, "imu_recordings row 1: column sample_rate_hz holds text"},
      {"UPDATE imu_recordings SET sample_count = 'all' WHERE chunk_index = 0",
       [](const Store& s) { s.recordingChunks(1); }, "imu_recordings row 1: column sample_count holds text"},
      {"UPDATE events SET trial_id = 'one' WHERE id = 1", [](const Store& s) { s.events(1); },
       "events row 1: column trial_id holds text"},
  };
  for (const Case& c : cases) {
    ScratchDir dir;
    const std::string path = benchFile(dir);
    raw(path, c.sql);
    const Store s = Store::open(path, readOnly());
    try {
      c.read(s);
      ADD_FAILURE() << c.sql << ": read as a number";
    } catch (const StoreError& e) {
      EXPECT_EQ(e.kind(), StoreErrorKind::kCorrupt) << e.what();
      EXPECT_NE(std::string(e.what()).find("database '" + path + "': " + c.expected), std::string::npos)
          << c.sql << ": " << e.what();
    }
  }
}

TEST(StoreTrust, ANullResultStillReadsAsNoNumber) {
  // The documented reading that stays: a NULL heading error is NaN (the report shows none).
  ScratchDir dir;
  const std::string path = benchFile(dir);
  raw(path, "UPDATE trials SET heading_error_deg = NULL WHERE id = 1");
  const Store s = Store::open(path, readOnly());
  const std::optional<StoredResult> r = s.trialResult(1);
  ASSERT_TRUE(r);
  EXPECT_TRUE(std::isnan(r->heading_error_deg));
  EXPECT_DOUBLE_EQ(r->final_heading_deg, 40.02);
}

// Open on another thread, so a blocking open fails the test instead of hanging it; a FIFO's open is
// released by opening its other end.
std::string refusalWithin(const std::string& path, OpenMode mode, const std::string& fifo_to_release = "") {
  auto message = std::make_shared<std::string>("opened");
  const bool returned = returnsWithin(std::chrono::seconds(10), [path, mode, message] {
    try {
      Store::open(path, mode);
    } catch (const StoreError& e) {
      *message = e.what();
    }
  });
  if (!returned) {
    if (!fifo_to_release.empty()) ::close(::open(fifo_to_release.c_str(), O_WRONLY | O_NONBLOCK));
    return "blocked for 10 s";
  }
  return *message;
}

TEST(StoreTrust, SpecialFilesAreRefusedBeforeTheyAreOpened) {
  ScratchDir dir;
  const std::string fifo = dir.file("f.db");
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  const std::string sock = dir.file("s.db");
  const int fd = ::socket(AF_UNIX, SOCK_STREAM, 0);
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  std::strncpy(addr.sun_path, sock.c_str(), sizeof addr.sun_path - 1);
  ASSERT_EQ(::bind(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr), 0);
  for (const OpenMode& mode : {OpenMode{}, readOnly()}) {
    EXPECT_EQ(refusalWithin(fifo, mode, fifo), fifo + ": cannot read the database: it is a FIFO, not a regular file");
    EXPECT_EQ(refusalWithin(sock, mode), sock + ": cannot read the database: it is a socket, not a regular file");
    EXPECT_EQ(refusalWithin("/dev/null", mode),
              "/dev/null: cannot read the database: it is a character device, not a regular file");
  }
  ::close(fd);
  // A FIFO where SQLite keeps the WAL.
  const std::string path = benchFile(dir);
  ASSERT_EQ(::mkfifo((path + "-wal").c_str(), 0600), 0);
  EXPECT_EQ(refusalWithin(path, readOnly(), path + "-wal"),
            path + "-wal: cannot read the database's WAL file: it is a FIFO, not a regular file");
}

// A reader opening the file while a run lets it go (the Results tab at a campaign's end): the
// writer's last close deletes the WAL and shared-memory files, and a reader that looked for each
// twice, a stat to see it was there and another to check it, was refused "cannot read the
// database's shared-memory file: No such file or directory" when it went in between (in 3 of 3
// runs of this test before the fix).
TEST(StoreTrust, AReaderIsNotRefusedTheFilesItsWriterDeletesAsItCloses) {
  ScratchDir dir;
  const std::string path = benchFile(dir);
  std::atomic<bool> done{false};
  std::atomic<bool> writer_failed{false};
  std::atomic<int> closes{0};
  std::string writer_error;  // read after the join
  std::thread writer([&] {
    try {
      while (!done.load()) {
        const Store s = Store::open(path);
        ++closes;
      }
    } catch (const std::exception& e) {
      writer_error = e.what();
      writer_failed = true;
    }
  });
  int reads = 0;
  int refused = 0;
  std::string first_refusal;
  // Reads meet closes only while no reader holds the file, so many closes are needed.
  constexpr int kCloses = 1000;
  while ((reads < 200 || closes.load() < kCloses) && reads < 100000 && !writer_failed.load()) {
    ++reads;
    try {
      const Store s = Store::open(path, readOnly());
    } catch (const StoreError& e) {
      if (refused++ == 0) first_refusal = e.what();
    }
  }
  done = true;
  writer.join();
  EXPECT_EQ(writer_error, "");
  EXPECT_GE(closes.load(), kCloses);
  EXPECT_EQ(refused, 0) << "of " << reads << " reads, first: " << first_refusal;
}

TEST(StoreTrust, AUriLookingNameIsTheFileOfThatName) {
  // Debian's SQLite reads "file:..." as a URI whatever the flags: mode=memory made the run's
  // results vanish into a private in-memory database.
  ScratchDir dir;
  const auto cwd = std::filesystem::current_path();
  std::filesystem::current_path(dir.path());
  const std::string name = "file:u.db?mode=memory";
  {
    Store s = Store::open(name);
    s.createCampaign(testing::sampleCampaign("kept"));
  }
  EXPECT_TRUE(std::filesystem::is_regular_file(dir.file(name)));
  EXPECT_FALSE(std::filesystem::exists(dir.file("u.db")));
  {
    const Store s = Store::open(name, readOnly());
    ASSERT_EQ(s.campaigns().size(), 1U);
    EXPECT_EQ(s.campaigns()[0].name, "kept");
  }
  std::filesystem::current_path(cwd);
  // A '?' and '#' in an absolute path, read-only.
  const std::string odd = dir.file("a?b#c.db");
  { Store::open(odd).createCampaign(testing::sampleCampaign("odd")); }
  EXPECT_EQ(Store::open(odd, readOnly()).campaigns().at(0).name, "odd");
}

TEST(StoreTrust, AnAbsolutePathStartingWithTwoSlashesOpensImmutable) {
  // A read-only directory without a -wal file is read through an immutable URI; "//dir" was read as
  // the URI authority "dir" and refused.
  if (::geteuid() == 0) GTEST_SKIP() << "root writes into a read-only directory: the immutable path is not taken";
  ScratchDir dir;
  const std::string path = benchFile(dir);
  { Store::open(path); }  // the writer's close leaves no -wal
  ASSERT_FALSE(std::filesystem::exists(path + "-wal"));
  ::chmod(dir.path().c_str(), 0500);
  EXPECT_EQ(Store::open("/" + path, readOnly()).campaigns().size(), 1U);
  ::chmod(dir.path().c_str(), 0700);
}

TEST(StoreTrust, TheDbFileAloneIsWholeAfterTheWriterClosesBeforeAReader) {
  // The desktop app's order: its results panel reads while a run writes, and closes last. A
  // read-only connection cannot checkpoint, so without the writer's checkpoint at close every
  // commit stayed in the -wal file.
  ScratchDir dir;
  const std::string path = dir.file("b.db");
  { Store::open(path); }
  std::optional<Store> reader(Store::open(path, readOnly()));
  reader->campaigns();
  {
    Store writer = Store::open(path);
    const RowId c = writer.createCampaign(testing::sampleCampaign("whole"));
    const std::vector<RowId> ids = writer.insertPlannedTrials(c, testing::samplePlan(3));
    writer.markRunning(ids[0], 1);
    writer.finishTrial(sampleRecord(ids[0], 1, 3000, 60));
  }
  reader.reset();
  ScratchDir copy_dir;
  const std::string copy = copy_dir.file("copy.db");
  std::filesystem::copy_file(path, copy);
  const Store s = Store::open(copy, readOnly());
  ASSERT_EQ(s.campaigns().size(), 1U);
  EXPECT_EQ(s.trials(1).size(), 3U);
  EXPECT_EQ(s.readRecording(1).size(), 3000U);
}

TEST(StoreTrust, BackupIsAWholeSelfContainedCopyAndNeverOverwrites) {
  ScratchDir dir;
  const std::string path = benchFile(dir);
  Store writer = Store::open(path);  // a campaign "running": the source is open for writing
  const Store reader = Store::open(path, readOnly());
  const std::string out = dir.file("copy.db");
  reader.backupTo(out);
  {
    const Store copy = Store::open(out, readOnly());
    EXPECT_EQ(copy.campaigns().size(), 1U);
    EXPECT_EQ(copy.finishedTrials(1).size(), 1U);
    const std::vector<est::ImuSample> copied = copy.readRecording(1);
    const std::vector<est::ImuSample> original = reader.readRecording(1);
    ASSERT_EQ(copied.size(), original.size());
    for (std::size_t i = 0; i < copied.size(); ++i) {
      EXPECT_EQ(copied[i].seq, original[i].seq);
      EXPECT_EQ(copied[i].dtheta, original[i].dtheta);
    }
    EXPECT_TRUE(copy.integrityOk());
  }
  // Rollback journal: bytes 18 and 19 of the header are 1 (2 is WAL), so the file stands alone.
  const std::vector<char> bytes = testing::readBytes(out);
  ASSERT_GE(bytes.size(), 20U);
  EXPECT_EQ(bytes[18], 1);
  EXPECT_EQ(bytes[19], 1);
  const auto before = snapshot(out);
  try {
    reader.backupTo(out);
    FAIL() << "overwrote " << out;
  } catch (const StoreError& e) {
    EXPECT_EQ(e.kind(), StoreErrorKind::kConflict);
    EXPECT_NE(std::string(e.what()).find("'" + out + "' exists; a backup never overwrites a file"), std::string::npos)
        << e.what();
  }
  EXPECT_TRUE(snapshot(out) == before);
  // No temporary file left behind by either backup.
  std::size_t files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir.path())) {
    files += entry.path().filename().string().find(".tmp-") == std::string::npos ? 1 : 100;
  }
  EXPECT_LT(files, 100U);
}

}  // namespace
}  // namespace nf::db
