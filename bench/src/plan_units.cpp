// The plan's `units` list (docs/campaign-plan.md "Several units"): each entry read with its own
// object reader, resolved against the plan's devices.imu, mounting and devices.simulation, and the
// rules across entries (1..kMaxUnits, unique serials, the plan's sample rate). The rules that need
// the IMU profiles (identifiers on a shared bus, its load) are the device factory's
// (checkUnitBuses), which loads them.
#include <filesystem>
#include <string>
#include <vector>

#include "nf/bench/parameter_file.h"
#include "nf/bench/plan_file.h"
#include "nf/hal/device_url.h"
#include "nf/input/json_input.h"
#include "plan_rules.h"

namespace nf::bench {

bool UnitConfig::operator==(const UnitConfig& o) const {
  return serial == o.serial && model == o.model && imu == o.imu && id_offset == o.id_offset && mounting == o.mounting &&
         seed == o.seed && lever_arm_m == o.lever_arm_m && misalignment_deg == o.misalignment_deg &&
         parameters_file == o.parameters_file && parameters == o.parameters;
}

namespace plan_detail {
namespace {

constexpr std::uint32_t kMaxIdOffset = 0x1FFFFFFF;  // CAN_EFF_MASK
constexpr int kDefaultBusBitrate = 1000000;         // classic CAN at 1 Mbit/s

void readVector3(const ObjectReader& in, const std::string& key, const Range& range, std::array<double, 3>& out) {
  if (!in.has(key)) return;
  const json& v = in.raw(key);
  if (!v.is_array() || v.size() != 3) {
    in.context().fail(in.at(key), "must be a list of 3 numbers (body x, y, z), got " + input::jsonExcerpt(v));
  }
  for (std::size_t i = 0; i < 3; ++i)
    out[i] = in.checkedNumber(v[i], in.at(key) + "[" + std::to_string(i) + "]", range);
}

std::string label(const ObjectReader& in, const std::string& key, const std::string& fallback) {
  const std::string value = in.string(key, fallback);
  checkLabelLength(in.context(), in.at(key), value);
  return value;
}

void readUnitImu(const ObjectReader& entry, const CampaignPlan& plan, UnitConfig& u) {
  const ObjectReader in =
      entry.object("imu", {"kind", "interface", "port", "bitrate", "file", "profile", "id_offset", "warmup_s"});
  const ImuConfig& base = plan.devices.imu;
  ImuConfig& imu = u.imu;
  imu = base;
  imu.kind = in.choice("kind", base.kind, kImuKindNames);
  if (imu.kind == ImuKind::kCandump) {
    in.context().fail(in.at("kind"), "'candump' is not for units: a replayed log holds one unit's frames");
  }
  const bool same_kind = imu.kind == base.kind;
  imu.interface = in.string("interface", same_kind ? base.interface : "");
  imu.port = in.string("port", same_kind ? base.port : "");
  imu.file.clear();
  if (imu.kind == ImuKind::kSocketCan) {
    if (imu.interface.empty()) in.context().fail(in.at("interface"), "required for kind 'socketcan'");
    checkAddress(in, "interface", [&] { hal::checkCanInterface(imu.interface); });
  } else if (imu.kind == ImuKind::kSimulated) {
    // The simulated bus's name: any label; "" is the shared one.
    checkLabelLength(in.context(), in.at("interface"), imu.interface);
  } else if (in.has("interface")) {
    in.context().fail(in.at("interface"), "only for kind 'socketcan' or 'simulated' (its simulated bus)");
  }
  if (imu.kind == ImuKind::kSlcan) {
    if (imu.port.empty()) in.context().fail(in.at("port"), "required for kind 'slcan'");
    checkAddress(in, "port", [&] { hal::SlcanPort::parse(imu.port); });
  } else {
    if (in.has("port")) in.context().fail(in.at("port"), "only for kind 'slcan'");
    imu.port.clear();
  }
  if (imu.kind != ImuKind::kSocketCan && imu.kind != ImuKind::kSimulated) imu.interface.clear();
  const int bitrate_default = imu.kind == ImuKind::kSlcan && base.kind == ImuKind::kSlcan ? base.bitrate
                              : imu.kind == ImuKind::kSlcan                               ? hal::kDefaultSlcanBitrate
                                                                                          : kDefaultBusBitrate;
  imu.bitrate = in.integer("bitrate", bitrate_default, 1, 1000000);
  checkAddress(in, "bitrate", [&] { hal::checkSlcanBitrate(imu.bitrate); });
  imu.profile = in.string("profile", base.profile);
  if (in.has("profile") && imu.profile.empty()) in.context().fail(in.at("profile"), "must not be empty");
  imu.warmup_s = in.number("warmup_s", base.warmup_s, Range{0.0, 1e7});
  if (in.has("id_offset")) {
    const json& v = in.raw("id_offset");
    const bool ok = v.is_number_unsigned() || (v.is_number_integer() && v.get<std::int64_t>() >= 0);
    if (!ok || v.get<std::uint64_t>() > kMaxIdOffset) {
      in.context().fail(in.at("id_offset"), "must be an integer in [0, 0x1FFFFFFF], got " + input::jsonExcerpt(v));
    }
    u.id_offset = static_cast<std::uint32_t>(v.get<std::uint64_t>());
  }
}

void readUnitParameters(const ObjectReader& in, UnitConfig& u, const SimulationConfig& base) {
  u.parameters_file = in.string("parameters_file", "");
  if (in.has("parameters_file") && u.parameters_file.empty())
    in.context().fail(in.at("parameters_file"), "must not be empty");
  if (in.has("parameters")) {
    if (in.has("parameters_file"))
      in.context().fail(in.at("parameters"), "give either parameters or parameters_file, not both");
    // The same reader as devices.simulation.parameters, on a scratch plan.
    CampaignPlan scratch;
    readInlineParameters(in, "parameters", scratch);
    u.parameters = scratch.devices.simulation.parameters;
  }
  if (!in.has("parameters") && !in.has("parameters_file")) {
    u.parameters_file = base.parameters_file;
    u.parameters = base.parameters;
  }
}

UnitConfig readUnit(const ObjectReader& entry, const CampaignPlan& plan, std::size_t position) {
  UnitConfig u;
  if (!entry.has("serial")) entry.context().fail(entry.at("serial"), "required: the unit's serial number");
  u.serial = label(entry, "serial", "");
  if (u.serial.empty()) entry.context().fail(entry.at("serial"), "must not be empty");
  u.model = label(entry, "model", plan.unit_under_test.model);
  readUnitImu(entry, plan, u);
  const Range lever{-kLeverArmLimitM, kLeverArmLimitM};
  const Range misalignment{-kMisalignmentLimitDeg, kMisalignmentLimitDeg};
  const ObjectReader mounting = entry.object("mounting", {"lever_arm_m", "misalignment_deg"});
  u.mounting = plan.mounting;
  readVector3(mounting, "lever_arm_m", lever, u.mounting.lever_arm_m);
  readVector3(mounting, "misalignment_deg", misalignment, u.mounting.misalignment_deg);
  const SimulationConfig& sim = plan.devices.simulation;
  const ObjectReader s =
      entry.object("simulation", {"seed", "lever_arm_m", "misalignment_deg", "parameters_file", "parameters"});
  u.seed = s.seed("seed", sim.seed + position);
  u.lever_arm_m = sim.lever_arm_m;
  u.misalignment_deg = sim.misalignment_deg;
  readVector3(s, "lever_arm_m", lever, u.lever_arm_m);
  readVector3(s, "misalignment_deg", misalignment, u.misalignment_deg);
  readUnitParameters(s, u, sim);
  return u;
}

json vector3Json(const std::array<double, 3>& v) {
  return json::array({v[0], v[1], v[2]});
}

}  // namespace

void readUnits(const ObjectReader& in, const std::string& key, CampaignPlan& plan) {
  if (!in.has(key)) return;
  const Context& ctx = in.context();
  const json& list = in.raw(key);
  const std::string path = in.at(key);
  if (!list.is_array() || list.empty()) {
    ctx.fail(path, "must be a list of 1 to " + std::to_string(kMaxUnits) + " units, got " + input::jsonExcerpt(list));
  }
  if (list.size() > static_cast<std::size_t>(kMaxUnits)) {
    ctx.fail(path, std::to_string(list.size()) + " units: at most " + std::to_string(kMaxUnits) +
                       " share one table (run the others as another campaign)");
  }
  if (!plan.unit_under_test.serial.empty()) {
    ctx.fail(in.at("unit_under_test.serial"), "not with units: each unit's serial is in units[].serial");
  }
  const SimTimingPlan& t = plan.devices.simulation.timing;
  const bool timed = !t.latch || t.request_mean_ms != 0.0 || t.request_jitter_ms != 0.0 || t.response_mean_ms != 0.0 ||
                     t.response_jitter_ms != 0.0 || t.spike_probability != 0.0 || t.rtu_baud != 0 ||
                     t.imu_clock_offset_ppm != 0.0 || t.imu_clock_drift_ppm_h != 0.0 || t.can_latency_ms != 0.0 ||
                     t.can_jitter_ms != 0.0 || t.burst_period_s != 0.0;
  if (timed) {
    ctx.fail(in.at("devices.simulation.timing"),
             "not with units yet: the simulated lab's timing models one IMU (docs/campaign-plan.md \"Several units\")");
  }
  std::vector<UnitConfig> units;
  for (std::size_t i = 0; i < list.size(); ++i) {
    const std::string at = path + "[" + std::to_string(i) + "]";
    const ObjectReader entry(ctx, list[i], at, {"serial", "model", "imu", "mounting", "simulation"});
    UnitConfig u = readUnit(entry, plan, i);
    for (std::size_t j = 0; j < units.size(); ++j) {
      if (units[j].serial == u.serial) {
        ctx.fail(entry.at("serial"),
                 "'" + input::excerpt(u.serial) + "' is also the serial of units[" + std::to_string(j) + "]");
      }
    }
    const bool sim_table = plan.devices.turntable.kind == TurntableKind::kSimulated;
    if ((u.imu.kind == ImuKind::kSimulated) != sim_table) {
      ctx.fail(entry.at("imu.kind"), sim_table ? "a simulated turntable needs simulated units (or run with --sim)"
                                               : "'simulated' needs a simulated turntable too");
    }
    units.push_back(std::move(u));
  }
  plan.units = std::move(units);
}

void writeUnits(const CampaignPlan& plan, json& o, const std::string& key) {
  json list = json::array();
  for (const UnitConfig& u : plan.units) {
    json imu = json::object();
    imu["kind"] = std::string(imuKindName(u.imu.kind));
    imu["bitrate"] = u.imu.bitrate;
    imu["id_offset"] = u.id_offset;
    if (u.imu.kind == ImuKind::kSocketCan || u.imu.kind == ImuKind::kSimulated) imu["interface"] = u.imu.interface;
    if (u.imu.kind == ImuKind::kSlcan) imu["port"] = u.imu.port;
    if (!u.imu.profile.empty()) imu["profile"] = u.imu.profile;
    imu["warmup_s"] = u.imu.warmup_s;
    json sim = json::object();
    sim["seed"] = u.seed;
    sim["lever_arm_m"] = vector3Json(u.lever_arm_m);
    sim["misalignment_deg"] = vector3Json(u.misalignment_deg);
    if (!u.parameters_file.empty()) sim["parameters_file"] = u.parameters_file;
    if (!u.parameters.is_null()) sim["parameters"] = u.parameters;
    json mounting = json::object();
    mounting["lever_arm_m"] = vector3Json(u.mounting.lever_arm_m);
    mounting["misalignment_deg"] = vector3Json(u.mounting.misalignment_deg);
    json entry = json::object();
    entry["serial"] = u.serial;
    entry["model"] = u.model;
    entry["imu"] = imu;
    entry["mounting"] = mounting;
    entry["simulation"] = sim;
    list.push_back(entry);
  }
  o[key] = list;
}

}  // namespace plan_detail

std::vector<UnitConfig> planUnits(const CampaignPlan& plan) {
  if (!plan.units.empty()) return plan.units;
  UnitConfig u;
  u.serial = plan.unit_under_test.serial;
  u.model = plan.unit_under_test.model;
  u.imu = plan.devices.imu;
  u.mounting = plan.mounting;
  u.seed = plan.devices.simulation.seed;
  u.lever_arm_m = plan.devices.simulation.lever_arm_m;
  u.misalignment_deg = plan.devices.simulation.misalignment_deg;
  u.parameters_file = plan.devices.simulation.parameters_file;
  u.parameters = plan.devices.simulation.parameters;
  return {u};
}

est::Parameters unitParameters(const CampaignPlan& plan, const UnitConfig& unit, const std::string& plan_dir) {
  CampaignPlan p = plan;
  p.devices.simulation.parameters_file = unit.parameters_file;
  p.devices.simulation.parameters = unit.parameters;
  p.mounting = unit.mounting;
  return planParameters(p, plan_dir);
}

void setUnitSerials(CampaignPlan& plan, const std::vector<UnitUnderTest>& units, const std::string& source) {
  const plan_detail::Context ctx(source);
  if (units.size() != plan.units.size()) {
    ctx.fail("campaign.units",
             std::to_string(units.size()) + " serials given for " + std::to_string(plan.units.size()) + " units");
  }
  CampaignPlan changed = plan;
  for (std::size_t i = 0; i < units.size(); ++i) {
    const std::string at = "campaign.units[" + std::to_string(i) + "]";
    std::string serial = ctx.printable(at + ".serial", units[i].serial);
    plan_detail::checkLabelLength(ctx, at + ".serial", serial);
    if (serial.empty()) ctx.fail(at + ".serial", "must not be empty");
    std::string model = ctx.printable(at + ".model", units[i].model);
    plan_detail::checkLabelLength(ctx, at + ".model", model);
    for (std::size_t j = 0; j < i; ++j) {
      if (changed.units[j].serial == serial) {
        ctx.fail(at + ".serial",
                 "'" + input::excerpt(serial) + "' is also the serial of units[" + std::to_string(j) + "]");
      }
    }
    changed.units[i].serial = std::move(serial);
    changed.units[i].model = std::move(model);
  }
  plan = std::move(changed);
}

}  // namespace nf::bench
