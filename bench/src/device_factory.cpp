#include "nf/bench/device_factory.h"

#include <sys/socket.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "nf/bench/parameter_file.h"
#include "nf/core/units.h"
#include "nf/hal/can/can_imu_source.h"
#include "nf/hal/can/candump.h"
#include "nf/hal/can/frame_io.h"
#include "nf/hal/can/imu_profile.h"
#include "nf/hal/can/profile_codec.h"
#include "nf/hal/can/sim_imu.h"
#include "nf/hal/can/slcan.h"
#include "nf/hal/hal_error.h"
#include "nf/hal/modbus/modbus_turntable.h"
#include "nf/hal/modbus/register_profile.h"
#include "nf/hal/modbus/sim_turntable_server.h"
#include "nf/hal/sim/sim_world.h"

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

std::string resolve(const std::string& path, const std::string& dir) {
  if (path.empty() || path == "-" || dir.empty() || std::filesystem::path(path).is_absolute()) return path;
  return (std::filesystem::path(dir) / path).string();
}

std::string hz(double v) {
  std::ostringstream o;
  o << v;
  return o.str();
}

hal::modbus::ModbusTurntableOptions driverOptions(const TurntableConfig& t, TurntableUse use) {
  hal::modbus::ModbusTurntableOptions o;
  switch (use) {
    case TurntableUse::kTrial:
      o.response_timeout = std::chrono::milliseconds(t.response_timeout_ms);
      o.read_reconnects = false;
      o.reconnect_attempts = 1;
      o.connect_timeout = std::chrono::milliseconds(500);
      break;
    case TurntableUse::kJog:
      o.response_timeout = std::chrono::milliseconds(t.response_timeout_ms);
      o.connect_timeout = std::chrono::milliseconds(t.response_timeout_ms);
      o.stop_on_close = false;
      o.reconnect_attempts = 1;
      break;
    case TurntableUse::kPanel:
      break;
  }
  return o;
}

/// An ImuSource over a transport it owns.
class OwnedImuLink final : public ImuLink {
 public:
  OwnedImuLink(std::unique_ptr<hal::can::FrameIo> io, std::shared_ptr<const hal::can::ImuProfile> profile,
               double sample_rate_hz)
      : io_(std::move(io)), profile_(std::move(profile)) {
    if (profile_) {
      source_ = std::make_unique<hal::can::CanImuSource>(*io_, std::make_unique<hal::can::ProfileDecoder>(*profile_),
                                                         sample_rate_hz);
    } else {
      source_ = std::make_unique<hal::can::CanImuSource>(*io_, sample_rate_hz);
    }
  }
  hal::ReadStatus read(est::ImuSample& sample, double timeout_s) override { return source_->read(sample, timeout_s); }
  hal::ImuIntegrity integrity() const override { return source_->integrity(); }
  std::optional<hal::ImuStatusReport> lastStatus() const override { return source_->lastStatus(); }
  double sampleRate() const override { return source_->sampleRate(); }
  std::string identity() const override { return source_->identity(); }
  void interrupt() override { io_->interrupt(); }

 private:
  std::unique_ptr<hal::can::FrameIo> io_;
  std::shared_ptr<const hal::can::ImuProfile> profile_;  // the decoder keeps a reference into it
  std::unique_ptr<hal::can::CanImuSource> source_;
};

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
    if (world_ != nullptr && s == hal::ReadStatus::kSample) world_->noteConsumed(sample.seq + 1);
    return s;
  }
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

SimFault parseSimFault(const std::string& text) {
  std::vector<std::string> parts;
  std::stringstream ss(text);
  for (std::string p; std::getline(ss, p, ':');) parts.push_back(p);
  auto number = [&](std::size_t i, const char* what) {
    if (i >= parts.size()) throw ConfigError("--sim-fault '" + text + "': missing " + what, "--sim-fault");
    try {
      std::size_t used = 0;
      const double v = std::stod(parts[i], &used);
      if (used != parts[i].size() || !std::isfinite(v) || v < 0) throw std::invalid_argument("");
      return v;
    } catch (const std::exception&) {
      throw ConfigError("--sim-fault '" + text + "': " + what + " '" + parts[i] + "' is not a number >= 0",
                        "--sim-fault");
    }
  };
  SimFault f;
  if (parts.empty()) throw ConfigError("--sim-fault: empty", "--sim-fault");
  const std::string& kind = parts[0];
  std::size_t expected = 3;
  if (kind == "imu-stall") {
    f.kind = SimFault::Kind::kImuStall;
    expected = 4;
  } else if (kind == "turntable-drop") {
    f.kind = SimFault::Kind::kTurntableDrop;
  } else if (kind == "estop") {
    f.kind = SimFault::Kind::kEmergencyStop;
  } else if (kind == "drive-fault") {
    f.kind = SimFault::Kind::kDriveFault;
  } else {
    throw ConfigError(
        "--sim-fault '" + text + "': kind '" + kind + "' is not one of imu-stall, turntable-drop, estop, drive-fault",
        "--sim-fault");
  }
  f.trial_index = static_cast<int>(number(1, "trial index"));
  f.at_s = number(2, "time [s]");
  if (expected == 4) f.duration_s = number(3, "stall [s]");
  if (parts.size() != expected)
    throw ConfigError("--sim-fault '" + text + "': expected " + std::to_string(expected) + " fields", "--sim-fault");
  return f;
}

std::shared_ptr<const hal::modbus::RegisterProfile> loadRegisterProfile(const TurntableConfig& t, TurntableUse use,
                                                                        const std::string& plan_dir) {
  hal::modbus::RegisterProfile p = t.profile.empty() ? hal::modbus::RegisterProfile::defaults()
                                                     : hal::modbus::RegisterProfile::load(resolve(t.profile, plan_dir));
  if (use == TurntableUse::kTrial) {
    p.watchdog_timeout_ms = static_cast<std::uint16_t>(t.watchdog_timeout_ms);
    // The profile's own rule (heartbeat at most half the timeout, docs/turntable-modbus.md) on the
    // plan's timeout: refused with both fields named, never a heartbeat changed behind the plan.
    p.validate("devices.turntable.watchdog_timeout_ms = " + std::to_string(t.watchdog_timeout_ms) +
               " with register profile '" + p.name + "'");
  }
  return std::make_shared<const hal::modbus::RegisterProfile>(std::move(p));
}

std::unique_ptr<hal::Turntable> openTurntable(const TurntableConfig& config, TurntableUse use,
                                              const std::string& plan_dir,
                                              std::shared_ptr<const hal::modbus::RegisterProfile> profile) {
  if (!profile) profile = loadRegisterProfile(config, use, plan_dir);
  return std::make_unique<hal::modbus::ModbusTurntable>(config.url, *profile, driverOptions(config, use));
}

ImuProfileSummary describeImuProfile(const hal::can::ImuProfile& profile) {
  return {profile.name, profile.sample_rate_hz, profile.dbc_path};
}

std::string unknownFramesSummary(const hal::ImuIntegrity& integrity) {
  return hal::can::unknownFramesSummary(integrity);
}

std::shared_ptr<const hal::can::ImuProfile> loadImuProfile(const ImuConfig& c, const std::string& plan_dir,
                                                           const ImuNames& names) {
  if (c.profile.empty()) return nullptr;
  std::shared_ptr<const hal::can::ImuProfile> p;
  try {
    p = std::make_shared<const hal::can::ImuProfile>(hal::can::loadImuProfile(resolve(c.profile, plan_dir)));
  } catch (const hal::can::ProfileError& e) {
    throw ConfigError(names.profile + ": " + e.what(), names.profile);
  }
  if (c.sample_rate_hz != 0.0 && p->sample_rate_hz != c.sample_rate_hz) {
    throw ConfigError(names.rate + ": " + hz(c.sample_rate_hz) + " Hz, but the IMU profile " + c.profile + " says " +
                          hz(p->sample_rate_hz) + " Hz",
                      names.rate);
  }
  return p;
}

std::unique_ptr<ImuLink> openImu(const ImuConfig& c, const std::string& plan_dir, const ImuNames& names,
                                 std::shared_ptr<const hal::can::ImuProfile> profile) {
  if (!profile) profile = loadImuProfile(c, plan_dir, names);
  double rate = c.sample_rate_hz;
  if (rate == 0.0) rate = profile ? profile->sample_rate_hz : 100.0;
  const bool fd = profile && profile->needsCanFd();
  if (fd && c.kind != ImuKind::kSocketCan) {
    throw ConfigError(names.source + ": the profile needs CAN FD, which only socketcan carries", names.source);
  }
  std::unique_ptr<hal::can::FrameIo> io;
  switch (c.kind) {
    case ImuKind::kSocketCan: {
      // The native acceptance filter passes only 0x100..0x107; a profile's ids are its own.
      auto socket =
          hal::can::openSocketCan(c.interface, hal::can::SocketApi::system(),
                                  profile ? hal::can::profileCanFilters(*profile) : hal::can::nativeCanFilters());
      if (fd) socket->enableCanFd();
      io = std::move(socket);
      break;
    }
    case ImuKind::kSlcan: {
      hal::can::SlcanOptions o;
      o.bitrate = c.bitrate;
      io = hal::can::openSlcan(c.port, o);
      break;
    }
    case ImuKind::kCandump:
      io = std::make_unique<hal::can::CandumpReplayIo>(resolve(c.file, plan_dir));
      break;
    case ImuKind::kSimulated:
      throw ConfigError(names.source + ": a simulated IMU needs the simulated turntable (run with --sim)",
                        names.source);
  }
  return std::make_unique<OwnedImuLink>(std::move(io), std::move(profile), rate);
}

// ---------------------------------------------------------------------------------------------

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

  ~Parts() {
    // Producers first (the emulator uses the world and the tx end; the pacer the world), with the
    // lockstep off first: the consumer has stopped reading, and a producer waiting for it would
    // never join. Then the consumer side, then the driver (it sends stop) before its server, and
    // the world last.
    if (world) world->setLockstep(0);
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
    p.table = std::make_unique<hal::modbus::ModbusTurntable>(t.url, register_profile, driverOptions(t, *config.driver));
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
  if (!parts_->link) throw std::logic_error("SimulatedRig: no IMU in this rig");
  return *parts_->link;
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

bool runsSimulated(const CampaignPlan& plan, bool force_simulated) {
  return force_simulated ||
         (plan.devices.turntable.kind == TurntableKind::kSimulated && plan.devices.imu.kind == ImuKind::kSimulated);
}

}  // namespace nf::bench
