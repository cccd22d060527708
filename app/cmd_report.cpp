// nfbench report: the RMS heading table and per-trial results of a stored campaign, or of every
// campaign of a selection across the lab store's benches and units (docs/lab-store.md).
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <vector>

#include "commands.h"
#include "nf/bench/campaign_report.h"
#include "nf/bench/lab_report.h"
#include "nf/database/pg/lab_store.h"
#include "nf/database/store.h"
#include "nf/input/output_file.h"

#ifdef NF_WITH_GUI
#include <QApplication>
#include <cstdlib>
#include <memory>

#include "nf/ui/plots/report_plots.h"
#endif

namespace nf::app {
namespace {

struct ReportArgs {
  std::string db;
  std::optional<long long> campaign;
  std::string format = "csv";
  std::string out;
  std::string plots;
  bool trials = false;
  bool events = false;
  std::string bench;
  std::string unit;
  std::string since;
  bool history = false;
};

// The bench's database and the files SQLite keeps beside it: --out must not be one of them.
std::vector<input::InputRef> reportInputs(const ReportArgs& args) {
  std::error_code no_file;
  if (db::pg::isLabConnection(args.db) && !std::filesystem::exists(args.db, no_file)) return {};
  return input::databaseInputs(args.db, "--db");
}

// Stdout too goes through OutputFile: a full disk or a closed pipe behind it is an error, not an
// empty report with exit 0.
void writeOut(const ReportArgs& args, const std::string& text) {
  input::OutputFile output(args.out.empty() ? "-" : args.out, "--out", reportInputs(args));
  output.stream() << text;
  output.commit();
}

// Every selected campaign (or the unit history) from either store; refuses what only a single
// campaign's report has.
void runSelection(const ReportArgs& args, const db::ResultSource& source) {
  if (args.format == "html")
    throw std::runtime_error("--format html shows one campaign: use csv or md over a selection");
  if (args.trials || args.events || !args.plots.empty()) {
    throw std::runtime_error("--trials, --events and --plots show one campaign: give --campaign ID");
  }
  bench::CampaignSelection selection;
  selection.bench_id = args.bench;
  selection.uut_serial = args.unit;
  if (!args.since.empty()) bench::checkSince(args.since, "--since");
  selection.since = args.since;
  const std::vector<bench::CampaignReport> reports = bench::loadLabReport(source, selection);
  if (reports.empty()) throw std::runtime_error(source.label() + ": no campaign matches the selection");
  if (args.history) {
    writeOut(args, args.format == "csv" ? bench::formatHistoryCsv(reports) : bench::formatHistoryMarkdown(reports));
  } else {
    writeOut(args, args.format == "csv" ? bench::formatLabCsv(reports) : bench::formatLabMarkdown(reports));
  }
}

void checkOneCampaignTable(const ReportArgs& args) {
  if (args.events && args.format == "html") throw std::runtime_error("--events writes csv or md, not html");
  if (args.events && args.trials) throw std::runtime_error("--events and --trials are two tables: pick one");
}

// One campaign's table in the chosen format, from the bench's file or the lab store alike.
std::string formatOneCampaign(const ReportArgs& args, const bench::StoredReport& stored,
                              const db::ResultSource& source) {
  if (args.events) {
    std::map<db::RowId, int> trial_index;
    for (const db::TrialRow& t : source.trials(stored.campaign_id)) trial_index[t.id] = t.index;
    const std::vector<db::StoredEvent> events = source.events(stored.campaign_id);
    return args.format == "csv" ? bench::formatEventsCsv(events, trial_index)
                                : bench::formatEventsMarkdown(events, trial_index);
  }
  // Several units: each unit's report, and in md and html their comparison first.
  if (!stored.units.empty()) return bench::formatUnitsReport(stored, args.format, args.trials);
  if (args.format == "csv")
    return args.trials ? bench::formatTrialsCsv(stored.report) : bench::formatCsv(stored.report);
  if (args.format == "md") return bench::formatMarkdown(stored.report);
  return bench::formatHtml(stored.report, stored.allan);
}

void run(const ReportArgs& args) {
  if (args.format != "csv" && args.format != "md" && args.format != "html") {
    throw std::runtime_error("--format '" + args.format + "' is not one of csv, md, html");
  }
#ifndef NF_WITH_GUI
  if (!args.plots.empty()) {
    throw std::runtime_error(
        "--plots needs the Qt/Qwt renderer, which this build does not include (configure with -DNF_BUILD_GUI=ON)");
  }
#endif
  // Before the database is opened: --plots writes into it, and a refusal leaves it untouched.
  input::refuseOutputOverInput(args.out, "--out", reportInputs(args));
  // A file of that name wins: "a=b.db" may be a bench's file, which libpq's rule would take for a
  // keyword/value string.
  std::error_code no_file;
  const bool is_file = std::filesystem::exists(args.db, no_file);
  const bool lab = db::pg::isLabConnection(args.db) && !is_file;
  if (!lab && !is_file && args.db.find("://") != std::string::npos) {
    // A mistyped scheme ("postgresq://u:pw@host/db") would be echoed by SQLite's refusal.
    throw std::runtime_error("--db '" + db::pg::redactConninfo(args.db) +
                             "' is neither a database file nor a postgresql:// or postgres:// URI");
  }
  const bool selection =
      !args.campaign && (lab || args.history || !args.bench.empty() || !args.unit.empty() || !args.since.empty());
  if (args.campaign && (args.history || !args.bench.empty() || !args.unit.empty() || !args.since.empty())) {
    throw std::runtime_error("--campaign names one campaign: --bench, --unit, --since and --history select several");
  }
  if (selection && !args.plots.empty()) throw std::runtime_error("--plots shows one campaign: give --campaign ID");
  if (lab) {
    if (!args.plots.empty()) throw std::runtime_error("--plots renders from a bench's file, not from the lab store");
    const std::unique_ptr<db::pg::LabReader> reader = db::pg::LabReader::open(args.db);
    if (selection) return runSelection(args, *reader);
    const bench::StoredReport stored = bench::loadStoredReport(*reader, static_cast<db::RowId>(*args.campaign));
    checkOneCampaignTable(args);
    return writeOut(args, formatOneCampaign(args, stored, *reader));
  }
  db::OpenMode mode;
  mode.create_if_missing = false;
  // --plots stores the rendered Allan and convergence plots in the database's plots table.
  mode.read_only = args.plots.empty();
  db::Store store = db::Store::open(args.db, mode);
  if (store.readsMigratedCopy()) std::cerr << "nfbench report: note: " << store.migratedCopyNotice() << "\n";
  if (selection) return runSelection(args, store);
  std::optional<db::RowId> id;
  if (args.campaign) id = *args.campaign;
  const bench::StoredReport stored = bench::loadStoredReport(store, id);
  checkOneCampaignTable(args);
#ifdef NF_WITH_GUI
  if (!args.plots.empty()) {
    // Qwt plots are widgets: a QApplication on the offscreen platform, so no display is needed.
    if (!std::getenv("QT_QPA_PLATFORM")) setenv("QT_QPA_PLATFORM", "offscreen", 0);
    std::unique_ptr<QApplication> qapp;
    if (!QCoreApplication::instance()) {
      static int argc = 1;
      static char arg0[] = "nfbench";
      static char* argv[] = {arg0, nullptr};
      qapp = std::make_unique<QApplication>(argc, argv);
    }
    const std::vector<std::string> written =
        ui::renderReportPlots(store, &store, stored.campaign_id, args.plots, {"png", "svg", "pdf"});
    std::cerr << "wrote " << written.size() << " plot files to " << args.plots << "\n";
  }
#endif
  writeOut(args, formatOneCampaign(args, stored, store));
}

}  // namespace

void addReportCommand(CLI::App& app) {
  auto args = std::make_shared<ReportArgs>();
  CLI::App* cmd = app.add_subcommand("report", "RMS heading error per algorithm x azimuth and per-trial results");
  cmd->add_option("--db", args->db,
                  "SQLite database file, or the lab store: postgresql://[USER@]HOST[:PORT]/DBNAME (no password in it)")
      ->required();
  cmd->add_option("--campaign", args->campaign,
                  "Campaign id (default: the latest; with the lab store, every campaign of the selection)");
  cmd->add_option("--bench", args->bench, "Only this bench's campaigns (a selection: one table per campaign)");
  cmd->add_option("--unit", args->unit, "Only campaigns of the unit under test with this serial number");
  cmd->add_option("--since", args->since, "Only campaigns started at or after this date (YYYY-MM-DD[THH:MM[:SS]])");
  cmd->add_flag("--history", args->history,
                "Per unit: RMS per algorithm per campaign in time order with its 95 % interval (csv or md)");
  cmd->add_option("--format", args->format, "csv, md or html")->capture_default_str();
  cmd->add_option("--out", args->out, "Write to this file instead of stdout (replaced only when complete)");
  cmd->add_option("--plots", args->plots, "Render the Allan and convergence plots into this directory (GUI build)");
  cmd->add_flag("--trials", args->trials, "With --format csv: the per-trial table instead of the statistics");
  cmd->add_flag("--events", args->events,
                "The campaign's event history (trial start/finish with verdict, retries, faults, pauses, e-stops) "
                "instead of the statistics; csv or md");
  cmd->callback([args] { run(*args); });
}

}  // namespace nf::app
