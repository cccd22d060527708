#pragma once
// The rule a refusal's field keeps, checked by the plan tests and by the plan fuzz target (and its
// corpus replay): the field is the path the message names first, or a field inside it (a field of
// an embedded document), so an editor that marks the field marks the one the message is about.
#include <string>

#include "nf/bench/parameter_file.h"

namespace nf::bench::testing {

/// Why `e`'s field breaks the rule; empty when it keeps it or names no field. `source` is what the
/// message starts with before the path (a file name), or empty.
inline std::string fieldDisagreement(const ConfigError& e, const std::string& source) {
  if (e.field().empty()) return {};
  const std::string what = e.what();
  const std::string prefix = source.empty() ? std::string() : source + ": ";
  if (what.rfind(prefix, 0) != 0) return "the message does not start with '" + prefix + "': " + what;
  const std::string rest = what.substr(prefix.size());
  const std::string named = rest.substr(0, rest.find(": "));
  if (e.field().rfind(named, 0) == 0) return {};
  return "refusal field '" + e.field() + "' is not the named '" + named + "': " + what;
}

}  // namespace nf::bench::testing
