// nfbench publish: copy the bench's SQLite campaigns to the lab's PostgreSQL store
// (docs/lab-store.md). The local file is opened read-only: a failed publish leaves it untouched.
#include <iostream>

#include "commands.h"
#include "nf/database/pg/lab_store.h"
#include "nf/database/store.h"

namespace nf::app {
namespace {

struct PublishArgs {
  std::string db;
  std::string to;
  bool raw = false;
  bool quiet = false;
  bool schema_only = false;
  bool migrate_local = false;
};

void run(const PublishArgs& args) {
  const std::string shown = db::pg::redactConninfo(args.to);
  if (!db::pg::isLabConnection(args.to)) {
    throw std::runtime_error("--to '" + shown +
                             "' is not a libpq connection string (a postgresql:// URI or keyword=value)");
  }
  db::pg::requireNoPassword(args.to, "--to");
  if (args.schema_only) {
    const int before = db::pg::migrate(args.to);
    std::cout << "lab store " << args.to << ": schema version " << db::pg::kLabSchemaVersion
              << (before == db::pg::kLabSchemaVersion ? " (already)" : " (was " + std::to_string(before) + ")") << "\n";
    return;
  }
  if (args.db.empty()) throw std::runtime_error("--db is required (unless --schema-only)");
  if (args.migrate_local) {
    // The one write publish may do to the bench's file, on request: bring an older file to the
    // schema that gives every campaign and trial its global id.
    db::OpenMode rw;
    rw.create_if_missing = false;
    db::Store::open(args.db, rw);
  }
  db::OpenMode mode;
  mode.create_if_missing = false;
  mode.read_only = true;
  db::Store local = db::Store::open(args.db, mode);
  db::pg::PublishOptions options;
  options.raw = args.raw;
  if (!args.quiet) options.progress = [](const std::string& line) { std::cerr << "nfbench publish: " << line << "\n"; };
  const db::pg::PublishSummary s = [&] {
    try {
      return db::pg::publish(local, args.to, options);
    } catch (const db::StoreError& e) {
      // An older file, read through a migrated copy: the lab store takes the file's own rows.
      if (e.kind() != db::StoreErrorKind::kNeedsMigration) throw;
      throw std::runtime_error(std::string(e.what()) + " (or add --migrate-local)");
    }
  }();
  std::cout << "published " << args.db << " to " << shown << ": " << db::pg::describe(s, args.raw) << "\n";
}

}  // namespace

void addPublishCommand(CLI::App& app) {
  auto args = std::make_shared<PublishArgs>();
  CLI::App* cmd = app.add_subcommand("publish", "Copy the bench's campaigns to the lab's PostgreSQL store");
  cmd->add_option("--db", args->db, "The bench's SQLite database file (read-only)");
  cmd->add_option("--to", args->to,
                  "Lab store: postgresql://[USER@]HOST[:PORT]/DBNAME[?service=...]; no password in it "
                  "(PGPASSFILE, ~/.pgpass, a service file or PGPASSWORD)")
      ->required();
  cmd->add_flag("--raw", args->raw, "Also copy the raw IMU recordings and bus logs");
  cmd->add_flag("--quiet", args->quiet, "No progress lines");
  cmd->add_flag("--schema-only", args->schema_only,
                "Create or migrate the lab store's schema and roles (the lab's administrator, once) and exit");
  cmd->add_flag("--migrate-local", args->migrate_local,
                "Migrate an older bench file to the current schema first (the one write to it)");
  cmd->footer(
      "Idempotent and resumable: every campaign and trial has a global id; each trial (with its series\n"
      "and raw data) is one transaction, and rows already there are skipped. After a kill, a dropped\n"
      "connection or a server restart, run the same command again: every row ends up there once.\n"
      "Only finished trials are published; a reprocessed trial is a new row linked to its original.\n"
      "Exit codes: 0 published; 1 error (one line naming the store and what failed; the local file is\n"
      "never written); 2 usage.");
  cmd->callback([args] { run(*args); });
}

}  // namespace nf::app
