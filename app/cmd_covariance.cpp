// nfbench covariance: Riccati covariance analysis of the alignment filters, with each filter's
// reported σ beside its true σ against the full truth model (docs/theory.md §7, §13.1).
#include <cmath>
#include <iomanip>
#include <iostream>
#include <memory>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli_common.h"
#include "commands.h"
#include "nf/bench/heading_prior.h"
#include "nf/core/units.h"
#include "nf/estimation/covariance_analysis.h"

namespace nf::app {
namespace {

struct CovarianceArgs {
  std::string params_path;
  double duration_s = std::nan("");
  double dt_s = std::nan("");
  double coarse_s = 60.0;
  std::string algorithm = "all";
  std::string format = "csv";
  std::vector<double> times_s;
};

const est::FilterVariant kAllVariants[] = {est::FilterVariant::kFixed5,
                                           est::FilterVariant::kFixed16,
                                           est::FilterVariant::kTwoPosition,
                                           est::FilterVariant::kContinuous,
                                           est::FilterVariant::kContinuousExtPaper,
                                           est::FilterVariant::kContinuousExtExact};

std::vector<est::FilterVariant> selectVariants(const std::string& name) {
  if (name == "all") {
    std::vector<est::FilterVariant> four;
    for (est::Algorithm a : est::kAllAlgorithms) four.push_back(est::filterVariantOf(a));
    return four;
  }
  if (name == "every") return {std::begin(kAllVariants), std::end(kAllVariants)};
  for (est::FilterVariant v : kAllVariants) {
    if (est::filterVariantName(v) == name) return {v};
  }
  throw std::runtime_error("--algorithm '" + name + "' is not one of: all, every, " + est::algorithmNameList() +
                           ", fixed-16, continuous-ext-exact");
}

void run(const CovarianceArgs& args) {
  est::Parameters params = loadParamsOrReference(args.params_path);
  if (!std::isnan(args.duration_s)) {
    requireRange("--duration", args.duration_s, 1.0, 86400.0);
    params.schedule.duration = args.duration_s;
  }
  if (!std::isnan(args.dt_s)) {
    requireRange("--dt", args.dt_s, 1e-3, 1.0);
    params.schedule.filter_dt = args.dt_s;
  }
  requireRange("--coarse", args.coarse_s, 1.0, 3600.0);
  if (args.format != "csv" && args.format != "json") {
    throw std::runtime_error("--format '" + args.format + "' is not one of: csv, json");
  }
  if (params.schedule.flip_time + params.schedule.flip_duration >= params.schedule.duration) {
    params.schedule.flip_time = 0.5 * params.schedule.duration - 0.5 * params.schedule.flip_duration;
    std::cerr << "nfbench covariance: note: the flip is moved to t = " << params.schedule.flip_time
              << " s to fit the duration\n";
  }
  const std::vector<est::FilterVariant> variants = selectVariants(args.algorithm);

  est::CovarianceOptions options;
  if (args.times_s.empty()) {
    for (double t : {60.0, 120.0, 300.0, 600.0}) {
      if (t <= params.schedule.duration) options.report_times.push_back(t);
    }
    if (options.report_times.empty() || options.report_times.back() < params.schedule.duration) {
      options.report_times.push_back(params.schedule.duration);
    }
  } else {
    for (double t : args.times_s) requireRange("--times", t, 0.0, params.schedule.duration);
    options.report_times = args.times_s;
  }

  nlohmann::json json_out = nlohmann::json::array();
  if (args.format == "csv") {
    std::cout << "algorithm,time_s,heading_sigma_deg,true_sigma_deg,drift_sigma_x_deg_h,drift_true_x_deg_h,"
                 "drift_sigma_z_deg_h,drift_true_z_deg_h,prior_heading_sigma_deg,north_findable\n";
  }
  // What the operator can change when a result is not finite: the parameter file or the options.
  const std::string input = args.params_path.empty() ? std::string("the reference parameters") : args.params_path;
  for (est::FilterVariant v : variants) {
    const std::string variant(est::filterVariantName(v));
    // The fine filter starts from what its coarse alignment predicts (docs/theory.md §8.1).
    const bool rotates = v == est::FilterVariant::kContinuous || v == est::FilterVariant::kContinuousExtPaper ||
                         v == est::FilterVariant::kContinuousExtExact;
    const bench::HeadingPrior prior =
        bench::fineHeadingPrior(params, rotates, args.coarse_s, params.schedule.rotation_rate);
    est::Parameters p = params;
    p.tuning.init_heading_sigma = prior.sigma;
    std::vector<est::CovariancePoint> points;
    try {
      points = est::analyzeCovariance(v, p, options);
    } catch (const std::runtime_error&) {
      throw std::runtime_error(
          input + ": covariance analysis of " + variant +
          " failed (innovation covariance not positive definite): " + velocityNoiseHint(params, args.params_path));
    }
    for (const est::CovariancePoint& pt : points) {
      const double filter_deg = units::radToDeg(pt.filter_heading_sigma);
      const double true_deg = units::radToDeg(pt.true_heading_sigma);
      const std::string at = variant + " at t = " + numberText(pt.time) + " s";
      const std::string why = "the noise terms or filter.*_sigma_* are out of the filter's numerical range";
      requireFiniteResult(filter_deg, input, "the heading sigma of " + at, why);
      requireFiniteResult(true_deg, input, "the true heading sigma of " + at, why);
      // No drift states (the 5-state filter): all NaN by design; otherwise each must be finite.
      if (!pt.filter_drift_sigma.array().isNaN().all() || !pt.true_drift_sigma.array().isNaN().all()) {
        requireFiniteResult(pt.filter_drift_sigma.sum() + pt.true_drift_sigma.sum(), input, "a drift sigma of " + at,
                            why);
      }
      const auto dph = [](double x) { return x / units::kDegPerHour; };
      const bench::NorthVerdict verdict = bench::northVerdict(pt.true_heading_sigma, prior, pt.time);
      if (!verdict.findable && &pt == &points.back())
        std::cerr << "nfbench covariance: " << variant << ": " << verdict.reason << '\n';
      const double prior_deg = units::radToDeg(prior.sigma);
      if (args.format == "csv") {
        std::cout << est::filterVariantName(v) << ',' << pt.time << ',' << std::setprecision(17) << filter_deg << ','
                  << true_deg << ',' << dph(pt.filter_drift_sigma.x()) << ',' << dph(pt.true_drift_sigma.x()) << ','
                  << dph(pt.filter_drift_sigma.z()) << ',' << dph(pt.true_drift_sigma.z()) << ',' << prior_deg << ','
                  << (verdict.findable ? "yes" : "no") << '\n';
      } else {
        nlohmann::json row = {
            {"algorithm", est::filterVariantName(v)}, {"time_s", pt.time},
            {"heading_sigma_deg", filter_deg},        {"true_sigma_deg", true_deg},
            {"prior_heading_sigma_deg", prior_deg},   {"coarse_sigma_deg", units::radToDeg(prior.coarse_sigma)},
            {"north_findable", verdict.findable}};
        if (!verdict.findable) row["reason"] = verdict.reason;
        if (!std::isnan(pt.filter_drift_sigma.x())) {
          row["drift_sigma_deg_h"] = {dph(pt.filter_drift_sigma.x()), dph(pt.filter_drift_sigma.y()),
                                      dph(pt.filter_drift_sigma.z())};
          row["drift_true_deg_h"] = {dph(pt.true_drift_sigma.x()), dph(pt.true_drift_sigma.y()),
                                     dph(pt.true_drift_sigma.z())};
        }
        json_out.push_back(row);
      }
    }
  }
  if (args.format == "json") std::cout << json_out.dump(2) << '\n';
}

}  // namespace

void addCovarianceCommand(CLI::App& app) {
  auto args = std::make_shared<CovarianceArgs>();
  CLI::App* cmd = app.add_subcommand(
      "covariance", "Riccati covariance analysis of the alignment filters: reported vs true heading sigma");
  cmd->add_option("--params", args->params_path, "parameter file (JSON, lab units); default: reference set");
  cmd->add_option("--duration", args->duration_s, "fine-alignment length [s] (default from parameters, 600)");
  cmd->add_option("--dt", args->dt_s, "filter step [s] (default 0.04 = 25 Hz)");
  cmd->add_option("--algorithm", args->algorithm,
                  "fixed|two-position|continuous|continuous-ext|fixed-16|continuous-ext-exact, 'all' (the four) "
                  "or 'every' (all six)");
  cmd->add_option("--times", args->times_s, "report times [s] (default 60 120 300 600 and the duration)")
      ->delimiter(',');
  cmd->add_option("--format", args->format, "csv|json");
  cmd->add_option("--coarse", args->coarse_s,
                  "coarse alignment before fine alignment [s] (default 60); its predicted sigma is the fine filter's "
                  "heading prior");
  cmd->callback([args] { run(*args); });
}

}  // namespace nf::app
