#pragma once
// The Allan analysis of a rate record, written once for `nfbench allan` and the Allan tab: the
// record read and its unit, the spikes, the curve, the noise-term fit with the IEEE-952 readings,
// the terms in datasheet units, and the words for a term the data do not resolve, a misfit or a
// curve with no fit. The CLI and the panel keep only their input and output (docs/allan.md).
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "nf/bench/campaign_design.h"
#include "nf/estimation/allan.h"
#include "nf/estimation/allan_fit.h"

namespace nf::bench {

/// The smallest τ needs this many clusters of one sample, so a record needs twice as many samples
/// (the second difference).
constexpr int kAllanMinClusters = 9;
constexpr std::size_t kAllanMinSamples = 2 * kAllanMinClusters;
/// Spikes are counted beyond this many robust σ when no despiking K is given: a Gaussian sample
/// lies beyond 10σ with probability 1.5e-23, so a count is never noise.
constexpr double kSpikeWarnSigma = 10.0;

/// The unit a rate record is in, in the order of units::kRateUnits (whose names it has); the terms
/// carry it (N in unit·√s, ...).
enum class RateUnit { kDegPerHour, kDegPerSecond, kRadPerSecond };
/// "deg/h", "deg/s", "rad/s".
std::string_view rateUnitName(RateUnit unit);
/// The unit `name` names (a units::kRateUnits name), or none.
std::optional<RateUnit> rateUnitFromName(std::string_view name);
/// One `unit` in rad/s.
double radPerSecondPer(RateUnit unit);
/// The factor from `unit` to deg/h, the unit of the stored east-gyro curves and the Allan tab.
double degPerHourPer(RateUnit unit);

/// Where a rate record is: one column of a text/CSV file or raw float64 (rate_file.h).
struct RateRecordSource {
  std::string path;
  bool binary = false;
  int column = 1;           ///< 1-based, text files only
  bool increments = false;  ///< values are angle increments per sample: times the rate gives the rate
};

/// The samples of a record (times sample_rate_hz with `increments`), refused with a RateFileError
/// naming the file when it has fewer than kAllanMinSamples.
std::vector<double> readRateRecord(const RateRecordSource& source, double sample_rate_hz);

/// The rate unit a column header names: "rate_deg_h", "gyro_x [deg/s]", "wz_rad_s"; with
/// increments an angle per sample: "dtheta_x_rad", "dangle_deg" (the rate is then per second).
std::optional<RateUnit> rateUnitFromHeader(std::string header, bool increments);

/// The cluster times of the curve.
enum class TauSpacing { kOctave, kDecade, kAll, kList };
struct TauGrid {
  TauSpacing spacing = TauSpacing::kDecade;
  int per_decade = 10;         ///< kDecade
  std::vector<double> list_s;  ///< kList: τ [s], to the nearest cluster size
};
/// Throws std::invalid_argument naming a listed τ the record cannot give.
std::vector<std::int64_t> clusterSizes(const TauGrid& grid, double sample_rate_hz, std::int64_t num_samples);

struct AllanCurveOptions {
  TauGrid taus;
  est::allan::Options estimator;  ///< estimator, confidence, noise type (auto: identified per τ)
  /// Replace samples beyond this many robust σ by their block median; without it they are only
  /// counted, at kSpikeWarnSigma.
  std::optional<double> despike_k_sigma;
};

struct AllanCurve {
  std::vector<est::allan::Point> points;
  est::allan::SpikeReport spikes;
  double spike_k_sigma = kSpikeWarnSigma;  ///< the K the spikes were counted at
  bool spikes_replaced = false;
  std::int64_t num_samples = 0;
};

/// Spikes (counted, replaced on request: `rate` is changed then), then the curve of `rate`.
AllanCurve allanCurve(std::vector<double>& rate, double sample_rate_hz, const AllanCurveOptions& options);
/// Throws "<input>: the Allan deviation at tau = T s is not finite (...)" for the first point whose
/// deviation or bounds are not finite (values near the double's limit overflow the cluster sums).
void requireFiniteCurve(const AllanCurve& curve, const std::string& input);
/// The warning line for counted or replaced spikes, "" when there are none.
std::string spikeWarning(const AllanCurve& curve, const std::string& input);

/// The noise-term fit of a curve and the graphical readings beside it.
struct AllanFit {
  est::allan::ModelFit model;
  est::allan::Readings readings;
};
/// fitNoiseModel and graphicalReadings on `points`; num_samples 0: inferred from the points. Throws
/// the fit's std::invalid_argument when the curve cannot be fitted (unfittableCurveText has the
/// operator's words for it).
AllanFit fitAllanCurve(const std::vector<est::allan::Point>& points, const est::allan::FitOptions& terms,
                       std::int64_t num_samples = 0);

/// The operator's words for a curve that gives no fit (its `points` averaging times); the fit's own
/// reason goes behind them (a tooltip, the CLI's error).
std::string unfittableCurveText(std::size_t points);
/// What a fitted curve's warnings mean, in the operator's words, one line each: a record too short
/// for rate random walk, the shortest averaging times left out, a model that does not follow the
/// curve, a term the curve cannot tell. None asks the operator to act: the Allan tab shows them as
/// information, with the fit's own warnings (ModelFit::warnings) behind them.
std::vector<std::string> allanFitNotes(const est::allan::ModelFit& model);
/// The word for the reduced χ² of a model that does not fit its curve.
inline constexpr const char* kMisfitText = "misfit";

/// One fitted term in datasheet units: deg, deg/sqrt(h), deg/h, deg/h/sqrt(h), deg/h/h, s.
struct DatasheetTerm {
  const char* key;    ///< "arw": the CLI's term name and JSON key
  const char* label;  ///< "angle random walk N": the Allan tab's row
  const char* unit;   ///< ASCII datasheet unit, as the CLI writes it
  /// The Allan tab's unit and its factor from `unit` (quantization in arcsec).
  const char* shown_unit;
  double shown_per_unit;
  double value = 0.0, lo = 0.0, hi = 0.0;  ///< hi is +inf for a term the data do not bound
  bool resolved = false;
  bool record_too_short = false;  ///< the rate random walk of a curve with no minimum
};
/// The words for a term with no value: "record too short", "not resolved"; "" for a resolved one.
const char* termStatusText(const DatasheetTerm& term);
/// The terms the model fitted (FitOptions), in the order quantization, ARW, bias instability,
/// RRW, rate ramp, Gauss-Markov σ and τ, from a curve in `unit`.
std::vector<DatasheetTerm> datasheetTerms(const est::allan::ModelFit& model, RateUnit unit);
/// Throws "<input>: --fit: <term> is not finite (...)" for a value or lower bound (or a NaN upper
/// bound) that is not finite.
void requireFiniteTerms(const std::vector<DatasheetTerm>& terms, const std::string& input);

/// The gyro terms a campaign design takes from a fit of a curve in `unit` (0 for a term not
/// resolved); false with the reason when the fit has no resolved ARW.
bool measuredGyroTerms(const AllanFit& fit, RateUnit unit, MeasuredGyroTerms& terms, std::string& why);

}  // namespace nf::bench
