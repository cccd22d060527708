#include "nf/hal/sim_timing.h"

#include <cmath>
#include <stdexcept>

#include "nf/core/units.h"

namespace nf::hal::sim {
namespace {

// Modbus RTU characters are 11 bits (start, 8 data, parity or a second stop bit, stop): the
// Modbus over serial line specification V1.02 §2.5.1.
constexpr double kRtuBitsPerCharacter = 11.0;
// The IMU's clock is a crystal: beyond ±1000 ppm it is broken, not drifting.
constexpr double kClockErrorLimitPpm = 1000.0;
// How far ahead of its reader the world produces at speed max is bounded (the lockstep window);
// a delay longer than this would ask for a position the world has not made yet.
constexpr double kDelayLimitS = 0.25;

std::uint64_t mix(std::uint64_t z) {
  // splitmix64's finaliser: a bijection that spreads every input bit over the output.
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

void require(bool ok, const std::string& field, const std::string& rule) {
  if (!ok) throw std::invalid_argument(field + ": " + rule);
}

}  // namespace

bool SimTimingConfig::enabled() const {
  return !latch || request.mean_s != 0.0 || request.jitter_s != 0.0 || response.mean_s != 0.0 ||
         response.jitter_s != 0.0 || spike_probability != 0.0 || rtu_baud != 0 || imu_clock_offset_ppm != 0.0 ||
         imu_clock_drift_ppm_h != 0.0 || can_latency_s != 0.0 || can_jitter_s != 0.0 || burst_samples != 0;
}

void SimTimingConfig::validate(double poll_period_s) const {
  const auto leg = [&](const ModbusLegTiming& l, const std::string& name) {
    require(std::isfinite(l.mean_s) && l.mean_s >= 0.0, name + "_mean", "must be >= 0 (a latency cannot be negative)");
    require(l.mean_s <= kDelayLimitS, name + "_mean", "must be at most 250 ms (the simulated world's lead)");
    require(std::isfinite(l.jitter_s) && l.jitter_s >= 0.0, name + "_jitter", "must be >= 0");
    require(l.jitter_s < poll_period_s, name + "_jitter",
            "must be below the poll period " + std::to_string(poll_period_s * 1e3) + " ms");
  };
  leg(request, "request");
  leg(response, "response");
  require(spike_probability >= 0.0 && spike_probability <= 1.0, "spike_probability", "must be in [0, 1]");
  require(std::isfinite(spike_s) && spike_s >= 0.0 && spike_s <= kDelayLimitS, "spike", "must be in [0, 250] ms");
  require(rtu_baud == 0 || (rtu_baud >= 1200 && rtu_baud <= 1000000), "rtu_baud",
          "must be 0 (TCP) or a line rate in [1200, 1000000]");
  require(std::isfinite(imu_clock_offset_ppm) && std::abs(imu_clock_offset_ppm) <= kClockErrorLimitPpm,
          "imu_clock_offset", "must be within ±1000 ppm");
  require(std::isfinite(imu_clock_drift_ppm_h) && std::abs(imu_clock_drift_ppm_h) <= kClockErrorLimitPpm,
          "imu_clock_drift", "must be within ±1000 ppm/h");
  require(std::isfinite(can_latency_s) && can_latency_s >= 0.0 && can_latency_s <= kDelayLimitS, "can_latency",
          "must be in [0, 250] ms");
  require(std::isfinite(can_jitter_s) && can_jitter_s >= 0.0 && can_jitter_s < poll_period_s, "can_jitter",
          "must be >= 0 and below the poll period " + std::to_string(poll_period_s * 1e3) + " ms");
  require(std::isfinite(burst_period_s) && burst_period_s >= 0.0, "burst_period", "must be >= 0");
  require((burst_samples == 0) == (burst_period_s == 0.0), "burst_samples",
          "bursts need both burst_period_s > 0 and burst_samples > 0");
}

double rtuCharacterTime(int baud) {
  return kRtuBitsPerCharacter / static_cast<double>(baud);
}

double hashUniform(std::uint64_t seed, std::uint64_t stream, std::uint64_t index) {
  const std::uint64_t z = mix(mix(seed ^ (0x9e3779b97f4a7c15ULL * (stream + 1))) + index);
  // 53 bits, shifted half a step off 0 so that log(u) is always finite.
  return (static_cast<double>(z >> 11) + 0.5) * 0x1.0p-53;
}

double hashNormal(std::uint64_t seed, std::uint64_t stream, std::uint64_t index) {
  // Box-Muller on two draws of the same index, from streams no caller of hashUniform uses.
  constexpr std::uint64_t kFirst = 1ULL << 62;
  constexpr std::uint64_t kSecond = 1ULL << 63;
  const double u1 = hashUniform(seed, stream | kFirst, index);
  const double u2 = hashUniform(seed, stream | kSecond, index);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(units::kTwoPi * u2);
}

}  // namespace nf::hal::sim
