#include "nf/bench/device_session.h"

#include <linux/can/raw.h>
#include <sys/socket.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <sstream>

#include "nf/hal/can/can_imu_source.h"
#include "nf/hal/can/candump.h"
#include "nf/hal/can/frame_io.h"
#include "nf/hal/can/imu_profile.h"
#include "nf/hal/can/profile_codec.h"
#include "nf/hal/can/sim_imu.h"
#include "nf/hal/can/slcan.h"
#include "nf/hal/device_url.h"
#include "nf/hal/hal_error.h"
#include "nf/hal/modbus/modbus_turntable.h"
#include "nf/hal/modbus/sim_turntable_server.h"
#include "nf/hal/sim/sim_world.h"

namespace nf::bench {
namespace {

constexpr double kDeg = 3.141592653589793 / 180.0;

std::string resolve(const std::string& path, const std::string& dir) {
  if (path.empty() || std::filesystem::path(path).is_absolute()) return path;
  return (std::filesystem::path(dir) / path).string();
}

// The plan's IMU profile, or nullptr for the native protocol.
std::shared_ptr<const hal::can::ImuProfile> imuProfileOf(const ImuConfig& c, const std::string& plan_dir) {
  if (c.profile.empty()) return nullptr;
  std::shared_ptr<const hal::can::ImuProfile> p;
  try {
    p = std::make_shared<const hal::can::ImuProfile>(hal::can::loadImuProfile(resolve(c.profile, plan_dir)));
  } catch (const hal::can::ProfileError& e) {
    throw ConfigError(std::string("campaign.devices.imu.profile: ") + e.what());
  }
  if (p->sample_rate_hz != c.sample_rate_hz) {
    // The plan's rate drives the simulated world and the trial's schedule; the profile's is the
    // IMU's own. Two different numbers can only be a mistake.
    auto hz = [](double v) {
      std::ostringstream o;
      o << v;
      return o.str();
    };
    throw ConfigError("campaign.devices.imu.sample_rate_hz: " + hz(c.sample_rate_hz) + " Hz, but the IMU profile " +
                      c.profile + " says " + hz(p->sample_rate_hz) + " Hz");
  }
  return p;
}

std::unique_ptr<hal::can::CanImuSource> makeImuSource(hal::can::FrameIo& io,
                                                      const std::shared_ptr<const hal::can::ImuProfile>& profile,
                                                      double sample_rate_hz) {
  if (!profile) return std::make_unique<hal::can::CanImuSource>(io, sample_rate_hz);
  return std::make_unique<hal::can::CanImuSource>(io, std::make_unique<hal::can::ProfileDecoder>(*profile),
                                                  sample_rate_hz);
}

hal::modbus::RegisterProfile profileOf(const TurntableConfig& t, const std::string& plan_dir) {
  hal::modbus::RegisterProfile p = t.profile.empty() ? hal::modbus::RegisterProfile::defaults()
                                                     : hal::modbus::RegisterProfile::load(resolve(t.profile, plan_dir));
  p.watchdog_timeout_ms = static_cast<std::uint16_t>(t.watchdog_timeout_ms);
  if (p.watchdog_timeout_ms != 0 && p.heartbeat_period_ms > p.watchdog_timeout_ms / 2) {
    p.heartbeat_period_ms = static_cast<std::uint16_t>(std::max(1, p.watchdog_timeout_ms / 4));
  }
  return p;
}

hal::modbus::ModbusTurntableOptions driverOptions(const TurntableConfig& t) {
  hal::modbus::ModbusTurntableOptions o;
  o.response_timeout = std::chrono::milliseconds(t.response_timeout_ms);
  // A link lost mid-trial must fail the trial (the table may have stopped on its watchdog), not
  // be papered over by a silent reconnect; the runner reconnects in recover().
  o.read_reconnects = false;
  // One connect attempt per call, briefly: the runner's suspension retries every 0.5 s itself,
  // and a recovery attempt must not hold off Ctrl-C for the driver's whole backoff (seconds).
  o.reconnect_attempts = 1;
  o.connect_timeout = std::chrono::milliseconds(500);
  return o;
}

// Seeds of the simulated world: one per (trial, attempt), so a trial's draw is independent of the
// others and a resumed campaign re-runs an interrupted trial on the same draw.
std::uint64_t trialSeed(std::uint64_t campaign_seed, int index, int attempt) {
  std::uint64_t z = campaign_seed + 0x9e3779b97f4a7c15ULL * static_cast<std::uint64_t>(index + 1) +
                    0xbf58476d1ce4e5b9ULL * static_cast<std::uint64_t>(attempt);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

// How far the simulated world may run ahead of the trial at speed max (samples). It is also the
// simulated table's command latency in IMU time: 0.32 s at 200 Hz, 0.64 s at 100 Hz, like a real
// drive's, and long enough that the producer writes whole batches between hand-overs.
constexpr std::uint64_t kLockstepWindowSamples = 64;

/// Tells the simulated world how far the trial has read, so the world's lockstep can hold it to a
/// fixed lead (hal/sim/sim_world.h).
class LockstepImuSource : public hal::ImuSource {
 public:
  LockstepImuSource(hal::ImuSource& inner, hal::sim::SimWorld& world) : inner_(inner), world_(world) {}
  hal::ReadStatus read(est::ImuSample& sample, double timeout_s) override {
    const hal::ReadStatus s = inner_.read(sample, timeout_s);
    if (s == hal::ReadStatus::kSample) world_.noteConsumed(sample.seq + 1);
    return s;
  }
  hal::ImuIntegrity integrity() const override { return inner_.integrity(); }
  std::optional<hal::ImuStatusReport> lastStatus() const override { return inner_.lastStatus(); }
  double sampleRate() const override { return inner_.sampleRate(); }
  std::string identity() const override { return inner_.identity(); }

 private:
  hal::ImuSource& inner_;
  hal::sim::SimWorld& world_;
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

class SimulatedSession : public DeviceSession {
 public:
  SimulatedSession(const CampaignPlan& plan, const est::Parameters& params, const std::string& plan_dir,
                   const SessionOptions& options)
      : plan_(plan),
        params_(params),
        options_(options),
        profile_(profileOf(plan.devices.turntable, plan_dir)),
        imu_profile_(imuProfileOf(plan.devices.imu, plan_dir)) {}
  ~SimulatedSession() override { teardown(); }

  void beginTrial(const TrialSpec& spec, int attempt) override {
    teardown();
    hal::sim::SimWorldConfig c;
    c.site = params_.site;
    c.errors = params_.imu;
    c.sample_rate = plan_.devices.imu.sample_rate_hz;
    c.table_heading = plan_.bench.table_heading_deg * kDeg;
    c.table_pitch = plan_.bench.tilt_pitch_deg * kDeg;
    c.table_roll = plan_.bench.tilt_roll_deg * kDeg;
    c.seed = trialSeed(plan_.devices.simulation.seed, spec.index, attempt);
    c.speed = plan_.devices.simulation.speed;
    world_ = std::make_unique<hal::sim::SimWorld>(c);

    const hal::ModbusUrl listen = hal::ModbusUrl::parse(plan_.devices.turntable.url, hal::UrlUse::kListen);
    server_ = std::make_unique<hal::modbus::SimTurntableServer>(*world_, profile_, listen.host, listen.port);
    table_ = std::make_unique<hal::modbus::ModbusTurntable>(server_->url(), profile_,
                                                            driverOptions(plan_.devices.turntable));
    table_->connect();

    // A stream socketpair carrying struct can_frame records (FdFrameIo reassembles them and reads
    // ahead in blocks). A SEQPACKET pair queues only net.unix.max_dgram_qlen (10) records, so the
    // two threads would hand over every sample or two. At speed max the world's lockstep bounds
    // the lead (kLockstepWindowSamples); the buffer must hold that whole window, or the producer
    // would block on the socket before the world reaches the lockstep point. Paced, the world runs
    // behind the wall and the buffer stays nearly empty.
    int fds[2];
    if (::socketpair(AF_UNIX, SOCK_STREAM, 0, fds) != 0) {
      throw hal::HalError(hal::HalErrorKind::kSystem, std::string("socketpair: ") + std::strerror(errno));
    }
    const int buffer_bytes = 65536;
    ::setsockopt(fds[0], SOL_SOCKET, SO_SNDBUF, &buffer_bytes, sizeof buffer_bytes);
    tx_ = std::make_unique<hal::can::FdFrameIo>(fds[0], "simulated IMU bus (socketpair)");
    rx_ = std::make_unique<hal::can::FdFrameIo>(fds[1], "simulated IMU bus (socketpair)");
    if (imu_profile_ && imu_profile_->needsCanFd()) {
      tx_->enableCanFd();
      rx_->enableCanFd();
    }
    hal::can::FrameIo* rx = rx_.get();
    if (options_.record_bus_log) {
      logging_ = std::make_unique<LoggingFrameIo>(*rx_);
      rx = logging_.get();
    }
    hal::can::SimImuConfig imu_config;
    imu_config.sample_rate = c.sample_rate;
    imu_config.profile = imu_profile_;
    // At speed max nobody watches the wall clock: 16 samples per write; paced, every sample at once.
    imu_config.samples_per_write = c.speed == 0.0 ? 16 : 1;
    if (c.speed == 0.0) {
      hal::sim::SimWorld* world = world_.get();
      imu_config.source_would_wait = [world] { return world->producerWouldWait(); };
    }
    hal::can::SimImu::SampleFn next = hal::can::SimImu::fromWorld(*world_);
    for (const SimFault& f : options_.sim_faults) {
      if (f.trial_index != spec.index || attempt != 1) continue;
      const auto at_seq = static_cast<std::uint64_t>(std::llround(f.at_s * c.sample_rate));
      switch (f.kind) {
        case SimFault::Kind::kImuStall:
          imu_config.faults.push_back({hal::can::FaultKind::kStallWall, at_seq, 0, f.duration_s, 0});
          break;
        case SimFault::Kind::kDriveFault:
          server_->scheduleDriveFault(f.at_s);
          break;
        case SimFault::Kind::kTurntableDrop:
        case SimFault::Kind::kEmergencyStop: {
          // Fired from the IMU thread at that sample: the world's own clock, not the wall's.
          hal::sim::SimWorld* world = world_.get();
          hal::modbus::SimTurntableServer* server = server_.get();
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
    sim_imu_ = std::make_unique<hal::can::SimImu>(*tx_, next, imu_config);
    imu_ = makeImuSource(*rx, imu_profile_, c.sample_rate);
    if (c.speed == 0.0) {
      lockstep_imu_ = std::make_unique<LockstepImuSource>(*imu_, *world_);
      // On only now: the driver's connect() above must not wait for an IMU that is not running.
      world_->setLockstep(kLockstepWindowSamples);
    }
    sim_imu_->start();
  }

  void endTrial() override {
    if (logging_) bus_log_ = logging_->take();
    teardown();
  }

  bool recover(std::string& why) override {
    if (!world_) return true;  // the next beginTrial builds a fresh simulation
    try {
      est::ImuSample s;
      if (imu().read(s, 0.2) != hal::ReadStatus::kSample) {
        why = "simulated IMU still silent";
        return false;
      }
      if (!table_->isConnected()) table_->connect();
      table_->status();
      return true;
    } catch (const std::exception& e) {
      why = e.what();
      return false;
    }
  }

  hal::Turntable& turntable() override { return *table_; }
  hal::ImuSource& imu() override {
    if (lockstep_imu_) return *lockstep_imu_;
    return *imu_;
  }
  std::optional<double> truthTableHeading() const override { return plan_.bench.table_heading_deg * kDeg; }
  std::vector<db::DeviceIdentity> identities() const override {
    return {{"turntable", "simulated turntable (libmodbus server on loopback, profile " + profile_.name + ")"},
            {"imu", "simulated CAN IMU (" +
                        (imu_profile_ ? "profile " + imu_profile_->name : std::string("docs/can-imu-protocol.md")) +
                        " frames over a socketpair, " + std::to_string(plan_.devices.imu.sample_rate_hz) + " Hz)"}};
  }
  std::optional<db::BusLog> takeBusLog() override {
    if (bus_log_.empty()) return std::nullopt;
    db::BusLog log;
    log.format = "candump-l";
    log.data.assign(bus_log_.begin(), bus_log_.end());
    bus_log_.clear();
    return log;
  }

 private:
  void teardown() {
    // Stop the producer first (it uses the world and the tx end), then the consumer side, then
    // the table driver (it sends stop) before its server, and the world last. The lockstep goes
    // off first: the consumer has stopped reading, and a producer waiting for it would never join.
    if (world_) world_->setLockstep(0);
    if (sim_imu_) sim_imu_->stop();
    sim_imu_.reset();
    lockstep_imu_.reset();
    imu_.reset();
    logging_.reset();
    rx_.reset();
    tx_.reset();
    table_.reset();
    server_.reset();
    world_.reset();
  }

  const CampaignPlan& plan_;
  est::Parameters params_;
  SessionOptions options_;
  hal::modbus::RegisterProfile profile_;
  std::shared_ptr<const hal::can::ImuProfile> imu_profile_;
  std::unique_ptr<hal::sim::SimWorld> world_;
  std::unique_ptr<hal::modbus::SimTurntableServer> server_;
  std::unique_ptr<hal::modbus::ModbusTurntable> table_;
  std::unique_ptr<hal::can::FdFrameIo> tx_;
  std::unique_ptr<hal::can::FdFrameIo> rx_;
  std::unique_ptr<LoggingFrameIo> logging_;
  std::unique_ptr<hal::can::SimImu> sim_imu_;
  std::unique_ptr<hal::can::CanImuSource> imu_;
  std::unique_ptr<LockstepImuSource> lockstep_imu_;
  std::string bus_log_;
};

class HardwareSession : public DeviceSession {
 public:
  HardwareSession(const CampaignPlan& plan, const std::string& plan_dir, const SessionOptions& options)
      : plan_(plan), plan_dir_(plan_dir), options_(options), imu_profile_(imuProfileOf(plan.devices.imu, plan_dir)) {
    if (plan.devices.turntable.kind != TurntableKind::kModbus) {
      throw ConfigError("campaign.devices.turntable.kind: 'simulated' needs the simulated IMU too (or run with --sim)");
    }
    table_ = std::make_unique<hal::modbus::ModbusTurntable>(
        plan.devices.turntable.url, profileOf(plan.devices.turntable, plan_dir), driverOptions(plan.devices.turntable));
  }

  void beginTrial(const TrialSpec&, int) override {
    if (!table_->isConnected()) table_->connect();
    if (plan_.devices.imu.kind == ImuKind::kCandump) {
      // From the start of the log for every trial (and retry): the same data, the same trial.
      imu_.reset();
      io_.reset();
    }
    if (!imu_) openImu();
  }

  std::optional<std::string> replayedLog() const override {
    if (plan_.devices.imu.kind != ImuKind::kCandump) return std::nullopt;
    return resolve(plan_.devices.imu.file, plan_dir_);
  }

  bool recover(std::string& why) override {
    try {
      if (!table_->isConnected()) table_->connect();
      const hal::TurntableStatus st = table_->status();
      if (st.has(hal::status_bit::kFault) || st.has(hal::status_bit::kEstop)) {
        why = std::string("turntable fault latched: ") + hal::toString(st.fault) + " (clear it on the controller)";
        return false;
      }
      if (!imu_) openImu();
      est::ImuSample s;
      if (imu_->read(s, 0.3) != hal::ReadStatus::kSample) {
        why = "IMU silent";
        return false;
      }
      return true;
    } catch (const std::exception& e) {
      why = e.what();
      imu_.reset();
      io_.reset();
      return false;
    }
  }

  hal::Turntable& turntable() override { return *table_; }
  hal::ImuSource& imu() override { return *imu_; }
  std::vector<db::DeviceIdentity> identities() const override {
    return {{"turntable", table_->identity()}, {"imu", imuDescription()}};
  }
  std::vector<std::string> exclusiveResources() const override {
    std::vector<std::string> r{"turntable:" + plan_.devices.turntable.url};
    const ImuConfig& c = plan_.devices.imu;
    // A replayed log can be read by any number of processes; a bus interface or serial port not.
    if (c.kind == ImuKind::kSocketCan) r.push_back("imu:socketcan:" + c.interface);
    if (c.kind == ImuKind::kSlcan) r.push_back("imu:slcan:" + c.port);
    return r;
  }

 private:
  std::string imuDescription() const {
    const ImuConfig& c = plan_.devices.imu;
    switch (c.kind) {
      case ImuKind::kSocketCan:
        return "CAN IMU on SocketCAN " + c.interface;
      case ImuKind::kSlcan:
        return "CAN IMU on SLCAN " + c.port;
      case ImuKind::kCandump:
        return "CAN IMU replayed from " + c.file;
      case ImuKind::kSimulated:
        return "simulated";
    }
    return "?";
  }

  void openImu() {
    const ImuConfig& c = plan_.devices.imu;
    switch (c.kind) {
      case ImuKind::kSocketCan: {
        auto socket = hal::can::openSocketCan(c.interface);
        if (imu_profile_) {
          // The native acceptance filter passes only 0x100..0x107; a profile's ids are its own.
          const struct can_filter all { 0, 0 };
          if (::setsockopt(socket->fd(), SOL_CAN_RAW, CAN_RAW_FILTER, &all, sizeof all) != 0) {
            throw hal::HalError(hal::HalErrorKind::kSystem,
                                "setsockopt(CAN_RAW_FILTER) on " + c.interface + ": " + std::strerror(errno));
          }
        }
        if (imu_profile_ && imu_profile_->needsCanFd()) socket->enableCanFd();
        io_ = std::move(socket);
        break;
      }
      case ImuKind::kSlcan: {
        hal::can::SlcanOptions o;
        o.bitrate = c.bitrate;
        io_ = hal::can::openSlcan(c.port, o);
        break;
      }
      case ImuKind::kCandump:
        io_ = std::make_unique<hal::can::CandumpReplayIo>(resolve(c.file, plan_dir_));
        break;
      case ImuKind::kSimulated:
        throw ConfigError("campaign.devices.imu.kind: a simulated IMU needs the simulated turntable (run with --sim)");
    }
    imu_ = makeImuSource(*io_, imu_profile_, c.sample_rate_hz);
  }

  const CampaignPlan& plan_;
  std::string plan_dir_;
  SessionOptions options_;
  std::shared_ptr<const hal::can::ImuProfile> imu_profile_;
  std::unique_ptr<hal::modbus::ModbusTurntable> table_;
  std::unique_ptr<hal::can::FrameIo> io_;
  std::unique_ptr<hal::can::CanImuSource> imu_;
};

}  // namespace

SimFault parseSimFault(const std::string& text) {
  std::vector<std::string> parts;
  std::stringstream ss(text);
  for (std::string p; std::getline(ss, p, ':');) parts.push_back(p);
  auto number = [&](std::size_t i, const char* what) {
    if (i >= parts.size()) throw ConfigError("--sim-fault '" + text + "': missing " + what);
    try {
      std::size_t used = 0;
      const double v = std::stod(parts[i], &used);
      if (used != parts[i].size() || !std::isfinite(v) || v < 0) throw std::invalid_argument("");
      return v;
    } catch (const std::exception&) {
      throw ConfigError("--sim-fault '" + text + "': " + what + " '" + parts[i] + "' is not a number >= 0");
    }
  };
  SimFault f;
  if (parts.empty()) throw ConfigError("--sim-fault: empty");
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
    throw ConfigError("--sim-fault '" + text + "': kind '" + kind +
                      "' is not one of imu-stall, turntable-drop, estop, drive-fault");
  }
  f.trial_index = static_cast<int>(number(1, "trial index"));
  f.at_s = number(2, "time [s]");
  if (expected == 4) f.duration_s = number(3, "stall [s]");
  if (parts.size() != expected)
    throw ConfigError("--sim-fault '" + text + "': expected " + std::to_string(expected) + " fields");
  return f;
}

std::unique_ptr<DeviceSession> openDeviceSession(const CampaignPlan& plan, const est::Parameters& params,
                                                 const std::string& plan_dir, bool force_simulated,
                                                 const SessionOptions& options) {
  const bool simulated = force_simulated || (plan.devices.turntable.kind == TurntableKind::kSimulated &&
                                             plan.devices.imu.kind == ImuKind::kSimulated);
  if (simulated) return std::make_unique<SimulatedSession>(plan, params, plan_dir, options);
  return std::make_unique<HardwareSession>(plan, plan_dir, options);
}

}  // namespace nf::bench
