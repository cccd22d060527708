#pragma once
// Private to campaign_plan.cpp: reading a campaign plan document with located errors, and the
// field-table machinery its read, write and equality walk. Kept apart so that campaign_plan.cpp
// holds only the plan's own fields and rules (the table itself is there).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include <fmt/format.h>

#include "nf/bench/campaign_plan.h"
#include "nf/bench/output_text.h"
#include "nf/core/enum_names.h"
#include "nf/hal/hal_error.h"
#include "nf/input/json_input.h"

namespace nf::bench::plan_detail {

using nlohmann::json;

inline std::string num(double v) {
  return fmt::format("{:.10g}", v);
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

inline std::string join(const std::vector<std::string>& items) {
  std::string out;
  for (const std::string& s : items) out += (out.empty() ? "" : ", ") + s;
  return out;
}

// Errors name the JSON path from the document root ("campaign"), prefixed by the source file.
class Context {
 public:
  /// `stored`: a plan an earlier nfbench stored, read for a report (control characters in its
  /// text are replaced, not refused: the database is the record of what ran).
  explicit Context(const std::string& source, bool stored = false)
      : prefix_(source.empty() ? "" : source + ": "), stored_(stored) {}
  bool stored() const { return stored_; }
  [[noreturn]] void fail(const std::string& path, const std::string& what) const {
    throw ConfigError(prefix_ + path + ": " + what, path);
  }
  /// The message names `path`, the field marks a deeper one (a field of an embedded document).
  [[noreturn]] void fail(const std::string& path, const std::string& what, const std::string& field) const {
    throw ConfigError(prefix_ + path + ": " + what, field);
  }

 private:
  std::string prefix_;
  bool stored_ = false;
};

inline const json& emptyObject() {
  static const json empty = json::object();
  return empty;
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
    std::string text = v.get<std::string>();
    // Every string of a plan is printed somewhere (a terminal, a report, a log): an ESC or BEL in
    // it would reach the operator's terminal raw, a newline would split a one-line message.
    if (const std::size_t i = findControlCharacter(text); i != std::string::npos) {
      if (ctx_.stored()) return terminalText(text);
      ctx_.fail(at(key), "control character at position " + std::to_string(i) + " (printable text only)");
    }
    return text;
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
inline void checkAddress(const ObjectReader& r, const char* key, Check check) {
  try {
    check();
  } catch (const hal::HalError& e) {
    r.context().fail(r.at(key), e.what());
  }
}

// ---------------------------------------------------------------------------------------------
// Field rows. A row's path is from "campaign" ("bench.latitude_deg"); the objects on the way are
// opened (and their unknown keys refused) when their first row is reached, so the table's order
// is the order fields are read and listed in "known:" messages.

// Reads the field `key` of the object `in` into the plan; the plan already holds the default.
using ReadFn = std::function<void(const ObjectReader& in, const std::string& key, CampaignPlan& plan)>;
using WriteFn = std::function<void(const CampaignPlan& plan, json& object, const std::string& key)>;
using EqualFn = std::function<bool(const CampaignPlan& a, const CampaignPlan& b)>;
// A check against fields read before, run right after the row is read.
using CheckFn = std::function<void(const ObjectReader& in, const CampaignPlan& plan)>;
using WhenFn = std::function<bool(const CampaignPlan& plan)>;

struct Field {
  std::string path;
  ReadFn read;
  WriteFn write;
  EqualFn equal;
  CheckFn check;   // none: no cross-field rule
  WhenFn written;  // none: always written; else written only where it means something
  Field then(CheckFn c) && {
    check = std::move(c);
    return std::move(*this);
  }
  Field when(WhenFn w) && {
    written = std::move(w);
    return std::move(*this);
  }
};

// `at` is a generic accessor, `[](auto& p) -> auto& { return p.bench.height_m; }`, so one lambda
// serves the reader (mutable plan) and the writer and equality (const plans).
template <typename At>
WriteFn plainWrite(At at) {
  return [at](const CampaignPlan& p, json& o, const std::string& key) { o[key] = at(p); };
}

template <typename At>
Field row(std::string path, At at, ReadFn read, WriteFn write) {
  return {std::move(path),  std::move(read),
          std::move(write), [at](const CampaignPlan& a, const CampaignPlan& b) { return at(a) == at(b); },
          nullptr,          nullptr};
}

template <typename At>
Field number(std::string path, At at, Range range) {
  return row(
      std::move(path), at,
      [at, range](const ObjectReader& in, const std::string& key, CampaignPlan& p) {
        at(p) = in.number(key, at(p), range);
      },
      plainWrite(at));
}

template <typename At>
Field integer(std::string path, At at, int lo, int hi) {
  return row(
      std::move(path), at,
      [at, lo, hi](const ObjectReader& in, const std::string& key, CampaignPlan& p) {
        at(p) = in.integer(key, at(p), lo, hi);
      },
      plainWrite(at));
}

template <typename At>
Field seed(std::string path, At at) {
  return row(
      std::move(path), at,
      [at](const ObjectReader& in, const std::string& key, CampaignPlan& p) { at(p) = in.seed(key, at(p)); },
      plainWrite(at));
}

enum class Empty { kAllowed, kRefusedWhenGiven };

template <typename At>
Field text(std::string path, At at, Empty empty = Empty::kAllowed) {
  return row(
      std::move(path), at,
      [at, empty](const ObjectReader& in, const std::string& key, CampaignPlan& p) {
        at(p) = in.string(key, at(p));
        if (empty == Empty::kRefusedWhenGiven && in.has(key) && at(p).empty()) {
          in.context().fail(in.at(key), "must not be empty");
        }
      },
      plainWrite(at));
}

// A label a report prints and a database indexes: bounded (ObjectReader::string refuses control
// characters in every string).
template <typename At>
Field label(std::string path, At at) {
  return row(
      std::move(path), at,
      [at](const ObjectReader& in, const std::string& key, CampaignPlan& p) {
        const std::string value = in.string(key, "");
        if (value.size() > 200) {
          in.context().fail(in.at(key), "length " + std::to_string(value.size()) + " is outside [0, 200]");
        }
        at(p) = value;
      },
      plainWrite(at));
}

template <typename At, typename Enum, std::size_t N>
Field choice(std::string path, At at, const EnumNames<Enum, N>& names) {
  return row(
      std::move(path), at,
      [at, &names](const ObjectReader& in, const std::string& key, CampaignPlan& p) {
        at(p) = in.choice(key, at(p), names);
      },
      [at, &names](const CampaignPlan& p, json& o, const std::string& key) {
        o[key] = std::string(nameOf(names, at(p)));
      });
}

template <typename At>
Field custom(std::string path, At at, ReadFn read) {
  return row(std::move(path), at, std::move(read), plainWrite(at));
}
template <typename At>
Field custom(std::string path, At at, ReadFn read, WriteFn write) {
  return row(std::move(path), at, std::move(read), std::move(write));
}

inline std::string parentOf(const std::string& path) {
  const std::size_t dot = path.rfind('.');
  return dot == std::string::npos ? "" : path.substr(0, dot);
}
inline std::string keyOf(const std::string& path) {
  return path.substr(path.rfind('.') + 1);
}

// The keys the table allows in the object at `object` ("" = the root), in table order.
inline std::vector<std::string> knownKeys(const std::vector<Field>& table, const std::string& object) {
  const std::string prefix = object.empty() ? "" : object + ".";
  std::vector<std::string> keys;
  for (const Field& f : table) {
    if (f.path.compare(0, prefix.size(), prefix) != 0) continue;
    const std::string rest = f.path.substr(prefix.size());
    const std::string key = rest.substr(0, rest.find('.'));
    if (std::find(keys.begin(), keys.end(), key) == keys.end()) keys.push_back(key);
  }
  return keys;
}

// The objects of one document, each opened (and its unknown keys refused) on first use.
class Objects {
 public:
  Objects(const Context& ctx, const json& doc, const std::vector<Field>& table) : table_(table) {
    open_.emplace("", ObjectReader(ctx, doc, "campaign", knownKeys(table_, "")));
  }
  const ObjectReader& at(const std::string& object) {
    auto it = open_.find(object);
    if (it != open_.end()) return it->second;
    const ObjectReader& parent = at(parentOf(object));
    return open_.emplace(object, parent.object(keyOf(object), knownKeys(table_, object))).first->second;
  }

 private:
  const std::vector<Field>& table_;
  std::map<std::string, ObjectReader> open_;
};

}  // namespace nf::bench::plan_detail
