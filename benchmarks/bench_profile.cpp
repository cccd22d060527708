// Decoding through an IMU profile (docs/imu-profiles.md): frames per second through
// ProfileDecoder, from frames the profile's encoder made, for each shipped profile, with the
// native codec's SampleAssembler on the native stream beside it. The target is 5 M frames/s on
// one core.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "nf/hal/can/codec.h"
#include "nf/hal/can/imu_profile.h"
#include "nf/hal/can/profile_codec.h"

namespace {

using namespace nf::hal::can;

// A few seconds of samples of a slowly turning IMU, encoded through the profile.
std::vector<struct canfd_frame> streamOf(const ImuProfile& p, std::size_t samples) {
  ProfileEncoder enc(p);
  std::vector<struct canfd_frame> frames;
  std::array<struct canfd_frame, kMaxProfileMessages> buf;
  const double dt = 1.0 / p.sample_rate_hz;
  for (std::size_t k = 0; k < samples; ++k) {
    nf::est::ImuSample s;
    s.seq = k;
    s.dt = dt;
    s.t = static_cast<double>(k + 1) * dt;
    s.dtheta = Eigen::Vector3d(1e-4 * std::sin(0.01 * k), 2e-5, 0.35 * dt);
    s.dv = Eigen::Vector3d(0.01 * dt, -0.02 * dt, 9.79 * dt);
    const std::size_t n = enc.encode(s, {}, buf.data());
    frames.insert(frames.end(), buf.begin(), buf.begin() + static_cast<std::ptrdiff_t>(n));
  }
  return frames;
}

void decodeProfile(benchmark::State& state, const char* name) {
  const ImuProfile p = loadImuProfile(std::string(NF_SOURCE_DIR) + "/examples/imu-profiles/" + name);
  const std::vector<struct canfd_frame> frames = streamOf(p, 4096);
  ProfileDecoder dec(p);
  std::size_t i = 0;
  for (auto _ : state) {
    dec.pushFd(frames[i], 0.0);
    if (++i == frames.size()) i = 0;  // the counter wraps back: counted, not delivered
    while (auto s = dec.pop()) benchmark::DoNotOptimize(s->dtheta);
  }
  state.SetItemsProcessed(std::int64_t(state.iterations()));
}

void profileNfbenchNative(benchmark::State& state) {
  decodeProfile(state, "nfbench-native.json");
}
void profileJ1939(benchmark::State& state) {
  decodeProfile(state, "j1939-imu.json");
}
void profileFloat(benchmark::State& state) {
  decodeProfile(state, "float-imu.json");
}

void nativeAssembler(benchmark::State& state) {
  SampleEncoder enc;
  std::vector<struct can_frame> frames;
  for (std::uint64_t k = 0; k < 4096; ++k) {
    nf::est::ImuSample s;
    s.seq = k;
    s.dt = 0.01;
    s.dtheta = Eigen::Vector3d(1e-6, 2e-7, 3.5e-3);
    s.dv = Eigen::Vector3d(1e-4, -2e-4, 0.0979);
    const auto f = enc.encode(s);
    frames.insert(frames.end(), f.begin(), f.end());
  }
  SampleAssembler dec(100.0);
  std::size_t i = 0;
  for (auto _ : state) {
    dec.push(frames[i], 0.0);
    if (++i == frames.size()) i = 0;
    while (auto s = dec.pop()) benchmark::DoNotOptimize(s->dtheta);
  }
  state.SetItemsProcessed(std::int64_t(state.iterations()));
}

BENCHMARK(profileNfbenchNative);
BENCHMARK(profileJ1939);
BENCHMARK(profileFloat);
BENCHMARK(nativeAssembler);

}  // namespace
