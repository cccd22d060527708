// The Results tab's units (docs/desktop-app.md "Several units"): a campaign of several units shows
// the picked unit's report (its RMS table, trials, plots and verdict, loadStoredReport's for that
// unit) and the units side by side, each with its verdict, in "Units compared".
#include <QComboBox>
#include <QHBoxLayout>
#include <QHeaderView>
#include <QLabel>
#include <QSignalBlocker>
#include <QStandardItemModel>
#include <QTabWidget>
#include <QTableView>

#include <string>

#include "nf/bench/campaign_report.h"
#include "nf/ui/plots/results_panel.h"
#include "results_panel_impl.h"

namespace nf::ui {

using namespace results_detail;

namespace {

QString verdictColour(const bench::CampaignVerdict& v) {
  if (v.fail > 0 || v.word == "FAIL" || v.word == "STOPPED") return QStringLiteral("#b00000");
  if (v.marginal > 0) return QStringLiteral("#a06000");
  return QStringLiteral("#008000");
}

}  // namespace

void ResultsPanel::buildUnits(QTabWidget* tabs) {
  impl_->tabs = tabs;
  impl_->unit_bar = new QWidget;
  auto* bar = new QHBoxLayout(impl_->unit_bar);
  bar->setContentsMargins(0, 0, 0, 0);
  impl_->unit_picker = new QComboBox;
  impl_->unit_picker->setObjectName("results_unit_picker");
  impl_->unit_picker->setToolTip(
      tr("The unit whose RMS table, trials, plots and verdict this tab shows; \"Units compared\" has them all"));
  impl_->unit_verdict = new QLabel;
  impl_->unit_verdict->setObjectName("results_unit_verdict");
  impl_->unit_verdict->setTextFormat(Qt::RichText);
  // As wide as its text: beside the title at 1024 px (and at 1280 px with a long title) an ignored
  // width cut the verdict's counts off (seen under Xvfb); the title gives way instead.
  impl_->unit_verdict->setSizePolicy(QSizePolicy::Preferred, QSizePolicy::Preferred);
  auto* caption = new QLabel(tr("Showing unit:"));
  caption->setBuddy(impl_->unit_picker);
  bar->addWidget(caption);
  bar->addWidget(impl_->unit_picker);
  bar->addSpacing(12);
  bar->addWidget(impl_->unit_verdict, 1);
  impl_->unit_bar->hide();
  connect(impl_->unit_picker, qOverload<int>(&QComboBox::activated), this, [this](int unit) { showUnit(unit); });

  impl_->units = new QStandardItemModel(this);
  auto* view = new QTableView;
  view->setObjectName("units_compared");
  view->setModel(impl_->units);
  view->setEditTriggers(QAbstractItemView::NoEditTriggers);
  view->setSelectionBehavior(QAbstractItemView::SelectRows);
  view->verticalHeader()->hide();
  view->horizontalHeader()->setSectionResizeMode(QHeaderView::ResizeToContents);
  view->horizontalHeader()->setStretchLastSection(true);
  view->setToolTip(tr("Double-click a unit to show its results"));
  // A unit's row opens its own results, as the picker does.
  connect(view, &QTableView::doubleClicked, this, [this](const QModelIndex& index) {
    if (showUnit(index.row())) impl_->tabs->setCurrentIndex(0);
  });
  impl_->units_tab = tabs->addTab(view, tr("Units compared"));
  tabs->setTabVisible(impl_->units_tab, false);
}

QComboBox* ResultsPanel::unitPicker() const {
  return impl_->unit_picker;
}
QLabel* ResultsPanel::unitVerdictLabel() const {
  return impl_->unit_verdict;
}
QStandardItemModel* ResultsPanel::unitsModel() const {
  return impl_->units;
}
QTabWidget* ResultsPanel::viewTabs() const {
  return impl_->tabs;
}
int ResultsPanel::shownUnit() const {
  return impl_->unit;
}

bool ResultsPanel::showUnit(int unit) {
  if (!impl_->report || unit < 0 || unit >= static_cast<int>(impl_->report->units.size())) return false;
  if (unit == impl_->unit) return true;
  impl_->unit = unit;
  // Read again through loadStoredReport's unit (the same numbers `nfbench report --unit` gives).
  return showCampaign(impl_->shown_id);
}

void ResultsPanel::fillUnits() {
  const bench::StoredReport* sr = impl_->report ? &*impl_->report : nullptr;
  const bool several = sr != nullptr && !sr->units.empty();
  impl_->unit_bar->setVisible(several);
  if (!several && impl_->tabs->currentIndex() == impl_->units_tab) impl_->tabs->setCurrentIndex(0);
  impl_->tabs->setTabVisible(impl_->units_tab, several);
  impl_->units->clear();
  {
    const QSignalBlocker block(impl_->unit_picker);
    impl_->unit_picker->clear();
  }
  if (!several) {
    impl_->unit_verdict->clear();
    return;
  }
  {
    const QSignalBlocker block(impl_->unit_picker);
    for (const bench::UnitReport& u : sr->units) {
      impl_->unit_picker->addItem(
          QStringLiteral("%1 · %2").arg(u.unit.unit + 1).arg(QString::fromStdString(u.unit.serial)));
    }
    impl_->unit_picker->setCurrentIndex(impl_->unit);
  }
  const bench::UnitReport& me = sr->units[static_cast<std::size_t>(impl_->unit)];
  const QString head = QString::fromStdString(me.verdict.word);
  const QString counts = QString::fromStdString(bench::campaignVerdictCounts(me.verdict));
  impl_->unit_verdict->setText(
      tr("model %1 · verdict <span style='color:%2'><b>%3</b></span> — %4")
          .arg(me.unit.model.empty() ? tr("not given") : QString::fromStdString(me.unit.model).toHtmlEscaped(),
               verdictColour(me.verdict), head.toHtmlEscaped(), counts.toHtmlEscaped()));
  impl_->unit_verdict->setToolTip(
      tr("Unit %1 (%2): %3 — %4").arg(me.unit.unit + 1).arg(QString::fromStdString(me.unit.serial), head, counts));

  // The units side by side: the numbers of formatUnitComparison (`nfbench report` of the campaign).
  QStringList columns{tr("unit"), tr("serial"), tr("model")};
  const std::vector<est::Algorithm>& algorithms = sr->plan.algorithms;
  for (est::Algorithm a : algorithms) columns << tr("%1\nRMS [deg] (n)").arg(algName(a));
  columns << tr("verdict");
  impl_->units->setHorizontalHeaderLabels(columns);
  for (const bench::UnitReport& u : sr->units) {
    QList<QStandardItem*> items;
    auto* number = new QStandardItem(QString::number(u.unit.unit + 1));
    number->setData(u.unit.unit + 1, kValueRole);
    number->setTextAlignment(Qt::AlignRight | Qt::AlignVCenter);
    items << number << new QStandardItem(QString::fromStdString(u.unit.serial))
          << new QStandardItem(QString::fromStdString(u.unit.model));
    for (est::Algorithm a : algorithms) {
      const bench::ReportRow* all = bench::findRow(u.report, a, std::nullopt);
      auto* cell = new QStandardItem;
      if (all != nullptr && all->n > 0) {
        cell->setText(QStringLiteral("%1 [%2, %3] (%4)")
                          .arg(num(all->rms_deg), num(all->rms_lo_deg), num(all->rms_hi_deg))
                          .arg(all->n));
        cell->setData(all->rms_deg, kValueRole);
        cell->setToolTip(
            tr("RMS heading error [deg] of unit %1's %2 trials of %3, all azimuths, with its 95 % interval")
                .arg(u.unit.unit + 1)
                .arg(all->n)
                .arg(algName(a)));
      } else {
        cell->setText(QStringLiteral("—"));
      }
      cell->setTextAlignment(Qt::AlignRight | Qt::AlignVCenter);
      items << cell;
    }
    auto* verdict = new QStandardItem(QStringLiteral("%1 (%2)").arg(
        QString::fromStdString(u.verdict.word), QString::fromStdString(bench::campaignVerdictCounts(u.verdict))));
    verdict->setForeground(QColor(verdictColour(u.verdict)));
    items << verdict;
    impl_->units->appendRow(items);
  }
}

}  // namespace nf::ui
