// nfbench sim-turntable: serve the simulated turntable over Modbus TCP (or RTU on a pty) for the
// GUI, mbpoll and other tools. The world's clock is paced to wall time (--speed N: N x wall time)
// by a pacer thread standing in for the IMU emulator, so the table moves in real time.
#include <pthread.h>
#include <signal.h>  // NOLINT(modernize-deprecated-headers): sigaction and pthread_sigmask are POSIX <signal.h>

#include <iostream>

#include "cli_common.h"
#include "commands.h"
#include "nf/bench/build_info.h"
#include "nf/bench/device_factory.h"
#include "nf/bench/plan_file.h"
#include "nf/hal/device_url.h"

namespace nf::app {
namespace {

struct SimTurntableArgs {
  std::string listen = "127.0.0.1:0";
  std::string profile;
  double speed = 1.0;
  bool rtu = false;
  std::uint64_t seed = 1;
  std::string plan;  // devices.simulation's timing (and seed) from a campaign plan
};

void run(const SimTurntableArgs& args) {
  requireRange("--speed", args.speed, 1e-3, 1e4);
  bench::TurntableConfig table;
  table.profile = args.profile;
  // The profile's own watchdog: only a campaign's trial writes the plan's.
  const auto profile = bench::loadRegisterProfile(table, bench::TurntableUse::kJog);
  const hal::HostPort listen = hal::parseHostPort(args.listen, hal::UrlUse::kListen);

  // Block the stop signals in every thread (the server and pacer inherit the mask) and take them
  // synchronously below, so shutdown runs in ordinary code, not in a handler.
  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGINT);
  sigaddset(&stop_signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &stop_signals, nullptr);

  // The turntable alone: the rig's pacer thread stands in for the IMU emulator and advances the
  // world's clock at --speed.
  bench::SimulatedRigConfig rig;
  rig.seed = args.seed;
  rig.speed = args.speed;
  rig.listen_host = listen.host;
  rig.listen_port = listen.port;
  rig.rtu = args.rtu;
  rig.register_profile = profile;
  rig.imu = false;
  if (!args.plan.empty()) {
    // The lab's timing as a campaign would simulate it (docs/campaign-plan.md "Timing"): the
    // round trips are held on the wall, so `nfbench turntable latency` measures them.
    const bench::PlanFile plan = bench::readPlanFile(args.plan);
    rig.timing = bench::simulatedTiming(plan.plan.devices.simulation.timing);
    rig.seed = plan.plan.devices.simulation.seed;
  }
  bench::SimulatedRig simulated(rig);
  if (args.rtu) {
    std::cout << "listening on " << simulated.serverUrl() << std::endl;
  } else {
    std::cout << "listening on " << simulated.serverHost() << ":" << simulated.serverPort() << std::endl;
  }
  int signal_number = 0;
  sigwait(&stop_signals, &signal_number);
}

}  // namespace

void addSimTurntableCommand(CLI::App& app) {
  auto args = std::make_shared<SimTurntableArgs>();
  CLI::App* cmd = app.add_subcommand(
      "sim-turntable", "Serve the simulated turntable over Modbus TCP (or RTU on a pty) until SIGINT/SIGTERM");
  cmd->add_option("--listen", args->listen, "HOST:PORT to bind (port 0: a free port; the bound one is printed)")
      ->capture_default_str();
  cmd->add_option("--profile", args->profile,
                  "register-map profile JSON (default: " + bench::docRef("docs/turntable-modbus.md") +
                      "'s map; others in " + std::string(bench::registerProfilesDir()) + ")");
  cmd->add_option("--speed", args->speed, "virtual time per wall time")->capture_default_str();
  cmd->add_flag("--rtu", args->rtu, "serve Modbus RTU on a new pseudo-terminal instead of TCP (its path is printed)");
  cmd->add_option("--seed", args->seed, "seed of the simulated IMU errors")->capture_default_str();
  cmd->add_option("--plan", args->plan,
                  "campaign plan whose devices.simulation (seed, timing: latency, jitter, spikes, no latch) the "
                  "server simulates");
  cmd->callback([args] { run(*args); });
}

}  // namespace nf::app
