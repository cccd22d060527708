// nfbench allan: overlapping Allan deviation of rate data with confidence bounds (docs/theory.md
// §12), and optionally the noise-term fit with the IEEE-952 graphical readings.
#include <cctype>
#include <cmath>
#include <iomanip>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>

#include <nlohmann/json.hpp>

#include "cli_common.h"
#include "commands.h"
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

constexpr int kMinClusters = 9;
/// Spikes are counted beyond this many robust σ without --despike: a Gaussian sample lies beyond
/// 10σ with probability 1.5e-23, so a count is never noise.
constexpr double kSpikeWarnSigma = 10.0;

std::string fmtShort(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

double rateUnitInRadPerSecond(const std::string& units) {
  if (const std::optional<double> rad_s = units::rateUnitToSi(units)) return *rad_s;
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

std::vector<std::int64_t> clusterSizes(const AllanArgs& args, std::int64_t n) {
  if (args.taus == "octave") return allan::octaveClusterSizes(n, kMinClusters);
  if (args.taus == "decade") return allan::perDecadeClusterSizes(n, args.per_decade, kMinClusters);
  if (args.taus == "all") return allan::allClusterSizes(n, kMinClusters);
  std::vector<double> taus;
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
    taus.push_back(tau);
  }
  try {
    return allan::clusterSizesForTaus(taus, args.rate_hz, n, kMinClusters);
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error(std::string("--taus: ") + e.what());
  }
}

// One fitted term in lab units: name, the SI factor of one lab unit, and the lab unit.
struct LabTerm {
  const char* name;
  const allan::Term* term;
  double si_per_lab;
  const char* unit;
};

/// A rate unit named in a column header: "rate_deg_h", "gyro_x [deg/s]", "wz_rad_s"; with
/// --increments an angle per sample: "dtheta_x_rad", "dangle_deg" (the rate is then per second).
std::string unitFromHeader(std::string h, bool increments) {
  for (char& c : h) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  for (char& c : h)
    if (c == '/' || c == '[' || c == ']' || c == '(' || c == ')' || c == ' ' || c == '-') c = '_';
  while (!h.empty() && h.back() == '_') h.pop_back();
  auto ends = [&](const std::string& suffix) {
    return h.size() >= suffix.size() && h.compare(h.size() - suffix.size(), suffix.size(), suffix) == 0 &&
           (h.size() == suffix.size() || h[h.size() - suffix.size() - 1] == '_');
  };
  if (increments) {
    if (ends("rad")) return "rad/s";
    if (ends("deg")) return "deg/s";
    return "";
  }
  if (ends("deg_h") || ends("dph")) return "deg/h";
  if (ends("deg_s") || ends("dps")) return "deg/s";
  if (ends("rad_s")) return "rad/s";
  return "";
}

/// The rate unit: --units, else the column header; never a default (a deg/s file read as deg/h
/// gives a fit 3600x wrong without a word).
std::string resolveUnits(const AllanArgs& args) {
  if (!args.units.empty()) return args.units;
  const std::string header = args.binary ? "" : bench::readTextColumnHeader(args.input, args.column);
  const std::string unit = unitFromHeader(header, args.increments);
  if (!unit.empty()) return unit;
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
  requireRange("--per-decade", args.per_decade, 1, 100);
  if (args.format != "csv" && args.format != "json") {
    throw std::runtime_error("--format '" + args.format + "' is not one of: csv, json");
  }
  if (!args.units.empty()) rateUnitInRadPerSecond(args.units);
  if (args.despike) requireRange("--despike", *args.despike, 3.0, 1e6);
  allan::Options options;
  options.estimator = estimatorFromName(args.estimator);
  options.confidence = args.confidence;
  options.noise = noiseFromName(args.noise);
  if (args.markov_tau_s) requireRange("--markov-tau", *args.markov_tau_s, 1e-6, 1e9);

  std::vector<double> rate =
      args.binary ? bench::readBinaryFloat64(args.input) : bench::readTextColumn(args.input, {args.column});
  if (args.increments) {
    for (double& v : rate) v *= args.rate_hz;  // angle per sample -> mean rate over the sample
  }
  // The smallest τ needs kMinClusters clusters of one sample (plus the second difference).
  bench::requireSamples(args.input, rate.size(), 2 * kMinClusters,
                        "an Allan deviation with " + std::to_string(kMinClusters) + " clusters at the smallest tau");
  const std::string unit_name = resolveUnits(args);
  const double unit_si = rateUnitInRadPerSecond(unit_name);

  // Spikes: always counted (at the --despike K, else kSpikeWarnSigma), replaced only on request.
  const double spike_k = args.despike.value_or(kSpikeWarnSigma);
  const allan::SpikeReport spikes = allan::findSpikes(rate, spike_k, args.despike.has_value());

  const std::vector<std::int64_t> sizes = clusterSizes(args, static_cast<std::int64_t>(rate.size()));
  const std::vector<allan::Point> curve = allan::deviation(rate, args.rate_hz, sizes, options);
  for (const allan::Point& p : curve) {
    // Values near the double's limit overflow the cluster sums (1e308 gives NaN); a NaN must not
    // reach the output with exit 0.
    const std::string at = "the Allan deviation at tau = " + numberText(p.tau) + " s";
    const std::string why = "the values are too large for its sums; give them in smaller units";
    requireFiniteResult(p.deviation, args.input, at, why);
    requireFiniteResult(p.lo, args.input, "the lower bound of " + at, why);
    requireFiniteResult(p.hi, args.input, "the upper bound of " + at, why);
  }
  // Warned only once the curve is known to be finite: a refusal stays a single line.
  if (spikes.count > 0 && !args.despike)
    warn(args.input + ": " + std::to_string(spikes.count) + " samples beyond " + fmtShort(spike_k) +
         " robust sigma (spikes; they inflate the ARW); --despike " + fmtShort(spike_k) + " replaces them");
  if (spikes.count > 0 && args.despike)
    warn(args.input + ": " + std::to_string(spikes.count) + " samples beyond " + fmtShort(spike_k) +
         " robust sigma replaced by their block median");

  std::optional<allan::ModelFit> model;
  allan::Readings readings;
  if (args.fit) {
    for (const allan::Point& p : curve) {
      if (!(p.deviation > 0.0)) {
        throw std::runtime_error(args.input + ": --fit: the Allan deviation is 0 at tau = " + numberText(p.tau) +
                                 " s (the rate values are constant): there is no noise to fit");
      }
    }
    allan::ModelFitOptions fit_options;
    fit_options.terms.gauss_markov = args.markov || args.markov_tau_s.has_value();
    fit_options.terms.markov_tau_s = args.markov_tau_s;
    fit_options.terms.confidence = args.confidence;
    fit_options.num_samples = static_cast<std::int64_t>(rate.size());
    if (options.estimator != allan::Estimator::kOverlappingAllan)
      throw std::runtime_error("--fit needs --estimator oadev (the fit's model is the Allan variance)");
    try {
      model = allan::fitNoiseModel(curve, fit_options);
      readings = allan::graphicalReadings(curve);
    } catch (const std::invalid_argument& e) {
      throw std::runtime_error(args.input + ": --fit: " + e.what());
    }
    for (const std::string& w : model->warnings) warn(w);
  }
  // Terms carry the input's rate unit u: N in u·√s, B in u, K in u/√s, R in u/s, Q in u·s.
  const double u = unit_si;
  std::vector<LabTerm> terms;
  if (model) {
    const allan::NoiseFit& f = model->fit;
    terms = {{"quantization", &f.quantization, units::kRadPerDeg / u, "deg"},
             {"arw", &f.white_rate, units::kDegPerRootHour / u, "deg/sqrt(h)"},
             {"bias_instability", &f.bias_instability, units::kDegPerHour / u, "deg/h"},
             {"rrw", &f.rate_random_walk, units::kDegPerHourPerRootHour / u, "deg/h/sqrt(h)"},
             {"rate_ramp", &f.rate_ramp, units::kDegPerHour / units::kSecondsPerHour / u, "deg/h/h"},
             {"markov_sigma", &f.markov_sigma, units::kDegPerHour / u, "deg/h"},
             {"markov_tau", &f.markov_tau, 1.0, "s"}};
    for (const LabTerm& t : terms) {
      if (!t.term->fitted) continue;
      // hi is +inf by design for a term the data do not bound from above; value and lo never are.
      const std::string why = "the Allan curve is beyond the fit's numerical range";
      requireFiniteResult(t.term->value, args.input, std::string("--fit: ") + t.name, why);
      requireFiniteResult(t.term->lo, args.input, std::string("--fit: the lower bound of ") + t.name, why);
      if (std::isnan(t.term->hi)) {
        requireFiniteResult(t.term->hi, args.input, std::string("--fit: the upper bound of ") + t.name, why);
      }
    }
  }

  if (args.format == "csv") {
    std::cout << "tau_s,adev,adev_lo,adev_hi,n,edf,noise,unit\n" << std::setprecision(17);
    for (const allan::Point& p : curve) {
      std::cout << p.tau << ',' << p.deviation << ',' << p.lo << ',' << p.hi << ',' << p.terms << ',' << p.edf << ','
                << noiseName(p.noise) << ',' << unit_name << '\n';
    }
    if (model) {
      // A second table after a blank line: scripts that want the curve stop at the blank line.
      // A term the data do not resolve has no value, only an upper bound in `hi`.
      std::cout << "\nterm,value,lo,hi,unit,status\n";
      for (const LabTerm& t : terms) {
        if (!t.term->fitted) continue;
        if (t.term->resolved) {
          std::cout << t.name << ',' << t.term->value / t.si_per_lab << ',' << t.term->lo / t.si_per_lab << ','
                    << t.term->hi / t.si_per_lab << ',' << t.unit << ",resolved\n";
        } else {
          std::cout << t.name << ",,," << t.term->hi / t.si_per_lab << ',' << t.unit << ",not-resolved\n";
        }
      }
      const auto reading = [&](const char* name, const std::optional<double>& v, double si_per_lab, const char* unit) {
        if (v) std::cout << name << ',' << *v / si_per_lab << ",,," << unit << ",graphical\n";
      };
      reading("ieee_arw_at_1s", readings.arw_at_1s, units::kDegPerRootHour / u, "deg/sqrt(h)");
      reading("ieee_rrw_at_3s", readings.rrw_at_3s, units::kDegPerHourPerRootHour / u, "deg/h/sqrt(h)");
      reading("ieee_bias_instability", readings.bias_instability, units::kDegPerHour / u, "deg/h");
      std::cout << "fit_tau_min," << model->tau_lo << ",,,s,range\n";
      std::cout << "fit_tau_max," << model->tau_hi << ",,,s,range\n";
      std::cout << "reduced_chi_square," << model->reduced_chi_square << ",,," << model->misfit_threshold << ",1,"
                << (model->misfit ? "misfit" : "ok") << '\n';
      std::cout << "interval_scale," << model->interval_scale << ",,,1,birge\n";
      std::cout << "model_error," << model->model_error << ",,,1,relative\n";
      std::cout << "spikes," << spikes.count << ",,," << spikes.threshold << ',' << unit_name << ','
                << (args.despike ? "replaced" : "counted") << '\n';
    }
    return;
  }
  nlohmann::json doc;
  doc["units"] = unit_name;
  doc["estimator"] = args.estimator;
  doc["confidence"] = args.confidence;
  doc["spikes"] = {{"count", spikes.count},
                   {"threshold", spikes.threshold},
                   {"k_sigma", spike_k},
                   {"replaced", args.despike.has_value()},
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
  if (model) {
    for (const LabTerm& t : terms) {
      if (!t.term->fitted) continue;
      if (t.term->resolved) {
        doc["fit"][t.name] = {{"value", t.term->value / t.si_per_lab},
                              {"lo", t.term->lo / t.si_per_lab},
                              {"hi", t.term->hi / t.si_per_lab},
                              {"unit", t.unit},
                              {"resolved", true}};
      } else {
        nlohmann::json bound = nullptr;
        if (std::isfinite(t.term->hi)) bound = t.term->hi / t.si_per_lab;
        doc["fit"][t.name] = {{"upper_bound", bound}, {"unit", t.unit}, {"resolved", false}};
      }
    }
    doc["fit_chi_square"] = model->fit.chi_square;
    doc["fit_dof"] = model->fit.dof;
    doc["fit_reduced_chi_square"] =
        std::isfinite(model->reduced_chi_square) ? nlohmann::json(model->reduced_chi_square) : nlohmann::json(nullptr);
    doc["fit_misfit_threshold"] =
        std::isfinite(model->misfit_threshold) ? nlohmann::json(model->misfit_threshold) : nlohmann::json(nullptr);
    doc["fit_misfit"] = model->misfit;
    doc["fit_interval_scale"] = model->interval_scale;
    doc["fit_model_error"] = model->model_error;
    doc["fit_demoted"] = model->demoted;
    doc["fit_tau_range_s"] = {model->tau_lo, model->tau_hi};
    doc["fit_record_too_short"] = model->record_too_short;
    doc["warnings"] = model->warnings;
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
                  "two-sided confidence of the bounds (default 0.683; 0.95 for 95 %)");
  cmd->add_flag("--fit", args->fit,
                "fit quantization, ARW, bias instability, RRW, rate ramp and a Gauss-Markov term: the terms the data "
                "support, by generalized least squares with the covariance of the estimates, on a tau range chosen "
                "from the data, with the reduced chi-square and a misfit verdict (docs/allan.md)");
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
