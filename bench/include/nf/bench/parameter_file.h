#pragma once
// Parameter files (JSON, lab units) <-> est::Parameters (SI). Every field is optional and defaults
// to the reference set (docs/theory.md Table 1R); unknown fields and out-of-range values are refused
// with a message naming the field and its allowed range. See docs/parameters.md.
#include <stdexcept>
#include <string>

#include <nlohmann/json.hpp>

#include "nf/estimation/parameters.h"

namespace nf::bench {

/// A bad configuration value; what() is one line naming the field (and file, when known).
class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Parse a parameter document. `source` prefixes error messages (a file name, or "parameters").
est::Parameters parametersFromJson(const nlohmann::json& doc, const std::string& source = "parameters");
/// Read and parse a file; a missing file or bad JSON is a ConfigError naming the file (and line).
est::Parameters loadParameterFile(const std::string& path);
/// The document that parametersFromJson reads back to the same values (all fields, lab units).
nlohmann::json parametersToJson(const est::Parameters& params);

}  // namespace nf::bench
