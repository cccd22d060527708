#include "nf/bench/parameter_file.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <sstream>
#include <vector>

#include "nf/core/units.h"
#include "nf/input/json_input.h"

namespace nf::bench {
namespace {

// One parameter field: its JSON name in lab units, the SI target, the factor lab -> SI, and the
// allowed range in lab units. Keeping the table in one place keeps read, write and docs in step.
struct Field {
  const char* section;
  const char* name;
  std::function<double&(est::Parameters&)> target;
  double si_per_lab;
  double min_lab;
  double max_lab;
  bool min_exclusive;
  /// A field that counts only when given: `mark` records that it was read, `written` whether to
  /// write it back. Both empty for the ordinary fields, which always hold a value.
  std::function<void(est::Parameters&)> mark = nullptr;
  std::function<bool(const est::Parameters&)> written = nullptr;
};

std::vector<Field> fieldTable() {
  using namespace nf::units;
  using P = est::Parameters;
  return {
      {"site", "latitude_deg", [](P& p) -> double& { return p.site.latitude; }, kRadPerDeg, -89.0, 89.0, false},
      {"site", "height_m", [](P& p) -> double& { return p.site.height; }, 1.0, -500.0, 10000.0, false},
      {"gyro", "bias_sigma_deg_h", [](P& p) -> double& { return p.imu.gyro.bias_sigma; }, kDegPerHour, 0.0, 1000.0,
       false},
      {"gyro", "arw_deg_rt_h", [](P& p) -> double& { return p.imu.gyro.arw; }, kDegPerRootHour, 0.0, 10.0, false},
      {"gyro", "rrw_deg_h_rt_h", [](P& p) -> double& { return p.imu.gyro.rrw; }, kDegPerHourPerRootHour, 0.0, 1000.0,
       false},
      {"gyro", "markov_sigma_deg_h", [](P& p) -> double& { return p.imu.gyro.markov_sigma; }, kDegPerHour, 0.0, 1000.0,
       false},
      {"gyro", "markov_tau_s", [](P& p) -> double& { return p.imu.gyro.markov_tau; }, 1.0, 0.0, 1e6, true},
      {"accel", "bias_sigma_ug", [](P& p) -> double& { return p.imu.accel.bias_sigma; }, kMicroG, 0.0, 1e5, false},
      {"accel", "vrw_ug_rt_hz", [](P& p) -> double& { return p.imu.accel.vrw; }, kMicroGPerRootHz, 0.0, 1e5, false},
      {"filter", "init_level_sigma_deg", [](P& p) -> double& { return p.tuning.init_level_sigma; }, kRadPerDeg, 0.0,
       10.0, true},
      // The fine filter's heading prior is the coarse alignment's prediction (docs/theory.md §8.1);
      // a file that names one overrides it, and only such parameters write it back.
      {"filter", "init_heading_sigma_deg", [](P& p) -> double& { return p.tuning.init_heading_sigma; }, kRadPerDeg, 0.0,
       180.0, true, [](P& p) { p.tuning.heading_prior_from_coarse = false; },
       [](const P& p) { return !p.tuning.heading_prior_from_coarse; }},
      {"filter", "init_velocity_sigma_m_s", [](P& p) -> double& { return p.tuning.init_velocity_sigma; }, 1.0, 0.0,
       10.0, true},
      {"filter", "velocity_meas_sigma_m_s", [](P& p) -> double& { return p.tuning.velocity_meas_sigma; }, 1.0, 0.0,
       10.0, true},
      {"filter", "ext_exact_noise_fraction", [](P& p) -> double& { return p.tuning.ext_exact_noise_fraction; }, 1.0,
       0.0, 10.0, true},
      {"schedule", "duration_s", [](P& p) -> double& { return p.schedule.duration; }, 1.0, 1.0, 86400.0, false},
      {"schedule", "filter_dt_s", [](P& p) -> double& { return p.schedule.filter_dt; }, 1.0, 1e-4, 1.0, false},
      {"schedule", "rotation_rate_deg_s", [](P& p) -> double& { return p.schedule.rotation_rate; }, kRadPerDeg, 0.1,
       360.0, false},
      {"schedule", "flip_time_s", [](P& p) -> double& { return p.schedule.flip_time; }, 1.0, 0.0, 86400.0, false},
      {"schedule", "flip_duration_s", [](P& p) -> double& { return p.schedule.flip_duration; }, 1.0, 0.1, 600.0, false},
  };
}

std::string formatNumber(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

}  // namespace

est::Parameters parametersFromJson(const nlohmann::json& doc, const std::string& source) {
  if (!doc.is_object()) throw ConfigError(source + ": the top level must be a JSON object");
  est::Parameters params = est::Parameters::reference();
  const std::vector<Field> fields = fieldTable();

  for (auto section = doc.begin(); section != doc.end(); ++section) {
    bool known_section = false;
    for (const Field& f : fields) known_section |= (section.key() == f.section);
    if (!known_section) {
      throw ConfigError(source + ": unknown section '" + input::excerpt(section.key()) +
                            "' (allowed: site, gyro, accel, filter, schedule)",
                        input::excerpt(section.key()));
    }
    if (!section.value().is_object()) {
      throw ConfigError(
          source + ": '" + section.key() + "' must be an object, got " + input::jsonExcerpt(section.value()),
          section.key());
    }
    for (auto item = section.value().begin(); item != section.value().end(); ++item) {
      const std::string path = section.key() + "." + input::excerpt(item.key());
      const Field* field = nullptr;
      std::string allowed;
      for (const Field& f : fields) {
        if (section.key() != f.section) continue;
        allowed += (allowed.empty() ? "" : ", ") + std::string(f.name);
        if (item.key() == f.name) field = &f;
      }
      if (field == nullptr) {
        throw ConfigError(source + ": unknown field '" + path + "' (allowed in " + section.key() + ": " + allowed + ")",
                          path);
      }
      if (!item.value().is_number()) {
        throw ConfigError(source + ": " + path + " must be a number, got " + input::jsonExcerpt(item.value()), path);
      }
      const double v = item.value().get<double>();
      const bool below = field->min_exclusive ? v <= field->min_lab : v < field->min_lab;
      if (!std::isfinite(v) || below || v > field->max_lab) {
        throw ConfigError(source + ": " + path + " = " + formatNumber(v) + " is out of range " +
                              (field->min_exclusive ? "(" : "[") + formatNumber(field->min_lab) + ", " +
                              formatNumber(field->max_lab) + "]",
                          path);
      }
      field->target(params) = v * field->si_per_lab;
      if (field->mark) field->mark(params);
    }
  }
  if (params.schedule.flip_time + params.schedule.flip_duration >= params.schedule.duration) {
    throw ConfigError(source + ": schedule.flip_time_s + schedule.flip_duration_s must end before schedule.duration_s",
                      "schedule.flip_time_s");
  }
  return params;
}

est::Parameters loadParameterFile(const std::string& path) {
  nlohmann::json doc;
  try {
    doc = input::readJsonFile(path, "parameter file");
  } catch (const input::InputError& e) {
    throw ConfigError(e.what());
  }
  return parametersFromJson(doc, path);
}

nlohmann::json parametersToJson(const est::Parameters& params) {
  nlohmann::json doc = nlohmann::json::object();
  est::Parameters copy = params;
  for (const Field& f : fieldTable()) {
    if (f.written && !f.written(params)) continue;
    doc[f.section][f.name] = f.target(copy) / f.si_per_lab;
  }
  return doc;
}

}  // namespace nf::bench
