#pragma once
// Pre-test analysis: the reference parameter set in an editable form (lab units on every field),
// the covariance analysis of the four algorithms (reported and true heading σ against time, the
// paper's Fig. 3) and the closed-form error budget (Table 2). analyzeCovariance takes ~0.5 s per
// algorithm, so it runs on a QtConcurrent worker; the result comes back through a watcher. Its
// Design page turns the parameters (or the Allan tab's measured gyro) into a campaign design:
// predicted σ against fine-alignment duration per algorithm at its best rate, and the shortest
// duration meeting a target (bench::designCampaign, as `nfbench design`; a few seconds).
#include <QWidget>

#include <functional>
#include <memory>
#include <string>

#include "nf/bench/campaign_design.h"
#include "nf/estimation/parameters.h"

class QStandardItemModel;
class QTableView;

namespace nf::ui {

class PlotWidget;

class AnalysisPanel : public QWidget {
  Q_OBJECT
 public:
  explicit AnalysisPanel(QWidget* parent = nullptr);
  ~AnalysisPanel() override;

  /// The parameters the form shows, in SI (nf::est units).
  est::Parameters parameters() const;
  void setParameters(const est::Parameters& params);
  /// The plan's parameters, offered when a campaign ends: taken (true; the caller recomputes) unless
  /// the operator has edited the form since it was last filled, whose values are then kept (false) and
  /// the "Plan's values" button takes the offer. An analysis someone is working on is never overwritten.
  bool offerPlanParameters(const est::Parameters& params);
  /// The operator changed a field since setParameters() (or "Reference set" / "Plan's values").
  bool isEdited() const;

  /// source, static, rotating, two-position σ [deg] (Table 2).
  /// The budget line's name in operator words ("arw" is "angle random walk").
  static QString budgetSourceLabel(const std::string& source);
  QStandardItemModel* budgetModel() const;
  QTableView* budgetView() const;
  PlotWidget* plot() const;
  bool busy() const;
  QString lastError() const;
  bool exportPlot(const QString& path);

  /// Puts a measured gyro's terms on the form (ARW, RRW, Gauss–Markov σ and τ; the rest stays),
  /// as an edit, and says where they came from. False with the reason in lastError() when the
  /// terms cannot make a model.
  bool applyMeasuredGyro(const bench::MeasuredGyroTerms& terms, const QString& source);
  /// Where "Allan tab's fit" takes the measured terms from: true with the terms and a description
  /// of the data, or false with the reason (shown, and sent as errorOccurred).
  using MeasuredGyroProvider = std::function<bool(bench::MeasuredGyroTerms& terms, QString& source, QString& why)>;
  void setMeasuredGyroProvider(MeasuredGyroProvider provider);
  /// Presses "Allan tab's fit" (tests, keyboard paths).
  bool loadMeasuredGyro();
  /// Design page: target σ [deg], its plot and recommendation table, the last design.
  void setDesignTarget(double sigma_deg);
  /// The grid Design runs (default: nfbench design's, rates 1–45 deg/s, up to 900 s in 60-s steps).
  void setDesignGrid(const bench::DesignGridOptions& grid);
  PlotWidget* designPlot() const;
  QStandardItemModel* designModel() const;
  const bench::CampaignDesign& lastDesign() const;
  bool designBusy() const;

 public slots:
  /// Recomputes the budget now and starts the covariance analysis on a worker thread.
  void recompute();
  /// Starts the design grid for the form's parameters on a worker thread.
  void runDesign();

 signals:
  void analysisFinished();
  void designFinished();
  void errorOccurred(const QString& message);

 private:
  void showDesign();
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace nf::ui
