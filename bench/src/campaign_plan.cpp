// The campaign plan as a whole: its enum names and verdicts, equality, reading and writing, and
// the SI parameters of its trials (the file's read and load: plan_file.cpp). Every field is a row
// of the table in plan_fields.cpp, which all of these walk.
#include "nf/bench/campaign_plan.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>

#include "nf/core/units.h"
#include "nf/input/json_input.h"
#include "plan_rules.h"

namespace nf::bench {

using nlohmann::json;
using namespace plan_detail;

// ---------------------------------------------------------------------------------------------
// Names (the tables are in plan_rules.h, beside the rows that read them).

std::string_view turntableKindName(TurntableKind kind) {
  return nameOf(kTurntableKindNames, kind);
}
std::string_view imuKindName(ImuKind kind) {
  return nameOf(kImuKindNames, kind);
}
std::string_view orderModeName(OrderMode mode) {
  return nameOf(kOrderModeNames, mode);
}
std::string_view verdictName(Verdict verdict) {
  return nameOf(kVerdictNames, verdict);
}

Verdict judge(const AcceptanceLimits& limits, double heading_error_deg) {
  const double e = std::abs(heading_error_deg);
  if (e <= limits.pass_deg) return Verdict::kPass;
  if (e <= limits.marginal_deg) return Verdict::kMarginal;
  return Verdict::kFail;  // also NaN: a result that is not a number does not pass
}

bool isBenchId(const std::string& id) {
  return !id.empty() && id.size() <= 63 &&
         id.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789-_.") == std::string::npos;
}

AcceptanceLimits defaultLimits(est::Algorithm algorithm) {
  switch (algorithm) {
    case est::Algorithm::kFixed:
      return {2.0, 3.0};
    case est::Algorithm::kTwoPosition:
      return {1.0, 1.5};
    case est::Algorithm::kContinuous:
    case est::Algorithm::kContinuousExt:
      return {0.2, 0.3};
  }
  return {0.2, 0.3};
}

namespace {

// Whether every field under `prefix` is equal in the two plans.
bool equalUnder(const std::string& prefix, const CampaignPlan& a, const CampaignPlan& b) {
  for (const Field& f : fields()) {
    if (f.path.compare(0, prefix.size(), prefix) == 0 && !f.equal(a, b)) return false;
  }
  return true;
}

// A part of the plan compared by the table: `put` sets each side into an otherwise default plan.
template <typename Put>
bool equalPart(const std::string& prefix, Put put) {
  CampaignPlan a;
  CampaignPlan b;
  put(a, b);
  return equalUnder(prefix, a, b);
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Equality (exact: a round trip must give back the same doubles), field by field of the table.

bool BenchConfig::operator==(const BenchConfig& o) const {
  return equalPart("bench.", [&](CampaignPlan& a, CampaignPlan& b) {
    a.bench = *this;
    b.bench = o;
  });
}
bool TurntableConfig::operator==(const TurntableConfig& o) const {
  return equalPart("devices.turntable.", [&](CampaignPlan& a, CampaignPlan& b) {
    a.devices.turntable = *this;
    b.devices.turntable = o;
  });
}
bool ImuConfig::operator==(const ImuConfig& o) const {
  return equalPart("devices.imu.", [&](CampaignPlan& a, CampaignPlan& b) {
    a.devices.imu = *this;
    b.devices.imu = o;
  });
}
bool SimulationConfig::operator==(const SimulationConfig& o) const {
  return equalPart("devices.simulation.", [&](CampaignPlan& a, CampaignPlan& b) {
    a.devices.simulation = *this;
    b.devices.simulation = o;
  });
}
bool DevicesConfig::operator==(const DevicesConfig& o) const {
  return equalPart("devices.", [&](CampaignPlan& a, CampaignPlan& b) {
    a.devices = *this;
    b.devices = o;
  });
}
bool MountingConfig::operator==(const MountingConfig& o) const {
  return equalPart("mounting.", [&](CampaignPlan& a, CampaignPlan& b) {
    a.mounting = *this;
    b.mounting = o;
  });
}
bool Durations::operator==(const Durations& o) const {
  return equalPart("durations.", [&](CampaignPlan& a, CampaignPlan& b) {
    a.durations = *this;
    b.durations = o;
  });
}
bool TwoPositionConfig::operator==(const TwoPositionConfig& o) const {
  return equalPart("two_position.", [&](CampaignPlan& a, CampaignPlan& b) {
    a.two_position = *this;
    b.two_position = o;
  });
}
bool OrderConfig::operator==(const OrderConfig& o) const {
  return equalPart("order.", [&](CampaignPlan& a, CampaignPlan& b) {
    a.order = *this;
    b.order = o;
  });
}
bool Gates::operator==(const Gates& o) const {
  return equalPart("gates.", [&](CampaignPlan& a, CampaignPlan& b) {
    a.gates = *this;
    b.gates = o;
  });
}
// Limits are one field of the table (the map), so their own members are compared here.
bool AcceptanceLimits::operator==(const AcceptanceLimits& o) const {
  return pass_deg == o.pass_deg && marginal_deg == o.marginal_deg;
}
bool CampaignPlan::operator==(const CampaignPlan& o) const {
  return equalUnder("", *this, o);
}
bool TrialSpec::operator==(const TrialSpec& o) const {
  return index == o.index && azimuth_index == o.azimuth_index && azimuth_deg == o.azimuth_deg &&
         algorithm == o.algorithm && repeat == o.repeat;
}

// ---------------------------------------------------------------------------------------------

namespace {
CampaignPlan readPlan(const json& doc, const std::string& source, bool stored) {
  const Context ctx(source, stored);
  Objects objects(ctx, doc, fields());
  CampaignPlan plan;
  for (const Field& f : fields()) {
    const ObjectReader& in = objects.at(parentOf(f.path));
    f.read(in, keyOf(f.path), plan);
    if (f.check) f.check(in, plan);
  }
  checkDevices(objects.at(""), plan);
  return plan;
}
}  // namespace

CampaignPlan campaignPlanFromJson(const json& doc, const std::string& source) {
  return readPlan(doc, source, false);
}

CampaignPlan campaignPlanFromStoredJson(const json& doc, const std::string& source) {
  return readPlan(doc, source, true);
}

json campaignPlanToJson(const CampaignPlan& plan) {
  json doc = json::object();
  for (const Field& f : fields()) {
    if (f.written && !f.written(plan)) continue;
    json* object = &doc;
    std::string key = f.path;
    for (std::size_t dot = key.find('.'); dot != std::string::npos; dot = key.find('.')) {
      object = &(*object)[key.substr(0, dot)];
      key = key.substr(dot + 1);
    }
    f.write(plan, *object, key);
  }
  return doc;
}

est::Parameters planParameters(const CampaignPlan& plan, const std::string& plan_dir) {
  using nf::units::kRadPerDeg;
  const SimulationConfig& sim = plan.devices.simulation;
  est::Parameters p = est::Parameters::reference();
  if (!sim.parameters_file.empty()) {
    std::filesystem::path file(sim.parameters_file);
    if (file.is_relative()) file = std::filesystem::path(plan_dir) / file;
    p = loadParameterFile(file.string());
  } else if (!sim.parameters.is_null()) {
    p = parametersFromJson(sim.parameters, "campaign.devices.simulation.parameters");
  }
  p.site.latitude = plan.bench.latitude_deg * kRadPerDeg;
  p.site.height = plan.bench.height_m;
  p.schedule.duration = plan.durations.fine_s;
  p.schedule.rotation_rate = plan.rotation_rate_deg_s * kRadPerDeg;
  p.schedule.flip_time = plan.two_position.flip_time_s;
  p.schedule.flip_duration = plan.two_position.flip_duration_s;
  p.mounting = knownMounting(plan.mounting);
  return p;
}

est::Mounting knownMounting(const MountingConfig& mounting) {
  est::Mounting m;
  m.lever_arm = Eigen::Vector3d(mounting.lever_arm_m.data());
  m.misalignment = Eigen::Vector3d(mounting.misalignment_deg.data()) * units::kRadPerDeg;
  return m;
}

}  // namespace nf::bench