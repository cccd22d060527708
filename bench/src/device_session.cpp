#include "nf/bench/device_session.h"
#include "nf/bench/turntable_lock.h"

#include <algorithm>
#include <filesystem>
#include <stdexcept>

#include <fmt/format.h>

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
        imu_profile_(loadImuProfile(plan.devices.imu, plan_dir)) {
    for (std::size_t i = 0; i < plan.units.size(); ++i) {
      const UnitConfig& u = plan.units[i];
      ImuNames names;
      names.profile = names.rate = "campaign.units[" + std::to_string(i) + "].imu.profile";
      unit_profiles_.push_back(loadImuProfile(u.imu, plan_dir, names));
      unit_errors_.push_back(unitParameters(plan, u, plan_dir).imu);
    }
  }

  int unitCount() const override { return hasUnits(plan_) ? static_cast<int>(plan_.units.size()) : 1; }

  /// Only the units of this attempt are in the rig: rig unit j is plan unit in_rig_[j], each drawing
  /// from its own seed for its own attempt, so a unit's trial is the same whoever else is on the table.
  void beginUnitsTrial(const TrialSpec& spec, const std::vector<int>& attempts) override {
    if (!hasUnits(plan_)) {
      beginTrial(spec, attempts.empty() ? 1 : attempts.front());
      return;
    }
    rig_.reset();
    in_rig_.clear();
    int first_attempt = 1;
    for (std::size_t i = 0; i < attempts.size(); ++i) {
      if (attempts[i] <= 0) continue;
      if (in_rig_.empty()) first_attempt = attempts[i];
      in_rig_.push_back(static_cast<int>(i));
    }
    SimulatedRigConfig c = simulatedRigConfig(plan_, params_, spec, first_attempt);
    c.register_profile = profile_;
    c.driver = TurntableUse::kTrial;
    for (const int i : in_rig_) {
      const UnitConfig& u = plan_.units[static_cast<std::size_t>(i)];
      SimulatedUnitConfig s;
      s.errors = unit_errors_[static_cast<std::size_t>(i)];
      s.lever_arm_m = u.lever_arm_m;
      s.misalignment_deg = u.misalignment_deg;
      s.seed = trialSeed(u.seed, spec.index, attempts[static_cast<std::size_t>(i)]);
      s.imu_profile = unit_profiles_[static_cast<std::size_t>(i)];
      s.id_offset = u.id_offset;
      s.bus = u.imu.interface;
      for (const SimFault& f : options_.sim_faults) {
        if (f.trial_index == spec.index && attempts[static_cast<std::size_t>(i)] == 1 &&
            f.kind == SimFault::Kind::kImuStall && f.unit == i) {
          s.faults.push_back(f);
        }
      }
      c.units.push_back(std::move(s));
    }
    for (const SimFault& f : options_.sim_faults) {
      if (f.trial_index == spec.index && first_attempt == 1 && f.kind != SimFault::Kind::kImuStall)
        c.faults.push_back(f);
    }
    rig_ = std::make_unique<SimulatedRig>(c);
  }
  hal::ImuSource& unitImu(int unit) override {
    if (!hasUnits(plan_)) return imu();
    return rig_->imu(rigUnit(unit));
  }
  bool sharesPolls() const override { return true; }
  bool latchCountsUnit(int) const override { return true; }  // one world, one clock for all
  void unitDone(int unit) override {
    if (hasUnits(plan_) && rig_) rig_->unitDone(rigUnit(unit));
  }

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
  std::vector<db::DeviceIdentity> unitIdentities() const {
    std::vector<db::DeviceIdentity> out;
    for (std::size_t i = 0; i < plan_.units.size(); ++i) {
      const UnitConfig& u = plan_.units[i];
      const auto& p = unit_profiles_[i];
      out.push_back(
          {"imu", fmt::format("unit {} ({}): simulated CAN IMU ({}, id offset {:#x}, bus '{}', {:g} Hz)", i + 1,
                              u.serial, p ? "profile " + p->name : std::string("docs/can-imu-protocol.md"), u.id_offset,
                              u.imu.interface, plan_.devices.imu.sample_rate_hz)});
    }
    return out;
  }
  std::vector<db::DeviceIdentity> identities() const override {
    if (hasUnits(plan_)) {
      std::vector<db::DeviceIdentity> out = {
          {"turntable", "simulated turntable (libmodbus server on loopback, profile " + profile_->name + ")"}};
      for (db::DeviceIdentity& d : unitIdentities()) out.push_back(std::move(d));
      return out;
    }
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
  std::vector<std::shared_ptr<const hal::can::ImuProfile>> unit_profiles_;
  std::vector<est::ImuErrorModel> unit_errors_;
  std::vector<int> in_rig_;  // several units: the plan units of this attempt, in rig order

  int rigUnit(int unit) const {
    for (std::size_t j = 0; j < in_rig_.size(); ++j) {
      if (in_rig_[j] == unit) return static_cast<int>(j);
    }
    throw std::logic_error("simulated session: unit " + std::to_string(unit + 1) + " is not in this attempt");
  }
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
    for (std::size_t i = 0; i < plan.units.size(); ++i) {
      ImuNames names;
      names.profile = names.rate = "campaign.units[" + std::to_string(i) + "].imu.profile";
      names.source = "campaign.units[" + std::to_string(i) + "].imu.kind";
      unit_profiles_.push_back(loadImuProfile(plan.units[i].imu, plan_dir, names));
    }
    unit_imus_.resize(plan.units.size());
  }

  int unitCount() const override { return hasUnits(plan_) ? static_cast<int>(plan_.units.size()) : 1; }

  void beginUnitsTrial(const TrialSpec& spec, const std::vector<int>& attempts) override {
    if (!hasUnits(plan_)) {
      beginTrial(spec, attempts.empty() ? 1 : attempts.front());
      return;
    }
    if (!table_->isConnected()) table_->connect();
    for (std::size_t i = 0; i < attempts.size() && i < unit_imus_.size(); ++i) {
      if (attempts[i] > 0 && !unit_imus_[i]) unit_imus_[i] = openUnitImu(i);
    }
  }
  hal::ImuSource& unitImu(int unit) override {
    if (!hasUnits(plan_)) return imu();
    auto& link = unit_imus_.at(static_cast<std::size_t>(unit));
    if (!link) link = openUnitImu(static_cast<std::size_t>(unit));
    return *link;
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
      // Several units: a unit's IMU fails that unit alone (its next attempt reopens it), so only
      // the table decides whether the bench can go on.
      if (hasUnits(plan_)) return true;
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
  hal::ImuSource& imu() override { return hasUnits(plan_) ? unitImu(0) : *imu_; }
  std::vector<db::DeviceIdentity> identities() const override {
    if (hasUnits(plan_)) {
      std::vector<db::DeviceIdentity> out = {{"turntable", table_->identity()}};
      for (std::size_t i = 0; i < plan_.units.size(); ++i) {
        const UnitConfig& u = plan_.units[i];
        const std::string where =
            u.imu.kind == ImuKind::kSocketCan ? "SocketCAN " + u.imu.interface : "SLCAN " + u.imu.port;
        out.push_back(
            {"imu", fmt::format("unit {} ({}): CAN IMU on {}, id offset {:#x}", i + 1, u.serial, where, u.id_offset)});
      }
      return out;
    }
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
    if (hasUnits(plan_)) {
      // Every unit's bus, once (units sharing a bus share its lock), instead of devices.imu's.
      r.erase(std::remove_if(r.begin(), r.end(), [](const std::string& k) { return k.rfind("imu:", 0) == 0; }),
              r.end());
      for (const UnitConfig& u : plan_.units) {
        std::vector<std::string> keys;
        if (u.imu.kind == ImuKind::kSocketCan) keys.push_back("imu:socketcan:" + hal::canInterfaceKey(u.imu.interface));
        if (u.imu.kind == ImuKind::kSlcan) {
          for (const std::string& k : hal::slcanDeviceKeys(hal::SlcanPort::parse(u.imu.port))) {
            keys.push_back("imu:slcan:" + k);
          }
        }
        for (const std::string& k : keys) {
          if (std::find(r.begin(), r.end(), k) == r.end()) r.push_back(k);
        }
      }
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
  std::vector<std::shared_ptr<const hal::can::ImuProfile>> unit_profiles_;
  std::vector<std::unique_ptr<ImuLink>> unit_imus_;

  std::unique_ptr<ImuLink> openUnitImu(std::size_t i) {
    const UnitConfig& u = plan_.units[i];
    ImuNames names;
    names.profile = names.rate = "campaign.units[" + std::to_string(i) + "].imu.profile";
    names.source = "campaign.units[" + std::to_string(i) + "].imu.kind";
    return openImu(u.imu, plan_dir_, names, unit_profiles_[i], u.id_offset);
  }
};

}  // namespace

std::unique_ptr<DeviceSession> openDeviceSession(const CampaignPlan& plan, const est::Parameters& params,
                                                 const std::string& plan_dir, bool force_simulated,
                                                 const SessionOptions& options) {
  if (runsSimulated(plan, force_simulated)) return std::make_unique<SimulatedSession>(plan, params, plan_dir, options);
  return std::make_unique<HardwareSession>(plan, plan_dir);
}

}  // namespace nf::bench
