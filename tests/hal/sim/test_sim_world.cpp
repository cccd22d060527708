// The simulated world: the IMU feels what the table does, against closed forms and against the
// analytic-profile simulator of estimation/.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <thread>

#include "nf/estimation/earth.h"
#include "nf/estimation/imu_simulator.h"
#include "nf/hal/sim/sim_world.h"

namespace nf::hal::sim {
namespace {

constexpr double kDeg = 0.017453292519943295;

SimWorldConfig errorFree() {
  SimWorldConfig c = SimWorldConfig::reference(7);
  c.errors = est::ImuErrorModel{};
  c.table_heading = 30.0 * kDeg;
  return c;
}

TEST(SimWorld, StaticTableMatchesTheAnalyticSimulatorBitForBitWithTheSameSeed) {
  SimWorldConfig c = SimWorldConfig::reference(42);
  c.table_heading = 123.0 * kDeg;
  c.table_pitch = 0.3 * kDeg;
  c.initial_table_angle = 45.0 * kDeg;
  SimWorld world(c);
  est::SimulationConfig s;
  s.site = c.site;
  s.errors = c.errors;
  s.motion = est::TableMotion::fixed(45.0 * kDeg);
  s.table_heading = c.table_heading;
  s.table_pitch = c.table_pitch;
  est::ImuSimulator reference(s, 42);
  for (int k = 0; k < 2000; ++k) {
    const est::ImuSample a = world.nextSample();
    const est::ImuSample b = reference.next();
    ASSERT_EQ(a.seq, b.seq);
    ASSERT_DOUBLE_EQ(a.t, b.t);
    for (int i = 0; i < 3; ++i) {
      ASSERT_NEAR(a.dtheta[i], b.dtheta[i], 1e-18) << "sample " << k;
      ASSERT_NEAR(a.dv[i], b.dv[i], 1e-15) << "sample " << k;
    }
  }
}

TEST(SimWorld, GyroZSumsTableAngleMinusEarthRateDownComponent) {
  SimWorldConfig c = errorFree();
  SimWorld world(c);
  world.withTable([](TableModel& t) { return t.commandRate(10.0 * kDeg); });
  double sum_z = 0.0;
  const int n = 3000;
  double alpha0 = 0.0;
  for (int k = 0; k < n; ++k) {
    const est::ImuSample s = world.nextSample();
    sum_z += s.dtheta.z();
    if (k == n - 1) {
      EXPECT_NEAR(s.table_angle, world.tableState().alpha, 1e-15);
    }
  }
  // Level table, IMU z down: ∫ω_z = Δα + (ω_ie)_D T with (ω_ie)_D = −Ω sin φ.
  const double down_rate = est::earthRateNed(c.site.latitude).z();
  EXPECT_NEAR(sum_z, world.tableState().alpha - alpha0 + down_rate * n / c.sample_rate, 1e-12);
}

TEST(SimWorld, AFlipReversesTheHorizontalEarthRateSeenByTheGyros) {
  SimWorldConfig c = errorFree();
  SimWorld world(c);
  auto mean_rate = [&](int n) {
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (int k = 0; k < n; ++k) sum += world.nextSample().dtheta;
    return Eigen::Vector3d(sum * c.sample_rate / n);
  };
  const Eigen::Vector3d before = mean_rate(500);
  world.withTable([](TableModel& t) { return t.commandMove(180.0 * kDeg); });
  for (int k = 0; k < 1500; ++k) world.nextSample();
  ASSERT_TRUE(world.tableState().has(status_bit::kInPosition));
  const Eigen::Vector3d after = mean_rate(500);
  const double horizontal = std::hypot(before.x(), before.y());
  EXPECT_GT(horizontal, 1e-5);
  EXPECT_NEAR(after.x(), -before.x(), 1e-12);
  EXPECT_NEAR(after.y(), -before.y(), 1e-12);
  EXPECT_NEAR(after.z(), before.z(), 1e-12);
}

// docs/theory.md §6.6: a world with the IMU 0.1 m off the axis against the same world on the axis.
// The spin-up's kicks sum to the final rate times u × r; at rate, each sample carries −ω² r Δt.
TEST(SimWorld, ALeverArmAddsTheSpinUpKicksAndTheCentripetalForce) {
  SimWorldConfig c = errorFree();
  SimWorld on_axis(c);
  c.lever_arm = Eigen::Vector3d(0.1, 0.0, 0.0);
  SimWorld off_axis(c);
  const double rate = 10.0 * kDeg;
  on_axis.withTable([&](TableModel& t) { return t.commandRate(rate); });
  off_axis.withTable([&](TableModel& t) { return t.commandRate(rate); });
  Eigen::Vector3d kicks = Eigen::Vector3d::Zero();
  for (int k = 0; k < 300; ++k) {  // 3 s: the 0.5 s spin-up at 20 deg/s² and 2.5 s at rate
    const est::ImuSample a = on_axis.nextSample();
    const est::ImuSample b = off_axis.nextSample();
    const Eigen::Vector3d d = b.dv - a.dv;
    kicks += d;
    EXPECT_EQ(a.dtheta, b.dtheta);
    if (k >= 100) {
      EXPECT_NEAR(d.x(), -rate * rate * 0.1 / c.sample_rate, 1e-15) << "sample " << k;
    }
  }
  ASSERT_NEAR(off_axis.tableState().rate, rate, 1e-12);
  // u × r = e_z × 0.1 e_x = 0.1 e_y: the tangential term integrates to Δα̇ · 0.1 along y.
  EXPECT_NEAR(kicks.y(), rate * 0.1, 1e-12);
}

TEST(SimWorld, AccelerometersFeelGravityThroughTheMotion) {
  SimWorldConfig c = errorFree();
  c.table_pitch = 0.5 * kDeg;
  SimWorld world(c);
  world.withTable([](TableModel& t) { return t.commandRate(20.0 * kDeg); });
  const double g = est::specificForceAtRestNed(c.site.latitude, c.site.height).norm();
  for (int k = 0; k < 1000; ++k) {
    const est::ImuSample s = world.nextSample();
    ASSERT_NEAR(s.dv.norm() * c.sample_rate, g, 1e-9 * g);
  }
}

TEST(SimWorld, SyncLatchCarriesTheLastSampleCounterAndItsEncoderAngle) {
  SimWorld world(errorFree());
  world.withTable([](TableModel& t) { return t.commandRate(5.0 * kDeg); });
  est::ImuSample last;
  for (int k = 0; k < 321; ++k) last = world.nextSample();
  const SyncLatch latch = world.syncLatch();
  EXPECT_EQ(latch.sync_counter, 320u);
  EXPECT_EQ(last.seq, 320u);
  EXPECT_DOUBLE_EQ(latch.position, world.tableState().position);
  EXPECT_NEAR(latch.position, std::fmod(last.table_angle, 2 * M_PI), 2 * M_PI / (1 << 24));
  EXPECT_EQ(world.samplesProduced(), 321u);
  EXPECT_DOUBLE_EQ(world.time(), 3.21);
}

// Waits (bounded) for a state another thread reaches; the tests below assert counts, not times.
template <typename Pred>
bool eventually(Pred pred) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (!pred()) {
    if (std::chrono::steady_clock::now() > until) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return true;
}

/// A producer thread standing in for the IMU emulator, stopped by switching the lockstep off.
class Producer {
 public:
  explicit Producer(SimWorld& world)
      : world_(world), thread_([this] {
          while (run_.load()) world_.nextSample();
        }) {}
  ~Producer() {
    run_.store(false);
    world_.setLockstep(0);
    thread_.join();
  }

 private:
  SimWorld& world_;
  std::atomic<bool> run_{true};
  std::thread thread_;
};

TEST(SimWorld, LockstepWakesTheProducerOnceWhenHalfTheWindowIsConsumedNotAtEverySample) {
  SimWorld world(errorFree());
  world.setLockstep(64);
  Producer producer(world);
  ASSERT_TRUE(eventually([&] { return world.lockstepCounters().producer_waits == 1; }));
  EXPECT_EQ(world.samplesProduced(), 64u);
  // 31 samples read: the producer still may not go on (hysteresis), so it must not be woken.
  for (std::uint64_t k = 1; k <= 31; ++k) world.noteConsumed(k);
  EXPECT_EQ(world.lockstepCounters().producer_wakeups, 0u);
  EXPECT_EQ(world.samplesProduced(), 64u);
  world.noteConsumed(32);
  EXPECT_EQ(world.lockstepCounters().producer_wakeups, 1u);
  // Woken once, it refills the window and stops again a full window ahead of the reader.
  ASSERT_TRUE(eventually([&] { return world.lockstepCounters().producer_waits == 2; }));
  EXPECT_EQ(world.samplesProduced(), 32u + 64u);
  EXPECT_EQ(world.lockstepCounters().producer_wakeups, 1u);
  EXPECT_EQ(world.lockstepCounters().point_waits, 0u);
}

TEST(SimWorld, ARequestIsServedExactlyAWindowAheadOfTheReaderEvenWhileTheProducerPauses) {
  SimWorld world(errorFree());
  world.setLockstep(64);
  Producer producer(world);
  ASSERT_TRUE(eventually([&] { return world.lockstepCounters().producer_waits == 1; }));
  world.noteConsumed(20);  // 44 ahead: the producer pauses on the hysteresis
  EXPECT_EQ(world.samplesProduced(), 64u);
  EXPECT_TRUE(world.awaitLockstepPoint(std::chrono::seconds(20)));
  EXPECT_EQ(world.samplesProduced(), 20u + 64u);
  const LockstepCounters c = world.lockstepCounters();
  EXPECT_EQ(c.point_waits, 1u);
  EXPECT_EQ(c.producer_wakeups, 1u);  // the request's own, to end the pause
  // At the point already: served without waiting.
  EXPECT_TRUE(world.awaitLockstepPoint(std::chrono::seconds(20)));
  EXPECT_EQ(world.lockstepCounters().point_waits, 1u);
}

TEST(SimWorld, RefusesBadConfiguration) {
  SimWorldConfig c = errorFree();
  c.sample_rate = 0.0;
  EXPECT_THROW(SimWorld{c}, std::invalid_argument);
  c = errorFree();
  c.speed = -1.0;
  EXPECT_THROW(SimWorld{c}, std::invalid_argument);
}

}  // namespace
}  // namespace nf::hal::sim
