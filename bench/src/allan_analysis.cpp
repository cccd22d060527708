#include "nf/bench/allan_analysis.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstddef>
#include <iterator>
#include <sstream>
#include <stdexcept>
#include <utility>

#include <fmt/format.h>

#include "nf/bench/rate_file.h"
#include "nf/core/units.h"

namespace nf::bench {
namespace {

std::string shortNumber(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

void requireFinite(double v, const std::string& input, const std::string& what, const std::string& why) {
  if (!std::isfinite(v)) throw std::runtime_error(input + ": " + what + " is not finite (" + why + ")");
}

}  // namespace

// RateUnit's values are the positions of units::kRateUnits: one table of names and factors.
static_assert(std::size(units::kRateUnits) == 3 && units::kRateUnits[0].name == "deg/h" &&
              units::kRateUnits[1].name == "deg/s" && units::kRateUnits[2].name == "rad/s");

std::string_view rateUnitName(RateUnit unit) {
  return units::kRateUnits[static_cast<std::size_t>(unit)].name;
}

std::optional<RateUnit> rateUnitFromName(std::string_view name) {
  for (std::size_t i = 0; i < std::size(units::kRateUnits); ++i)
    if (units::kRateUnits[i].name == name) return static_cast<RateUnit>(i);
  return std::nullopt;
}

double radPerSecondPer(RateUnit unit) {
  return units::kRateUnits[static_cast<std::size_t>(unit)].rad_s;
}

double degPerHourPer(RateUnit unit) {
  return radPerSecondPer(unit) / units::kDegPerHour;
}

std::vector<double> readRateRecord(const RateRecordSource& source, double sample_rate_hz) {
  std::vector<double> rate =
      source.binary ? readBinaryFloat64(source.path) : readTextColumn(source.path, {source.column});
  if (source.increments) {
    for (double& v : rate) v *= sample_rate_hz;  // angle per sample -> mean rate over the sample
  }
  requireSamples(source.path, rate.size(), kAllanMinSamples,
                 "an Allan deviation with " + std::to_string(kAllanMinClusters) + " clusters at the smallest tau");
  return rate;
}

std::optional<RateUnit> rateUnitFromHeader(std::string h, bool increments) {
  for (char& c : h) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  for (char& c : h)
    if (c == '/' || c == '[' || c == ']' || c == '(' || c == ')' || c == ' ' || c == '-') c = '_';
  while (!h.empty() && h.back() == '_') h.pop_back();
  auto ends = [&](const std::string& suffix) {
    return h.size() >= suffix.size() && h.compare(h.size() - suffix.size(), suffix.size(), suffix) == 0 &&
           (h.size() == suffix.size() || h[h.size() - suffix.size() - 1] == '_');
  };
  if (increments) {
    if (ends("rad")) return RateUnit::kRadPerSecond;
    if (ends("deg")) return RateUnit::kDegPerSecond;
    return std::nullopt;
  }
  if (ends("deg_h") || ends("dph")) return RateUnit::kDegPerHour;
  if (ends("deg_s") || ends("dps")) return RateUnit::kDegPerSecond;
  if (ends("rad_s")) return RateUnit::kRadPerSecond;
  return std::nullopt;
}

std::vector<std::int64_t> clusterSizes(const TauGrid& grid, double sample_rate_hz, std::int64_t num_samples) {
  switch (grid.spacing) {
    case TauSpacing::kOctave:
      return est::allan::octaveClusterSizes(num_samples, kAllanMinClusters);
    case TauSpacing::kDecade:
      return est::allan::perDecadeClusterSizes(num_samples, grid.per_decade, kAllanMinClusters);
    case TauSpacing::kAll:
      return est::allan::allClusterSizes(num_samples, kAllanMinClusters);
    case TauSpacing::kList:
      break;
  }
  return est::allan::clusterSizesForTaus(grid.list_s, sample_rate_hz, num_samples, kAllanMinClusters);
}

AllanCurve allanCurve(std::vector<double>& rate, double sample_rate_hz, const AllanCurveOptions& options) {
  AllanCurve out;
  // Always counted (at the despiking K, else kSpikeWarnSigma), replaced only on request.
  out.spike_k_sigma = options.despike_k_sigma.value_or(kSpikeWarnSigma);
  out.spikes_replaced = options.despike_k_sigma.has_value();
  out.spikes = est::allan::findSpikes(rate, out.spike_k_sigma, out.spikes_replaced);
  out.num_samples = static_cast<std::int64_t>(rate.size());
  out.points = est::allan::deviation(rate, sample_rate_hz, clusterSizes(options.taus, sample_rate_hz, out.num_samples),
                                     options.estimator);
  return out;
}

void requireFiniteCurve(const AllanCurve& curve, const std::string& input) {
  for (const est::allan::Point& p : curve.points) {
    const std::string at = "the Allan deviation at tau = " + shortNumber(p.tau) + " s";
    const std::string why = "the values are too large for its sums; give them in smaller units";
    requireFinite(p.deviation, input, at, why);
    requireFinite(p.lo, input, "the lower bound of " + at, why);
    requireFinite(p.hi, input, "the upper bound of " + at, why);
  }
}

std::string spikeWarning(const AllanCurve& curve, const std::string& input) {
  if (curve.spikes.count == 0) return "";
  const std::string k = shortNumber(curve.spike_k_sigma);
  const std::string head = input + ": " + std::to_string(curve.spikes.count) + " samples beyond " + k + " robust sigma";
  if (curve.spikes_replaced) return head + " replaced by their block median";
  return head + " (spikes; they inflate the ARW); --despike " + k + " replaces them";
}

AllanFit fitAllanCurve(const std::vector<est::allan::Point>& points, const est::allan::FitOptions& terms,
                       std::int64_t num_samples) {
  est::allan::ModelFitOptions options;
  options.terms = terms;
  options.num_samples = num_samples;
  AllanFit out;
  out.model = est::allan::fitNoiseModel(points, options);
  out.readings = est::allan::graphicalReadings(points);
  return out;
}

std::string unfittableCurveText(std::size_t points) {
  return "No noise terms can be read from this curve: it has too few averaging times (" + std::to_string(points) +
         " points). A longer record gives a fit.";
}

std::vector<std::string> allanFitNotes(const est::allan::ModelFit& model) {
  std::vector<std::string> notes;
  if (model.first > 0) {
    notes.push_back(
        fmt::format("The {} shortest averaging time{} left out of the fit: the curve does not fall there "
                    "as white noise does (a filtered output, or a vibration).",
                    model.first, model.first == 1 ? " is" : "s are"));
  }
  if (model.misfit) {
    notes.emplace_back(
        "The noise model does not follow this curve within its error bars: the ranges of the terms are "
        "widened to cover the difference.");
  }
  auto label_of = [&](const std::string& key) {
    for (const DatasheetTerm& t : datasheetTerms(model, RateUnit::kDegPerHour)) {
      if (key == t.key) return std::string(t.label);
    }
    return key;
  };
  for (const std::string& key : model.demoted)
    notes.push_back("This curve cannot tell the " + label_of(key) + ": only an upper limit is given.");
  // The partner each term's interval allows for (allan_model.cpp): B's is K, the others' B. Terms
  // with the same partner share one line (σ_GM and τ_m of one bump).
  std::vector<std::pair<std::string, std::vector<std::string>>> outside;  // what the curve cannot tell, labels
  for (const std::string& key : model.value_outside_interval) {
    const std::string cannot_tell = key == "bias_instability" ? "the floor from the rate random walk's rise"
                                    : key == "rrw"            ? "the rise from the bias instability's floor"
                                                              : "a Gauss-Markov bump from the bias instability's floor";
    auto it = std::find_if(outside.begin(), outside.end(), [&](const auto& o) { return o.first == cannot_tell; });
    if (it == outside.end()) it = outside.insert(outside.end(), {cannot_tell, {}});
    it->second.push_back(label_of(key));
  }
  for (const auto& [cannot_tell, labels] : outside) {
    const bool one = labels.size() == 1;
    std::string which = labels.front();
    for (std::size_t i = 1; i < labels.size(); ++i) which += (i + 1 == labels.size() ? " and " : ", ") + labels[i];
    notes.push_back("The " + which + " of the drawn model " +
                    (one ? "lies outside its range" : "lie outside their ranges") + ": this curve cannot tell " +
                    cannot_tell + ", and the " + (one ? "range allows" : "ranges allow") + " for both.");
  }
  if (model.markov_not_ruled_out) {
    notes.emplace_back(
        "A Gauss-Markov bump may hide between the floor and the rise: the fit leaves it out, but the ranges of "
        "the bias instability, the rate random walk and the Gauss-Markov σ allow for it.");
  }
  for (const std::string& key : model.zero_bound)
    notes.push_back("The " + label_of(key) +
                    " has an upper limit of 0: the curve lies lower than even none of it makes likely. That does "
                    "not show there is none, only that this record cannot see it.");
  if (model.record_too_short) {
    // One line under the terms at 1024 px: the line's height is the first of the splitter's room.
    notes.push_back(
        fmt::format("The record is too short to show the rate random walk (the curve still falls at "
                    "{:g} s): only an upper limit is given.",
                    model.tau_hi));
  }
  return notes;
}

const char* termStatusText(const DatasheetTerm& term) {
  if (term.record_too_short) return "record too short";
  if (!term.resolved) return "not resolved";
  return "";
}

std::vector<DatasheetTerm> datasheetTerms(const est::allan::ModelFit& model, RateUnit unit) {
  // Terms carry the curve's rate unit u: N in u·√s, B in u, K in u/√s, R in u/s, Q in u·s.
  const double u = radPerSecondPer(unit);
  const est::allan::NoiseFit& f = model.fit;
  struct Row {
    const char* key;
    const char* label;
    const est::allan::Term* term;
    double si_per_unit;
    const char* unit;
    const char* shown_unit;
    double shown_per_unit;
  };
  const Row rows[] = {
      {"quantization", "quantization Q", &f.quantization, units::kRadPerDeg / u, "deg", "arcsec",
       units::kSecondsPerHour},
      {"arw", "angle random walk N", &f.white_rate, units::kDegPerRootHour / u, "deg/sqrt(h)", "deg/√h", 1.0},
      {"bias_instability", "bias instability B", &f.bias_instability, units::kDegPerHour / u, "deg/h", "deg/h", 1.0},
      {"rrw", "rate random walk K", &f.rate_random_walk, units::kDegPerHourPerRootHour / u, "deg/h/sqrt(h)", "deg/h/√h",
       1.0},
      {"rate_ramp", "rate ramp R", &f.rate_ramp, units::kDegPerHour / units::kSecondsPerHour / u, "deg/h/h", "deg/h²",
       1.0},
      {"markov_sigma", "Gauss-Markov σ", &f.markov_sigma, units::kDegPerHour / u, "deg/h", "deg/h", 1.0},
      {"markov_tau", "Gauss-Markov τ", &f.markov_tau, 1.0, "s", "s", 1.0},
  };
  std::vector<DatasheetTerm> out;
  for (const Row& r : rows) {
    if (!r.term->fitted) continue;
    DatasheetTerm t{r.key, r.label, r.unit, r.shown_unit, r.shown_per_unit};
    t.value = r.term->value / r.si_per_unit;
    t.lo = r.term->lo / r.si_per_unit;
    t.hi = r.term->hi / r.si_per_unit;
    t.resolved = r.term->resolved;
    t.record_too_short = r.term == &f.rate_random_walk && model.record_too_short;
    out.push_back(t);
  }
  return out;
}

void requireFiniteTerms(const std::vector<DatasheetTerm>& terms, const std::string& input) {
  for (const DatasheetTerm& t : terms) {
    // hi is +inf by design for a term the data do not bound from above; value and lo never are.
    const std::string why = "the Allan curve is beyond the fit's numerical range";
    requireFinite(t.value, input, std::string("--fit: ") + t.key, why);
    requireFinite(t.lo, input, std::string("--fit: the lower bound of ") + t.key, why);
    if (std::isnan(t.hi)) requireFinite(t.hi, input, std::string("--fit: the upper bound of ") + t.key, why);
  }
}

bool measuredGyroTerms(const AllanFit& fit, RateUnit unit, MeasuredGyroTerms& terms, std::string& why) {
  terms = {};
  for (const DatasheetTerm& t : datasheetTerms(fit.model, unit)) {
    const double v = t.resolved && !t.record_too_short ? t.value : 0.0;
    const std::string key = t.key;
    if (key == "arw") terms.arw_deg_rt_h = v;
    if (key == "rrw") terms.rrw_deg_h_rt_h = v;
    if (key == "markov_sigma") terms.markov_sigma_deg_h = v;
    if (key == "markov_tau") terms.markov_tau_s = v;
    if (key == "bias_instability") terms.bias_instability_deg_h = v;
  }
  terms.curve_minimum_tau_s = fit.readings.tau_min;
  if (!(terms.arw_deg_rt_h > 0.0)) {
    why = "the Allan fit has no resolved angle random walk, which a design needs";
    return false;
  }
  return true;
}

}  // namespace nf::bench
