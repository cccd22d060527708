#pragma once
// Each nfbench subcommand registers itself on the CLI11 app. A command reports failure by throwing
// (std::exception); main() prints one line "nfbench <cmd>: error: <what>" and exits 1.
#include <CLI/CLI.hpp>
#include <stdexcept>
#include <string>

namespace nf::app {

/// A command's outcome with its own exit code (nfbench run: docs/bench.md "Exit codes"); main()
/// prints the message as the one error line when it is not empty.
class CommandExit : public std::runtime_error {
 public:
  CommandExit(int code, const std::string& message) : std::runtime_error(message), code_(code) {}
  int code() const noexcept { return code_; }

 private:
  int code_;
};

/// The exit code of a command refused because a campaign or device is owned by another live
/// process (its lock in the database): nfbench run, and nfbench turntable's jog.
inline constexpr int kExitOwnedElsewhere = 6;

void addCovarianceCommand(CLI::App& app);
void addBudgetCommand(CLI::App& app);
void addSimulateImuCommand(CLI::App& app);
void addAlignCommand(CLI::App& app);
void addAllanCommand(CLI::App& app);
void addDesignCommand(CLI::App& app);
void addSimTurntableCommand(CLI::App& app);
void addTurntableCommand(CLI::App& app);
void addImuCommand(CLI::App& app);
void addRunCommand(CLI::App& app);
void addReportCommand(CLI::App& app);
void addPublishCommand(CLI::App& app);
void addReprocessCommand(CLI::App& app);
void addDbCommand(CLI::App& app);

}  // namespace nf::app
