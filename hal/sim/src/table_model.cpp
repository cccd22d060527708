#include "nf/hal/sim/table_model.h"

#include <algorithm>
#include <cmath>

#include "nf/estimation/rotation.h"

namespace nf::hal::sim {
namespace {
constexpr double kTwoPi = 6.283185307179586;
}

TableModel::TableModel(const TableDynamics& dynamics, double initial_angle, double start_time)
    : dynamics_(dynamics), time_(start_time), alpha_(initial_angle), accel_(dynamics.default_accel) {}

bool TableModel::commandMove(double target_angle) {
  if (fault_ != TurntableFault::kNone || estop_) return false;
  if (!std::isfinite(target_angle) || target_angle < 0.0 || target_angle >= kTwoPi) return false;
  target_alpha_ = alpha_ + est::wrapPi(target_angle - alpha_);
  mode_ = Mode::kMove;
  in_window_since_ = -1.0;
  homing_ = false;
  return true;
}

bool TableModel::commandRate(double rate) {
  if (fault_ != TurntableFault::kNone || estop_) return false;
  if (!std::isfinite(rate) || std::abs(rate) > dynamics_.max_rate) return false;
  target_rate_ = rate;
  mode_ = Mode::kRun;
  homing_ = false;
  return true;
}

void TableModel::commandStop() {
  mode_ = Mode::kStop;
  homing_ = false;
}

void TableModel::emergencyStop() {
  estop_ = true;
  fault_ = TurntableFault::kEmergencyStop;
  mode_ = Mode::kStop;
  homing_ = false;
}

void TableModel::raiseFault(TurntableFault fault) {
  fault_ = fault;
  mode_ = Mode::kStop;
  homing_ = false;
}

void TableModel::clearFault() {
  // A real drive clears its latch only once it has come to rest; a clear sent while braking is
  // ignored rather than queued, so the operator sees the fault stay until the table is still.
  if (rate_ != 0.0) return;
  fault_ = TurntableFault::kNone;
  estop_ = false;
}

bool TableModel::home() {
  if (!commandMove(0.0)) return false;
  homing_ = true;
  return true;
}

bool TableModel::setAccelLimit(double accel) {
  if (!std::isfinite(accel) || accel <= 0.0 || accel > dynamics_.max_accel) return false;
  accel_ = accel;
  return true;
}

void TableModel::setEncoderStuck(bool stuck) {
  if (stuck && !encoder_stuck_) stuck_position_ = quantise(alpha_);
  encoder_stuck_ = stuck;
}

double TableModel::quantise(double alpha) const {
  const double counts_per_rad = dynamics_.encoder_counts_per_rev / kTwoPi;
  const double wrapped = est::wrapTwoPi(alpha);
  auto counts = static_cast<std::uint64_t>(std::floor(wrapped * counts_per_rad));
  counts %= dynamics_.encoder_counts_per_rev;
  return static_cast<double>(counts) / counts_per_rad;
}

void TableModel::step(double h) {
  const bool braking_hard = estop_ || fault_ != TurntableFault::kNone;
  const double limit = braking_hard ? dynamics_.estop_decel : accel_;
  if (mode_ == Mode::kMove) {
    stepMove(h, limit);
    return;
  }
  const double desired_rate = mode_ == Mode::kRun ? target_rate_ : 0.0;
  const double accel = std::clamp((desired_rate - rate_) / h, -limit, limit);
  alpha_ += rate_ * h + 0.5 * accel * h * h;
  rate_ += accel * h;
  time_ += h;
  if ((mode_ == Mode::kStop || mode_ == Mode::kIdle) && rate_ == 0.0) mode_ = Mode::kIdle;
}

void TableModel::stepMove(double h, double limit) {
  // Time-optimal trapezoid in the direction of the target: accelerate to the rate limit, and
  // brake with the constant deceleration v²/(2d) that lands exactly on the target once the
  // braking distance is reached. Constant acceleration per step integrates exactly, so the same
  // deceleration is found again each step and the table does not overshoot.
  const double error = target_alpha_ - alpha_;
  const double dir = error >= 0.0 ? 1.0 : -1.0;
  const double distance = std::abs(error);
  const double speed = rate_ * dir;  // towards the target
  double accel = 0.0;                // towards the target
  if (speed <= 0.0) {
    accel = limit;
  } else {
    const double after = std::min(dynamics_.max_rate, speed + limit * h);
    const double a_try = (after - speed) / h;
    const double travelled = speed * h + 0.5 * a_try * h * h;
    const bool can_still_stop = distance - travelled >= after * after / (2.0 * limit);
    accel = can_still_stop ? a_try : -(speed * speed) / (2.0 * distance);
  }
  if (accel < 0.0 && speed + accel * h <= 0.0) {
    // The last braking step: arrive and rest.
    alpha_ = target_alpha_;
    rate_ = 0.0;
    time_ += h;
    return;
  }
  alpha_ += dir * (speed * h + 0.5 * accel * h * h);
  rate_ = dir * (speed + accel * h);
  time_ += h;
}

void TableModel::advance(double t1, std::vector<AngleKnot>* knots, double max_knot_spacing) {
  while (time_ < t1) {
    const double remaining = t1 - time_;
    const bool cruising =
        (mode_ == Mode::kIdle && rate_ == 0.0) ||
        (mode_ == Mode::kRun && rate_ == target_rate_ && fault_ == TurntableFault::kNone && !estop_) ||
        (mode_ == Mode::kMove && rate_ == 0.0 && alpha_ == target_alpha_);
    if (cruising) {
      // Linear motion needs no sub-steps: one knot per call keeps a steady rotation cheap.
      alpha_ += rate_ * remaining;
      time_ = t1;
    } else {
      step(remaining < max_knot_spacing * 1.000001 ? remaining : max_knot_spacing);
      if (remaining < max_knot_spacing * 1.000001) time_ = t1;  // exact end, no rounding drift
    }
    if (mode_ == Mode::kMove && std::abs(target_alpha_ - alpha_) <= dynamics_.in_position_window &&
        std::abs(rate_) < dynamics_.at_rate_tolerance) {
      if (in_window_since_ < 0.0) in_window_since_ = time_;
      if (homing_ && time_ - in_window_since_ >= dynamics_.settle_time) homed_ = true;
    } else if (mode_ == Mode::kMove) {
      in_window_since_ = -1.0;
    }
    if (knots) knots->push_back({time_, alpha_});
  }
}

TableState TableModel::state() const {
  return stateAt(time_, alpha_, rate_);
}

TableState TableModel::stateAt(double time, double alpha, double rate) const {
  TableState s;
  s.time = time;
  s.alpha = alpha;
  s.rate = rate;
  s.position = encoder_stuck_ ? stuck_position_ : quantise(alpha);
  s.encoder_counts = static_cast<std::uint32_t>(std::llround(s.position / kTwoPi * dynamics_.encoder_counts_per_rev)) %
                     dynamics_.encoder_counts_per_rev;
  s.fault = fault_;
  std::uint16_t flags = 0;
  if (fault_ == TurntableFault::kNone && !estop_) flags |= status_bit::kReady;
  if (rate_ != 0.0) flags |= status_bit::kMoving;
  if (mode_ == Mode::kMove && in_window_since_ >= 0.0 && time_ - in_window_since_ >= dynamics_.settle_time) {
    flags |= status_bit::kInPosition;
  }
  if (mode_ == Mode::kRun && std::abs(rate_ - target_rate_) <= dynamics_.at_rate_tolerance)
    flags |= status_bit::kAtRate;
  if (fault_ != TurntableFault::kNone) flags |= status_bit::kFault;
  if (estop_) flags |= status_bit::kEstop;
  if (homed_) flags |= status_bit::kHomed;
  s.flags = flags;
  return s;
}

}  // namespace nf::hal::sim
