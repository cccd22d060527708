#include "nf/ui/live_panel.h"

#include <cmath>

#include <QComboBox>
#include <QGridLayout>
#include <QHBoxLayout>
#include <QLabel>
#include <QPushButton>
#include <QTimer>
#include <QVBoxLayout>

#include <algorithm>

#include "nf/ui/bench_worker.h"
#include "nf/ui/plots/plot_widget.h"

namespace nf::ui {

namespace {
using UnitState = bench::UnitProgress::State;

QString stateWord(UnitState s) {
  switch (s) {
    case UnitState::kWaiting:
      return QStringLiteral("waiting");
    case UnitState::kRunning:
      return QStringLiteral("running");
    case UnitState::kFinished:
      return QStringLiteral("finished");
    case UnitState::kFailed:
      return QStringLiteral("failed");
  }
  return {};
}

// The rolling window of a trace, as the plots' own (CurveOptions::max_points): trimmed in steps, so
// an append does not move the whole vector.
void trim(std::vector<double>& v) {
  const auto limit = static_cast<std::size_t>(LivePanel::kRollingPoints);
  if (v.size() > limit + limit / 8) v.erase(v.begin(), v.end() - static_cast<std::ptrdiff_t>(limit));
}

const QString kHeading = "heading of table zero";
const QString kBand = "±1σ";
const QColor kAxisColors[3] = {QColor(0xd6, 0x27, 0x28), QColor(0x2c, 0xa0, 0x2c), QColor(0x1f, 0x77, 0xb4)};

PlotWidget* makePlot(const QString& title, const QString& y_title) {
  auto* p = new PlotWidget;
  p->setTitle(title);
  p->setAxisTitles("trial time [s]", y_title);
  p->setGridVisible(true);
  p->setLegendVisible(true);
  p->setMinimumSize(300, LivePanel::kPlotMinHeight);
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

  // Several units: which one the plots show, and where each is in the running trial.
  unit_bar_ = new QWidget;
  auto* unit_layout = new QHBoxLayout(unit_bar_);
  unit_layout->setContentsMargins(0, 0, 0, 0);
  unit_picker_ = new QComboBox;
  unit_picker_->setObjectName("live_unit_picker");
  unit_picker_->setToolTip(
      "The unit whose running trial the plots and readouts show (every unit runs on the same motion)");
  unit_state_ = new QLabel;
  unit_state_->setObjectName("live_unit_state");
  unit_state_->setTextFormat(Qt::RichText);
  // A long failure reason gives way instead of widening the window (its whole text is the tooltip).
  unit_state_->setSizePolicy(QSizePolicy::Ignored, QSizePolicy::Preferred);
  auto* unit_caption = new QLabel("Unit:");
  unit_caption->setBuddy(unit_picker_);
  unit_layout->addWidget(unit_caption);
  unit_layout->addWidget(unit_picker_);
  unit_layout->addSpacing(12);
  unit_layout->addWidget(unit_state_, 1);
  unit_bar_->hide();
  connect(unit_picker_, qOverload<int>(&QComboBox::activated), this, [this](int unit) {
    showUnit(unit);
    emit unitPicked(unit);
  });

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
  // A zoomed plot holds its view while data arrive beyond it; without a word it looks frozen. On
  // the header's line, not a line of its own: shown and hidden as a row, it took its height from
  // the event log, which kept the loss after Follow (seen under Xvfb at 1024x768).
  zoom_bar_ = new QWidget;
  auto* zoom_layout = new QHBoxLayout(zoom_bar_);
  zoom_layout->setContentsMargins(0, 0, 0, 0);
  auto* zoom_label = new QLabel("<b>Zoomed</b>");
  zoom_label->setToolTip("The plots hold this view while new data arrive beyond it");
  follow_button_ = new QPushButton("Follow the data");
  follow_button_->setObjectName("follow_button");
  follow_button_->setToolTip(
      "Back to the full view that follows the running trial (a right click on a plot does it too)");
  zoom_layout->addWidget(zoom_label);
  zoom_layout->addWidget(follow_button_);
  // As tall as the header's text, so the line does not grow when it shows.
  follow_button_->setMaximumHeight(trial_label_->sizeHint().height());
  zoom_bar_->hide();
  header->insertWidget(1, zoom_bar_);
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
  top->addWidget(unit_bar_);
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

void LivePanel::resetPlots(std::optional<est::Algorithm> algorithm) {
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
  // The reference lines come with a trial (before one, the plots wait for data).
  if (algorithm) drawReference(algorithm);
}

void LivePanel::clearTrial() {
  ended_ = false;
  for (Trace& t : traces_) t = Trace{};
  resetPlots(std::nullopt);
}

void LivePanel::setUnits(const QStringList& names) {
  {
    const QSignalBlocker block(unit_picker_);
    unit_picker_->clear();
    unit_picker_->addItems(names);
  }
  traces_.assign(static_cast<std::size_t>(std::max(1, static_cast<int>(names.size()))), Trace{});
  unit_progress_.clear();
  shown_ = 0;
  unit_bar_->setVisible(names.size() > 1);
  // The unit bar's line comes out of the plots' minimum: the Live tab's minimum height is the
  // window's, and at 1280 x 800 one more line pushed the status bar off the screen.
  const int bar = names.size() > 1 ? unit_bar_->sizeHint().height() / 2 + 2 : 0;
  for (PlotWidget* p : {heading_plot_, gyro_plot_, acc_plot_, table_plot_}) p->setMinimumHeight(kPlotMinHeight - bar);
  resetPlots(std::nullopt);
  updateUnitState();
}

void LivePanel::showUnit(int unit) {
  if (unit < 0 || unit >= static_cast<int>(traces_.size())) return;
  shown_ = unit;
  if (unit_picker_->currentIndex() != unit) {
    const QSignalBlocker block(unit_picker_);
    unit_picker_->setCurrentIndex(unit);
  }
  drawShown();
  updateUnitState();
}

void LivePanel::drawShown() {
  const Trace& t = traces_[static_cast<std::size_t>(shown_)];
  resetPlots(t.algorithm);
  gyro_plot_->setData("gyro x", t.t, t.gyro_x);
  gyro_plot_->setData("gyro y", t.t, t.gyro_y);
  gyro_plot_->setData("gyro z", t.t, t.gyro_z);
  acc_plot_->setData("acc x", t.t, t.acc_x);
  acc_plot_->setData("acc y", t.t, t.acc_y);
  acc_plot_->setData("acc z", t.t, t.acc_z);
  table_plot_->setData("table angle", t.t, t.table);
  if (!t.est_t.empty()) {
    heading_plot_->setBand(kBand, t.est_t, t.est_lo, t.est_hi);
    heading_plot_->setData(kHeading, t.est_t, t.est_heading);
  }
  showLabels(t);
}

void LivePanel::showLabels(const Trace& t) {
  if (!t.label.isEmpty()) trial_label_->setText(t.label);
  // While held the last samples of the finished trial still drain; the phase stays "paused".
  if (!t.phase.isEmpty() && !held_ && !ended_) phase_label_->setText("phase: " + t.phase);
  counts_label_->setText(QString("samples: %1 received, %2 plotted").arg(t.seen).arg(t.kept));
}

std::uint64_t LivePanel::samplesSeen() const {
  return traces_[static_cast<std::size_t>(shown_)].seen;
}

std::uint64_t LivePanel::samplesShown() const {
  return traces_[static_cast<std::size_t>(shown_)].kept;
}

void LivePanel::showProgress(const ProgressInfo& info) {
  if (info.units.empty() && unit_progress_.empty()) return;
  unit_progress_ = info.units;
  updateUnitState();
}

QString LivePanel::unitStateText() const {
  return unit_state_->text();
}

void LivePanel::updateUnitState() {
  const auto shown = static_cast<std::size_t>(shown_);
  if (shown >= unit_progress_.size()) {
    unit_state_->setText(traces_.size() > 1 ? QStringLiteral("waiting for the first trial") : QString());
    unit_state_->setToolTip(QString());
    return;
  }
  const bench::UnitProgress& me = unit_progress_[shown];
  QString mine = stateWord(me.state);
  if (me.state == UnitState::kRunning) {
    mine += QString(", %1 %2 %, attempt %3")
                .arg(QString::fromStdString(me.phase))
                .arg(100.0 * me.trial_fraction, 0, 'f', 0)
                .arg(me.attempt);
  }
  if (me.state == UnitState::kFailed && !me.detail.empty()) mine += ": " + QString::fromStdString(me.detail);
  std::map<UnitState, int> counts;
  for (const bench::UnitProgress& u : unit_progress_) ++counts[u.state];
  QStringList all;
  for (const UnitState s : {UnitState::kRunning, UnitState::kFinished, UnitState::kFailed, UnitState::kWaiting}) {
    if (counts[s] > 0) all << QString("%1 %2").arg(counts[s]).arg(stateWord(s));
  }
  const QString colour = me.state == UnitState::kFailed ? "#b00000" : me.state == UnitState::kFinished ? "#008000" : "";
  const QString head = colour.isEmpty() ? mine.toHtmlEscaped()
                                        : QString("<span style='color:%1'>%2</span>").arg(colour, mine.toHtmlEscaped());
  unit_state_->setText(QString("<b>this trial:</b> %1 · all %2 units: %3")
                           .arg(head)
                           .arg(unit_progress_.size())
                           .arg(all.join(", ").toHtmlEscaped()));
  QStringList lines;
  for (const bench::UnitProgress& u : unit_progress_) {
    QString line =
        QString("unit %1 (%2): %3").arg(u.unit + 1).arg(QString::fromStdString(u.serial), stateWord(u.state));
    if (u.state == UnitState::kFailed && !u.detail.empty()) line += ": " + QString::fromStdString(u.detail);
    lines << line;
  }
  unit_state_->setToolTip(lines.join("\n"));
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
  const std::vector<LiveBatch> batches = worker_->takeLive();
  for (std::size_t u = 0; u < batches.size(); ++u) addBatch(static_cast<int>(u), batches[u]);
}

void LivePanel::addBatch(int unit, const LiveBatch& b) {
  if (unit >= static_cast<int>(traces_.size())) traces_.resize(static_cast<std::size_t>(unit) + 1);
  Trace& t = traces_[static_cast<std::size_t>(unit)];
  const bool shown = unit == shown_;
  if (b.trial_index != t.trial_index && b.trial_index >= 0) {
    t = Trace{};
    t.trial_index = b.trial_index;
    t.algorithm = b.algorithm;
    if (shown) resetPlots(b.algorithm);
  }
  if (!b.trial_label.isEmpty()) t.label = b.trial_label;
  if (!b.phase.isEmpty()) t.phase = b.phase;
  t.seen = b.samples_seen;
  t.kept = b.samples_kept;
  if (shown) showLabels(t);
  if (b.empty()) return;
  t.t.insert(t.t.end(), b.t_s.begin(), b.t_s.end());
  t.gyro_x.insert(t.gyro_x.end(), b.gyro_x.begin(), b.gyro_x.end());
  t.gyro_y.insert(t.gyro_y.end(), b.gyro_y.begin(), b.gyro_y.end());
  t.gyro_z.insert(t.gyro_z.end(), b.gyro_z.begin(), b.gyro_z.end());
  t.acc_x.insert(t.acc_x.end(), b.acc_x.begin(), b.acc_x.end());
  t.acc_y.insert(t.acc_y.end(), b.acc_y.begin(), b.acc_y.end());
  t.acc_z.insert(t.acc_z.end(), b.acc_z.begin(), b.acc_z.end());
  t.table.insert(t.table.end(), b.table_deg.begin(), b.table_deg.end());
  for (auto* v : {&t.t, &t.gyro_x, &t.gyro_y, &t.gyro_z, &t.acc_x, &t.acc_y, &t.acc_z, &t.table}) trim(*v);
  for (std::size_t i = 0; i < b.est_t_s.size(); ++i) {
    // Within half a turn of the reference: a table heading near 0 deg read 359.9 and 0.1 in turn,
    // and the plot spanned -50..400 deg (seen under Xvfb with the four-unit example).
    const double h = reference_deg_ ? *reference_deg_ + std::remainder(b.est_heading_deg[i] - *reference_deg_, 360.0)
                                    : b.est_heading_deg[i];
    t.est_t.push_back(b.est_t_s[i]);
    t.est_heading.push_back(h);
    t.est_lo.push_back(h - b.est_sigma_deg[i]);
    t.est_hi.push_back(h + b.est_sigma_deg[i]);
  }
  if (!shown) return;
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
    heading_plot_->setBand(kBand, t.est_t, t.est_lo, t.est_hi);
    heading_plot_->setData(kHeading, t.est_t, t.est_heading);
  }
}

void LivePanel::showRunEnded(const QString& how) {
  ended_ = true;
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
  // The limits' labels at the right, the reference's at the left: a tight limit's lines lie close
  // to the reference's, and their labels overlapped it.
  heading_plot_->addHorizontalMarker(*reference_deg_ + it->second, QString("pass +%1 deg").arg(it->second), limit,
                                     Qt::AlignTop | Qt::AlignRight);
  heading_plot_->addHorizontalMarker(*reference_deg_ - it->second, QString("pass -%1 deg").arg(it->second), limit,
                                     Qt::AlignBottom | Qt::AlignRight);
}

void LivePanel::updateZoomBar() {
  bool zoomed = false;
  for (const PlotWidget* p : {heading_plot_, gyro_plot_, acc_plot_, table_plot_}) zoomed = zoomed || p->isZoomed();
  zoom_bar_->setVisible(zoomed);
}

}  // namespace nf::ui
