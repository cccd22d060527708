#include "nf/hal/modbus/register_profile.h"

#include <cmath>
#include <limits>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>

#include "nf/core/enum_names.h"
#include "nf/hal/hal_error.h"
#include "nf/input/json_input.h"

namespace nf::hal::modbus {
namespace {

using nlohmann::json;

[[noreturn]] void configError(const std::string& what) {
  throw HalError(HalErrorKind::kConfig, what);
}

std::uint32_t join32(WordOrder order, const std::uint16_t* w) {
  auto swap = [](std::uint16_t v) { return static_cast<std::uint16_t>((v >> 8) | (v << 8)); };
  switch (order) {
    case WordOrder::kABCD:
      return (std::uint32_t{w[0]} << 16) | w[1];
    case WordOrder::kCDAB:
      return (std::uint32_t{w[1]} << 16) | w[0];
    case WordOrder::kBADC:
      return (std::uint32_t{swap(w[0])} << 16) | swap(w[1]);
    case WordOrder::kDCBA:
      return (std::uint32_t{swap(w[1])} << 16) | swap(w[0]);
  }
  return 0;
}

void split32(WordOrder order, std::uint32_t v, std::uint16_t* w) {
  auto swap = [](std::uint16_t x) { return static_cast<std::uint16_t>((x >> 8) | (x << 8)); };
  const auto hi = static_cast<std::uint16_t>(v >> 16);
  const auto lo = static_cast<std::uint16_t>(v & 0xFFFFu);
  switch (order) {
    case WordOrder::kABCD:
      w[0] = hi;
      w[1] = lo;
      break;
    case WordOrder::kCDAB:
      w[0] = lo;
      w[1] = hi;
      break;
    case WordOrder::kBADC:
      w[0] = swap(hi);
      w[1] = swap(lo);
      break;
    case WordOrder::kDCBA:
      w[0] = swap(lo);
      w[1] = swap(hi);
      break;
  }
}

constexpr EnumNames<RegisterType, 5> kTypeNames = {{{RegisterType::kUint16, "uint16"},
                                                    {RegisterType::kInt16, "int16"},
                                                    {RegisterType::kUint32, "uint32"},
                                                    {RegisterType::kInt32, "int32"},
                                                    {RegisterType::kFloat32, "float32"}}};
static_assert(namesAreUnique(kTypeNames));
constexpr EnumNames<WordOrder, 4> kOrderNames = {
    {{WordOrder::kABCD, "ABCD"}, {WordOrder::kCDAB, "CDAB"}, {WordOrder::kBADC, "BADC"}, {WordOrder::kDCBA, "DCBA"}}};
static_assert(namesAreUnique(kOrderNames));

RegisterType typeFromName(const std::string& name, const std::string& field) {
  if (const auto type = fromName(kTypeNames, name)) return *type;
  configError(field + ": '" + input::excerpt(name) + "' is not one of: " + nameList(kTypeNames));
}

WordOrder orderFromName(const std::string& name, const std::string& field) {
  if (const auto order = fromName(kOrderNames, name)) return *order;
  configError(field + ": '" + input::excerpt(name) + "' is not one of: " + nameList(kOrderNames));
}

// One register slot of the map: its JSON key, where it lives, and what it may be.
struct Slot {
  const char* key;
  RegisterTable table;
  RegisterSpec RegisterProfile::*member;
  bool integer_16_only;  // a code or a bit field: uint16, scale 1
};

constexpr Slot kSlots[] = {
    {"command", RegisterTable::kHolding, &RegisterProfile::command, true},
    {"target_position_deg", RegisterTable::kHolding, &RegisterProfile::target_position_deg, false},
    {"target_rate_deg_s", RegisterTable::kHolding, &RegisterProfile::target_rate_deg_s, false},
    {"accel_limit_deg_s2", RegisterTable::kHolding, &RegisterProfile::accel_limit_deg_s2, false},
    {"watchdog_counter", RegisterTable::kHolding, &RegisterProfile::watchdog_counter, true},
    {"watchdog_timeout_ms", RegisterTable::kHolding, &RegisterProfile::watchdog_timeout, true},
    {"position_deg", RegisterTable::kInput, &RegisterProfile::position_deg, false},
    {"rate_deg_s", RegisterTable::kInput, &RegisterProfile::rate_deg_s, false},
    {"status", RegisterTable::kInput, &RegisterProfile::status, true},
    {"fault_code", RegisterTable::kInput, &RegisterProfile::fault_code, true},
    {"encoder_counts", RegisterTable::kInput, &RegisterProfile::encoder_counts, false},
    {"command_ack", RegisterTable::kInput, &RegisterProfile::command_ack, true},
};

const char* tableKey(RegisterTable t) {
  return t == RegisterTable::kHolding ? "holding" : "input";
}

RegisterSpec parseSpec(const json& j, const std::string& key, RegisterTable table, const std::string& field) {
  if (!j.is_object()) configError(field + ": expected an object {\"address\": N, \"type\": T}");
  for (const auto& item : j.items()) {
    if (item.key() != "address" && item.key() != "type" && item.key() != "scale") {
      configError(field + "." + input::excerpt(item.key()) + ": unknown field (allowed: address, type, scale)");
    }
  }
  RegisterSpec spec;
  spec.name = key;
  spec.table = table;
  if (!j.contains("address")) configError(field + ".address: missing");
  const json& a = j.at("address");
  if (!a.is_number_integer()) configError(field + ".address: expected an integer");
  const auto addr = a.get<long long>();
  if (addr < 0 || addr > 65535) {
    configError(field + ".address: " + std::to_string(addr) + " is out of range [0, 65535]");
  }
  spec.address = static_cast<std::uint16_t>(addr);
  if (!j.contains("type")) configError(field + ".type: missing");
  if (!j.at("type").is_string()) configError(field + ".type: expected a string");
  spec.type = typeFromName(j.at("type").get<std::string>(), field + ".type");
  if (j.contains("scale")) {
    const json& s = j.at("scale");
    if (!s.is_number()) configError(field + ".scale: expected a number");
    spec.scale = s.get<double>();
    if (!(std::isfinite(spec.scale) && spec.scale != 0.0)) {
      configError(field + ".scale: must be finite and non-zero");
    }
  }
  return spec;
}

json specToJson(const RegisterSpec& s) {
  json j = {{"address", s.address}, {"type", toString(s.type)}};
  if (s.scale != 1.0) j["scale"] = s.scale;
  return j;
}

RegisterSpec makeSpec(const char* name, RegisterTable table, std::uint16_t address, RegisterType type) {
  RegisterSpec s;
  s.name = name;
  s.table = table;
  s.address = address;
  s.type = type;
  return s;
}

std::uint16_t parseU16(const json& root, const char* key, std::uint16_t fallback, const std::string& source) {
  if (!root.contains(key)) return fallback;
  const json& v = root.at(key);
  const std::string field = source + ": " + key;
  if (!v.is_number_integer()) configError(field + ": expected an integer");
  const auto x = v.get<long long>();
  if (x < 0 || x > 65535) configError(field + ": " + std::to_string(x) + " is out of range [0, 65535]");
  return static_cast<std::uint16_t>(x);
}

}  // namespace

const char* toString(RegisterType type) {
  return nameOf(kTypeNames, type).data();
}

const char* toString(WordOrder order) {
  return nameOf(kOrderNames, order).data();
}

const char* toString(RegisterTable table) {
  return tableKey(table);
}

int registerCount(RegisterType type) {
  return (type == RegisterType::kUint16 || type == RegisterType::kInt16) ? 1 : 2;
}

void encode(const RegisterSpec& spec, WordOrder order, double value, std::uint16_t* words) {
  if (!std::isfinite(value)) {
    configError("register '" + spec.name + "': value is not finite");
  }
  const double raw = value / spec.scale;
  auto checked = [&](double lo, double hi) {
    const double r = std::round(raw);
    if (!(r >= lo && r <= hi)) {
      std::ostringstream s;
      s << "register '" << spec.name << "': " << value << " does not fit " << toString(spec.type) << " with scale "
        << spec.scale;
      configError(s.str());
    }
    return r;
  };
  switch (spec.type) {
    case RegisterType::kUint16:
      words[0] = static_cast<std::uint16_t>(checked(0, 65535));
      return;
    case RegisterType::kInt16:
      words[0] = static_cast<std::uint16_t>(static_cast<std::int16_t>(checked(-32768, 32767)));
      return;
    case RegisterType::kUint32:
      split32(order, static_cast<std::uint32_t>(checked(0, 4294967295.0)), words);
      return;
    case RegisterType::kInt32:
      split32(order, static_cast<std::uint32_t>(static_cast<std::int32_t>(checked(-2147483648.0, 2147483647.0))),
              words);
      return;
    case RegisterType::kFloat32: {
      if (std::fabs(raw) > std::numeric_limits<float>::max()) checked(0, -1);  // throws
      const float f = static_cast<float>(raw);
      std::uint32_t bits = 0;
      std::memcpy(&bits, &f, sizeof bits);
      split32(order, bits, words);
      return;
    }
  }
}

double decode(const RegisterSpec& spec, WordOrder order, const std::uint16_t* words) {
  double raw = 0.0;
  switch (spec.type) {
    case RegisterType::kUint16:
      raw = words[0];
      break;
    case RegisterType::kInt16:
      raw = static_cast<std::int16_t>(words[0]);
      break;
    case RegisterType::kUint32:
      raw = join32(order, words);
      break;
    case RegisterType::kInt32:
      raw = static_cast<std::int32_t>(join32(order, words));
      break;
    case RegisterType::kFloat32: {
      const std::uint32_t bits = join32(order, words);
      float f = 0.0f;
      std::memcpy(&f, &bits, sizeof f);
      raw = f;
      break;
    }
  }
  return raw * spec.scale;
}

RegisterProfile RegisterProfile::defaults() {
  using T = RegisterType;
  constexpr auto kH = RegisterTable::kHolding;
  constexpr auto kI = RegisterTable::kInput;
  RegisterProfile p;
  p.command = makeSpec("command", kH, 0, T::kUint16);
  p.target_position_deg = makeSpec("target_position_deg", kH, 1, T::kFloat32);
  p.target_rate_deg_s = makeSpec("target_rate_deg_s", kH, 3, T::kFloat32);
  p.accel_limit_deg_s2 = makeSpec("accel_limit_deg_s2", kH, 5, T::kFloat32);
  p.watchdog_counter = makeSpec("watchdog_counter", kH, 7, T::kUint16);
  p.watchdog_timeout = makeSpec("watchdog_timeout_ms", kH, 8, T::kUint16);
  p.position_deg = makeSpec("position_deg", kI, 0, T::kFloat32);
  p.rate_deg_s = makeSpec("rate_deg_s", kI, 2, T::kFloat32);
  p.status = makeSpec("status", kI, 4, T::kUint16);
  p.fault_code = makeSpec("fault_code", kI, 5, T::kUint16);
  p.encoder_counts = makeSpec("encoder_counts", kI, 6, T::kUint32);
  p.command_ack = makeSpec("command_ack", kI, 8, T::kUint16);
  p.latched_position_deg = makeSpec("latched_position_deg", kI, 9, T::kFloat32);
  p.latched_sync_counter = makeSpec("latched_sync_counter", kI, 11, T::kUint32);
  return p;
}

RegisterProfile RegisterProfile::fromJson(const std::string& text, const std::string& source) {
  json root;
  try {
    root = input::parseJson(text, source);
  } catch (const input::InputError& e) {
    configError(e.what());
  }
  if (!root.is_object()) configError(source + ": expected a JSON object");
  static const std::set<std::string> top_fields = {
      "name", "unit_id", "word_order", "watchdog_timeout_ms", "heartbeat_period_ms", "holding", "input"};
  for (const auto& item : root.items()) {
    if (top_fields.count(item.key()) == 0) {
      configError(source + ": " + input::excerpt(item.key()) +
                  ": unknown field (allowed: name, unit_id, word_order, watchdog_timeout_ms, heartbeat_period_ms, "
                  "holding, input)");
    }
  }
  RegisterProfile p;
  if (root.contains("name")) {
    if (!root.at("name").is_string()) configError(source + ": name: expected a string");
    p.name = root.at("name").get<std::string>();
  }
  if (root.contains("unit_id")) {
    const json& u = root.at("unit_id");
    if (!u.is_number_integer()) configError(source + ": unit_id: expected an integer");
    const auto id = u.get<long long>();
    if (id < 1 || id > 247) configError(source + ": unit_id: " + std::to_string(id) + " is out of range [1, 247]");
    p.unit_id = static_cast<int>(id);
  }
  if (root.contains("word_order")) {
    if (!root.at("word_order").is_string()) configError(source + ": word_order: expected a string");
    p.word_order = orderFromName(root.at("word_order").get<std::string>(), source + ": word_order");
  }
  p.watchdog_timeout_ms = parseU16(root, "watchdog_timeout_ms", p.watchdog_timeout_ms, source);
  p.heartbeat_period_ms = parseU16(root, "heartbeat_period_ms", p.heartbeat_period_ms, source);

  for (RegisterTable table : {RegisterTable::kHolding, RegisterTable::kInput}) {
    const std::string tkey = tableKey(table);
    if (!root.contains(tkey)) configError(source + ": " + tkey + ": missing");
    const json& regs = root.at(tkey);
    if (!regs.is_object()) configError(source + ": " + tkey + ": expected an object of registers");
    std::set<std::string> known;
    for (const Slot& slot : kSlots) {
      if (slot.table != table) continue;
      known.insert(slot.key);
      const std::string field = source + ": " + tkey + "." + slot.key;
      if (!regs.contains(slot.key)) configError(field + ": missing");
      p.*slot.member = parseSpec(regs.at(slot.key), slot.key, table, field);
    }
    if (table == RegisterTable::kInput) {
      for (const char* key : {"latched_position_deg", "latched_sync_counter"}) {
        known.insert(key);
        if (!regs.contains(key)) continue;
        RegisterSpec spec = parseSpec(regs.at(key), key, table, source + ": input." + key);
        if (std::string(key) == "latched_position_deg") {
          p.latched_position_deg = spec;
        } else {
          p.latched_sync_counter = spec;
        }
      }
    }
    for (const auto& item : regs.items()) {
      if (known.count(item.key()) == 0) {
        configError(source + ": " + tkey + "." + input::excerpt(item.key()) + ": unknown register");
      }
    }
  }
  p.validate(source);
  return p;
}

RegisterProfile RegisterProfile::load(const std::string& path) {
  std::string text;
  try {
    text = input::readInputFile(path, "register profile", input::kMaxConfigFileBytes);
  } catch (const input::InputError& e) {
    configError(e.what());
  }
  return fromJson(text, path);
}

std::string RegisterProfile::toJson() const {
  json root = {{"name", name},
               {"unit_id", unit_id},
               {"word_order", toString(word_order)},
               {"watchdog_timeout_ms", watchdog_timeout_ms},
               {"heartbeat_period_ms", heartbeat_period_ms}};
  json holding = json::object();
  json input = json::object();
  for (const RegisterSpec* s : registers()) {
    (s->table == RegisterTable::kHolding ? holding : input)[s->name] = specToJson(*s);
  }
  root["holding"] = holding;
  root["input"] = input;
  return root.dump(2) + "\n";
}

std::vector<const RegisterSpec*> RegisterProfile::registers() const {
  std::vector<const RegisterSpec*> all;
  for (const Slot& slot : kSlots) all.push_back(&(this->*slot.member));
  if (latched_position_deg) all.push_back(&*latched_position_deg);
  if (latched_sync_counter) all.push_back(&*latched_sync_counter);
  return all;
}

std::vector<const RegisterSpec*> RegisterProfile::registers(RegisterTable table) const {
  std::vector<const RegisterSpec*> out;
  for (const RegisterSpec* s : registers()) {
    if (s->table == table) out.push_back(s);
  }
  return out;
}

void RegisterProfile::validate(const std::string& source) const {
  if (unit_id < 1 || unit_id > 247) {
    configError(source + ": unit_id: " + std::to_string(unit_id) + " is out of range [1, 247]");
  }
  if (latched_position_deg.has_value() != latched_sync_counter.has_value()) {
    configError(source + ": input.latched_position_deg and input.latched_sync_counter: map both or neither");
  }
  if (watchdog_timeout_ms != 0 && (heartbeat_period_ms == 0 || heartbeat_period_ms * 2 > watchdog_timeout_ms)) {
    configError(source + ": heartbeat_period_ms: " + std::to_string(heartbeat_period_ms) +
                " must be in [1, watchdog_timeout_ms / 2 = " + std::to_string(watchdog_timeout_ms / 2) + "]");
  }
  for (const Slot& slot : kSlots) {
    const RegisterSpec& s = this->*slot.member;
    const std::string field = source + ": " + tableKey(s.table) + "." + s.name;
    if (slot.integer_16_only && (s.type != RegisterType::kUint16 || s.scale != 1.0)) {
      configError(field + ".type: must be uint16 with scale 1 (a code, counter or bit field)");
    }
  }
  for (const RegisterSpec* s : {&encoder_counts, latched_sync_counter ? &*latched_sync_counter : nullptr}) {
    if (s == nullptr) continue;
    if ((s->type != RegisterType::kUint32 && s->type != RegisterType::kUint16) || s->scale != 1.0) {
      configError(source + ": input." + s->name + ".type: must be uint32 or uint16 with scale 1 (a raw count)");
    }
  }
  for (const RegisterSpec* s : registers()) {
    if (int(s->address) + s->count() > 65536) {
      configError(source + ": " + tableKey(s->table) + "." + s->name + ".address: " + std::to_string(s->address) +
                  " leaves no room for its " + std::to_string(s->count()) + " registers");
    }
  }
  const auto regs = registers();
  for (std::size_t i = 0; i < regs.size(); ++i) {
    for (std::size_t k = 0; k < i; ++k) {
      const RegisterSpec& a = *regs[i];
      const RegisterSpec& b = *regs[k];
      if (a.table == b.table && a.address <= b.lastAddress() && b.address <= a.lastAddress()) {
        configError(source + ": " + tableKey(a.table) + "." + a.name + ".address: " + std::to_string(a.address) +
                    " overlaps " + b.name + " (" + std::to_string(b.address) + "-" + std::to_string(b.lastAddress()) +
                    ")");
      }
    }
  }
}

}  // namespace nf::hal::modbus
