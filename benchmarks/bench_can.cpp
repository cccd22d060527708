// CAN IMU speed: frame decode / encode / reassembly rates, and simulated seconds per wall second
// for the simulated IMU feeding CanImuSource through real frames on a socketpair at 100 Hz.
#include <benchmark/benchmark.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstdio>
#include <memory>
#include <vector>

#include "nf/hal/can/can_imu_source.h"
#include "nf/hal/can/candump.h"
#include "nf/hal/can/codec.h"
#include "nf/hal/can/sim_imu.h"
#include "nf/hal/sim/sim_world.h"

namespace {

using namespace nf::hal::can;
constexpr double kRate = 100.0;
constexpr double kDeg = 0.017453292519943295;

std::vector<struct can_frame> encodedFrames(std::size_t samples) {
  SampleEncoder enc;
  std::vector<struct can_frame> frames;
  for (std::size_t k = 0; k < samples; ++k) {
    nf::est::ImuSample s;
    s.seq = k;
    s.dtheta = Eigen::Vector3d::Random() * 1e-4;
    s.dv = Eigen::Vector3d::Random() * 0.1;
    for (const auto& f : enc.encode(s)) frames.push_back(f);
  }
  return frames;
}

void BM_CanDecode(benchmark::State& state) {
  const auto frames = encodedFrames(10000);
  DecodedFrame d;
  for (auto _ : state) {
    for (const auto& f : frames) {
      benchmark::DoNotOptimize(decodeFrame(f, d));
      benchmark::DoNotOptimize(d);
    }
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * frames.size()));
  state.counters["frames_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations() * frames.size()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_CanDecode);

void BM_CanAssemble(benchmark::State& state) {
  const auto frames = encodedFrames(10000);
  for (auto _ : state) {
    SampleAssembler a(kRate);
    for (const auto& f : frames) a.push(f, 0.0);
    while (auto s = a.pop()) benchmark::DoNotOptimize(*s);
  }
  state.counters["frames_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations() * frames.size()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_CanAssemble);

void BM_CanEncode(benchmark::State& state) {
  SampleEncoder enc;
  nf::est::ImuSample s;
  s.dtheta = Eigen::Vector3d(1e-5, 2e-5, 3e-5);
  s.dv = Eigen::Vector3d(0.0, 0.0, -0.098);
  for (auto _ : state) {
    ++s.seq;
    benchmark::DoNotOptimize(enc.encode(s));
  }
  state.counters["frames_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations() * kFramesPerSample), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_CanEncode);

/// SimWorld (reference errors, table at 20 deg/s) -> SimImu -> socketpair -> CanImuSource, one
/// simulated minute per iteration. With range(1) = 1 the consumer also reads the table's sync latch
/// every 10 samples (10 Hz of IMU time), as the bench does; in-process, not over Modbus.
/// range(2): 0 SOCK_SEQPACKET (a record per frame; its queue holds only
/// net.unix.max_dgram_qlen = 10 records, so the two threads hand over every ~10 frames),
/// 1 SOCK_STREAM with a 16 KiB send buffer (~1000 frames, 1.7 s of IMU lead).
void BM_SimImuSocketpairPair(benchmark::State& state) {
  const auto samples = static_cast<std::uint64_t>(state.range(0));
  const bool read_table = state.range(1) != 0;
  const bool stream = state.range(2) != 0;
  std::uint64_t delivered = 0;
  for (auto _ : state) {
    nf::hal::sim::SimWorld world(nf::hal::sim::SimWorldConfig::reference(1));
    world.withTable([](nf::hal::sim::TableModel& t) { return t.commandRate(20.0 * kDeg); });
    int fds[2];
    if (socketpair(AF_UNIX, stream ? SOCK_STREAM : SOCK_SEQPACKET, 0, fds) != 0) state.SkipWithError("socketpair");
    if (stream) {
      const int bytes = 16 * 1024;
      setsockopt(fds[0], SOL_SOCKET, SO_SNDBUF, &bytes, sizeof bytes);
    }
    FdFrameIo imu_end(fds[0], "imu"), bench_end(fds[1], "bench");
    SimImuConfig cfg;
    cfg.max_samples = samples;
    SimImu imu(imu_end, SimImu::fromWorld(world), cfg);
    CanImuSource source(bench_end, kRate);
    imu.start();
    nf::est::ImuSample s;
    while (source.read(s, 10.0) == nf::hal::ReadStatus::kSample) {
      ++delivered;
      if (read_table && s.seq % 10 == 0) benchmark::DoNotOptimize(world.syncLatch());
    }
    imu.join();
  }
  state.counters["sim_s_per_wall_s"] =
      benchmark::Counter(static_cast<double>(delivered) / kRate, benchmark::Counter::kIsRate);
  state.counters["frames_per_s"] =
      benchmark::Counter(static_cast<double>(delivered) * 6.01, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_SimImuSocketpairPair)
    ->Args({6000, 0, 0})
    ->Args({6000, 1, 0})
    ->Args({6000, 0, 1})
    ->Args({6000, 1, 1})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

/// Baseline: the world alone produces its samples (what the CAN path adds is the difference).
void BM_SimWorldAlone(benchmark::State& state) {
  const auto samples = static_cast<std::uint64_t>(state.range(0));
  for (auto _ : state) {
    nf::hal::sim::SimWorld world(nf::hal::sim::SimWorldConfig::reference(1));
    world.withTable([](nf::hal::sim::TableModel& t) { return t.commandRate(20.0 * kDeg); });
    for (std::uint64_t k = 0; k < samples; ++k) benchmark::DoNotOptimize(world.nextSample());
  }
  state.counters["sim_s_per_wall_s"] =
      benchmark::Counter(static_cast<double>(state.iterations() * samples) / kRate, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_SimWorldAlone)->Arg(6000)->Unit(benchmark::kMillisecond)->UseRealTime();

/// The source side alone: a recorded minute replayed from a candump log.
void BM_CandumpReplay(benchmark::State& state) {
  const std::string path = "/tmp/nf_bench_can_" + std::to_string(::getpid()) + ".log";
  {
    CandumpSinkIo sink(path);
    const auto frames = encodedFrames(6000);
    double t = 1700000000.0;
    for (const auto& f : frames) {
      sink.setFrameTime(t += 1.0 / 600.0);
      sink.writeFrame(f);
    }
  }
  std::uint64_t delivered = 0;
  for (auto _ : state) {
    CanImuSource source(std::make_unique<CandumpReplayIo>(path), kRate);
    nf::est::ImuSample s;
    while (source.read(s, 0.0) == nf::hal::ReadStatus::kSample) ++delivered;
  }
  std::remove(path.c_str());
  state.counters["sim_s_per_wall_s"] =
      benchmark::Counter(static_cast<double>(delivered) / kRate, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_CandumpReplay)->Unit(benchmark::kMillisecond);

}  // namespace
