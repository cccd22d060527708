#include "trial_timing.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace nf::bench::trial_detail {
namespace {

// A round trip this many times the median is a spike (a retransmission, a scheduling stall).
constexpr double kSpikeFactor = 3.0;

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  const auto k = static_cast<std::size_t>(std::min<double>(v.size() - 1, std::floor(q * (v.size() - 1) + 0.5)));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

}  // namespace

std::optional<std::string> TrialTiming::addSample(const est::ImuSample& s) {
  return clock_.add(s.seq, s.host_t);
}

double TrialTiming::placePoll(double t0, double t1) const {
  // Without the controller's own time stamp the best estimate of when it sampled its encoder is
  // the middle of the round trip: exact when the two legs take equally long, off by half their
  // difference otherwise (an RTU reply longer than its request; docs/bench.md).
  return std::max(0.0, clock_.seqAt(0.5 * (t0 + t1)));
}

void TrialTiming::addPoll(double t0, double t1, const std::string& method, double angle, bool steady_rotation,
                          std::uint64_t last_read_seq) {
  // The latch wins where a poll had it; a trial that placed any poll is "timed", and one that put
  // any on the last sample read says so.
  if (method == "last-sample" || (method == "timed" && method_ == "latch")) method_ = method;
  if (method.empty()) return;
  if (!(std::isfinite(t0) && std::isfinite(t1))) return;
  rtt_s_.push_back(t1 - t0);
  if (steady_rotation) {
    steady_t_.push_back(0.5 * (t0 + t1));
    steady_angle_.push_back(angle);
  }
  // The bias that matters is the steady rotation's (the alignment's); a spin-up's dense polls
  // queue behind each other and would overstate it.
  if (method == "last-sample" && clock_.ready() && steady_rotation) {
    last_sample_delay_sum_ += 0.5 * (t0 + t1) - clock_.hostTimeOf(static_cast<double>(last_read_seq));
    ++last_sample_polls_;
  }
}

TimingRecord TrialTiming::record(double rotation_rate) const {
  TimingRecord r;
  r.method = method_;
  r.polls = rtt_s_.size();
  r.poll_rtt_median_s = quantile(rtt_s_, 0.5);
  r.poll_rtt_p99_s = quantile(rtt_s_, 0.99);
  if (rtt_s_.size() >= 2) {
    double mean = 0.0;
    for (double v : rtt_s_) mean += v;
    mean /= static_cast<double>(rtt_s_.size());
    double ss = 0.0;
    for (double v : rtt_s_) ss += (v - mean) * (v - mean);
    r.poll_rtt_jitter_s = std::sqrt(ss / static_cast<double>(rtt_s_.size() - 1));
  }
  for (double v : rtt_s_) r.poll_spikes += v > kSpikeFactor * r.poll_rtt_median_s && r.poll_rtt_median_s > 0.0;
  r.imu_clock_rate_error = clock_.ready() ? clock_.rateError() : std::numeric_limits<double>::quiet_NaN();
  r.imu_clock_resyncs = clock_.resyncs();
  const std::size_t n = steady_t_.size();
  if (n >= 3) {
    double mt = 0.0, ma = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      mt += steady_t_[i];
      ma += steady_angle_[i];
    }
    mt /= static_cast<double>(n);
    ma /= static_cast<double>(n);
    double stt = 0.0, sta = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      stt += (steady_t_[i] - mt) * (steady_t_[i] - mt);
      sta += (steady_t_[i] - mt) * (steady_angle_[i] - ma);
    }
    const double slope = stt > 0.0 ? sta / stt : 0.0;
    double ss = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      const double e = steady_angle_[i] - ma - slope * (steady_t_[i] - mt);
      ss += e * e;
    }
    r.angle_residual_rad = std::sqrt(ss / static_cast<double>(n - 2));
  }
  const double rate = std::abs(rotation_rate);
  if (method_ == "timed") {
    r.heading_cost_rad = rate * 0.5 * r.poll_rtt_jitter_s;
  } else if (method_ == "last-sample") {
    const double delay = last_sample_polls_ > 0 ? last_sample_delay_sum_ / static_cast<double>(last_sample_polls_)
                                                : 0.5 * r.poll_rtt_median_s;
    r.heading_cost_rad = rate * std::abs(delay);
  }
  return r;
}

}  // namespace nf::bench::trial_detail
