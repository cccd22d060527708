#pragma once
// The running trial: heading estimate with its ±σ band, gyro and accelerometer rates and the table
// angle against IMU time, with the phase and the trial's label. A 10 Hz timer drains the worker's
// live buffer; the plots coalesce their replots (PlotWidget), so nothing repaints per sample.
#include <QWidget>

#include <cstdint>
#include <map>
#include <optional>
#include <vector>

#include "nf/estimation/algorithm.h"

class QLabel;
class QPushButton;
class QTimer;

namespace nf::ui {

class BenchWorker;
class PlotWidget;
struct LiveBatch;

class LivePanel : public QWidget {
  Q_OBJECT

 public:
  /// Drain period of the live buffer [ms] (10 Hz).
  static constexpr int kDrainIntervalMs = 100;
  /// Points kept per rate curve (a rolling window: 100 Hz × 1000 s).
  static constexpr int kRollingPoints = 100000;

  explicit LivePanel(QWidget* parent = nullptr);
  /// Starts draining `worker` (GUI thread); nullptr stops.
  void setWorker(BenchWorker* worker);
  /// Drains once now (the timer's slot; tests call it directly).
  void drain();
  void clearTrial();

  std::uint64_t samplesSeen() const { return samples_seen_; }
  std::uint64_t samplesShown() const { return samples_shown_; }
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
  /// Shown while the operator's zoom holds the plots' view: new data arrive outside it, so the
  /// plots do not follow until Follow (or a right click) resets the view.
  QWidget* zoomBar() const { return zoom_bar_; }
  QPushButton* followButton() const { return follow_button_; }

 private:
  void addBatch(const LiveBatch& batch);

  BenchWorker* worker_ = nullptr;
  QTimer* timer_ = nullptr;
  QLabel* trial_label_ = nullptr;
  QLabel* phase_label_ = nullptr;
  QLabel* counts_label_ = nullptr;
  QLabel* pause_label_ = nullptr;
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
  int trial_index_ = -1;
  bool held_ = false;
  std::vector<double> est_t_, est_heading_, est_lo_, est_hi_;
  std::uint64_t samples_seen_ = 0;
  std::uint64_t samples_shown_ = 0;
};

}  // namespace nf::ui
