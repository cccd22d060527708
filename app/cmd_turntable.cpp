// nfbench turntable: jog a turntable from the shell over Modbus (the libmodbus driver, opened by
// the device factory for the jog use).
// It is a jog tool: it leaves the table doing what it was told when it exits (no stop on close,
// watchdog left as the device has it); `nfbench turntable ... stop` stops it. A command that moves
// the table holds the table's lock in the bench's database while it runs (--db; the lock a
// campaign takes, docs/bench.md "Ownership"), so it never drives a table a campaign drives.
#include <chrono>
#include <cmath>
#include <functional>
#include <iomanip>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <thread>

#include <fmt/format.h>

#include "cli_common.h"
#include "commands.h"
#include "nf/bench/build_info.h"
#include "nf/bench/campaign_runner.h"
#include "nf/bench/device_factory.h"
#include "nf/bench/poll_latency.h"
#include "nf/bench/turntable_lock.h"
#include "nf/core/units.h"

namespace nf::app {
namespace {

struct TurntableArgs {
  std::string connect;
  std::string profile;
  std::string db;
  bool no_lock = false;
  int timeout_ms = 1000;
  double value = 0.0;
  bool wait = false;
  double wait_timeout_s = 60.0;
  int count = 200;
  double gap_ms = 20.0;
  double rate_deg_s = 10.0;
  double rotation_s = 600.0;
};

using units::kDegPerRad;
constexpr auto kWaitPoll = std::chrono::milliseconds(50);

bench::TurntableConfig tableConfig(const TurntableArgs& args) {
  if (args.connect.empty()) throw std::runtime_error("--connect URL is required");
  requireRange("--timeout-ms", args.timeout_ms, 1, 60000);
  bench::TurntableConfig config;
  config.kind = bench::TurntableKind::kModbus;
  config.url = args.connect;
  config.profile = args.profile;
  config.response_timeout_ms = args.timeout_ms;
  return config;
}

// The table's lock for a command that moves it, held until the command returns; refused, before
// anything is sent to the table, while another process (a campaign, another jog) holds it.
std::optional<bench::JogLock> lockForJog(const TurntableArgs& args, const char* command) {
  const bench::TurntableConfig config = tableConfig(args);
  if (args.no_lock) return std::nullopt;
  if (args.db.empty()) {
    throw std::runtime_error(std::string(command) +
                             " moves the table: give the bench's database with --db FILE, where a campaign "
                             "driving this table holds its lock, or --no-lock");
  }
  try {
    return std::optional<bench::JogLock>(std::in_place, args.db, config);
  } catch (const bench::OwnedElsewhere& e) {
    throw CommandExit(kExitOwnedElsewhere, std::string("error: ") + e.what());
  }
}

std::unique_ptr<hal::Turntable> open(const TurntableArgs& args) {
  const bench::TurntableConfig config = tableConfig(args);
  std::unique_ptr<hal::Turntable> table;
  inOperatorWords(bench::DeviceRole::kTurntable, "connect", [&] {
    table = bench::openTurntable(config, bench::TurntableUse::kJog);
    table->connect();
  });
  return table;
}

// The subcommand's device errors in operator words ("the turntable refused the move: ...").
template <typename F>
std::function<void()> command(const char* action, F f) {
  return [action, f] { inOperatorWords(bench::DeviceRole::kTurntable, action, f); };
}

void printStatus(const hal::TurntableStatus& s) {
  std::cout << "position_deg,rate_deg_s,status,fault_code,encoder_counts,command_ack\n"
            << std::setprecision(17) << s.position * kDegPerRad << "," << s.rate * kDegPerRad << "," << s.flags << ","
            << static_cast<unsigned>(s.fault) << "," << s.encoder_counts << "," << s.command_ack << "\n";
}

void waitInPosition(hal::Turntable& table, double timeout_s) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  // The first status may still show the previous in_position: wait for an ack-ed, settled move.
  while (true) {
    const hal::TurntableStatus s = table.status();
    if (s.has(hal::status_bit::kFault)) {
      throw OperatorError(bench::alarmSentence(s) + " (turntable fault '" + hal::toString(s.fault) + "' while moving)");
    }
    if (s.has(hal::status_bit::kInPosition) && !s.has(hal::status_bit::kMoving)) {
      printStatus(s);
      return;
    }
    if (std::chrono::steady_clock::now() > end) {
      std::ostringstream m;
      m << "--wait: not in position after " << timeout_s << " s";
      throw std::runtime_error(m.str());
    }
    std::this_thread::sleep_for(kWaitPoll);
  }
}

// The poll round trip the bench would see, and what it costs in heading at a rotation rate
// (docs/bench.md "Timing without a latch"): for a lab deciding whether its table needs a latch.
void latency(const TurntableArgs& args) {
  requireRange("--count", args.count, 2, 100000);
  requireRange("--gap-ms", args.gap_ms, 0.0, 10000.0);
  requireRange("--rate-deg-s", args.rate_deg_s, -360.0, 360.0);
  requireRange("--rotation-s", args.rotation_s, 1.0, 86400.0);
  auto table = open(args);
  const bench::RoundTripSummary rtt =
      bench::summarizeRoundTrips(bench::measureRoundTrips(*table, args.count, args.gap_ms * 1e-3));
  const auto fit_polls = static_cast<std::size_t>(std::floor(args.rotation_s / bench::kSteadyPollGapS)) + 1;
  const bench::LatencyHeadingCost cost = bench::latencyHeadingCost(rtt, args.rate_deg_s * units::kRadPerDeg, fit_polls);
  std::cout << fmt::format(
      "polls {}, round trip median {:.2f} ms, p99 {:.2f} ms, jitter {:.2f} ms (standard deviation), min {:.2f} ms, "
      "max {:.2f} ms, spikes {} (above {:g} x the median)\n",
      rtt.polls, rtt.median_s * 1e3, rtt.p99_s * 1e3, rtt.jitter_s * 1e3, rtt.min_s * 1e3, rtt.max_s * 1e3, rtt.spikes,
      bench::kRoundTripSpikeFactor);
  std::cout << fmt::format(
      "heading at {:g} deg/s without a latch: {:.4f} deg bias with polls on the last sample read, {:.4f} deg per "
      "poll at its round trip's middle, {:.4f} deg with the line fit over a {:g}-s rotation ({} polls)\n",
      args.rate_deg_s, cost.last_sample_rad * kDegPerRad, cost.per_poll_rad * kDegPerRad, cost.fitted_rad * kDegPerRad,
      args.rotation_s, cost.fit_polls);
}

void addConnectionOptions(CLI::App* cmd, TurntableArgs& args) {
  cmd->add_option("--connect", args.connect, "tcp://HOST:PORT or rtu:DEVICE?baud=N&parity=N&unit=1");
  cmd->add_option("--profile", args.profile,
                  "register-map profile JSON (default: " + bench::docRef("docs/turntable-modbus.md") +
                      "'s map; others in " + std::string(bench::registerProfilesDir()) + ")");
  cmd->add_option("--timeout-ms", args.timeout_ms, "connect and response timeout")->capture_default_str();
  CLI::Option* db = cmd->add_option(
      "--db", args.db,
      "the bench's database: move, rate, home and clear hold the table's lock there while they run, and are "
      "refused while a campaign (or another jog) holds it");
  cmd->add_flag("--no-lock", args.no_lock, "move, rate, home and clear without the table's lock (no database)")
      ->excludes(db);
}

}  // namespace

void addTurntableCommand(CLI::App& app) {
  auto args = std::make_shared<TurntableArgs>();
  CLI::App* cmd = app.add_subcommand(
      "turntable", "Jog a turntable over Modbus: status, move, rate, stop, estop, home, clear, latency");
  cmd->require_subcommand(1);
  cmd->fallthrough();
  addConnectionOptions(cmd, *args);
  cmd->footer(
      "A device error is one line: what happened in operator words, then the driver's own message in parentheses "
      "(" +
      bench::docRef("docs/desktop-app.md") +
      " \"Hardware messages\").\nmove, rate, home and clear take the table's lock in --db (exit 6 while a campaign "
      "or another jog holds it: " +
      bench::docRef("docs/bench.md") + " \"Ownership\"); status, stop and estop never wait for it.");

  cmd->add_subcommand("status", "print position_deg,rate_deg_s,status,fault_code,... (CSV, one row)")
      ->callback(command("status read", [args] { printStatus(open(*args)->status()); }));
  CLI::App* move = cmd->add_subcommand("move", "move to an absolute angle [deg], the shorter way round");
  move->add_option("DEG", args->value, "target angle [deg], [0, 360)")->required();
  move->add_flag("--wait", args->wait, "wait until in position, then print the status");
  move->add_option("--wait-timeout", args->wait_timeout_s, "seconds to wait with --wait")->capture_default_str();
  move->callback(command("move", [args] {
    if (!(args->value >= 0.0 && args->value < 360.0)) {
      std::ostringstream m;
      m << "DEG = " << args->value << " is outside [0, 360)";
      throw std::runtime_error(m.str());
    }
    const auto lock = lockForJog(*args, "move");
    auto table = open(*args);
    table->moveTo(args->value * units::kRadPerDeg);
    if (args->wait) waitInPosition(*table, args->wait_timeout_s);
  }));
  CLI::App* rate = cmd->add_subcommand("rate", "run at a signed rate [deg/s] until stopped");
  rate->add_option("DEG_S", args->value, "rate [deg/s]")->required();
  rate->callback(command("run", [args] {
    const auto lock = lockForJog(*args, "rate");
    open(*args)->runAtRate(args->value * units::kRadPerDeg);
  }));
  cmd->add_subcommand("stop", "decelerate to rest")->callback(command("stop", [args] { open(*args)->stop(); }));
  cmd->add_subcommand("estop", "emergency stop (latches until clear)")->callback(command("emergency stop", [args] {
    open(*args)->emergencyStop();
  }));
  cmd->add_subcommand("home", "move to 0 and set the homed flag")->callback(command("home", [args] {
    const auto lock = lockForJog(*args, "home");
    open(*args)->home();
  }));
  CLI::App* lat = cmd->add_subcommand(
      "latency", "time the status poll's round trip (median, p99, jitter, spikes) and its cost in heading");
  lat->add_option("--count", args->count, "status polls to time")->capture_default_str();
  lat->add_option("--gap-ms", args->gap_ms, "pause between polls [ms]")->capture_default_str();
  lat->add_option("--rate-deg-s", args->rate_deg_s, "rotation rate to cost the timing at [deg/s]")
      ->capture_default_str();
  lat->add_option("--rotation-s", args->rotation_s,
                  "steady rotation the line fit spans [s] (polled every " +
                      std::to_string(static_cast<int>(bench::kSteadyPollGapS)) + " s)")
      ->capture_default_str();
  lat->callback(command("status read", [args] { latency(*args); }));
  cmd->add_subcommand("clear", "clear a latched fault or e-stop (the table must be at rest)")
      ->callback(command("clear fault", [args] {
        const auto lock = lockForJog(*args, "clear");
        open(*args)->clearFault();
      }));
}

}  // namespace nf::app
