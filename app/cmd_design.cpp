// nfbench design: from a measured noise model to a campaign design. For each algorithm over a grid
// of rotation rates and fine-alignment durations, the true heading σ of the covariance analysis
// (docs/theory.md §7), the shortest duration meeting a target, the best rotation rate, and the
// noise source that limits it (the closed-form per-source budget, §3). docs/design.md.
#include <algorithm>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli_common.h"
#include "commands.h"
#include "nf/bench/campaign_design.h"
#include "nf/bench/campaign_plan.h"
#include "nf/bench/parameter_file.h"
#include "nf/core/units.h"
#include "nf/estimation/algorithm.h"
#include "nf/estimation/covariance_analysis.h"
#include "nf/estimation/error_budget.h"
#include "nf/input/json_input.h"
#include "nf/input/output_file.h"

namespace nf::app {
namespace {

struct DesignArgs {
  std::string model_path;
  double latitude_deg = std::nan("");
  double target_deg = std::nan("");
  std::vector<double> rates_deg_s{1, 2, 3, 5, 7.5, 10, 15, 20, 30, 45};
  double max_fine_s = 900.0;
  double step_s = 60.0;
  double dt_s = 0.04;
  double coarse_s = 60.0;
  double turn_on_bias_deg_h = std::nan("");
  int threads = 2;
  std::string format = "table";
  std::string write_plan;
};

/// A term of an `allan --fit --format json` document in its lab unit, 0 if not resolved.
double fitTerm(const nlohmann::json& fit, const std::string& name, const std::string& unit, const std::string& path) {
  if (!fit.contains(name)) return 0.0;
  const nlohmann::json& t = fit.at(name);
  if (!t.is_object() || t.value("unit", std::string()) != unit)
    throw std::runtime_error(path + ": fit." + name + ".unit: expected '" + unit + "'");
  if (!t.value("resolved", true)) return 0.0;
  if (!t.contains("value") || !t.at("value").is_number() || !(t.at("value").get<double>() >= 0.0))
    throw std::runtime_error(path + ": fit." + name + ".value: expected a number >= 0");
  return t.at("value").get<double>();
}

/// The noise model: an allan fit (gyro terms; the rest from the reference set) or a parameter file.
/// `from_fit` says which: an Allan curve cannot show the turn-on bias, so a fit's is assumed.
est::Parameters loadModel(const std::string& path, std::string& description, bool& from_fit) {
  from_fit = false;
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open file");
  nlohmann::json doc;
  try {
    doc = nlohmann::json::parse(in);
  } catch (const nlohmann::json::parse_error& e) {
    throw std::runtime_error(path + ": not JSON: " + std::string(e.what()));
  }
  if (!doc.is_object() || !doc.contains("fit")) {
    description = "parameter file " + path;
    return bench::loadParameterFile(path);
  }
  const nlohmann::json& fit = doc.at("fit");
  if (!fit.is_object()) throw std::runtime_error(path + ": fit: expected an object");
  est::Parameters p = est::Parameters::reference();
  bench::MeasuredGyroTerms terms;
  terms.arw_deg_rt_h = fitTerm(fit, "arw", "deg/sqrt(h)", path);
  terms.rrw_deg_h_rt_h = fitTerm(fit, "rrw", "deg/h/sqrt(h)", path);
  terms.markov_sigma_deg_h = fitTerm(fit, "markov_sigma", "deg/h", path);
  if (terms.markov_sigma_deg_h > 0.0) terms.markov_tau_s = fitTerm(fit, "markov_tau", "s", path);
  terms.bias_instability_deg_h = fitTerm(fit, "bias_instability", "deg/h", path);
  if (doc.contains("ieee") && doc.at("ieee").is_object())
    terms.curve_minimum_tau_s = doc.at("ieee").value("tau_min_s", 0.0);
  try {
    p.imu.gyro = bench::gyroModelFromMeasuredTerms(terms, p.imu.gyro);
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    // The curve minimum's τ is the "ieee" section's; every other term is the fit's.
    throw std::runtime_error(path + (what.rfind("tau_min_s", 0) == 0 ? ": ieee." : ": fit.") + what);
  }
  description = "allan fit " + path;
  from_fit = true;
  return p;
}

void run(const DesignArgs& args) {
  if (args.model_path.empty())
    throw std::runtime_error("--model: required (allan --fit --format json output or a parameter file)");
  if (std::isnan(args.latitude_deg)) throw std::runtime_error("--latitude: required [deg]");
  if (std::isnan(args.target_deg)) throw std::runtime_error("--target: required (heading sigma [deg])");
  requireRange("--latitude", args.latitude_deg, -89.0, 89.0);
  requireRange("--target", args.target_deg, 1e-6, 180.0);
  requireRange("--max-fine", args.max_fine_s, 30.0, 86400.0);
  requireRange("--step", args.step_s, 1.0, args.max_fine_s);
  requireRange("--dt", args.dt_s, 1e-3, 1.0);
  requireRange("--threads", args.threads, 1, 64);
  requireRange("--coarse", args.coarse_s, 1.0, 3600.0);
  if (!std::isnan(args.turn_on_bias_deg_h)) requireRange("--turn-on-bias-deg-h", args.turn_on_bias_deg_h, 0.0, 1000.0);
  if (args.rates_deg_s.empty()) throw std::runtime_error("--rates: at least one rate");
  // Before minutes of covariance analysis, not after them.
  input::refuseOutputOverInput(args.write_plan, "--write-plan", {{args.model_path, "--model"}});
  for (double r : args.rates_deg_s) requireRange("--rates", r, 0.1, 360.0);
  if (args.format != "table" && args.format != "csv" && args.format != "json")
    throw std::runtime_error("--format '" + args.format + "' is not one of: table, csv, json");

  std::string description;
  bool from_fit = false;
  est::Parameters base = loadModel(args.model_path, description, from_fit);
  // Where the turn-on bias comes from, said in every output: a fit has none of its own.
  std::string bias_source = from_fit ? "assumed: the reference set's (an Allan curve cannot show it; "
                                       "--turn-on-bias-deg-h sets it)"
                                     : "the parameter file's gyro.bias_sigma_deg_h";
  if (!std::isnan(args.turn_on_bias_deg_h)) {
    base.imu.gyro.bias_sigma = args.turn_on_bias_deg_h * units::kDegPerHour;
    bias_source = "--turn-on-bias-deg-h";
  }
  const double bias_deg_h = base.imu.gyro.bias_sigma / units::kDegPerHour;
  base.site.latitude = args.latitude_deg * units::kRadPerDeg;
  base.schedule.filter_dt = args.dt_s;
  bench::DesignGridOptions grid;
  grid.rates_deg_s = args.rates_deg_s;
  grid.max_fine_s = args.max_fine_s;
  grid.step_s = args.step_s;
  grid.coarse_s = args.coarse_s;
  grid.threads = args.threads;
  const bench::CampaignDesign design = bench::designCampaign(base, args.target_deg, grid);
  using Cell = bench::DesignCell;
  const std::vector<bench::DesignRecommendation>& recs = design.recommendations;
  const bool any_findable =
      std::any_of(recs.begin(), recs.end(), [](const bench::DesignRecommendation& r) { return r.north_findable; });

  if (args.format == "csv") {
    std::cout << "algorithm,rotation_rate_deg_s,fine_s,predicted_sigma_deg,limiting_source,prior_sigma_deg,"
                 "north_findable\n"
              << std::setprecision(17);
    for (const Cell& c : design.grid)
      std::cout << est::algorithmName(c.algorithm) << ',' << c.rate_deg_s << ',' << c.fine_s << ',' << c.sigma_deg
                << ',' << c.limiting << ',' << units::radToDeg(c.prior.sigma) << ','
                << (c.north_findable ? "yes" : "no") << '\n';
    for (const bench::DesignRecommendation& r : recs) {
      if (!r.north_findable)
        std::cerr << "nfbench design: " << est::algorithmName(r.algorithm) << ": " << r.reason << '\n';
    }
  } else if (args.format == "json") {
    nlohmann::json doc;
    doc["model"] = description;
    doc["latitude_deg"] = args.latitude_deg;
    doc["target_deg"] = args.target_deg;
    doc["coarse_s"] = args.coarse_s;
    doc["turn_on_bias_deg_h"] = bias_deg_h;
    doc["turn_on_bias_source"] = bias_source;
    doc["north_findable"] = any_findable;
    for (const Cell& c : design.grid)
      doc["grid"].push_back({{"algorithm", est::algorithmName(c.algorithm)},
                             {"rotation_rate_deg_s", c.rate_deg_s},
                             {"fine_s", c.fine_s},
                             {"predicted_sigma_deg", c.sigma_deg},
                             {"limiting_source", c.limiting},
                             {"prior_sigma_deg", units::radToDeg(c.prior.sigma)},
                             {"north_findable", c.north_findable}});
    for (const bench::DesignRecommendation& r : recs) {
      nlohmann::json j = {{"algorithm", est::algorithmName(r.algorithm)},
                          {"best_sigma_deg", r.best.sigma_deg},
                          {"best_fine_s", r.best.fine_s},
                          {"best_rotation_rate_deg_s", r.best.rate_deg_s},
                          {"best_limiting_source", r.best.limiting},
                          {"coarse_sigma_deg", units::radToDeg(r.best.prior.coarse_sigma)},
                          {"prior_sigma_deg", units::radToDeg(r.best.prior.sigma)},
                          {"north_findable", r.north_findable}};
      if (!r.north_findable) j["reason"] = r.reason;
      if (r.meets) {
        j["shortest_fine_s"] = r.meets->fine_s;
        j["rotation_rate_deg_s"] = r.meets->rate_deg_s;
        j["predicted_sigma_deg"] = r.meets->sigma_deg;
        j["limiting_source"] = r.meets->limiting;
      } else {
        j["shortest_fine_s"] = nullptr;
      }
      doc["recommendation"].push_back(j);
    }
    std::cout << doc.dump(2) << '\n';
  } else {
    std::cout
        << "model: " << description << "; latitude " << args.latitude_deg << " deg; target " << args.target_deg
        << " deg (1 sigma, true heading error)\n"
        << "turn-on bias " << bias_deg_h << " deg/h (" << bias_source << "); coarse alignment " << args.coarse_s
        << " s, whose predicted sigma is the fine filter's heading prior\n"
        << "algorithm        shortest fine_s  rate deg/s  sigma deg   limited by   | best sigma deg at fine_s, rate"
           " | prior deg\n"
        << std::setprecision(4);
    for (const bench::DesignRecommendation& r : recs) {
      std::cout << std::left << std::setw(17) << est::algorithmName(r.algorithm);
      if (r.meets) {
        std::cout << std::setw(17) << r.meets->fine_s << std::setw(12) << r.meets->rate_deg_s << std::setw(12)
                  << r.meets->sigma_deg << std::setw(13) << r.meets->limiting;
      } else {
        std::cout << std::setw(17) << "not met" << std::setw(12) << "-" << std::setw(12) << "-" << std::setw(13) << "-";
      }
      std::cout << "| " << r.best.sigma_deg << " at " << r.best.fine_s << " s, " << r.best.rate_deg_s << " deg/s ("
                << r.best.limiting << ") | " << units::radToDeg(r.best.prior.sigma) << '\n';
    }
    for (const bench::DesignRecommendation& r : recs) {
      if (!r.north_findable) std::cout << est::algorithmName(r.algorithm) << ": " << r.reason << '\n';
    }
    if (!any_findable) std::cout << "north cannot be found with this gyro in <= " << args.max_fine_s << " s\n";
  }

  if (!args.write_plan.empty()) {
    bench::CampaignPlan plan;
    plan.name = "design for target " + std::to_string(args.target_deg) + " deg";
    plan.description = "nfbench design from " + description;
    plan.bench.latitude_deg = args.latitude_deg;
    plan.azimuths_deg = {0, 60, 120, 180, 240, 300};
    plan.repeats = 5;
    plan.algorithms.clear();
    double fine = 0.0, rate = 0.0;
    for (const bench::DesignRecommendation& r : recs) {
      if (!r.meets) continue;
      plan.algorithms.push_back(r.algorithm);
      fine = std::max(fine, r.meets->fine_s);
      if (r.meets->rate_deg_s > 0.0 && rate == 0.0) rate = r.meets->rate_deg_s;
    }
    if (plan.algorithms.empty())
      throw std::runtime_error("--write-plan: no algorithm meets the target " + std::to_string(args.target_deg) +
                               " deg within " + std::to_string(args.max_fine_s) + " s");
    plan.durations.fine_s = fine;
    plan.durations.coarse_s = args.coarse_s;  // the coarse alignment the design assumed
    if (rate > 0.0) plan.rotation_rate_deg_s = rate;
    plan.two_position.flip_time_s = 0.5 * fine;
    nlohmann::json params = bench::parametersToJson(base);
    params.erase("site");
    params.erase("schedule");
    plan.devices.simulation.parameters = params;
    const std::string text = bench::campaignPlanToJson(plan).dump(2) + "\n";
    // The plan must load as `nfbench run` will read it: checked before it replaces anything.
    bench::campaignPlanFromJson(input::parseJson(text, args.write_plan), args.write_plan);
    input::OutputFile output(args.write_plan, "--write-plan", {{args.model_path, "--model"}});
    output.stream() << text;
    output.commit();
    std::cerr << "nfbench design: wrote " << output.name() << " (fine " << fine << " s, " << plan.algorithms.size()
              << " algorithm(s))\n";
  }
}

}  // namespace

void addDesignCommand(CLI::App& app) {
  auto args = std::make_shared<DesignArgs>();
  CLI::App* cmd = app.add_subcommand(
      "design", "Campaign design from a noise model: predicted heading sigma per algorithm, rate and duration");
  cmd->add_option("--model", args->model_path,
                  "noise model: an `nfbench allan --fit --format json` output or a parameter file (JSON)");
  cmd->add_option("--latitude", args->latitude_deg, "site latitude [deg]");
  cmd->add_option("--target", args->target_deg, "target true heading sigma [deg]");
  cmd->add_option("--rates", args->rates_deg_s, "rotation rates [deg/s] (default 1,2,3,5,7.5,10,15,20,30,45)")
      ->delimiter(',');
  cmd->add_option("--max-fine", args->max_fine_s, "longest fine alignment [s] (default 900)");
  cmd->add_option("--step", args->step_s, "fine-alignment duration step [s] (default 60)");
  cmd->add_option("--dt", args->dt_s, "filter step [s] (default 0.04)");
  cmd->add_option("--coarse", args->coarse_s,
                  "coarse alignment before each fine alignment [s] (default 60); its predicted sigma is the fine "
                  "filter's heading prior");
  cmd->add_option("--turn-on-bias-deg-h", args->turn_on_bias_deg_h,
                  "gyro turn-on bias sigma [deg/h] (an Allan fit cannot show it; default: the reference set's, or the "
                  "parameter file's)");
  cmd->add_option("--threads", args->threads, "worker threads (default 2)");
  cmd->add_option("--format", args->format, "table (default), csv, json");
  cmd->add_option("--write-plan", args->write_plan, "write a campaign plan with the recommended settings");
  cmd->callback([args] { run(*args); });
}

}  // namespace nf::app
