#pragma once
// Test seam: the hal interfaces straight onto a SimWorld, without Modbus or CAN, so the trial
// procedure's logic (phases, gates, failures) can be unit-tested in isolation. The integration
// tests run the same procedure through the real protocol stacks.
#include <algorithm>
#include <cmath>
#include <functional>
#include <vector>

#include "nf/hal/hal_error.h"
#include "nf/hal/imu_source.h"
#include "nf/hal/sim/sim_world.h"
#include "nf/hal/turntable.h"

namespace nf::bench::testing {

class DirectSimTurntable : public hal::Turntable {
 public:
  explicit DirectSimTurntable(hal::sim::SimWorld& world) : world_(world) {}
  void connect() override {}
  void disconnect() override {}
  bool isConnected() const override { return true; }
  void moveTo(double angle) override {
    ++commands;
    if (!world_.withTable([&](hal::sim::TableModel& t) { return t.commandMove(angle); })) refuse("move");
  }
  void runAtRate(double rate) override {
    ++commands;
    if (!world_.withTable([&](hal::sim::TableModel& t) { return t.commandRate(rate); })) refuse("rate");
  }
  void stop() override {
    ++stops;
    world_.withTable([](hal::sim::TableModel& t) { t.commandStop(); });
  }
  void emergencyStop() override {
    world_.withTable([](hal::sim::TableModel& t) { t.emergencyStop(); });
  }
  void clearFault() override {
    world_.withTable([](hal::sim::TableModel& t) { t.clearFault(); });
  }
  void home() override {
    ++commands;
    if (!world_.withTable([](hal::sim::TableModel& t) { return t.home(); })) refuse("home");
  }
  void setAccelLimit(double a) override {
    world_.withTable([&](hal::sim::TableModel& t) { return t.setAccelLimit(a); });
  }
  hal::TurntableStatus status() override {
    ++polls;
    const hal::sim::TableState s = world_.tableState();
    hal::TurntableStatus st;
    st.position = s.position;
    st.rate = s.rate;
    st.flags = s.flags;
    st.fault = s.fault;
    st.encoder_counts = s.encoder_counts;
    if (with_latch) st.latch = world_.syncLatch();
    return st;
  }
  void setHeartbeat(bool enabled) override { heartbeat = enabled; }
  std::string identity() const override { return "direct sim turntable"; }

  bool with_latch = true;
  bool heartbeat = false;
  int commands = 0;
  int stops = 0;
  int polls = 0;

 private:
  [[noreturn]] void refuse(const char* what) {
    throw hal::HalError(hal::HalErrorKind::kDeviceException, std::string("direct sim: ") + what + " refused");
  }
  hal::sim::SimWorld& world_;
};

class DirectSimImu : public hal::ImuSource {
 public:
  explicit DirectSimImu(hal::sim::SimWorld& world) : world_(world) {}
  hal::ReadStatus read(est::ImuSample& sample, double) override {
    if (silent_after && produced_ >= *silent_after) return hal::ReadStatus::kTimeout;
    sample = world_.nextSample();
    // A sample lost on the way: the world made it, the reader never sees it (a counter gap).
    while (std::find(lost_seqs.begin(), lost_seqs.end(), sample.seq) != lost_seqs.end()) {
      ++dropped_;
      sample = world_.nextSample();
    }
    sample.table_angle = 0.0;  // an IMU does not know the table
    ++produced_;
    if (on_sample) on_sample(produced_);
    return hal::ReadStatus::kSample;
  }
  hal::ImuIntegrity integrity() const override {
    hal::ImuIntegrity i;
    i.samples = produced_;
    i.dropped_samples = dropped_;
    return i;
  }
  std::optional<hal::ImuStatusReport> lastStatus() const override { return std::nullopt; }
  double sampleRate() const override { return world_.config().sample_rate; }
  std::string identity() const override { return "direct sim imu"; }

  std::optional<std::uint64_t> silent_after;
  std::vector<std::uint64_t> lost_seqs;
  std::function<void(std::uint64_t)> on_sample;

 private:
  hal::sim::SimWorld& world_;
  std::uint64_t produced_ = 0;
  std::uint64_t dropped_ = 0;
};

}  // namespace nf::bench::testing
