#include "trial_timing.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "nf/bench/poll_latency.h"
#include "nf/estimation/rotation.h"
#include "nf/estimation/statistics.h"

namespace nf::bench::trial_detail {
namespace {

// Below three polls a line has no residual: the polls keep their own angles.
constexpr std::size_t kMinFitPolls = 3;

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

double TrialTiming::addPoll(double t0, double t1, const std::string& method, double position, bool steady_rotation,
                            std::uint64_t last_read_seq) {
  // The latch wins where a poll had it; a trial that placed any poll is "timed", and one that put
  // any on the last sample read says so.
  if (method == "last-sample" || (method == "timed" && method_ == "latch")) method_ = method;
  if (method.empty()) return position;
  if (!(std::isfinite(t0) && std::isfinite(t1))) return position;
  const double rtt = t1 - t0;
  const double mid = 0.5 * (t0 + t1);
  const bool spike = !rtt_s_.empty() && rtt > kRoundTripSpikeFactor * roundTripQuantile(rtt_s_, 0.5);
  rtt_s_.push_back(rtt);
  // The bias that matters is the steady rotation's (the alignment's); a spin-up's dense polls
  // queue behind each other and would overstate it.
  if (method == "last-sample" && clock_.ready() && steady_rotation) {
    last_sample_delay_sum_ += mid - clock_.hostTimeOf(static_cast<double>(last_read_seq));
    ++last_sample_polls_;
  }
  if (!steady_rotation) {
    // The rotation's line ends with it (a stop, a flip): the next steady run is a line of its own.
    if (fit_.size() > 0) ended_fit_ = fit_;
    fit_ = SteadyRotationFit{};
    return position;
  }
  // Polls during steady rotation are at most a quarter turn apart, so the unwrap is unambiguous.
  const double angle = fit_.size() == 0 ? position : fit_last_angle_ + est::wrapPi(position - fit_last_angle_);
  fit_last_angle_ = angle;
  if (!spike) {
    fit_.add(mid, angle);
    fit_rtt_sum_ += rtt;
    fit_rtt_sq_ += rtt * rtt;
    ++fit_rtt_n_;
  }
  if (method != "timed") return position;
  if (fit_.size() >= kMinFitPolls || (spike && fit_.size() >= 2)) return fit_.angleAt(mid);
  return angle;
}

TimingRecord TrialTiming::record(double rotation_rate) const {
  TimingRecord r;
  r.method = method_;
  const RoundTripSummary rtt = summarizeRoundTrips(rtt_s_);
  r.polls = rtt.polls;
  r.poll_rtt_median_s = rtt.median_s;
  r.poll_rtt_p99_s = rtt.p99_s;
  r.poll_rtt_jitter_s = rtt.jitter_s;
  r.poll_spikes = rtt.spikes;
  r.imu_clock_rate_error = clock_.ready() ? clock_.rateError() : std::numeric_limits<double>::quiet_NaN();
  r.imu_clock_resyncs = clock_.resyncs();
  // The rotation's line: the one still open, else the last that ended (a trial that stopped).
  const SteadyRotationFit& fit = fit_.size() > 0 ? fit_ : ended_fit_;
  r.angle_residual_rad = fit.residualSd();
  const double rate = std::abs(rotation_rate);
  if (method_ == "timed") {
    r.heading_cost_rad = fit.size() >= kMinFitPolls ? fitCost(fit) : rate * 0.5 * r.poll_rtt_jitter_s;
  } else if (method_ == "last-sample") {
    const double delay = last_sample_polls_ > 0 ? last_sample_delay_sum_ / static_cast<double>(last_sample_polls_)
                                                : 0.5 * r.poll_rtt_median_s;
    r.heading_cost_rad = rate * std::abs(delay);
  }
  return r;
}

double TrialTiming::fitCost(const SteadyRotationFit& fit) const {
  // The filters take the table angle at the rotation's end (the heading) and otherwise in
  // telescoping sums, so the timing's heading error is the line's error at its newest poll, the
  // last point the final samples are interpolated to: s·√(1/n + (t − t̄)²/Stt).
  const double se = fit.angleSe(fit.lastT());
  // That holds while the residual is what the round trips explain: σ_p = |ω|·σ_rtt/2 for
  // independent legs. A residual above it beyond chance (a rate ripple, a placement the round
  // trip does not show) means the line is not the table's motion; then one poll's error, s, is
  // what is known of the angle at the end. The bound is F's at 0.1 %, one-sided, from two χ²
  // quantiles at 0.05 % each (residual with n − 2, round trips with m − 1 degrees of freedom).
  const auto n = static_cast<double>(fit.size());
  const auto m = static_cast<double>(fit_rtt_n_);
  if (m < 2.0) return se;
  const double rtt_var = std::max(0.0, (fit_rtt_sq_ - fit_rtt_sum_ * fit_rtt_sum_ / m) / (m - 1.0));
  const double explained = 0.25 * fit.rate() * fit.rate() * rtt_var;
  const double bound =
      (est::chiSquareQuantile(1.0 - 5e-4, n - 2.0) / (n - 2.0)) / (est::chiSquareQuantile(5e-4, m - 1.0) / (m - 1.0));
  const double s = fit.residualSd();
  // The encoder's float32 register (5e-7 rad at a turn) is a floor the round trips do not explain.
  constexpr double kQuantumRad = 5e-7;
  return s * s <= bound * explained + kQuantumRad * kQuantumRad ? se : s;
}

}  // namespace nf::bench::trial_detail
