#include "nf/hal/can/imu_profile.h"

#include <linux/can.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <initializer_list>
#include <set>

#include <nlohmann/json.hpp>

#include "nf/core/units.h"
#include "nf/hal/can/protocol.h"
#include "nf/input/json_input.h"

namespace nf::hal::can {

namespace {

using nlohmann::json;

constexpr const char* kChannelNames[kProfileChannels] = {"gyro_x", "gyro_y", "gyro_z", "accel_x", "accel_y", "accel_z"};

// The profile's JSON with the file name in front of every message, as the plan reader does.
class Reader {
 public:
  explicit Reader(std::string source) : source_(std::move(source)) {}
  [[noreturn]] void fail(const std::string& path, const std::string& what) const {
    throw ProfileError(source_ + ": " + path + ": " + what);
  }
  const json& object(const json& parent, const std::string& path, std::initializer_list<const char*> allowed) const {
    if (!parent.is_object())
      fail(path.empty() ? "(document)" : path, "must be an object, got " + input::jsonExcerpt(parent));
    for (auto it = parent.begin(); it != parent.end(); ++it) {
      const bool known = std::any_of(allowed.begin(), allowed.end(), [&](const char* k) { return it.key() == k; });
      if (!known) {
        std::string list;
        for (const char* k : allowed) list += std::string(list.empty() ? "" : ", ") + k;
        fail(join(path, it.key()), "unknown field (allowed: " + list + ")");
      }
    }
    return parent;
  }
  std::string string(const json& obj, const std::string& path, const char* key, bool required,
                     const std::string& fallback = "") const {
    if (!obj.contains(key)) {
      if (required) fail(join(path, key), "required");
      return fallback;
    }
    const json& v = obj.at(key);
    if (!v.is_string() || v.get<std::string>().empty()) {
      fail(join(path, key), "must be a non-empty string, got " + input::jsonExcerpt(v));
    }
    return v.get<std::string>();
  }
  double number(const json& obj, const std::string& path, const char* key, double fallback, double lo,
                double hi) const {
    if (!obj.contains(key)) return fallback;
    const json& v = obj.at(key);
    if (!v.is_number()) fail(join(path, key), "must be a number, got " + input::jsonExcerpt(v));
    const double x = v.get<double>();
    if (!(x >= lo && x <= hi)) {
      fail(join(path, key), input::jsonExcerpt(v) + " is outside [" + num(lo) + ", " + num(hi) + "]");
    }
    return x;
  }
  static std::string join(const std::string& path, const std::string& key) {
    return path.empty() ? key : path + "." + key;
  }
  /// Integral bounds as integers ("[1, 16]", not "[1.0, 16.0]"), others as JSON writes them.
  static std::string num(double x) {
    if (std::isnan(x)) return "nan";
    if (std::isinf(x)) return x < 0 ? "-inf" : "inf";  // JSON would write null
    if (x == std::floor(x) && std::abs(x) < 9.0e15) {
      return std::to_string(static_cast<long long>(x));
    }
    return json(x).dump();
  }

 private:
  std::string source_;
};

constexpr std::pair<const char*, std::uint16_t> kFlagNames[] = {
    {"gyro_fault", kBitGyroFault},
    {"accel_fault", kBitAccelFault},
    {"temperature_range", kBitTemperatureRange},
    {"gyro_saturated", kBitGyroSaturated},
    {"accel_saturated", kBitAccelSaturated},
    {"supply_voltage", kBitSupplyVoltage},
    {"startup", kBitStartup},
};

std::string unitList(bool gyro, ProfileQuantity q) {
  if (gyro) return q == ProfileQuantity::kRate ? "rad/s, deg/s, deg/h" : "rad, mrad, urad, µrad, deg";
  return q == ProfileQuantity::kRate ? "m/s^2, m/s², m/s2, g, mg" : "m/s";
}

// The physical range an integer or float32 signal can carry (raw range through factor and offset).
// A float64 signal's raw range is every double, so any scale could overflow it: its values are
// checked as they are decoded instead.
std::optional<std::pair<double, double>> physicalRange(const dbc::Signal& s) {
  if (s.value_type == dbc::ValueType::kFloat64) return std::nullopt;
  const double a = s.rawMin() * s.factor + s.offset;
  const double b = s.rawMax() * s.factor + s.offset;
  return std::make_pair(std::min(a, b), std::max(a, b));
}

}  // namespace

std::optional<double> profileUnitToSi(const std::string& unit, bool gyro, ProfileQuantity quantity) {
  if (gyro && quantity == ProfileQuantity::kRate) {
    return units::rateUnitToSi(unit);
  } else if (gyro) {
    if (unit == "rad") return 1.0;
    if (unit == "mrad") return 1e-3;
    if (unit == "urad" || unit == "µrad") return 1e-6;
    if (unit == "deg") return units::kRadPerDeg;
  } else if (quantity == ProfileQuantity::kRate) {
    if (unit == "m/s^2" || unit == "m/s²" || unit == "m/s2") return 1.0;
    if (unit == "g") return units::kStandardGravity;
    if (unit == "mg") return 1e-3 * units::kStandardGravity;
  } else {
    if (unit == "m/s") return 1.0;
  }
  return std::nullopt;
}

bool ImuProfile::needsCanFd() const {
  for (const ProfileMessage& m : messages) {
    if (m.message->dlc > CAN_MAX_DLEN) return true;
  }
  return status && status->message->dlc > CAN_MAX_DLEN;
}

int ImuProfile::messageIndex(std::uint32_t id, bool extended) const {
  for (std::size_t i = 0; i < messages.size(); ++i) {
    if (messages[i].message->id == id && messages[i].message->extended == extended) return static_cast<int>(i);
  }
  return -1;
}

std::vector<struct can_filter> profileCanFilters(const ImuProfile& profile) {
  std::vector<struct can_filter> filters;
  auto add = [&filters](const dbc::Message& m) {
    const canid_t id = m.extended ? (m.id | CAN_EFF_FLAG) : m.id;
    const canid_t mask = (m.extended ? CAN_EFF_MASK : CAN_SFF_MASK) | CAN_EFF_FLAG | CAN_RTR_FLAG;
    const bool known =
        std::any_of(filters.begin(), filters.end(), [id](const can_filter& f) { return f.can_id == id; });
    if (!known) filters.push_back({id, mask});
  };
  for (const ProfileMessage& pm : profile.messages) add(*pm.message);
  if (profile.status) add(*profile.status->message);
  return filters;
}

ImuProfile loadImuProfile(const std::string& path) {
  json doc;
  try {
    doc = input::readJsonFile(path, "IMU profile");
  } catch (const input::InputError& e) {
    throw ProfileError(e.what());
  }
  const Reader r(path);
  const json& root = r.object(doc, "",
                              {"name", "dbc", "sample_rate_hz", "channels", "axes", "closing_message", "counter",
                               "status", "timestamp", "integrity"});
  ImuProfile p;
  p.path = path;
  p.name = r.string(root, "", "name", false, std::filesystem::path(path).stem().string());
  const std::string dbc_name = r.string(root, "", "dbc", true);
  const std::filesystem::path dir = std::filesystem::path(path).parent_path();
  p.dbc_path = (dir / dbc_name).lexically_normal().string();
  try {
    p.dbc = std::make_shared<const dbc::Database>(dbc::loadDbcFile(p.dbc_path));
  } catch (const dbc::DbcError& e) {
    r.fail("dbc", e.what());
  }
  const dbc::Database& db = *p.dbc;
  const std::string dbc_file = std::filesystem::path(dbc_name).filename().string();
  auto find_message = [&](const std::string& json_path, const std::string& name) -> const dbc::Message& {
    const dbc::Message* m = db.findByName(name);
    if (!m) r.fail(json_path, "'" + name + "' is not a message in " + dbc_file);
    return *m;
  };
  auto where = [&](const dbc::Signal& s) { return dbc_file + ":" + std::to_string(s.line); };
  auto find_signal = [&](const std::string& json_path, const dbc::Message& m, const std::string& name,
                         bool multiplexed_allowed = false) {
    const dbc::Signal* s = m.findSignal(name);
    if (!s) r.fail(json_path, "'" + name + "' is not a signal of message '" + m.name + "' in " + dbc_file);
    if (s->mux_role == dbc::MuxRole::kMultiplexed && !multiplexed_allowed) {
      r.fail(json_path, "'" + name + "' (" + where(*s) +
                            ") is multiplexed; only status signals may be (a sample's signals are in every frame)");
    }
    if (s->mux_role == dbc::MuxRole::kMultiplexor) {
      // Its value says which page a frame holds, not a quantity of the IMU.
      r.fail(json_path, "'" + name + "' (" + where(*s) + ") is the multiplexor of message '" + m.name + "'");
    }
    return s;
  };
  // A sample's message is sent once per sample; a multiplexed one sends a page per frame under
  // one id, which the decoder would take for a repeated frame or a sample boundary.
  auto sample_message = [&](const std::string& json_path, const dbc::Message& m) {
    if (const dbc::Signal* mux = m.multiplexor()) {
      r.fail(json_path, "'" + m.name + "' is multiplexed (by '" + mux->name + "', " + where(*mux) +
                            "); only the status message may be");
    }
  };

  p.sample_rate_hz = r.number(root, "", "sample_rate_hz", 0.0, 1.0, 10000.0);
  if (!root.contains("sample_rate_hz")) r.fail("sample_rate_hz", "required, in [1, 10000] Hz");

  // Channels: which message and signal, in which quantity and unit.
  if (!root.contains("channels")) r.fail("channels", "required: gyro_x .. accel_z");
  const json& channels =
      r.object(root.at("channels"), "channels", {"gyro_x", "gyro_y", "gyro_z", "accel_x", "accel_y", "accel_z"});
  std::vector<const dbc::Message*> channel_messages;
  std::array<const dbc::Message*, kProfileChannels> channel_message{};
  for (std::size_t c = 0; c < kProfileChannels; ++c) {
    const std::string cp = std::string("channels.") + kChannelNames[c];
    if (!channels.contains(kChannelNames[c])) r.fail(cp, "required");
    const json& ch =
        r.object(channels.at(kChannelNames[c]), cp, {"message", "signal", "quantity", "unit", "scale", "sign"});
    const dbc::Message& m = find_message(cp + ".message", r.string(ch, cp, "message", true));
    sample_message(cp + ".message", m);
    ProfileChannel& out = p.channels[c];
    out.signal = find_signal(cp + ".signal", m, r.string(ch, cp, "signal", true));
    const std::string quantity = r.string(ch, cp, "quantity", true);
    if (quantity == "rate") {
      out.quantity = ProfileQuantity::kRate;
    } else if (quantity == "increment") {
      out.quantity = ProfileQuantity::kIncrement;
    } else {
      r.fail(cp + ".quantity", "'" + quantity + "' is not 'rate' or 'increment'");
    }
    const bool gyro = c < 3;
    const std::string unit = r.string(ch, cp, "unit", true);
    const std::optional<double> si = profileUnitToSi(unit, gyro, out.quantity);
    if (!si) {
      std::string what = "'" + unit + "' is not a unit of ";
      what += gyro ? "a gyro " : "an accelerometer ";
      what += quantity + " (allowed: " + unitList(gyro, out.quantity) + ")";
      r.fail(cp + ".unit", what);
    }
    const double scale = r.number(ch, cp, "scale", 1.0, -1e12, 1e12);
    if (scale == 0.0 || !std::isfinite(scale)) r.fail(cp + ".scale", "must not be 0");
    double sign = 1.0;
    if (ch.contains("sign")) {
      const json& s = ch.at("sign");
      if (!s.is_number_integer() || (s.get<int>() != 1 && s.get<int>() != -1)) {
        r.fail(cp + ".sign", "must be 1 or -1, got " + input::jsonExcerpt(s));
      }
      sign = s.get<int>();
    }
    out.to_si = *si * scale * sign;
    if (const auto range = physicalRange(*out.signal)) {
      // A sample must never carry an infinity: refused here when the range already overflows.
      const double lo = range->first * out.to_si, hi = range->second * out.to_si;
      if (!std::isfinite(lo) || !std::isfinite(hi)) {
        r.fail(ch.contains("scale") ? cp + ".scale" : cp + ".signal",
               "'" + out.signal->name + "' (" + where(*out.signal) + ", factor " + Reader::num(out.signal->factor) +
                   ", offset " + Reader::num(out.signal->offset) + ") times " + Reader::num(scale * sign) + " " + unit +
                   " ranges over [" + Reader::num(lo) + ", " + Reader::num(hi) + "] in SI: not finite");
      }
    }
    channel_message[c] = &m;
    if (std::find(channel_messages.begin(), channel_messages.end(), &m) == channel_messages.end()) {
      channel_messages.push_back(&m);
    }
  }

  // Axis map: body axis i is the (signed) case axis named at i.
  if (root.contains("axes")) {
    const json& axes = root.at("axes");
    if (!axes.is_array() || axes.size() != 3) {
      r.fail("axes", "must be a list of three axes such as [\"-y\", \"x\", \"z\"], got " + input::jsonExcerpt(axes));
    }
    std::set<unsigned> used;
    for (unsigned i = 0; i < 3; ++i) {
      const std::string ap = "axes[" + std::to_string(i) + "]";
      const json& a = axes.at(i);
      std::string s = a.is_string() ? a.get<std::string>() : "";
      double sign = 1.0;
      if (!s.empty() && (s[0] == '-' || s[0] == '+')) {
        sign = s[0] == '-' ? -1.0 : 1.0;
        s.erase(0, 1);
      }
      if (s.size() != 1 || s[0] < 'x' || s[0] > 'z') {
        r.fail(ap, "must be one of x, y, z, -x, -y, -z, got " + input::jsonExcerpt(a));
      }
      const unsigned index = static_cast<unsigned>(s[0] - 'x');
      if (!used.insert(index).second) r.fail(ap, "case axis '" + s + "' is used twice: the map must be a permutation");
      p.axis_index[i] = index;
      p.axis_sign[i] = sign;
    }
  }

  // The closing message: when it arrives the sample is complete.
  const dbc::Message& closing = find_message("closing_message", r.string(root, "", "closing_message", true));
  sample_message("closing_message", closing);
  // The DBC's order of a sample's messages is taken as the order they are sent in: a closing
  // message sent first would close every sample with the previous sample's other frames.
  for (const dbc::Message* m : channel_messages) {
    if (m != &closing && m->line > closing.line) {
      r.fail("closing_message", "'" + closing.name + "' (" + dbc_file + ":" + std::to_string(closing.line) +
                                    ") comes before '" + m->name + "' (" + dbc_file + ":" + std::to_string(m->line) +
                                    "), but the closing message is sent last: the DBC must list the sample's " +
                                    "messages in the order they are sent");
    }
  }

  // Sample counter: in the closing message (it numbers the sample that closes), and read from
  // every other message of the sample that has a signal of the same name.
  const dbc::Signal* closing_counter = nullptr;
  const json* counter_signals = nullptr;
  if (root.contains("counter")) {
    const json& c = r.object(root.at("counter"), "counter", {"signal", "bits", "signals"});
    const std::string name = r.string(c, "counter", "signal", true);
    closing_counter = closing.findSignal(name);
    if (!closing_counter) {
      r.fail("counter.signal",
             "'" + name + "' is not a signal of the closing message '" + closing.name + "' in " + dbc_file);
    }
    (void)find_signal("counter.signal", closing, name);
    if (closing_counter->value_type != dbc::ValueType::kInteger || closing_counter->is_signed) {
      r.fail("counter.signal", "'" + name + "' must be an unsigned integer signal");
    }
    if (c.contains("signals")) {
      counter_signals = &c.at("signals");
      if (!counter_signals->is_object()) {
        r.fail("counter.signals",
               "must be an object of message: counter signal, got " + input::jsonExcerpt(*counter_signals));
      }
    }
    const unsigned max_bits = std::min(32u, closing_counter->length);
    p.counter_bits = static_cast<unsigned>(r.number(c, "counter", "bits", max_bits, 1, max_bits));
    if (c.contains("bits") && !c.at("bits").is_number_integer()) r.fail("counter.bits", "must be an integer");
  }

  // The sample's messages: those of the channels and the closing one, in DBC order, closing last.
  for (const dbc::Message& m : db.messages()) {
    if (&m == &closing) continue;
    if (std::find(channel_messages.begin(), channel_messages.end(), &m) != channel_messages.end()) {
      p.messages.push_back({&m, nullptr});
    }
  }
  p.messages.push_back({&closing, nullptr});
  if (p.messages.size() > kMaxProfileMessages) {
    r.fail("channels",
           std::to_string(p.messages.size()) + " messages per sample, at most " + std::to_string(kMaxProfileMessages));
  }
  if (closing_counter) {
    for (ProfileMessage& pm : p.messages) {
      const dbc::Signal* s = pm.message->findSignal(closing_counter->name);
      if (s && s->value_type == dbc::ValueType::kInteger && !s->is_signed && s->length >= p.counter_bits &&
          s->mux_role == dbc::MuxRole::kNone)
        pm.counter = s;
    }
  }
  if (counter_signals) {
    // Vendors name each message's copy of the counter differently (RateSeq, Seq2, ...).
    for (auto it = counter_signals->begin(); it != counter_signals->end(); ++it) {
      const std::string cp = "counter.signals." + it.key();
      auto pm = std::find_if(p.messages.begin(), p.messages.end(),
                             [&](const ProfileMessage& m) { return m.message->name == it.key(); });
      if (pm == p.messages.end()) {
        r.fail(cp,
               "'" + it.key() + "' is not one of the sample's messages (those of the channels and the closing one)");
      }
      if (pm->message == &closing) {
        r.fail(cp, "the closing message's counter is counter.signal");
      }
      if (!it.value().is_string() || it.value().get<std::string>().empty()) {
        r.fail(cp, "must be a signal name, got " + input::jsonExcerpt(it.value()));
      }
      const dbc::Signal* s = find_signal(cp, *pm->message, it.value().get<std::string>());
      if (s->value_type != dbc::ValueType::kInteger || s->is_signed) {
        r.fail(cp, "'" + s->name + "' must be an unsigned integer signal");
      }
      if (s->length < p.counter_bits) {
        r.fail(cp, "'" + s->name + "' has " + std::to_string(s->length) + " bits, fewer than counter.bits (" +
                       std::to_string(p.counter_bits) + ")");
      }
      pm->counter = s;
    }
  }
  for (std::size_t c = 0; c < kProfileChannels; ++c) {
    for (std::size_t k = 0; k < p.messages.size(); ++k) {
      if (p.messages[k].message == channel_message[c]) p.channels[c].message = k;
    }
  }

  const std::string timestamp = r.string(root, "", "timestamp", false, p.hasCounter() ? "counter" : "receive");
  if (timestamp == "counter") {
    if (!p.hasCounter()) r.fail("timestamp", "'counter' needs a counter signal (counter.signal)");
    p.timestamp = ProfileTimestamp::kCounter;
  } else if (timestamp == "receive") {
    p.timestamp = ProfileTimestamp::kReceive;
  } else {
    r.fail("timestamp", "'" + timestamp + "' is not 'counter' or 'receive'");
  }

  const std::string integrity = r.string(root, "", "integrity", false, "none");
  if (integrity == "nfbench") {
    p.integrity = ProfileIntegrity::kNfbench;
    for (const ProfileMessage& pm : p.messages) {
      if (pm.message->extended || pm.message->dlc != kPayloadBytes) {
        r.fail("integrity", "'nfbench' needs 11-bit messages of 8 bytes; '" + pm.message->name + "' is not one");
      }
    }
  } else if (integrity != "none") {
    r.fail("integrity", "'" + integrity + "' is not 'none' or 'nfbench'");
  }

  if (root.contains("status")) {
    const json& s = r.object(root.at("status"), "status", {"message", "temperature", "sample_counter", "flags"});
    ProfileStatus st;
    st.message = &find_message("status.message", r.string(s, "status", "message", true));
    for (std::size_t k = 0; k < p.messages.size(); ++k) {
      if (p.messages[k].message == st.message) st.sample_message = static_cast<int>(k);
    }
    if (st.sample_message < 0 && p.integrity == ProfileIntegrity::kNfbench &&
        (st.message->extended || st.message->dlc != kPayloadBytes)) {
      r.fail("status.message", "'nfbench' needs 11-bit messages of 8 bytes; '" + st.message->name + "' is not one");
    }
    if (s.contains("temperature")) {
      st.temperature = find_signal("status.temperature", *st.message, r.string(s, "status", "temperature", true), true);
      if (const auto range = physicalRange(*st.temperature)) {
        if (!std::isfinite(range->first) || !std::isfinite(range->second)) {
          r.fail("status.temperature", "'" + st.temperature->name + "' (" + where(*st.temperature) + ") ranges over [" +
                                           Reader::num(range->first) + ", " + Reader::num(range->second) +
                                           "]: not finite");
        }
      }
    }
    if (s.contains("sample_counter")) {
      const dbc::Signal* c =
          find_signal("status.sample_counter", *st.message, r.string(s, "status", "sample_counter", true), true);
      if (c->value_type != dbc::ValueType::kInteger || c->is_signed) {
        r.fail("status.sample_counter", "'" + c->name + "' must be an unsigned integer signal");
      }
      // The status names a sample by this counter, so it must tell at least as many apart.
      if (p.hasCounter() && c->length < p.counter_bits) {
        r.fail("status.sample_counter", "'" + c->name + "' has " + std::to_string(c->length) +
                                            " bits, fewer than counter.bits (" + std::to_string(p.counter_bits) + ")");
      }
      st.sample_counter = c;
      p.status_counter_bits = std::min(32u, c->length);
    }
    if (s.contains("flags")) {
      const json& f = r.object(s.at("flags"), "status.flags",
                               {"gyro_fault", "accel_fault", "temperature_range", "gyro_saturated", "accel_saturated",
                                "supply_voltage", "startup"});
      for (const auto& [flag_name, bit] : kFlagNames) {
        if (!f.contains(flag_name)) continue;
        const std::string fp = std::string("status.flags.") + flag_name;
        const json& v = f.at(flag_name);
        ProfileFlag flag;
        flag.flag = bit;
        if (v.is_string()) {
          flag.signal = find_signal(fp, *st.message, v.get<std::string>(), true);
        } else if (v.is_object()) {
          // Flags packed as the bits of one signal: {"signal": "BIT", "bit": 3} or "mask": 12.
          r.object(v, fp, {"signal", "bit", "mask"});
          flag.signal = find_signal(fp + ".signal", *st.message, r.string(v, fp, "signal", true), true);
          const unsigned length = flag.signal->length;
          const std::uint64_t all = length >= 64 ? ~std::uint64_t{0} : (std::uint64_t{1} << length) - 1;
          if (v.contains("bit") == v.contains("mask")) r.fail(fp, "needs one of bit and mask");
          if (v.contains("bit")) {
            const json& b = v.at("bit");
            if (!b.is_number_unsigned() || b.get<std::uint64_t>() >= length) {
              r.fail(fp + ".bit", input::jsonExcerpt(b) + " is not a bit of the " + std::to_string(length) +
                                      "-bit signal '" + flag.signal->name + "' (allowed: 0 to " +
                                      std::to_string(length - 1) + ")");
            }
            flag.mask = std::uint64_t{1} << b.get<std::uint64_t>();
          } else {
            const json& m = v.at("mask");
            if (!m.is_number_unsigned() || m.get<std::uint64_t>() == 0 || (m.get<std::uint64_t>() & ~all) != 0) {
              r.fail(fp + ".mask", input::jsonExcerpt(m) + " is not a non-zero mask of the " + std::to_string(length) +
                                       "-bit signal '" + flag.signal->name + "' (allowed: 1 to " + std::to_string(all) +
                                       ")");
            }
            flag.mask = m.get<std::uint64_t>();
          }
        } else {
          r.fail(fp,
                 "must be a signal name or {\"signal\": ..., \"bit\" or \"mask\": ...}, got " + input::jsonExcerpt(v));
        }
        st.flags.push_back(flag);
      }
    }
    p.status = st;
  }
  return p;
}

}  // namespace nf::hal::can
