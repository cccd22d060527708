// DBC decode speed: frames per second through the reader's per-signal layouts, for each shipped
// DBC, as a DBC-driven IMU source will use them (find the message by id, decode every signal).
// The target is 5 M frames/s on one core.
#include <benchmark/benchmark.h>

#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "nf/hal/can/dbc.h"

namespace {

using namespace nf::hal::can::dbc;

struct Frame {
  std::uint32_t id;
  bool extended;
  std::vector<std::uint8_t> data;
};

// Random payloads for every message of the file, in file order, repeated.
std::vector<Frame> framesOf(const Database& db, std::size_t count) {
  std::mt19937 rng(1);
  std::vector<Frame> frames;
  while (frames.size() < count) {
    for (const Message& m : db.messages()) {
      Frame f{m.id, m.extended, std::vector<std::uint8_t>(m.dlc)};
      for (auto& b : f.data) b = static_cast<std::uint8_t>(rng());
      frames.push_back(std::move(f));
    }
  }
  return frames;
}

void decodeFrames(benchmark::State& state, const char* relative_path) {
  const Database db = loadDbcFile(std::string(NF_SOURCE_DIR) + "/" + relative_path);
  const std::vector<Frame> frames = framesOf(db, 1024);
  std::vector<double> physical(64);
  std::size_t i = 0;
  for (auto _ : state) {
    const Frame& f = frames[i++ % frames.size()];
    const Message* m = db.find(f.id, f.extended);
    benchmark::DoNotOptimize(m->decodeAll(f.data.data(), f.data.size(), physical.data()));
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(std::int64_t(state.iterations()));
}

void BM_DecodeNfbenchImu(benchmark::State& state) {
  decodeFrames(state, "docs/nfbench-imu.dbc");
}
void BM_DecodeJ1939Imu(benchmark::State& state) {
  decodeFrames(state, "examples/imu-profiles/j1939-imu.dbc");
}
void BM_DecodeFloatImu(benchmark::State& state) {
  decodeFrames(state, "examples/imu-profiles/float-imu.dbc");
}
BENCHMARK(BM_DecodeNfbenchImu);
BENCHMARK(BM_DecodeJ1939Imu);
BENCHMARK(BM_DecodeFloatImu);

void BM_EncodeNfbenchImuDataFrame(benchmark::State& state) {
  const Database db = loadDbcFile(std::string(NF_SOURCE_DIR) + "/docs/nfbench-imu.dbc");
  const Message& m = *db.find(0x101, false);
  std::uint8_t data[8] = {};
  double value = 0.0;
  for (auto _ : state) {
    value += 1e-9;
    for (const Signal& s : m.signal_list) s.encode(value, data, sizeof data);
    benchmark::DoNotOptimize(data);
  }
  state.SetItemsProcessed(std::int64_t(state.iterations()));
}
BENCHMARK(BM_EncodeNfbenchImuDataFrame);

void BM_ParseJ1939Imu(benchmark::State& state) {
  const std::string path = std::string(NF_SOURCE_DIR) + "/examples/imu-profiles/j1939-imu.dbc";
  for (auto _ : state) benchmark::DoNotOptimize(loadDbcFile(path));
}
BENCHMARK(BM_ParseJ1939Imu);

}  // namespace
