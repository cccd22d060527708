#pragma once
// The timing of a real lab, for the simulated world (docs/bench.md "Timing without a latch"): a
// controller that may have no latch registers, Modbus round trips with their request and response
// legs, the IMU's oscillator off the host's clock, and CAN frames that reach the process late and
// in bursts. All of it is drawn from counter-based hashes of the world's seed (the n-th poll, the
// k-th sample), so a run at speed max gives the same timing whatever the threads do.
//
// Time bases: the world's true time is the host's monotonic clock (a perfect host clock is the
// reference; only the IMU's rate against it matters). The IMU's sample counter runs on its own
// oscillator, (1 + ε(τ)) × nominal, ε(τ) = offset_ppm·1e-6 + drift_ppm_h·1e-6·τ/3600.
//
// A value header of nf::hal, not of hal/sim/: the plan and the device factory's callers hold it
// without seeing the simulator.
#include <cstddef>
#include <cstdint>
#include <string>

namespace nf::hal::sim {

struct ModbusLegTiming {
  double mean_s = 0.0;    ///< mean one-way time of the leg [s]
  double jitter_s = 0.0;  ///< standard deviation around it [s] (a leg is never shorter than 0)
};

struct SimTimingConfig {
  /// The controller latches its encoder on the IMU's sync pulse (latch registers served). False:
  /// the registers are not in the map, as on most drives and PLC-built tables.
  bool latch = true;
  ModbusLegTiming request;         ///< host → controller: the position is sampled when it arrives
  ModbusLegTiming response;        ///< controller → host
  double spike_probability = 0.0;  ///< per request, [0, 1]
  double spike_s = 0.0;            ///< added to one leg (either, at random) of a spiking request [s]
  /// Modbus RTU line: each leg also carries its frame's bytes at this rate (11 bits a character,
  /// 8E1, and the 3.5-character silence that ends an RTU frame). 0: TCP, no serialisation.
  int rtu_baud = 0;
  double imu_clock_offset_ppm = 0.0;   ///< the IMU oscillator's frequency error at τ = 0
  double imu_clock_drift_ppm_h = 0.0;  ///< its change per hour of true time
  double can_latency_s = 0.0;          ///< fixed delay from a sample's end to its receive time [s]
  double can_jitter_s = 0.0;           ///< mean of an exponential extra delay [s]
  /// Bursts: every burst_period_s the host's reader is held off for burst_samples sample periods
  /// (the scheduler ran something else) and then receives their frames at once. 0: no bursts.
  double burst_period_s = 0.0;
  std::size_t burst_samples = 0;

  /// Anything but the ideal lab: the world runs the timed model (else it keeps its old behaviour,
  /// bit for bit: the position at the lockstep point, receive time = sample time).
  bool enabled() const;
  /// Throws std::invalid_argument with the offending member's name and what is allowed: a
  /// latency model that cannot occur (a negative mean, a jitter above `poll_period_s`, a clock
  /// error beyond ±1000 ppm, ...).
  void validate(double poll_period_s) const;
};

/// Seconds a character takes on an RTU line at `baud` (11 bits: start, 8 data, parity, stop).
double rtuCharacterTime(int baud);

/// Deterministic draws keyed by (seed, stream, index): the same triple gives the same number.
double hashUniform(std::uint64_t seed, std::uint64_t stream, std::uint64_t index);  ///< in (0, 1)
double hashNormal(std::uint64_t seed, std::uint64_t stream, std::uint64_t index);   ///< N(0, 1)

}  // namespace nf::hal::sim
