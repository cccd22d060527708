#include "nf/bench/campaign_plan.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <utility>

#include "nf/estimation/enum_names.h"
#include "nf/estimation/imu_simulator.h"
#include "nf/estimation/units.h"
#include "nf/hal/device_url.h"
#include "nf/hal/hal_error.h"
#include "nf/input/json_input.h"

namespace nf::bench {

using nlohmann::json;

// ---------------------------------------------------------------------------------------------
// Names.

namespace {

constexpr EnumNames<ReferenceSource, 3> kReferenceNames = {{{ReferenceSource::kTruth, "truth"},
                                                            {ReferenceSource::kSurveyed, "surveyed"},
                                                            {ReferenceSource::kMeanOfTrials, "mean-of-trials"}}};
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
static_assert(namesAreUnique(kReferenceNames) && namesAreUnique(kTurntableKindNames) && namesAreUnique(kImuKindNames) &&
              namesAreUnique(kOrderModeNames) && namesAreUnique(kVerdictNames));

}  // namespace

std::string_view referenceSourceName(ReferenceSource source) {
  return nameOf(kReferenceNames, source);
}
std::optional<ReferenceSource> referenceSourceFromName(std::string_view name) {
  return fromName(kReferenceNames, name);
}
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

AcceptanceLimits defaultLimits(est::Algorithm algorithm) {
  switch (algorithm) {
    case est::Algorithm::kFixed:
      return {2.0, 3.0};
    case est::Algorithm::kTwoPosition:
      return {1.0, 1.5};
    case est::Algorithm::kContinuous:
      return {0.2, 0.3};
    case est::Algorithm::kContinuousExt:
      return {0.2, 0.3};
  }
  return {0.2, 0.3};
}

// ---------------------------------------------------------------------------------------------
// Equality (exact: a round trip must give back the same doubles).

bool BenchConfig::operator==(const BenchConfig& o) const {
  return latitude_deg == o.latitude_deg && height_m == o.height_m && reference == o.reference &&
         surveyed_heading_deg == o.surveyed_heading_deg && table_heading_deg == o.table_heading_deg &&
         tilt_pitch_deg == o.tilt_pitch_deg && tilt_roll_deg == o.tilt_roll_deg;
}
bool TurntableConfig::operator==(const TurntableConfig& o) const {
  return kind == o.kind && url == o.url && profile == o.profile && response_timeout_ms == o.response_timeout_ms &&
         watchdog_timeout_ms == o.watchdog_timeout_ms && move_timeout_s == o.move_timeout_s;
}
bool ImuConfig::operator==(const ImuConfig& o) const {
  return kind == o.kind && interface == o.interface && port == o.port && bitrate == o.bitrate && file == o.file &&
         sample_rate_hz == o.sample_rate_hz && read_timeout_s == o.read_timeout_s && warmup_s == o.warmup_s &&
         profile == o.profile;
}
bool SimulationConfig::operator==(const SimulationConfig& o) const {
  return seed == o.seed && speed == o.speed && parameters_file == o.parameters_file && parameters == o.parameters;
}
bool DevicesConfig::operator==(const DevicesConfig& o) const {
  return turntable == o.turntable && imu == o.imu && simulation == o.simulation;
}
bool Durations::operator==(const Durations& o) const {
  return settle_s == o.settle_s && coarse_s == o.coarse_s && fine_s == o.fine_s;
}
bool TwoPositionConfig::operator==(const TwoPositionConfig& o) const {
  return flip_time_s == o.flip_time_s && flip_duration_s == o.flip_duration_s;
}
bool OrderConfig::operator==(const OrderConfig& o) const {
  return mode == o.mode && seed == o.seed;
}
bool Gates::operator==(const Gates& o) const {
  return max_tilt_deg == o.max_tilt_deg && noise_ratio_max == o.noise_ratio_max &&
         max_missing_samples == o.max_missing_samples;
}
bool AcceptanceLimits::operator==(const AcceptanceLimits& o) const {
  return pass_deg == o.pass_deg && marginal_deg == o.marginal_deg;
}
bool CampaignPlan::operator==(const CampaignPlan& o) const {
  return version == o.version && name == o.name && description == o.description &&
         unit_under_test == o.unit_under_test && operator_name == o.operator_name && bench == o.bench &&
         devices == o.devices && azimuths_deg == o.azimuths_deg && repeats == o.repeats && algorithms == o.algorithms &&
         durations == o.durations && two_position == o.two_position && rotation_rate_deg_s == o.rotation_rate_deg_s &&
         order == o.order && max_attempts == o.max_attempts && gates == o.gates && limits == o.limits &&
         converge_threshold_deg == o.converge_threshold_deg;
}
bool TrialSpec::operator==(const TrialSpec& o) const {
  return index == o.index && azimuth_index == o.azimuth_index && azimuth_deg == o.azimuth_deg &&
         algorithm == o.algorithm && repeat == o.repeat;
}

// ---------------------------------------------------------------------------------------------
// Reading with located errors.

namespace {

std::string num(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

struct Range {
  double lo;
  double hi;
  bool lo_open = false;
  bool hi_open = false;
  bool contains(double v) const {
    return std::isfinite(v) && (lo_open ? v > lo : v >= lo) && (hi_open ? v < hi : v <= hi);
  }
  std::string text() const {
    return std::string(lo_open ? "(" : "[") + num(lo) + ", " + num(hi) + (hi_open ? ")" : "]");
  }
};

std::string join(const std::vector<std::string>& items) {
  std::string out;
  for (const std::string& s : items) out += (out.empty() ? "" : ", ") + s;
  return out;
}

// Errors name the JSON path from the document root ("campaign"), prefixed by the source file.
class Context {
 public:
  explicit Context(const std::string& source) : prefix_(source.empty() ? "" : source + ": ") {}
  [[noreturn]] void fail(const std::string& path, const std::string& what) const {
    throw ConfigError(prefix_ + path + ": " + what);
  }

 private:
  std::string prefix_;
};

const json& emptyObject() {
  static const json kEmpty = json::object();
  return kEmpty;
}

// One JSON object being read: unknown keys are refused on construction, so every later read only
// has to deal with the keys it knows.
class ObjectReader {
 public:
  ObjectReader(const Context& ctx, const json& value, std::string path, std::vector<std::string> known)
      : ctx_(ctx), value_(value), path_(std::move(path)) {
    if (!value_.is_object()) ctx_.fail(path_, "must be an object, got " + input::jsonExcerpt(value_));
    for (auto it = value_.begin(); it != value_.end(); ++it) {
      if (std::find(known.begin(), known.end(), it.key()) == known.end()) {
        ctx_.fail(at(input::excerpt(it.key())), "unknown field (known: " + join(known) + ")");
      }
    }
  }

  std::string at(const std::string& key) const { return path_ + "." + key; }
  const std::string& path() const { return path_; }
  const Context& context() const { return ctx_; }
  bool has(const std::string& key) const { return value_.contains(key); }
  const json& raw(const std::string& key) const { return value_.at(key); }

  double number(const std::string& key, double fallback, const Range& range) const {
    if (!has(key)) return fallback;
    return checkedNumber(raw(key), at(key), range);
  }
  double checkedNumber(const json& v, const std::string& path, const Range& range) const {
    if (!v.is_number()) ctx_.fail(path, "must be a number, got " + input::jsonExcerpt(v));
    const double x = v.get<double>();
    if (!range.contains(x)) ctx_.fail(path, num(x) + " is outside " + range.text());
    return x;
  }

  int integer(const std::string& key, int fallback, int lo, int hi) const {
    if (!has(key)) return fallback;
    const json& v = raw(key);
    const std::string range = "[" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
    if (!v.is_number()) ctx_.fail(at(key), "must be an integer in " + range + ", got " + input::jsonExcerpt(v));
    const double x = v.get<double>();
    if (x != std::floor(x)) ctx_.fail(at(key), "must be an integer, got " + input::jsonExcerpt(v));
    if (x < lo || x > hi) ctx_.fail(at(key), num(x) + " is outside " + range);
    return static_cast<int>(x);
  }

  std::uint64_t seed(const std::string& key, std::uint64_t fallback) const {
    if (!has(key)) return fallback;
    const json& v = raw(key);
    // Only an exact JSON integer: a float would lose the low bits of large seeds silently.
    const bool non_negative_integer = v.is_number_unsigned() || (v.is_number_integer() && v.get<std::int64_t>() >= 0);
    if (!non_negative_integer) {
      ctx_.fail(at(key), "must be an integer in [0, 18446744073709551615], got " + input::jsonExcerpt(v));
    }
    return v.get<std::uint64_t>();
  }

  std::string string(const std::string& key, const std::string& fallback) const {
    if (!has(key)) return fallback;
    const json& v = raw(key);
    if (!v.is_string()) ctx_.fail(at(key), "must be a string, got " + input::jsonExcerpt(v));
    return v.get<std::string>();
  }

  template <typename Enum, std::size_t N>
  Enum choice(const std::string& key, Enum fallback, const EnumNames<Enum, N>& names) const {
    if (!has(key)) return fallback;
    const std::string s = string(key, "");
    if (const auto value = fromName(names, s)) return *value;
    ctx_.fail(at(key), "'" + input::excerpt(s) + "' is not one of " + nameList(names));
  }

  ObjectReader object(const std::string& key, std::vector<std::string> known) const {
    return ObjectReader(ctx_, has(key) ? raw(key) : emptyObject(), at(key), std::move(known));
  }

 private:
  const Context& ctx_;
  const json& value_;
  std::string path_;
};

// --- Device addresses: checked with the drivers' own parsers (nf/hal/device_url.h), so that a
// typo is refused when the plan loads, not when the first trial starts, and the plan accepts
// exactly what the drivers accept. ---

// Runs a hal:: address check; its HalError becomes the plan's error at `key`.
template <typename Check>
void checkAddress(const ObjectReader& r, const char* key, Check check) {
  try {
    check();
  } catch (const hal::HalError& e) {
    r.context().fail(r.at(key), e.what());
  }
}

constexpr double kAzimuthGroupToleranceDeg = 1e-6;  // as report.cpp's grouping

const std::vector<est::Algorithm> kAlgorithmList(est::kAllAlgorithms.begin(), est::kAllAlgorithms.end());

std::string algorithmNames() {
  return est::algorithmNameList();
}

// A label a report prints and a database indexes: bounded, and without control characters that
// would break a CSV line or a terminal.
std::string provenanceText(const ObjectReader& r, const std::string& key) {
  const std::string text = r.string(key, "");
  if (text.size() > 200) {
    r.context().fail(r.at(key), "length " + std::to_string(text.size()) + " is outside [0, 200]");
  }
  for (std::size_t i = 0; i < text.size(); ++i) {
    const auto c = static_cast<unsigned char>(text[i]);
    if (c < 0x20 || c == 0x7f) {
      r.context().fail(r.at(key), "control character at position " + std::to_string(i) + " (printable text only)");
    }
  }
  return text;
}

void readUnitUnderTest(const ObjectReader& root, CampaignPlan& plan) {
  plan.operator_name = provenanceText(root, "operator");
  if (!root.has("unit_under_test")) return;
  const ObjectReader u = root.object("unit_under_test", {"model", "serial"});
  plan.unit_under_test.model = provenanceText(u, "model");
  plan.unit_under_test.serial = provenanceText(u, "serial");
}

void readBench(const ObjectReader& root, CampaignPlan& plan) {
  const ObjectReader b = root.object(
      "bench", {"latitude_deg", "height_m", "reference", "surveyed_heading_deg", "table_heading_deg", "tilt"});
  BenchConfig& out = plan.bench;
  out.latitude_deg = b.number("latitude_deg", out.latitude_deg, {-89.0, 89.0});
  out.height_m = b.number("height_m", out.height_m, {-500.0, 10000.0});
  out.reference = b.choice("reference", out.reference, kReferenceNames);
  if (b.has("surveyed_heading_deg")) {
    if (out.reference != ReferenceSource::kSurveyed) {
      b.context().fail(b.at("surveyed_heading_deg"), "only allowed with reference 'surveyed'");
    }
    out.surveyed_heading_deg = b.number("surveyed_heading_deg", 0.0, {0.0, 360.0, false, true});
  } else if (out.reference == ReferenceSource::kSurveyed) {
    b.context().fail(b.at("surveyed_heading_deg"), "required with reference 'surveyed', in [0, 360)");
  }
  out.table_heading_deg = b.number("table_heading_deg", out.table_heading_deg, {0.0, 360.0, false, true});
  const ObjectReader tilt = b.object("tilt", {"pitch_deg", "roll_deg"});
  out.tilt_pitch_deg = tilt.number("pitch_deg", out.tilt_pitch_deg, {-10.0, 10.0});
  out.tilt_roll_deg = tilt.number("roll_deg", out.tilt_roll_deg, {-10.0, 10.0});
}

void readDevices(const ObjectReader& root, CampaignPlan& plan) {
  const ObjectReader d = root.object("devices", {"turntable", "imu", "simulation"});

  const ObjectReader t =
      d.object("turntable", {"kind", "url", "profile", "response_timeout_ms", "watchdog_timeout_ms", "move_timeout_s"});
  TurntableConfig& tt = plan.devices.turntable;
  tt.kind = t.choice("kind", tt.kind, kTurntableKindNames);
  if (tt.kind == TurntableKind::kModbus && !t.has("url")) {
    t.context().fail(t.at("url"), "required for kind 'modbus' (tcp://HOST[:PORT] or rtu:DEVICE[?baud=N&...])");
  }
  tt.url = t.string("url", tt.url);
  // A simulated turntable's server listens there (port 0: a free one); a real one is connected to.
  checkAddress(t, "url", [&] {
    hal::ModbusUrl::parse(tt.url, tt.kind == TurntableKind::kSimulated ? hal::UrlUse::kListen : hal::UrlUse::kConnect);
  });
  tt.profile = t.string("profile", tt.profile);
  tt.response_timeout_ms = t.integer("response_timeout_ms", tt.response_timeout_ms, 1, 60000);
  tt.watchdog_timeout_ms = t.integer("watchdog_timeout_ms", tt.watchdog_timeout_ms, 0, 65535);
  tt.move_timeout_s = t.number("move_timeout_s", tt.move_timeout_s, {0.0, 3600.0, true, false});

  const ObjectReader i = d.object("imu", {"kind", "interface", "port", "bitrate", "file", "sample_rate_hz",
                                          "read_timeout_s", "warmup_s", "profile"});
  ImuConfig& imu = plan.devices.imu;
  imu.kind = i.choice("kind", imu.kind, kImuKindNames);
  // Each connection field belongs to one kind; elsewhere it would be silently ignored.
  const auto kindField = [&](const char* key, ImuKind owner, std::string& target) {
    const std::string owner_name(imuKindName(owner));
    if (imu.kind == owner) {
      if (!i.has(key)) i.context().fail(i.at(key), "required for kind '" + owner_name + "'");
      target = i.string(key, "");
      if (target.empty()) i.context().fail(i.at(key), "must not be empty");
    } else if (i.has(key)) {
      i.context().fail(i.at(key), "only for kind '" + owner_name + "'");
    }
  };
  kindField("interface", ImuKind::kSocketCan, imu.interface);
  kindField("port", ImuKind::kSlcan, imu.port);
  kindField("file", ImuKind::kCandump, imu.file);
  if (imu.kind == ImuKind::kSocketCan) checkAddress(i, "interface", [&] { hal::checkCanInterface(imu.interface); });
  if (imu.kind == ImuKind::kSlcan) checkAddress(i, "port", [&] { hal::SlcanPort::parse(imu.port); });
  if (i.has("bitrate")) {
    if (imu.kind != ImuKind::kSlcan) i.context().fail(i.at("bitrate"), "only for kind 'slcan'");
    const int rate = i.integer("bitrate", imu.bitrate, 1, 1000000);
    checkAddress(i, "bitrate", [&] { hal::checkSlcanBitrate(rate); });
    imu.bitrate = rate;
  }
  imu.sample_rate_hz = i.number("sample_rate_hz", imu.sample_rate_hz, {1.0, 10000.0});
  imu.read_timeout_s = i.number("read_timeout_s", imu.read_timeout_s, {0.0, 60.0, true, false});
  imu.warmup_s = i.number("warmup_s", imu.warmup_s, {0.0, 1e7});
  imu.profile = i.string("profile", "");
  if (i.has("profile") && imu.profile.empty()) i.context().fail(i.at("profile"), "must not be empty");

  const ObjectReader s = d.object("simulation", {"seed", "speed", "parameters_file", "parameters"});
  SimulationConfig& sim = plan.devices.simulation;
  sim.seed = s.seed("seed", sim.seed);
  if (s.has("speed")) {
    const json& v = s.raw("speed");
    if (v.is_string()) {
      if (v.get<std::string>() != "max")
        s.context().fail(s.at("speed"), "must be \"max\" or a number in (0, 1e6], got " + input::jsonExcerpt(v));
      sim.speed = 0.0;
    } else if (v.is_number()) {
      sim.speed = s.checkedNumber(v, s.at("speed"), {0.0, 1e6, true, false});
    } else {
      s.context().fail(s.at("speed"), "must be \"max\" or a number in (0, 1e6], got " + input::jsonExcerpt(v));
    }
  }
  sim.parameters_file = s.string("parameters_file", "");
  if (s.has("parameters_file") && sim.parameters_file.empty())
    s.context().fail(s.at("parameters_file"), "must not be empty");
  if (s.has("parameters")) {
    if (s.has("parameters_file")) {
      s.context().fail(s.at("parameters"), "give either parameters or parameters_file, not both");
    }
    const json& p = s.raw("parameters");
    const std::string path = s.at("parameters");
    if (!p.is_object()) s.context().fail(path, "must be an object, got " + input::jsonExcerpt(p));
    for (const char* section : {"site", "schedule"}) {
      if (p.contains(section)) {
        s.context().fail(path + "." + section,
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
      s.context().fail(path, std::string(e.what()).substr(path.size() + 2));
    }
    sim.parameters = p;
  }
}

void readTrials(const ObjectReader& root, CampaignPlan& plan) {
  const Context& ctx = root.context();
  if (!root.has("azimuths_deg")) ctx.fail(root.at("azimuths_deg"), "required: a list of 1..360 azimuths in [0, 360)");
  const json& az = root.raw("azimuths_deg");
  if (!az.is_array() || az.empty())
    ctx.fail(root.at("azimuths_deg"), "must be a non-empty list of numbers in [0, 360), got " + input::jsonExcerpt(az));
  if (az.size() > 360) ctx.fail(root.at("azimuths_deg"), std::to_string(az.size()) + " azimuths, at most 360");
  plan.azimuths_deg.clear();
  for (std::size_t k = 0; k < az.size(); ++k) {
    const std::string path = root.at("azimuths_deg") + "[" + std::to_string(k) + "]";
    const double a = root.checkedNumber(az[k], path, {0.0, 360.0, false, true});
    for (std::size_t j = 0; j < plan.azimuths_deg.size(); ++j) {
      // Reports group azimuths that agree within 1e-6 deg; two such plan azimuths would merge.
      if (std::abs(plan.azimuths_deg[j] - a) <= kAzimuthGroupToleranceDeg) {
        ctx.fail(path, num(a) + " repeats campaign.azimuths_deg[" + std::to_string(j) + "] (use repeats)");
      }
    }
    plan.azimuths_deg.push_back(a);
  }

  plan.repeats = root.integer("repeats", plan.repeats, 1, 1000);

  if (root.has("algorithms")) {
    const json& al = root.raw("algorithms");
    if (!al.is_array() || al.empty()) {
      ctx.fail(root.at("algorithms"),
               "must be a non-empty list of " + algorithmNames() + ", got " + input::jsonExcerpt(al));
    }
    plan.algorithms.clear();
    for (std::size_t k = 0; k < al.size(); ++k) {
      const std::string path = root.at("algorithms") + "[" + std::to_string(k) + "]";
      if (!al[k].is_string())
        ctx.fail(path, "must be a string (" + algorithmNames() + "), got " + input::jsonExcerpt(al[k]));
      const auto a = est::algorithmFromName(al[k].get<std::string>());
      if (!a) ctx.fail(path, "'" + input::excerpt(al[k].get<std::string>()) + "' is not one of " + algorithmNames());
      if (std::find(plan.algorithms.begin(), plan.algorithms.end(), *a) != plan.algorithms.end()) {
        ctx.fail(path, "'" + input::excerpt(al[k].get<std::string>()) + "' is listed twice");
      }
      plan.algorithms.push_back(*a);
    }
  }
}

bool uses(const CampaignPlan& plan, est::Algorithm a) {
  return std::find(plan.algorithms.begin(), plan.algorithms.end(), a) != plan.algorithms.end();
}

void readSchedule(const ObjectReader& root, CampaignPlan& plan) {
  const ObjectReader d = root.object("durations", {"settle_s", "coarse_s", "fine_s"});
  plan.durations.settle_s = d.number("settle_s", plan.durations.settle_s, {0.0, 3600.0});
  plan.durations.coarse_s = d.number("coarse_s", plan.durations.coarse_s, {1.0, 3600.0});
  plan.durations.fine_s = d.number("fine_s", plan.durations.fine_s, {1.0, 86400.0});

  const ObjectReader f = root.object("two_position", {"flip_time_s", "flip_duration_s"});
  plan.two_position.flip_time_s = f.number("flip_time_s", plan.two_position.flip_time_s, {0.0, 86400.0});
  plan.two_position.flip_duration_s = f.number("flip_duration_s", plan.two_position.flip_duration_s, {0.1, 600.0});
  // Only a two-position campaign turns at flip_time_s; in others the defaults must not get in the
  // way of a short fine alignment.
  if (uses(plan, est::Algorithm::kTwoPosition) &&
      plan.two_position.flip_time_s + plan.two_position.flip_duration_s >= plan.durations.fine_s) {
    root.context().fail(root.at("two_position.flip_time_s"),
                        num(plan.two_position.flip_time_s) + " + flip_duration_s " +
                            num(plan.two_position.flip_duration_s) + " must end before durations.fine_s " +
                            num(plan.durations.fine_s));
  }

  plan.rotation_rate_deg_s = root.number("rotation_rate_deg_s", plan.rotation_rate_deg_s, {0.1, 360.0});
  // The extended observation integrates the gyros over whole turns (docs/theory.md §6).
  if (uses(plan, est::Algorithm::kContinuousExt) && 360.0 / plan.rotation_rate_deg_s > plan.durations.fine_s) {
    root.context().fail(root.at("rotation_rate_deg_s"),
                        num(plan.rotation_rate_deg_s) + " deg/s turns once in " +
                            num(360.0 / plan.rotation_rate_deg_s) + " s, longer than durations.fine_s " +
                            num(plan.durations.fine_s) + " (continuous-ext needs at least one full turn)");
  }

  const ObjectReader o = root.object("order", {"mode", "seed"});
  plan.order.mode = o.choice("mode", plan.order.mode, kOrderModeNames);
  plan.order.seed = o.seed("seed", plan.order.seed);

  plan.max_attempts = root.integer("max_attempts", plan.max_attempts, 1, 100);

  const ObjectReader g = root.object("gates", {"max_tilt_deg", "noise_ratio_max", "max_missing_samples"});
  plan.gates.max_tilt_deg = g.number("max_tilt_deg", plan.gates.max_tilt_deg, {0.0, 90.0, true, false});
  plan.gates.noise_ratio_max = g.number("noise_ratio_max", plan.gates.noise_ratio_max, {1.0, 1000.0});
  plan.gates.max_missing_samples = g.integer("max_missing_samples", plan.gates.max_missing_samples, 0, 1000000);

  std::vector<std::string> names;
  for (est::Algorithm a : est::kAllAlgorithms) names.emplace_back(est::algorithmName(a));
  const ObjectReader l = root.object("limits", names);
  plan.limits.clear();
  for (est::Algorithm a : est::kAllAlgorithms) {
    const std::string name(est::algorithmName(a));
    if (!l.has(name) && !uses(plan, a)) continue;
    const ObjectReader one = l.object(name, {"pass_deg", "marginal_deg"});
    AcceptanceLimits lim = defaultLimits(a);
    lim.pass_deg = one.number("pass_deg", lim.pass_deg, {0.0, 180.0, true, false});
    lim.marginal_deg = one.number("marginal_deg", lim.marginal_deg, {0.0, 180.0, true, false});
    if (lim.marginal_deg < lim.pass_deg) {
      root.context().fail(one.at("marginal_deg"), num(lim.marginal_deg) + " is below pass_deg " + num(lim.pass_deg));
    }
    plan.limits[a] = lim;
  }

  plan.converge_threshold_deg =
      root.number("converge_threshold_deg", plan.converge_threshold_deg, {0.0, 180.0, true, false});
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

}  // namespace

// ---------------------------------------------------------------------------------------------

CampaignPlan campaignPlanFromJson(const json& doc, const std::string& source) {
  const Context ctx(source);
  const ObjectReader root(ctx, doc, "campaign",
                          {"version", "name", "description", "unit_under_test", "operator", "bench", "devices",
                           "azimuths_deg", "repeats", "algorithms", "durations", "two_position", "rotation_rate_deg_s",
                           "order", "max_attempts", "gates", "limits", "converge_threshold_deg"});
  CampaignPlan plan;
  plan.version = root.integer("version", 1, 1, 1);
  if (!root.has("name")) ctx.fail(root.at("name"), "required: a name of 1..200 characters");
  plan.name = root.string("name", "");
  if (plan.name.empty() || plan.name.size() > 200) {
    ctx.fail(root.at("name"), "length " + std::to_string(plan.name.size()) + " is outside [1, 200]");
  }
  plan.description = root.string("description", "");
  readUnitUnderTest(root, plan);
  readBench(root, plan);
  readDevices(root, plan);
  readTrials(root, plan);
  readSchedule(root, plan);
  checkDevices(root, plan);
  return plan;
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
      throw ConfigError(path + ": campaign.devices.simulation.parameters_file: " + e.what());
    }
  }
  return plan;
}

json campaignPlanToJson(const CampaignPlan& plan) {
  json doc = json::object();
  doc["version"] = plan.version;
  doc["name"] = plan.name;
  doc["description"] = plan.description;
  if (!plan.unit_under_test.model.empty() || !plan.unit_under_test.serial.empty()) {
    doc["unit_under_test"] = {{"model", plan.unit_under_test.model}, {"serial", plan.unit_under_test.serial}};
  }
  if (!plan.operator_name.empty()) doc["operator"] = plan.operator_name;

  json bench = json::object();
  bench["latitude_deg"] = plan.bench.latitude_deg;
  bench["height_m"] = plan.bench.height_m;
  bench["reference"] = std::string(referenceSourceName(plan.bench.reference));
  if (plan.bench.surveyed_heading_deg) bench["surveyed_heading_deg"] = *plan.bench.surveyed_heading_deg;
  bench["table_heading_deg"] = plan.bench.table_heading_deg;
  bench["tilt"] = {{"pitch_deg", plan.bench.tilt_pitch_deg}, {"roll_deg", plan.bench.tilt_roll_deg}};
  doc["bench"] = bench;

  const TurntableConfig& tt = plan.devices.turntable;
  json turntable = {{"kind", std::string(turntableKindName(tt.kind))},
                    {"url", tt.url},
                    {"profile", tt.profile},
                    {"response_timeout_ms", tt.response_timeout_ms},
                    {"watchdog_timeout_ms", tt.watchdog_timeout_ms},
                    {"move_timeout_s", tt.move_timeout_s}};
  const ImuConfig& im = plan.devices.imu;
  json imu = {{"kind", std::string(imuKindName(im.kind))}};
  switch (im.kind) {
    case ImuKind::kSimulated:
      break;
    case ImuKind::kSocketCan:
      imu["interface"] = im.interface;
      break;
    case ImuKind::kSlcan:
      imu["port"] = im.port;
      imu["bitrate"] = im.bitrate;
      break;
    case ImuKind::kCandump:
      imu["file"] = im.file;
      break;
  }
  imu["sample_rate_hz"] = im.sample_rate_hz;
  imu["read_timeout_s"] = im.read_timeout_s;
  if (im.warmup_s != 0.0) imu["warmup_s"] = im.warmup_s;
  if (!im.profile.empty()) imu["profile"] = im.profile;
  const SimulationConfig& sm = plan.devices.simulation;
  json sim = {{"seed", sm.seed}};
  if (sm.speed == 0.0) {
    sim["speed"] = "max";
  } else {
    sim["speed"] = sm.speed;
  }
  if (!sm.parameters_file.empty()) sim["parameters_file"] = sm.parameters_file;
  if (!sm.parameters.is_null()) sim["parameters"] = sm.parameters;
  doc["devices"] = {{"turntable", turntable}, {"imu", imu}, {"simulation", sim}};

  doc["azimuths_deg"] = plan.azimuths_deg;
  doc["repeats"] = plan.repeats;
  json algorithms = json::array();
  for (est::Algorithm a : plan.algorithms) algorithms.push_back(std::string(est::algorithmName(a)));
  doc["algorithms"] = algorithms;
  doc["durations"] = {
      {"settle_s", plan.durations.settle_s}, {"coarse_s", plan.durations.coarse_s}, {"fine_s", plan.durations.fine_s}};
  doc["two_position"] = {{"flip_time_s", plan.two_position.flip_time_s},
                         {"flip_duration_s", plan.two_position.flip_duration_s}};
  doc["rotation_rate_deg_s"] = plan.rotation_rate_deg_s;
  doc["order"] = {{"mode", std::string(orderModeName(plan.order.mode))}, {"seed", plan.order.seed}};
  doc["max_attempts"] = plan.max_attempts;
  doc["gates"] = {{"max_tilt_deg", plan.gates.max_tilt_deg},
                  {"noise_ratio_max", plan.gates.noise_ratio_max},
                  {"max_missing_samples", plan.gates.max_missing_samples}};
  json limits = json::object();
  for (const auto& [a, lim] : plan.limits) {
    limits[std::string(est::algorithmName(a))] = {{"pass_deg", lim.pass_deg}, {"marginal_deg", lim.marginal_deg}};
  }
  doc["limits"] = limits;
  doc["converge_threshold_deg"] = plan.converge_threshold_deg;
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
  return p;
}

// ---------------------------------------------------------------------------------------------
// Trial order.

namespace {

// Fisher-Yates with our own generator: std::shuffle's use of the engine is implementation-defined,
// so it would give different campaigns on different standard libraries.
void shuffleIndices(std::vector<int>& v, est::NormalRng& rng) {
  for (std::size_t i = v.size(); i > 1; --i) {
    auto j = static_cast<std::size_t>(rng.uniform() * static_cast<double>(i));
    j = std::min(j, i - 1);
    std::swap(v[i - 1], v[j]);
  }
}

}  // namespace

std::vector<TrialSpec> planTrials(const CampaignPlan& plan) {
  const int n_az = static_cast<int>(plan.azimuths_deg.size());
  const int n_alg = static_cast<int>(plan.algorithms.size());
  std::vector<TrialSpec> trials;
  trials.reserve(static_cast<std::size_t>(n_az) * static_cast<std::size_t>(n_alg) *
                 static_cast<std::size_t>(std::max(plan.repeats, 0)));
  const auto add = [&](int repeat, int az, int alg) {
    TrialSpec t;
    t.index = static_cast<int>(trials.size());
    t.azimuth_index = az;
    t.azimuth_deg = plan.azimuths_deg[static_cast<std::size_t>(az)];
    t.algorithm = plan.algorithms[static_cast<std::size_t>(alg)];
    t.repeat = repeat;
    trials.push_back(t);
  };
  if (n_az == 0 || n_alg == 0) return trials;

  switch (plan.order.mode) {
    case OrderMode::kInterleaved:
      for (int r = 0; r < plan.repeats; ++r) {
        for (int a = 0; a < n_az; ++a) {
          const int k = (r + a) % n_alg;
          for (int j = 0; j < n_alg; ++j) add(r, a, (j + k) % n_alg);
        }
      }
      break;
    case OrderMode::kShuffled: {
      est::NormalRng rng(plan.order.seed);
      for (int r = 0; r < plan.repeats; ++r) {
        std::vector<int> az(static_cast<std::size_t>(n_az));
        for (int a = 0; a < n_az; ++a) az[static_cast<std::size_t>(a)] = a;
        shuffleIndices(az, rng);
        for (int a : az) {
          std::vector<int> alg(static_cast<std::size_t>(n_alg));
          for (int j = 0; j < n_alg; ++j) alg[static_cast<std::size_t>(j)] = j;
          shuffleIndices(alg, rng);
          for (int j : alg) add(r, a, j);
        }
      }
      break;
    }
    case OrderMode::kSequential:
      for (int j = 0; j < n_alg; ++j) {
        for (int r = 0; r < plan.repeats; ++r) {
          for (int a = 0; a < n_az; ++a) add(r, a, j);
        }
      }
      break;
  }
  return trials;
}

}  // namespace nf::bench
