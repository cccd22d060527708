// The one factory for devices (nf/bench/device_factory.h): the turntable driver and its register
// map, the real IMU on its transport and its profile, from a plan's sections or a URL, and the
// simulator faults of --sim-fault. Two parts stand alone: the several-units bus checks
// (unit_bus_check.cpp) and the simulated rig's wiring (simulated_rig.cpp).
#include "nf/bench/device_factory.h"

#include <cmath>
#include <filesystem>
#include <sstream>
#include <stdexcept>

#include "driver_options.h"
#include "nf/bench/parameter_file.h"
#include "nf/hal/can/can_imu_source.h"
#include "nf/hal/can/candump.h"
#include "nf/hal/can/frame_io.h"
#include "nf/hal/can/imu_profile.h"
#include "nf/hal/can/profile_codec.h"
#include "nf/hal/can/slcan.h"
#include "nf/hal/modbus/modbus_turntable.h"
#include "nf/hal/modbus/register_profile.h"
#include "unit_buses.h"

namespace nf::bench {
namespace {

std::string resolve(const std::string& path, const std::string& dir) {
  if (path.empty() || path == "-" || dir.empty() || std::filesystem::path(path).is_absolute()) return path;
  return (std::filesystem::path(dir) / path).string();
}

std::string hz(double v) {
  std::ostringstream o;
  o << v;
  return o.str();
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

}  // namespace

hal::modbus::ModbusTurntableOptions factory_detail::driverOptions(const TurntableConfig& t, TurntableUse use) {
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
  if (expected == 4 && parts.size() == 5) {
    // imu-stall's unit (several units), 1-based as the screens number them.
    const double unit = number(4, "unit");
    if (unit < 1 || unit != std::floor(unit) || unit > kMaxUnits) {
      throw ConfigError(
          "--sim-fault '" + text + "': unit '" + parts[4] + "' is not one of 1.." + std::to_string(kMaxUnits),
          "--sim-fault");
    }
    f.unit = static_cast<int>(unit) - 1;
    expected = 5;
  }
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
  return std::make_unique<hal::modbus::ModbusTurntable>(config.url, *profile,
                                                        factory_detail::driverOptions(config, use));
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
                                 std::shared_ptr<const hal::can::ImuProfile> profile, std::uint32_t id_offset) {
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
      // A unit with an identifier offset (several units on one bus) passes exactly its own.
      auto socket = hal::can::openSocketCan(c.interface, hal::can::SocketApi::system(),
                                            id_offset != 0 ? unit_detail::unitCanFilters(profile.get(), id_offset)
                                            : profile      ? hal::can::profileCanFilters(*profile)
                                                           : hal::can::nativeCanFilters());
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
  if (id_offset != 0) io = std::make_unique<unit_detail::OffsetFrameIo>(std::move(io), id_offset);
  return std::make_unique<OwnedImuLink>(std::move(io), std::move(profile), rate);
}

bool runsSimulated(const CampaignPlan& plan, bool force_simulated) {
  return force_simulated ||
         (plan.devices.turntable.kind == TurntableKind::kSimulated && plan.devices.imu.kind == ImuKind::kSimulated);
}

}  // namespace nf::bench
