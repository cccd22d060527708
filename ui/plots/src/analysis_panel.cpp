#include "nf/ui/plots/analysis_panel.h"

#include <QDoubleSpinBox>
#include <QFormLayout>
#include <QFutureWatcher>
#include <QGroupBox>
#include <QHBoxLayout>
#include <QHeaderView>
#include <QLabel>
#include <QPointer>
#include <QPushButton>
#include <QSplitter>
#include <QStandardItemModel>
#include <QTabWidget>
#include <QTableView>
#include <QThread>
#include <QVBoxLayout>
#include <QtConcurrent/QtConcurrentRun>

#include <algorithm>
#include <atomic>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "nf/core/units.h"
#include "nf/estimation/covariance_analysis.h"
#include "nf/estimation/error_budget.h"
#include "nf/ui/plots/plot_widget.h"
#include "nf/ui/plots/report_plots.h"

namespace nf::ui {
namespace {

// One form field: its lab unit and the factor from that unit to SI.
struct Field {
  const char* label;
  const char* unit;
  double si_per_unit;
  double max;
  int decimals;
};

enum FieldId { kArw, kBias, kRrw, kMarkovSigma, kMarkovTau, kAccelBias, kVrw, kLatitude, kDuration, kRotation, kCount };

const Field kFields[kCount] = {
    {"gyro angle random walk N", "deg/√h", units::kDegPerRootHour, 10.0, 5},
    {"gyro turn-on bias σ", "deg/h", units::kDegPerHour, 1000.0, 4},
    {"gyro rate random walk K", "deg/h/√h", units::kDegPerHourPerRootHour, 100.0, 5},
    {"gyro Gauss-Markov σ", "deg/h", units::kDegPerHour, 1000.0, 4},
    {"gyro Gauss-Markov τ", "s", 1.0, 1e6, 1},
    {"accelerometer bias σ", "µg", units::kMicroG, 1e5, 1},
    {"accelerometer VRW", "µg/√Hz", units::kMicroGPerRootHz, 1e5, 1},
    {"latitude", "deg", units::kRadPerDeg, 89.0, 4},
    {"fine-alignment duration T", "s", 1.0, 86400.0, 0},
    {"rotation rate ω0", "deg/s", units::kDegPerSecond, 360.0, 3},
};

double* siOf(est::Parameters& p, int id) {
  switch (id) {
    case kArw:
      return &p.imu.gyro.arw;
    case kBias:
      return &p.imu.gyro.bias_sigma;
    case kRrw:
      return &p.imu.gyro.rrw;
    case kMarkovSigma:
      return &p.imu.gyro.markov_sigma;
    case kMarkovTau:
      return &p.imu.gyro.markov_tau;
    case kAccelBias:
      return &p.imu.accel.bias_sigma;
    case kVrw:
      return &p.imu.accel.vrw;
    case kLatitude:
      return &p.site.latitude;
    case kDuration:
      return &p.schedule.duration;
    case kRotation:
      return &p.schedule.rotation_rate;
    default:
      return nullptr;
  }
}

struct Outcome {
  std::vector<CovarianceCurve> curves;
  QString error;
};

Outcome analyse(const est::Parameters& params, double coarse_s) {
  Outcome out;
  try {
    est::CovarianceOptions options;
    constexpr int kPoints = 150;
    for (int i = 1; i <= kPoints; ++i) options.report_times.push_back(params.schedule.duration * i / kPoints);
    for (est::Algorithm a : est::kAllAlgorithms) {
      // Each filter starts from what its coarse alignment predicts (docs/theory.md §8.1), as in a trial.
      est::Parameters p = params;
      p.tuning.init_heading_sigma = bench::fineHeadingPrior(params, a, coarse_s, params.schedule.rotation_rate).sigma;
      out.curves.push_back({a, est::analyzeCovariance(est::filterVariantOf(a), p, options)});
    }
  } catch (const std::exception& e) {
    out.error = QString::fromStdString(e.what());
  }
  return out;
}

struct DesignOutcome {
  bench::CampaignDesign design;
  QString error;
};

}  // namespace

struct AnalysisPanel::Impl {
  est::Parameters base = est::Parameters::reference();  // fields not on the form come from here
  QDoubleSpinBox* spins[kCount] = {};
  PlotWidget* plot = nullptr;
  QStandardItemModel* budget = nullptr;
  QLabel* status = nullptr;
  QFutureWatcher<Outcome> watcher;
  bool rerun = false;  // parameters changed while a run was in flight
  bool edited = false;
  bool filling = false;
  std::optional<est::Parameters> plan;  // the last plan's parameters, for "Plan's values"
  QPushButton* plan_button = nullptr;
  QTableView* view = nullptr;
  QSplitter* split = nullptr;
  QString last_error;

  // Design page.
  QDoubleSpinBox* design_target = nullptr;
  QPushButton* design_button = nullptr;
  QPushButton* allan_button = nullptr;
  AnalysisPanel::MeasuredGyroProvider provider;
  QLabel* design_status = nullptr;
  QTabWidget* pages = nullptr;
  PlotWidget* design_plot = nullptr;
  QStandardItemModel* design_table = nullptr;
  QFutureWatcher<DesignOutcome> design_watcher;
  std::atomic<bool> design_cancel{false};
  bench::CampaignDesign design;
  bench::DesignGridOptions design_grid;
  double design_target_deg = 0.1;  // the target of the design shown
};

AnalysisPanel::AnalysisPanel(QWidget* parent) : QWidget(parent), impl_(std::make_unique<Impl>()) {
  auto* form_box = new QGroupBox(tr("Parameters"));
  auto* form = new QFormLayout(form_box);
  for (int i = 0; i < kCount; ++i) {
    auto* spin = new QDoubleSpinBox;
    spin->setDecimals(kFields[i].decimals);
    // Latitude is signed; the rotation sense does not matter to the analysis but a plan may give it.
    spin->setRange(i == kLatitude || i == kRotation ? -kFields[i].max : 0.0, kFields[i].max);
    spin->setSuffix(QStringLiteral(" ") + QString::fromUtf8(kFields[i].unit));
    spin->setKeyboardTracking(false);
    form->addRow(tr(kFields[i].label) + QLatin1Char(':'), spin);
    impl_->spins[i] = spin;
    connect(spin, QOverload<double>::of(&QDoubleSpinBox::valueChanged), this, [this] {
      if (!impl_->filling) impl_->edited = true;
    });
  }
  auto* run = new QPushButton(tr("Recompute"));
  auto* reset = new QPushButton(tr("Reference set"));
  impl_->plan_button = new QPushButton(tr("Plan's values"));
  impl_->plan_button->setToolTip(tr("The parameters of the last campaign's plan (replaces your edits)"));
  impl_->plan_button->setEnabled(false);
  auto* buttons = new QHBoxLayout;
  buttons->addWidget(reset);
  buttons->addWidget(impl_->plan_button);
  buttons->addWidget(run);
  form->addRow(buttons);
  impl_->status = new QLabel;
  impl_->status->setWordWrap(true);
  form->addRow(impl_->status);

  impl_->plot = new PlotWidget;
  impl_->plot->setPlaceholderText(tr("Recompute runs the covariance analysis of these parameters"));
  // Plot and budget table share the tab's height at 1280x800: the legend goes beside the curves.
  impl_->plot->setLegendAtRight(true);
  // 200, not 260: with the budget's eight rows the tab then still fits a 1024 x 768 screen.
  impl_->plot->setMinimumPlotHeight(200);
  impl_->budget = new QStandardItemModel(this);
  auto* view = new QTableView;
  view->setModel(impl_->budget);
  view->setEditTriggers(QAbstractItemView::NoEditTriggers);
  view->horizontalHeader()->setSectionResizeMode(QHeaderView::ResizeToContents);
  view->verticalHeader()->hide();
  view->verticalHeader()->setDefaultSectionSize(view->fontMetrics().height() + 8);
  auto* right = new QSplitter(Qt::Vertical);
  right->addWidget(impl_->plot);
  right->addWidget(view);
  right->setStretchFactor(0, 3);
  impl_->view = view;
  impl_->split = right;
  // The design's controls head its page: the form on the left already fills 800 px of height.
  impl_->design_target = new QDoubleSpinBox;
  impl_->design_target->setDecimals(4);
  impl_->design_target->setRange(0.0001, 10.0);
  impl_->design_target->setValue(0.1);
  impl_->design_target->setSuffix(QStringLiteral(" deg"));
  impl_->design_target->setToolTip(tr("The true heading error (1σ) the campaign should reach"));
  auto* allan_button = new QPushButton(tr("Allan tab's fit"));
  allan_button->setToolTip(
      tr("Put the gyro terms fitted on the Allan tab (ARW, RRW, bias instability or "
         "Gauss-Markov) into the parameters on the left"));
  impl_->design_button = new QPushButton(tr("Design"));
  impl_->design_button->setToolTip(
      tr("Predicted σ for every algorithm over rotation rates 1-45 deg/s and fine "
         "alignment up to 900 s, and the shortest duration meeting the target"));
  impl_->design_status =
      new QLabel(tr("Design turns the parameters on the left into a campaign: the shortest "
                    "fine alignment meeting the target, per algorithm"));
  impl_->design_status->setWordWrap(true);
  auto* design_bar = new QHBoxLayout;
  design_bar->addWidget(new QLabel(tr("target heading σ:")));
  design_bar->addWidget(impl_->design_target);
  design_bar->addWidget(allan_button);
  design_bar->addWidget(impl_->design_button);
  auto* design_page = new QWidget;
  auto* design_layout = new QVBoxLayout(design_page);
  design_layout->setContentsMargins(0, 0, 0, 0);
  design_layout->addLayout(design_bar);
  design_layout->addWidget(impl_->design_status);
  impl_->design_plot = new PlotWidget;
  impl_->design_plot->setPlaceholderText(tr("Design runs the covariance analysis over a grid of rates and durations"));
  impl_->design_plot->setLegendAtRight(true);
  impl_->design_plot->setMinimumPlotHeight(200);
  impl_->design_table = new QStandardItemModel(this);
  auto* design_view = new QTableView;
  design_view->setModel(impl_->design_table);
  design_view->setEditTriggers(QAbstractItemView::NoEditTriggers);
  design_view->horizontalHeader()->setSectionResizeMode(QHeaderView::ResizeToContents);
  design_view->verticalHeader()->hide();
  design_view->horizontalHeader()->setStretchLastSection(true);
  auto* design_split = new QSplitter(Qt::Vertical);
  design_split->addWidget(impl_->design_plot);
  design_split->addWidget(design_view);
  design_split->setStretchFactor(0, 3);
  impl_->pages = new QTabWidget;
  impl_->pages->addTab(right, tr("Covariance and budget"));
  design_layout->addWidget(design_split, 1);
  impl_->pages->addTab(design_page, tr("Design"));
  auto* layout = new QHBoxLayout(this);
  layout->addWidget(form_box);
  layout->addWidget(impl_->pages, 1);

  connect(impl_->design_button, &QPushButton::clicked, this, &AnalysisPanel::runDesign);
  impl_->allan_button = allan_button;
  allan_button->setEnabled(false);
  connect(allan_button, &QPushButton::clicked, this, [this] { loadMeasuredGyro(); });
  connect(&impl_->design_watcher, &QFutureWatcher<DesignOutcome>::finished, this, [this] {
    const DesignOutcome out = impl_->design_watcher.result();
    impl_->design_button->setEnabled(true);
    if (!out.error.isEmpty()) {
      impl_->last_error = out.error;
      impl_->design_status->setText(tr("design failed: %1").arg(out.error));
      emit errorOccurred(tr("design failed: %1").arg(out.error));
      emit designFinished();
      return;
    }
    if (out.design.cancelled) return;
    impl_->design = out.design;
    showDesign();
    emit designFinished();
  });

  connect(run, &QPushButton::clicked, this, &AnalysisPanel::recompute);
  connect(reset, &QPushButton::clicked, this, [this] {
    setParameters(est::Parameters::reference());
    recompute();
  });
  connect(impl_->plan_button, &QPushButton::clicked, this, [this] {
    if (!impl_->plan) return;
    setParameters(*impl_->plan);
    recompute();
  });
  connect(&impl_->watcher, &QFutureWatcher<Outcome>::finished, this, [this] {
    const Outcome out = impl_->watcher.result();
    if (impl_->rerun) {
      impl_->rerun = false;
      recompute();
      return;
    }
    if (!out.error.isEmpty()) {
      impl_->last_error = out.error;
      impl_->status->setText(tr("covariance analysis failed: %1").arg(out.error));
      emit errorOccurred(out.error);
    } else {
      buildCovariancePlot(*impl_->plot, out.curves);
      impl_->status->setText(tr("covariance analysis done"));
    }
    emit analysisFinished();
  });
  setParameters(impl_->base);
  buildCovariancePlot(*impl_->plot, {});
}

AnalysisPanel::~AnalysisPanel() {
  impl_->design_cancel = true;
  impl_->design_watcher.waitForFinished();
  impl_->watcher.waitForFinished();
}

est::Parameters AnalysisPanel::parameters() const {
  est::Parameters p = impl_->base;
  for (int i = 0; i < kCount; ++i) *siOf(p, i) = impl_->spins[i]->value() * kFields[i].si_per_unit;
  // Keep the two-position turn inside a shortened run: the paper flips at T/2.
  if (p.schedule.flip_time + p.schedule.flip_duration >= p.schedule.duration)
    p.schedule.flip_time = 0.5 * (p.schedule.duration - p.schedule.flip_duration);
  return p;
}

void AnalysisPanel::setParameters(const est::Parameters& params) {
  impl_->base = params;
  est::Parameters p = params;
  impl_->filling = true;
  for (int i = 0; i < kCount; ++i) impl_->spins[i]->setValue(*siOf(p, i) / kFields[i].si_per_unit);
  impl_->filling = false;
  impl_->edited = false;
}

bool AnalysisPanel::offerPlanParameters(const est::Parameters& params) {
  impl_->plan = params;
  impl_->plan_button->setEnabled(true);
  if (impl_->edited) {
    impl_->status->setText(tr("your edited parameters are kept; \"Plan's values\" loads the campaign's"));
    return false;
  }
  setParameters(params);
  return true;
}

bool AnalysisPanel::isEdited() const {
  return impl_->edited;
}

QStandardItemModel* AnalysisPanel::budgetModel() const {
  return impl_->budget;
}
QTableView* AnalysisPanel::budgetView() const {
  return impl_->view;
}
PlotWidget* AnalysisPanel::plot() const {
  return impl_->plot;
}
bool AnalysisPanel::busy() const {
  return impl_->watcher.isRunning();
}
QString AnalysisPanel::lastError() const {
  return impl_->last_error;
}

QString AnalysisPanel::budgetSourceLabel(const std::string& source) {
  static const std::map<std::string, const char*> labels = {{"bias", "gyro turn-on bias"},
                                                            {"arw", "angle random walk"},
                                                            {"rrw", "rate random walk"},
                                                            {"markov", "Gauss-Markov bias (both parts)"},
                                                            {"markov_drive", "Gauss-Markov driving noise"},
                                                            {"markov_init", "Gauss-Markov initial value"},
                                                            {"total", "total (root sum of squares)"},
                                                            {"accel", "accelerometer bias"}};
  const auto it = labels.find(source);
  return it == labels.end() ? QString::fromStdString(source) : tr(it->second);
}

void AnalysisPanel::recompute() {
  const est::Parameters p = parameters();
  impl_->last_error.clear();
  impl_->budget->clear();
  impl_->budget->setHorizontalHeaderLabels(
      {tr("error source"), tr("static σ [deg]"), tr("rotating σ [deg]"), tr("two-position σ [deg]")});
  try {
    for (const est::BudgetLine& l : est::azimuthErrorBudget(p).lines()) {
      auto cell = [](double rad) {
        auto* i = new QStandardItem(QString::number(units::radToDeg(rad), 'g', 4));
        i->setData(units::radToDeg(rad), Qt::UserRole);
        i->setTextAlignment(Qt::AlignRight | Qt::AlignVCenter);
        return i;
      };
      // Operator words on the row; the budget's own name (nfbench budget's `source`) behind it.
      auto* source = new QStandardItem(budgetSourceLabel(l.source));
      source->setData(QString::fromStdString(l.source), Qt::UserRole);
      source->setToolTip(QString("nfbench budget: %1").arg(QString::fromStdString(l.source)));
      impl_->budget->appendRow({source, cell(l.static_sigma), cell(l.rotating_sigma), cell(l.two_position_sigma)});
    }
  } catch (const std::exception& e) {
    impl_->last_error = QString::fromStdString(e.what());
    impl_->status->setText(tr("error budget: %1").arg(impl_->last_error));
    emit errorOccurred(impl_->last_error);
  }
  {
    // Every budget line visible, the last one included: the plot takes the rest of the height.
    QTableView* v = impl_->view;
    const int table_h = v->horizontalHeader()->sizeHint().height() +
                        v->verticalHeader()->defaultSectionSize() * impl_->budget->rowCount() + 2 * v->frameWidth() + 4;
    // A minimum, not only a size: the splitter rescales sizes set while the tab was hidden.
    v->setMinimumHeight(table_h);
    const int total = std::max(impl_->split->height(), table_h * 3);
    impl_->split->setSizes({total - table_h, table_h});
  }
  if (impl_->watcher.isRunning()) {
    impl_->rerun = true;
    return;
  }
  impl_->status->setText(tr("computing the covariance analysis…"));
  impl_->watcher.setFuture(QtConcurrent::run(analyse, p, impl_->design_grid.coarse_s));
}

bool AnalysisPanel::applyMeasuredGyro(const bench::MeasuredGyroTerms& terms, const QString& source) {
  est::GyroErrorModel g;
  try {
    g = bench::gyroModelFromMeasuredTerms(terms, parameters().imu.gyro);
  } catch (const std::exception& e) {
    impl_->last_error = tr("%1: %2").arg(source, QString::fromStdString(e.what()));
    impl_->design_status->setText(impl_->last_error);
    emit errorOccurred(impl_->last_error);
    return false;
  }
  const std::pair<int, double> values[] = {
      {kArw, g.arw}, {kRrw, g.rrw}, {kMarkovSigma, g.markov_sigma}, {kMarkovTau, g.markov_tau}};
  for (const auto& [id, si] : values) impl_->spins[id]->setValue(si / kFields[id].si_per_unit);
  impl_->edited = true;
  impl_->last_error.clear();
  // An Allan curve cannot show a constant: the turn-on bias stays what the form had, and says so.
  impl_->design_status->setText(tr("gyro terms from %1; the turn-on bias σ %2 deg/h is the form's (an Allan curve "
                                   "cannot show it); Design or Recompute to use them")
                                    .arg(source)
                                    .arg(impl_->spins[kBias]->value()));
  return true;
}

void AnalysisPanel::setMeasuredGyroProvider(MeasuredGyroProvider provider) {
  impl_->provider = std::move(provider);
  impl_->allan_button->setEnabled(static_cast<bool>(impl_->provider));
}

bool AnalysisPanel::loadMeasuredGyro() {
  if (!impl_->provider) return false;
  bench::MeasuredGyroTerms terms;
  QString source, why;
  if (!impl_->provider(terms, source, why)) {
    impl_->last_error = why;
    impl_->design_status->setText(why);
    emit errorOccurred(why);
    return false;
  }
  return applyMeasuredGyro(terms, source);
}

void AnalysisPanel::setDesignGrid(const bench::DesignGridOptions& grid) {
  impl_->design_grid = grid;
}

void AnalysisPanel::setDesignTarget(double sigma_deg) {
  impl_->design_target->setValue(sigma_deg);
}
PlotWidget* AnalysisPanel::designPlot() const {
  return impl_->design_plot;
}
QStandardItemModel* AnalysisPanel::designModel() const {
  return impl_->design_table;
}
const bench::CampaignDesign& AnalysisPanel::lastDesign() const {
  return impl_->design;
}
bool AnalysisPanel::designBusy() const {
  return impl_->design_watcher.isRunning();
}

void AnalysisPanel::runDesign() {
  if (impl_->design_watcher.isRunning()) return;
  const est::Parameters p = parameters();
  const double target = impl_->design_target->value();
  impl_->design_target_deg = target;
  impl_->design_cancel = false;
  impl_->design_button->setEnabled(false);
  impl_->design_status->setText(tr("designing…"));
  impl_->pages->setCurrentIndex(1);
  QPointer<QLabel> status = impl_->design_status;
  bench::DesignGridOptions options = impl_->design_grid;
  options.threads = std::max(1, QThread::idealThreadCount());
  options.cancel = &impl_->design_cancel;
  // From the workers: the label is updated on the GUI thread, and not at all once it is gone.
  options.progress = [status](int done, int total) {
    QMetaObject::invokeMethod(
        status,
        [status, done, total] {
          if (status) status->setText(QObject::tr("designing… %1 of %2 analyses").arg(done).arg(total));
        },
        Qt::QueuedConnection);
  };
  impl_->design_watcher.setFuture(QtConcurrent::run([p, target, options] {
    DesignOutcome out;
    try {
      out.design = bench::designCampaign(p, target, options);
    } catch (const std::exception& e) {
      out.error = QString::fromStdString(e.what());
    }
    return out;
  }));
}

void AnalysisPanel::showDesign() {
  const double target = impl_->design_target_deg;
  buildDesignPlot(*impl_->design_plot, impl_->design, target);
  QStandardItemModel* t = impl_->design_table;
  t->clear();
  // Short headers: the seven numbers of a row fit the 1280-px window; the tooltips say the rest.
  t->setHorizontalHeaderLabels(
      {tr("algorithm"), tr("meets at [s]"), tr("rate [°/s]"), tr("σ [deg]"), tr("limit"), tr("best σ [deg] at")});
  const char* tips[] = {"",
                        "the shortest fine-alignment duration whose predicted true sigma meets the target",
                        "the rotation rate at that duration (continuous algorithms)",
                        "the predicted true heading sigma there",
                        "the largest line of the closed-form error budget there",
                        "the smallest sigma over the whole grid, with its duration and rate"};
  for (int c = 1; c < 6; ++c) t->horizontalHeaderItem(c)->setToolTip(tr(tips[c]));
  auto number = [](double v) {
    auto* i = new QStandardItem(QString::number(v, 'g', 4));
    i->setData(v, Qt::UserRole);
    i->setTextAlignment(Qt::AlignRight | Qt::AlignVCenter);
    return i;
  };
  QStringList met;
  for (const bench::DesignRecommendation& r : impl_->design.recommendations) {
    const QString name = QString::fromUtf8(est::algorithmName(r.algorithm).data(),
                                           static_cast<int>(est::algorithmName(r.algorithm).size()));
    QList<QStandardItem*> row{new QStandardItem(name)};
    if (r.meets) {
      // The fixed and two-position schedules do not turn continuously: no rate to choose.
      row << number(r.meets->fine_s)
          << (r.meets->rate_deg_s > 0.0 ? number(r.meets->rate_deg_s) : new QStandardItem("-"))
          << number(r.meets->sigma_deg) << new QStandardItem(QString::fromStdString(r.meets->limiting));
      met << tr("%1 in %2 s").arg(name).arg(r.meets->fine_s);
    } else {
      row << new QStandardItem(tr("not met")) << new QStandardItem() << new QStandardItem() << new QStandardItem();
    }
    QStandardItem* best = number(r.best.sigma_deg);
    best->setTextAlignment(Qt::AlignLeft | Qt::AlignVCenter);
    const QString sigma = QString::number(r.best.sigma_deg, 'g', 4);
    best->setText(r.best.rate_deg_s > 0.0 ? tr("%1 (%2 s, %3 °/s)").arg(sigma).arg(r.best.fine_s).arg(r.best.rate_deg_s)
                                          : tr("%1 (%2 s)").arg(sigma).arg(r.best.fine_s));
    row << best;
    t->appendRow(row);
  }
  QString status = met.isEmpty()
                       ? tr("no algorithm reaches %1° within %2 s").arg(target).arg(impl_->design_grid.max_fine_s)
                       : tr("%1° is reached by: %2").arg(target).arg(met.join(QStringLiteral("; ")));
  // The σ of an algorithm that finds no north is its prior coming back, not a result: say so, one
  // line per reason with the algorithms it holds for.
  std::vector<std::pair<std::string, QStringList>> no_north;
  for (const bench::DesignRecommendation& r : impl_->design.recommendations) {
    if (r.north_findable) continue;
    const QString name = QString::fromUtf8(est::algorithmName(r.algorithm).data(),
                                           static_cast<int>(est::algorithmName(r.algorithm).size()));
    auto same = std::find_if(no_north.begin(), no_north.end(), [&](const auto& g) { return g.first == r.reason; });
    if (same == no_north.end()) {
      no_north.push_back({r.reason, {name}});
    } else {
      same->second << name;
    }
  }
  for (const auto& [reason, names] : no_north)
    status +=
        QStringLiteral("\n") + names.join(QStringLiteral(", ")) + QStringLiteral(": ") + QString::fromStdString(reason);
  impl_->design_status->setText(status);
}

bool AnalysisPanel::exportPlot(const QString& path) {
  QString error;
  if (impl_->plot->renderTo(path, QSize(1000, 620), &error)) return true;
  impl_->last_error = error;
  emit errorOccurred(error);
  return false;
}

}  // namespace nf::ui
