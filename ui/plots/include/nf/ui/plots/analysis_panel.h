#pragma once
// Pre-test analysis: the reference parameter set in an editable form (lab units on every field),
// the covariance analysis of the four algorithms (reported and true heading σ against time, the
// paper's Fig. 3) and the closed-form error budget (Table 2). analyzeCovariance takes ~0.5 s per
// algorithm, so it runs on a QtConcurrent worker; the result comes back through a watcher.
#include <QWidget>

#include <memory>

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
  QStandardItemModel* budgetModel() const;
  QTableView* budgetView() const;
  PlotWidget* plot() const;
  bool busy() const;
  QString lastError() const;
  bool exportPlot(const QString& path);

 public slots:
  /// Recomputes the budget now and starts the covariance analysis on a worker thread.
  void recompute();

 signals:
  void analysisFinished();
  void errorOccurred(const QString& message);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace nf::ui
