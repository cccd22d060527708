// nfbench: the headless command-line front end. Thin: option parsing and output only.
#include <exception>
#include <iostream>

#include "commands.h"

int main(int argc, char** argv) {
  CLI::App app{"nfbench: hardware-in-the-loop test bench for IMU north-finding"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string(NF_VERSION));
  nf::app::addCovarianceCommand(app);
  nf::app::addBudgetCommand(app);
  nf::app::addSimulateImuCommand(app);
  nf::app::addAlignCommand(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const std::exception& e) {
    std::string command = app.get_subcommands().empty() ? "" : " " + app.get_subcommands().front()->get_name();
    std::cerr << "nfbench" << command << ": error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
