#pragma once
// A turntable's status-poll round trips and what they cost in heading without a latch
// (docs/bench.md "Timing without a latch"): the figures of a trial's timing record, of
// `nfbench turntable latency` and of the Hardware tab's Latency button.
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "nf/hal/turntable.h"

namespace nf::bench {

/// A round trip this many times the median is a spike (a retransmission, a scheduling stall).
constexpr double kRoundTripSpikeFactor = 3.0;
/// The bench polls the table this often during steady rotation [s] (or every quarter turn, when
/// that is sooner).
constexpr double kSteadyPollGapS = 2.0;

struct RoundTripSummary {
  std::size_t polls = 0;
  double median_s = 0.0;
  double p99_s = 0.0;
  double jitter_s = 0.0;     ///< standard deviation of the round trip
  std::uint64_t spikes = 0;  ///< round trips above kRoundTripSpikeFactor × the median
  double min_s = 0.0;
  double max_s = 0.0;
};

/// The q-quantile (nearest rank) of `v`; 0 for an empty set.
double roundTripQuantile(std::vector<double> v, double q);
RoundTripSummary summarizeRoundTrips(const std::vector<double>& rtt_s);

/// What such round trips cost in heading at rate ω [rad, 1σ or bias], per way of putting a poll
/// on IMU time.
struct LatencyHeadingCost {
  /// A poll put on the last sample read (no host times): late by about the request leg, taken as
  /// half the median round trip; a bias of ω × that.
  double last_sample_rad = 0.0;
  /// A poll at its round trip's middle: off by half its legs' difference, ω·σ_rtt/2 for
  /// independent legs.
  double per_poll_rad = 0.0;
  /// The line fit over `fit_polls` evenly spaced polls, at the newest:
  /// per_poll·√((4n − 2)/(n(n + 1))), about 2·per_poll/√n.
  double fitted_rad = 0.0;
  std::size_t fit_polls = 0;
};
LatencyHeadingCost latencyHeadingCost(const RoundTripSummary& rtt, double rate_rad_s, std::size_t fit_polls);

/// Polls `table` `count` times, `gap_s` apart, timing each status read on the monotonic clock.
/// Stops early (with what it has) when `stop` is set. Device errors propagate (hal::HalError).
std::vector<double> measureRoundTrips(hal::Turntable& table, int count, double gap_s,
                                      const std::atomic<bool>* stop = nullptr);

}  // namespace nf::bench
