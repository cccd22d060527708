// nfbench design: from a measured noise model to a campaign design. For each algorithm over a grid
// of rotation rates and fine-alignment durations, the true heading σ of the covariance analysis
// (docs/theory.md §7), the shortest duration meeting a target, the best rotation rate, and the
// noise source that limits it (the closed-form per-source budget, §3). docs/design.md.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <fstream>
#include <future>
#include <iomanip>
#include <iostream>
#include <limits>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli_common.h"
#include "commands.h"
#include "nf/bench/campaign_plan.h"
#include "nf/bench/parameter_file.h"
#include "nf/estimation/algorithm.h"
#include "nf/estimation/covariance_analysis.h"
#include "nf/estimation/error_budget.h"
#include "nf/estimation/units.h"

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
  int threads = 2;
  std::string format = "table";
  std::string write_plan;
};

/// IEEE 952's flicker floor σ = 0.664 B against a first-order Gauss–Markov AVAR peak of 0.6185 σ_GM
/// at τ = 1.89 τ_m: the Gauss–Markov process with the same peak at the curve's minimum stands in for
/// bias instability (the filters model Gauss–Markov, not flicker).
constexpr double kFlickerToMarkovSigma = 0.664 / 0.6185;
constexpr double kMarkovPeakTauRatio = 1.89;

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
est::Parameters loadModel(const std::string& path, std::string& description) {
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
  est::GyroErrorModel& g = p.imu.gyro;
  g.arw = fitTerm(fit, "arw", "deg/sqrt(h)", path) * units::kDegPerRootHour;
  g.rrw = fitTerm(fit, "rrw", "deg/h/sqrt(h)", path) * units::kDegPerHourPerRootHour;
  if (!(g.arw > 0.0)) throw std::runtime_error(path + ": fit.arw: the model needs a resolved ARW");
  const double sigma_gm = fitTerm(fit, "markov_sigma", "deg/h", path) * units::kDegPerHour;
  const double b = fitTerm(fit, "bias_instability", "deg/h", path) * units::kDegPerHour;
  g.markov_sigma = 0.0;
  if (sigma_gm > 0.0) {
    g.markov_sigma = sigma_gm;
    g.markov_tau = fitTerm(fit, "markov_tau", "s", path);
    if (!(g.markov_tau > 0.0)) throw std::runtime_error(path + ": fit.markov_tau: needed with markov_sigma");
  } else if (b > 0.0) {
    const double tau_min = doc.contains("ieee") ? doc.at("ieee").value("tau_min_s", 0.0) : 0.0;
    if (!(tau_min > 0.0)) throw std::runtime_error(path + ": ieee.tau_min_s: needed to place the bias instability");
    g.markov_sigma = kFlickerToMarkovSigma * b;
    g.markov_tau = tau_min / kMarkovPeakTauRatio;
  }
  description = "allan fit " + path;
  return p;
}

struct Cell {
  est::Algorithm algorithm;
  double rate_deg_s = 0.0;  ///< 0 for the algorithms that do not rotate continuously
  double fine_s = 0.0;
  double sigma_deg = 0.0;
  std::string limiting;
};

/// The largest line of the closed-form budget for the algorithm's schedule.
std::string limitingSource(const est::Parameters& p, est::Algorithm a, double fine_s, double rate) {
  const est::ErrorBudget b = est::azimuthErrorBudget(p.imu, p.site, fine_s, rate);
  const std::pair<const char*, const est::BudgetLine*> lines[] = {
      {"bias", &b.bias}, {"arw", &b.arw}, {"rrw", &b.rrw}, {"markov", &b.markov}};
  const char* best = "arw";
  double best_v = -1.0;
  for (const auto& [name, line] : lines) {
    const double v = a == est::Algorithm::kFixed         ? line->static_sigma
                     : a == est::Algorithm::kTwoPosition ? line->two_position_sigma
                                                         : line->rotating_sigma;
    if (v > best_v) {
      best_v = v;
      best = name;
    }
  }
  return best;
}

/// One covariance run, reported at every duration of the grid (a run to T reports at t ≤ T exactly
/// as a run of length t would: the filters are causal and the schedule does not depend on T, except
/// the two-position flip, which is at T/2 and so needs a run per duration).
std::vector<Cell> analyse(const est::Parameters& base, est::Algorithm a, double rate_deg_s,
                          const std::vector<double>& fines) {
  std::vector<Cell> out;
  auto run = [&](double length, const std::vector<double>& times) {
    est::Parameters p = base;
    p.schedule.duration = length;
    p.schedule.rotation_rate = rate_deg_s * units::kRadPerDeg;
    if (a == est::Algorithm::kTwoPosition) p.schedule.flip_time = 0.5 * length;
    est::CovarianceOptions o;
    o.report_times = times;
    for (const est::CovariancePoint& pt : est::analyzeCovariance(est::filterVariantOf(a), p, o)) {
      const double rate = a == est::Algorithm::kContinuous || a == est::Algorithm::kContinuousExt
                              ? rate_deg_s * units::kRadPerDeg
                              : 0.0;
      out.push_back(
          {a, rate_deg_s, pt.time, units::radToDeg(pt.true_heading_sigma), limitingSource(base, a, pt.time, rate)});
    }
  };
  if (a == est::Algorithm::kTwoPosition) {
    for (double t : fines) run(t, {t});
  } else {
    run(fines.back(), fines);
  }
  return out;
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
  if (args.rates_deg_s.empty()) throw std::runtime_error("--rates: at least one rate");
  for (double r : args.rates_deg_s) requireRange("--rates", r, 0.1, 360.0);
  if (args.format != "table" && args.format != "csv" && args.format != "json")
    throw std::runtime_error("--format '" + args.format + "' is not one of: table, csv, json");

  std::string description;
  est::Parameters base = loadModel(args.model_path, description);
  base.site.latitude = args.latitude_deg * units::kRadPerDeg;
  base.schedule.filter_dt = args.dt_s;
  std::vector<double> fines;
  for (double t = args.step_s; t <= args.max_fine_s + 1e-9; t += args.step_s) fines.push_back(t);
  // The two-position turn must fit: drop durations too short for flip + turn.
  const double min_fine = 2.0 * base.schedule.flip_duration + args.dt_s;

  // Independent analyses on the worker threads, in a fixed order so the output is deterministic.
  struct Job {
    est::Algorithm a;
    double rate;
  };
  std::vector<Job> jobs;
  for (est::Algorithm a : est::kAllAlgorithms) {
    if (a == est::Algorithm::kContinuous || a == est::Algorithm::kContinuousExt) {
      for (double r : args.rates_deg_s) jobs.push_back({a, r});
    } else {
      jobs.push_back({a, 0.0});
    }
  }
  // Longest first: the two-position and 900-s runs would otherwise finish last on one thread.
  std::vector<std::vector<Cell>> results(jobs.size());
  std::atomic<std::size_t> next{0};
  auto worker = [&] {
    for (std::size_t j; (j = next.fetch_add(1)) < jobs.size();) {
      std::vector<double> f = fines;
      if (jobs[j].a == est::Algorithm::kTwoPosition)
        f.erase(std::remove_if(f.begin(), f.end(), [&](double t) { return t < min_fine; }), f.end());
      if (!f.empty()) results[j] = analyse(base, jobs[j].a, jobs[j].rate, f);
    }
  };
  std::vector<std::future<void>> pool;
  for (int t = 1; t < args.threads; ++t) pool.push_back(std::async(std::launch::async, worker));
  worker();
  for (auto& f : pool) f.get();

  struct Recommendation {
    est::Algorithm a;
    std::optional<Cell> meets;  ///< shortest duration meeting the target (at the best rate)
    Cell best;                  ///< smallest σ over the grid
  };
  std::vector<Recommendation> recs;
  for (est::Algorithm a : est::kAllAlgorithms) {
    Recommendation r{a, std::nullopt, {}};
    r.best.sigma_deg = std::numeric_limits<double>::infinity();
    for (std::size_t j = 0; j < jobs.size(); ++j) {
      if (jobs[j].a != a) continue;
      for (const Cell& c : results[j]) {
        if (c.sigma_deg < r.best.sigma_deg) r.best = c;
        if (c.sigma_deg <= args.target_deg && (!r.meets || c.fine_s < r.meets->fine_s ||
                                               (c.fine_s == r.meets->fine_s && c.sigma_deg < r.meets->sigma_deg)))
          r.meets = c;
      }
    }
    recs.push_back(r);
  }

  if (args.format == "csv") {
    std::cout << "algorithm,rotation_rate_deg_s,fine_s,predicted_sigma_deg,limiting_source\n" << std::setprecision(17);
    for (const auto& cells : results)
      for (const Cell& c : cells)
        std::cout << est::algorithmName(c.algorithm) << ',' << c.rate_deg_s << ',' << c.fine_s << ',' << c.sigma_deg
                  << ',' << c.limiting << '\n';
  } else if (args.format == "json") {
    nlohmann::json doc;
    doc["model"] = description;
    doc["latitude_deg"] = args.latitude_deg;
    doc["target_deg"] = args.target_deg;
    for (const auto& cells : results)
      for (const Cell& c : cells)
        doc["grid"].push_back({{"algorithm", est::algorithmName(c.algorithm)},
                               {"rotation_rate_deg_s", c.rate_deg_s},
                               {"fine_s", c.fine_s},
                               {"predicted_sigma_deg", c.sigma_deg},
                               {"limiting_source", c.limiting}});
    for (const Recommendation& r : recs) {
      nlohmann::json j = {{"algorithm", est::algorithmName(r.a)},
                          {"best_sigma_deg", r.best.sigma_deg},
                          {"best_fine_s", r.best.fine_s},
                          {"best_rotation_rate_deg_s", r.best.rate_deg_s},
                          {"best_limiting_source", r.best.limiting}};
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
        << "algorithm        shortest fine_s  rate deg/s  sigma deg   limited by   | best sigma deg at fine_s, rate\n"
        << std::setprecision(4);
    for (const Recommendation& r : recs) {
      std::cout << std::left << std::setw(17) << est::algorithmName(r.a);
      if (r.meets) {
        std::cout << std::setw(17) << r.meets->fine_s << std::setw(12) << r.meets->rate_deg_s << std::setw(12)
                  << r.meets->sigma_deg << std::setw(13) << r.meets->limiting;
      } else {
        std::cout << std::setw(17) << "not met" << std::setw(12) << "-" << std::setw(12) << "-" << std::setw(13) << "-";
      }
      std::cout << "| " << r.best.sigma_deg << " at " << r.best.fine_s << " s, " << r.best.rate_deg_s << " deg/s ("
                << r.best.limiting << ")\n";
    }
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
    for (const Recommendation& r : recs) {
      if (!r.meets) continue;
      plan.algorithms.push_back(r.a);
      fine = std::max(fine, r.meets->fine_s);
      if (r.meets->rate_deg_s > 0.0 && rate == 0.0) rate = r.meets->rate_deg_s;
    }
    if (plan.algorithms.empty())
      throw std::runtime_error("--write-plan: no algorithm meets the target " + std::to_string(args.target_deg) +
                               " deg within " + std::to_string(args.max_fine_s) + " s");
    plan.durations.fine_s = fine;
    if (rate > 0.0) plan.rotation_rate_deg_s = rate;
    plan.two_position.flip_time_s = 0.5 * fine;
    nlohmann::json params = bench::parametersToJson(base);
    params.erase("site");
    params.erase("schedule");
    plan.devices.simulation.parameters = params;
    std::ofstream out(args.write_plan);
    if (!out) throw std::runtime_error(args.write_plan + ": cannot write");
    out << bench::campaignPlanToJson(plan).dump(2) << '\n';
    out.close();
    bench::loadCampaignPlan(args.write_plan);  // the plan must load as `nfbench run` will read it
    std::cerr << "nfbench design: wrote " << args.write_plan << " (fine " << fine << " s, " << plan.algorithms.size()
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
  cmd->add_option("--threads", args->threads, "worker threads (default 2)");
  cmd->add_option("--format", args->format, "table (default), csv, json");
  cmd->add_option("--write-plan", args->write_plan, "write a campaign plan with the recommended settings");
  cmd->callback([args] { run(*args); });
}

}  // namespace nf::app
