#pragma once
// The IMU's clock on the host's (docs/bench.md "Timing without a latch"): an online estimate of
// host time = offset + rate × counter time from every sample's counter and receive time, robust
// to receive jitter and bursts, with a named resync when the stream's timing jumps.
//
// Why a lower envelope and not a least-squares line: a frame can reach the host late (scheduling,
// a burst held back, bus load) but never before the IMU made it, so the delays are one-sided and
// heavy-tailed. A least-squares line through them is pulled up by every burst and its slope bent
// by where in the trial the bursts fall. The line under all points that minimises the summed
// distance to them (Moon, Skelly & Towsley, "Estimation and removal of clock skew from network
// delay measurements", 1999) sits on the fastest deliveries, which jitter and bursts only make
// later; it is the edge of the points' lower convex hull that spans their mean counter time, so
// an online estimate keeps the hull (amortised O(1) a sample) and finds that edge by bisection.
// Its rate converges like 1/n for exponential delays, faster than a fit's 1/√n.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace nf::bench {

class ImuClockEstimator {
 public:
  /// `sample_rate`: the IMU's nominal rate [Hz] (its counter's tick). `jump_s`: a sample earlier
  /// than the envelope by more than this, or every sample for `jump_span_s` later by more, is a
  /// jump of the IMU's timing (a restart, a counter that skipped), not jitter.
  explicit ImuClockEstimator(double sample_rate, double jump_s = 0.05, double jump_span_s = 1.0);

  /// A sample's counter and its receive time on the host's clock [s]. Returns the resync event's
  /// message when the timing jumped: the estimate starts again from this sample, and the jump is
  /// never absorbed into the line. A non-finite host time is ignored.
  std::optional<std::string> add(std::uint64_t seq, double host_t);

  /// At least one sample since the last resync.
  bool ready() const { return !hull_.empty(); }
  /// The sample position (seq, fractional: seq k ends at k) at host time `host_t`.
  double seqAt(double host_t) const;
  /// Host time at the end of sample `seq`.
  double hostTimeOf(double seq) const;
  /// The IMU's clock against the host's: (IMU rate / host rate) - 1, 0 before two samples.
  double rateError() const;
  /// Counter time the estimate spans since the last resync [s].
  double spanS() const;
  std::uint64_t resyncs() const { return resyncs_; }

 private:
  struct Point {
    double x = 0.0;  // counter time since the origin [s]
    double y = 0.0;  // host time minus counter time, since the origin [s]
  };
  struct Line {
    double a = 0.0;  // y at x = 0
    double b = 0.0;  // dy/dx: the rate error of the host against the counter
  };
  Line line() const;
  void restart(std::uint64_t seq, double host_t);

  double rate_;
  double jump_s_;
  double jump_span_s_;
  std::uint64_t origin_seq_ = 0;
  double origin_host_ = 0.0;
  std::uint64_t last_seq_ = 0;
  std::vector<Point> hull_;  // lower hull, increasing x
  double sum_x_ = 0.0;
  std::uint64_t n_ = 0;
  double late_since_x_ = -1.0;  // first x of the current run of late samples, -1: none
  std::uint64_t resyncs_ = 0;
};

}  // namespace nf::bench
