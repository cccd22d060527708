#pragma once
// The running trial: heading estimate with its ±σ band, gyro and accelerometer rates and the table
// angle against IMU time, with the phase and the trial's label. A 10 Hz timer drains the worker's
// live buffer; the plots coalesce their replots (PlotWidget), so nothing repaints per sample. With
// several units on the table, a picker chooses the unit the plots and readouts show; every unit's
// running trial is kept, so a switch shows the picked unit's trial from its start.
#include <QStringList>
#include <QWidget>

#include <cstdint>
#include <map>
#include <optional>
#include <vector>

#include "nf/bench/campaign_runner.h"
#include "nf/estimation/algorithm.h"

class QComboBox;
class QLabel;
class QPushButton;
class QTimer;

namespace nf::ui {

class BenchWorker;
class PlotWidget;
struct LiveBatch;
struct ProgressInfo;

class LivePanel : public QWidget {
  Q_OBJECT

 public:
  /// Drain period of the live buffer [ms] (10 Hz).
  static constexpr int kDrainIntervalMs = 100;
  /// Points kept per rate curve (a rolling window: 100 Hz × 1000 s).
  static constexpr int kRollingPoints = 100000;
  /// A plot's minimum height [px] (two rows of them make most of the window's minimum height).
  static constexpr int kPlotMinHeight = 200;

  explicit LivePanel(QWidget* parent = nullptr);
  /// Starts draining `worker` (GUI thread); nullptr stops.
  void setWorker(BenchWorker* worker);
  /// Drains once now (the timer's slot; tests call it directly).
  void drain();
  /// A new run: every unit's plots and counts start over.
  void clearTrial();
  /// The units of the run, as the picker lists them ("1 · SN-A"); one or none: a single unit, and
  /// no picker is shown.
  void setUnits(const QStringList& names);
  /// The unit shown (0-based; 0 for a single unit). Picking one emits unitPicked.
  int shownUnit() const { return shown_; }
  void showUnit(int unit);
  QComboBox* unitPicker() const { return unit_picker_; }
  QWidget* unitBar() const { return unit_bar_; }
  /// The picked unit's state in the running trial and the others' in short.
  QString unitStateText() const;

  /// The shown unit's samples: every one delivered by the runner, and those plotted.
  std::uint64_t samplesSeen() const;
  std::uint64_t samplesShown() const;
  QString trialLabel() const;
  /// The run-state line: "PAUSED ..." while the campaign holds, "pausing ..." once asked.
  QString pauseText() const;
  PlotWidget* headingPlot() const { return heading_plot_; }
  PlotWidget* gyroPlot() const { return gyro_plot_; }
  PlotWidget* accPlot() const { return acc_plot_; }
  PlotWidget* tablePlot() const { return table_plot_; }

 public slots:
  /// Pause asked for / the runner holding before the next trial (CampaignPanel::pauseStateChanged).
  void showPauseState(bool requested, bool held);
  /// The heading the trials should find (the plan's truth or surveyed table heading; none for a
  /// mean-of-trials reference) and each algorithm's pass limit: drawn on the heading plot as the
  /// reference line and the pass band of the running trial's algorithm.
  /// The run ended: the phase no longer says "fine" over the last trial's plots.
  void showRunEnded(const QString& how);
  QString phaseText() const;
  void setReference(std::optional<double> heading_deg, const std::map<est::Algorithm, double>& pass_deg);
  /// The runner's progress: each unit's state in the running trial (several units).
  void showProgress(const nf::ui::ProgressInfo& info);
  /// Shown while the operator's zoom holds the plots' view: new data arrive outside it, so the
  /// plots do not follow until Follow (or a right click) resets the view.
  QWidget* zoomBar() const { return zoom_bar_; }
  QPushButton* followButton() const { return follow_button_; }

 signals:
  /// The operator picked another unit (0-based).
  void unitPicked(int unit);

 private:
  /// One unit's running trial as drawn: the same columns as the plots, bounded as they are.
  struct Trace {
    int trial_index = -1;
    std::optional<est::Algorithm> algorithm;
    QString label, phase;
    std::vector<double> t, gyro_x, gyro_y, gyro_z, acc_x, acc_y, acc_z, table;
    std::vector<double> est_t, est_heading, est_lo, est_hi;
    std::uint64_t seen = 0, kept = 0;
  };
  void addBatch(int unit, const LiveBatch& batch);
  /// The plots empty, with their curves and the running algorithm's reference lines.
  void resetPlots(std::optional<est::Algorithm> algorithm);
  void drawShown();
  void showLabels(const Trace& trace);
  void updateUnitState();

  BenchWorker* worker_ = nullptr;
  QTimer* timer_ = nullptr;
  QLabel* trial_label_ = nullptr;
  QLabel* phase_label_ = nullptr;
  QLabel* counts_label_ = nullptr;
  QLabel* pause_label_ = nullptr;
  QWidget* unit_bar_ = nullptr;
  QComboBox* unit_picker_ = nullptr;
  QLabel* unit_state_ = nullptr;
  std::vector<bench::UnitProgress> unit_progress_;
  QWidget* zoom_bar_ = nullptr;
  QPushButton* follow_button_ = nullptr;
  std::optional<double> reference_deg_;
  std::map<est::Algorithm, double> pass_deg_;
  void drawReference(std::optional<est::Algorithm> algorithm);
  void updateZoomBar();
  PlotWidget* heading_plot_ = nullptr;
  PlotWidget* gyro_plot_ = nullptr;
  PlotWidget* acc_plot_ = nullptr;
  PlotWidget* table_plot_ = nullptr;
  bool held_ = false;
  // The run is over: the worker's last phase ("fine") still comes with every drain, and must not
  // overwrite "campaign completed" (seen under Xvfb a drain after the end).
  bool ended_ = false;
  std::vector<Trace> traces_{1};  // one per unit
  int shown_ = 0;
};

}  // namespace nf::ui
