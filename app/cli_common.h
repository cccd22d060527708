#pragma once
// Helpers shared by the nfbench subcommands: parameter loading and one-line option errors.
#include <array>
#include <cmath>
#include <cstdlib>
#include <sstream>
#include <stdexcept>
#include <string>

#include "nf/bench/operator_message.h"
#include "nf/bench/parameter_file.h"
#include "nf/estimation/parameters.h"
#include "nf/hal/hal_error.h"

namespace nf::app {

/// The reference set, or the file's values when a path is given.
inline est::Parameters loadParamsOrReference(const std::string& path) {
  return path.empty() ? est::Parameters::reference() : bench::loadParameterFile(path);
}

/// An error that is already one line in operator words: inOperatorWords passes it on unchanged.
class OperatorError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Runs `f`; a device's HalError leaves as OperatorError, one line: the operator's sentence, then
/// the driver's text in parentheses (docs/desktop-app.md "Hardware messages").
template <typename F>
void inOperatorWords(bench::DeviceRole device, const char* action, F&& f) {
  try {
    f();
  } catch (const hal::HalError& e) {
    throw OperatorError(bench::explainDeviceError(e, {device, action}).oneLine());
  }
}

/// A number for a message, six significant digits ("0.04", "1e+308").
inline std::string numberText(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

/// Throws "<input>: <what> is not finite (<why>)" unless v is finite: a NaN or inf never reaches
/// the output with exit 0.
inline void requireFiniteResult(double v, const std::string& input, const std::string& what, const std::string& why) {
  if (!std::isfinite(v)) throw std::runtime_error(input + ": " + what + " is not finite (" + why + ")");
}

/// What makes a filter's innovation covariance lose positive definiteness, in the parameter
/// file's own field names and values: the velocity measurement left without variance (a tiny
/// velocity_meas_sigma_m_s squared underflows; with vrw and the velocity sigma near 0 nothing adds
/// to it).
inline std::string velocityNoiseHint(const est::Parameters& params, const std::string& params_path) {
  const nlohmann::json lab = bench::parametersToJson(params);
  const auto value = [&](const char* section, const char* field) {
    return std::string(section) + "." + field + " = " + numberText(lab[section][field].get<double>());
  };
  return "no velocity noise left: raise " + value("filter", "velocity_meas_sigma_m_s") + ", " +
         value("filter", "init_velocity_sigma_m_s") + " or " + value("accel", "vrw_ug_rt_hz") +
         (params_path.empty() ? std::string(" (reference set)") : " in " + params_path);
}

/// Throws "--option = value is out of range [lo, hi]" unless lo <= value <= hi.
inline void requireRange(const std::string& option, double value, double lo, double hi) {
  if (!(value >= lo && value <= hi)) {
    std::ostringstream s;
    s << option << " = " << value << " is out of range [" << lo << ", " << hi << "]";
    throw std::runtime_error(s.str());
  }
}

/// Three comma-separated numbers "X,Y,Z" of option `option` (`what` says their meaning for the
/// message), each within [-limit, limit]; throws a one-line error naming the option otherwise.
inline std::array<double, 3> parseVector3Option(const std::string& option, const std::string& text,
                                                const std::string& what, double limit) {
  std::array<double, 3> v{};
  std::size_t from = 0;
  for (std::size_t i = 0; i < 3; ++i) {
    const std::size_t comma = text.find(',', from);
    const bool last = i == 2;
    if (last != (comma == std::string::npos)) {
      throw std::runtime_error(option + " '" + text + "' must be three numbers X,Y,Z (" + what + ")");
    }
    const std::string part = text.substr(from, last ? std::string::npos : comma - from);
    char* end = nullptr;
    v[i] = std::strtod(part.c_str(), &end);
    if (part.empty() || end != part.c_str() + part.size() || !std::isfinite(v[i])) {
      throw std::runtime_error(option + " '" + text + "': '" + part + "' is not a number (" + what + ")");
    }
    requireRange(option + " " + std::string(1, static_cast<char>('x' + i)), v[i], -limit, limit);
    from = comma + 1;
  }
  return v;
}

}  // namespace nf::app
