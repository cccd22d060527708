#include "nf/hal/sim/sim_world.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <thread>

#include "nf/estimation/rotation.h"

namespace nf::hal::sim {
namespace {

est::SimulationConfig imuConfig(const SimWorldConfig& c) {
  if (!(c.sample_rate > 0.0) || !std::isfinite(c.sample_rate)) {
    throw std::invalid_argument("SimWorld: sample_rate must be finite and > 0");
  }
  if (!(c.speed >= 0.0) || !std::isfinite(c.speed)) throw std::invalid_argument("SimWorld: speed must be >= 0");
  est::SimulationConfig s;
  s.site = c.site;
  s.errors = c.errors;
  s.motion = est::TableMotion::fixed(c.initial_table_angle);
  s.sample_rate = c.sample_rate;
  s.table_heading = c.table_heading;
  s.table_pitch = c.table_pitch;
  s.table_roll = c.table_roll;
  s.mounting_misalignment = c.mounting_misalignment;
  s.lever_arm = c.lever_arm;
  return s;
}

}  // namespace

SimWorldConfig SimWorldConfig::reference(std::uint64_t seed) {
  const est::Parameters p = est::Parameters::reference();
  SimWorldConfig c;
  c.site = p.site;
  c.errors = p.imu;
  c.seed = seed;
  return c;
}

SimWorld::SimWorld(const SimWorldConfig& config)
    : config_(config),
      table_(config.table, config.initial_table_angle, 0.0),
      imu_(imuConfig(config), config.seed),
      speed_(config.speed),
      pace_origin_wall_(std::chrono::steady_clock::now()) {
  latch_.position = table_.state().position;
  knots_.reserve(64);
}

bool SimWorld::producerMustWaitLocked() const {
  if (lead_window_ == 0) return false;
  const std::uint64_t consumed = consumed_.load();
  const std::uint64_t ahead = produced_ - std::min(produced_, consumed);
  // Hysteresis: after a full window, wait until half of it is consumed, so producer and consumer
  // hand over every lead_window/2 samples instead of every sample. A server waiting for the
  // lockstep point needs the window full, so it overrides the pause.
  return ahead >= lead_window_ || (refilling_ && lockstep_awaiters_ == 0 && ahead > lead_window_ / 2);
}

bool SimWorld::atLockstepPointLocked() const {
  return lead_window_ == 0 || produced_ >= consumed_.load() + lead_window_;
}

bool SimWorld::mayProduceLocked() {
  if (lead_window_ == 0) return true;
  if (producerMustWaitLocked()) {
    if (produced_ - std::min(produced_, consumed_.load()) >= lead_window_) refilling_ = true;
    return false;
  }
  refilling_ = false;
  return true;
}

bool SimWorld::producerWouldWait() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return producerMustWaitLocked();
}

void SimWorld::setLockstep(std::uint64_t lead_window) {
  if (lead_window == 1) throw std::invalid_argument("SimWorld: a lockstep window needs at least 2 samples");
  {
    std::lock_guard<std::mutex> lock(mutex_);
    lead_window_ = lead_window;
    refilling_ = false;
  }
  producer_cv_.notify_all();
  point_cv_.notify_all();
}

std::uint64_t SimWorld::lockstepWindow() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return lead_window_;
}

void SimWorld::noteConsumed(std::uint64_t count) {
  std::uint64_t seen = consumed_.load();
  do {
    if (count <= seen) return;
  } while (!consumed_.compare_exchange_weak(seen, count));
  // A larger count only moves the lockstep point away, so only a waiting producer may need waking,
  // and only the sample that lets it go on wakes it (once per hand-over, not once per sample: a
  // woken producer that must sleep again costs both threads a context switch).
  if (!producer_waiting_.load()) return;
  bool wake = false;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    wake = producer_waiting_.load() && !producerMustWaitLocked();
    if (wake) ++counters_.producer_wakeups;
  }
  if (wake) producer_cv_.notify_one();
}

bool SimWorld::awaitLockstepPoint(std::chrono::milliseconds timeout) {
  std::unique_lock<std::mutex> lock(mutex_);
  if (lead_window_ == 0) return true;
  if (atLockstepPointLocked()) return true;
  ++lockstep_awaiters_;
  ++counters_.point_waits;
  // A producer pausing on the hysteresis must fill the window now.
  if (producer_waiting_ && !producerMustWaitLocked()) {
    ++counters_.producer_wakeups;
    producer_cv_.notify_one();
  }
  const bool at_point = point_cv_.wait_for(lock, timeout, [this] { return atLockstepPointLocked(); });
  --lockstep_awaiters_;
  return at_point;
}

est::ImuSample SimWorld::nextSample() {
  est::ImuSample sample;
  double speed = 0.0;
  std::chrono::steady_clock::time_point due;
  {
    std::unique_lock<std::mutex> lock(mutex_);
    if (!mayProduceLocked()) {
      producer_waiting_ = true;
      ++counters_.producer_waits;
      producer_cv_.wait(lock, [this] { return mayProduceLocked(); });
      producer_waiting_ = false;
    }
    // The same end time the simulator computes from its counter, (seq + 1) / rate, bit for bit.
    const double t_end = (std::round(imu_.time() * config_.sample_rate) + 1.0) / config_.sample_rate;
    knots_.clear();
    knots_.push_back({table_.time(), table_.alpha()});
    table_.advance(t_end, &knots_);
    sample = imu_.nextDriven(knots_.data(), knots_.size());
    latch_.position = table_.state().position;
    latch_.sync_counter = static_cast<std::uint32_t>(sample.seq);
    ++produced_;
    // The server is woken at the lockstep point only, not at every sample on the way to it.
    if (lockstep_awaiters_ > 0 && atLockstepPointLocked()) point_cv_.notify_all();
    speed = speed_;
    if (speed > 0.0) {
      due = pace_origin_wall_ + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                    std::chrono::duration<double>((sample.t - pace_origin_virtual_) / speed));
    }
  }
  // Sleep outside the lock so the Modbus server keeps answering while the clock waits for the wall.
  if (speed > 0.0) std::this_thread::sleep_until(due);
  return sample;
}

TableState SimWorld::tableState() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return table_.state();
}

LockstepCounters SimWorld::lockstepCounters() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return counters_;
}

SyncLatch SimWorld::syncLatch() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return latch_;
}

double SimWorld::time() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return imu_.time();
}

std::uint64_t SimWorld::samplesProduced() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return static_cast<std::uint64_t>(std::llround(imu_.time() * config_.sample_rate));
}

void SimWorld::setSpeed(double speed) {
  if (!(speed >= 0.0) || !std::isfinite(speed)) throw std::invalid_argument("SimWorld: speed must be >= 0");
  std::lock_guard<std::mutex> lock(mutex_);
  speed_ = speed;
  pace_origin_wall_ = std::chrono::steady_clock::now();
  pace_origin_virtual_ = imu_.time();
}

Eigen::Matrix3d SimWorld::bodyToNav() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return imu_.bodyToNav();
}

est::TrueSensorErrors SimWorld::sensorErrors() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return imu_.sensorErrors();
}

}  // namespace nf::hal::sim
