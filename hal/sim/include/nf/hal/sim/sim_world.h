#pragma once
// The simulated world (docs/architecture.md "Hardware abstraction"): one truth that the simulated
// turntable and the simulated IMU share. Earth rate and gravity at the bench site, the table's
// motion (TableModel, commanded over Modbus), the IMU's mounting on the table, and the stochastic
// sensor errors of estimation/'s error model (ImuSimulator driven by the table's true angle).
//
// Time: a virtual clock advanced by nextSample(), one IMU period per call. At speed 0 ("max") it
// runs as fast as the IMU emulator is read; at speed N it is paced so that virtual time runs N
// times wall time. Thread-safe: the Modbus server thread and the IMU emulator thread share it.
//
// Lockstep (speed max): the consumer reports how many samples it has taken (noteConsumed), the
// world never produces more than `lead_window` samples beyond that, and the simulated server
// applies commands and serves status only at the lockstep point, where the world is exactly
// `lead_window` samples ahead of the consumer (awaitLockstepPoint). A command issued after
// consuming sample k therefore acts at the end of sample k + lead_window, whatever the thread
// timing: the same seed gives the same trial, bit for bit. Paced runs keep wall-time behaviour.
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <vector>

#include <Eigen/Core>

#include "nf/estimation/imu_sample.h"
#include "nf/estimation/imu_simulator.h"
#include "nf/estimation/parameters.h"
#include "nf/hal/sim/table_model.h"
#include "nf/hal/sim_timing.h"

namespace nf::hal::sim {

/// How often the lockstep made a thread wait (docs/bench.md "What the lockstep costs"). The
/// producer should stop about once per lead_window/2 samples and be woken once per stop.
struct LockstepCounters {
  std::uint64_t producer_waits = 0;    ///< times nextSample() stopped for the consumer
  std::uint64_t producer_wakeups = 0;  ///< notifications sent to a waiting producer
  std::uint64_t point_waits = 0;       ///< awaitLockstepPoint() calls that had to wait
};

/// A further IMU on the same table (several units, docs/bench.md "Several units"): its own error
/// draws (seed), error model and true mounting; it feels the same table motion, sample for sample.
struct SimUnitConfig {
  est::ImuErrorModel errors;
  Eigen::Vector3d mounting_misalignment = Eigen::Vector3d::Zero();
  Eigen::Vector3d lever_arm = Eigen::Vector3d::Zero();
  std::uint64_t seed = 1;
};

struct SimWorldConfig {
  est::Site site;              ///< bench latitude and height
  est::ImuErrorModel errors;   ///< the IMU's true errors (zero => error-free)
  double sample_rate = 100.0;  ///< IMU output rate [Hz]
  double table_heading = 0.0;  ///< true heading of the table's zero mark [rad] (the answer)
  double table_pitch = 0.0;    ///< tilt of the table base [rad]
  double table_roll = 0.0;
  /// The IMU's true mounting (est::SimulationConfig): misalignment μ [rad] and lever arm r [m].
  Eigen::Vector3d mounting_misalignment = Eigen::Vector3d::Zero();
  Eigen::Vector3d lever_arm = Eigen::Vector3d::Zero();
  TableDynamics table;
  double initial_table_angle = 0.0;  ///< [rad]
  std::uint64_t seed = 1;
  double speed = 0.0;  ///< 0: as fast as read; N > 0: N × wall time
  /// The lab's timing (latency, clocks, receive jitter); the default is the ideal lab.
  SimTimingConfig timing;
  /// Units 1.. on the table (unit 0 is the IMU above); none: the one IMU, as before. Not with
  /// timing (its receive times model one bus queue).
  std::vector<SimUnitConfig> extra_units;

  /// The reference parameters' error model and site (docs/theory.md Table 1R).
  static SimWorldConfig reference(std::uint64_t seed = 1);
};

class SimWorld {
 public:
  explicit SimWorld(const SimWorldConfig& config);

  /// Advance the clock by one IMU period and return the sample the IMU measured over it
  /// (table_angle = the true table angle at its end). At speed N, sleeps to keep pace.
  est::ImuSample nextSample();

  /// Unit `unit`'s (>= 1) sample of the next period: the table motion of the period unit 0's
  /// nextSample() made, measured by that unit's IMU (computed on the calling thread, outside the
  /// lock). Waits while unit 0 has not made it; after stopUnits() returns a sample of seq
  /// UINT64_MAX at once. One thread per unit.
  est::ImuSample nextUnitSample(std::size_t unit);
  /// True when nextUnitSample(unit) would wait now (its emulator flushes its batch first).
  bool unitWouldWait(std::size_t unit) const;
  /// Wakes and releases every thread waiting in nextUnitSample (teardown).
  void stopUnits();
  std::size_t unitCount() const { return 1 + config_.extra_units.size(); }

  /// Run `fn` on the table model under the world's lock (the Modbus server's commands and reads).
  template <typename Fn>
  auto withTable(Fn&& fn) {
    std::lock_guard<std::mutex> lock(mutex_);
    return fn(table_);
  }
  TableState tableState() const;

  /// Switch the lockstep on (`lead_window` samples, >= 2) or off (0). Off wakes a waiting producer.
  void setLockstep(std::uint64_t lead_window);
  std::uint64_t lockstepWindow() const;
  /// The consumer has taken `count` samples (the last one's seq + 1). Monotonic.
  void noteConsumed(std::uint64_t count);
  /// True when nextSample() would wait for the consumer now (the producer flushes its queue first).
  bool producerWouldWait() const;
  /// Wait (at most `timeout`) until the world stands at the lockstep point; true if it does (or
  /// the lockstep is off). Called by the simulated server before it acts on a request.
  bool awaitLockstepPoint(std::chrono::milliseconds timeout);
  /// Position latched at the last IMU sample (SyncLatch semantics: counter = that sample's seq).
  SyncLatch syncLatch() const;
  LockstepCounters lockstepCounters() const;

  double time() const;
  std::uint64_t samplesProduced() const;

  // --- Timing (config.timing.enabled()): the host's monotonic clock, which is true time. ---
  /// True time at the end of sample `seq` (the IMU's counter runs on its own oscillator).
  double trueTimeOfCounter(double counter_time) const;
  /// The host receives sample `seq` (the consumer has read it): its receive time on the host's
  /// clock, which moves the host's "now" there if it was earlier. NaN for a sample no longer held.
  double noteReceived(std::uint64_t seq);
  /// The host's clock now: the latest receive time read, or the end of the last round trip.
  double hostNow() const;
  /// A request reaches the controller: draws its two legs (n-th request of the run), moves the
  /// host's clock to the end of the round trip and returns the true time at which the controller
  /// samples its encoder. Bytes: the RTU frames' sizes (serialisation, config.timing.rtu_baud).
  /// `wall_delay_s`, when given, receives the wall time the server is to hold its reply so the
  /// round trip is real for a client timing it on its own clock: the round trip over the speed
  /// when paced, 0 at speed max (where only the modelled host clock sees it).
  double beginRequest(std::size_t request_bytes, std::size_t response_bytes, double* wall_delay_s = nullptr);
  /// The table as the controller sees it at true time `time`: its angle then (from the samples'
  /// history, interpolated) and its flags and fault at the last sample end before it. A time beyond what the world has
  /// made is clamped to its newest state and counted (timingClamps).
  TableState tableStateAt(double time);
  std::uint64_t timingClamps() const;
  double trueTableHeading() const { return config_.table_heading; }
  const SimWorldConfig& config() const { return config_; }
  void setSpeed(double speed);
  /// The true C_b^n after the last sample and the true sensor errors (for tests).
  Eigen::Matrix3d bodyToNav() const;
  est::TrueSensorErrors sensorErrors() const;

 private:
  SimWorldConfig config_;
  mutable std::mutex mutex_;
  TableModel table_;
  est::ImuSimulator imu_;
  std::vector<AngleKnot> knots_;
  bool mayProduceLocked();
  bool producerMustWaitLocked() const;
  bool atLockstepPointLocked() const;
  // Two condition variables: the consumer wakes only the producer, the producer only a server
  // waiting for the lockstep point.
  std::condition_variable producer_cv_;
  std::condition_variable point_cv_;
  std::uint64_t lead_window_ = 0;  ///< 0: no lockstep
  // Written by the consumer without the mutex (noteConsumed, once per sample), read under it: the
  // producer holds the mutex while it makes each sample, so a locked noteConsumed contended with it
  // at almost every sample (a futex wait and wake each time). The two atomics are a Dekker pair:
  // the consumer stores consumed_ then loads producer_waiting_, the producer stores
  // producer_waiting_ then loads consumed_ (all sequentially consistent), so one of them always
  // sees the other and no wake-up is lost.
  std::atomic<std::uint64_t> consumed_{0};
  std::uint64_t produced_ = 0;
  bool refilling_ = false;  ///< the window was full: wait until half of it is consumed
  std::atomic<bool> producer_waiting_{false};
  int lockstep_awaiters_ = 0;
  LockstepCounters counters_;
  SyncLatch latch_;
  // The recent samples' true end times, true angles and receive times, by seq modulo the ring's
  // size: enough for the lockstep window and any delay validate() allows.
  struct History {
    std::uint64_t seq = 0;
    double true_time = 0.0;
    double alpha = 0.0;
    double rate = 0.0;
    double receive_time = 0.0;
    std::uint16_t flags = 0;
    TurntableFault fault = TurntableFault::kNone;
  };
  static constexpr std::size_t kHistorySamples = 4096;
  std::vector<History> history_;
  bool timed_ = false;
  double last_receive_time_ = 0.0;
  double host_now_ = 0.0;
  std::uint64_t requests_ = 0;
  std::uint64_t timing_clamps_ = 0;
  // Several units: the table motion of each period not yet measured by every further unit (its
  // knots, by seq from ticks_base_), each unit's simulator and next period.
  struct Unit {
    std::unique_ptr<est::ImuSimulator> imu;
    std::uint64_t next = 0;
    bool waiting = false;
  };
  std::vector<Unit> units_;  // index unit - 1
  std::deque<std::vector<AngleKnot>> ticks_;
  std::uint64_t ticks_base_ = 0;
  int unit_waiters_ = 0;
  bool units_stopped_ = false;
  std::condition_variable units_cv_;
  bool unitMayGoLocked(const Unit& u) const;
  void trimTicksLocked();
  double receiveTimeLocked(std::uint64_t seq, double true_end) const;
  double speed_;
  std::chrono::steady_clock::time_point pace_origin_wall_;
  double pace_origin_virtual_ = 0.0;
};

}  // namespace nf::hal::sim
