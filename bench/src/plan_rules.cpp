// The rules of the plan's fields whose reading is more than a type and a range, and the checks
// across fields; the table that names them is in plan_fields.cpp.
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "nf/bench/lab_link.h"
#include "nf/hal/device_url.h"
#include "nf/hal/hal_error.h"
#include "nf/input/json_input.h"
#include "plan_rules.h"

namespace nf::bench::plan_detail {

using nlohmann::json;

namespace {
constexpr double kAzimuthGroupToleranceDeg = 1e-6;  // as report.cpp's grouping
}  // namespace

// An IMU connection field belongs to one kind: required there, refused elsewhere (where it would
// be silently ignored).
void readImuConnection(const ObjectReader& in, const std::string& key, ImuKind owner, std::string& target,
                       ImuKind kind) {
  const std::string owner_name(imuKindName(owner));
  if (kind == owner) {
    if (!in.has(key)) in.context().fail(in.at(key), "required for kind '" + owner_name + "'");
    target = in.string(key, "");
    if (target.empty()) in.context().fail(in.at(key), "must not be empty");
  } else if (in.has(key)) {
    in.context().fail(in.at(key), "only for kind '" + owner_name + "'");
  }
}

void readName(const ObjectReader& in, const std::string& key, CampaignPlan& plan) {
  if (!in.has(key)) in.context().fail(in.at(key), "required: a name of 1..200 characters");
  plan.name = in.string(key, "");
  if (plan.name.empty() || plan.name.size() > 200) {
    in.context().fail(in.at(key), "length " + std::to_string(plan.name.size()) + " is outside [1, 200]");
  }
}

void readSurveyedHeading(const ObjectReader& in, const std::string& key, CampaignPlan& plan) {
  BenchConfig& b = plan.bench;
  if (in.has(key)) {
    if (b.reference != ReferenceSource::kSurveyed)
      in.context().fail(in.at(key), "only allowed with reference 'surveyed'");
    b.surveyed_heading_deg = in.number(key, 0.0, {0.0, 360.0, false, true});
  } else if (b.reference == ReferenceSource::kSurveyed) {
    in.context().fail(in.at(key), "required with reference 'surveyed', in [0, 360)");
  }
}

void readBitrate(const ObjectReader& in, const std::string& key, CampaignPlan& plan) {
  ImuConfig& imu = plan.devices.imu;
  if (!in.has(key)) return;
  if (imu.kind != ImuKind::kSlcan) in.context().fail(in.at(key), "only for kind 'slcan'");
  const int rate = in.integer(key, imu.bitrate, 1, 1000000);
  checkAddress(in, key.c_str(), [&] { hal::checkSlcanBitrate(rate); });
  imu.bitrate = rate;
}

void readSpeed(const ObjectReader& in, const std::string& key, CampaignPlan& plan) {
  if (!in.has(key)) return;
  const json& v = in.raw(key);
  const std::string allowed = "must be \"max\" or a number in (0, 1e6], got " + input::jsonExcerpt(v);
  if (v.is_string()) {
    if (v.get<std::string>() != "max") in.context().fail(in.at(key), allowed);
    plan.devices.simulation.speed = 0.0;
  } else if (v.is_number()) {
    plan.devices.simulation.speed = in.checkedNumber(v, in.at(key), {0.0, 1e6, true, false});
  } else {
    in.context().fail(in.at(key), allowed);
  }
}

void readInlineParameters(const ObjectReader& in, const std::string& key, CampaignPlan& plan) {
  if (!in.has(key)) return;
  if (in.has("parameters_file")) in.context().fail(in.at(key), "give either parameters or parameters_file, not both");
  const json& p = in.raw(key);
  const std::string path = in.at(key);
  if (!p.is_object()) in.context().fail(path, "must be an object, got " + input::jsonExcerpt(p));
  for (const char* section : {"site", "schedule"}) {
    if (p.contains(section)) {
      in.context().fail(path + "." + section,
                        std::string("not allowed here: set the ") +
                            (section == std::string("site")
                                 ? "site in campaign.bench"
                                 : "schedule in campaign.durations, two_position and rotation_rate_deg_s"));
    }
  }
  try {
    parametersFromJson(p, path);
  } catch (const ConfigError& e) {
    // parametersFromJson names its field under the path we gave it; add only the file prefix.
    in.context().fail(path, std::string(e.what()).substr(path.size() + 2),
                      e.field().empty() ? path : path + "." + e.field());
  }
  plan.devices.simulation.parameters = p;
}

void readAzimuths(const ObjectReader& in, const std::string& key, CampaignPlan& plan) {
  const Context& ctx = in.context();
  if (!in.has(key)) ctx.fail(in.at(key), "required: a list of 1..360 azimuths in [0, 360)");
  const json& az = in.raw(key);
  if (!az.is_array() || az.empty())
    ctx.fail(in.at(key), "must be a non-empty list of numbers in [0, 360), got " + input::jsonExcerpt(az));
  if (az.size() > 360) ctx.fail(in.at(key), std::to_string(az.size()) + " azimuths, at most 360");
  plan.azimuths_deg.clear();
  for (std::size_t k = 0; k < az.size(); ++k) {
    const std::string path = in.at(key) + "[" + std::to_string(k) + "]";
    const double a = in.checkedNumber(az[k], path, {0.0, 360.0, false, true});
    for (std::size_t j = 0; j < plan.azimuths_deg.size(); ++j) {
      // Reports group azimuths that agree within 1e-6 deg; two such plan azimuths would merge.
      if (std::abs(plan.azimuths_deg[j] - a) <= kAzimuthGroupToleranceDeg) {
        ctx.fail(path, num(a) + " repeats campaign.azimuths_deg[" + std::to_string(j) + "] (use repeats)");
      }
    }
    plan.azimuths_deg.push_back(a);
  }
}

void readAlgorithms(const ObjectReader& in, const std::string& key, CampaignPlan& plan) {
  if (!in.has(key)) return;
  const Context& ctx = in.context();
  const std::string names = est::algorithmNameList();
  const json& al = in.raw(key);
  if (!al.is_array() || al.empty()) {
    ctx.fail(in.at(key), "must be a non-empty list of " + names + ", got " + input::jsonExcerpt(al));
  }
  plan.algorithms.clear();
  for (std::size_t k = 0; k < al.size(); ++k) {
    const std::string path = in.at(key) + "[" + std::to_string(k) + "]";
    if (!al[k].is_string()) ctx.fail(path, "must be a string (" + names + "), got " + input::jsonExcerpt(al[k]));
    const auto a = est::algorithmFromName(al[k].get<std::string>());
    if (!a) ctx.fail(path, "'" + input::excerpt(al[k].get<std::string>()) + "' is not one of " + names);
    if (uses(plan, *a)) ctx.fail(path, "'" + input::excerpt(al[k].get<std::string>()) + "' is listed twice");
    plan.algorithms.push_back(*a);
  }
}

// One object per algorithm name; every algorithm of the plan gets an entry (defaults filled in).
void readLimits(const ObjectReader& in, const std::string& key, CampaignPlan& plan) {
  std::vector<std::string> names;
  for (est::Algorithm a : est::kAllAlgorithms) names.emplace_back(est::algorithmName(a));
  const ObjectReader l = in.object(key, names);
  plan.limits.clear();
  for (est::Algorithm a : est::kAllAlgorithms) {
    const std::string name(est::algorithmName(a));
    if (!l.has(name) && !uses(plan, a)) continue;
    const ObjectReader one = l.object(name, {"pass_deg", "marginal_deg"});
    AcceptanceLimits lim = defaultLimits(a);
    lim.pass_deg = one.number("pass_deg", lim.pass_deg, kLimitRange);
    lim.marginal_deg = one.number("marginal_deg", lim.marginal_deg, kLimitRange);
    if (lim.marginal_deg < lim.pass_deg) {
      in.context().fail(one.at("marginal_deg"), num(lim.marginal_deg) + " is below pass_deg " + num(lim.pass_deg));
    }
    plan.limits[a] = lim;
  }
}

void checkModbusUrlGiven(const ObjectReader& in, const CampaignPlan& plan) {
  if (plan.devices.turntable.kind == TurntableKind::kModbus && !in.has("url")) {
    in.context().fail(in.at("url"), "required for kind 'modbus' (tcp://HOST[:PORT] or rtu:DEVICE[?baud=N&...])");
  }
}

// A simulated turntable's server listens there (port 0: a free one); a real one is connected to.
void checkTurntableUrl(const ObjectReader& in, const CampaignPlan& plan) {
  const TurntableConfig& tt = plan.devices.turntable;
  checkAddress(in, "url", [&] {
    hal::ModbusUrl::parse(tt.url, tt.kind == TurntableKind::kSimulated ? hal::UrlUse::kListen : hal::UrlUse::kConnect);
  });
}

// Only a two-position campaign turns at flip_time_s; in others the defaults must not get in the
// way of a short fine alignment.
void checkFlipInsideFine(const ObjectReader& in, const CampaignPlan& plan) {
  const TwoPositionConfig& f = plan.two_position;
  if (uses(plan, est::Algorithm::kTwoPosition) && f.flip_time_s + f.flip_duration_s >= plan.durations.fine_s) {
    in.context().fail(in.at("flip_time_s"), num(f.flip_time_s) + " + flip_duration_s " + num(f.flip_duration_s) +
                                                " must end before durations.fine_s " + num(plan.durations.fine_s));
  }
}

// The extended observation integrates the gyros over whole turns (docs/theory.md §6).
void checkWholeTurnInFine(const ObjectReader& in, const CampaignPlan& plan) {
  const double turn_s = 360.0 / plan.rotation_rate_deg_s;
  if (uses(plan, est::Algorithm::kContinuousExt) && turn_s > plan.durations.fine_s) {
    in.context().fail(in.at("rotation_rate_deg_s"), num(plan.rotation_rate_deg_s) + " deg/s turns once in " +
                                                        num(turn_s) + " s, longer than durations.fine_s " +
                                                        num(plan.durations.fine_s) +
                                                        " (continuous-ext needs at least one full turn)");
  }
}

void readBenchId(const ObjectReader& in, const std::string& key, CampaignPlan& plan) {
  plan.bench_id = in.string(key, "");
  if (in.has(key) && !isBenchId(plan.bench_id)) {
    in.context().fail(in.at(key), "use 1..63 letters, digits, '-', '_' or '.' (a role name in the lab store)");
  }
}

// The lab store to publish to while the campaign runs: the same checks as `nfbench publish --to`,
// so a password never reaches the plan, the database or a log.
void readPublishTo(const ObjectReader& in, const std::string& key, CampaignPlan& plan) {
  plan.publish_to = in.string(key, "");
  if (!in.has(key)) return;
  const LabLink* lab = labLink();
  if (lab == nullptr) {
    // Not echoed, as below. Reading plans needs no database client (docs/architecture.md), so a
    // program without the lab link (a test, the fuzzer) cannot check the string and refuses it.
    in.context().fail(in.at(key), "this program has no lab store client, so it cannot publish");
  }
  if (!lab->isConnection(plan.publish_to)) {
    // Not echoed: a malformed URI may still hold a password.
    in.context().fail(in.at(key),
                      "must be a libpq connection string (a postgresql:// or postgres:// URI, or keyword=value) "
                      "without a password (docs/lab-store.md)");
  }
  try {
    lab->requireNoPassword(plan.publish_to, "publish_to");
  } catch (const std::runtime_error& e) {
    // The message after the option's name: it never quotes the URI, which holds the password.
    const std::string what = e.what();
    in.context().fail(in.at(key), what.substr(what.find(": ") + 2));
  }
}

void checkDevices(const ObjectReader& root, const CampaignPlan& plan) {
  const bool sim_table = plan.devices.turntable.kind == TurntableKind::kSimulated;
  const bool sim_imu = plan.devices.imu.kind == ImuKind::kSimulated;
  if (sim_imu && !sim_table) {
    // The simulated IMU feels the simulated world's table; a real table would move unseen.
    root.context().fail(root.at("devices.imu.kind"), "'simulated' needs a simulated turntable too");
  }
  if (plan.bench.reference == ReferenceSource::kTruth && !(sim_table && sim_imu)) {
    root.context().fail(root.at("bench.reference"),
                        "'truth' needs simulated turntable and imu; use 'surveyed' or 'mean-of-trials'");
  }
}

void checkImuInterface(const ObjectReader& in, const CampaignPlan& plan) {
  if (plan.devices.imu.kind == ImuKind::kSocketCan)
    checkAddress(in, "interface", [&] { hal::checkCanInterface(plan.devices.imu.interface); });
}

void checkImuPort(const ObjectReader& in, const CampaignPlan& plan) {
  if (plan.devices.imu.kind == ImuKind::kSlcan)
    checkAddress(in, "port", [&] { hal::SlcanPort::parse(plan.devices.imu.port); });
}

void readLatch(const ObjectReader& in, const std::string& key, CampaignPlan& plan) {
  if (!in.has(key)) return;
  const json& v = in.raw(key);
  if (!v.is_boolean()) in.context().fail(in.at(key), "must be true or false, got " + input::jsonExcerpt(v));
  plan.devices.simulation.timing.latch = v.get<bool>();
}

void readRtuBaud(const ObjectReader& in, const std::string& key, CampaignPlan& plan) {
  int& baud = plan.devices.simulation.timing.rtu_baud;
  baud = in.integer(key, baud, 0, 1000000);
  if (baud != 0 && baud < 1200) in.context().fail(in.at(key), num(baud) + " is neither 0 (TCP) nor in [1200, 1000000]");
}

// A burst holds samples back from the reader: both its fields or neither, and shorter than its
// period and than the world's lead (0.5 s; hal/sim_timing.h).
void checkBursts(const ObjectReader& in, const CampaignPlan& plan) {
  const SimTimingPlan& t = plan.devices.simulation.timing;
  if ((t.burst_samples == 0) != (t.burst_period_s == 0.0)) {
    in.context().fail(in.at("burst_samples"), "bursts need both burst_period_s > 0 and burst_samples > 0");
  }
  const double hold_s = t.burst_samples / plan.devices.imu.sample_rate_hz;
  if (t.burst_samples > 0 && (hold_s > 0.5 || hold_s >= t.burst_period_s)) {
    in.context().fail(in.at("burst_samples"), num(t.burst_samples) + " samples hold " + num(hold_s) +
                                                  " s, more than 0.5 s or than burst_period_s " +
                                                  num(t.burst_period_s));
  }
}

}  // namespace nf::bench::plan_detail
