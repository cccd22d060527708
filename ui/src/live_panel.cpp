#include "nf/ui/live_panel.h"

#include <QGridLayout>
#include <QHBoxLayout>
#include <QLabel>
#include <QTimer>
#include <QVBoxLayout>

#include "nf/ui/bench_worker.h"
#include "nf/ui/plots/plot_widget.h"

namespace nf::ui {

namespace {
const QString kHeading = "heading of table zero";
const QString kBand = "±1σ";
const QColor kAxisColors[3] = {QColor(0xd6, 0x27, 0x28), QColor(0x2c, 0xa0, 0x2c), QColor(0x1f, 0x77, 0xb4)};

PlotWidget* makePlot(const QString& title, const QString& y_title) {
  auto* p = new PlotWidget;
  p->setTitle(title);
  p->setAxisTitles("trial time [s]", y_title);
  p->setGridVisible(true);
  p->setLegendVisible(true);
  p->setMinimumSize(300, 200);
  p->setPlaceholderText("Waiting for data: the running trial's samples appear here");
  return p;
}

void addAxes(PlotWidget* p, const QString& prefix) {
  const char* axes[3] = {"x", "y", "z"};
  // z carries the table's rotation and the vertical earth rate, so it spans far more than x and y:
  // drawn last it covered them. It goes underneath, and the lines are translucent where they cross.
  const int z_order[3] = {2, 1, 0};
  for (int i = 0; i < 3; ++i) {
    CurveOptions o;
    o.color = kAxisColors[i];
    o.color.setAlpha(200);
    o.width_px = 1.0;
    o.max_points = LivePanel::kRollingPoints;
    o.z = z_order[i];
    p->addCurve(prefix + axes[i], o);
  }
}
}  // namespace

LivePanel::LivePanel(QWidget* parent) : QWidget(parent) {
  trial_label_ = new QLabel("no trial running");
  QFont f = trial_label_->font();
  f.setPointSize(f.pointSize() + 2);
  f.setBold(true);
  trial_label_->setFont(f);
  phase_label_ = new QLabel("phase: -");
  phase_label_->setFont(f);
  counts_label_ = new QLabel;
  pause_label_ = new QLabel;
  pause_label_->setStyleSheet("QLabel { color: #a06000; font-weight: bold; }");
  pause_label_->setWordWrap(true);
  pause_label_->hide();
  // A long trial label gives way instead of widening the window.
  trial_label_->setSizePolicy(QSizePolicy::Ignored, QSizePolicy::Preferred);
  auto* header = new QHBoxLayout;
  header->addWidget(trial_label_, 1);
  header->addSpacing(30);
  header->addWidget(phase_label_);
  header->addStretch(0);
  header->addWidget(counts_label_);

  heading_plot_ = makePlot("Heading estimate (fine alignment)", "heading [deg]");
  gyro_plot_ = makePlot("Gyro rates", "rate [deg/s]");
  acc_plot_ = makePlot("Specific force", "specific force [m/s²]");
  table_plot_ = makePlot("Table angle", "angle [deg]");
  clearTrial();

  auto* grid = new QGridLayout;
  grid->addWidget(heading_plot_, 0, 0);
  grid->addWidget(table_plot_, 0, 1);
  grid->addWidget(gyro_plot_, 1, 0);
  grid->addWidget(acc_plot_, 1, 1);
  auto* top = new QVBoxLayout(this);
  top->addLayout(header);
  top->addWidget(pause_label_);
  top->addLayout(grid, 1);
  // One trial time on all four: zoom or pan one and the others show the same seconds.
  for (PlotWidget* p : {gyro_plot_, acc_plot_, table_plot_}) heading_plot_->linkXAxis(p);
  gyro_plot_->linkXAxis(acc_plot_);
  gyro_plot_->linkXAxis(table_plot_);
  acc_plot_->linkXAxis(table_plot_);

  timer_ = new QTimer(this);
  timer_->setInterval(kDrainIntervalMs);
  connect(timer_, &QTimer::timeout, this, &LivePanel::drain);
}

void LivePanel::setWorker(BenchWorker* worker) {
  worker_ = worker;
  if (worker_ != nullptr) {
    timer_->start();
  } else {
    timer_->stop();
  }
}

void LivePanel::clearTrial() {
  for (PlotWidget* p : {heading_plot_, gyro_plot_, acc_plot_, table_plot_}) p->clear();
  CurveOptions band;
  band.style = CurveStyle::Band;
  band.color = QColor(0x1f, 0x77, 0xb4, 70);
  heading_plot_->addCurve(kBand, band);
  CurveOptions line;
  line.color = QColor(0x1f, 0x77, 0xb4);
  heading_plot_->addCurve(kHeading, line);
  addAxes(gyro_plot_, "gyro ");
  addAxes(acc_plot_, "acc ");
  CurveOptions table;
  table.color = QColor(0x55, 0x55, 0x55);
  table.max_points = kRollingPoints;
  table_plot_->addCurve("table angle", table);
  est_t_.clear();
  est_heading_.clear();
  est_lo_.clear();
  est_hi_.clear();
}

QString LivePanel::trialLabel() const {
  return trial_label_->text();
}

QString LivePanel::pauseText() const {
  return pause_label_->text();
}

void LivePanel::showPauseState(bool requested, bool held) {
  held_ = held;
  if (held) {
    pause_label_->setText("PAUSED: the campaign holds before the next trial; Resume (Ctrl+P) continues it");
    phase_label_->setText("phase: paused");
  } else if (requested) {
    pause_label_->setText("Pausing: the campaign holds when this trial ends");
  } else {
    pause_label_->clear();
  }
  pause_label_->setHidden(pause_label_->text().isEmpty());
}

void LivePanel::drain() {
  if (worker_ == nullptr) return;
  addBatch(worker_->takeLive());
}

void LivePanel::addBatch(const LiveBatch& b) {
  if (b.trial_index != trial_index_ && b.trial_index >= 0) {
    trial_index_ = b.trial_index;
    clearTrial();
  }
  if (!b.trial_label.isEmpty()) trial_label_->setText(b.trial_label);
  // While held the last samples of the finished trial still drain; the phase stays "paused".
  if (!b.phase.isEmpty() && !held_) phase_label_->setText("phase: " + b.phase);
  samples_seen_ = b.samples_seen;
  samples_shown_ = b.samples_kept;
  counts_label_->setText(QString("samples: %1 received, %2 plotted").arg(samples_seen_).arg(samples_shown_));
  if (b.empty()) return;
  for (std::size_t i = 0; i < b.t_s.size(); ++i) {
    gyro_plot_->append("gyro x", b.t_s[i], b.gyro_x[i]);
    gyro_plot_->append("gyro y", b.t_s[i], b.gyro_y[i]);
    gyro_plot_->append("gyro z", b.t_s[i], b.gyro_z[i]);
    acc_plot_->append("acc x", b.t_s[i], b.acc_x[i]);
    acc_plot_->append("acc y", b.t_s[i], b.acc_y[i]);
    acc_plot_->append("acc z", b.t_s[i], b.acc_z[i]);
    table_plot_->append("table angle", b.t_s[i], b.table_deg[i]);
  }
  if (!b.est_t_s.empty()) {
    for (std::size_t i = 0; i < b.est_t_s.size(); ++i) {
      est_t_.push_back(b.est_t_s[i]);
      est_heading_.push_back(b.est_heading_deg[i]);
      est_lo_.push_back(b.est_heading_deg[i] - b.est_sigma_deg[i]);
      est_hi_.push_back(b.est_heading_deg[i] + b.est_sigma_deg[i]);
    }
    heading_plot_->setBand(kBand, est_t_, est_lo_, est_hi_);
    heading_plot_->setData(kHeading, est_t_, est_heading_);
  }
}

}  // namespace nf::ui
