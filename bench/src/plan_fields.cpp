// The campaign plan's field table: every field is one row (path, reader, writer, equality and
// what planFields() publishes of it). The readers with rules of their own are in plan_rules.cpp,
// the machinery in plan_reader.h; reading and writing whole plans in campaign_plan.cpp.
#include <cmath>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "nf/bench/plan_fields.h"
#include "nf/estimation/algorithm.h"
#include "plan_rules.h"

namespace nf::bench {

bool PlanRange::contains(double v) const {
  return std::isfinite(v) && (lo_open ? v > lo : v >= lo) && (hi_open ? v < hi : v <= hi);
}

std::string PlanRange::text() const {
  return std::string(lo_open ? "(" : "[") + plan_detail::num(lo) + ", " + plan_detail::num(hi) + (hi_open ? ")" : "]");
}

namespace plan_detail {

Field Field::describe(PlanFieldGroup group, std::string label, std::string unit, const std::string& meaning,
                      const std::string& after_default) && {
  PlanFieldInfo& i = info.front();
  i.group = group;
  i.label = std::move(label);
  i.unit = std::move(unit);
  i.help = meaning;
  help_after_default = after_default;
  return std::move(*this);
}

namespace {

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
  return typed(row(
                   std::move(path), at,
                   [at](const ObjectReader& in, const std::string& key, CampaignPlan& p) {
                     const double v = in.number(key, at(p), Range{-1e9, 1e9});
                     if (!(v >= 0.0 && v < 100.0)) {
                       in.context().fail(in.at(key), num(v) +
                                                         " is outside [0, 100) ms: a jitter is never negative "
                                                         "and stays below the bench's shortest poll period");
                     }
                     at(p) = v;
                   },
                   plainWrite(at)),
               PlanFieldKind::kNumber, Range{0.0, 100.0, false, true})
      .when([at](const CampaignPlan& p) { return at(p) != 0.0; });
}

// A limit's help names every algorithm's default: one text for all four rows of a bound.
std::string limitDefaults(double AcceptanceLimits::*bound) {
  std::string out;
  for (est::Algorithm a : est::kAllAlgorithms) {
    out += (out.empty() ? "" : ", ") + std::string(est::algorithmName(a)) + " " +
           fmt::format("{:.1f}", defaultLimits(a).*bound);
  }
  return out;
}

std::vector<PlanFieldInfo> limitParts() {
  const std::string pass_help = "Verdict pass if |heading error| ≤ pass_deg [deg]. " + kLimitRange.text() +
                                ", with pass_deg ≤ marginal_deg; default " +
                                limitDefaults(&AcceptanceLimits::pass_deg) + ".";
  const std::string marginal_help = "Verdict marginal if |heading error| ≤ marginal_deg [deg], fail above. " +
                                    kLimitRange.text() + "; default " + limitDefaults(&AcceptanceLimits::marginal_deg) +
                                    ".";
  std::vector<PlanFieldInfo> parts;
  for (est::Algorithm a : est::kAllAlgorithms) {
    const std::string prefix = "limits." + std::string(est::algorithmName(a)) + ".";
    const AcceptanceLimits defaults = defaultLimits(a);
    for (const auto& [key, label, value, help] :
         {std::tuple{"pass_deg", "pass ≤", defaults.pass_deg, &pass_help},
          std::tuple{"marginal_deg", "marginal ≤", defaults.marginal_deg, &marginal_help}}) {
      PlanFieldInfo i = fieldInfo(prefix + key, PlanFieldKind::kNumber, kLimitRange);
      i.default_value = value;
      i.group = PlanFieldGroup::kLimits;
      i.label = label;
      i.unit = "deg";
      i.help = *help;
      parts.push_back(std::move(i));
    }
  }
  return parts;
}

// The default a plan without the field gets (what campaignPlanToJson writes for a default plan),
// and, for a described number, the allowed range and that default after the help's meaning.
void completeInfo(Field& f) {
  if (f.info.size() != 1 || f.info.front().path != f.path) return;  // member-wise parts: complete already
  PlanFieldInfo& i = f.info.front();
  json o = json::object();
  f.write(CampaignPlan{}, o, "value");
  if (o.contains("value")) i.default_value = o["value"];
  if (i.help.empty() || f.help_after_default.empty()) return;
  std::string allowed;
  switch (i.kind) {
    case PlanFieldKind::kNumber:
      allowed = i.range->text();
      break;
    case PlanFieldKind::kInteger:
      allowed = "Integer in " + i.range->text();
      break;
    case PlanFieldKind::kSeed:
      allowed = "Integer in [0, 2^64 − 1]";
      break;
    default:
      return;  // its rules are in its meaning
  }
  const std::string default_text =
      i.default_value.is_number_float() ? num(i.default_value.get<double>()) : i.default_value.dump();
  i.help += " " + allowed + "; default " + default_text + f.help_after_default;
}

}  // namespace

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
    f.push_back(typed(custom("name", NF_AT(name), readName), PlanFieldKind::kText)
                    .describe(PlanFieldGroup::kTrials, "Name", "",
                              "Campaign name, shown in reports. 1..200 characters; required."));
    f.push_back(text("description", NF_AT(description)));
    const WhenFn has_unit = [](const CampaignPlan& p) {
      return !p.unit_under_test.model.empty() || !p.unit_under_test.serial.empty();
    };
    f.push_back(label("unit_under_test.model", NF_AT(unit_under_test.model)).when(has_unit));
    f.push_back(label("unit_under_test.serial", NF_AT(unit_under_test.serial)).when(has_unit));
    f.push_back(
        label("operator", NF_AT(operator_name)).when([](const CampaignPlan& p) { return !p.operator_name.empty(); }));
    f.push_back(typed(custom("bench_id", NF_AT(bench_id), readBenchId), PlanFieldKind::kText)
                    .when([](const CampaignPlan& p) { return !p.bench_id.empty(); })
                    .describe(PlanFieldGroup::kLab, "Lab: bench id", "",
                              "This bench's id in the lab store (a role name): 1..63 letters, digits, '-', '_' or '.'; "
                              "empty: the host name.")
                    .hint("the host name"));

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
    f.push_back(
        connection("devices.imu.interface", NF_AT(devices.imu.interface), ImuKind::kSocketCan).then(checkImuInterface));
    f.push_back(connection("devices.imu.port", NF_AT(devices.imu.port), ImuKind::kSlcan).then(checkImuPort));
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

    f.push_back(custom("units", NF_AT(units), readUnits, writeUnits).when([](const CampaignPlan& p) {
      return !p.units.empty();
    }));
    f.push_back(typed(custom("azimuths_deg", NF_AT(azimuths_deg), readAzimuths), PlanFieldKind::kNumberList,
                      R{0.0, 360.0, false, true})
                    .describe(PlanFieldGroup::kTrials, "Azimuths", "deg",
                              "Table azimuths [deg], in plan order, comma-separated. 1..360 values in [0, 360), no two "
                              "within 1e-6; required.")
                    .hint("comma-separated, e.g. 0, 90, 180, 270"));
    f.push_back(integer("repeats", NF_AT(repeats), 1, 1000)
                    .describe(PlanFieldGroup::kTrials, "Repeats", "×", "Repeats of every azimuth × algorithm."));
    std::vector<std::string> algorithm_names;
    for (est::Algorithm a : est::kAllAlgorithms) algorithm_names.emplace_back(est::algorithmName(a));
    f.push_back(typed(custom("algorithms", NF_AT(algorithms), readAlgorithms,
                             [](const CampaignPlan& p, json& o, const std::string& key) {
                               json names = json::array();
                               for (est::Algorithm a : p.algorithms)
                                 names.push_back(std::string(est::algorithmName(a)));
                               o[key] = names;
                             }),
                      PlanFieldKind::kChoiceList, std::nullopt, algorithm_names)
                    .describe(PlanFieldGroup::kTrials, "Algorithms", "",
                              "The algorithms to compare, in plan order: distinct names from " +
                                  est::algorithmNameList() + "; default all four."));
    f.push_back(number("durations.settle_s", NF_AT(durations.settle_s), R{0.0, 3600.0})
                    .describe(PlanFieldGroup::kTrials, "Settle after move", "s",
                              "Wait after each move, before coarse alignment [s]."));
    f.push_back(number("durations.coarse_s", NF_AT(durations.coarse_s), R{1.0, 3600.0})
                    .describe(PlanFieldGroup::kTrials, "Coarse alignment", "s", "Coarse (analytic) alignment [s]."));
    f.push_back(
        number("durations.fine_s", NF_AT(durations.fine_s), R{1.0, 86400.0})
            .describe(PlanFieldGroup::kTrials, "Fine alignment", "s", "Fine alignment, the Kalman filter [s]."));
    f.push_back(number("two_position.flip_time_s", NF_AT(two_position.flip_time_s), R{0.0, 86400.0})
                    .describe(PlanFieldGroup::kTrials, "Two-position flip at", "s",
                              "Start of the 180° turn, counted from the start of fine alignment [s].",
                              ". With two-position: flip_time_s + flip_duration_s < durations.fine_s."));
    f.push_back(number("two_position.flip_duration_s", NF_AT(two_position.flip_duration_s), R{0.1, 600.0})
                    .then(checkFlipInsideFine)
                    .describe(PlanFieldGroup::kTrials, "Flip may take", "s",
                              "Time the turn may take from its command [s].",
                              ". A turn still under way after it fails the trial with a turntable failure."));
    f.push_back(number("rotation_rate_deg_s", NF_AT(rotation_rate_deg_s), R{0.1, 360.0})
                    .then(checkWholeTurnInFine)
                    .describe(PlanFieldGroup::kTrials, "Rotation rate", "deg/s",
                              "Table rate for continuous and continuous-ext [deg/s].",
                              ". With continuous-ext the table must make a full turn within the fine alignment: 360 / "
                              "rotation_rate_deg_s ≤ durations.fine_s."));
    f.push_back(choice("order.mode", NF_AT(order.mode), kOrderModeNames)
                    .describe(PlanFieldGroup::kTrials, "Order", "",
                              "Trial order: interleaved (default; at each azimuth every algorithm once, in rotated "
                              "order, so drift is spread over all), shuffled (the same blocks in random order from the "
                              "seed), sequential (algorithm-major; for debugging, not for comparisons)."));
    f.push_back(seed("order.seed", NF_AT(order.seed))
                    .describe(PlanFieldGroup::kTrials, "Shuffle seed", "", "Seed of the shuffled order.",
                              "; used by shuffled only."));
    f.push_back(integer("max_attempts", NF_AT(max_attempts), 1, 100)
                    .describe(PlanFieldGroup::kTrials, "Attempts per trial", "attempts",
                              "Attempts per trial before it is marked failed (1 = no retry)."));
    f.push_back(number("gates.max_tilt_deg", NF_AT(gates.max_tilt_deg), R{0.0, 90.0, true, false}));
    f.push_back(number("gates.noise_ratio_max", NF_AT(gates.noise_ratio_max), R{1.0, 1000.0}));
    f.push_back(integer("gates.max_missing_samples", NF_AT(gates.max_missing_samples), 0, 1000000));
    f.push_back(number("gates.max_timing_share", NF_AT(gates.max_timing_share), R{0.0, 10.0}));
    f.push_back(custom("limits", NF_AT(limits), readLimits, [](const CampaignPlan& p, json& o, const std::string& key) {
                  json limits = json::object();
                  for (const auto& [a, lim] : p.limits) {
                    limits[std::string(est::algorithmName(a))] = {{"pass_deg", lim.pass_deg},
                                                                  {"marginal_deg", lim.marginal_deg}};
                  }
                  o[key] = limits;
                }).parts(limitParts()));
    f.push_back(number("converge_threshold_deg", NF_AT(converge_threshold_deg), R{0.0, 180.0, true, false}));
    f.push_back(typed(custom("publish_to", NF_AT(publish_to), readPublishTo), PlanFieldKind::kText)
                    .when([](const CampaignPlan& p) { return !p.publish_to.empty(); })
                    .describe(PlanFieldGroup::kLab, "Publish to", "",
                              "The lab store the runner publishes each stored trial to, in the background: a libpq "
                              "connection string without a password, a postgresql:// or postgres:// URI or "
                              "keyword/value pairs (the password comes from ~/.pgpass or PGPASSWORD); empty: no "
                              "publishing.")
                    .hint("postgresql://host/lab (no publishing when empty)"));
    for (Field& field : f) completeInfo(field);
    return f;
  }();
  return table;
}

#undef NF_AT

}  // namespace plan_detail

const std::vector<PlanFieldInfo>& planFields() {
  static const std::vector<PlanFieldInfo> published = [] {
    std::vector<PlanFieldInfo> out;
    for (const plan_detail::Field& f : plan_detail::fields()) out.insert(out.end(), f.info.begin(), f.info.end());
    return out;
  }();
  return published;
}

const PlanFieldInfo* findPlanField(const std::string& path) {
  const std::string root = "campaign.";
  const std::string key = path.rfind(root, 0) == 0 ? path.substr(root.size()) : path;
  for (const PlanFieldInfo& i : planFields()) {
    if (i.path == key) return &i;
  }
  return nullptr;
}

}  // namespace nf::bench
