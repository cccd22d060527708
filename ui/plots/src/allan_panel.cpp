#include "nf/ui/plots/allan_panel.h"

#include <QComboBox>
#include <QDoubleSpinBox>
#include <QFile>
#include <QFileDialog>
#include <QFileInfo>
#include <QHBoxLayout>
#include <QHeaderView>
#include <QLabel>
#include <QPushButton>
#include <QScrollArea>
#include <QScrollBar>
#include <QSpinBox>
#include <QSplitter>
#include <QStandardItemModel>
#include <QTableView>
#include <QVBoxLayout>

#include <algorithm>
#include <cmath>
#include <optional>

#include "nf/bench/allan_analysis.h"
#include "nf/bench/campaign_report.h"
#include "nf/bench/campaign_runner.h"
#include "nf/bench/trial_procedure.h"
#include "nf/core/units.h"
#include "nf/database/store.h"
#include "nf/ui/plots/action_line.h"
#include "nf/ui/plots/plot_widget.h"
#include "nf/ui/plots/report_plots.h"

namespace nf::ui {
namespace {

AllanSeries seriesOf(const QString& name, const std::vector<est::allan::Point>& pts) {
  AllanSeries s;
  s.name = name.toStdString();
  for (const est::allan::Point& p : pts) {
    s.tau_s.push_back(p.tau);
    s.adev.push_back(p.deviation);
    s.lo.push_back(p.lo);
    s.hi.push_back(p.hi);
  }
  return s;
}

}  // namespace

struct AllanPanel::Impl {
  std::vector<AllanSeries> shown;         // every curve on the plot
  std::vector<est::allan::Point> fitted;  // the one that is fitted (the last), in deg/h
  est::allan::FitOptions options;
  bench::AllanFit fit;  // range, selection, misfit, readings: bench::fitAllanCurve, as nfbench allan --fit
  bool fit_valid = false;
  QLabel* warnings = nullptr;
  QScrollArea* warnings_area = nullptr;
  QSplitter* split = nullptr;
  QTableView* terms_view = nullptr;
  QString fit_error;   // why the shown curve has no fit ("" when it has one)
  QString fit_detail;  // the fit's own reason behind fit_error (the warning line's tooltip)
  QString last_error;
  QLabel* source = nullptr;
  ActionLine* action = nullptr;  // what the last export or load did, where the operator pressed it
  PlotWidget* plot = nullptr;
  QStandardItemModel* terms = nullptr;
};

AllanPanel::AllanPanel(QWidget* parent) : QWidget(parent), impl_(std::make_unique<Impl>()) {
  // Datasheet terms only by default: quantization and rate ramp are rarely resolved by a bench run.
  impl_->options.quantization = false;
  impl_->options.rate_ramp = false;
  impl_->source = new QLabel(tr("No data loaded"));
  impl_->warnings = new QLabel;
  impl_->warnings->setWordWrap(true);
  impl_->warnings->setAlignment(Qt::AlignLeft | Qt::AlignTop);
  // Information, in the window's text colour: red is for what the operator must act on, and
  // nothing a fit says asks that (a short record, a model that does not follow the curve).
  // The notes scroll rather than set the window's minimum height.
  impl_->warnings_area = new QScrollArea;
  impl_->warnings_area->setWidget(impl_->warnings);
  impl_->warnings_area->setWidgetResizable(true);
  impl_->warnings_area->setFrameShape(QFrame::NoFrame);
  impl_->warnings_area->viewport()->setBackgroundRole(QPalette::Window);
  impl_->warnings_area->setSizePolicy(QSizePolicy::Preferred, QSizePolicy::Ignored);
  // ...but its first line always shows: with no height at all the splitter hid why the terms table
  // is empty (the plot gives way for it).
  impl_->warnings_area->setMinimumHeight(impl_->warnings->fontMetrics().lineSpacing() + 4);
  impl_->plot = new PlotWidget;
  // The terms table under it and the tab within a 1024 x 768 screen's room.
  impl_->plot->setMinimumPlotHeight(240);
  impl_->plot->setPlaceholderText(tr("No Allan curve yet: open a rate file, or run a campaign with east-gyro curves"));
  impl_->terms = new QStandardItemModel(this);
  auto* view = new QTableView;
  view->setModel(impl_->terms);
  view->setEditTriggers(QAbstractItemView::NoEditTriggers);
  view->horizontalHeader()->setSectionResizeMode(QHeaderView::ResizeToContents);
  view->verticalHeader()->hide();
  // The notes beside the terms table, in the room its five columns leave: under it they had a
  // one-line pane at 1024 x 768, where two notes of two lines each were cut through.
  impl_->terms_view = view;
  auto* under_plot = new QWidget;
  auto* beside = new QHBoxLayout(under_plot);
  beside->setContentsMargins(0, 0, 0, 0);
  beside->addWidget(view);
  beside->addWidget(impl_->warnings_area, 1);
  auto* split = new QSplitter(Qt::Vertical);
  impl_->split = split;
  split->addWidget(impl_->plot);
  split->addWidget(under_plot);
  split->setStretchFactor(0, 3);
  // File input: the sample rate, unit and column of a rate record are not in the file itself.
  auto* bar = new QHBoxLayout;
  auto* open = new QPushButton(tr("Open rate file…"));
  auto* rate = new QDoubleSpinBox;
  rate->setRange(0.001, 1e6);
  rate->setValue(100.0);
  rate->setSuffix(QStringLiteral(" Hz"));
  auto* unit = new QComboBox;
  // RateUnit's values are the positions of units::kRateUnits (bench/allan_analysis.h).
  for (const units::RateUnit& u : units::kRateUnits)
    unit->addItem(QString::fromUtf8(u.name.data(), static_cast<int>(u.name.size())));
  auto* column = new QSpinBox;
  column->setRange(1, 1000);
  column->setPrefix(tr("column "));
  auto* export_plot = new QPushButton(tr("Export plot…"));
  auto* export_terms = new QPushButton(tr("Export terms…"));
  bar->addWidget(open);
  bar->addWidget(new QLabel(tr("sample rate:")));
  bar->addWidget(rate);
  bar->addWidget(new QLabel(tr("unit:")));
  bar->addWidget(unit);
  bar->addWidget(column);
  bar->addStretch(1);
  bar->addWidget(export_plot);
  bar->addWidget(export_terms);
  connect(open, &QPushButton::clicked, this, [this, rate, unit, column] {
    const QString path =
        QFileDialog::getOpenFileName(this, tr("Open rate record"), QString(),
                                     tr("Text or CSV (*.csv *.txt *.dat);;float64 (*.bin *.f64);;All files (*)"));
    if (!path.isEmpty())
      loadRateFile(path, column->value(), rate->value(), static_cast<RateUnit>(unit->currentIndex()));
  });
  connect(export_plot, &QPushButton::clicked, this, [this] {
    const QString path = QFileDialog::getSaveFileName(this, tr("Export Allan plot"), QStringLiteral("allan.png"),
                                                      tr("PNG (*.png);;SVG (*.svg);;PDF (*.pdf)"));
    if (!path.isEmpty()) exportPlot(path);
  });
  connect(export_terms, &QPushButton::clicked, this, [this] {
    const QString path = QFileDialog::getSaveFileName(this, tr("Export noise terms"), QStringLiteral("allan-terms.csv"),
                                                      tr("CSV (*.csv)"));
    if (!path.isEmpty()) exportTerms(path);
  });
  impl_->action = new ActionLine;
  auto* layout = new QVBoxLayout(this);
  layout->addLayout(bar);
  layout->addWidget(impl_->action);
  layout->addWidget(impl_->source);
  layout->addWidget(split, 1);
  buildAllanPlot(*impl_->plot, {}, {});
}

AllanPanel::~AllanPanel() = default;

void AllanPanel::fail(const QString& message) {
  impl_->last_error = message;
  impl_->action->showError(message);
  emit errorOccurred(message);
}

void AllanPanel::succeed(const QString& message) {
  impl_->action->showDone(message);
  emit noticeOccurred(message);
}

QString AllanPanel::actionText() const {
  return impl_->action->shownText();
}

void AllanPanel::setRateData(const QString& name, const std::vector<double>& rate, double sample_rate_hz,
                             RateUnit unit) {
  impl_->shown.clear();
  impl_->fitted.clear();
  try {
    const double k = bench::degPerHourPer(unit);
    std::vector<double> deg_h(rate.size());
    for (size_t i = 0; i < rate.size(); ++i) deg_h[i] = rate[i] * k;
    // Octave τ, the estimator's defaults, spikes left in: the curve the campaign stores.
    bench::AllanCurveOptions options;
    options.taus.spacing = bench::TauSpacing::kOctave;
    impl_->fitted = bench::allanCurve(deg_h, sample_rate_hz, options).points;
  } catch (const std::exception& e) {
    fail(QString::fromStdString(e.what()));
  }
  impl_->shown.push_back(seriesOf(name, impl_->fitted));
  impl_->source->setText(tr("%1: %2 samples at %3 Hz").arg(name).arg(rate.size()).arg(sample_rate_hz));
  refit();
}

bool AllanPanel::loadRateFile(const QString& path, int column, double sample_rate_hz, RateUnit unit) {
  try {
    const QString suffix = QFileInfo(path).suffix().toLower();
    bench::RateRecordSource source;
    source.path = path.toStdString();
    source.binary = suffix == QLatin1String("bin") || suffix == QLatin1String("f64");
    source.column = column;
    const std::vector<double> rate = bench::readRateRecord(source, sample_rate_hz);
    setRateData(QFileInfo(path).fileName(), rate, sample_rate_hz, unit);
  } catch (const std::exception& e) {
    fail(QString::fromStdString(e.what()));
    return false;
  }
  return impl_->last_error.isEmpty();
}

bool AllanPanel::loadTrialEastGyro(const QString& db_path, long long trial_id, const QString& plan_dir) {
  try {
    db::OpenMode mode;
    mode.create_if_missing = false;
    mode.read_only = true;
    const db::Store store = db::Store::open(db_path.toStdString(), mode);
    const std::optional<db::TrialRow> row = store.trial(trial_id);
    const std::optional<db::StoredResult> result = store.trialResult(trial_id);
    if (!row || !result) {
      fail(tr("%1: trial %2 does not exist or has no result").arg(db_path).arg(trial_id));
      return false;
    }
    const std::optional<est::Algorithm> algorithm = est::algorithmFromName(row->algorithm);
    if (!algorithm) {
      fail(tr("%1: trial %2: unknown algorithm '%3'")
               .arg(db_path)
               .arg(trial_id)
               .arg(QString::fromStdString(row->algorithm)));
      return false;
    }
    const bench::StoredReport sr = bench::loadStoredReport(store, row->campaign_id);
    const est::Parameters params = bench::planParameters(sr.plan, plan_dir.toStdString());
    const bench::TrialSpec spec{row->index, 0, row->azimuth_deg, *algorithm, row->repeat};
    const bench::TrialResult r = bench::reprocessTrial(bench::trialSettings(sr.plan, params, spec),
                                                       store.readRecording(trial_id), bench::coarseStartSeq(*result));
    const bool at_rest = !r.east_rate_static.empty();
    const std::vector<double>& east = at_rest ? r.east_rate_static : r.east_rate_compensated;
    if (east.size() < bench::kAllanMinSamples) {
      fail(tr("%1: trial %2 gives only %3 east-gyro samples").arg(db_path).arg(trial_id).arg(east.size()));
      return false;
    }
    impl_->last_error.clear();
    setRateData(tr("trial %1 (%2) east gyro, %3")
                    .arg(trial_id)
                    .arg(QString::fromStdString(row->algorithm))
                    .arg(at_rest ? tr("at rest") : tr("compensated")),
                east, sr.plan.devices.imu.sample_rate_hz, RateUnit::kRadPerSecond);
  } catch (const std::exception& e) {
    fail(QString::fromStdString(e.what()));
    return false;
  }
  return true;  // the curve is shown; whether it could be fitted is fitValid() and the warning line
}

bool AllanPanel::loadStoredCurves(const QString& db_path, long long campaign_id) {
  try {
    db::OpenMode mode;
    mode.create_if_missing = false;
    mode.read_only = true;
    const db::Store store = db::Store::open(db_path.toStdString(), mode);
    std::optional<db::RowId> id;
    if (campaign_id > 0) id = campaign_id;
    const bench::StoredReport sr = bench::loadStoredReport(store, id);
    if (sr.allan.empty()) {
      // Not an error: a campaign stores its east-gyro curves when it completes, so a stopped or
      // running one has none yet. Said on the panel, not in the event log.
      impl_->last_error.clear();
      impl_->source->setText(tr("%1, campaign %2: no Allan curves stored yet (a campaign stores them when it "
                                "completes)")
                                 .arg(db_path)
                                 .arg(sr.campaign_id));
      return false;
    }
    impl_->shown = allanSeriesFromRows(sr.allan);
    impl_->fitted = allanPointsFromSeries(impl_->shown.back());
    impl_->source->setText(tr("%1, campaign %2: stored east-gyro curves (fit: %3)")
                               .arg(db_path)
                               .arg(sr.campaign_id)
                               .arg(QString::fromStdString(impl_->shown.back().name)));
  } catch (const std::exception& e) {
    fail(QString::fromStdString(e.what()));
    return false;
  }
  impl_->last_error.clear();
  refit();
  return true;  // the curves are shown; whether they could be fitted is fitValid() and the warning line
}

void AllanPanel::fitTermsTableWidth() {
  // The table as wide as its columns (and its scroll bar), the notes take the rest of the row.
  QTableView* view = impl_->terms_view;
  view->resizeColumnsToContents();
  view->setFixedWidth(view->horizontalHeader()->length() + 2 * view->frameWidth() +
                      view->verticalScrollBar()->sizeHint().width());
}

void AllanPanel::setFitOptions(const est::allan::FitOptions& options) {
  impl_->options = options;
  refit();
}
const est::allan::FitOptions& AllanPanel::fitOptions() const {
  return impl_->options;
}
const std::vector<est::allan::Point>& AllanPanel::fittedCurve() const {
  return impl_->fitted;
}
const est::allan::ModelFit& AllanPanel::model() const {
  return impl_->fit.model;
}
QString AllanPanel::warningText() const {
  return impl_->warnings->text();
}
QString AllanPanel::warningDetail() const {
  return impl_->warnings->toolTip();
}
const est::allan::NoiseFit& AllanPanel::fit() const {
  return impl_->fit.model.fit;
}
bool AllanPanel::measuredGyroTerms(bench::MeasuredGyroTerms& terms, QString& why) const {
  if (!impl_->fit_valid) {
    why = impl_->fit_error.isEmpty() ? tr("the Allan tab has no fitted curve") : impl_->fit_error;
    return false;
  }
  std::string reason;
  if (bench::measuredGyroTerms(impl_->fit, bench::RateUnit::kDegPerHour, terms, reason)) return true;
  why = QString::fromStdString(reason);
  return false;
}

QString AllanPanel::sourceText() const {
  return impl_->source->text();
}

bool AllanPanel::fitValid() const {
  return impl_->fit_valid;
}
QStandardItemModel* AllanPanel::termsModel() const {
  return impl_->terms;
}
PlotWidget* AllanPanel::plot() const {
  return impl_->plot;
}
QString AllanPanel::lastError() const {
  return impl_->last_error;
}

void AllanPanel::refit() {
  impl_->fit_valid = false;
  impl_->fit_error.clear();
  impl_->fit_detail.clear();
  impl_->fit = {};
  std::vector<AllanFitLine> lines;
  if (!impl_->fitted.empty()) {
    try {
      impl_->fit = bench::fitAllanCurve(impl_->fitted, impl_->options);
      impl_->fit_valid = true;
      lines.push_back({impl_->shown.empty() ? std::string("fit") : impl_->shown.back().name, impl_->fit.model.fit});
    } catch (const std::exception& e) {
      // Not a load error: the curve is still worth seeing (a short record has too few clusters
      // for a fit, not a wrong curve). Said on the panel's warning line, not as an error: every
      // short demo campaign would otherwise end with an error in the event log. Operator words on
      // the line, the fit's own reason behind it (tooltip, and a design asking for the fit:
      // measuredGyroTerms).
      impl_->fit_error = QString::fromStdString(bench::unfittableCurveText(impl_->fitted.size()));
      impl_->fit_detail = QString::fromStdString(e.what());
    }
  }
  buildAllanPlot(*impl_->plot, impl_->shown, lines);

  impl_->terms->clear();
  impl_->terms->setHorizontalHeaderLabels({tr("term"), tr("value"), tr("low"), tr("high"), tr("unit")});
  impl_->warnings->clear();
  if (!impl_->fit_valid) {
    impl_->warnings->setText(impl_->fit_error);
    impl_->warnings->setToolTip(impl_->fit_detail.isEmpty() ? impl_->fit_error : impl_->fit_detail);
    fitTermsTableWidth();
    return;
  }
  const est::allan::ModelFit& model = impl_->fit.model;
  // The operator's words on the line, the fit's own (the CLI's warnings) behind them.
  QStringList notes;
  for (const std::string& n : bench::allanFitNotes(model)) notes << QString::fromStdString(n);
  QStringList warn;
  for (const std::string& w : model.warnings) warn << QString::fromStdString(w);
  impl_->warnings->setText(notes.join(QLatin1Char('\n')));
  impl_->warnings->setToolTip(warn.join(QLatin1Char('\n')));
  auto cell = [](double v) {
    auto* i = new QStandardItem(QString::number(v, 'g', 4));
    i->setData(v, Qt::UserRole);
    i->setTextAlignment(Qt::AlignRight | Qt::AlignVCenter);
    return i;
  };
  // The curve is in deg/h with τ in s; the terms in the datasheet units the bench names.
  for (const bench::DatasheetTerm& t : bench::datasheetTerms(model, bench::RateUnit::kDegPerHour)) {
    auto* name = new QStandardItem(QString::fromUtf8(t.label));
    auto* unit = new QStandardItem(QString::fromUtf8(t.shown_unit));
    const double k = t.shown_per_unit;
    if (t.resolved && !t.record_too_short) {
      impl_->terms->appendRow({name, cell(t.value * k), cell(t.lo * k), cell(t.hi * k), unit});
    } else {
      impl_->terms->appendRow({name, new QStandardItem(QString::fromUtf8(bench::termStatusText(t))),
                               new QStandardItem(), cell(t.hi * k), unit});
    }
  }
  // The misfit is always shown; the threshold sits in the "high" column.
  impl_->terms->appendRow(
      {new QStandardItem(tr("reduced χ²")), cell(model.reduced_chi_square), new QStandardItem(),
       cell(model.misfit_threshold),
       new QStandardItem(model.misfit ? QString::fromUtf8(bench::kMisfitText) : QStringLiteral("1"))});
  impl_->terms->appendRow({new QStandardItem(tr("fitted τ range")), cell(model.tau_lo), new QStandardItem(),
                           cell(model.tau_hi), new QStandardItem(QStringLiteral("s"))});
  fitTermsTableWidth();
}

bool AllanPanel::exportPlot(const QString& path) {
  QString error;
  if (impl_->plot->renderTo(path, QSize(1000, 620), &error)) {
    succeed(tr("Allan plot exported to %1").arg(QFileInfo(path).absoluteFilePath()));
    return true;
  }
  fail(error);
  return false;
}

bool AllanPanel::exportTerms(const QString& path) {
  QFile f(path);
  if (!f.open(QIODevice::WriteOnly | QIODevice::Truncate)) {
    fail(tr("%1: cannot write").arg(path));
    return false;
  }
  QString text = QStringLiteral("term,value,lo,hi,unit\n");
  for (int r = 0; r < impl_->terms->rowCount(); ++r) {
    QStringList cells;
    for (int c = 0; c < impl_->terms->columnCount(); ++c) {
      const QStandardItem* i = impl_->terms->item(r, c);
      const QVariant v = i->data(Qt::UserRole);
      cells << (v.isValid() ? QString::number(v.toDouble(), 'g', 17) : (i ? i->text() : QString()));
    }
    text += cells.join(QLatin1Char(',')) + QLatin1Char('\n');
  }
  if (f.write(text.toUtf8()) < 0 || !f.flush()) {
    fail(tr("%1: cannot write: %2").arg(path, f.errorString()));
    return false;
  }
  succeed(tr("Noise terms exported to %1").arg(QFileInfo(path).absoluteFilePath()));
  return true;
}

}  // namespace nf::ui
