#pragma once
// Allan deviation of a rate record (a data file, or a campaign's stored east-gyro curves before
// and after compensation): the log-log plot with confidence bars, the fitted noise model and its
// terms, and the terms with their intervals in a table. The analysis is bench/allan_analysis.h,
// the one `nfbench allan` runs; this panel reads the file it is given and shows the result.
#include <QString>
#include <QWidget>

#include <memory>
#include <vector>

#include "nf/bench/allan_analysis.h"
#include "nf/bench/campaign_design.h"
#include "nf/estimation/allan.h"
#include "nf/estimation/allan_fit.h"

class QStandardItemModel;

namespace nf::ui {

class PlotWidget;

class AllanPanel : public QWidget {
  Q_OBJECT
 public:
  using RateUnit = bench::RateUnit;

  explicit AllanPanel(QWidget* parent = nullptr);
  ~AllanPanel() override;

  /// Rate samples in `unit` at sample_rate_hz: the octave Allan curve (overlapping estimator),
  /// converted to deg/h, then the fit (no quantization/ramp terms unless the options say so).
  void setRateData(const QString& name, const std::vector<double>& rate, double sample_rate_hz, RateUnit unit);
  /// A text/CSV column (1-based) or, for a .bin/.f64 file, raw float64 (rate_file.h readers).
  bool loadRateFile(const QString& path, int column, double sample_rate_hz, RateUnit unit);
  /// A stored trial's raw recording, re-run through its algorithm (bench::reprocessTrial) for the
  /// equivalent east gyro: at rest [P48] for a fixed trial, compensated [P49] for a rotating one.
  /// `plan_dir` resolves a relative parameter file of the plan. Runs on the calling thread
  /// (about the trial's filter time); no device is involved.
  bool loadTrialEastGyro(const QString& db_path, long long trial_id, const QString& plan_dir = QStringLiteral("."));
  /// The campaign's stored east-gyro curves (deg/h); the last dataset is fitted. id <= 0: latest.
  /// The load* functions return whether the data could be read and shown; a curve too short to
  /// fit is still shown, with fitValid() false and the reason in warningText().
  bool loadStoredCurves(const QString& db_path, long long campaign_id);

  void setFitOptions(const est::allan::FitOptions& options);
  const est::allan::FitOptions& fitOptions() const;

  /// The fitted curve (deg/h) and its fit; fitValid() is false when the fit threw (the reason is
  /// warningText(), "No noise-term fit: ...").
  const std::vector<est::allan::Point>& fittedCurve() const;
  const est::allan::NoiseFit& fit() const;
  /// The whole fit: range, selected terms, reduced χ², warnings (shown under the table).
  const est::allan::ModelFit& model() const;
  QString warningText() const;
  /// The warning line's tooltip: the fit's own reason behind the operator words, when there is no fit.
  QString warningDetail() const;
  bool fitValid() const;
  /// The fitted gyro terms in datasheet units, for a campaign design (the Analysis tab's "Allan
  /// tab's fit"); an error text instead when there is no fit or it has no resolved ARW.
  bool measuredGyroTerms(bench::MeasuredGyroTerms& terms, QString& why) const;
  /// What the shown curve is (file name, trial), for saying where a model came from.
  QString sourceText() const;
  /// term, value, lo, hi, unit (datasheet units: deg/sqrt(h), deg/h, deg/h/sqrt(h)).
  QStandardItemModel* termsModel() const;
  PlotWidget* plot() const;
  QString lastError() const;
  /// The line under the tool bar: what the last export or load did (empty before any).
  QString actionText() const;
  bool exportPlot(const QString& path);   ///< .png | .svg | .pdf
  bool exportTerms(const QString& path);  ///< CSV of the terms table

 signals:
  void errorOccurred(const QString& message);
  /// An action succeeded (an export: where the file went), for the event log.
  void noticeOccurred(const QString& message);

 private:
  void refit();
  /// The terms table as wide as its columns, the notes beside it in the rest of the row.
  void fitTermsTableWidth();
  void fail(const QString& message);
  void succeed(const QString& message);
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace nf::ui
