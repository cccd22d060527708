// The simulated rig (SimulatedRig, nf/bench/device_factory.h): one simulated world wired as the
// bench wires its devices. The Modbus server on the world's table and a driver on it, the CAN IMU
// emulator whose frames cross a socketpair to the bench's IMU source (or, with several units, one
// receiver per unit behind the buses' routers), the lockstep that holds the world to its reader at
// speed max, the injected faults, and the one safe teardown order.
#include <sys/socket.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "driver_options.h"
#include "nf/bench/device_factory.h"
#include "nf/core/units.h"
#include "nf/hal/can/can_imu_source.h"
#include "nf/hal/can/candump.h"
#include "nf/hal/can/frame_io.h"
#include "nf/hal/can/imu_profile.h"
#include "nf/hal/can/profile_codec.h"
#include "nf/hal/can/sim_imu.h"
#include "nf/hal/hal_error.h"
#include "nf/hal/modbus/modbus_turntable.h"
#include "nf/hal/modbus/register_profile.h"
#include "nf/hal/modbus/sim_turntable_server.h"
#include "nf/hal/sim/sim_world.h"
#include "unit_buses.h"

namespace nf::bench {
namespace {

using nf::units::kRadPerDeg;

// How far the simulated world may run ahead of the trial at speed max (samples). It is also the
// simulated table's command latency in IMU time: 0.32 s at 200 Hz, 0.64 s at 100 Hz, like a real
// drive's, and long enough that the producer writes whole batches between hand-overs.
constexpr std::uint64_t kLockstepWindowSamples = 64;
// The lead of a world with the lab's timing: above the longest request, receive delay and burst
// that SimTimingConfig::validate allows together.
constexpr double kTimedLeadS = 1.5;

/// The rig's IMU as the bench reads it: tells the world how far the reader has got, so the
/// world's lockstep (speed max) holds it to a fixed lead (hal/sim/sim_world.h).
class RigImuLink final : public ImuLink {
 public:
  /// `timed_world`: the world whose lab timing stamps the samples and is the host's clock.
  RigImuLink(hal::ImuSource& inner, hal::can::FrameIo& rx, hal::sim::SimWorld* lockstep_world,
             hal::sim::SimWorld* timed_world)
      : inner_(inner), rx_(rx), world_(lockstep_world), timed_world_(timed_world) {}
  hal::ReadStatus read(est::ImuSample& sample, double timeout_s) override {
    const hal::ReadStatus s = inner_.read(sample, timeout_s);
    if (s == hal::ReadStatus::kSample && timed_world_ != nullptr)
      sample.host_t = timed_world_->noteReceived(sample.seq);
    if (world_ != nullptr && s == hal::ReadStatus::kSample && !detached_.load(std::memory_order_relaxed)) {
      world_->noteConsumed(sample.seq + 1);
    }
    return s;
  }
  /// Several units: this unit's trial has ended; draining its bus must not move the lockstep
  /// (which follows the furthest reader still in the trial).
  void detach() { detached_.store(true); }
  double hostNow() const override { return timed_world_ != nullptr ? timed_world_->hostNow() : inner_.hostNow(); }
  hal::ImuIntegrity integrity() const override { return inner_.integrity(); }
  std::optional<hal::ImuStatusReport> lastStatus() const override { return inner_.lastStatus(); }
  double sampleRate() const override { return inner_.sampleRate(); }
  std::string identity() const override { return inner_.identity(); }
  void interrupt() override { rx_.interrupt(); }

 private:
  hal::ImuSource& inner_;
  hal::can::FrameIo& rx_;
  hal::sim::SimWorld* world_;
  hal::sim::SimWorld* timed_world_;
  std::atomic<bool> detached_{false};
};

/// Records what crosses a FrameIo into a candump log in memory.
class LoggingFrameIo : public hal::can::FrameIo {
 public:
  explicit LoggingFrameIo(hal::can::FrameIo& inner) : inner_(inner) {}
  hal::can::IoStatus readFrame(struct can_frame& f, double& t, double timeout_s) override {
    const hal::can::IoStatus s = inner_.readFrame(f, t, timeout_s);
    if (s == hal::can::IoStatus::kFrame) log_ << hal::can::formatCandumpLine(f, t, "can0") << '\n';
    return s;
  }
  // The candump format has no CAN FD lines (docs/can-imu-protocol.md §9): an FD frame is passed on
  // but not logged; one of at most 8 bytes is.
  hal::can::IoStatus readFdFrame(struct canfd_frame& f, double& t, double timeout_s) override {
    const hal::can::IoStatus s = inner_.readFdFrame(f, t, timeout_s);
    if (s == hal::can::IoStatus::kFrame && f.len <= CAN_MAX_DLEN) {
      struct can_frame classic {};
      classic.can_id = f.can_id;
      classic.len = f.len;
      std::memcpy(classic.data, f.data, f.len);
      log_ << hal::can::formatCandumpLine(classic, t, "can0") << '\n';
    }
    return s;
  }
  void writeFrame(const struct can_frame& f) override { inner_.writeFrame(f); }
  void writeFrames(const struct can_frame* f, std::size_t n) override { inner_.writeFrames(f, n); }
  void writeFdFrames(const struct canfd_frame* f, std::size_t n) override { inner_.writeFdFrames(f, n); }
  void interrupt() override { inner_.interrupt(); }
  std::string describe() const override { return inner_.describe(); }
  std::uint64_t badInput() const override { return inner_.badInput(); }
  std::string take() {
    std::string s = log_.str();
    log_.str("");
    return s;
  }

 private:
  hal::can::FrameIo& inner_;
  std::ostringstream log_;
};

}  // namespace

struct SimulatedRig::Parts {
  std::unique_ptr<hal::sim::SimWorld> world;
  std::unique_ptr<hal::modbus::SimTurntableServer> server;
  std::unique_ptr<hal::Turntable> table;
  std::unique_ptr<hal::can::FdFrameIo> tx;
  std::unique_ptr<hal::can::FdFrameIo> rx;
  std::unique_ptr<LoggingFrameIo> logging;
  std::unique_ptr<hal::can::SimImu> sim_imu;
  std::unique_ptr<hal::can::CanImuSource> source;
  std::unique_ptr<RigImuLink> link;
  std::atomic<bool> pacing{false};
  std::thread pacer;
  // Several units: each bus (a router handing every frame to the receiver its filters pass) and
  // each unit's receiving socketpair, emulator, transport views, source and link.
  struct Bus {
    std::string name;
    std::vector<std::size_t> units;  // its units, in order
    std::unique_ptr<unit_detail::BusRouter> router;
  };
  struct Unit {
    std::size_t bus = 0;
    std::unique_ptr<hal::can::FdFrameIo> tx;  // the bus's end of its receiver
    std::unique_ptr<hal::can::FdFrameIo> rx;
    std::unique_ptr<unit_detail::OffsetFrameIo> out;
    std::unique_ptr<unit_detail::OffsetFrameIo> in;
    std::unique_ptr<hal::can::SimImu> sim_imu;
    std::unique_ptr<hal::can::CanImuSource> source;
    std::unique_ptr<RigImuLink> link;
  };
  std::vector<Bus> buses;
  std::vector<Unit> units;

  ~Parts() {
    // Producers first (the emulator uses the world and the tx end; the pacer the world), with the
    // lockstep off first: the consumer has stopped reading, and a producer waiting for it would
    // never join. Then the consumer side, then the driver (it sends stop) before its server, and
    // the world last.
    if (world) world->setLockstep(0);
    if (world) world->stopUnits();
    for (Unit& u : units) {
      if (u.sim_imu) u.sim_imu->stop();
    }
    for (Unit& u : units) u.sim_imu.reset();
    for (Unit& u : units) {
      u.link.reset();
      u.source.reset();
      u.in.reset();
      u.out.reset();
    }
    buses.clear();
    units.clear();
    if (sim_imu) sim_imu->stop();
    sim_imu.reset();
    pacing.store(false);
    if (pacer.joinable()) pacer.join();
    link.reset();
    source.reset();
    logging.reset();
    rx.reset();
    tx.reset();
    table.reset();
    server.reset();
    world.reset();
  }
};

namespace {

/// A turntable fault of the rig (an e-stop, a dropped link) fired from unit 0's emulator at its
/// sample: the world's own clock. A drive fault is the server's to schedule.
hal::can::SimImu::SampleFn withTableFaults(hal::can::SimImu::SampleFn next, const std::vector<SimFault>& faults,
                                           hal::sim::SimWorld& world, hal::modbus::SimTurntableServer* server,
                                           double rate) {
  for (const SimFault& f : faults) {
    if (f.kind == SimFault::Kind::kImuStall) continue;
    if (server == nullptr) throw std::logic_error("SimulatedRig: a turntable fault needs the served turntable");
    if (f.kind == SimFault::Kind::kDriveFault) {
      server->scheduleDriveFault(f.at_s);
      continue;
    }
    const auto at_seq = static_cast<std::uint64_t>(std::llround(f.at_s * rate));
    const bool drop = f.kind == SimFault::Kind::kTurntableDrop;
    hal::sim::SimWorld* w = &world;
    next = [next, w, server, at_seq, drop] {
      est::ImuSample s = next();
      if (s.seq == at_seq) {
        if (drop) {
          server->dropConnections();
        } else {
          w->withTable([](hal::sim::TableModel& t) { t.emergencyStop(); });
        }
      }
      return s;
    };
  }
  return next;
}

}  // namespace

void SimulatedRig::startUnits(Parts& p, const SimulatedRigConfig& config, const hal::sim::SimWorldConfig& c,
                              std::uint64_t lockstep_window) {
  // Every unit receives on a socketpair of its own, sized as the one IMU's rig's; the buses, in
  // the order their first unit names them, route each frame to the receiver its filters pass.
  for (std::size_t i = 0; i < config.units.size(); ++i) {
    const SimulatedUnitConfig& u = config.units[i];
    std::size_t b = 0;
    while (b < p.buses.size() && p.buses[b].name != u.bus) ++b;
    if (b == p.buses.size()) {
      p.buses.emplace_back();
      p.buses.back().name = u.bus;
    }
    p.buses[b].units.push_back(i);
    Parts::Unit unit;
    unit.bus = b;
    int fds[2];
    if (::socketpair(AF_UNIX, SOCK_STREAM, 0, fds) != 0) {
      throw hal::HalError(hal::HalErrorKind::kSystem, std::string("socketpair: ") + std::strerror(errno));
    }
    const int buffer_bytes = static_cast<int>(std::max<std::uint64_t>(65536, 2 * 7 * 16 * lockstep_window));
    ::setsockopt(fds[0], SOL_SOCKET, SO_SNDBUF, &buffer_bytes, sizeof buffer_bytes);
    const std::string what = "simulated IMU bus " + (u.bus.empty() ? std::string("(shared)") : "'" + u.bus + "'") +
                             ", unit " + std::to_string(i + 1) + "'s receiver (socketpair)";
    unit.tx = std::make_unique<hal::can::FdFrameIo>(fds[0], what);
    unit.rx = std::make_unique<hal::can::FdFrameIo>(fds[1], what);
    if (u.imu_profile && u.imu_profile->needsCanFd()) {
      unit.tx->enableCanFd();
      unit.rx->enableCanFd();
    }
    p.units.push_back(std::move(unit));
  }
  for (Parts::Bus& bus : p.buses) {
    std::vector<hal::can::FrameIo*> receivers;
    std::vector<std::vector<struct can_filter>> filters;
    for (const std::size_t i : bus.units) {
      receivers.push_back(p.units[i].tx.get());
      filters.push_back(unit_detail::unitCanFilters(config.units[i].imu_profile.get(), config.units[i].id_offset));
    }
    bus.router = std::make_unique<unit_detail::BusRouter>(std::move(receivers), std::move(filters));
  }
  hal::sim::SimWorld& world = *p.world;
  for (std::size_t i = 0; i < config.units.size(); ++i) {
    const SimulatedUnitConfig& u = config.units[i];
    Parts::Unit& unit = p.units[i];
    Parts::Bus& bus = p.buses[unit.bus];
    unit.out = std::make_unique<unit_detail::OffsetFrameIo>(bus.router->sender(), u.id_offset);
    unit.in = std::make_unique<unit_detail::OffsetFrameIo>(*unit.rx, u.id_offset);
    hal::can::SimImuConfig imu_config;
    imu_config.sample_rate = c.sample_rate;
    imu_config.profile = u.imu_profile;
    imu_config.samples_per_write = c.speed == 0.0 ? 16 : 1;
    hal::can::SimImu::SampleFn next;
    if (i == 0) {
      if (c.speed == 0.0) imu_config.source_would_wait = [&world] { return world.producerWouldWait(); };
      next = withTableFaults(hal::can::SimImu::fromWorld(world), config.faults, world, p.server.get(), c.sample_rate);
    } else {
      if (c.speed == 0.0) imu_config.source_would_wait = [&world, i] { return world.unitWouldWait(i); };
      next = [&world, i] { return world.nextUnitSample(i); };
    }
    std::vector<SimFault> stalls = u.faults;
    if (i == 0) stalls.insert(stalls.end(), config.faults.begin(), config.faults.end());
    for (const SimFault& f : stalls) {
      if (f.kind != SimFault::Kind::kImuStall) continue;
      const auto at_seq = static_cast<std::uint64_t>(std::llround(f.at_s * c.sample_rate));
      imu_config.faults.push_back({hal::can::FaultKind::kStallWall, at_seq, 0, f.duration_s, 0});
    }
    unit.sim_imu = std::make_unique<hal::can::SimImu>(*unit.out, next, imu_config);
    if (u.imu_profile) {
      unit.source = std::make_unique<hal::can::CanImuSource>(
          *unit.in, std::make_unique<hal::can::ProfileDecoder>(*u.imu_profile), c.sample_rate);
    } else {
      unit.source = std::make_unique<hal::can::CanImuSource>(*unit.in, c.sample_rate);
    }
    unit.link = std::make_unique<RigImuLink>(*unit.source, *unit.in, c.speed == 0.0 ? &world : nullptr, nullptr);
  }
  if (c.speed == 0.0) world.setLockstep(lockstep_window);
  for (Parts::Unit& unit : p.units) unit.sim_imu->start();
}

SimulatedRig::SimulatedRig(const SimulatedRigConfig& config) : parts_(std::make_unique<Parts>()) {
  Parts& p = *parts_;  // on a throw below, ~Parts tears down whatever was built
  hal::sim::SimWorldConfig c;
  c.site = config.site;
  c.errors = config.errors;
  c.sample_rate = config.sample_rate_hz;
  c.table_heading = config.table_heading_deg * kRadPerDeg;
  c.table_pitch = config.tilt_pitch_deg * kRadPerDeg;
  c.table_roll = config.tilt_roll_deg * kRadPerDeg;
  c.lever_arm = Eigen::Vector3d(config.lever_arm_m.data());
  c.mounting_misalignment = Eigen::Vector3d(config.misalignment_deg.data()) * kRadPerDeg;
  c.seed = config.seed;
  c.speed = config.speed;
  c.timing = config.timing;
  if (!config.units.empty()) {
    if (!config.imu || config.record_bus_log) {
      throw std::logic_error("SimulatedRig: several units need the IMU and no bus log");
    }
    const auto mounted = [](const SimulatedUnitConfig& u, hal::sim::SimUnitConfig& w) {
      w.errors = u.errors;
      w.lever_arm = Eigen::Vector3d(u.lever_arm_m.data());
      w.mounting_misalignment = Eigen::Vector3d(u.misalignment_deg.data()) * kRadPerDeg;
      w.seed = u.seed;
    };
    hal::sim::SimUnitConfig first;
    mounted(config.units.front(), first);
    c.errors = first.errors;
    c.lever_arm = first.lever_arm;
    c.mounting_misalignment = first.mounting_misalignment;
    c.seed = first.seed;
    for (std::size_t i = 1; i < config.units.size(); ++i) {
      hal::sim::SimUnitConfig w;
      mounted(config.units[i], w);
      c.extra_units.push_back(w);
    }
  }
  p.world = std::make_unique<hal::sim::SimWorld>(c);
  const bool timed = c.timing.enabled();
  // Timed, the world must run further ahead of its reader: a poll asks for the encoder up to the
  // delays' sum after the newest sample read (hal/sim_timing.h).
  const std::uint64_t lockstep_window =
      timed ? std::max<std::uint64_t>(kLockstepWindowSamples,
                                      static_cast<std::uint64_t>(std::ceil(kTimedLeadS * c.sample_rate)))
            : kLockstepWindowSamples;

  hal::modbus::RegisterProfile register_profile =
      config.register_profile ? *config.register_profile : hal::modbus::RegisterProfile::defaults();
  if (!c.timing.latch) {
    // A controller without the latch input: neither the server nor the driver has the registers.
    register_profile.latched_position_deg.reset();
    register_profile.latched_sync_counter.reset();
  }
  if (config.serve_turntable) {
    if (config.rtu) {
      p.server = std::make_unique<hal::modbus::SimTurntableServer>(hal::modbus::SimTurntableServer::RtuTag{}, *p.world,
                                                                   register_profile);
    } else {
      p.server = std::make_unique<hal::modbus::SimTurntableServer>(*p.world, register_profile, config.listen_host,
                                                                   config.listen_port);
    }
  }
  if (config.driver) {
    if (!p.server) throw std::logic_error("SimulatedRig: a driver needs the served turntable");
    TurntableConfig t = config.turntable;
    t.url = p.server->url();
    p.table = std::make_unique<hal::modbus::ModbusTurntable>(t.url, register_profile,
                                                             factory_detail::driverOptions(t, *config.driver));
  }

  if (!config.imu) {
    // A thread standing in for the IMU emulator advances the world's clock (at its pace).
    p.pacing.store(true);
    hal::sim::SimWorld* world = p.world.get();
    std::atomic<bool>* pacing = &p.pacing;
    p.pacer = std::thread([world, pacing] {
      while (pacing->load()) world->nextSample();
    });
    if (p.table) p.table->connect();
    return;
  }
  // The driver connects before the IMU starts: its connect() must not wait for a lockstep whose
  // consumer is not reading yet.
  if (p.table) p.table->connect();
  if (!config.units.empty()) {
    startUnits(p, config, c, lockstep_window);
    return;
  }

  // A stream socketpair carrying struct can_frame records (FdFrameIo reassembles them and reads
  // ahead in blocks). A SEQPACKET pair queues only net.unix.max_dgram_qlen (10) records, so the
  // two threads would hand over every sample or two. At speed max the world's lockstep bounds the
  // lead (kLockstepWindowSamples); the buffer must hold that whole window, or the producer would
  // block on the socket before the world reaches the lockstep point. Paced, the world runs behind
  // the wall and the buffer stays nearly empty.
  int fds[2];
  if (::socketpair(AF_UNIX, SOCK_STREAM, 0, fds) != 0) {
    throw hal::HalError(hal::HalErrorKind::kSystem, std::string("socketpair: ") + std::strerror(errno));
  }
  // Room for the whole window, twice over (six 16-byte records a sample, and the status frames).
  const int buffer_bytes = static_cast<int>(std::max<std::uint64_t>(65536, 2 * 7 * 16 * lockstep_window));
  ::setsockopt(fds[0], SOL_SOCKET, SO_SNDBUF, &buffer_bytes, sizeof buffer_bytes);
  p.tx = std::make_unique<hal::can::FdFrameIo>(fds[0], "simulated IMU bus (socketpair)");
  p.rx = std::make_unique<hal::can::FdFrameIo>(fds[1], "simulated IMU bus (socketpair)");
  if (config.imu_profile && config.imu_profile->needsCanFd()) {
    p.tx->enableCanFd();
    p.rx->enableCanFd();
  }
  hal::can::FrameIo* rx = p.rx.get();
  if (config.record_bus_log) {
    p.logging = std::make_unique<LoggingFrameIo>(*p.rx);
    rx = p.logging.get();
  }
  hal::can::SimImuConfig imu_config;
  imu_config.sample_rate = c.sample_rate;
  imu_config.profile = config.imu_profile;
  // At speed max nobody watches the wall clock: 16 samples per write; paced, every sample at once.
  imu_config.samples_per_write = c.speed == 0.0 ? 16 : 1;
  if (c.speed == 0.0) {
    hal::sim::SimWorld* world = p.world.get();
    imu_config.source_would_wait = [world] { return world->producerWouldWait(); };
  }
  hal::can::SimImu::SampleFn next = hal::can::SimImu::fromWorld(*p.world);
  for (const SimFault& f : config.faults) {
    const auto at_seq = static_cast<std::uint64_t>(std::llround(f.at_s * c.sample_rate));
    switch (f.kind) {
      case SimFault::Kind::kImuStall:
        imu_config.faults.push_back({hal::can::FaultKind::kStallWall, at_seq, 0, f.duration_s, 0});
        break;
      case SimFault::Kind::kDriveFault:
        if (!p.server) throw std::logic_error("SimulatedRig: a drive fault needs the served turntable");
        p.server->scheduleDriveFault(f.at_s);
        break;
      case SimFault::Kind::kTurntableDrop:
      case SimFault::Kind::kEmergencyStop: {
        if (!p.server) throw std::logic_error("SimulatedRig: a turntable fault needs the served turntable");
        // Fired from the IMU thread at that sample: the world's own clock, not the wall's.
        hal::sim::SimWorld* world = p.world.get();
        hal::modbus::SimTurntableServer* server = p.server.get();
        const bool drop = f.kind == SimFault::Kind::kTurntableDrop;
        next = [next, world, server, at_seq, drop] {
          est::ImuSample s = next();
          if (s.seq == at_seq) {
            if (drop) {
              server->dropConnections();
            } else {
              world->withTable([](hal::sim::TableModel& t) { t.emergencyStop(); });
            }
          }
          return s;
        };
        break;
      }
    }
  }
  p.sim_imu = std::make_unique<hal::can::SimImu>(*p.tx, next, imu_config);
  if (config.imu_profile) {
    p.source = std::make_unique<hal::can::CanImuSource>(
        *rx, std::make_unique<hal::can::ProfileDecoder>(*config.imu_profile), c.sample_rate);
  } else {
    p.source = std::make_unique<hal::can::CanImuSource>(*rx, c.sample_rate);
  }
  p.link = std::make_unique<RigImuLink>(*p.source, *rx, c.speed == 0.0 ? p.world.get() : nullptr,
                                        timed ? p.world.get() : nullptr);
  if (c.speed == 0.0) p.world->setLockstep(lockstep_window);
  p.sim_imu->start();
}

SimulatedRig::~SimulatedRig() = default;

hal::Turntable& SimulatedRig::turntable() {
  if (!parts_->table) throw std::logic_error("SimulatedRig: no turntable driver in this rig");
  return *parts_->table;
}

ImuLink& SimulatedRig::imu() {
  if (!parts_->units.empty()) return *parts_->units.front().link;
  if (!parts_->link) throw std::logic_error("SimulatedRig: no IMU in this rig");
  return *parts_->link;
}

int SimulatedRig::imuCount() const {
  return parts_->units.empty() ? 1 : static_cast<int>(parts_->units.size());
}

ImuLink& SimulatedRig::imu(int unit) {
  if (parts_->units.empty()) {
    if (unit != 0) throw std::out_of_range("SimulatedRig: one IMU, no unit " + std::to_string(unit));
    return imu();
  }
  return *parts_->units.at(static_cast<std::size_t>(unit)).link;
}

void SimulatedRig::unitDone(int unit) {
  if (parts_->units.empty()) return;
  parts_->units.at(static_cast<std::size_t>(unit)).link->detach();
}

std::string SimulatedRig::serverUrl() const {
  return parts_->server ? parts_->server->url() : std::string();
}
std::string SimulatedRig::serverHost() const {
  return parts_->server ? parts_->server->host() : std::string();
}
int SimulatedRig::serverPort() const {
  return parts_->server ? parts_->server->port() : 0;
}

std::string SimulatedRig::takeBusLog() {
  return parts_->logging ? parts_->logging->take() : std::string();
}

hal::sim::SimTimingConfig simulatedTiming(const SimTimingPlan& plan) {
  using nf::units::kMillisecond;
  hal::sim::SimTimingConfig t;
  t.latch = plan.latch;
  t.request = {plan.request_mean_ms * kMillisecond, plan.request_jitter_ms * kMillisecond};
  t.response = {plan.response_mean_ms * kMillisecond, plan.response_jitter_ms * kMillisecond};
  t.spike_probability = plan.spike_probability;
  t.spike_s = plan.spike_ms * kMillisecond;
  t.rtu_baud = plan.rtu_baud;
  t.imu_clock_offset_ppm = plan.imu_clock_offset_ppm;
  t.imu_clock_drift_ppm_h = plan.imu_clock_drift_ppm_h;
  t.can_latency_s = plan.can_latency_ms * kMillisecond;
  t.can_jitter_s = plan.can_jitter_ms * kMillisecond;
  t.burst_period_s = plan.burst_period_s;
  t.burst_samples = static_cast<std::size_t>(plan.burst_samples);
  return t;
}

}  // namespace nf::bench
