// Modbus status-poll round trip through the driver against the simulated turntable server:
// one status() = one "read input registers" of the whole status block (13 registers in the
// default map) and its decoding. Loopback TCP and RTU over a pty; median and p99 as counters.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <memory>
#include <vector>

#include "nf/hal/modbus/modbus_turntable.h"
#include "nf/hal/modbus/sim_turntable_server.h"
#include "nf/hal/sim/sim_world.h"

namespace {

using nf::hal::modbus::ModbusTurntable;
using nf::hal::modbus::RegisterProfile;
using nf::hal::modbus::SimTurntableServer;

void pollLoop(benchmark::State& state, SimTurntableServer& server) {
  ModbusTurntable table(server.url(), RegisterProfile::defaults(), {});
  table.connect();
  std::vector<double> us;
  us.reserve(100000);
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    benchmark::DoNotOptimize(table.status());
    const std::chrono::duration<double> dt = std::chrono::steady_clock::now() - t0;
    state.SetIterationTime(dt.count());
    us.push_back(dt.count() * 1e6);
  }
  std::sort(us.begin(), us.end());
  if (!us.empty()) {
    state.counters["median_us"] = us[us.size() / 2];
    state.counters["p99_us"] = us[std::min(us.size() - 1, us.size() * 99 / 100)];
    state.counters["max_us"] = us.back();
  }
}

void BM_StatusPollTcp(benchmark::State& state) {
  nf::hal::sim::SimWorld world(nf::hal::sim::SimWorldConfig{});
  SimTurntableServer server(world);
  pollLoop(state, server);
}
BENCHMARK(BM_StatusPollTcp)->UseManualTime()->Unit(benchmark::kMicrosecond)->MinTime(2.0);

void BM_StatusPollRtuPty(benchmark::State& state) {
  nf::hal::sim::SimWorld world(nf::hal::sim::SimWorldConfig{});
  SimTurntableServer server(SimTurntableServer::RtuTag{}, world);
  pollLoop(state, server);
}
BENCHMARK(BM_StatusPollRtuPty)->UseManualTime()->Unit(benchmark::kMicrosecond)->MinTime(2.0);

}  // namespace
