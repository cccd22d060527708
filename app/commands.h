#pragma once
// Each nfbench subcommand registers itself on the CLI11 app. A command reports failure by throwing
// (std::exception); main() prints one line "nfbench <cmd>: error: <what>" and exits 1.
#include <CLI/CLI.hpp>

namespace nf::app {

void addCovarianceCommand(CLI::App& app);
void addBudgetCommand(CLI::App& app);
void addSimulateImuCommand(CLI::App& app);
void addAlignCommand(CLI::App& app);
void addAllanCommand(CLI::App& app);
void addSimTurntableCommand(CLI::App& app);
void addTurntableCommand(CLI::App& app);
void addRunCommand(CLI::App& app);
void addReportCommand(CLI::App& app);
void addReprocessCommand(CLI::App& app);

}  // namespace nf::app
