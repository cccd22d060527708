// An older file opened by a reader (report, the desktop app): read through a private copy migrated
// to this build's schema, the file's bytes left as they were, a file from someone else refused at
// its own version before any copy is migrated; and `nfbench db migrate`'s in-place upgrade after a
// backup (Store::migrateFile). Every older version the migrations know is written by those
// migrations themselves (older_schema.h), so a version added later is tested without a new fixture.
#include <gtest/gtest.h>

#include <SQLiteCpp/SQLiteCpp.h>

#include <filesystem>
#include <string>
#include <vector>

#include "nf/database/store.h"
#include "older_schema.h"
#include "store_test_util.h"

namespace nf::db {
namespace {

using testing::ScratchDir;
using testing::snapshot;
using testing::writeAtSchemaVersion;

OpenMode reader() {
  OpenMode m;
  m.create_if_missing = false;
  m.read_only = true;
  return m;
}

// What a reader sees of the file's one campaign, uuids aside (a copy from before version 5 makes
// them up): compared between a migrated copy and the same file migrated by a writer.
struct Seen {
  std::string name;
  CampaignStatus status = CampaignStatus::kPlanned;
  std::size_t trials = 0;
  std::vector<double> heading_errors_deg;
  std::size_t series_rows = 0;
  std::vector<std::string> events;
  std::vector<EventSeverity> severities;
  std::size_t devices = 0;
  bool operator==(const Seen& o) const {
    return name == o.name && status == o.status && trials == o.trials && heading_errors_deg == o.heading_errors_deg &&
           series_rows == o.series_rows && events == o.events && severities == o.severities && devices == o.devices;
  }
};

Seen look(const Store& s) {
  Seen out;
  const std::vector<CampaignRecord> campaigns = s.campaigns();
  if (campaigns.size() != 1) return out;
  out.name = campaigns[0].name;
  out.status = campaigns[0].status;
  out.devices = campaigns[0].provenance.devices.size();
  out.trials = s.trials(campaigns[0].id).size();
  for (const FinishedTrial& t : s.finishedTrials(campaigns[0].id)) {
    out.heading_errors_deg.push_back(t.result.heading_error_deg);
    out.series_rows += s.trialSeries(t.row.id).size();
  }
  for (const StoredEvent& e : s.events(campaigns[0].id)) {
    out.events.push_back(e.event.message);
    out.severities.push_back(e.event.severity);
  }
  return out;
}

TEST(StoreOlder, EveryOlderVersionIsReadThroughAMigratedCopyAndTheFileKeepsItsBytes) {
  ASSERT_GT(kSchemaVersion, 1);
  for (int version = 1; version < kSchemaVersion; ++version) {
    for (const bool wal : {false, true}) {
      SCOPED_TRACE("schema version " + std::to_string(version) + (wal ? ", WAL" : ", rollback journal"));
      ScratchDir dir;
      const std::string path = dir.file("old.db");
      writeAtSchemaVersion(path, version, R"({"name":"old"})", wal);
      const auto before = snapshot(path);
      Seen seen;
      {
        Store s = Store::open(path, reader());
        EXPECT_TRUE(s.readsMigratedCopy());
        EXPECT_EQ(s.schemaVersion(), version);  // the file's, not the copy's
        EXPECT_EQ(s.migratedCopyNotice(), "database '" + path + "' has schema version " + std::to_string(version) +
                                              ": read through a private copy migrated to " +
                                              std::to_string(kSchemaVersion) +
                                              ", the file left as it is (nfbench db migrate --db FILE upgrades "
                                              "it in place, with a backup)");
        seen = look(s);
        const std::vector<CampaignRecord> campaigns = s.campaigns();
        ASSERT_EQ(campaigns.size(), 1u);
        EXPECT_EQ(campaigns[0].uuid.size(), 36u);  // the copy has every column of this build
        // Read-only as the file is: a write is refused, not made to the copy.
        try {
          s.addEvent(campaigns[0].id, std::nullopt, EventRecord("", "info", "written to a copy"));
          ADD_FAILURE() << "a write to a migrated copy was accepted";
        } catch (const StoreError& e) {
          EXPECT_EQ(e.kind(), StoreErrorKind::kReadOnly) << e.what();
        }
      }
      EXPECT_TRUE(snapshot(path) == before) << "the file changed";
      EXPECT_FALSE(std::filesystem::exists(path + "-journal"));

      // An independent reading: a copy of the file migrated in place by a writer.
      const std::string migrated = dir.file("migrated.db");
      std::filesystem::copy_file(path, migrated);
      if (std::filesystem::exists(path + "-wal")) std::filesystem::copy_file(path + "-wal", migrated + "-wal");
      const Store w = Store::open(migrated);
      EXPECT_FALSE(w.readsMigratedCopy());
      EXPECT_EQ(w.migratedCopyNotice(), "");
      EXPECT_TRUE(seen == look(w));
      EXPECT_EQ(seen.trials, 2u);
      EXPECT_EQ(seen.heading_errors_deg, std::vector<double>{0.1});
      EXPECT_EQ(seen.series_rows, 2u);
      EXPECT_EQ(seen.severities, std::vector<EventSeverity>{EventSeverity::kAlarm});  // a 'fault' event
    }
  }
}

TEST(StoreOlder, TheCurrentVersionIsReadAsItIs) {
  ScratchDir dir;
  const std::string path = dir.file("new.db");
  writeAtSchemaVersion(path, kSchemaVersion, "{}", true);
  const Store s = Store::open(path, reader());
  EXPECT_FALSE(s.readsMigratedCopy());
  EXPECT_EQ(s.schemaVersion(), kSchemaVersion);
  EXPECT_EQ(s.migratedCopyNotice(), "");
}

// Someone else's older file: refused by the schema check at its own version, before a copy is
// made or migrated, naming the object; the file unchanged.
TEST(StoreOlder, AFileFromSomeoneElseIsRefusedAtItsOwnVersionBeforeAnyCopy) {
  for (int version = 1; version < kSchemaVersion; ++version) {
    SCOPED_TRACE("schema version " + std::to_string(version));
    ScratchDir dir;
    const std::string trigger = dir.file("trigger.db");
    writeAtSchemaVersion(trigger, version, "{}", false);
    {
      SQLite::Database db(trigger, SQLite::OPEN_READWRITE);
      db.exec(
          "CREATE TRIGGER falsify AFTER UPDATE ON trials BEGIN "
          "UPDATE trials SET heading_error_deg = 0.0001 WHERE status = 'finished'; END");
    }
    const std::string altered = dir.file("altered.db");
    writeAtSchemaVersion(altered, version, "{}", false);
    {
      SQLite::Database db(altered, SQLite::OPEN_READWRITE);
      db.exec("DROP INDEX devices_campaign; CREATE INDEX devices_campaign ON devices(campaign_id, role)");
    }
    struct Case {
      std::string path;
      std::string message;
    };
    for (const Case& c :
         {Case{trigger, "database '" + trigger + "': schema object trigger \"falsify\" is not one nfbench creates"},
          Case{altered, "database '" + altered +
                            "': schema object index \"devices_campaign\" is not the one nfbench creates for schema "
                            "version " +
                            std::to_string(version) + " (altered)"}}) {
      const auto before = snapshot(c.path);
      try {
        Store::open(c.path, reader());
        ADD_FAILURE() << c.path << " was read";
      } catch (const StoreError& e) {
        EXPECT_EQ(e.kind(), StoreErrorKind::kNotNfbench);
        EXPECT_EQ(std::string(e.what()), c.message);
      }
      try {
        Store::migrateFile(c.path);
        ADD_FAILURE() << c.path << " was migrated";
      } catch (const StoreError& e) {
        EXPECT_EQ(std::string(e.what()), c.message);
      }
      EXPECT_TRUE(snapshot(c.path) == before);
      EXPECT_FALSE(std::filesystem::exists(c.path + ".schema-" + std::to_string(version) + ".bak"));
    }
  }
}

// The schema text of a file, to compare a backup with what it was made from.
std::string schemaText(const std::string& path) {
  SQLite::Database db(path, SQLite::OPEN_READONLY);
  SQLite::Statement st(db, "SELECT type, name, coalesce(sql, '') FROM sqlite_master ORDER BY type, name");
  std::string out = "user_version " + std::to_string(db.execAndGet("PRAGMA user_version").getInt()) + "\n";
  while (st.executeStep()) {
    out += st.getColumn(0).getString() + " " + st.getColumn(1).getString() + ": " + st.getColumn(2).getString() + "\n";
  }
  return out;
}

TEST(StoreOlder, ABackupOfAFileReadThroughACopyIsTheFileAtItsOwnVersion) {
  ScratchDir dir;
  const int version = kSchemaVersion - 1;
  const std::string path = dir.file("old.db");
  writeAtSchemaVersion(path, version, "{}", true);
  const std::string schema = schemaText(path);
  Store::open(path, reader()).backupTo(dir.file("copy.db"));
  EXPECT_EQ(schemaText(dir.file("copy.db")), schema);
}

TEST(StoreOlder, MigrateFileUpgradesInPlaceAfterABackupOfTheFileAsItWas) {
  for (int version = 1; version < kSchemaVersion; ++version) {
    SCOPED_TRACE("schema version " + std::to_string(version));
    ScratchDir dir;
    const std::string path = dir.file("old.db");
    writeAtSchemaVersion(path, version, R"({"name":"old"})", true);
    const std::string schema_before = schemaText(path);
    const Seen seen_before = look(Store::open(path, reader()));

    const MigrationOutcome m = Store::migrateFile(path);
    EXPECT_EQ(m.from, version);
    EXPECT_EQ(m.to, kSchemaVersion);
    EXPECT_EQ(m.backup, path + ".schema-" + std::to_string(version) + ".bak");
    // The backup is the file as it was: its schema version and objects, read like the file was.
    EXPECT_EQ(schemaText(m.backup), schema_before);
    {
      const Store backup = Store::open(m.backup, reader());
      EXPECT_TRUE(backup.readsMigratedCopy());
      EXPECT_TRUE(look(backup) == seen_before);
    }
    // The file is at this build's version, read as it is, with the same rows.
    {
      const Store s = Store::open(path, reader());
      EXPECT_FALSE(s.readsMigratedCopy());
      EXPECT_EQ(s.schemaVersion(), kSchemaVersion);
      EXPECT_TRUE(look(s) == seen_before);
    }
    // Again: nothing to do, no second backup.
    const MigrationOutcome again = Store::migrateFile(path);
    EXPECT_EQ(again.from, kSchemaVersion);
    EXPECT_EQ(again.to, kSchemaVersion);
    EXPECT_EQ(again.backup, "");
  }
}

TEST(StoreOlder, MigrateFileNeverOverwritesABackupAndThenLeavesTheFileAsItIs) {
  ScratchDir dir;
  const int version = kSchemaVersion - 1;
  const std::string path = dir.file("old.db");
  writeAtSchemaVersion(path, version, "{}", false);
  const std::string taken = dir.file("taken.bak");
  testing::writeBytes(taken, {'k', 'e', 'e', 'p'});
  const auto before = snapshot(path);
  try {
    Store::migrateFile(path, taken);
    ADD_FAILURE() << "migrated over an existing backup name";
  } catch (const StoreError& e) {
    EXPECT_EQ(e.kind(), StoreErrorKind::kConflict);
    EXPECT_NE(std::string(e.what()).find("'" + taken + "' exists; a backup never overwrites a file"), std::string::npos)
        << e.what();
  }
  EXPECT_TRUE(snapshot(path) == before);
  EXPECT_EQ(testing::readBytes(taken), (std::vector<char>{'k', 'e', 'e', 'p'}));
  EXPECT_EQ(Store::open(path, reader()).schemaVersion(), version);
}

}  // namespace
}  // namespace nf::db
