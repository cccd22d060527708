#pragma once
// Shared by the Modbus tests: a simulated world with its turntable server on an ephemeral
// loopback port, a driver configured for fast failure, and a deterministic clock (the test thread
// advances the world; nothing else does).
#include <chrono>
#include <cmath>
#include <memory>
#include <string>
#include <thread>

#include "nf/hal/modbus/modbus_turntable.h"
#include "nf/hal/modbus/sim_turntable_server.h"
#include "nf/hal/sim/sim_world.h"

namespace nf::hal::modbus::testing {

inline constexpr double kPi = 3.14159265358979323846;
inline double rad(double deg) {
  return deg * kPi / 180.0;
}
inline double deg(double rad) {
  return rad * 180.0 / kPi;
}

inline sim::SimWorldConfig worldConfig() {
  sim::SimWorldConfig c;  // error-free IMU: these tests are about the table and the protocol
  c.sample_rate = 100.0;
  c.seed = 42;
  return c;
}

inline ModbusTurntableOptions fastOptions() {
  ModbusTurntableOptions o;
  o.connect_timeout = std::chrono::milliseconds(500);
  o.response_timeout = std::chrono::milliseconds(300);
  o.reconnect_initial_backoff = std::chrono::milliseconds(5);
  o.reconnect_max_backoff = std::chrono::milliseconds(20);
  o.reconnect_attempts = 2;
  return o;
}

inline std::string profilePath(const std::string& name) {
  return std::string(NF_MODBUS_PROFILE_DIR) + "/" + name;
}

struct SimBench {
  explicit SimBench(const RegisterProfile& p = RegisterProfile::defaults())
      : profile(p), world(worldConfig()), server(world, p) {}
  std::unique_ptr<ModbusTurntable> driver(ModbusTurntableOptions o = fastOptions()) {
    auto d = std::make_unique<ModbusTurntable>(server.url(), profile, o);
    d->connect();
    return d;
  }
  /// Advance the virtual clock by `seconds` (whole IMU samples).
  void advance(double seconds) {
    const long n = std::lround(seconds * world.config().sample_rate);
    for (long i = 0; i < n; ++i) world.nextSample();
  }
  RegisterProfile profile;
  sim::SimWorld world;
  SimTurntableServer server;
};

/// Polls `done` (no timing asserted: a bound only, so a hung test fails instead of hanging).
template <typename Fn>
bool waitFor(Fn&& done, std::chrono::milliseconds bound = std::chrono::milliseconds(5000)) {
  const auto end = std::chrono::steady_clock::now() + bound;
  while (std::chrono::steady_clock::now() < end) {
    if (done()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return done();
}

}  // namespace nf::hal::modbus::testing
