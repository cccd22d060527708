// The Results tab: a campaign of the bench's file or of the lab store, its RMS table and bars, the
// trials, convergence and error-against-azimuth views. Opening the lab store is
// results_panel_lab.cpp, the exports results_panel_export.cpp; the plots themselves are built in
// report_plots.cpp.
#include "nf/ui/plots/results_panel.h"

#include <QCheckBox>
#include <QComboBox>
#include <QDir>
#include <QFile>
#include <QFileDialog>
#include <QFileInfo>
#include <QFutureWatcher>
#include <QHBoxLayout>
#include <QHeaderView>
#include <QInputDialog>
#include <QLabel>
#include <QLineEdit>
#include <QPushButton>
#include <QSettings>
#include <QSplitter>
#include <QStandardItemModel>
#include <QTabWidget>
#include <QTableView>
#include <QVBoxLayout>
#include <QtConcurrent/QtConcurrentRun>

#include <algorithm>
#include <cmath>
#include <optional>
#include <set>

#include "nf/bench/campaign_report.h"
#include "nf/bench/lab_report.h"
#include "nf/database/pg/lab_store.h"
#include "nf/database/store.h"
#include "nf/ui/plots/action_line.h"
#include "nf/ui/plots/plot_widget.h"
#include "nf/ui/plots/report_plots.h"
#include "results_panel_impl.h"

namespace nf::ui {

using namespace results_detail;

ResultsPanel::ResultsPanel(QWidget* parent) : QWidget(parent), impl_(std::make_unique<Impl>()) {
  auto* top = new QHBoxLayout;
  impl_->title = new QLabel(tr("No database open"));
  // One line that gives way: a long campaign name or unit line must neither widen the window past
  // the screen nor make it taller (the whole text is the tooltip).
  impl_->title->setSizePolicy(QSizePolicy::Ignored, QSizePolicy::Preferred);
  impl_->campaigns = new QComboBox;
  impl_->campaigns->setMinimumContentsLength(24);
  // At 1024 px the entry is elided ("completed – …"): the whole of it is the tooltip.
  connect(impl_->campaigns, &QComboBox::currentTextChanged, impl_->campaigns, &QWidget::setToolTip);
  auto* reload = new QPushButton(tr("Reload"));
  reload->setToolTip(tr("Read the window's database again (File > Open database chooses it)"));
  auto* export_report = new QPushButton(tr("Export report…"));
  export_report->setToolTip(tr("CSV, Markdown or HTML, chosen by the file suffix"));
  auto* export_plots = new QPushButton(tr("Export plots…"));
  export_plots->setToolTip(tr("All plots of this campaign as PNG, SVG and PDF into a directory"));
  impl_->source = new QComboBox;
  impl_->source->addItems({tr("This bench's database"), tr("Lab store…")});
  impl_->source->setToolTip(
      tr("This bench's database is the window's (File > Open database). The lab store is the lab's PostgreSQL "
         "database every bench publishes to (File > Publish to lab store), read-only here; its raw recordings "
         "stay on each bench's file"));
  impl_->bench_filter = new QComboBox;
  impl_->unit_filter = new QComboBox;
  impl_->bench_filter->setToolTip(tr("Only this bench's campaigns"));
  impl_->unit_filter->setToolTip(tr("Only the campaigns of this unit under test (its serial)"));
  impl_->lab_bar = new QWidget;
  auto* lab_layout = new QHBoxLayout(impl_->lab_bar);
  lab_layout->setContentsMargins(0, 0, 0, 0);
  lab_layout->addWidget(new QLabel(tr("Bench:")));
  lab_layout->addWidget(impl_->bench_filter);
  lab_layout->addWidget(new QLabel(tr("Unit:")));
  lab_layout->addWidget(impl_->unit_filter);
  impl_->lab_bar->hide();
  top->addWidget(impl_->source);
  top->addWidget(impl_->lab_bar);
  top->addWidget(new QLabel(tr("Campaign:")));
  top->addWidget(impl_->campaigns);
  top->addWidget(reload);
  top->addStretch(1);

  impl_->rms = new QStandardItemModel(this);
  impl_->trials = new QStandardItemModel(this);
  impl_->trials->setSortRole(kValueRole);
  impl_->timing = new QStandardItemModel(this);
  impl_->bars = new PlotWidget;
  impl_->convergence = new PlotWidget;
  impl_->azimuth = new PlotWidget;

  auto* rms_view = new QTableView;
  rms_view->setModel(impl_->rms);
  rms_view->setEditTriggers(QAbstractItemView::NoEditTriggers);
  rms_view->horizontalHeader()->setSectionResizeMode(QHeaderView::ResizeToContents);
  impl_->rms_view = rms_view;
  // Qwt's own minimum (axes, title, legend at their hints) would leave the table one row.
  impl_->bars->setMinimumHeight(220);
  // Likewise the other pages' plots: a campaign's legend (a line per trial on the convergence plot)
  // set the tab's minimum height, and the window's, beyond what a 1024 x 768 screen leaves it.
  impl_->convergence->setMinimumPlotHeight(250);
  impl_->azimuth->setMinimumPlotHeight(250);
  impl_->bars->setPlaceholderText(tr("No campaign in this database yet"));
  impl_->convergence->setPlaceholderText(tr("No completed trial to show"));
  impl_->azimuth->setPlaceholderText(tr("No completed trial to show"));
  impl_->log_scale = new QCheckBox(tr("log RMS axis"));
  impl_->log_scale->setChecked(true);
  impl_->log_scale->setToolTip(tr("The 95 % interval of a few trials spans decades; a linear axis cuts it at the top"));
  auto* bars_box = new QWidget;
  auto* bars_layout = new QVBoxLayout(bars_box);
  bars_layout->setContentsMargins(0, 0, 0, 0);
  bars_layout->addWidget(impl_->log_scale, 0, Qt::AlignRight);
  bars_layout->addWidget(impl_->bars, 1);
  auto* rms_tab = new QSplitter(Qt::Vertical);
  impl_->rms_split = rms_tab;
  rms_tab->addWidget(rms_view);
  rms_tab->addWidget(bars_box);
  rms_tab->setStretchFactor(1, 3);

  auto* trials_view = new QTableView;
  trials_view->setModel(impl_->trials);
  trials_view->setEditTriggers(QAbstractItemView::NoEditTriggers);
  trials_view->setSortingEnabled(true);
  trials_view->verticalHeader()->hide();
  trials_view->horizontalHeader()->setSectionResizeMode(QHeaderView::ResizeToContents);
  impl_->trials_view = trials_view;

  // The trials' timing without a latch: the reports' table, a row per such trial.
  auto* timing_tab = new QWidget;
  auto* timing_layout = new QVBoxLayout(timing_tab);
  impl_->timing_note = new QLabel;
  impl_->timing_note->setWordWrap(true);
  auto* timing_view = new QTableView;
  timing_view->setModel(impl_->timing);
  timing_view->setEditTriggers(QAbstractItemView::NoEditTriggers);
  timing_view->verticalHeader()->hide();
  timing_view->horizontalHeader()->setSectionResizeMode(QHeaderView::ResizeToContents);
  timing_layout->addWidget(impl_->timing_note);
  timing_layout->addWidget(timing_view, 1);

  auto* conv_tab = new QWidget;
  auto* conv_layout = new QVBoxLayout(conv_tab);
  auto* conv_bar = new QHBoxLayout;
  impl_->convergence_algorithm = new QComboBox;
  impl_->convergence_quantity = new QComboBox;
  impl_->convergence_quantity->addItems({tr("heading error"), tr("heading of the table zero")});
  conv_bar->addWidget(new QLabel(tr("Algorithm:")));
  conv_bar->addWidget(impl_->convergence_algorithm);
  conv_bar->addWidget(new QLabel(tr("Show:")));
  conv_bar->addWidget(impl_->convergence_quantity);
  conv_bar->addStretch(1);
  conv_layout->addLayout(conv_bar);
  conv_layout->addWidget(impl_->convergence, 1);

  auto* tabs = new QTabWidget;
  tabs->addTab(rms_tab, tr("RMS per algorithm × azimuth"));
  tabs->addTab(trials_view, tr("Trials"));
  tabs->addTab(timing_tab, tr("Timing"));
  tabs->addTab(conv_tab, tr("Convergence"));
  tabs->addTab(impl_->azimuth, tr("Error against azimuth"));
  buildUnits(tabs);

  auto* layout = new QVBoxLayout(this);
  layout->addLayout(top);
  // The title on a line of its own: beside the source, the filters and the campaign list it
  // would be cut to a few characters.
  {
    // A multi-unit campaign's unit picker on the title's line: a line of its own made the window
    // taller than a 1280 x 800 screen.
    auto* title_row = new QHBoxLayout;
    title_row->addWidget(impl_->title, 1);
    title_row->addWidget(impl_->unit_bar, 0);
    layout->addLayout(title_row);
  }
  impl_->action = new ActionLine;
  layout->addWidget(impl_->action);
  layout->addWidget(tabs, 1);

  connect(reload, &QPushButton::clicked, this, &ResultsPanel::reload);
  connect(impl_->source, QOverload<int>::of(&QComboBox::activated), this, [this](int i) {
    if (i == 0) {
      if (impl_->lab && !impl_->db_path.isEmpty()) setDatabase(impl_->db_path);
      return;
    }
    bool ok = false;
    const QString uri = QInputDialog::getText(
        this, tr("Open the lab store"),
        tr("Lab store (postgresql://USER@HOST[:PORT]/DBNAME; the password comes from ~/.pgpass, a service file or "
           "PGPASSWORD):"),
        QLineEdit::Normal, QSettings().value(kLabUriKey).toString(), &ok);
    if (!ok || uri.trimmed().isEmpty()) {
      const QSignalBlocker block(impl_->source);
      impl_->source->setCurrentIndex(impl_->lab ? 1 : 0);
      return;
    }
    openLabStoreInBackground(uri.trimmed());
  });
  for (QComboBox* filter : {impl_->bench_filter, impl_->unit_filter}) {
    connect(filter, QOverload<int>::of(&QComboBox::activated), this, [this](int) { showCampaign(0); });
  }
  connect(impl_->campaigns, QOverload<int>::of(&QComboBox::activated), this,
          [this](int i) { showCampaign(impl_->campaigns->itemData(i).toLongLong()); });
  connect(impl_->convergence_algorithm, QOverload<int>::of(&QComboBox::currentIndexChanged), this,
          [this](int i) { showConvergenceFor(i); });
  connect(impl_->convergence_quantity, QOverload<int>::of(&QComboBox::currentIndexChanged), this,
          [this](int) { showConvergenceFor(impl_->convergence_algorithm->currentIndex()); });
  connect(impl_->log_scale, &QCheckBox::toggled, this, [this](bool on) {
    if (impl_->report) buildRmsBars(*impl_->bars, impl_->report->report, on);
  });
  connect(export_report, &QPushButton::clicked, this, [this] {
    if (!impl_->report) return;
    // "nfbench-campaign-3-report.html" beside the database: named for what it holds.
    const QFileInfo db(impl_->db_path);
    const QString suggested = db.dir().filePath(
        QString("%1-campaign-%2-report.html").arg(db.completeBaseName()).arg(impl_->report->campaign_id));
    const QString path = QFileDialog::getSaveFileName(this, tr("Export report"), suggested,
                                                      tr("HTML (*.html);;Markdown (*.md);;CSV (*.csv)"));
    if (!path.isEmpty()) exportReport(path);
  });
  connect(export_plots, &QPushButton::clicked, this, [this] {
    if (!impl_->report) return;
    const QString dir = QFileDialog::getExistingDirectory(this, tr("Export plots into"));
    if (dir.isEmpty()) return;
    for (const QString& f : {QStringLiteral("png"), QStringLiteral("svg"), QStringLiteral("pdf")})
      if (!exportPlots(dir, f, false)) return;
    succeed(tr("Plots exported to %1 (PNG, SVG and PDF)").arg(QFileInfo(dir).absoluteFilePath()));
  });
  top->addWidget(export_report);
  top->addWidget(export_plots);
}

ResultsPanel::~ResultsPanel() = default;

const bench::StoredReport* ResultsPanel::report() const {
  return impl_->report ? &*impl_->report : nullptr;
}
QStandardItemModel* ResultsPanel::rmsModel() const {
  return impl_->rms;
}
QStandardItemModel* ResultsPanel::trialsModel() const {
  return impl_->trials;
}

QStandardItemModel* ResultsPanel::timingModel() const {
  return impl_->timing;
}
PlotWidget* ResultsPanel::barsPlot() const {
  return impl_->bars;
}
PlotWidget* ResultsPanel::convergencePlot() const {
  return impl_->convergence;
}
PlotWidget* ResultsPanel::azimuthPlot() const {
  return impl_->azimuth;
}
QComboBox* ResultsPanel::campaignList() const {
  return impl_->campaigns;
}
QCheckBox* ResultsPanel::logScaleBox() const {
  return impl_->log_scale;
}
QComboBox* ResultsPanel::sourceList() const {
  return impl_->source;
}
QComboBox* ResultsPanel::benchFilter() const {
  return impl_->bench_filter;
}
QComboBox* ResultsPanel::unitFilter() const {
  return impl_->unit_filter;
}
bool ResultsPanel::showsLabStore() const {
  return impl_->lab != nullptr;
}
QString ResultsPanel::lastError() const {
  return impl_->last_error;
}

void ResultsPanel::fail(const QString& message) {
  impl_->last_error = message;
  impl_->action->showError(message);
  emit errorOccurred(message);
}

void ResultsPanel::succeed(const QString& message) {
  impl_->action->showDone(message);
  emit noticeOccurred(message);
}

QString ResultsPanel::actionText() const {
  return impl_->action->shownText();
}

bool ResultsPanel::setDatabase(const QString& path) {
  try {
    db::OpenMode mode;
    mode.create_if_missing = false;
    mode.read_only = true;
    impl_->store.emplace(db::Store::open(path.toStdString(), mode));
  } catch (const std::exception& e) {
    impl_->store.reset();
    fail(QString::fromStdString(e.what()));
    return false;
  }
  impl_->db_path = path;
  impl_->lab.reset();
  impl_->lab_bar->hide();
  {
    const QSignalBlocker block(impl_->source);
    impl_->source->setCurrentIndex(0);
  }
  if (!showCampaign(0)) return false;
  // An older file is read through a migrated copy: said once per file, not at every reopen (the
  // window reopens its database after each run).
  if (impl_->store->readsMigratedCopy() && impl_->copy_noticed != path) {
    impl_->copy_noticed = path;
    succeed(QString::fromStdString(impl_->store->migratedCopyNotice()));
  }
  return true;
}

void ResultsPanel::fillCampaignList(long long shown_id) {
  const QSignalBlocker block(impl_->campaigns);
  impl_->campaigns->clear();
  if (impl_->lab) {
    // The lab's campaigns in time order, each with its bench: ids are the lab store's own.
    for (const db::CampaignRecord& c : bench::selectCampaigns(*impl_->lab, impl_->selection())) {
      QString label =
          QStringLiteral("%1 — %2 UTC — %3 — bench %4")
              .arg(QString::fromStdString(c.name), dateOf(c.provenance.started_utc),
                   QString::fromLatin1(db::toString(c.status)), QString::fromStdString(c.provenance.bench_id));
      if (!c.provenance.uut_serial.empty()) label += " — " + QString::fromStdString(c.provenance.uut_serial);
      impl_->campaigns->addItem(label, static_cast<qlonglong>(c.id));
      if (c.id == shown_id) impl_->campaigns->setCurrentIndex(impl_->campaigns->count() - 1);
    }
    impl_->campaigns->setToolTip(impl_->campaigns->currentText());  // signals are blocked here
    return;
  }
  for (const db::CampaignRecord& c : impl_->store->campaigns()) {
    // Date, time, status and unit tell campaigns of the same plan apart.
    QString label =
        QStringLiteral("#%1 %2 — %3 UTC — %4")
            .arg(c.id)
            .arg(QString::fromStdString(c.name), dateOf(c.created_utc), QString::fromLatin1(db::toString(c.status)));
    if (!c.provenance.uut_serial.empty()) label += " — " + QString::fromStdString(c.provenance.uut_serial);
    if (!c.units.empty()) label += " — " + tr("%1 units").arg(c.units.size());
    impl_->campaigns->addItem(label, static_cast<qlonglong>(c.id));
    if (c.id == shown_id) impl_->campaigns->setCurrentIndex(impl_->campaigns->count() - 1);
  }
  impl_->campaigns->setToolTip(impl_->campaigns->currentText());
}

bool ResultsPanel::showCampaign(long long id) {
  if (!impl_->shown()) {
    fail(tr("no database open"));
    return false;
  }
  try {
    std::optional<db::RowId> wanted;
    if (id > 0) wanted = id;
    if (impl_->lab && !wanted) {
      // The latest of the filters' selection, not of the whole lab.
      const std::vector<db::CampaignRecord> selected = bench::selectCampaigns(*impl_->lab, impl_->selection());
      if (selected.empty()) {
        impl_->report.reset();
        fillUnits();
        fillCampaignList(0);
        impl_->title->setText(tr("No campaign of this bench and unit in the lab store"));
        fail(tr("lab store '%1': no campaign matches the selection").arg(impl_->lab_uri));
        return false;
      }
      wanted = selected.back().id;
    }
    if (!impl_->lab && !wanted && !impl_->shown()->latestCampaignId()) {
      // A new database before its first run: nothing to show, and nothing for the operator to
      // act on (it was a red error in the event log at every launch on a fresh file).
      impl_->report.reset();
      fillUnits();
      fillCampaignList(0);
      impl_->title->setText(tr("No campaign in this database yet: the first run stores one here"));
      impl_->last_error.clear();
      return false;
    }
    impl_->report.emplace(bench::loadStoredReport(*impl_->shown(), wanted));
    // The same campaign again (a reload, a unit picked) keeps its unit; another starts at unit 1.
    bench::StoredReport& loaded = *impl_->report;
    if (loaded.campaign_id != impl_->shown_id || impl_->unit >= static_cast<int>(loaded.units.size())) impl_->unit = 0;
    if (!loaded.units.empty()) loaded.report = loaded.units[static_cast<std::size_t>(impl_->unit)].report;
  } catch (const std::exception& e) {
    impl_->report.reset();
    fillUnits();
    fail(QString::fromStdString(e.what()));
    return false;
  }
  const bench::StoredReport& sr = *impl_->report;
  const bench::Report& r = sr.report;
  impl_->shown_id = sr.campaign_id;

  fillCampaignList(sr.campaign_id);
  fillUnits();
  impl_->title->setText(tr("%1 — %2 trials, reference: %3")
                            .arg(QString::fromStdString(r.info.campaign_name))
                            .arg(r.trials.size())
                            .arg(QString::fromUtf8(db::toString(r.info.reference))) +
                        // Several units: the unit bar beside the title names the picked unit, its model and verdict.
                        (bench::unitUnderTestNote(r.info).empty() || !sr.units.empty()
                             ? QString()
                             : "   " + QString::fromStdString(bench::unitUnderTestNote(r.info))) +
                        (impl_->lab
                             ? tr("   Lab store %1 (read-only; raw recordings and the Allan tab: on the bench's file)")
                                   .arg(impl_->lab_uri)
                             : QString()));
  impl_->title->setToolTip(impl_->title->text());

  // RMS table: the same cells as formatRmsTable (nfbench report).
  impl_->rms->clear();
  QStringList columns;
  for (double az : r.azimuths_deg) columns << tr("az %1°").arg(az);
  columns << tr("all") << tr("n") << tr("predicted σ [deg]");
  impl_->rms->setHorizontalHeaderLabels(columns);
  QStringList rows;
  for (est::Algorithm a : r.algorithms) {
    QList<QStandardItem*> items;
    for (size_t c = 0; c <= r.azimuths_deg.size(); ++c) {
      const std::optional<double> az =
          c < r.azimuths_deg.size() ? std::optional<double>(r.azimuths_deg[c]) : std::nullopt;
      const bench::ReportRow* row = bench::findRow(r, a, az);
      auto* item = new QStandardItem;
      if (row) {
        item->setText(QStringLiteral("%1 [%2, %3]").arg(num(row->rms_deg), num(row->rms_lo_deg), num(row->rms_hi_deg)));
        item->setData(row->rms_deg, kValueRole);
        item->setToolTip(tr("RMS heading error [deg] of %1 trials with its 95 % interval").arg(row->n));
      } else {
        item->setText(QStringLiteral("—"));
      }
      item->setTextAlignment(Qt::AlignRight | Qt::AlignVCenter);
      items << item;
    }
    const bench::ReportRow* all = bench::findRow(r, a, std::nullopt);
    auto* n = new QStandardItem(all ? QString::number(all->n) : QStringLiteral("0"));
    if (all) n->setData(all->n, kValueRole);
    auto* pred = new QStandardItem(all ? num(all->predicted_sigma_deg) : QStringLiteral("—"));
    if (all) pred->setData(all->predicted_sigma_deg, kValueRole);
    items << n << pred;
    impl_->rms->appendRow(items);
    rows << algName(a);
  }
  impl_->rms->setVerticalHeaderLabels(rows);
  {
    // Every algorithm's row visible (at most the four of them): the bar chart takes the rest.
    QTableView* v = impl_->rms_view;
    const int table_h = v->horizontalHeader()->sizeHint().height() +
                        v->verticalHeader()->defaultSectionSize() * impl_->rms->rowCount() + 2 * v->frameWidth() + 2;
    const int total = std::max(impl_->rms_split->height(), table_h * 3);
    impl_->rms_split->setSizes({table_h, total - table_h});
  }

  // Per-trial list.
  impl_->trials->clear();
  // Two-line headers: on one line the headers set the columns' widths, and at 1280 px the verdict
  // was off the right edge behind a horizontal scroll (seen under Xvfb).
  impl_->trials->setHorizontalHeaderLabels({tr("trial"), tr("database\nid"), tr("algorithm"), tr("azimuth\n[deg]"),
                                            tr("repeat"), tr("status"), tr("heading\nerror [deg]"),
                                            tr("reported\nσ [deg]"), tr("predicted\nσ [deg]"), tr("converge\ntime [s]"),
                                            tr("verdict")});
  for (const bench::TrialOutcome& t : r.trials) {
    const bool done = t.status == bench::OutcomeStatus::kCompleted;
    // Every cell carries a sort key (numbers as numbers, so trial 10 sorts after trial 9).
    auto cell = [](const QString& s, const QVariant& v = {}) {
      auto* i = new QStandardItem(s);
      i->setData(v.isValid() ? v : QVariant(s), kValueRole);
      return i;
    };
    const auto verdict = r.verdicts.find(t.index);
    impl_->trials->appendRow(
        {cell(QString::number(trialNumber(t.index)), trialNumber(t.index)),
         cell(QString::fromStdString(t.trial_id), QString::fromStdString(t.trial_id).toLongLong()),
         cell(algName(t.algorithm)), cell(QString::number(t.azimuth_deg), t.azimuth_deg),
         cell(QString::number(t.repeat + 1), t.repeat + 1),
         cell(QString::fromStdString(std::string(bench::outcomeStatusName(t.status)))),
         cell(done ? num(t.heading_error_deg, 4) : QStringLiteral("—"),
              done ? QVariant(t.heading_error_deg) : QVariant()),
         cell(done ? num(t.heading_sigma_deg, 4) : QStringLiteral("—")),
         cell(done ? num(t.predicted_sigma_deg, 4) : QStringLiteral("—")),
         cell(t.converge_time_s ? num(*t.converge_time_s, 0) : QStringLiteral("—"),
              t.converge_time_s ? QVariant(*t.converge_time_s) : QVariant(1e300)),
         cell(verdict != r.verdicts.end() ? QString::fromStdString(std::string(bench::verdictName(verdict->second)))
                                          : QStringLiteral("—"))});
  }

  // The database id is the trial number's tooltip, not a column: with it the eleven columns ran
  // past a 1024 px window's right edge, and beside "trial" it was the number an operator
  // mistook for the trial's (the model keeps it, for the exports and the sort).
  impl_->trials_view->setColumnHidden(1, true);
  for (int row = 0; row < impl_->trials->rowCount(); ++row) {
    impl_->trials->item(row, 0)->setToolTip(tr("database id %1").arg(impl_->trials->item(row, 1)->text()));
  }

  showTiming(r);
  buildRmsBars(*impl_->bars, r, impl_->log_scale->isChecked());
  buildHeadingErrorVsAzimuth(*impl_->azimuth, r);
  {
    const QSignalBlocker block(impl_->convergence_algorithm);
    impl_->convergence_algorithm->clear();
    for (est::Algorithm a : r.algorithms) impl_->convergence_algorithm->addItem(algName(a));
  }
  showConvergenceFor(0);
  impl_->last_error.clear();
  if (!impl_->lab) emit campaignShown(sr.campaign_id);
  return true;
}

void ResultsPanel::showTiming(const bench::Report& r) {
  const bench::ReportTable t = bench::timingTable(r);
  impl_->timing->clear();
  // Two-line headers, as the Trials table's, so the columns fit the tab's width.
  QStringList header;
  for (const std::string& h : t.header) {
    QString text = QString::fromStdString(h);
    const int space = text.indexOf(' ');
    if (space > 0 && text.size() > 8) text[space] = '\n';
    header << text;
  }
  impl_->timing->setHorizontalHeaderLabels(header);
  for (const std::vector<std::string>& row : t.rows) {
    QList<QStandardItem*> items;
    for (std::size_t c = 0; c < row.size(); ++c) {
      auto* item = new QStandardItem(QString::fromStdString(row[c]));
      if (c < t.numeric.size() && t.numeric[c]) item->setTextAlignment(Qt::AlignRight | Qt::AlignVCenter);
      items << item;
    }
    impl_->timing->appendRow(items);
  }
  impl_->timing_note->setText(
      t.rows.empty() ? tr("Every trial of this campaign had the table's latch: its angle is on IMU time exactly, and "
                          "there is no timing to show.")
                     : tr("Trials whose table angle was put on IMU time without a latch (placed: at each poll's round "
                          "trip middle, during steady rotation on the line through the polls; last-sample: on the "
                          "sample read before the poll). Timing cost: the heading error the timing may add, 1σ, "
                          "included in the predicted σ."));
}

void ResultsPanel::showConvergenceFor(int algorithm_row) {
  if (!impl_->report || !impl_->shown()) return;
  const bench::Report& r = impl_->report->report;
  if (algorithm_row < 0 || algorithm_row >= static_cast<int>(r.algorithms.size())) {
    impl_->convergence->clear();
    return;
  }
  const est::Algorithm a = r.algorithms[algorithm_row];
  const auto quantity = impl_->convergence_quantity->currentIndex() == 1 ? ConvergenceQuantity::kHeading
                                                                         : ConvergenceQuantity::kHeadingError;
  buildConvergencePlot(*impl_->convergence, a, loadTrialSeries(impl_->seriesOf(), r, a), quantity,
                       r.info.converge_threshold_deg);
}

void ResultsPanel::reload() {
  if (impl_->shown()) showCampaign(impl_->shown_id);
}

}  // namespace nf::ui
