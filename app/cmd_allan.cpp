// nfbench allan: overlapping Allan deviation of rate data with confidence bounds (docs/theory.md
// §12), and optionally the noise-term fit with the IEEE-952 graphical readings. The analysis is
// bench/allan_analysis.h, shared with the Allan tab; this file is the options and the output.
#include <cmath>
#include <iomanip>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>

#include <nlohmann/json.hpp>

#include "cli_common.h"
#include "commands.h"
#include "nf/bench/allan_analysis.h"
#include "nf/bench/build_info.h"
#include "nf/bench/rate_file.h"
#include "nf/core/enum_names.h"
#include "nf/core/units.h"
#include "nf/estimation/allan.h"
#include "nf/estimation/allan_fit.h"

namespace nf::app {
namespace {

namespace allan = est::allan;

struct AllanArgs {
  std::string input;
  double rate_hz = 0.0;
  int column = 1;
  bool binary = false;
  bool increments = false;
  std::string taus = "decade";
  int per_decade = 10;
  std::string estimator = "oadev";
  std::string noise = "auto";
  double confidence = 0.683;
  bool fit = false;
  bool markov = false;
  std::optional<double> markov_tau_s;
  std::string units;  ///< empty: from the column header, else refused
  std::optional<double> despike;
  std::string format = "csv";
};

bench::RateUnit rateUnitFromName(const std::string& units) {
  if (const auto unit = bench::rateUnitFromName(units)) return *unit;
  throw std::runtime_error("--units '" + units + "' is not one of: " + units::rateUnitNames());
}

constexpr EnumNames<allan::NoiseType, 5> kNoiseNames = {{{allan::NoiseType::kWhitePhase, "white-phase"},
                                                         {allan::NoiseType::kFlickerPhase, "flicker-phase"},
                                                         {allan::NoiseType::kWhiteRate, "white-rate"},
                                                         {allan::NoiseType::kFlickerRate, "flicker-rate"},
                                                         {allan::NoiseType::kRandomWalkRate, "random-walk-rate"}}};
static_assert(namesAreUnique(kNoiseNames));
constexpr EnumNames<allan::Estimator, 3> kEstimatorNames = {{{allan::Estimator::kOverlappingAllan, "oadev"},
                                                             {allan::Estimator::kAllan, "adev"},
                                                             {allan::Estimator::kOverlappingHadamard, "ohdev"}}};
static_assert(namesAreUnique(kEstimatorNames));

// "auto": no noise type given, the fit decides.
std::optional<allan::NoiseType> noiseFromName(const std::string& name) {
  if (name == "auto") return std::nullopt;
  if (const auto noise = fromName(kNoiseNames, name)) return noise;
  throw std::runtime_error("--noise '" + name + "' is not one of: auto, " + nameList(kNoiseNames));
}

const char* noiseName(allan::NoiseType n) {
  return nameOf(kNoiseNames, n).data();
}

allan::Estimator estimatorFromName(const std::string& name) {
  if (const auto estimator = fromName(kEstimatorNames, name)) return *estimator;
  throw std::runtime_error("--estimator '" + name + "' is not one of: " + nameList(kEstimatorNames));
}

bench::TauGrid tauGrid(const AllanArgs& args) {
  bench::TauGrid grid;
  grid.per_decade = args.per_decade;
  if (args.taus == "octave") grid.spacing = bench::TauSpacing::kOctave;
  if (args.taus == "decade") grid.spacing = bench::TauSpacing::kDecade;
  if (args.taus == "all") grid.spacing = bench::TauSpacing::kAll;
  if (args.taus == "octave" || args.taus == "decade" || args.taus == "all") return grid;
  grid.spacing = bench::TauSpacing::kList;
  std::stringstream list(args.taus);
  std::string item;
  while (std::getline(list, item, ',')) {
    std::size_t used = 0;
    double tau = 0.0;
    try {
      tau = std::stod(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != item.size()) {
      throw std::runtime_error("--taus '" + args.taus + "': '" + item +
                               "' is not a number (use octave, decade, all, or a comma-separated list of seconds)");
    }
    grid.list_s.push_back(tau);
  }
  return grid;
}

/// The rate unit: --units, else the column header; never a default (a deg/s file read as deg/h
/// gives a fit 3600x wrong without a word).
bench::RateUnit resolveUnits(const AllanArgs& args) {
  if (!args.units.empty()) return rateUnitFromName(args.units);
  const std::string header = args.binary ? "" : bench::readTextColumnHeader(args.input, args.column);
  if (const auto unit = bench::rateUnitFromHeader(header, args.increments)) return *unit;
  throw std::runtime_error(args.input + ": no rate unit: " +
                           (header.empty()
                                ? std::string("the file has no header")
                                : "column " + std::to_string(args.column) + " header '" + header + "' names none") +
                           "; give --units deg/h|deg/s|rad/s");
}

void warn(const std::string& line) {
  std::cerr << "nfbench allan: warning: " << line << '\n';
}

void run(const AllanArgs& args) {
  requireRange("--rate", args.rate_hz, 1e-6, 1e7);
  requireRange("--confidence", args.confidence, 0.01, 0.999);
  // A term the fit does not resolve gets a one-sided upper bound at the confidence, Φ⁻¹(c) σ above
  // its estimate; below 0.5 that lies under the estimate.
  if (args.fit) requireRange("--confidence (with --fit)", args.confidence, 0.501, 0.999);
  requireRange("--per-decade", args.per_decade, 1, 100);
  if (args.format != "csv" && args.format != "json") {
    throw std::runtime_error("--format '" + args.format + "' is not one of: csv, json");
  }
  if (!args.units.empty()) rateUnitFromName(args.units);
  if (args.despike) requireRange("--despike", *args.despike, 3.0, 1e6);
  bench::AllanCurveOptions options;
  options.estimator.estimator = estimatorFromName(args.estimator);
  options.estimator.confidence = args.confidence;
  options.estimator.noise = noiseFromName(args.noise);
  options.despike_k_sigma = args.despike;
  if (args.markov_tau_s) requireRange("--markov-tau", *args.markov_tau_s, 1e-6, 1e9);

  std::vector<double> rate =
      bench::readRateRecord({args.input, args.binary, args.column, args.increments}, args.rate_hz);
  const bench::RateUnit unit = resolveUnits(args);
  const std::string unit_name(bench::rateUnitName(unit));
  options.taus = tauGrid(args);

  bench::AllanCurve analysed;
  try {
    analysed = bench::allanCurve(rate, args.rate_hz, options);
  } catch (const std::invalid_argument& e) {
    if (options.taus.spacing != bench::TauSpacing::kList) throw;
    throw std::runtime_error(std::string("--taus: ") + e.what());
  }
  const std::vector<allan::Point>& curve = analysed.points;
  // A NaN must not reach the output with exit 0; warned only once the curve is known to be
  // finite, so that a refusal stays a single line.
  bench::requireFiniteCurve(analysed, args.input);
  if (const std::string w = bench::spikeWarning(analysed, args.input); !w.empty()) warn(w);

  std::optional<bench::AllanFit> fit;
  if (args.fit) {
    for (const allan::Point& p : curve) {
      if (!(p.deviation > 0.0)) {
        throw std::runtime_error(args.input + ": --fit: the Allan deviation is 0 at tau = " + numberText(p.tau) +
                                 " s (the rate values are constant): there is no noise to fit");
      }
    }
    allan::FitOptions terms;
    terms.gauss_markov = args.markov || args.markov_tau_s.has_value();
    terms.markov_tau_s = args.markov_tau_s;
    terms.confidence = args.confidence;
    if (options.estimator.estimator != allan::Estimator::kOverlappingAllan)
      throw std::runtime_error("--fit needs --estimator oadev (the fit's model is the Allan variance)");
    try {
      fit = bench::fitAllanCurve(curve, terms, analysed.num_samples);
    } catch (const std::invalid_argument& e) {
      throw std::runtime_error(args.input + ": --fit: " + e.what());
    }
    for (const std::string& w : fit->model.warnings) warn(w);
  }
  std::vector<bench::DatasheetTerm> terms;
  if (fit) {
    terms = bench::datasheetTerms(fit->model, unit);
    bench::requireFiniteTerms(terms, args.input);
  }
  const allan::SpikeReport& spikes = analysed.spikes;
  // The readings' SI factor of one input unit, as the terms (datasheetTerms).
  const double u = bench::radPerSecondPer(unit);

  if (args.format == "csv") {
    std::cout << "tau_s,adev,adev_lo,adev_hi,n,edf,noise,unit\n" << std::setprecision(17);
    for (const allan::Point& p : curve) {
      std::cout << p.tau << ',' << p.deviation << ',' << p.lo << ',' << p.hi << ',' << p.terms << ',' << p.edf << ','
                << noiseName(p.noise) << ',' << unit_name << '\n';
    }
    if (fit) {
      const allan::ModelFit& model = fit->model;
      // A second table after a blank line: scripts that want the curve stop at the blank line.
      // A term the data do not resolve has no value, only an upper bound in `hi`.
      std::cout << "\nterm,value,lo,hi,unit,status\n";
      for (const bench::DatasheetTerm& t : terms) {
        if (t.resolved) {
          std::cout << t.key << ',' << t.value << ',' << t.lo << ',' << t.hi << ',' << t.unit << ",resolved\n";
        } else {
          std::cout << t.key << ",,," << t.hi << ',' << t.unit << ",not-resolved\n";
        }
      }
      const auto reading = [&](const char* name, const std::optional<double>& v, double si_per_lab, const char* lab) {
        if (v) std::cout << name << ',' << *v / si_per_lab << ",,," << lab << ",graphical\n";
      };
      const allan::Readings& readings = fit->readings;
      reading("ieee_arw_at_1s", readings.arw_at_1s, units::kDegPerRootHour / u, "deg/sqrt(h)");
      reading("ieee_rrw_at_3s", readings.rrw_at_3s, units::kDegPerHourPerRootHour / u, "deg/h/sqrt(h)");
      reading("ieee_bias_instability", readings.bias_instability, units::kDegPerHour / u, "deg/h");
      std::cout << "fit_tau_min," << model.tau_lo << ",,,s,range\n";
      std::cout << "fit_tau_max," << model.tau_hi << ",,,s,range\n";
      std::cout << "reduced_chi_square," << model.reduced_chi_square << ",,," << model.misfit_threshold << ",1,"
                << (model.misfit ? bench::kMisfitText : "ok") << '\n';
      std::cout << "interval_scale," << model.interval_scale << ",,,1,birge\n";
      std::cout << "model_error," << model.model_error << ",,,1,relative\n";
      std::cout << "spikes," << spikes.count << ",,," << spikes.threshold << ',' << unit_name << ','
                << (analysed.spikes_replaced ? "replaced" : "counted") << '\n';
    }
    return;
  }
  nlohmann::json doc;
  doc["units"] = unit_name;
  doc["estimator"] = args.estimator;
  doc["confidence"] = args.confidence;
  doc["spikes"] = {{"count", spikes.count},
                   {"threshold", spikes.threshold},
                   {"k_sigma", analysed.spike_k_sigma},
                   {"replaced", analysed.spikes_replaced},
                   {"unit", unit_name}};
  for (const allan::Point& p : curve) {
    doc["curve"].push_back({{"tau_s", p.tau},
                            {"adev", p.deviation},
                            {"adev_lo", p.lo},
                            {"adev_hi", p.hi},
                            {"n", p.terms},
                            {"edf", p.edf},
                            {"noise", noiseName(p.noise)}});
  }
  if (fit) {
    const allan::ModelFit& model = fit->model;
    for (const bench::DatasheetTerm& t : terms) {
      if (t.resolved) {
        doc["fit"][t.key] = {{"value", t.value}, {"lo", t.lo}, {"hi", t.hi}, {"unit", t.unit}, {"resolved", true}};
      } else {
        nlohmann::json bound = nullptr;
        if (std::isfinite(t.hi)) bound = t.hi;
        doc["fit"][t.key] = {
            {"upper_bound", bound}, {"upper_bound_confidence", args.confidence}, {"unit", t.unit}, {"resolved", false}};
      }
    }
    doc["fit_chi_square"] = model.fit.chi_square;
    doc["fit_dof"] = model.fit.dof;
    doc["fit_reduced_chi_square"] =
        std::isfinite(model.reduced_chi_square) ? nlohmann::json(model.reduced_chi_square) : nlohmann::json(nullptr);
    doc["fit_misfit_threshold"] =
        std::isfinite(model.misfit_threshold) ? nlohmann::json(model.misfit_threshold) : nlohmann::json(nullptr);
    doc["fit_misfit"] = model.misfit;
    doc["fit_interval_scale"] = model.interval_scale;
    doc["fit_model_error"] = model.model_error;
    doc["fit_demoted"] = model.demoted;
    doc["fit_value_outside_interval"] = model.value_outside_interval;
    doc["fit_markov_not_ruled_out"] = model.markov_not_ruled_out;
    doc["fit_zero_bound"] = model.zero_bound;
    doc["fit_tau_range_s"] = {model.tau_lo, model.tau_hi};
    doc["fit_record_too_short"] = model.record_too_short;
    doc["warnings"] = model.warnings;
    const allan::Readings& readings = fit->readings;
    if (readings.arw_at_1s) doc["ieee"]["arw_at_1s_deg_rt_h"] = *readings.arw_at_1s * u / units::kDegPerRootHour;
    if (readings.rrw_at_3s)
      doc["ieee"]["rrw_at_3s_deg_h_rt_h"] = *readings.rrw_at_3s * u / units::kDegPerHourPerRootHour;
    if (readings.bias_instability)
      doc["ieee"]["bias_instability_deg_h"] = *readings.bias_instability * u / units::kDegPerHour;
    doc["ieee"]["tau_min_s"] = readings.tau_min;
  }
  std::cout << doc.dump(2) << '\n';
}

}  // namespace

void addAllanCommand(CLI::App& app) {
  auto args = std::make_shared<AllanArgs>();
  CLI::App* cmd = app.add_subcommand("allan", "Allan deviation of rate data with confidence bounds and noise-term fit");
  cmd->add_option("--input", args->input, "rate samples: text/CSV column, or raw little-endian float64 with --binary")
      ->required();
  cmd->add_option("--rate", args->rate_hz, "sample rate [Hz]")->required();
  cmd->add_option("--column", args->column, "1-based column of a text file (default 1)");
  cmd->add_flag("--binary", args->binary, "input is raw little-endian float64");
  cmd->add_flag("--increments", args->increments,
                "values are angle increments per sample (e.g. dtheta_x_rad of an nfbench IMU file, with --units "
                "rad/s); they are divided by the sample interval");
  cmd->add_option("--taus", args->taus,
                  "octave (2^k samples), decade (--per-decade per decade), all, or a comma-separated list of seconds");
  cmd->add_option("--per-decade", args->per_decade, "cluster times per decade for --taus decade (default 10)");
  cmd->add_option("--estimator", args->estimator, "oadev (default), adev, ohdev (overlapping Hadamard)");
  cmd->add_option("--noise", args->noise,
                  "noise type for the confidence intervals: auto (identified per tau), white-phase, flicker-phase, "
                  "white-rate, flicker-rate, random-walk-rate");
  cmd->add_option("--confidence", args->confidence,
                  "two-sided confidence of the bounds (default 0.683; 0.95 for 95 %); with --fit a term not "
                  "resolved gets a one-sided upper bound at this confidence");
  cmd->add_flag("--fit", args->fit,
                "fit quantization, ARW, bias instability, RRW, rate ramp and a Gauss-Markov term: the terms the data "
                "support, by generalized least squares with the covariance of the estimates, on a tau range chosen "
                "from the data, with the reduced chi-square and a misfit verdict (" +
                    bench::docRef("docs/allan.md") + ")");
  cmd->add_flag("--markov", args->markov,
                "with --fit: require a first-order Gauss-Markov term (tau searched) in every candidate model; "
                "without it the term is still a candidate");
  cmd->add_option("--markov-tau", args->markov_tau_s,
                  "with --fit: require a Gauss-Markov term with this correlation time [s]");
  cmd->add_option("--units", args->units,
                  "rate unit of the input: deg/h, deg/s, rad/s; required unless the column header names it "
                  "(rate_deg_h, gyro [deg/s], dtheta_x_rad with --increments)");
  cmd->add_option("--despike", args->despike,
                  "replace samples beyond K robust sigma (1.4826 MAD about 64-sample block medians) by their "
                  "block median; the count is reported (without it they are counted at 10 sigma and warned)");
  cmd->add_option("--format", args->format, "csv|json");
  cmd->callback([args] { run(*args); });
}

}  // namespace nf::app
