// nfbench-gui: the desktop app (docs/desktop-app.md). With --autostart --quit-when-done
// --screenshot DIR under QT_QPA_PLATFORM=offscreen it runs the campaign through the window, saves
// a PNG of every tab and quits: the screenshots of docs/ and a smoke test of the whole app.
#include <QApplication>
#include <QDir>
#include <QSocketNotifier>
#include <QTimer>

#include <CLI/CLI.hpp>

#include <array>
#include <csignal>
#include <iostream>
#include <string>

#include <unistd.h>

#include <QPushButton>

#include "bash_completion.h"
#include "nf/bench/build_info.h"
#include "nf/bench/lab_link_pg.h"
#include "nf/ui/campaign_panel.h"
#include "nf/ui/hardware_panel.h"
#include "nf/ui/main_window.h"

namespace {
// SIGTERM, SIGHUP and SIGINT reach the event loop through a pipe (the one thing a handler may do
// safely), where the window stops the campaign as the CLI does before the app quits.
std::array<int, 2> signal_pipe{-1, -1};

void onSignal(int signal_number) {
  const char c = static_cast<char>(signal_number);
  // Nothing to do on failure inside a handler: the pipe is full only if a signal is pending anyway.
  [[maybe_unused]] const ssize_t n = ::write(signal_pipe[1], &c, 1);
}

// The XDG base directory specification's data home: $XDG_DATA_HOME if it is an absolute path, else
// ~/.local/share; nfbench's files in its nfbench/ directory.
QString userDataDir() {
  QString base = qEnvironmentVariable("XDG_DATA_HOME");
  if (base.isEmpty() || QDir::isRelativePath(base)) base = QDir::homePath() + "/.local/share";
  return base + "/nfbench";
}

}  // namespace

// What can throw outside the parse (Qt's and the window's set-up) is a programming or
// installation error; std::terminate names it.
int main(int argc, char** argv) {  // NOLINT(bugprone-exception-escape)
  // Before any plan is read: the plan's publish_to is checked, and published to, through it.
  nf::bench::setLabLink(nf::bench::postgresLabLink());
  CLI::App cli{"nfbench-gui: the north-finding test bench's desktop app"};
  // A fixed name, not argv[0]: the man page generated from --help shows "nfbench-gui", not the
  // build tree's path.
  cli.name("nfbench-gui");
  cli.set_version_flag("--version", std::string(nf::bench::version()));
  bool sim = false;
  std::string campaign;
  std::string db;
  bool autostart = false;
  bool quit_when_done = false;
  std::string screenshot_dir;
  bool ask_unit = false;
  cli.add_flag("--sim", sim, "Simulated turntable and IMU (campaigns and the hardware panel)");
  cli.add_option("--campaign", campaign,
                 "Campaign plan to load (JSON, " + nf::bench::docRef("docs/campaign-plan.md") +
                     "): a file, or an example's name (demo, paper, ...) in " + std::string(nf::bench::examplesDir()))
      ->transform([](const std::string& given) { return nf::bench::findCampaignPlan(given); });
  bool user_data = false;
  cli.add_option("--db", db,
                 "SQLite database (default: the last one used, else nfbench.db in the working directory, or with "
                 "--user-data in the user's data directory)");
  cli.add_flag("--user-data", user_data,
               "The default database is nfbench.db in the user's data directory ($XDG_DATA_HOME/nfbench, else "
               "~/.local/share/nfbench), not the working directory: the desktop menu's entry starts the app so");
  cli.add_flag("--autostart", autostart, "Start the campaign as soon as the window is up");
  cli.add_flag("--quit-when-done", quit_when_done, "Quit when the campaign ends (exit 1 unless it completed)");
  cli.add_option("--screenshot", screenshot_dir, "After the campaign: save a PNG of every tab to this directory");
  cli.add_flag("--ask-unit", ask_unit,
               "Ask for the unit under test before simulated runs too (real runs always ask; for training)");
  // Qt takes its own options (-platform, -style) first; CLI11 sees the rest.
  if (argc == 2 && std::string(argv[1]) == "--bash-completion") {
    // Before QApplication: generating the completion at build time needs no display.
    std::cout << nf::app::bashCompletion(cli);
    return 0;
  }
  QApplication app(argc, argv);
  QApplication::setOrganizationName("nfbench");
  QApplication::setApplicationName("nfbench-gui");
  try {
    cli.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return cli.exit(e);
  } catch (const std::exception& e) {
    std::cerr << "nfbench-gui: error: " << e.what() << "\n";
    return 1;
  }

  nf::ui::MainWindowOptions options;
  options.simulated = sim;
  if (ask_unit) options.unit_prompt = nf::ui::MainWindowOptions::UnitPrompt::kAlways;
  options.db_path = QString::fromStdString(db);
  options.version = QString::fromStdString(std::string(nf::bench::version()));
  if (user_data) options.default_db_dir = userDataDir();
  options.campaign_path = QString::fromStdString(campaign);
  nf::ui::MainWindow window(options);
  window.fitToScreen();
  window.show();

  if (::pipe(signal_pipe.data()) == 0) {
    auto* notifier = new QSocketNotifier(signal_pipe[0], QSocketNotifier::Read, &window);
    QObject::connect(notifier, &QSocketNotifier::activated, &window, [&window] {
      char c = 0;
      if (::read(signal_pipe[0], &c, 1) == 1) window.shutDownForSignal(c);
    });
    struct sigaction action {};
    action.sa_handler = onSignal;
    sigemptyset(&action.sa_mask);
    action.sa_flags = SA_RESTART;
    for (const int s : {SIGTERM, SIGHUP, SIGINT}) sigaction(s, &action, nullptr);
  }

  int exit_code = 0;
  QObject::connect(&window, &nf::ui::MainWindow::campaignEnded, &app, [&](bool completed) {
    if (!screenshot_dir.empty()) {
      for (const QString& f : window.saveScreenshots(QString::fromStdString(screenshot_dir))) {
        std::cout << "wrote " << f.toStdString() << "\n";
      }
    }
    if (quit_when_done) {
      exit_code = completed ? 0 : 1;
      QTimer::singleShot(0, &app, &QApplication::quit);
    }
  });
  if (autostart) {
    QTimer::singleShot(0, &window, [&] {
      if (!window.campaignPanel()->plan()) {
        std::cerr << "nfbench-gui: cannot start: " << window.campaignPanel()->validationMessage().toStdString() << "\n";
        if (quit_when_done) QApplication::exit(2);
        return;
      }
      // The hardware panel's own simulated table and IMU, so their status is live (and in the
      // screenshots); before the campaign, which owns the devices once it runs (Connect waits then).
      if (sim) {
        window.hardwarePanel()->connectButton()->click();
        window.hardwarePanel()->imuConnectButton()->click();
      }
      window.startCampaign();
    });
  }
  const int rc = QApplication::exec();
  return rc != 0 ? rc : exit_code;
}
