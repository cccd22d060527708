// Several units on one table, from the desktop app (docs/desktop-app.md "Several units"): a
// four-unit simulated campaign started from the window, its units scanned into the unit dialog
// with real key events, ends with every unit's results in the store; the queue, the Live tab and
// the Results tab show each unit as the store has it; every unit's event line carries its unit.
// A single-unit plan shows none of it.
#include <gtest/gtest.h>

#include <QApplication>
#include <QComboBox>
#include <QDialogButtonBox>
#include <QFile>
#include <QLabel>
#include <QLineEdit>
#include <QPushButton>
#include <QSignalSpy>
#include <QStandardItemModel>
#include <QTabWidget>
#include <QTableView>
#include <QTest>

#include <algorithm>
#include <cmath>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "gui_test_support.h"
#include "nf/bench/campaign_plan.h"
#include "nf/bench/campaign_report.h"
#include "nf/bench/campaign_runner.h"
#include "nf/database/store.h"
#include "nf/ui/bench_worker.h"
#include "nf/ui/campaign_panel.h"
#include "nf/ui/event_log_panel.h"
#include "nf/ui/live_panel.h"
#include "nf/ui/main_window.h"
#include "nf/ui/plots/plot_widget.h"
#include "nf/ui/plots/results_panel.h"
#include "nf/ui/unit_dialog.h"

namespace {

using namespace nf_gui_test;  // NOLINT(google-build-using-namespace): the suite's shared helpers
using nf::ui::UnitUnderTestDialog;
using UnitState = TrialQueueModel::UnitState;

const std::string kUnitsExample = std::string(NF_EXAMPLES_DIR) + "/units-campaign.json";

// The example's four units on their shared bus, over a campaign short enough for a test: two
// azimuths, two algorithms, one repeat, 30 s of fine alignment (as the tiny campaign).
nf::bench::CampaignPlan shortUnitsPlan() {
  nf::bench::CampaignPlan plan = nf::bench::loadCampaignPlan(kUnitsExample);
  plan.azimuths_deg = {0.0, 90.0};
  plan.repeats = 1;
  plan.algorithms = {nf::est::Algorithm::kFixed, nf::est::Algorithm::kTwoPosition};
  plan.durations.settle_s = 1.0;
  plan.durations.coarse_s = 10.0;
  plan.durations.fine_s = 30.0;
  plan.two_position.flip_time_s = 15.0;
  plan.two_position.flip_duration_s = 9.0;
  plan.devices.simulation.speed = 0.0;  // max
  return plan;
}

nf::db::Store openStore(const QString& path) {
  nf::db::OpenMode mode;
  mode.read_only = true;
  return nf::db::Store::open(path.toStdString(), mode);
}

// Types `text` into the focused widget and presses Enter, as a barcode scanner does.
void scan(const QString& text) {
  QWidget* focused = QApplication::focusWidget();
  ASSERT_NE(focused, nullptr);
  QTest::keyClicks(focused, text);
  QTest::keyClick(QApplication::focusWidget(), Qt::Key_Return);
}

class GuiUnits : public GuiTest {
 protected:
  // Runs the short four-unit plan from the window: Start, the unit dialog answered by a scanner
  // (SCAN-1..4), the run to its end.
  void runFromTheWindow(MainWindow& window) {
    UnitUnderTestDialog::rememberOperator("A. Lab");
    window.campaignPanel()->setPlan(shortUnitsPlan());
    ASSERT_TRUE(window.campaignPanel()->plan().has_value())
        << window.campaignPanel()->validationMessage().toStdString();
    QSignalSpy ended(&window, &MainWindow::campaignEnded);
    bool dialog_seen = false;
    onNextModal<UnitUnderTestDialog>([&dialog_seen](UnitUnderTestDialog* d) {
      dialog_seen = true;
      [d] {
        ASSERT_EQ(d->unitCount(), 4);
        // The offscreen platform has no window manager to activate the dialog (under X it is).
        QApplication::setActiveWindow(d);
        ASSERT_TRUE(QTest::qWaitForWindowActive(d));
        EXPECT_TRUE(d->serialField(0)->hasFocus())
            << (QApplication::focusWidget() ? QApplication::focusWidget()->objectName().toStdString() + " " +
                                                  QApplication::focusWidget()->metaObject()->className()
                                            : std::string("none"));
        for (int u = 0; u < 4; ++u) scan(QString("SCAN-%1").arg(u + 1));
      }();
      // Enter on the last unit's serial started the campaign; a dialog still open failed the test.
      EXPECT_FALSE(d->isVisible()) << d->problem().toStdString();
      if (d->isVisible()) d->reject();
    });
    window.campaignPanel()->startButton()->click();
    ASSERT_TRUE(dialog_seen);
    ASSERT_TRUE(window.campaignPanel()->isRunning());
    ASSERT_TRUE(ended.wait(120000));
    ASSERT_TRUE(ended.at(0).at(0).toBool()) << window.campaignPanel()->progressLabel()->text().toStdString();
  }
};

TEST_F(GuiUnits, AFourUnitCampaignRunFromTheWindowStoresEveryUnitsResults) {
  options_.unit_prompt = MainWindowOptions::UnitPrompt::kAlways;
  MainWindow window(options_);
  window.resize(1280, 800);
  window.show();
  // Every state the queue showed for the units while the campaign ran.
  std::set<std::pair<int, int>> seen;  // (unit, state)
  const TrialQueueModel* queue = window.campaignPanel()->queue();
  QObject::connect(queue, &QAbstractItemModel::dataChanged, [&](const QModelIndex& from, const QModelIndex& to) {
    for (int row = from.row(); row <= to.row(); ++row) {
      const QVariantList states =
          queue->index(row, TrialQueueModel::kUnits).data(TrialQueueModel::kUnitStatesRole).toList();
      for (int u = 0; u < states.size(); ++u) seen.insert({u, states[u].toInt()});
    }
  });
  ASSERT_NO_FATAL_FAILURE(runFromTheWindow(window));

  const nf::db::Store store = openStore(options_.db_path);
  const nf::bench::StoredReport stored = nf::bench::loadStoredReport(store);
  const auto campaign = store.campaign(stored.campaign_id);
  ASSERT_TRUE(campaign.has_value());
  // The scanned serials are the campaign's units, in plan order.
  ASSERT_EQ(campaign->units.size(), 4u);
  for (int u = 0; u < 4; ++u) EXPECT_EQ(campaign->units[u].serial, "SCAN-" + std::to_string(u + 1));
  EXPECT_EQ(campaign->provenance.operator_name, "A. Lab");
  // Every unit has its own finished row of every plan trial.
  const std::size_t trials = nf::bench::planTrials(stored.plan).size();
  ASSERT_EQ(trials, 4u);
  std::vector<int> finished(4, 0);
  for (const nf::db::TrialRow& row : store.trials(stored.campaign_id)) {
    ASSERT_GE(row.unit, 0);
    ASSERT_LT(row.unit, 4);
    if (row.status == nf::db::TrialStatus::kFinished) ++finished[static_cast<std::size_t>(row.unit)];
  }
  for (int u = 0; u < 4; ++u)
    EXPECT_EQ(finished[static_cast<std::size_t>(u)], static_cast<int>(trials)) << "unit " << u;
  ASSERT_EQ(stored.units.size(), 4u);

  // The queue: each unit's state was running, then finished; each unit's columns are the store's.
  for (int u = 0; u < 4; ++u) {
    EXPECT_TRUE(seen.count({u, static_cast<int>(UnitState::kRunning)})) << "unit " << u << " never shown running";
  }
  nf::ui::TrialQueueModel* q = window.campaignPanel()->queue();
  EXPECT_FALSE(window.campaignPanel()->queueView()->isColumnHidden(TrialQueueModel::kUnits));
  for (int u = 0; u < 4; ++u) {
    q->setShownUnit(u);
    const nf::bench::Report& r = stored.units[static_cast<std::size_t>(u)].report;
    ASSERT_EQ(r.trials.size(), trials);
    for (const nf::bench::TrialOutcome& t : r.trials) {
      SCOPED_TRACE("unit " + std::to_string(u) + " trial " + std::to_string(t.index));
      const QVariantList states =
          q->index(t.index, TrialQueueModel::kUnits).data(TrialQueueModel::kUnitStatesRole).toList();
      ASSERT_EQ(states.size(), 4);
      EXPECT_EQ(states[u].toInt(), static_cast<int>(UnitState::kFinished));
      EXPECT_EQ(q->index(t.index, TrialQueueModel::kStatus).data().toString(), "completed");
      EXPECT_EQ(q->index(t.index, TrialQueueModel::kError).data(Qt::UserRole).toDouble(), t.heading_error_deg);
      EXPECT_EQ(q->index(t.index, TrialQueueModel::kVerdict).data().toString().toStdString(),
                std::string(nf::bench::verdictName(r.verdicts.at(t.index))));
    }
  }

  // The Live tab lists the units; each unit's samples were kept, and a pick shows that unit's.
  nf::ui::LivePanel* live = window.livePanel();
  live->drain();
  EXPECT_FALSE(live->unitBar()->isHidden());
  ASSERT_EQ(live->unitPicker()->count(), 4);
  EXPECT_EQ(live->unitPicker()->itemText(2), "3 · SCAN-3");
  std::vector<std::vector<QPointF>> headings;
  for (int u = 0; u < 4; ++u) {
    emit live->unitPicker()->activated(u);
    EXPECT_EQ(live->shownUnit(), u);
    EXPECT_EQ(q->shownUnit(), u) << "the queue follows the Live tab's unit";
    EXPECT_GT(live->samplesSeen(), 100u * 30u);
    EXPECT_TRUE(live->trialLabel().startsWith("trial 4 of 4"));
    headings.push_back(live->headingPlot()->points("heading of table zero"));
    EXPECT_FALSE(headings.back().empty());
  }
  // Independent error draws: the units' estimates of the last trial differ.
  EXPECT_NE(headings[0], headings[1]);

  // The unit bars cost the window no height: no taller than the window of a single unit's run.
  {
    MainWindowOptions single = options_;
    single.db_path = dir_.filePath("single.db");
    single.unit_prompt = MainWindowOptions::UnitPrompt::kNever;
    MainWindow one(single);
    one.resize(1280, 800);
    one.show();
    QSignalSpy one_ended(&one, &MainWindow::campaignEnded);
    one.campaignPanel()->startButton()->click();
    ASSERT_TRUE(one_ended.wait(60000));
    EXPECT_LE(window.minimumSizeHint().height(), one.minimumSizeHint().height());
  }
  EXPECT_EQ(window.height(), 800);

  // Every stored event about a unit reached the event log with its unit, and names it.
  // (A unit's trial events are shown as they happen and stored with its result, so the units'
  // lines interleave differently: the same lines, not the same order across units.)
  using Lines = std::vector<std::pair<int, std::string>>;
  Lines stored_lines, shown_lines;
  for (const nf::db::StoredEvent& e : store.events(stored.campaign_id)) {
    if (e.event.unit) stored_lines.emplace_back(*e.event.unit, e.event.message);
  }
  for (const nf::ui::EventLogPanel::Line& l : window.eventLog()->lines()) {
    if (l.unit) shown_lines.emplace_back(*l.unit, l.message.toStdString());
  }
  EXPECT_GE(stored_lines.size(), 4u * trials * 2u);  // each unit's trial started and finished
  Lines sorted_stored = stored_lines, sorted_shown = shown_lines;
  std::stable_sort(sorted_stored.begin(), sorted_stored.end());
  std::stable_sort(sorted_shown.begin(), sorted_shown.end());
  EXPECT_EQ(sorted_shown, sorted_stored);
  for (const auto& [unit, message] : shown_lines) {
    EXPECT_EQ(message.rfind("unit " + std::to_string(unit + 1) + " (SCAN-" + std::to_string(unit + 1) + ")", 0), 0u)
        << message;
  }
  // A new window shows the same history from the database, in its order.
  MainWindow again(options_);
  Lines history;
  for (const nf::ui::EventLogPanel::Line& l : again.eventLog()->lines()) {
    if (l.unit) history.emplace_back(*l.unit, l.message.toStdString());
  }
  EXPECT_EQ(history, stored_lines);
}

TEST_F(GuiUnits, TheUnitPickerSwitchesWhatResultsShowsToThatUnitsStoredReport) {
  options_.unit_prompt = MainWindowOptions::UnitPrompt::kAlways;
  MainWindow window(options_);
  window.resize(1280, 800);
  window.show();
  ASSERT_NO_FATAL_FAILURE(runFromTheWindow(window));
  const nf::db::Store store = openStore(options_.db_path);
  nf::ui::ResultsPanel* results = window.resultsPanel();
  ASSERT_NE(results->report(), nullptr) << results->lastError().toStdString();
  const long long id = results->report()->campaign_id;
  EXPECT_FALSE(results->unitPicker()->isHidden());
  ASSERT_EQ(results->unitPicker()->count(), 4);

  std::vector<double> all_rms;  // unit u's RMS of its first algorithm over all azimuths
  for (int u = 3; u >= 0; --u) {
    SCOPED_TRACE("unit " + std::to_string(u));
    emit results->unitPicker()->activated(u);
    ASSERT_EQ(results->shownUnit(), u);
    const nf::bench::StoredReport expected = nf::bench::loadStoredReport(store, id, u);
    const nf::bench::Report& r = expected.report;
    // The title names the unit, the verdict line gives its verdict.
    const std::string serial = "SCAN-" + std::to_string(u + 1);
    EXPECT_TRUE(results->unitVerdictLabel()->text().contains(
        QString::fromStdString(expected.units[static_cast<std::size_t>(u)].verdict.word)));
    EXPECT_EQ(results->report()->report.info.unit_under_test.serial, serial);
    // The RMS table: the unit's own numbers.
    const QStandardItemModel* rms = results->rmsModel();
    ASSERT_EQ(rms->rowCount(), static_cast<int>(r.algorithms.size()));
    for (const nf::bench::ReportRow& row : r.rows) {
      const int line =
          static_cast<int>(std::find(r.algorithms.begin(), r.algorithms.end(), row.algorithm) - r.algorithms.begin());
      const int column =
          row.azimuth_deg ? static_cast<int>(std::find(r.azimuths_deg.begin(), r.azimuths_deg.end(), *row.azimuth_deg) -
                                             r.azimuths_deg.begin())
                          : static_cast<int>(r.azimuths_deg.size());
      EXPECT_DOUBLE_EQ(rms->data(rms->index(line, column), nf::ui::ResultsPanel::kValueRole).toDouble(), row.rms_deg);
    }
    all_rms.push_back(nf::bench::findRow(r, r.algorithms.front(), std::nullopt)->rms_deg);
    // The trials: the unit's heading errors, by database id.
    const QStandardItemModel* trials = results->trialsModel();
    ASSERT_EQ(trials->rowCount(), static_cast<int>(r.trials.size()));
    for (int i = 0; i < trials->rowCount(); ++i) {
      const std::string trial_id = trials->item(i, 1)->text().toStdString();
      const auto t = std::find_if(r.trials.begin(), r.trials.end(),
                                  [&](const nf::bench::TrialOutcome& o) { return o.trial_id == trial_id; });
      ASSERT_NE(t, r.trials.end()) << "trial row " << trial_id << " is not this unit's";
      EXPECT_EQ(trials->item(i, 6)->data(nf::ui::ResultsPanel::kValueRole).toDouble(), t->heading_error_deg);
    }
    // The comparison: every unit's RMS of all azimuths, as the store's report has it.
    const QStandardItemModel* units = results->unitsModel();
    ASSERT_EQ(units->rowCount(), 4);
    for (int v = 0; v < 4; ++v) {
      const nf::bench::Report& theirs = expected.units[static_cast<std::size_t>(v)].report;
      for (std::size_t a = 0; a < expected.plan.algorithms.size(); ++a) {
        const nf::bench::ReportRow* all = nf::bench::findRow(theirs, expected.plan.algorithms[a], std::nullopt);
        ASSERT_NE(all, nullptr);
        EXPECT_DOUBLE_EQ(units->item(v, 3 + static_cast<int>(a))->data(nf::ui::ResultsPanel::kValueRole).toDouble(),
                         all->rms_deg);
      }
      EXPECT_TRUE(units->item(v, units->columnCount() - 1)
                      ->text()
                      .startsWith(QString::fromStdString(expected.units[static_cast<std::size_t>(v)].verdict.word)));
    }
  }
  // The title and the picked unit's verdict line show whole beside the picker (with the offscreen
  // font, a third wider than an X desktop's: as a 1024 px screen), where the verdict's counts and
  // the title were cut off.
  window.tabs()->setCurrentWidget(results);
  QTest::qWait(50);
  for (QLabel* l : results->findChildren<QLabel*>()) {
    if (!l->isVisible() || l->text().isEmpty() || l->wordWrap()) continue;
    EXPECT_GE(l->width(), l->sizeHint().width()) << "cut: " << l->text().toStdString();
  }
  // The pick changed what is shown: the units' own errors are not all one number.
  EXPECT_GT(*std::max_element(all_rms.begin(), all_rms.end()) - *std::min_element(all_rms.begin(), all_rms.end()), 0.0);
  // Its exported report is the units' report (their comparison, then each unit's).
  const QString md = dir_.filePath("units.md");
  ASSERT_TRUE(results->exportReport(md)) << results->lastError().toStdString();
  QFile f(md);
  ASSERT_TRUE(f.open(QIODevice::ReadOnly));
  EXPECT_EQ(f.readAll().toStdString(), nf::bench::formatUnitsReport(nf::bench::loadStoredReport(store, id), "md"));
}

TEST_F(GuiUnits, TheUnitDialogTakesEverySerialInTurnFromEnterAndRefusesADuplicateByItsField) {
  const nf::bench::CampaignPlan plan = shortUnitsPlan();
  UnitUnderTestDialog dialog(plan.units, "");
  dialog.show();
  QApplication::setActiveWindow(&dialog);
  ASSERT_TRUE(QTest::qWaitForWindowActive(&dialog));
  ASSERT_EQ(dialog.unitCount(), 4);
  // The plan's serials come first, selected, so a scan replaces them.
  EXPECT_EQ(dialog.serialField(0)->text().toStdString(), plan.units[0].serial);
  EXPECT_TRUE(dialog.serialField(0)->hasFocus());
  scan("SN-A");
  EXPECT_TRUE(dialog.serialField(1)->hasFocus()) << "Enter moves to the next unit";
  EXPECT_TRUE(dialog.isVisible()) << "Enter before the last unit does not start";
  scan("SN-B");
  scan("SN-A");  // unit 3 scanned with unit 1's label
  EXPECT_TRUE(dialog.serialField(3)->hasFocus());
  EXPECT_TRUE(dialog.problem().startsWith("Unit 3 serial: 'SN-A' is unit 1's serial too"))
      << dialog.problem().toStdString();
  EXPECT_EQ(dialog.problemField(), dialog.serialField(2));
  EXPECT_NE(dialog.serialField(2)->palette().color(QPalette::Base),
            dialog.serialField(3)->palette().color(QPalette::Base));
  EXPECT_FALSE(dialog.buttons()->button(QDialogButtonBox::Ok)->isEnabled());
  EXPECT_TRUE(dialog.findChild<QLabel*>("unit_hint")->text().contains("Unit 3 serial"));
  scan("SN-D");
  // The last unit: the operator is still to be named, so Enter goes there.
  EXPECT_TRUE(dialog.operatorField()->hasFocus());
  EXPECT_TRUE(dialog.isVisible());
  scan("A. Lab");
  // Refused: the duplicate's field takes the cursor, with its text selected for the next scan.
  EXPECT_TRUE(dialog.isVisible());
  EXPECT_EQ(dialog.result(), QDialog::Rejected);
  EXPECT_TRUE(dialog.serialField(2)->hasFocus());
  scan("SN-C");
  EXPECT_TRUE(dialog.problem().isEmpty()) << dialog.problem().toStdString();
  EXPECT_TRUE(dialog.serialField(3)->hasFocus());
  EXPECT_TRUE(dialog.isVisible());
  QTest::keyClick(QApplication::focusWidget(), Qt::Key_Return);  // Enter on the last unit starts
  EXPECT_FALSE(dialog.isVisible());
  EXPECT_EQ(dialog.result(), QDialog::Accepted);
  const std::vector<nf::bench::UnitUnderTest> units = dialog.units();
  ASSERT_EQ(units.size(), 4u);
  const char* expected[] = {"SN-A", "SN-B", "SN-C", "SN-D"};
  for (std::size_t u = 0; u < 4; ++u) {
    EXPECT_EQ(units[u].serial, expected[u]);
    EXPECT_EQ(units[u].model, plan.units[u].model);
  }
  EXPECT_EQ(dialog.info().operator_name, "A. Lab");
  // What the dialog took is what the plan takes (the same rules refuse the same serials).
  nf::bench::CampaignPlan taken = plan;
  nf::bench::setUnitSerials(taken, units, "test");
  EXPECT_EQ(taken.units[2].serial, "SN-C");
}

TEST_F(GuiUnits, APlanOfOneUnitShowsNoUnitPickerNorUnitsColumn) {
  MainWindow window(options_);
  window.resize(1280, 800);
  window.show();
  QSignalSpy ended(&window, &MainWindow::campaignEnded);
  window.campaignPanel()->startButton()->click();
  ASSERT_TRUE(ended.wait(60000));
  ASSERT_TRUE(ended.at(0).at(0).toBool()) << eventLogText(window);
  EXPECT_TRUE(window.campaignPanel()->queueView()->isColumnHidden(TrialQueueModel::kUnits));
  EXPECT_EQ(window.campaignPanel()->queue()->unitCount(), 0);
  EXPECT_TRUE(window.livePanel()->unitBar()->isHidden());
  nf::ui::ResultsPanel* results = window.resultsPanel();
  ASSERT_NE(results->report(), nullptr) << eventLogText(window);
  EXPECT_FALSE(results->unitPicker()->isVisibleTo(results));
  QTabWidget* tabs = results->viewTabs();
  int compared = -1;
  for (int i = 0; i < tabs->count(); ++i)
    if (tabs->tabText(i) == "Units compared") compared = i;
  ASSERT_GE(compared, 0) << "the Results tab has no comparison of units";
  EXPECT_FALSE(tabs->isTabVisible(compared)) << "no comparison of units for one unit";
  for (const nf::ui::EventLogPanel::Line& l : window.eventLog()->lines()) EXPECT_FALSE(l.unit.has_value());
  // The banner is the campaign's one verdict line, as before.
  EXPECT_TRUE(window.campaignPanel()->bannerLabel()->text().contains(
      QString("Campaign %1: ").arg(results->report()->campaign_id)));
}

// The queue's per-unit states from the runner's progress and each unit's result, a failed unit
// among them (the simulated campaign above fails none): waiting, running, finished, failed.
TEST(TrialQueueUnits, EachUnitsStateInTheRunningTrialFromProgressAndResults) {
  const nf::bench::CampaignPlan plan = shortUnitsPlan();
  TrialQueueModel queue;
  queue.setPlan(plan);
  ASSERT_EQ(queue.unitCount(), 4);
  auto states = [&](int row) {
    std::vector<int> out;
    for (const QVariant& v : queue.index(row, TrialQueueModel::kUnits).data(TrialQueueModel::kUnitStatesRole).toList())
      out.push_back(v.toInt());
    return out;
  };
  const int waiting = static_cast<int>(UnitState::kWaiting), running = static_cast<int>(UnitState::kRunning),
            finished = static_cast<int>(UnitState::kFinished), failed_unit = static_cast<int>(UnitState::kFailed);
  EXPECT_EQ(states(0), (std::vector<int>{waiting, waiting, waiting, waiting}));
  nf::ui::ProgressInfo p;
  p.index = 0;
  p.position = 1;
  p.total = 4;
  p.attempt = 1;
  p.phase = "fine";
  for (int u = 0; u < 4; ++u) {
    nf::bench::UnitProgress up;
    up.unit = u;
    up.serial = plan.units[static_cast<std::size_t>(u)].serial;
    up.state = UnitState::kRunning;
    up.attempt = 1;
    up.phase = "fine";
    up.trial_fraction = 0.25 * u;
    p.units.push_back(up);
  }
  queue.onProgress(p);
  EXPECT_EQ(states(0), (std::vector<int>{running, running, running, running}));
  EXPECT_EQ(queue.index(0, TrialQueueModel::kStatus).data().toString(), "running: fine 0%");
  queue.setShownUnit(2);
  EXPECT_EQ(queue.index(0, TrialQueueModel::kStatus).data().toString(), "running: fine 50%");
  // Unit 3 fails alone (its IMU went silent), unit 1 finishes.
  nf::ui::TrialDoneInfo failed;
  failed.index = 0;
  failed.unit = 2;
  failed.status = "failed";
  failed.reason = "the IMU sent nothing for 1 s";
  queue.onTrialDone(failed);
  nf::ui::TrialDoneInfo done;
  done.index = 0;
  done.unit = 0;
  done.status = "finished";
  done.has_error = true;
  done.heading_error_deg = 0.5;
  done.heading_sigma_deg = 0.4;
  queue.onTrialDone(done);
  EXPECT_EQ(states(0), (std::vector<int>{finished, running, failed_unit, running}));
  EXPECT_EQ(queue.index(0, TrialQueueModel::kDetail).data().toString(), failed.reason);
  EXPECT_TRUE(
      queue.index(0, TrialQueueModel::kUnits)
          .data(Qt::ToolTipRole)
          .toString()
          .contains(
              QString("unit 3 (%1): failed: %2").arg(QString::fromStdString(plan.units[2].serial), failed.reason)));
  for (const int u : {1, 3}) {
    done.unit = u;
    queue.onTrialDone(done);
  }
  EXPECT_EQ(states(0), (std::vector<int>{finished, finished, failed_unit, finished}));
  // The next attempt retries unit 3 alone: the others are not in it, and keep what they had.
  for (nf::bench::UnitProgress& up : p.units) {
    up.state = up.unit == 2 ? UnitState::kRunning : UnitState::kWaiting;
    up.attempt = up.unit == 2 ? 2 : 1;
  }
  p.attempt = 2;
  queue.onProgress(p);
  EXPECT_EQ(states(0), (std::vector<int>{finished, finished, running, finished}));
  EXPECT_EQ(queue.index(0, TrialQueueModel::kAttempt).data().toInt(), 2);
  queue.setShownUnit(0);
  EXPECT_EQ(queue.index(0, TrialQueueModel::kAttempt).data().toInt(), 1);
  EXPECT_EQ(queue.index(0, TrialQueueModel::kError).data(Qt::UserRole).toDouble(), 0.5);
  EXPECT_EQ(states(1), (std::vector<int>{waiting, waiting, waiting, waiting})) << "the next trial is untouched";
}

}  // namespace

int main(int argc, char** argv) {
  return runGuiTests(argc, argv);
}
