#pragma once
// Plot builders: pure functions from stored or computed data to a configured PlotWidget (the
// paper's Fig. 3, 6, 7 and the Allan plot), shared by the desktop panels and `nfbench report
// --plots`, so the app and the CLI draw the same pictures from the same numbers.
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "nf/bench/campaign_design.h"
#include "nf/bench/campaign_report.h"
#include "nf/database/store.h"
#include "nf/estimation/algorithm.h"
#include "nf/estimation/allan.h"
#include "nf/estimation/allan_fit.h"
#include "nf/estimation/covariance_analysis.h"

namespace nf::ui {

class PlotWidget;

/// "trial N": the one number a trial has everywhere in the app (queue, Live, Results, legends,
/// event log): its 0-based run-order index + 1.
int trialNumber(int index);

/// One trial's stored 1 Hz series with its reference, for the convergence overlay.
struct TrialSeries {
  long long trial_id = 0;
  int index = 0;
  double azimuth_deg = 0.0;
  int repeat = 0;
  double reference_heading_deg = 0.0;
  std::vector<db::SeriesRow> series;
};

/// The completed trials of `algorithm` in `report` with their series read from `store`
/// (trial ids are the report's, i.e. database row ids).
std::vector<TrialSeries> loadTrialSeries(const db::Store& store, const bench::Report& report, est::Algorithm algorithm);
/// The same from any store that reads a trial's series by its id (the lab store's LabReader).
std::vector<TrialSeries> loadTrialSeries(const std::function<std::vector<db::SeriesRow>(db::RowId)>& series_of,
                                         const bench::Report& report, est::Algorithm algorithm);

enum class ConvergenceQuantity { kHeadingError, kHeading };

/// Heading error (wrapped to (-180, 180]) or heading against time, one curve per trial, plus the
/// campaign's convergence threshold as ± lines (Fig. 3 / 6 of the paper).
void buildConvergencePlot(PlotWidget& plot, est::Algorithm algorithm, const std::vector<TrialSeries>& trials,
                          ConvergenceQuantity quantity = ConvergenceQuantity::kHeadingError,
                          double converge_threshold_deg = 0.0);

/// Final heading error of every completed trial against its azimuth, one point series per
/// algorithm (all algorithms when `only` is empty, each its own marker shape), with the ±RMS of
/// each algorithm dashed. So that no point hides another, the algorithms sit side by side around
/// each azimuth and their repeats are spread within that slot: the drawn x is
/// azimuthPlotX(report, algorithm, repeat, azimuth), the same at every repaint and for every build.
void buildHeadingErrorVsAzimuth(PlotWidget& plot, const bench::Report& report,
                                std::optional<est::Algorithm> only = std::nullopt);
double azimuthPlotX(const bench::Report& report, est::Algorithm algorithm, int repeat, double azimuth_deg);

/// Grouped bars: RMS heading error per azimuth (groups, then "all") and algorithm (bars) (Fig. 7),
/// each with its 95 % χ² interval (rms_lo_deg, rms_hi_deg of the report rows) as an error bar
/// (curve kRmsIntervalCurve) and the predicted σ as a black tick (curve kPredictedSigmaCurve).
/// `log_y`: logarithmic RMS axis (the interval of a few trials spans a decade or more).
inline constexpr const char* kRmsIntervalCurve = "95 % interval";
inline constexpr const char* kPredictedSigmaCurve = "predicted σ";
void buildRmsBars(PlotWidget& plot, const bench::Report& report, bool log_y = false);

/// One Allan curve (already in display units) with its confidence bounds.
struct AllanSeries {
  std::string name;
  std::vector<double> tau_s, adev, lo, hi;
};
/// Groups stored rows by dataset (order of first appearance).
std::vector<AllanSeries> allanSeriesFromRows(const std::vector<bench::AllanCurveRow>& rows);
/// Converts a curve to fit input. Stored curves carry no EDF, so it is recovered from the width
/// of the stored ~68 % interval (half-width/σ ≈ 1/sqrt(2·edf)); only the fit weights depend on it.
std::vector<est::allan::Point> allanPointsFromSeries(const AllanSeries& series);

/// A fitted model drawn over a curve, with its name in the legend.
struct AllanFitLine {
  std::string name;
  est::allan::NoiseFit fit;
};
/// Log-log Allan deviation with CI error bars per series; for each fit the total model and its
/// individual straight-line terms (N τ^-1/2, B floor, K τ^1/2) across the data's τ range.
void buildAllanPlot(PlotWidget& plot, const std::vector<AllanSeries>& series, const std::vector<AllanFitLine>& fits,
                    const std::string& unit = "deg/h");

/// σ of the heading against time per algorithm: reported by the filter (solid) and true (dashed)
/// (Fig. 3 of the paper). Values in degrees.
struct CovarianceCurve {
  est::Algorithm algorithm = est::Algorithm::kFixed;
  std::vector<est::CovariancePoint> points;
};
void buildCovariancePlot(PlotWidget& plot, const std::vector<CovarianceCurve>& curves, bool log_y = true);

/// A campaign design (bench::designCampaign): per algorithm the predicted true σ against the
/// fine-alignment duration at the best rate for each duration, and the target as a line.
void buildDesignPlot(PlotWidget& plot, const bench::CampaignDesign& design, double target_deg);

/// Writes, for the campaign, `convergence-<algorithm>.<fmt>`, `heading-error-vs-azimuth.<fmt>`,
/// `rms-bars.<fmt>` and (when the campaign has stored Allan curves) `allan-east-gyro.<fmt>` into
/// `dir` (created if missing) for each format of png | svg | pdf. With `write` set, the Allan and
/// convergence renderings are also stored in its `plots` table. Needs a QGuiApplication. Returns
/// the paths written; throws std::runtime_error naming the file or format on failure.
std::vector<std::string> renderReportPlots(const db::Store& read, db::Store* write, db::RowId campaign_id,
                                           const std::string& dir, const std::vector<std::string>& formats);

}  // namespace nf::ui
