#pragma once
// Parameter files (JSON, lab units) <-> est::Parameters (SI). Every field is optional and defaults
// to the reference set (docs/theory.md Table 1R); unknown fields and out-of-range values are refused
// with a message naming the field and its allowed range. See docs/parameters.md.
#include <stdexcept>
#include <string>
#include <utility>

#include <nlohmann/json.hpp>

#include "nf/estimation/parameters.h"

namespace nf::bench {

/// A bad configuration value; what() is one line naming the field (and file, when known).
class ConfigError : public std::runtime_error {
 public:
  explicit ConfigError(const std::string& message, std::string field = {})
      : std::runtime_error(message), field_(std::move(field)) {}
  /// The bad field as the document names it, from its root: a plan's "campaign.durations.fine_s"
  /// or "campaign.azimuths_deg[2]", a parameter file's "gyro.arw_deg_rt_h"; or the command-line
  /// option. Empty when the error is not about one field (a file that cannot be read, bad JSON).
  /// An editor marks the field from it without reading the message.
  const std::string& field() const noexcept { return field_; }

 private:
  std::string field_;
};

/// Parse a parameter document. `source` prefixes error messages (a file name, or "parameters").
est::Parameters parametersFromJson(const nlohmann::json& doc, const std::string& source = "parameters");
/// Read and parse a file; a missing file or bad JSON is a ConfigError naming the file (and line).
est::Parameters loadParameterFile(const std::string& path);
/// The document that parametersFromJson reads back to the same values (all fields, lab units).
nlohmann::json parametersToJson(const est::Parameters& params);

}  // namespace nf::bench
