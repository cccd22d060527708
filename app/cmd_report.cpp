// nfbench report: the RMS heading table and per-trial results of a stored campaign.
#include <fstream>
#include <iostream>
#include <map>

#include "commands.h"
#include "nf/bench/campaign_report.h"
#include "nf/database/store.h"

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
};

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
  db::OpenMode mode;
  mode.create_if_missing = false;
  // --plots stores the rendered Allan and convergence plots in the database's plots table.
  mode.read_only = args.plots.empty();
  db::Store store = db::Store::open(args.db, mode);
  std::optional<db::RowId> id;
  if (args.campaign) id = *args.campaign;
  const bench::StoredReport stored = bench::loadStoredReport(store, id);
  if (args.events && args.format == "html") throw std::runtime_error("--events writes csv or md, not html");
  if (args.events && args.trials) throw std::runtime_error("--events and --trials are two tables: pick one");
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
  std::string text;
  if (args.events) {
    std::map<db::RowId, int> trial_index;
    for (const db::TrialRow& t : store.trials(stored.campaign_id)) trial_index[t.id] = t.index;
    const std::vector<db::StoredEvent> events = store.events(stored.campaign_id);
    text = args.format == "csv" ? bench::formatEventsCsv(events, trial_index)
                                : bench::formatEventsMarkdown(events, trial_index);
  } else if (args.format == "csv") {
    text = args.trials ? bench::formatTrialsCsv(stored.report) : bench::formatCsv(stored.report);
  } else if (args.format == "md") {
    text = bench::formatMarkdown(stored.report);
  } else {
    text = bench::formatHtml(stored.report, stored.allan);
  }
  if (args.out.empty()) {
    std::cout << text;
    return;
  }
  std::ofstream f(args.out, std::ios::binary);
  f << text;
  if (!f) throw std::runtime_error("--out " + args.out + ": cannot write");
}

}  // namespace

void addReportCommand(CLI::App& app) {
  auto args = std::make_shared<ReportArgs>();
  CLI::App* cmd = app.add_subcommand("report", "RMS heading error per algorithm x azimuth and per-trial results");
  cmd->add_option("--db", args->db, "SQLite database file")->required();
  cmd->add_option("--campaign", args->campaign, "Campaign id (default: the latest)");
  cmd->add_option("--format", args->format, "csv, md or html")->capture_default_str();
  cmd->add_option("--out", args->out, "Write to this file instead of stdout");
  cmd->add_option("--plots", args->plots, "Render the Allan and convergence plots into this directory (GUI build)");
  cmd->add_flag("--trials", args->trials, "With --format csv: the per-trial table instead of the statistics");
  cmd->add_flag("--events", args->events,
                "The campaign's event history (trial start/finish with verdict, retries, faults, pauses, e-stops) "
                "instead of the statistics; csv or md");
  cmd->callback([args] { run(*args); });
}

}  // namespace nf::app
