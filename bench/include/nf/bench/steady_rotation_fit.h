#pragma once
// The table angle on time during steady rotation, without a latch (docs/bench.md "Timing without
// a latch", "The line fit"): a least-squares line of the polls' angles on their round trips'
// middles, updated poll by poll.
//
// Why a line: a poll placed at its round trip's middle is off by half the difference of its two
// legs, e^(i) = (d_req − d_resp)/2, so at rate ω its angle is off by ω·e^(i): with independent legs
// that is σ_p = ω·σ_rtt/2 per poll, 0.16° at 45 °/s with 5 ms per leg. At constant rate the angle
// is a line in time, so the line through n polls knows the angle at its newest poll to
// s·√(1/n + (t − t̄)²/Stt) ≈ 2σ_p/√n at the newest of evenly spaced polls (the standard error
// of a fitted line's mean response), where s, the residual's standard deviation, estimates σ_p from the polls
// themselves. The filters use the angle at the end of the rotation (and in telescoping sums), so that prediction error
// is the heading's. The fit is online (Welford-style centred sums) because the bench releases samples as polls arrive:
// each poll's point is the line through it and every steady poll before it.
//
// What the fit cannot see: a constant offset of the legs (an RTU reply longer than its request)
// moves every point alike, so it is a bias in the line, not a residual.
#include <cstddef>

namespace nf::bench {

class SteadyRotationFit {
 public:
  /// A poll at host time `t` [s] with unwrapped angle `angle` [rad].
  void add(double t, double angle);
  std::size_t size() const { return n_; }
  /// The line's angle at `t` [rad]; needs size() >= 2.
  double angleAt(double t) const;
  /// The line's rate [rad/s]; 0 below two polls.
  double rate() const;
  /// The residual's standard deviation s [rad], sqrt(SSR / (n − 2)); 0 below three polls.
  double residualSd() const;
  /// The standard error of angleAt(t) [rad]: s·√(1/n + (t − t̄)²/Stt); 0 below three polls.
  double angleSe(double t) const;
  /// Host time of the newest poll [s].
  double lastT() const { return last_t_; }

 private:
  std::size_t n_ = 0;
  double t0_ = 0.0;  // first poll's time and angle: the sums are of differences from them
  double a0_ = 0.0;
  double mean_t_ = 0.0;
  double mean_a_ = 0.0;
  double stt_ = 0.0;
  double sta_ = 0.0;
  double saa_ = 0.0;
  double last_t_ = 0.0;
};

}  // namespace nf::bench
