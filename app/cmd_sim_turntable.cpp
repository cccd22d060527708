// nfbench sim-turntable: serve the simulated turntable over Modbus TCP (or RTU on a pty) for the
// GUI, mbpoll and other tools. The world's clock is paced to wall time (--speed N: N x wall time)
// by a pacer thread standing in for the IMU emulator, so the table moves in real time.
#include <pthread.h>
#include <signal.h>

#include <atomic>
#include <iostream>
#include <optional>
#include <thread>

#include "cli_common.h"
#include "commands.h"
#include "nf/hal/device_url.h"
#include "nf/hal/modbus/register_profile.h"
#include "nf/hal/modbus/sim_turntable_server.h"
#include "nf/hal/sim/sim_world.h"

namespace nf::app {
namespace {

struct SimTurntableArgs {
  std::string listen = "127.0.0.1:0";
  std::string profile;
  double speed = 1.0;
  bool rtu = false;
  std::uint64_t seed = 1;
};

void run(const SimTurntableArgs& args) {
  requireRange("--speed", args.speed, 1e-3, 1e4);
  const hal::modbus::RegisterProfile profile = args.profile.empty() ? hal::modbus::RegisterProfile::defaults()
                                                                    : hal::modbus::RegisterProfile::load(args.profile);
  const hal::HostPort listen = hal::parseHostPort(args.listen, hal::UrlUse::kListen);
  const std::string& host = listen.host;
  const int port = listen.port;

  // Block the stop signals in every thread (the server and pacer inherit the mask) and take them
  // synchronously below, so shutdown runs in ordinary code, not in a handler.
  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGINT);
  sigaddset(&stop_signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &stop_signals, nullptr);

  hal::sim::SimWorld world(hal::sim::SimWorldConfig::reference(args.seed));
  std::optional<hal::modbus::SimTurntableServer> server;
  if (args.rtu) {
    server.emplace(hal::modbus::SimTurntableServer::RtuTag{}, world, profile);
    std::cout << "listening on " << server->url() << std::endl;
  } else {
    server.emplace(world, profile, host, port);
    std::cout << "listening on " << server->host() << ":" << server->port() << std::endl;
  }

  std::atomic<bool> running{true};
  world.setSpeed(args.speed);
  std::thread pacer([&] {
    while (running) world.nextSample();
  });
  int signal_number = 0;
  sigwait(&stop_signals, &signal_number);
  running = false;
  pacer.join();
  server.reset();
}

}  // namespace

void addSimTurntableCommand(CLI::App& app) {
  auto args = std::make_shared<SimTurntableArgs>();
  CLI::App* cmd = app.add_subcommand(
      "sim-turntable", "Serve the simulated turntable over Modbus TCP (or RTU on a pty) until SIGINT/SIGTERM");
  cmd->add_option("--listen", args->listen, "HOST:PORT to bind (port 0: a free port; the bound one is printed)")
      ->capture_default_str();
  cmd->add_option("--profile", args->profile, "register-map profile JSON (default: docs/turntable-modbus.md's map)");
  cmd->add_option("--speed", args->speed, "virtual time per wall time")->capture_default_str();
  cmd->add_flag("--rtu", args->rtu, "serve Modbus RTU on a new pseudo-terminal instead of TCP (its path is printed)");
  cmd->add_option("--seed", args->seed, "seed of the simulated IMU errors")->capture_default_str();
  cmd->callback([args] { run(*args); });
}

}  // namespace nf::app
