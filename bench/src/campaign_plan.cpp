// The campaign plan's fields and rules: one table of its fields (path, reader, writer, equality),
// the cross-field checks and the file's load and save. About 640 lines because the table is the
// plan: every field is one row here, and splitting the rows across files would hide which fields
// exist; the table machinery itself is in plan_reader.h.
#include "nf/bench/campaign_plan.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <stdexcept>
#include <utility>

#include "nf/bench/lab_link.h"
#include "nf/core/enum_names.h"
#include "nf/core/units.h"
#include "nf/hal/device_url.h"
#include "nf/hal/hal_error.h"
#include "nf/input/json_input.h"
#include "plan_reader.h"

namespace nf::bench {

using nlohmann::json;
using namespace plan_detail;

// ---------------------------------------------------------------------------------------------
// Names.

namespace {

constexpr EnumNames<TurntableKind, 2> kTurntableKindNames = {
    {{TurntableKind::kSimulated, "simulated"}, {TurntableKind::kModbus, "modbus"}}};
constexpr EnumNames<ImuKind, 4> kImuKindNames = {{{ImuKind::kSimulated, "simulated"},
                                                  {ImuKind::kSocketCan, "socketcan"},
                                                  {ImuKind::kSlcan, "slcan"},
                                                  {ImuKind::kCandump, "candump"}}};
constexpr EnumNames<OrderMode, 3> kOrderModeNames = {{{OrderMode::kInterleaved, "interleaved"},
                                                      {OrderMode::kShuffled, "shuffled"},
                                                      {OrderMode::kSequential, "sequential"}}};
constexpr EnumNames<Verdict, 3> kVerdictNames = {
    {{Verdict::kPass, "pass"}, {Verdict::kMarginal, "marginal"}, {Verdict::kFail, "fail"}}};
static_assert(namesAreUnique(kTurntableKindNames) && namesAreUnique(kImuKindNames) && namesAreUnique(kOrderModeNames) &&
              namesAreUnique(kVerdictNames));

}  // namespace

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

// ---------------------------------------------------------------------------------------------
// The plan's fields (the machinery is in plan_reader.h).

namespace {

constexpr double kAzimuthGroupToleranceDeg = 1e-6;  // as report.cpp's grouping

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

template <typename At>
Field connection(std::string path, At at, ImuKind owner) {
  return row(
             std::move(path), at,
             [at, owner](const ObjectReader& in, const std::string& key, CampaignPlan& p) {
               readImuConnection(in, key, owner, at(p), p.devices.imu.kind);
             },
             plainWrite(at))
      .when([owner](const CampaignPlan& p) { return p.devices.imu.kind == owner; });
}

bool uses(const CampaignPlan& plan, est::Algorithm a) {
  return std::find(plan.algorithms.begin(), plan.algorithms.end(), a) != plan.algorithms.end();
}

// --- Fields whose reading is more than a type and a range. ---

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
    lim.pass_deg = one.number("pass_deg", lim.pass_deg, {0.0, 180.0, true, false});
    lim.marginal_deg = one.number("marginal_deg", lim.marginal_deg, {0.0, 180.0, true, false});
    if (lim.marginal_deg < lim.pass_deg) {
      in.context().fail(one.at("marginal_deg"), num(lim.marginal_deg) + " is below pass_deg " + num(lim.pass_deg));
    }
    plan.limits[a] = lim;
  }
}

// A vector of the IMU's mounting: exactly three numbers (body x, y, z), each in `range`; written
// only where it is not zero (zero is the default: no lever arm, no misalignment).
template <typename At>
Field vector3(std::string path, At at, Range range) {
  return row(
             std::move(path), at,
             [at, range](const ObjectReader& in, const std::string& key, CampaignPlan& p) {
               if (!in.has(key)) return;
               const json& v = in.raw(key);
               if (!v.is_array() || v.size() != 3) {
                 in.context().fail(in.at(key),
                                   "must be a list of 3 numbers (body x, y, z), got " + input::jsonExcerpt(v));
               }
               for (std::size_t i = 0; i < 3; ++i) {
                 at(p)[i] = in.checkedNumber(v[i], in.at(key) + "[" + std::to_string(i) + "]", range);
               }
             },
             plainWrite(at))
      .when([at](const CampaignPlan& p) {
        const auto& v = at(p);
        return v[0] != 0.0 || v[1] != 0.0 || v[2] != 0.0;
      });
}

// A field of devices.simulation.timing: written only where it is not the ideal lab's.
template <typename At>
Field timing(std::string path, At at, Range range) {
  return number(std::move(path), at, range).when([at](const CampaignPlan& p) { return at(p) != 0.0; });
}

// A jitter must stay below the bench's shortest poll period (0.1 s), or polls would overtake each
// other: not a lab that can occur.
template <typename At>
Field jitter(std::string path, At at) {
  return row(
             std::move(path), at,
             [at](const ObjectReader& in, const std::string& key, CampaignPlan& p) {
               const double v = in.number(key, at(p), Range{0.0, 1e9});
               if (v >= 100.0) {
                 in.context().fail(in.at(key), num(v) + " ms is not below the bench's shortest poll period, 100 ms");
               }
               at(p) = v;
             },
             plainWrite(at))
      .when([at](const CampaignPlan& p) { return at(p) != 0.0; });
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

// --- Cross-field rules, each run after the last field it reads. ---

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

// The devices' kinds against each other and the reference: only known once all are read.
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

// The accessor of a row: one generic lambda per member, spelled once.
// clang-format off
// NOLINTNEXTLINE(bugprone-macro-parentheses): `member` is a member path, which cannot be parenthesised
#define NF_AT(member) [](auto& p) -> auto& { return p.member; }
// clang-format on

const std::vector<Field>& fields() {
  static const std::vector<Field> table = [] {
    using R = Range;
    const auto is_imu = [](ImuKind k) { return [k](const CampaignPlan& p) { return p.devices.imu.kind == k; }; };
    std::vector<Field> f;
    f.push_back(integer("version", NF_AT(version), 1, 1));
    f.push_back(custom("name", NF_AT(name), readName));
    f.push_back(text("description", NF_AT(description)));
    const WhenFn has_unit = [](const CampaignPlan& p) {
      return !p.unit_under_test.model.empty() || !p.unit_under_test.serial.empty();
    };
    f.push_back(label("unit_under_test.model", NF_AT(unit_under_test.model)).when(has_unit));
    f.push_back(label("unit_under_test.serial", NF_AT(unit_under_test.serial)).when(has_unit));
    f.push_back(
        label("operator", NF_AT(operator_name)).when([](const CampaignPlan& p) { return !p.operator_name.empty(); }));
    f.push_back(custom("bench_id", NF_AT(bench_id), readBenchId).when([](const CampaignPlan& p) {
      return !p.bench_id.empty();
    }));

    f.push_back(number("bench.latitude_deg", NF_AT(bench.latitude_deg), R{-89.0, 89.0}));
    f.push_back(number("bench.height_m", NF_AT(bench.height_m), R{-500.0, 10000.0}));
    f.push_back(choice("bench.reference", NF_AT(bench.reference), db::kReferenceSourceNames));
    f.push_back(custom("bench.surveyed_heading_deg", NF_AT(bench.surveyed_heading_deg), readSurveyedHeading,
                       [](const CampaignPlan& p, json& o, const std::string& key) {
                         if (p.bench.surveyed_heading_deg) o[key] = *p.bench.surveyed_heading_deg;
                       }));
    f.push_back(number("bench.table_heading_deg", NF_AT(bench.table_heading_deg), R{0.0, 360.0, false, true}));
    f.push_back(number("bench.tilt.pitch_deg", NF_AT(bench.tilt_pitch_deg), R{-10.0, 10.0}));
    f.push_back(number("bench.tilt.roll_deg", NF_AT(bench.tilt_roll_deg), R{-10.0, 10.0}));

    f.push_back(
        choice("devices.turntable.kind", NF_AT(devices.turntable.kind), kTurntableKindNames).then(checkModbusUrlGiven));
    f.push_back(text("devices.turntable.url", NF_AT(devices.turntable.url)).then(checkTurntableUrl));
    f.push_back(text("devices.turntable.profile", NF_AT(devices.turntable.profile)));
    f.push_back(
        integer("devices.turntable.response_timeout_ms", NF_AT(devices.turntable.response_timeout_ms), 1, 60000));
    f.push_back(
        integer("devices.turntable.watchdog_timeout_ms", NF_AT(devices.turntable.watchdog_timeout_ms), 0, 65535));
    f.push_back(number("devices.turntable.move_timeout_s", NF_AT(devices.turntable.move_timeout_s),
                       R{0.0, 3600.0, true, false}));

    f.push_back(choice("devices.imu.kind", NF_AT(devices.imu.kind), kImuKindNames));
    f.push_back(connection("devices.imu.interface", NF_AT(devices.imu.interface), ImuKind::kSocketCan)
                    .then([](const ObjectReader& in, const CampaignPlan& p) {
                      if (p.devices.imu.kind == ImuKind::kSocketCan)
                        checkAddress(in, "interface", [&] { hal::checkCanInterface(p.devices.imu.interface); });
                    }));
    f.push_back(connection("devices.imu.port", NF_AT(devices.imu.port), ImuKind::kSlcan)
                    .then([](const ObjectReader& in, const CampaignPlan& p) {
                      if (p.devices.imu.kind == ImuKind::kSlcan)
                        checkAddress(in, "port", [&] { hal::SlcanPort::parse(p.devices.imu.port); });
                    }));
    f.push_back(custom("devices.imu.bitrate", NF_AT(devices.imu.bitrate), readBitrate).when(is_imu(ImuKind::kSlcan)));
    f.push_back(connection("devices.imu.file", NF_AT(devices.imu.file), ImuKind::kCandump));
    f.push_back(number("devices.imu.sample_rate_hz", NF_AT(devices.imu.sample_rate_hz), R{1.0, 10000.0}));
    f.push_back(number("devices.imu.read_timeout_s", NF_AT(devices.imu.read_timeout_s), R{0.0, 60.0, true, false}));
    f.push_back(
        number("devices.imu.warmup_s", NF_AT(devices.imu.warmup_s), R{0.0, 1e7}).when([](const CampaignPlan& p) {
          return p.devices.imu.warmup_s != 0.0;
        }));
    f.push_back(text("devices.imu.profile", NF_AT(devices.imu.profile), Empty::kRefusedWhenGiven)
                    .when([](const CampaignPlan& p) { return !p.devices.imu.profile.empty(); }));

    f.push_back(seed("devices.simulation.seed", NF_AT(devices.simulation.seed)));
    f.push_back(custom("devices.simulation.speed", NF_AT(devices.simulation.speed), readSpeed,
                       [](const CampaignPlan& p, json& o, const std::string& key) {
                         const double speed = p.devices.simulation.speed;
                         o[key] = speed == 0.0 ? json("max") : json(speed);
                       }));
    f.push_back(
        text("devices.simulation.parameters_file", NF_AT(devices.simulation.parameters_file), Empty::kRefusedWhenGiven)
            .when([](const CampaignPlan& p) { return !p.devices.simulation.parameters_file.empty(); }));
    f.push_back(custom("devices.simulation.parameters", NF_AT(devices.simulation.parameters), readInlineParameters)
                    .when([](const CampaignPlan& p) { return !p.devices.simulation.parameters.is_null(); }));

    const R lever{-kLeverArmLimitM, kLeverArmLimitM};
    const R misalignment{-kMisalignmentLimitDeg, kMisalignmentLimitDeg};
    f.push_back(vector3("devices.simulation.lever_arm_m", NF_AT(devices.simulation.lever_arm_m), lever));
    f.push_back(
        vector3("devices.simulation.misalignment_deg", NF_AT(devices.simulation.misalignment_deg), misalignment));
    // The simulated lab's timing (docs/campaign-plan.md "Timing").
    f.push_back(custom("devices.simulation.timing.latch", NF_AT(devices.simulation.timing.latch), readLatch)
                    .when([](const CampaignPlan& p) { return !p.devices.simulation.timing.latch; }));
    const R delay_ms{0.0, 250.0};
    f.push_back(timing("devices.simulation.timing.modbus.request_mean_ms",
                       NF_AT(devices.simulation.timing.request_mean_ms), delay_ms));
    f.push_back(jitter("devices.simulation.timing.modbus.request_jitter_ms",
                       NF_AT(devices.simulation.timing.request_jitter_ms)));
    f.push_back(timing("devices.simulation.timing.modbus.response_mean_ms",
                       NF_AT(devices.simulation.timing.response_mean_ms), delay_ms));
    f.push_back(jitter("devices.simulation.timing.modbus.response_jitter_ms",
                       NF_AT(devices.simulation.timing.response_jitter_ms)));
    f.push_back(timing("devices.simulation.timing.modbus.spike_probability",
                       NF_AT(devices.simulation.timing.spike_probability), R{0.0, 1.0}));
    f.push_back(
        timing("devices.simulation.timing.modbus.spike_ms", NF_AT(devices.simulation.timing.spike_ms), delay_ms));
    f.push_back(
        custom("devices.simulation.timing.modbus.rtu_baud", NF_AT(devices.simulation.timing.rtu_baud), readRtuBaud)
            .when([](const CampaignPlan& p) { return p.devices.simulation.timing.rtu_baud != 0; }));
    const R ppm{-1000.0, 1000.0};
    f.push_back(timing("devices.simulation.timing.imu_clock.offset_ppm",
                       NF_AT(devices.simulation.timing.imu_clock_offset_ppm), ppm));
    f.push_back(timing("devices.simulation.timing.imu_clock.drift_ppm_h",
                       NF_AT(devices.simulation.timing.imu_clock_drift_ppm_h), ppm));
    f.push_back(
        timing("devices.simulation.timing.can.latency_ms", NF_AT(devices.simulation.timing.can_latency_ms), delay_ms));
    f.push_back(jitter("devices.simulation.timing.can.jitter_ms", NF_AT(devices.simulation.timing.can_jitter_ms)));
    f.push_back(timing("devices.simulation.timing.can.burst_period_s", NF_AT(devices.simulation.timing.burst_period_s),
                       R{0.0, 3600.0}));
    f.push_back(
        integer("devices.simulation.timing.can.burst_samples", NF_AT(devices.simulation.timing.burst_samples), 0, 1000)
            .when([](const CampaignPlan& p) { return p.devices.simulation.timing.burst_samples != 0; })
            .then(checkBursts));

    f.push_back(vector3("mounting.lever_arm_m", NF_AT(mounting.lever_arm_m), lever));
    f.push_back(vector3("mounting.misalignment_deg", NF_AT(mounting.misalignment_deg), misalignment));

    f.push_back(custom("azimuths_deg", NF_AT(azimuths_deg), readAzimuths));
    f.push_back(integer("repeats", NF_AT(repeats), 1, 1000));
    f.push_back(custom("algorithms", NF_AT(algorithms), readAlgorithms,
                       [](const CampaignPlan& p, json& o, const std::string& key) {
                         json names = json::array();
                         for (est::Algorithm a : p.algorithms) names.push_back(std::string(est::algorithmName(a)));
                         o[key] = names;
                       }));
    f.push_back(number("durations.settle_s", NF_AT(durations.settle_s), R{0.0, 3600.0}));
    f.push_back(number("durations.coarse_s", NF_AT(durations.coarse_s), R{1.0, 3600.0}));
    f.push_back(number("durations.fine_s", NF_AT(durations.fine_s), R{1.0, 86400.0}));
    f.push_back(number("two_position.flip_time_s", NF_AT(two_position.flip_time_s), R{0.0, 86400.0}));
    f.push_back(number("two_position.flip_duration_s", NF_AT(two_position.flip_duration_s), R{0.1, 600.0})
                    .then(checkFlipInsideFine));
    f.push_back(number("rotation_rate_deg_s", NF_AT(rotation_rate_deg_s), R{0.1, 360.0}).then(checkWholeTurnInFine));
    f.push_back(choice("order.mode", NF_AT(order.mode), kOrderModeNames));
    f.push_back(seed("order.seed", NF_AT(order.seed)));
    f.push_back(integer("max_attempts", NF_AT(max_attempts), 1, 100));
    f.push_back(number("gates.max_tilt_deg", NF_AT(gates.max_tilt_deg), R{0.0, 90.0, true, false}));
    f.push_back(number("gates.noise_ratio_max", NF_AT(gates.noise_ratio_max), R{1.0, 1000.0}));
    f.push_back(integer("gates.max_missing_samples", NF_AT(gates.max_missing_samples), 0, 1000000));
    f.push_back(custom("limits", NF_AT(limits), readLimits, [](const CampaignPlan& p, json& o, const std::string& key) {
      json limits = json::object();
      for (const auto& [a, lim] : p.limits) {
        limits[std::string(est::algorithmName(a))] = {{"pass_deg", lim.pass_deg}, {"marginal_deg", lim.marginal_deg}};
      }
      o[key] = limits;
    }));
    f.push_back(number("converge_threshold_deg", NF_AT(converge_threshold_deg), R{0.0, 180.0, true, false}));
    f.push_back(custom("publish_to", NF_AT(publish_to), readPublishTo).when([](const CampaignPlan& p) {
      return !p.publish_to.empty();
    }));
    return f;
  }();
  return table;
}

#undef NF_AT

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

CampaignPlan loadCampaignPlan(const std::string& path) {
  json doc;
  try {
    doc = input::readJsonFile(path, "campaign plan");
  } catch (const input::InputError& e) {
    throw ConfigError(e.what());
  }
  CampaignPlan plan = campaignPlanFromJson(doc, path);
  if (!plan.devices.simulation.parameters_file.empty()) {
    std::string dir = std::filesystem::path(path).parent_path().string();
    try {
      planParameters(plan, dir.empty() ? "." : dir);
    } catch (const ConfigError& e) {
      throw ConfigError(path + ": campaign.devices.simulation.parameters_file: " + e.what(),
                        "campaign.devices.simulation.parameters_file");
    }
  }
  return plan;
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
