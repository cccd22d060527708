#include "nf/ui/live_panel.h"

#include <QGridLayout>
#include <QHBoxLayout>
#include <QLabel>
#include <QPushButton>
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
  // A zoomed plot holds its view while data arrive beyond it; without a word it looks frozen.
  zoom_bar_ = new QWidget;
  auto* zoom_layout = new QHBoxLayout(zoom_bar_);
  zoom_layout->setContentsMargins(0, 0, 0, 0);
  auto* zoom_label = new QLabel("<b>Zoomed:</b> the plots hold this view while new data arrive");
  follow_button_ = new QPushButton("Follow the data");
  follow_button_->setObjectName("follow_button");
  follow_button_->setToolTip(
      "Back to the full view that follows the running trial (a right click on a plot does it too)");
  zoom_layout->addWidget(zoom_label);
  zoom_layout->addWidget(follow_button_);
  zoom_layout->addStretch(1);
  zoom_bar_->hide();
  connect(follow_button_, &QPushButton::clicked, this, [this] {
    // The plots are linked: resetting one resets the others' time axis; each resets its own y.
    for (PlotWidget* p : {heading_plot_, gyro_plot_, acc_plot_, table_plot_}) p->resetView();
    updateZoomBar();
  });
  for (PlotWidget* p : {heading_plot_, gyro_plot_, acc_plot_, table_plot_}) {
    connect(p, &PlotWidget::viewChanged, this, &LivePanel::updateZoomBar);
  }

  auto* top = new QVBoxLayout(this);
  top->addLayout(header);
  top->addWidget(pause_label_);
  top->addWidget(zoom_bar_);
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
  band.style = CurveStyle::kBand;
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
    drawReference(b.algorithm);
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

void LivePanel::showRunEnded(const QString& how) {
  phase_label_->setText("phase: " + how);
}

QString LivePanel::phaseText() const {
  return phase_label_->text();
}

void LivePanel::setReference(std::optional<double> heading_deg, const std::map<est::Algorithm, double>& pass_deg) {
  reference_deg_ = heading_deg;
  pass_deg_ = pass_deg;
}

void LivePanel::drawReference(std::optional<est::Algorithm> algorithm) {
  if (!reference_deg_) return;
  const QColor reference(0x2c, 0xa0, 0x2c);
  heading_plot_->addHorizontalMarker(*reference_deg_, QString("reference %1 deg").arg(*reference_deg_, 0, 'f', 3),
                                     reference);
  if (!algorithm) return;
  const auto it = pass_deg_.find(*algorithm);
  if (it == pass_deg_.end()) return;
  const QColor limit(0xd6, 0x27, 0x28, 160);
  heading_plot_->addHorizontalMarker(*reference_deg_ + it->second, QString("pass +%1 deg").arg(it->second), limit);
  heading_plot_->addHorizontalMarker(*reference_deg_ - it->second, QString("pass -%1 deg").arg(it->second), limit,
                                     Qt::AlignBottom);
}

void LivePanel::updateZoomBar() {
  bool zoomed = false;
  for (const PlotWidget* p : {heading_plot_, gyro_plot_, acc_plot_, table_plot_}) zoomed = zoomed || p->isZoomed();
  zoom_bar_->setVisible(zoomed);
}

}  // namespace nf::ui
