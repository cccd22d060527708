// nfbench budget: the closed-form azimuth error budget (docs/theory.md §3) per noise source.
// Lab units at this edge (deg, s, deg/s); SI inside. See docs/error-budget.md.
#include <cmath>
#include <iomanip>
#include <iostream>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>

#include <nlohmann/json.hpp>

#include "cli_common.h"
#include "commands.h"
#include "nf/bench/parameter_file.h"
#include "nf/core/units.h"
#include "nf/estimation/error_budget.h"
#include "nf/estimation/parameters.h"

namespace nf::app {
namespace {

// Allowed ranges of the command-line overrides. The duration cap matches the parameter file's
// schedule.duration_s; the latitude stays clear of the poles where cos L → 0.
constexpr double kMaxDurationS = 86400.0;
constexpr double kMaxAbsLatitudeDeg = 89.0;
constexpr double kMaxRotationRateDegS = 360.0;

struct BudgetOptions {
  std::string params_path;
  double duration_s = 0.0;
  double latitude_deg = 0.0;
  double rotation_rate_deg_s = 0.0;
  std::string format = "csv";
  CLI::Option* duration_opt = nullptr;
  CLI::Option* latitude_opt = nullptr;
  CLI::Option* rotation_rate_opt = nullptr;
};

[[noreturn]] void badOption(const std::string& option, double value, const std::string& allowed) {
  std::ostringstream msg;
  msg << option << " " << value << " is out of range: must be " << allowed;
  throw std::runtime_error(msg.str());
}

est::Parameters effectiveParameters(const BudgetOptions& opt) {
  est::Parameters params =
      opt.params_path.empty() ? est::Parameters::reference() : bench::loadParameterFile(opt.params_path);
  // NaN fails every comparison below, so it is refused as out of range too.
  if (opt.duration_opt->count() > 0) {
    if (!(opt.duration_s > 0.0 && opt.duration_s <= kMaxDurationS)) {
      badOption("--duration", opt.duration_s, "in (0, 86400] s");
    }
    params.schedule.duration = opt.duration_s;
  }
  if (opt.latitude_opt->count() > 0) {
    if (!(std::abs(opt.latitude_deg) < kMaxAbsLatitudeDeg)) {
      badOption("--latitude", opt.latitude_deg, "in (-89, 89) deg");
    }
    params.site.latitude = units::degToRad(opt.latitude_deg);
  }
  if (opt.rotation_rate_opt->count() > 0) {
    if (!(opt.rotation_rate_deg_s > 0.0 && opt.rotation_rate_deg_s <= kMaxRotationRateDegS)) {
      badOption("--rotation-rate", opt.rotation_rate_deg_s, "in (0, 360] deg/s");
    }
    params.schedule.rotation_rate = opt.rotation_rate_deg_s * units::kDegPerSecond;
  }
  return params;
}

void writeCsv(const est::ErrorBudget& budget, std::ostream& out) {
  // Header is a contract (docs/architecture.md "CLI contract"); extra sources come as rows after `total`.
  out << "source,static_deg,rotating_deg\n" << std::setprecision(17);
  for (const est::BudgetLine& line : budget.lines()) {
    out << line.source << ',' << units::radToDeg(line.static_sigma) << ',' << units::radToDeg(line.rotating_sigma)
        << '\n';
  }
}

void writeJson(const est::ErrorBudget& budget, const est::Parameters& params, std::ostream& out) {
  nlohmann::ordered_json sources = nlohmann::ordered_json::array();
  for (const est::BudgetLine& line : budget.lines()) {
    sources.push_back({{"source", line.source},
                       {"static_deg", units::radToDeg(line.static_sigma)},
                       {"rotating_deg", units::radToDeg(line.rotating_sigma)},
                       {"two_position_deg", units::radToDeg(line.two_position_sigma)},
                       {"in_total", line.source != "accel" && line.source != "total"}});
  }
  const nlohmann::ordered_json doc = {
      {"duration_s", params.schedule.duration},
      {"latitude_deg", units::radToDeg(params.site.latitude)},
      {"rotation_rate_deg_s", params.schedule.rotation_rate / units::kDegPerSecond},
      {"sources", sources},
  };
  out << doc.dump(2) << '\n';
}

void runBudget(const BudgetOptions& opt) {
  if (opt.format != "csv" && opt.format != "json") {
    throw std::runtime_error("--format '" + opt.format + "' is not supported: must be csv or json");
  }
  const est::Parameters params = effectiveParameters(opt);
  const est::ErrorBudget budget = est::azimuthErrorBudget(params);
  const std::string input = opt.params_path.empty() ? std::string("the reference parameters") : opt.params_path;
  for (const est::BudgetLine& line : budget.lines()) {
    for (double sigma : {line.static_sigma, line.rotating_sigma, line.two_position_sigma}) {
      requireFiniteResult(sigma, input, "the error budget's " + line.source + " line",
                          "the noise terms, --duration, --latitude or --rotation-rate are beyond its range");
    }
  }
  if (opt.format == "csv") {
    writeCsv(budget, std::cout);
  } else {
    writeJson(budget, params, std::cout);
  }
}

}  // namespace

void addBudgetCommand(CLI::App& app) {
  auto opt = std::make_shared<BudgetOptions>();
  CLI::App* cmd = app.add_subcommand(
      "budget", "Closed-form azimuth error budget per noise source, static and rotating (docs/theory.md §3)");
  cmd->add_option("--params", opt->params_path, "Parameter file (JSON, lab units); default: reference set");
  opt->duration_opt = cmd->add_option("--duration", opt->duration_s,
                                      "Alignment length T [s], (0, 86400]; default: schedule.duration_s");
  opt->latitude_opt =
      cmd->add_option("--latitude", opt->latitude_deg, "Site latitude [deg], (-89, 89); default: site.latitude_deg");
  opt->rotation_rate_opt = cmd->add_option("--rotation-rate", opt->rotation_rate_deg_s,
                                           "Table rate [deg/s], (0, 360]; default: schedule.rotation_rate_deg_s");
  cmd->add_option("--format", opt->format, "Output format: csv (default) or json");
  cmd->callback([opt]() { runBudget(*opt); });
}

}  // namespace nf::app
