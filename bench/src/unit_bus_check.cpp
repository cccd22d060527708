// The several-units bus checks of a plan (checkUnitBuses, nf/bench/device_factory.h): before any
// device is opened, each unit's identifiers on its bus within their format and disjoint from the
// other units' there, and each shared bus's classic-CAN load within kMaxBusLoad. The identifiers
// and frames per sample are the same ones the buses are wired with (unit_buses.h).
#include <linux/can.h>

#include <algorithm>
#include <cstdint>
#include <iterator>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "nf/bench/device_factory.h"
#include "nf/bench/parameter_file.h"
#include "nf/hal/can/imu_profile.h"
#include "unit_buses.h"

namespace nf::bench {

void checkUnitBuses(const CampaignPlan& plan, const std::string& plan_dir, bool force_simulated) {
  if (!hasUnits(plan)) return;
  const bool simulated = runsSimulated(plan, force_simulated);
  struct OnBus {
    std::size_t unit;
    std::vector<struct can_filter> ids;  // on the bus, offset applied
    double frames;
  };
  std::vector<std::pair<std::string, std::vector<OnBus>>> buses;
  const double rate = plan.devices.imu.sample_rate_hz;
  for (std::size_t i = 0; i < plan.units.size(); ++i) {
    const UnitConfig& u = plan.units[i];
    const std::string at = "campaign.units[" + std::to_string(i) + "].imu.";
    ImuNames names;
    names.profile = at + "profile";
    names.rate = at + "profile";  // the profile's rate against the plan's: the unit's field is its profile
    names.source = at + "kind";
    const std::shared_ptr<const hal::can::ImuProfile> profile = loadImuProfile(u.imu, plan_dir, names);
    std::vector<struct can_filter> ids = unit_detail::unitCanFilters(profile.get(), 0);
    for (can_filter& f : ids) {
      const bool extended = (f.can_id & CAN_EFF_FLAG) != 0;
      const std::uint64_t top = extended ? CAN_EFF_MASK : CAN_SFF_MASK;
      const std::uint64_t moved = static_cast<std::uint64_t>(f.can_id & top) + u.id_offset;
      if (moved > top) {
        throw ConfigError(fmt::format("{}id_offset: {:#x} moves identifier {:#x} beyond the {} range (at most {:#x})",
                                      at, u.id_offset, f.can_id & top, extended ? "29-bit" : "11-bit", top),
                          at + "id_offset");
      }
      f.can_id = (f.can_id & ~static_cast<canid_t>(top)) | static_cast<canid_t>(moved);
    }
    const std::string bus = simulated ? "simulated bus '" + u.imu.interface + "'"
                            : u.imu.kind == ImuKind::kSocketCan ? "SocketCAN " + u.imu.interface
                                                                : "SLCAN " + u.imu.port;
    auto it = std::find_if(buses.begin(), buses.end(), [&](const auto& b) { return b.first == bus; });
    if (it == buses.end()) {
      buses.emplace_back(bus, std::vector<OnBus>{});
      it = std::prev(buses.end());
    }
    for (const OnBus& other : it->second) {
      for (const can_filter& a : ids) {
        for (const can_filter& b : other.ids) {
          if (a.can_id != b.can_id) continue;
          throw ConfigError(fmt::format("{}id_offset: identifier {:#x} on the {} is also units[{}]'s (give this unit "
                                        "another id_offset, or a bus of its own)",
                                        at, a.can_id & CAN_EFF_MASK, bus, other.unit),
                            at + "id_offset");
        }
      }
    }
    it->second.push_back({i, std::move(ids), unit_detail::framesPerSample(profile.get(), rate)});
  }
  for (const auto& [bus, units] : buses) {
    const UnitConfig& first = plan.units[units.front().unit];
    double frames = 0.0;
    for (const OnBus& u : units) frames += u.frames;
    const double bits_per_s = frames * rate * kBitsPerClassicFrame;
    const double load = bits_per_s / first.imu.bitrate;
    if (load <= kMaxBusLoad) continue;
    const std::string at = "campaign.units[" + std::to_string(units.back().unit) + "].imu.";
    throw ConfigError(
        fmt::format("{}interface: the {} would be loaded {:.0f} % ({} unit(s), {:.2f} frames per sample in all, × {:g} "
                    "Hz × {:g} bits = {:.0f} kbit/s of {:g} kbit/s; at most {:.0f} %): give units buses of their own "
                    "(units[].imu.interface) or use CAN FD (a profile with longer frames)",
                    at, bus, 100.0 * load, units.size(), frames, rate, kBitsPerClassicFrame, bits_per_s / 1000.0,
                    first.imu.bitrate / 1000.0, 100.0 * kMaxBusLoad),
        at + "interface");
  }
}

}  // namespace nf::bench
