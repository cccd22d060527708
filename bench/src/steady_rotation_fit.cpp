#include "nf/bench/steady_rotation_fit.h"

#include <algorithm>
#include <cmath>

namespace nf::bench {

void SteadyRotationFit::add(double t, double angle) {
  if (n_ == 0) {
    t0_ = t;
    a0_ = angle;
  }
  // Centred sums updated in place (Welford): host times are ~1e5 s since boot and angles grow by
  // hundreds of radians over a trial, so raw sums of squares would cancel.
  const double x = t - t0_;
  const double y = angle - a0_;
  ++n_;
  const double dx = x - mean_t_;
  const double dy = y - mean_a_;
  const double nd = static_cast<double>(n_);
  mean_t_ += dx / nd;
  mean_a_ += dy / nd;
  stt_ += dx * (x - mean_t_);
  sta_ += dx * (y - mean_a_);
  saa_ += dy * (y - mean_a_);
  last_t_ = t;
}

double SteadyRotationFit::rate() const {
  return n_ >= 2 && stt_ > 0.0 ? sta_ / stt_ : 0.0;
}

double SteadyRotationFit::angleAt(double t) const {
  return a0_ + mean_a_ + rate() * (t - t0_ - mean_t_);
}

double SteadyRotationFit::residualSd() const {
  if (n_ < 3 || !(stt_ > 0.0)) return 0.0;
  const double ssr = std::max(0.0, saa_ - sta_ * sta_ / stt_);
  return std::sqrt(ssr / static_cast<double>(n_ - 2));
}

double SteadyRotationFit::angleSe(double t) const {
  if (n_ < 3 || !(stt_ > 0.0)) return 0.0;
  const double d = t - t0_ - mean_t_;
  return residualSd() * std::sqrt(1.0 / static_cast<double>(n_) + d * d / stt_);
}

}  // namespace nf::bench
