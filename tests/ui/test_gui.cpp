// The desktop app's window through its widgets, offscreen: its tabs, a simulated campaign started
// by clicking Start against the stored report and against the headless run, the controls during a
// run, quitting mid-run, the event log, the unit under test, exports, opening a database, one run's
// story in the queue, Results, banner, pause and Analysis tab, a stop reason, and nothing clipped
// at three screen sizes. The Hardware tab and the e-stop: test_gui_hardware.cpp; the plan editor:
// test_gui_plan.cpp; the panels without a window: test_gui_panels.cpp.
#include <gtest/gtest.h>

#include <QAction>
#include <QApplication>
#include <QCheckBox>
#include <QComboBox>
#include <QDialogButtonBox>
#include <QDir>
#include <QDockWidget>
#include <QDoubleSpinBox>
#include <QElapsedTimer>
#include <QFile>
#include <QGroupBox>
#include <QHeaderView>
#include <QLabel>
#include <QLineEdit>
#include <QMenu>
#include <QMenuBar>
#include <QMessageBox>
#include <QProcess>
#include <QProgressBar>
#include <QPushButton>
#include <QRegularExpression>
#include <QScrollBar>
#include <QSettings>
#include <QSignalSpy>
#include <QSpinBox>
#include <QStandardItemModel>
#include <QStandardPaths>
#include <QStatusBar>
#include <QStyle>
#include <QTabWidget>
#include <QTableView>
#include <QTableWidget>
#include <QTemporaryDir>
#include <QTest>
#include <QTimer>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <map>

#include "nf/bench/campaign_plan.h"
#include "nf/bench/campaign_report.h"
#include "nf/bench/campaign_runner.h"
#include "nf/bench/device_factory.h"
#include "nf/bench/device_session.h"
#include "nf/core/units.h"
#include "nf/database/store.h"
#include "nf/hal/turntable.h"
#include "nf/ui/campaign_panel.h"
#include "nf/ui/detail_message.h"
#include "nf/ui/event_log_panel.h"
#include "nf/ui/hardware_panel.h"
#include "nf/ui/live_panel.h"
#include "nf/ui/main_window.h"
#include "nf/ui/plots/allan_panel.h"
#include "nf/ui/plots/analysis_panel.h"
#include "nf/ui/plots/plot_widget.h"
#include "nf/ui/plots/results_panel.h"
#include "nf/ui/unit_dialog.h"

#include "gui_test_support.h"
#include "nf/bench/plan_fields.h"

namespace {

using namespace nf_gui_test;  // NOLINT(google-build-using-namespace): the suite's shared helpers

TEST_F(GuiTest, WindowHasEveryTabAndTheEstopInTheToolbar) {
  MainWindow window(options_);
  window.resize(1280, 800);
  window.show();
  QStringList tabs;
  for (int i = 0; i < window.tabs()->count(); ++i) tabs << window.tabs()->tabText(i);
  EXPECT_EQ(tabs, (QStringList{"Hardware", "Campaign", "Live", "Results", "Allan", "Analysis"}));
  // F12 is caught by an application-wide filter, not a shortcut (which popups and dialogs block);
  // Esc is nobody's e-stop.
  EXPECT_TRUE(window.estopAction()->shortcuts().isEmpty());
  EXPECT_TRUE(window.estopAction()->text().contains("F12"));
  EXPECT_EQ(window.startAction()->shortcut(), QKeySequence("Ctrl+R"));
  EXPECT_EQ(window.databasePath(), QFileInfo(options_.db_path).absoluteFilePath());
  ASSERT_TRUE(window.campaignPanel()->plan().has_value()) << window.campaignPanel()->validationMessage().toStdString();
  EXPECT_EQ(window.campaignPanel()->plan()->name, "gui test campaign");
  EXPECT_EQ(window.campaignPanel()->queue()->rowCount(), 4);
}

TEST_F(GuiTest, SimulatedCampaignStartedFromTheUiMatchesTheStoredReport) {
  MainWindow window(options_);
  window.resize(1280, 800);
  window.show();
  QSignalSpy ended(&window, &MainWindow::campaignEnded);
  window.campaignPanel()->startButton()->click();
  EXPECT_TRUE(window.campaignPanel()->isRunning());
  ASSERT_TRUE(ended.wait(60000));
  ASSERT_EQ(ended.count(), 1);
  EXPECT_TRUE(ended.at(0).at(0).toBool());

  nf::db::OpenMode mode;
  mode.read_only = true;
  const nf::db::Store store = nf::db::Store::open(options_.db_path.toStdString(), mode);
  const nf::bench::StoredReport stored = nf::bench::loadStoredReport(store);
  const TrialQueueModel* queue = window.campaignPanel()->queue();
  ASSERT_EQ(stored.report.trials.size(), 4u);
  ASSERT_EQ(queue->rowCount(), 4);
  for (const nf::bench::TrialOutcome& t : stored.report.trials) {
    SCOPED_TRACE(t.index);
    const int row = t.index;
    EXPECT_EQ(queue->data(queue->index(row, TrialQueueModel::kStatus), Qt::DisplayRole).toString(), "completed");
    EXPECT_EQ(queue->data(queue->index(row, TrialQueueModel::kAlgorithm), Qt::DisplayRole).toString().toStdString(),
              std::string(nf::est::algorithmName(t.algorithm)));
    EXPECT_EQ(queue->data(queue->index(row, TrialQueueModel::kAzimuth), Qt::UserRole).toDouble(), t.azimuth_deg);
    EXPECT_EQ(queue->data(queue->index(row, TrialQueueModel::kError), Qt::UserRole).toDouble(), t.heading_error_deg);
    EXPECT_EQ(queue->data(queue->index(row, TrialQueueModel::kSigma), Qt::UserRole).toDouble(), t.heading_sigma_deg);
    EXPECT_EQ(queue->data(queue->index(row, TrialQueueModel::kVerdict), Qt::DisplayRole).toString().toStdString(),
              std::string(nf::bench::verdictName(stored.report.verdicts.at(t.index))));
    // The truth is 30 deg: a completed 30 s trial is within a few degrees of it.
    EXPECT_LT(std::abs(t.heading_error_deg), 10.0);
  }
  // The results tab (ui/plots) shows `nfbench report`'s RMS table of that database.
  nf::ui::ResultsPanel* results = window.resultsPanel();
  ASSERT_NE(results->report(), nullptr) << results->lastError().toStdString();
  EXPECT_EQ(results->report()->campaign_id, stored.campaign_id);
  const QStandardItemModel* rms = results->rmsModel();
  const auto& azimuths = stored.report.azimuths_deg;
  ASSERT_EQ(rms->rowCount(), static_cast<int>(stored.report.algorithms.size()));
  ASSERT_EQ(rms->columnCount(), static_cast<int>(azimuths.size()) + 3);  // azimuths, all, n, predicted σ
  for (const nf::bench::ReportRow& r : stored.report.rows) {
    const int row =
        static_cast<int>(std::find(stored.report.algorithms.begin(), stored.report.algorithms.end(), r.algorithm) -
                         stored.report.algorithms.begin());
    const int column =
        r.azimuth_deg ? static_cast<int>(std::find(azimuths.begin(), azimuths.end(), *r.azimuth_deg) - azimuths.begin())
                      : static_cast<int>(azimuths.size());
    EXPECT_DOUBLE_EQ(rms->data(rms->index(row, column), nf::ui::ResultsPanel::kValueRole).toDouble(), r.rms_deg)
        << "row " << row << " column " << column;
    if (!r.azimuth_deg) {
      EXPECT_EQ(rms->data(rms->index(row, column + 1), nf::ui::ResultsPanel::kValueRole).toInt(), r.n);
    }
  }
  // Live samples reached the live panel, decimated at speed max but all counted.
  window.livePanel()->drain();
  EXPECT_GT(window.livePanel()->samplesSeen(), 4u * 100u * 30u);
  EXPECT_GT(window.livePanel()->samplesShown(), 0u);
  EXPECT_LT(window.livePanel()->samplesShown(), window.livePanel()->samplesSeen());
  EXPECT_TRUE(window.livePanel()->trialLabel().startsWith("trial 4 of 4"));
}

// The desktop app runs a campaign through the same device session as `nfbench run`, and the
// simulated world's lockstep makes it deterministic: the same plan run from the window and run
// headless gives every trial's heading error and σ to the last bit.
TEST_F(GuiTest, ACampaignRunFromTheWindowEqualsTheHeadlessRunBitForBit) {
  MainWindow window(options_);
  window.show();
  QSignalSpy ended(&window, &MainWindow::campaignEnded);
  window.campaignPanel()->startButton()->click();
  ASSERT_TRUE(ended.wait(60000));

  const nf::bench::CampaignPlan plan = nf::bench::loadCampaignPlan(kTinyCampaign.toStdString());
  const nf::est::Parameters params = nf::bench::planParameters(plan, NF_TEST_DATA_DIR);
  nf::db::Store headless = nf::db::Store::open(dir_.filePath("headless.db").toStdString());
  auto session = nf::bench::openDeviceSession(plan, params, NF_TEST_DATA_DIR, true);
  const nf::bench::RunSummary summary = nf::bench::runCampaign(plan, headless, *session, {});
  ASSERT_EQ(summary.finished_total, 4);

  nf::db::OpenMode mode;
  mode.read_only = true;
  const nf::db::Store gui = nf::db::Store::open(options_.db_path.toStdString(), mode);
  const auto gui_trials = gui.finishedTrials(gui.campaigns().back().id);
  const auto cli_trials = headless.finishedTrials(summary.campaign_id);
  ASSERT_EQ(gui_trials.size(), 4u);
  ASSERT_EQ(cli_trials.size(), 4u);
  for (std::size_t i = 0; i < 4; ++i) {
    SCOPED_TRACE(i);
    EXPECT_EQ(gui_trials[i].row.index, cli_trials[i].row.index);
    EXPECT_EQ(gui_trials[i].result.heading_error_deg, cli_trials[i].result.heading_error_deg);
    EXPECT_EQ(gui_trials[i].result.heading_sigma_deg, cli_trials[i].result.heading_sigma_deg);
  }
}

TEST_F(GuiTest, WhileACampaignRunsThePlanIsReadOnlyAndTheControlsFollowTheRun) {
  MainWindow window(options_);
  window.show();
  nf::ui::CampaignPanel* panel = window.campaignPanel();
  EXPECT_TRUE(window.startAction()->isEnabled());
  EXPECT_FALSE(window.pauseAction()->isEnabled());
  EXPECT_FALSE(window.abortAction()->isEnabled());
  nf::ui::HardwarePanel* hw = window.hardwarePanel();
  hw->connectButton()->click();
  QTRY_VERIFY_WITH_TIMEOUT(hw->isConnected(), 10000);
  EXPECT_TRUE(hw->runButton()->isEnabled());

  QSignalSpy ended(&window, &MainWindow::campaignEnded);
  startPacedCampaign(window);
  EXPECT_FALSE(panel->planEditor()->isEnabled());
  EXPECT_FALSE(panel->limitsEditor()->isEnabled());
  EXPECT_FALSE(panel->repeatsField()->isEnabled());
  EXPECT_FALSE(window.startAction()->isEnabled());
  EXPECT_TRUE(window.pauseAction()->isEnabled());
  EXPECT_TRUE(window.abortAction()->isEnabled());
  EXPECT_FALSE(hw->runButton()->isEnabled());  // the campaign owns the table
  EXPECT_FALSE(hw->moveButton()->isEnabled());
  EXPECT_TRUE(hw->stopButton()->isEnabled());

  answerNextMessageBox(QMessageBox::Yes);  // "Abort the campaign?"

  window.abortAction()->trigger();
  ASSERT_TRUE(ended.count() == 1 || ended.wait(20000));
  EXPECT_TRUE(panel->planEditor()->isEnabled());
  EXPECT_TRUE(window.startAction()->isEnabled());
  EXPECT_FALSE(window.abortAction()->isEnabled());
  EXPECT_TRUE(hw->runButton()->isEnabled());
}

TEST_F(GuiTest, QuittingDuringARunAsksAndWhenConfirmedLeavesTheCampaignResumable) {
  {
    MainWindow window(options_);
    window.show();
    startPacedCampaign(window);
    answerNextMessageBox(QMessageBox::Cancel);
    EXPECT_FALSE(window.close());  // the operator changed their mind: the run goes on
    EXPECT_TRUE(window.isVisible());
    EXPECT_TRUE(window.campaignPanel()->isRunning());
    answerNextMessageBox(QMessageBox::Yes);
    EXPECT_TRUE(window.close());
  }  // the window's destructor waits for the worker to stop the table and mark the trial
  // The .db on its own, as a lab copies it for a backup: everything is in it after the quit.
  const QString copy = dir_.filePath("copied.db");
  ASSERT_TRUE(QFile::copy(options_.db_path, copy));
  nf::db::OpenMode mode;
  mode.read_only = true;
  mode.create_if_missing = false;
  const nf::db::Store store = nf::db::Store::open(copy.toStdString(), mode);
  const auto id = store.latestCampaignId();
  ASSERT_TRUE(id.has_value());
  const auto trials = store.trials(*id);
  ASSERT_FALSE(trials.empty());
  EXPECT_EQ(trials[0].status, nf::db::TrialStatus::kAborted);
  EXPECT_NE(store.campaign(*id)->status, nf::db::CampaignStatus::kCompleted);
  EXPECT_EQ(store.pendingTrials(*id).size(), trials.size());  // all of it is still to run: resumable
  // The quit is the operator's action: the campaign's stored trail says so, with the name.
  const auto events = store.events(*id);
  EXPECT_TRUE(std::any_of(events.begin(), events.end(), [](const nf::db::StoredEvent& e) {
    return e.event.kind == "abort" && e.event.message.find("quit during the run") != std::string::npos &&
           e.event.message.find("(by ") != std::string::npos;
  })) << "no stored line for the quit";
}

TEST_F(GuiTest, TheEventLogTellsTheRunsStoryAsTheDatabaseKeepsIt) {
  MainWindow window(options_);
  window.show();
  QSignalSpy ended(&window, &MainWindow::campaignEnded);
  window.campaignPanel()->startButton()->click();
  ASSERT_TRUE(ended.wait(60000));
  ASSERT_TRUE(ended.at(0).at(0).toBool());

  nf::db::OpenMode mode;
  mode.read_only = true;
  const nf::db::Store store = nf::db::Store::open(options_.db_path.toStdString(), mode);
  const nf::bench::StoredReport stored = nf::bench::loadStoredReport(store);
  const std::vector<nf::db::StoredEvent> events = store.events(stored.campaign_id);
  // Every trial's start and finish, the finish with the verdict the report gives it.
  for (const nf::bench::TrialOutcome& t : stored.report.trials) {
    const std::string name = "trial " + std::to_string(t.index + 1) + " (";
    const std::string verdict = "verdict " + std::string(nf::bench::verdictName(stored.report.verdicts.at(t.index)));
    auto has = [&](const std::string& what) {
      return std::any_of(events.begin(), events.end(), [&](const nf::db::StoredEvent& e) {
        return e.event.message.rfind(name, 0) == 0 && e.event.message.find(what) != std::string::npos;
      });
    };
    EXPECT_TRUE(has(" started")) << name;
    EXPECT_TRUE(has(" finished: ") && has(verdict)) << name << " " << verdict;
  }
  // The window's log shows each stored event, in the stored order, with its stored time.
  std::vector<nf::ui::EventLogPanel::Line> shown;
  for (const auto& l : window.eventLog()->lines()) {
    if (l.kind == "trial") shown.push_back(l);
  }
  std::vector<nf::db::StoredEvent> kept;
  for (const auto& e : events) {
    if (e.event.kind == "trial") kept.push_back(e);
  }
  ASSERT_EQ(shown.size(), kept.size());
  for (std::size_t i = 0; i < kept.size(); ++i) {
    EXPECT_EQ(shown[i].message.toStdString(), kept[i].event.message);
    EXPECT_EQ(shown[i].time_utc.toString("yyyy-MM-ddTHH:mm:ss").toStdString(), kept[i].event.time_utc.substr(0, 19));
  }
  // The campaign's end is one line, the runner's, not a second one from the window.
  EXPECT_EQ(std::count_if(window.eventLog()->lines().begin(), window.eventLog()->lines().end(),
                          [](const nf::ui::EventLogPanel::Line& l) { return l.message.contains("ompleted"); }),
            1);
  // A new window on the same database shows the same history.
  MainWindow again(options_);
  ASSERT_EQ(again.eventLog()->lines().size(), events.size());
  EXPECT_EQ(again.eventLog()->lines().back().message.toStdString(), events.back().event.message);
}

TEST_F(GuiTest, TheUnitUnderTestDialogRequiresTheSerialAndTheOperator) {
  nf::ui::UnitUnderTestDialog dialog({"FOG-3000", "", ""});
  QPushButton* ok = dialog.buttons()->button(QDialogButtonBox::Ok);
  EXPECT_FALSE(ok->isEnabled());
  dialog.serialField()->setText("SN-0042");
  EXPECT_FALSE(ok->isEnabled());
  dialog.operatorField()->setText("  ");  // blanks are no name
  EXPECT_FALSE(ok->isEnabled());
  dialog.operatorField()->setText(" A. Lab ");
  EXPECT_TRUE(ok->isEnabled());
  EXPECT_EQ(dialog.info().operator_name, "A. Lab");
  EXPECT_EQ(dialog.info().model, "FOG-3000");
  // The plan's values first, then what this bench entered last.
  nf::ui::UnitUnderTestDialog::remember({"old model", "SN-0001", "B. Bench"});
  const nf::ui::UnitUnderTestInfo initial = nf::ui::UnitUnderTestDialog::initialValues({"plan model", "", ""});
  EXPECT_EQ(initial.model, "plan model");
  EXPECT_EQ(initial.serial, "SN-0001");
  EXPECT_EQ(initial.operator_name, "B. Bench");
}

// Resuming a campaign stored without a serial (a simulated run that did not ask, resumed with
// --ask-unit): the locked serial is the campaign's own, so only the operator is asked; under Xvfb
// the dialog said "Required: the serial number" beside a field nobody could fill. A new campaign
// for another unit needs its serial again.
TEST_F(GuiTest, ACampaignStoredWithoutASerialCanBeResumedFromTheUnitDialog) {
  nf::ui::UnitUnderTestDialog dialog({"", "", ""});
  dialog.setResuming("campaign 1 (no serial, 3 of 8 trials finished, aborted)");
  QPushButton* ok = dialog.buttons()->button(QDialogButtonBox::Ok);
  EXPECT_TRUE(dialog.serialField()->isReadOnly());
  EXPECT_FALSE(ok->isEnabled());  // the operator is still asked
  dialog.operatorField()->setText("Grace");
  EXPECT_TRUE(ok->isEnabled()) << "the campaign's own empty serial blocks its resume";
  answerNextMessageBox(QMessageBox::Yes);
  dialog.newCampaignButton()->click();
  EXPECT_FALSE(dialog.serialField()->isReadOnly());
  EXPECT_FALSE(ok->isEnabled()) << "a new campaign without a serial";
  dialog.serialField()->setText("SN-7");
  EXPECT_TRUE(ok->isEnabled());
}

TEST_F(GuiTest, TheUnitEnteredAtStartIsStoredWithTheCampaignAndShownInItsResults) {
  nf::ui::UnitUnderTestDialog::remember({"", "", ""});
  options_.unit_prompt = MainWindowOptions::UnitPrompt::kAlways;
  MainWindow window(options_);
  window.show();
  // Cancelled: nothing starts.
  onNextModal<nf::ui::UnitUnderTestDialog>([](nf::ui::UnitUnderTestDialog* d) { d->reject(); });
  window.campaignPanel()->startButton()->click();
  EXPECT_FALSE(window.campaignPanel()->isRunning());
  // Entered: the run goes on with it.
  QSignalSpy ended(&window, &MainWindow::campaignEnded);
  onNextModal<nf::ui::UnitUnderTestDialog>([](nf::ui::UnitUnderTestDialog* d) {
    d->modelField()->setText("FOG-3000");
    QTest::keyClicks(d->serialField(), "SN-0042");
    QTest::keyClick(d->serialField(), Qt::Key_Return);  // a scanner's Enter moves on to the operator
    EXPECT_TRUE(d->operatorField()->hasFocus());
    QTest::keyClicks(d->operatorField(), "A. Lab");
    d->buttons()->button(QDialogButtonBox::Ok)->click();
  });
  window.campaignPanel()->startButton()->click();
  ASSERT_TRUE(ended.wait(60000));

  nf::db::OpenMode mode;
  mode.read_only = true;
  const nf::db::Store store = nf::db::Store::open(options_.db_path.toStdString(), mode);
  const auto campaign = store.campaign(*store.latestCampaignId());
  ASSERT_TRUE(campaign.has_value());
  EXPECT_EQ(campaign->provenance.uut_model, "FOG-3000");
  EXPECT_EQ(campaign->provenance.uut_serial, "SN-0042");
  EXPECT_EQ(campaign->provenance.operator_name, "A. Lab");
  const nf::bench::StoredReport stored = nf::bench::loadStoredReport(store);
  EXPECT_NE(
      nf::bench::formatMarkdown(stored.report).find("Unit under test: FOG-3000, serial SN-0042. Operator: A. Lab."),
      std::string::npos);
  // The next run on this bench starts from what was entered.
  const nf::ui::UnitUnderTestInfo next = nf::ui::UnitUnderTestDialog::initialValues({});
  EXPECT_EQ(next.serial, "SN-0042");
  EXPECT_EQ(next.operator_name, "A. Lab");
}

TEST_F(GuiTest, APanelsExportAndItsFailureReachTheEventLog) {
  MainWindow window(options_);
  std::vector<double> rate(20000);
  for (size_t i = 0; i < rate.size(); ++i) rate[i] = std::sin(0.37 * static_cast<double>(i)) * 10.0;
  window.allanPanel()->setRateData("test", rate, 100.0, nf::ui::AllanPanel::RateUnit::kDegPerHour);
  const QString plot = dir_.filePath("allan.png");
  ASSERT_TRUE(window.allanPanel()->exportPlot(plot));
  EXPECT_EQ(window.eventLog()->lines().back().kind, "export");
  EXPECT_EQ(window.eventLog()->lines().back().message, "Allan plot exported to " + QFileInfo(plot).absoluteFilePath());
  EXPECT_FALSE(window.allanPanel()->exportTerms(dir_.filePath("missing/terms.csv")));
  EXPECT_EQ(window.eventLog()->lines().back().kind, "error");
  EXPECT_TRUE(window.eventLog()->lines().back().message.startsWith("Allan: " + dir_.filePath("missing/terms.csv")))
      << window.eventLog()->lines().back().message.toStdString();
}

TEST_F(GuiTest, OpenDatabaseRefusesAFileThatIsNotOneAndLeavesItUntouched) {
  MainWindow window(options_);
  const QString notes = dir_.filePath("notes.db");
  {
    QFile f(notes);
    ASSERT_TRUE(f.open(QIODevice::WriteOnly));
    f.write("lab notes, not a database\n");
  }
  EXPECT_FALSE(window.openDatabase(notes));
  EXPECT_EQ(window.databasePath(), QFileInfo(options_.db_path).absoluteFilePath());  // still the old one
  EXPECT_TRUE(window.statusBar()->currentMessage().startsWith("Cannot open " + notes))
      << window.statusBar()->currentMessage().toStdString();
  EXPECT_EQ(window.eventLog()->lines().back().kind, "error");
  QFile f(notes);
  ASSERT_TRUE(f.open(QIODevice::ReadOnly));
  EXPECT_EQ(f.readAll(), QByteArray("lab notes, not a database\n"));
  EXPECT_FALSE(window.openDatabase(dir_.filePath("missing.db")));  // Open never creates
  EXPECT_FALSE(QFileInfo::exists(dir_.filePath("missing.db")));
}

// The numbers of one run agree everywhere: the queue's "#", the Results tab's trial column and
// the convergence legends are the same trial number; each trial's verdict is in the queue when it
// finishes and is the one the stored report gives; the banner counts them; the Results tab has no
// database of its own and lists each campaign with its date and status.
TEST_F(GuiTest, OneRunTellsOneStoryInTheQueueResultsAndBanner) {
  MainWindow window(options_);
  window.show();
  const TrialQueueModel* queue = window.campaignPanel()->queue();
  std::map<int, QString> verdict_when_done;
  QObject::connect(queue, &QAbstractItemModel::dataChanged, [&](const QModelIndex& from, const QModelIndex&) {
    const TrialQueueModel::Row& r = queue->rows()[static_cast<std::size_t>(from.row())];
    if (r.status == "finished") verdict_when_done[from.row()] = r.verdict;
  });
  QSignalSpy ended(&window, &MainWindow::campaignEnded);
  window.campaignPanel()->startButton()->click();
  ASSERT_TRUE(ended.wait(60000));
  ASSERT_TRUE(ended.at(0).at(0).toBool());

  nf::db::OpenMode mode;
  mode.read_only = true;
  const nf::db::Store store = nf::db::Store::open(options_.db_path.toStdString(), mode);
  const nf::bench::StoredReport stored = nf::bench::loadStoredReport(store);
  ASSERT_EQ(verdict_when_done.size(), stored.report.trials.size());
  int pass = 0, marginal = 0, fail = 0;
  for (const nf::bench::TrialOutcome& t : stored.report.trials) {
    const nf::bench::Verdict v = stored.report.verdicts.at(t.index);
    EXPECT_EQ(verdict_when_done[t.index].toStdString(), std::string(nf::bench::verdictName(v))) << t.index;
    pass += v == nf::bench::Verdict::kPass;
    marginal += v == nf::bench::Verdict::kMarginal;
    fail += v == nf::bench::Verdict::kFail;
  }
  const QLabel* banner = window.campaignPanel()->bannerLabel();
  EXPECT_FALSE(banner->isHidden());
  EXPECT_TRUE(banner->text().contains(QString("%1 pass, %2 marginal, %3 fail").arg(pass).arg(marginal).arg(fail)))
      << banner->text().toStdString();

  nf::ui::ResultsPanel* results = window.resultsPanel();
  const QStandardItemModel* trials = results->trialsModel();
  ASSERT_EQ(trials->rowCount(), queue->rowCount());
  for (int row = 0; row < trials->rowCount(); ++row) {
    const int number = trials->item(row, 0)->data(nf::ui::ResultsPanel::kValueRole).toInt();
    EXPECT_EQ(queue->data(queue->index(number - 1, TrialQueueModel::kIndex), Qt::DisplayRole).toInt(), number);
    EXPECT_EQ(number, stored.report.trials[static_cast<std::size_t>(row)].index + 1);
  }
  for (const QString& name : results->convergencePlot()->curveNames()) {
    const int number = name.section(',', 0, 0).section(' ', 1, 1).toInt();
    const auto it = std::find_if(stored.report.trials.begin(), stored.report.trials.end(),
                                 [&](const nf::bench::TrialOutcome& t) { return t.index + 1 == number; });
    ASSERT_NE(it, stored.report.trials.end()) << name.toStdString();
    EXPECT_TRUE(name.contains(QString("az %1°").arg(it->azimuth_deg))) << name.toStdString();
  }

  for (const QPushButton* b : results->findChildren<QPushButton*>())
    EXPECT_FALSE(b->text().startsWith("Open")) << b->text().toStdString();
  const nf::db::CampaignRecord campaign = store.campaigns().back();
  const QString item = results->campaignList()->currentText();
  EXPECT_TRUE(item.contains(QString::fromStdString(campaign.created_utc.substr(0, 10)))) << item.toStdString();
  EXPECT_TRUE(item.contains("completed")) << item.toStdString();
  EXPECT_EQ(results->campaignList()->toolTip(), item) << "an elided entry has no whole text on hover";
}

TEST_F(GuiTest, PauseIsShownInTheQueueTheLiveTabAndTheEtaAndResumeKeepsEarlierTrials) {
  MainWindow window(options_);
  window.show();
  nf::ui::CampaignPanel* panel = window.campaignPanel();
  QSignalSpy ended(&window, &MainWindow::campaignEnded);
  startPacedCampaign(window);
  panel->pauseButton()->click();
  EXPECT_TRUE(window.livePanel()->pauseText().startsWith("Pausing")) << window.livePanel()->pauseText().toStdString();
  QTRY_VERIFY_WITH_TIMEOUT(panel->isHeld(), 20000);
  const TrialQueueModel* queue = panel->queue();
  EXPECT_EQ(queue->rows()[0].status, "finished");
  EXPECT_EQ(queue->rows()[0].attempt, 1);
  EXPECT_FALSE(queue->rows()[0].verdict.isEmpty());
  EXPECT_EQ(queue->rows()[1].status, "paused");
  EXPECT_EQ(queue->rows()[1].attempt, 0);  // not started: no attempt yet
  EXPECT_TRUE(window.livePanel()->pauseText().startsWith("PAUSED")) << window.livePanel()->pauseText().toStdString();
  const QString held = panel->progressLabel()->text();
  EXPECT_TRUE(held.contains("PAUSED") && held.contains("frozen while paused")) << held.toStdString();
  EXPECT_EQ(window.pauseAction()->text(), "Resume");
  QTest::qWait(1500);
  EXPECT_EQ(panel->progressLabel()->text(), held);  // the ETA does not count on while held

  panel->pauseButton()->click();  // resume
  EXPECT_FALSE(panel->isHeld());
  EXPECT_FALSE(queue->rows()[1].status.startsWith("paused"));
  EXPECT_TRUE(window.livePanel()->pauseText().isEmpty());
  answerNextMessageBox(QMessageBox::Yes);  // "Abort the campaign?"
  window.abortAction()->trigger();
  ASSERT_TRUE(ended.wait(20000));

  // Start resumes the stopped campaign: the trial done before keeps its row, values and attempt.
  ASSERT_EQ(queue->rows()[0].status, "completed");
  const double error = *queue->rows()[0].heading_error_deg;
  panel->startButton()->click();
  ASSERT_TRUE(panel->isRunning());
  EXPECT_EQ(queue->rows()[0].status, "completed");
  ASSERT_TRUE(queue->rows()[0].heading_error_deg.has_value());
  EXPECT_EQ(*queue->rows()[0].heading_error_deg, error);
  EXPECT_EQ(queue->rows()[0].attempt, 1);
  EXPECT_EQ(queue->rows()[1].status, "pending");
  answerNextMessageBox(QMessageBox::Yes);  // "Abort the campaign?"
  window.abortAction()->trigger();
  ASSERT_TRUE(ended.wait(20000));
}

TEST_F(GuiTest, TheAnalysisTabKeepsTheOperatorsParametersWhenARunEnds) {
  MainWindow window(options_);
  QDoubleSpinBox* arw = nullptr;
  for (QDoubleSpinBox* s : window.analysisPanel()->findChildren<QDoubleSpinBox*>())
    if (s->suffix().contains(QString::fromUtf8("deg/√h"))) arw = s;
  ASSERT_NE(arw, nullptr);
  const double plan_arw =
      nf::bench::planParameters(nf::bench::loadCampaignPlan(kTinyCampaign.toStdString()), NF_TEST_DATA_DIR)
          .imu.gyro.arw /
      nf::units::kDegPerRootHour;
  ASSERT_GT(std::abs(plan_arw - 0.0123), 1e-4);
  arw->setValue(0.0123);  // the operator's what-if
  QSignalSpy ended(&window, &MainWindow::campaignEnded);
  window.campaignPanel()->startButton()->click();
  ASSERT_TRUE(ended.wait(60000));
  EXPECT_TRUE(window.analysisPanel()->isEdited());
  EXPECT_NEAR(arw->value(), 0.0123, 1e-9);
  EXPECT_NEAR(window.analysisPanel()->parameters().imu.gyro.arw / nf::units::kDegPerRootHour, 0.0123, 1e-9);

  // Without edits the end of a run brings the plan's parameters (its 30 s fine alignment).
  MainWindow fresh(options_);
  QSignalSpy fresh_ended(&fresh, &MainWindow::campaignEnded);
  fresh.campaignPanel()->startButton()->click();
  ASSERT_TRUE(fresh_ended.wait(60000));
  EXPECT_DOUBLE_EQ(fresh.analysisPanel()->parameters().schedule.duration, 30.0);
  EXPECT_FALSE(fresh.analysisPanel()->isEdited());
}

// On each screen the window's first size (MainWindow::firstSize: the screen less the frame's and
// the panels' share) holds the window's minimum in every state of a run, and there every table
// shows all its columns and rows without a horizontal scroll or a cut header or cell, on every tab
// and on every sub-tab of Results and Analysis; every label shows its whole text; a long stop
// message wraps instead of widening the window. Measured with the font of an X desktop (an operator's
// screens) at 1024x768 and 1280x800, and with the offscreen platform's wider one at 1920x1080, so
// the widths are the widgets' own font metrics whatever platform the test runs on.
struct Screen {
  QSize size;
  bool x_desktop_font;
};

class NothingIsClipped : public GuiTest, public ::testing::WithParamInterface<Screen> {};

namespace {

// Every column of `view` as wide as its header and its cells need; the stretched one at least as
// wide as its header; with `all_rows`, the last row inside the viewport.
void expectTableFits(const std::string& what, QTableView* view, int stretch_column, bool all_rows) {
  QApplication::processEvents();
  SCOPED_TRACE(what);
  EXPECT_EQ(view->horizontalScrollBar()->maximum(), 0) << "columns wider than the view";
  int used = 0;
  for (int c = 0; c < view->model()->columnCount(); ++c) {
    if (view->isColumnHidden(c)) continue;
    used += view->columnWidth(c);
    EXPECT_GE(view->columnWidth(c), view->horizontalHeader()->sectionSizeHint(c)) << "header " << c << " cut";
    if (c == stretch_column) continue;
    // QAbstractItemView makes it public; QTableView re-declares it protected.
    const int cells = static_cast<QAbstractItemView*>(view)->sizeHintForColumn(c);
    EXPECT_GE(view->columnWidth(c), cells) << "cells of column " << c << " cut";
  }
  // A column's width can exceed what the view shows (horizontal scroll bar turned off).
  EXPECT_LE(used, view->viewport()->width()) << "the columns run past the view's right edge";
  const int last = view->model()->rowCount() - 1;
  if (all_rows && last >= 0) {
    const QRect r = view->visualRect(view->model()->index(last, 0));
    EXPECT_LE(r.bottom(), view->viewport()->height()) << "last row cut";
  }
}

// The trial queue scrolls down (a day's campaign has dozens of trials), but shows at least three.
void expectQueueFits(const std::string& what, QTableView* view) {
  expectTableFits(what, view, TrialQueueModel::kDetail, false);
  EXPECT_GE(view->viewport()->height(), 3 * view->verticalHeader()->defaultSectionSize()) << what << ": rows shown";
  // With the vertical scroll bar of a queue longer than the view, too (the test's plan is short).
  int used = 0;
  for (int c = 0; c < view->model()->columnCount(); ++c) {
    used += c == TrialQueueModel::kDetail ? view->horizontalHeader()->sectionSizeHint(c) : view->columnWidth(c);
  }
  const int bar = view->verticalScrollBar()->isVisible() ? 0 : view->style()->pixelMetric(QStyle::PM_ScrollBarExtent);
  EXPECT_LE(used + bar, view->viewport()->width()) << what << ": the columns beside a vertical scroll bar";
}

// Every visible label of `tab` shows its whole text: a wrapped one is as tall as its text needs,
// another as wide.
void expectLabelsWhole(const std::string& what, QWidget* tab) {
  QTest::qWait(20);  // the tab just shown is laid out
  for (QLabel* label : tab->findChildren<QLabel*>()) {
    if (!label->isVisible() || label->text().isEmpty() ||
        label->sizePolicy().horizontalPolicy() == QSizePolicy::Ignored)
      continue;
    SCOPED_TRACE(what + ": " + label->text().left(60).toStdString());
    if (label->wordWrap()) {
      EXPECT_GE(label->height(), label->heightForWidth(label->width())) << "wrapped text cut at the bottom";
    } else {
      EXPECT_GE(label->width(), label->sizeHint().width()) << "text cut at the right";
    }
  }
}

}  // namespace

TEST_P(NothingIsClipped, InEveryStateOfARunOnEveryTab) {
  const Screen screen = GetParam();
  const nf_gui_test::DesktopFont font(screen.x_desktop_font ? nf_gui_test::DesktopFont::xDesktop()
                                                            : QApplication::font());
  MainWindow window(options_);
  // The room the window has on that screen: what firstSize gives a window of no minimum.
  const QSize room = MainWindow::firstSize(screen.size, QSize(0, 0));
  window.resize(room);
  window.show();
  ASSERT_TRUE(QTest::qWaitForWindowExposed(&window));
  auto fits_the_screen = [&](const std::string& state) {
    QApplication::processEvents();
    SCOPED_TRACE(state);
    const QSize minimum = window.minimumSizeHint().expandedTo(window.minimumSize());
    // Which tab asks for the room, when one does.
    std::string tabs;
    for (int i = 0; i < window.tabs()->count(); ++i) {
      const QSize m = window.tabs()->widget(i)->minimumSizeHint();
      tabs += " " + window.tabs()->tabText(i).toStdString() + " " + std::to_string(m.width()) + "x" +
              std::to_string(m.height());
    }
    EXPECT_LE(minimum.width(), room.width()) << "the window's minimum is wider than the screen has room for:" << tabs;
    EXPECT_LE(minimum.height(), room.height())
        << "the window's minimum is taller than the screen has room for:" << tabs;
    EXPECT_EQ(window.size(), room) << "the window grew to " << window.width() << "x" << window.height();
    // A day's trail is read in the docked log: at least four of its rows show (a walk found
    // 1.5 at 1024x768, and the tabs' minimum left its splitter nothing to give).
    const auto* log = window.eventDock()->findChild<QTableView*>();
    ASSERT_NE(log, nullptr);
    EXPECT_GE(log->viewport()->height(), 4 * log->verticalHeader()->defaultSectionSize()) << "the event log's rows";
  };
  nf::ui::CampaignPanel* panel = window.campaignPanel();
  window.tabs()->setCurrentWidget(panel);
  fits_the_screen("idle");
  expectQueueFits("trial queue, idle", panel->queueView());
  for (int i = 0; i < window.tabs()->count(); ++i) {
    window.tabs()->setCurrentIndex(i);
    expectLabelsWhole("idle: " + window.tabs()->tabText(i).toStdString(), window.tabs()->widget(i));
  }

  // Running, paced: the devices line says "speed 20× wall time" and the queue's rows their phase.
  window.tabs()->setCurrentWidget(panel);
  QSignalSpy ended(&window, &MainWindow::campaignEnded);
  nf_gui_test::startPacedCampaign(window);
  // The widest status a running trial shows, on a row the runner has not reached.
  nf::ui::ProgressInfo widest;
  widest.index = panel->queue()->rowCount() - 1;
  widest.position = widest.total = panel->queue()->rowCount();
  widest.attempt = 9;
  widest.phase = "spin-up";
  widest.trial_fraction = 1.0;
  panel->queue()->onProgress(widest);
  fits_the_screen("running");
  expectQueueFits("trial queue, running", panel->queueView());
  expectLabelsWhole("running: campaign", panel);
  window.tabs()->setCurrentWidget(window.livePanel());
  expectLabelsWhole("running: live", window.livePanel());
  // The Hardware tab once the campaign's devices are drawn: at 1024x768 (and at 1920x1080 with the
  // offscreen font) the campaign's IMU lines wrap, and before the tab scrolled the IMU box beside
  // the jog squeezed them by 5-25 px.
  window.tabs()->setCurrentWidget(window.hardwarePanel());
  const auto campaign_imu_line = [&] {
    for (QLabel* l : window.hardwarePanel()->findChildren<QLabel*>()) {
      if (l->text().startsWith("the campaign's IMU: ") && !l->text().contains("waiting")) return true;
    }
    return false;
  };
  QTRY_VERIFY_WITH_TIMEOUT(campaign_imu_line(), 20000);
  fits_the_screen("running, on the Hardware tab");
  expectLabelsWhole("running: hardware", window.hardwarePanel());
  ASSERT_TRUE(ended.wait(120000));
  QTRY_VERIFY_WITH_TIMEOUT(!window.analysisPanel()->busy(), 60000);

  window.tabs()->setCurrentWidget(panel);
  fits_the_screen("completed");
  expectQueueFits("trial queue, completed", panel->queueView());
  for (QWidget* tab :
       std::initializer_list<QWidget*>{window.resultsPanel(), window.allanPanel(), window.analysisPanel()}) {
    window.tabs()->setCurrentWidget(tab);
    const std::string name = window.tabs()->tabText(window.tabs()->currentIndex()).toStdString();
    QList<QTabWidget*> subs = tab->findChildren<QTabWidget*>();
    if (subs.isEmpty()) {
      // The Allan tab's terms table shares a splitter with the plot, which the operator moves: its
      // rows may scroll, its columns never.
      const bool all_rows = tab != window.allanPanel();
      for (QTableView* v : tab->findChildren<QTableView*>()) {
        if (v->isVisible() && v->model() != nullptr) expectTableFits(name, v, -1, all_rows);
      }
    }
    for (QTabWidget* sub : subs) {
      for (int t = 0; t < sub->count(); ++t) {
        sub->setCurrentIndex(t);
        QApplication::processEvents();
        const std::string what = name + ": " + sub->tabText(t).toStdString();
        QList<QTableView*> views = sub->widget(t)->findChildren<QTableView*>();
        if (auto* v = qobject_cast<QTableView*>(sub->widget(t))) views << v;
        for (QTableView* v : views) {
          // A long list (the Trials table of a day's campaign) scrolls down; its columns never.
          if (v->isVisible() && v->model() != nullptr) expectTableFits(what, v, -1, sub->tabText(t) != "Trials");
        }
        expectLabelsWhole(what, sub->widget(t));
      }
    }
    expectLabelsWhole(name, tab);
  }
  window.tabs()->setCurrentWidget(window.analysisPanel());
  expectTableFits("error budget", window.analysisPanel()->budgetView(), -1, true);

  window.tabs()->setCurrentWidget(panel);
  QString reason;
  for (int i = 0; i < 40; ++i) reason += "the turntable reported a device error and stopped ";
  panel->onFinished(
      false,
      nf::bench::stopCause(nf::bench::FailureKind::kTurntable, nf::bench::DeviceRole::kTurntable, reason.toStdString()),
      nullptr);
  fits_the_screen("stopped with a long reason");
  expectLabelsWhole("stopped: campaign", panel);
}

INSTANTIATE_TEST_SUITE_P(GuiTest, NothingIsClipped,
                         ::testing::Values(Screen{QSize(1024, 768), true}, Screen{QSize(1280, 800), true},
                                           Screen{QSize(1920, 1080), false}),
                         [](const ::testing::TestParamInfo<Screen>& info) {
                           return "At" + std::to_string(info.param.size.width()) + "x" +
                                  std::to_string(info.param.size.height()) +
                                  (info.param.x_desktop_font ? "WithTheXDesktopFont" : "WithTheOffscreenFont");
                         });

// The stop cause in operator words, the runner's text behind Details….
TEST_F(GuiTest, AStoppedRunSaysWhyInOperatorWordsWithTheRunnersReasonBehindDetails) {
  MainWindow window(options_);
  nf::ui::CampaignPanel* panel = window.campaignPanel();
  const QString reason = "devices did not recover within 600 s: IMU silent for 1.0 s (last sample at t = 0.00 s)";
  nf::bench::StopCause stop =
      nf::bench::stopCause(nf::bench::FailureKind::kImuSilent, nf::bench::DeviceRole::kImu, reason.toStdString());
  stop.unrecovered = true;
  panel->onFinished(false, stop, nullptr);
  EXPECT_EQ(panel->stopMessage()->sentence(),
            "the devices did not recover: the IMU stopped sending data: check its power and the CAN cable");
  EXPECT_EQ(panel->stopMessage()->detail(), reason);
  EXPECT_EQ(panel->progressLabel()->text(), "<b>stopped</b> (Start resumes it):");
  panel->onFailed(
      nf::bench::stopCause(nf::bench::FailureKind::kRefused, nf::bench::DeviceRole::kNone,
                           "campaign.devices.imu.kind: 'simulated' needs the simulated turntable (or run with --sim)"));
  // The bench's own words need no translation: no Details….
  EXPECT_EQ(panel->stopMessage()->sentence(),
            "campaign.devices.imu.kind: 'simulated' needs the simulated turntable (or run with --sim)");
  EXPECT_FALSE(panel->stopMessage()->detailsButton()->isVisibleTo(panel));
}

}  // namespace

int main(int argc, char** argv) {
  return runGuiTests(argc, argv);
}
