// nfbench db backup: a consistent copy of the bench's database while a campaign may be writing it
// (docs/database.md "Copying a database"). Copying the .db file alone with cp can miss what is
// still in the -wal file, and copying both while the runner writes can pair a .db and a -wal of
// different moments. nfbench db migrate: an older file brought to this build's schema in place,
// after a backup of it as it was (docs/database.md "Migrations").
#include <iostream>

#include "commands.h"
#include "nf/database/store.h"

namespace nf::app {
namespace {

struct BackupArgs {
  std::string db;
  std::string out;
};

void backup(const BackupArgs& args) {
  db::OpenMode mode;
  mode.create_if_missing = false;
  mode.read_only = true;
  const db::Store store = db::Store::open(args.db, mode);
  store.backupTo(args.out);
  // Read back through the same checks as every other reader: what was written is an nfbench file.
  const db::Store copy = db::Store::open(args.out, mode);
  std::size_t trials = 0;
  const std::vector<db::CampaignRecord> campaigns = copy.campaigns();
  for (const db::CampaignRecord& c : campaigns) trials += copy.trials(c.id).size();
  std::cout << "copied " << args.db << " to " << args.out << ": " << campaigns.size() << " campaign(s), " << trials
            << " planned trial(s), schema version " << copy.schemaVersion() << "\n";
}

struct MigrateArgs {
  std::string db;
  std::string backup;
};

void migrate(const MigrateArgs& args) {
  const db::MigrationOutcome m = db::Store::migrateFile(args.db, args.backup);
  if (m.from == m.to) {
    std::cout << args.db << ": schema version " << m.to << " already, nothing to do\n";
    return;
  }
  std::cout << "migrated " << args.db << " from schema version " << m.from << " to " << m.to
            << "; the file as it was is " << m.backup << "\n";
}

}  // namespace

void addDbCommand(CLI::App& app) {
  CLI::App* cmd = app.add_subcommand("db", "Maintain the bench's SQLite database");
  cmd->require_subcommand(1);
  auto args = std::make_shared<BackupArgs>();
  CLI::App* sub = cmd->add_subcommand(
      "backup", "Copy the database, safely while a campaign writes it, into a new self-contained file");
  sub->add_option("--db", args->db, "The bench's SQLite database file (read-only)")->required();
  sub->add_option("--out", args->out, "The copy: a new file (an existing one is never overwritten)")->required();
  sub->footer(
      "The copy is one consistent state of the database (SQLite's online backup API), in a single file\n"
      "without -wal or -shm beside it, and is checked like any database nfbench opens before it is named.");
  sub->callback([args] { backup(*args); });

  auto margs = std::make_shared<MigrateArgs>();
  CLI::App* mig = cmd->add_subcommand(
      "migrate", "Upgrade an older database to this nfbench's schema in place, after a backup of it as it was");
  mig->add_option("--db", margs->db, "The bench's SQLite database file")->required();
  mig->add_option("--backup", margs->backup,
                  "The backup of the file as it was: a new file (default FILE.schema-N.bak; never overwritten)");
  mig->footer(
      "The file is checked as every open checks it (a schema object nfbench does not create for its version is\n"
      "refused before anything is written), copied whole to the backup, then migrated in one transaction.\n"
      "Readers (report, the desktop app) read an older file without this, through a private migrated copy;\n"
      "a writer (run, reprocess) migrates it itself.");
  mig->callback([margs] { migrate(*margs); });
}

}  // namespace nf::app
