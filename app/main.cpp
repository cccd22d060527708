// nfbench: the headless command-line front end. Thin: option parsing and output only.
#include <exception>
#include <iostream>

#include "commands.h"
#include "nf/bench/lab_link_pg.h"

// Only the commands' set-up can throw outside the try below: a duplicate option is a programming
// error, and std::terminate names it.
int main(int argc, char** argv) {  // NOLINT(bugprone-exception-escape)
  // Before any plan is read: the plan's publish_to is checked, and published to, through it.
  nf::bench::setLabLink(nf::bench::postgresLabLink());
  CLI::App app{"nfbench: hardware-in-the-loop test bench for IMU north-finding"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string(NF_VERSION));
  nf::app::addRunCommand(app);
  nf::app::addReportCommand(app);
  nf::app::addPublishCommand(app);
  nf::app::addReprocessCommand(app);
  nf::app::addDbCommand(app);
  nf::app::addCovarianceCommand(app);
  nf::app::addBudgetCommand(app);
  nf::app::addSimulateImuCommand(app);
  nf::app::addAlignCommand(app);
  nf::app::addAllanCommand(app);
  nf::app::addDesignCommand(app);
  nf::app::addSimTurntableCommand(app);
  nf::app::addTurntableCommand(app);
  nf::app::addImuCommand(app);
  std::string names;
  bool known = false;
  for (const CLI::App* sub : app.get_subcommands({})) {
    names += (names.empty() ? "" : ", ") + sub->get_name();
    known |= argc > 1 && sub->get_name() == argv[1];
  }
  if (argc > 1 && argv[1][0] != '-' && !known) {
    std::cerr << "nfbench: error: unknown command '" << argv[1] << "' (commands: " << names << ")\n";
    return 2;
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    // One line, like every other nfbench error (CLI11's own exit() adds a second "Run with
    // --help" line); usage errors exit 2.
    std::cerr << "nfbench: error: " << e.what() << " (see --help)\n";
    return 2;
  } catch (const nf::app::CommandExit& e) {
    std::string command = app.get_subcommands().empty() ? "" : " " + app.get_subcommands().front()->get_name();
    if (*e.what() != '\0') std::cerr << "nfbench" << command << ": " << e.what() << "\n";
    return e.code();
  } catch (const std::exception& e) {
    std::string command = app.get_subcommands().empty() ? "" : " " + app.get_subcommands().front()->get_name();
    std::cerr << "nfbench" << command << ": error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
