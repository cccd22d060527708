#include "nf/bench/poll_latency.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <thread>

namespace nf::bench {

double roundTripQuantile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  const auto k = static_cast<std::size_t>(
      std::min<double>(static_cast<double>(v.size() - 1), std::floor(q * static_cast<double>(v.size() - 1) + 0.5)));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

RoundTripSummary summarizeRoundTrips(const std::vector<double>& rtt_s) {
  RoundTripSummary r;
  r.polls = rtt_s.size();
  if (rtt_s.empty()) return r;
  r.median_s = roundTripQuantile(rtt_s, 0.5);
  r.p99_s = roundTripQuantile(rtt_s, 0.99);
  const auto [lo, hi] = std::minmax_element(rtt_s.begin(), rtt_s.end());
  r.min_s = *lo;
  r.max_s = *hi;
  if (rtt_s.size() >= 2) {
    double mean = 0.0;
    for (double v : rtt_s) mean += v;
    mean /= static_cast<double>(rtt_s.size());
    double ss = 0.0;
    for (double v : rtt_s) ss += (v - mean) * (v - mean);
    r.jitter_s = std::sqrt(ss / static_cast<double>(rtt_s.size() - 1));
  }
  if (r.median_s > 0.0) {
    for (double v : rtt_s) r.spikes += v > kRoundTripSpikeFactor * r.median_s;
  }
  return r;
}

LatencyHeadingCost latencyHeadingCost(const RoundTripSummary& rtt, double rate_rad_s, std::size_t fit_polls) {
  LatencyHeadingCost c;
  const double rate = std::abs(rate_rad_s);
  c.last_sample_rad = rate * 0.5 * rtt.median_s;
  c.per_poll_rad = rate * 0.5 * rtt.jitter_s;
  c.fit_polls = fit_polls;
  if (fit_polls >= 3) {
    const auto n = static_cast<double>(fit_polls);
    c.fitted_rad = c.per_poll_rad * std::sqrt((4.0 * n - 2.0) / (n * (n + 1.0)));
  } else {
    c.fitted_rad = c.per_poll_rad;
  }
  return c;
}

std::vector<double> measureRoundTrips(hal::Turntable& table, int count, double gap_s, const std::atomic<bool>* stop) {
  std::vector<double> rtt;
  rtt.reserve(static_cast<std::size_t>(std::max(0, count)));
  using Clock = std::chrono::steady_clock;
  for (int k = 0; k < count; ++k) {
    if (stop && stop->load(std::memory_order_relaxed)) break;
    const Clock::time_point t0 = Clock::now();
    (void)table.status();
    const Clock::time_point t1 = Clock::now();
    rtt.push_back(std::chrono::duration<double>(t1 - t0).count());
    if (gap_s > 0.0 && k + 1 < count) std::this_thread::sleep_for(std::chrono::duration<double>(gap_s));
  }
  return rtt;
}

}  // namespace nf::bench
