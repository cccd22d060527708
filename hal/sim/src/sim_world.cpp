#include "nf/hal/sim/sim_world.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <thread>

#include "nf/core/units.h"
#include "nf/estimation/rotation.h"

namespace nf::hal::sim {
namespace {

using units::kPartsPerMillion;
using units::kSecondsPerHour;
// The bench's shortest gap between two status polls (bench/src/trial_procedure.cpp): a jitter
// larger than this would reorder the polls.
constexpr double kMinPollPeriodS = 0.1;
// Independent draws of the timing model, one stream each (hashUniform's `stream`).
constexpr std::uint64_t kStreamCanJitter = 1;
constexpr std::uint64_t kStreamRequest = 2;
constexpr std::uint64_t kStreamResponse = 3;
constexpr std::uint64_t kStreamSpike = 4;
constexpr std::uint64_t kStreamSpikeLeg = 5;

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
      timed_(config.timing.enabled()),
      speed_(config.speed),
      pace_origin_wall_(std::chrono::steady_clock::now()) {
  // The plan's reader names the fields in its own words first; this guards every other caller.
  config_.timing.validate(kMinPollPeriodS);
  latch_.position = table_.state().position;
  knots_.reserve(64);
  if (timed_) history_.resize(kHistorySamples);
  if (!config.extra_units.empty() && timed_) {
    throw std::invalid_argument("SimWorld: further units need the ideal lab's timing (it models one bus queue)");
  }
  for (const SimUnitConfig& u : config.extra_units) {
    SimWorldConfig unit = config;
    unit.errors = u.errors;
    unit.mounting_misalignment = u.mounting_misalignment;
    unit.lever_arm = u.lever_arm;
    units_.push_back({std::make_unique<est::ImuSimulator>(imuConfig(unit), u.seed), 0, false});
  }
}

namespace {
// A further unit's emulator is woken once per this many periods at speed max, not once per period
// (a wake-up per sample and unit would cost more than the unit's sample).
constexpr std::uint64_t kUnitBatch = 32;
}  // namespace

bool SimWorld::unitMayGoLocked(const Unit& u) const {
  if (units_stopped_) return true;
  if (u.next >= produced_) return false;
  // Paced, or unit 0 waiting for its reader (the lockstep), or a server waiting for the lockstep
  // point: take what there is. Else wait for a batch.
  return speed_ > 0.0 || producer_waiting_.load() || lockstep_awaiters_ > 0 || produced_ - u.next >= kUnitBatch;
}

void SimWorld::trimTicksLocked() {
  std::uint64_t oldest = produced_;
  for (const Unit& u : units_) oldest = std::min(oldest, u.next);
  while (ticks_base_ < oldest && !ticks_.empty()) {
    ticks_.pop_front();
    ++ticks_base_;
  }
}

est::ImuSample SimWorld::nextUnitSample(std::size_t unit) {
  if (unit == 0 || unit > units_.size()) throw std::out_of_range("SimWorld: no unit " + std::to_string(unit));
  Unit& u = units_[unit - 1];
  std::vector<AngleKnot> knots;
  {
    std::unique_lock<std::mutex> lock(mutex_);
    if (!unitMayGoLocked(u)) {
      u.waiting = true;
      ++unit_waiters_;
      // Unit 0 stopping for its reader must see this unit's reader too: wake it to re-check.
      units_cv_.wait(lock, [&] { return unitMayGoLocked(u); });
      --unit_waiters_;
      u.waiting = false;
    }
    if (units_stopped_ && u.next >= produced_) {
      est::ImuSample none;
      none.seq = std::numeric_limits<std::uint64_t>::max();
      return none;
    }
    knots = ticks_[u.next - ticks_base_];
  }
  const est::ImuSample s = u.imu->nextDriven(knots.data(), knots.size());
  {
    std::lock_guard<std::mutex> lock(mutex_);
    ++u.next;
    trimTicksLocked();
  }
  return s;
}

bool SimWorld::unitWouldWait(std::size_t unit) const {
  std::lock_guard<std::mutex> lock(mutex_);
  if (unit == 0 || unit > units_.size()) return false;
  return !unitMayGoLocked(units_[unit - 1]);
}

void SimWorld::stopUnits() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    units_stopped_ = true;
  }
  units_cv_.notify_all();
}

double SimWorld::trueTimeOfCounter(double c) const {
  const SimTimingConfig& t = config_.timing;
  if (t.imu_clock_offset_ppm == 0.0 && t.imu_clock_drift_ppm_h == 0.0) return c;
  // c(τ) = τ + ε0·τ + ε1·τ²/2: the counter integrates the oscillator's (1 + ε(τ)). Newton from
  // τ = c: |ε| ≤ 1e-3, so two steps reach the last bit.
  const double e0 = t.imu_clock_offset_ppm * kPartsPerMillion;
  const double e1 = t.imu_clock_drift_ppm_h * kPartsPerMillion / kSecondsPerHour;
  double tau = c / (1.0 + e0);
  for (int i = 0; i < 3; ++i) {
    const double f = tau + e0 * tau + 0.5 * e1 * tau * tau - c;
    tau -= f / (1.0 + e0 + e1 * tau);
  }
  return tau;
}

double SimWorld::receiveTimeLocked(std::uint64_t seq, double true_end) const {
  const SimTimingConfig& t = config_.timing;
  double r = true_end + t.can_latency_s;
  if (t.can_jitter_s > 0.0) r -= t.can_jitter_s * std::log(hashUniform(config_.seed, kStreamCanJitter, seq));
  if (t.burst_samples > 0) {
    // Inside a held window the frames wait for its end.
    const double period = t.burst_period_s;
    const double hold = static_cast<double>(t.burst_samples) / config_.sample_rate;
    const double start = std::floor(true_end / period) * period;
    if (true_end > start && true_end <= start + hold) r = std::max(r, start + hold + t.can_latency_s);
  }
  return std::max(r, last_receive_time_);  // one bus, one queue: frames arrive in order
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
  if (unit_waiters_ > 0) units_cv_.notify_all();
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
      // The further units take what there is before unit 0 waits (their readers may be the ones
      // the lockstep waits for).
      if (unit_waiters_ > 0) units_cv_.notify_all();
      ++counters_.producer_waits;
      producer_cv_.wait(lock, [this] { return mayProduceLocked(); });
      producer_waiting_ = false;
    }
    // The same end time the simulator computes from its counter, (seq + 1) / rate, bit for bit.
    const double t_end = (std::round(imu_.time() * config_.sample_rate) + 1.0) / config_.sample_rate;
    knots_.clear();
    if (!timed_) {
      knots_.push_back({table_.time(), table_.alpha()});
      table_.advance(t_end, &knots_);
    } else {
      // The table moves in true time; the IMU labels its interval in counter time.
      const double t_start = t_end - 1.0 / config_.sample_rate;
      const double tau_end = trueTimeOfCounter(t_end);
      knots_.push_back({table_.time(), table_.alpha()});
      table_.advance(tau_end, &knots_);
      const double tau_start = knots_.front().t;
      for (AngleKnot& k : knots_) {
        k.t = t_start + (k.t - tau_start) * (t_end - t_start) / (tau_end - tau_start);
      }
      knots_.front().t = std::min(knots_.front().t, t_start);
      knots_.back().t = t_end;
    }
    sample = imu_.nextDriven(knots_.data(), knots_.size());
    if (!units_.empty()) {
      ticks_.push_back(knots_);
      if (unit_waiters_ > 0) {
        bool wake = false;
        for (const Unit& u : units_) wake |= u.waiting && produced_ + 1 - u.next >= (speed_ > 0.0 ? 1 : kUnitBatch);
        if (wake) units_cv_.notify_all();
      }
    }
    if (timed_) {
      History& h = history_[sample.seq % kHistorySamples];
      h.seq = sample.seq;
      h.true_time = table_.time();
      h.alpha = table_.alpha();
      h.rate = table_.rate();
      h.receive_time = receiveTimeLocked(sample.seq, h.true_time);
      const TableState now = table_.state();
      h.flags = now.flags;
      h.fault = now.fault;
      last_receive_time_ = h.receive_time;
    }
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

double SimWorld::noteReceived(std::uint64_t seq) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!timed_) return static_cast<double>(seq + 1) / config_.sample_rate;
  const History& h = history_[seq % kHistorySamples];
  if (h.seq != seq) return std::numeric_limits<double>::quiet_NaN();
  host_now_ = std::max(host_now_, h.receive_time);
  return h.receive_time;
}

double SimWorld::hostNow() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return host_now_;
}

double SimWorld::beginRequest(std::size_t request_bytes, std::size_t response_bytes) {
  std::lock_guard<std::mutex> lock(mutex_);
  const SimTimingConfig& t = config_.timing;
  const std::uint64_t n = requests_++;
  const auto leg = [&](const ModbusLegTiming& l, std::uint64_t stream, std::size_t bytes) {
    double d = l.mean_s + l.jitter_s * hashNormal(config_.seed, stream, n);
    // RTU: the frame's characters, then the silence of 3.5 characters that ends it.
    if (t.rtu_baud > 0) d += (static_cast<double>(bytes) + 3.5) * rtuCharacterTime(t.rtu_baud);
    return std::max(0.0, d);
  };
  double up = leg(t.request, kStreamRequest, request_bytes);
  double down = leg(t.response, kStreamResponse, response_bytes);
  if (t.spike_probability > 0.0 && hashUniform(config_.seed, kStreamSpike, n) < t.spike_probability) {
    (hashUniform(config_.seed, kStreamSpikeLeg, n) < 0.5 ? up : down) += t.spike_s;
  }
  const double sampled = host_now_ + up;
  host_now_ = sampled + down;
  return sampled;
}

TableState SimWorld::tableStateAt(double time) {
  std::lock_guard<std::mutex> lock(mutex_);
  const std::uint64_t newest = produced_ == 0 ? 0 : produced_ - 1;
  if (!timed_ || produced_ == 0 || time >= history_[newest % kHistorySamples].true_time) {
    if (timed_ && produced_ > 0 && time > history_[newest % kHistorySamples].true_time + 1e-12) ++timing_clamps_;
    return table_.state();
  }
  // The newest sample that ended at or before `time`, and the one after it.
  const std::uint64_t oldest = produced_ > kHistorySamples ? produced_ - kHistorySamples : 0;
  std::uint64_t k = newest;
  while (k > oldest && history_[k % kHistorySamples].true_time > time) --k;
  const History& a = history_[k % kHistorySamples];
  // The status bits of that moment too: a bench that saw "in position" with the angle of an
  // earlier moment would start its settling while the table still moves.
  const auto then = [](TableState st, const History& h) {
    st.flags = h.flags;
    st.fault = h.fault;
    return st;
  };
  if (a.true_time > time) {
    ++timing_clamps_;
    return then(table_.stateAt(a.true_time, a.alpha, a.rate), a);
  }
  const History& b = history_[(k + 1) % kHistorySamples];
  // Linear between sample ends: exact at rest and at constant rate, a·h²/8 off while accelerating.
  const double f = (time - a.true_time) / (b.true_time - a.true_time);
  return then(table_.stateAt(time, a.alpha + f * (b.alpha - a.alpha), a.rate + f * (b.rate - a.rate)), a);
}

std::uint64_t SimWorld::timingClamps() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return timing_clamps_;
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
