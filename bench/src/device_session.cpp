#include "nf/bench/device_session.h"
#include "nf/bench/turntable_lock.h"

#include <filesystem>

#include "nf/bench/device_factory.h"
#include "nf/core/units.h"
#include "nf/hal/can/imu_profile.h"
#include "nf/hal/device_key.h"
#include "nf/hal/device_url.h"
#include "nf/hal/modbus/register_profile.h"

namespace nf::bench {
namespace {

using nf::units::kRadPerDeg;

std::string resolve(const std::string& path, const std::string& dir) {
  if (path.empty() || std::filesystem::path(path).is_absolute()) return path;
  return (std::filesystem::path(dir) / path).string();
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

}  // namespace

SimulatedRigConfig simulatedRigConfig(const CampaignPlan& plan, const est::Parameters& params, const TrialSpec& spec,
                                      int attempt) {
  SimulatedRigConfig c;
  c.site = params.site;
  c.errors = params.imu;
  c.sample_rate_hz = plan.devices.imu.sample_rate_hz;
  c.table_heading_deg = plan.bench.table_heading_deg;
  c.tilt_pitch_deg = plan.bench.tilt_pitch_deg;
  c.tilt_roll_deg = plan.bench.tilt_roll_deg;
  c.lever_arm_m = plan.devices.simulation.lever_arm_m;
  c.misalignment_deg = plan.devices.simulation.misalignment_deg;
  c.seed = trialSeed(plan.devices.simulation.seed, spec.index, attempt);
  c.speed = plan.devices.simulation.speed;
  c.timing = simulatedTiming(plan.devices.simulation.timing);
  const hal::ModbusUrl listen = hal::ModbusUrl::parse(plan.devices.turntable.url, hal::UrlUse::kListen);
  c.listen_host = listen.host;
  c.listen_port = listen.port;
  c.turntable = plan.devices.turntable;
  return c;
}

namespace {

/// A fresh SimulatedRig per trial attempt, on the plan's bench, error model and devices.
class SimulatedSession : public DeviceSession {
 public:
  SimulatedSession(const CampaignPlan& plan, const est::Parameters& params, const std::string& plan_dir,
                   const SessionOptions& options)
      : plan_(plan),
        params_(params),
        options_(options),
        profile_(loadRegisterProfile(plan.devices.turntable, TurntableUse::kTrial, plan_dir)),
        imu_profile_(loadImuProfile(plan.devices.imu, plan_dir)) {}

  void beginTrial(const TrialSpec& spec, int attempt) override {
    rig_.reset();
    SimulatedRigConfig c = simulatedRigConfig(plan_, params_, spec, attempt);
    c.register_profile = profile_;
    c.driver = TurntableUse::kTrial;
    c.imu_profile = imu_profile_;
    c.record_bus_log = options_.record_bus_log;
    for (const SimFault& f : options_.sim_faults) {
      if (f.trial_index == spec.index && attempt == 1) c.faults.push_back(f);
    }
    rig_ = std::make_unique<SimulatedRig>(c);
  }

  void endTrial() override {
    if (rig_) bus_log_ = rig_->takeBusLog();
    rig_.reset();
  }

  bool recover(StopCause& why) override {
    if (!rig_) return true;  // the next beginTrial builds a fresh simulation
    try {
      est::ImuSample s;
      if (imu().read(s, 0.2) != hal::ReadStatus::kSample) {
        why = stopCause(FailureKind::kImuSilent, DeviceRole::kImu, "simulated IMU still silent", "read");
        return false;
      }
    } catch (const std::exception& e) {
      why = stopCause(FailureKind::kImu, DeviceRole::kImu, e, e.what());
      return false;
    }
    try {
      if (!turntable().isConnected()) turntable().connect();
      turntable().status();
      return true;
    } catch (const std::exception& e) {
      why = stopCause(FailureKind::kTurntable, DeviceRole::kTurntable, e, e.what());
      return false;
    }
  }

  hal::Turntable& turntable() override { return rig_->turntable(); }
  hal::ImuSource& imu() override { return rig_->imu(); }
  std::optional<double> truthTableHeading() const override { return plan_.bench.table_heading_deg * kRadPerDeg; }
  std::vector<db::DeviceIdentity> identities() const override {
    return {{"turntable", "simulated turntable (libmodbus server on loopback, profile " + profile_->name + ")"},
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
  const CampaignPlan& plan_;
  est::Parameters params_;
  SessionOptions options_;
  std::shared_ptr<const hal::modbus::RegisterProfile> profile_;
  std::shared_ptr<const hal::can::ImuProfile> imu_profile_;
  std::unique_ptr<SimulatedRig> rig_;
  std::string bus_log_;
};

class HardwareSession : public DeviceSession {
 public:
  HardwareSession(const CampaignPlan& plan, const std::string& plan_dir)
      : plan_(plan), plan_dir_(plan_dir), imu_profile_(loadImuProfile(plan.devices.imu, plan_dir)) {
    if (plan.devices.turntable.kind != TurntableKind::kModbus) {
      throw ConfigError("campaign.devices.turntable.kind: 'simulated' needs the simulated IMU too (or run with --sim)",
                        "campaign.devices.turntable.kind");
    }
    table_ = openTurntable(plan.devices.turntable, TurntableUse::kTrial, plan_dir);
  }

  void beginTrial(const TrialSpec&, int) override {
    if (!table_->isConnected()) table_->connect();
    // A replayed log starts over for every trial (and retry): the same data, the same trial.
    if (plan_.devices.imu.kind == ImuKind::kCandump) imu_.reset();
    if (!imu_) imu_ = openImu(plan_.devices.imu, plan_dir_, {}, imu_profile_);
  }

  std::optional<std::string> replayedLog() const override {
    if (plan_.devices.imu.kind != ImuKind::kCandump) return std::nullopt;
    return resolve(plan_.devices.imu.file, plan_dir_);
  }

  bool recover(StopCause& why) override {
    try {
      if (!table_->isConnected()) table_->connect();
      const hal::TurntableStatus st = table_->status();
      if (st.has(hal::status_bit::kFault) || st.has(hal::status_bit::kEstop)) {
        const bool estop = st.has(hal::status_bit::kEstop) || st.fault == hal::TurntableFault::kEmergencyStop;
        why = stopCause(
            estop ? FailureKind::kEmergencyStop : FailureKind::kTurntableFault, DeviceRole::kTurntable,
            std::string("turntable fault latched: ") + hal::toString(st.fault) + " (clear it on the controller)");
        why.fault = st.fault;
        return false;
      }
    } catch (const std::exception& e) {
      why = stopCause(FailureKind::kTurntable, DeviceRole::kTurntable, e, e.what());
      imu_.reset();
      return false;
    }
    try {
      if (!imu_) imu_ = openImu(plan_.devices.imu, plan_dir_, {}, imu_profile_);
      est::ImuSample s;
      if (imu_->read(s, 0.3) != hal::ReadStatus::kSample) {
        why = stopCause(FailureKind::kImuSilent, DeviceRole::kImu, "IMU silent", "read");
        return false;
      }
      return true;
    } catch (const std::exception& e) {
      why = stopCause(FailureKind::kImu, DeviceRole::kImu, e, e.what());
      imu_.reset();
      return false;
    }
  }

  hal::Turntable& turntable() override { return *table_; }
  hal::ImuSource& imu() override { return *imu_; }
  std::vector<db::DeviceIdentity> identities() const override {
    return {{"turntable", table_->identity()}, {"imu", imuDescription()}};
  }
  std::vector<std::string> exclusiveResources() const override {
    // Keyed on the device the address reaches, not on its spelling (hal/device_key.h): a second
    // campaign on "tcp://localhost:P" or "?unit=2" must not drive the table of "tcp://127.0.0.1:P".
    // A jog takes the table's same names (turntable_lock.h).
    std::vector<std::string> r = turntableLockResources(plan_.devices.turntable);
    const ImuConfig& c = plan_.devices.imu;
    // A replayed log can be read by any number of processes; a bus interface or serial port not.
    if (c.kind == ImuKind::kSocketCan) r.push_back("imu:socketcan:" + hal::canInterfaceKey(c.interface));
    if (c.kind == ImuKind::kSlcan) {
      for (const std::string& k : hal::slcanDeviceKeys(hal::SlcanPort::parse(c.port))) r.push_back("imu:slcan:" + k);
    }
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

  const CampaignPlan& plan_;
  std::string plan_dir_;
  std::shared_ptr<const hal::can::ImuProfile> imu_profile_;
  std::unique_ptr<hal::Turntable> table_;
  std::unique_ptr<ImuLink> imu_;
};

}  // namespace

std::unique_ptr<DeviceSession> openDeviceSession(const CampaignPlan& plan, const est::Parameters& params,
                                                 const std::string& plan_dir, bool force_simulated,
                                                 const SessionOptions& options) {
  if (runsSimulated(plan, force_simulated)) return std::make_unique<SimulatedSession>(plan, params, plan_dir, options);
  return std::make_unique<HardwareSession>(plan, plan_dir);
}

}  // namespace nf::bench
