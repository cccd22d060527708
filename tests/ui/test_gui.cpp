// The desktop app through its widgets, offscreen: the window and its tabs, a simulated campaign
// started by clicking Start against the stored report, the e-stop against the simulated table's
// Modbus status, and the editor's validation blocking Start.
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

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <map>
#include <system_error>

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

// The lab fields: empty is "not given", a bad value turns its own field red (from the refusal's
// field, not its message), and a good one reaches the plan Start would run.
TEST_F(GuiTest, TheLabFieldsReachThePlanAndABadOneIsMarked) {
  MainWindow window(options_);
  nf::ui::CampaignPanel* panel = window.campaignPanel();
  ASSERT_TRUE(panel->plan().has_value());
  EXPECT_EQ(panel->plan()->bench_id, "");
  EXPECT_EQ(panel->plan()->publish_to, "");

  QTest::keyClicks(panel->benchIdField(), "bench 3");
  EXPECT_FALSE(panel->startButton()->isEnabled());
  EXPECT_TRUE(panel->validationMessage().startsWith("campaign.bench_id:")) << panel->validationMessage().toStdString();
  EXPECT_TRUE(nf::ui::CampaignPanel::isMarkedInvalid(panel->benchIdField()));
  EXPECT_FALSE(nf::ui::CampaignPanel::isMarkedInvalid(panel->publishToField()));
  panel->benchIdField()->clear();
  QTest::keyClicks(panel->benchIdField(), "bench-3");
  ASSERT_TRUE(panel->plan().has_value()) << panel->validationMessage().toStdString();
  EXPECT_EQ(panel->plan()->bench_id, "bench-3");
  EXPECT_FALSE(nf::ui::CampaignPanel::isMarkedInvalid(panel->benchIdField()));

  // A password is refused and never echoed.
  QTest::keyClicks(panel->publishToField(), "postgresql://lab:s3cret@labhost/lab");
  EXPECT_FALSE(panel->plan().has_value());
  EXPECT_TRUE(panel->validationMessage().startsWith("campaign.publish_to:"))
      << panel->validationMessage().toStdString();
  EXPECT_FALSE(panel->validationMessage().contains("s3cret"));
  EXPECT_TRUE(nf::ui::CampaignPanel::isMarkedInvalid(panel->publishToField()));
  panel->publishToField()->clear();
  QTest::keyClicks(panel->publishToField(), "postgresql://labhost/lab");
  ASSERT_TRUE(panel->plan().has_value()) << panel->validationMessage().toStdString();
  EXPECT_EQ(panel->plan()->publish_to, "postgresql://labhost/lab");
  EXPECT_EQ(nf::bench::campaignPlanToJson(*panel->plan()).at("publish_to"), "postgresql://labhost/lab");

  // Emptied again: not given, so neither is written back.
  for (QLineEdit* field : {panel->benchIdField(), panel->publishToField()}) {
    field->selectAll();
    QTest::keyClick(field, Qt::Key_Delete);  // as an operator empties it: textEdited, so it revalidates
  }
  EXPECT_EQ(panel->benchIdField()->text(), "");
  ASSERT_TRUE(panel->plan().has_value());
  const nlohmann::json back = nf::bench::campaignPlanToJson(*panel->plan());
  EXPECT_FALSE(back.contains("bench_id"));
  EXPECT_FALSE(back.contains("publish_to"));
}

TEST_F(GuiTest, BadFieldBlocksStartAndTheMessageNamesIt) {
  MainWindow window(options_);
  nf::ui::CampaignPanel* panel = window.campaignPanel();
  ASSERT_TRUE(panel->startButton()->isEnabled());
  const QSize unmarked = panel->repeatsField()->sizeHint();

  panel->repeatsField()->setValue(0);
  EXPECT_FALSE(panel->startButton()->isEnabled());
  EXPECT_FALSE(panel->plan().has_value());
  EXPECT_TRUE(panel->validationMessage().startsWith("campaign.repeats:")) << panel->validationMessage().toStdString();
  EXPECT_TRUE(panel->validationLabel()->text().contains("campaign.repeats"));
  EXPECT_TRUE(nf::ui::CampaignPanel::isMarkedInvalid(panel->repeatsField()));  // highlighted
  // Tinted, not restyled: a style sheet's border hid the spin box's arrows and moved the rows.
  EXPECT_EQ(panel->repeatsField()->sizeHint(), unmarked);
  EXPECT_TRUE(panel->repeatsField()->styleSheet().isEmpty());
  QSignalSpy ended(&window, &MainWindow::campaignEnded);
  panel->startButton()->click();
  window.startAction()->trigger();
  EXPECT_FALSE(panel->isRunning());

  panel->repeatsField()->setValue(1);
  EXPECT_TRUE(panel->startButton()->isEnabled());
  EXPECT_FALSE(nf::ui::CampaignPanel::isMarkedInvalid(panel->repeatsField()));

  ASSERT_EQ(panel->queue()->rowCount(), 4);
  QTest::keyClicks(panel->azimuthsField(), ", 40");  // "0, 90, 40": valid, its trials are shown
  ASSERT_EQ(panel->queue()->rowCount(), 6);
  QTest::keyClicks(panel->azimuthsField(), "0");  // "0, 90, 400"
  // No trial of the last valid plan stays on show: its 40° is not what is typed.
  EXPECT_EQ(panel->queue()->rowCount(), 0);
  EXPECT_FALSE(panel->startButton()->isEnabled());
  EXPECT_EQ(panel->validationMessage(), "campaign.azimuths_deg[2]: 400 is outside [0, 360)");
  EXPECT_TRUE(nf::ui::CampaignPanel::isMarkedInvalid(panel->azimuthsField()));
  EXPECT_FALSE(nf::ui::CampaignPanel::isMarkedInvalid(panel->repeatsField()));  // only the bad field is red

  panel->azimuthsField()->clear();
  QTest::keyClicks(panel->azimuthsField(), "0, ninety");
  EXPECT_FALSE(panel->startButton()->isEnabled());
  EXPECT_EQ(panel->validationMessage(), "campaign.azimuths_deg[1]: 'ninety' is not a number");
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

TEST_F(GuiTest, EmergencyStopStopsTheSimulatedTable) {
  MainWindow window(options_);
  nf::ui::HardwarePanel* hw = window.hardwarePanel();
  hw->connectButton()->click();
  QTRY_VERIFY_WITH_TIMEOUT(hw->isConnected(), 10000);
  hw->rateField()->setValue(20.0);
  hw->runButton()->click();
  QTRY_VERIFY_WITH_TIMEOUT(std::abs(hw->lastStatus().rate_deg_s) > 5.0, 10000);
  EXPECT_FALSE(hw->lastStatus().flags & nf::hal::status_bit::kEstop);

  window.estopAction()->trigger();
  QTRY_VERIFY_WITH_TIMEOUT(
      (hw->lastStatus().flags & nf::hal::status_bit::kEstop) != 0 && hw->lastStatus().rate_deg_s == 0.0, 10000);
  EXPECT_TRUE(hw->statusText().contains("estop")) << hw->statusText().toStdString();
  EXPECT_TRUE(hw->statusText().contains("0.000 deg/s")) << hw->statusText().toStdString();
}

TEST_F(GuiTest, SimulatedImuMonitorCountsFramesAndSamples) {
  MainWindow window(options_);
  nf::ui::HardwarePanel* hw = window.hardwarePanel();
  hw->imuConnectButton()->click();  // source "simulated": CAN frames over a socketpair at wall speed
  QTRY_VERIFY_WITH_TIMEOUT(hw->imuSnapshot().integrity.samples >= 20, 10000);
  const nf::ui::ImuSnapshot s = hw->imuSnapshot();
  EXPECT_TRUE(s.open);
  EXPECT_TRUE(s.error.isEmpty()) << s.error.toStdString();
  EXPECT_EQ(s.integrity.dropped_samples, 0u);
  EXPECT_EQ(s.integrity.crc_errors, 0u);
  EXPECT_GE(s.integrity.frames, s.integrity.samples);  // several frames per sample
  // At rest on a level table the accelerometers see about g, up or down on z.
  EXPECT_NEAR(std::abs(s.acc_m_s2[2]), 9.79, 0.05);
  hw->imuConnectButton()->click();
  EXPECT_FALSE(hw->imuSnapshot().open);
}

TEST_F(GuiTest, TheImuMonitorDecodesASimulatedStreamThroughAShippedProfile) {
  const QString profile = QString(NF_EXAMPLES_DIR) + "/imu-profiles/j1939-imu.json";
  {
    MainWindow window(options_);
    nf::ui::HardwarePanel* hw = window.hardwarePanel();
    hw->imuProfileField()->setText(profile);
    hw->imuConnectButton()->click();  // the simulated IMU speaks the profile's J1939 frames
    QTRY_VERIFY_WITH_TIMEOUT(hw->imuSnapshot().integrity.samples >= 20, 10000);
    const nf::ui::ImuSnapshot s = hw->imuSnapshot();
    EXPECT_TRUE(s.error.isEmpty()) << s.error.toStdString();
    EXPECT_TRUE(s.identity.contains("profile \"J1939")) << s.identity.toStdString();
    EXPECT_EQ(s.integrity.dropped_samples, 0u);
    EXPECT_EQ(s.integrity.unknown_frames, 0u);
    // The J1939 accelerometer's 0.01 m/s^2 still shows g on z at rest.
    EXPECT_NEAR(std::abs(s.acc_m_s2[2]), 9.79, 0.05);
    EXPECT_FALSE(hw->imuProfileField()->isEnabled());  // not while it is in use
    hw->imuConnectButton()->click();
    EXPECT_TRUE(hw->imuProfileField()->isEnabled());
  }
  MainWindow again(options_);  // remembered
  EXPECT_EQ(again.hardwarePanel()->imuProfileField()->text(), profile);
  again.hardwarePanel()->imuProfileField()->clear();
  again.hardwarePanel()->imuConnectButton()->click();  // empty: the native protocol, and forgotten
  QTRY_VERIFY_WITH_TIMEOUT(again.hardwarePanel()->imuSnapshot().integrity.samples >= 5, 10000);
  again.hardwarePanel()->imuConnectButton()->click();
  EXPECT_TRUE(QSettings().value("hardware/imu_profile").toString().isEmpty());
}

TEST_F(GuiTest, ABadImuProfileIsOneLineBesideTheFieldAndInTheEventLogAndNothingOpens) {
  MainWindow window(options_);
  nf::ui::HardwarePanel* hw = window.hardwarePanel();
  const QString bad = dir_.filePath("bad-profile.json");
  {
    QFile f(bad);
    ASSERT_TRUE(f.open(QIODevice::WriteOnly));
    f.write(R"({"name": "x", "dbc": "none.dbc", "sample_rate_hz": -5})");
  }
  hw->imuProfileField()->setText(bad);
  hw->imuConnectButton()->click();
  const QString line = hw->imuProfileError()->text();
  EXPECT_TRUE(hw->imuProfileError()->isVisibleTo(hw));
  EXPECT_TRUE(line.startsWith("IMU profile: " + bad + ": ")) << line.toStdString();
  EXPECT_FALSE(line.contains('\n')) << line.toStdString();
  EXPECT_FALSE(hw->imuSnapshot().open);
  EXPECT_EQ(hw->imuConnectButton()->text(), "Connect IMU");
  const auto& lines = window.eventLog()->lines();
  EXPECT_EQ(std::count_if(lines.begin(), lines.end(),
                          [&](const nf::ui::EventLogPanel::Line& l) { return l.message.contains(line); }),
            1);
  hw->imuConnectButton()->click();  // the same error again is not logged twice
  EXPECT_EQ(std::count_if(lines.begin(), lines.end(),
                          [&](const nf::ui::EventLogPanel::Line& l) { return l.message.contains(line); }),
            1);
}

TEST_F(GuiTest, AnImuThatCannotOpenSaysWhyOffTheGuiThreadAndTheMonitorOpensAgain) {
  MainWindow window(options_);
  nf::ui::HardwarePanel* hw = window.hardwarePanel();
  const QString missing = dir_.filePath("missing.log");
  hw->imuSourceField()->setCurrentText("candump");
  hw->imuFileField()->setText(missing);
  hw->imuConnectButton()->click();
  EXPECT_TRUE(hw->imuConnectBusy()->isVisibleTo(hw));  // until the monitor's thread reports
  // The open runs on the monitor's thread; its failure comes back as a queued signal.
  QTRY_VERIFY_WITH_TIMEOUT(!hw->imuMessage()->isEmpty(), 10000);
  // The operator's words, and the driver's (the file and errno) one click away.
  // A log that is not there is the settings' fault (the input guard refuses it before opening).
  EXPECT_EQ(hw->imuMessage()->sentence(),
            "cannot open the IMU: the IMU settings cannot be used: fix the source, the address or the profile");
  EXPECT_EQ(hw->imuMessage()->detail(), missing + ": cannot read candump log: No such file or directory");
  EXPECT_FALSE(hw->imuMessage()->detailLabel()->isVisibleTo(hw));
  hw->imuMessage()->detailsButton()->click();
  EXPECT_TRUE(hw->imuMessage()->detailLabel()->isVisibleTo(hw));
  EXPECT_EQ(hw->imuLiveLabel()->text(), "not connected");
  EXPECT_FALSE(hw->imuConnectBusy()->isVisibleTo(hw));
  EXPECT_EQ(hw->imuConnectButton()->text(), "Connect IMU");
  EXPECT_TRUE(hw->imuSourceField()->isEnabled());
  EXPECT_FALSE(hw->imuSnapshot().open);

  hw->imuSourceField()->setCurrentText("simulated");
  hw->imuConnectButton()->click();
  QTRY_VERIFY_WITH_TIMEOUT(hw->imuSnapshot().integrity.samples >= 5, 10000);
  QTRY_VERIFY_WITH_TIMEOUT(!hw->imuConnectBusy()->isVisibleTo(hw), 5000);  // opened
  EXPECT_TRUE(hw->imuSnapshot().error.isEmpty()) << hw->imuSnapshot().error.toStdString();
  EXPECT_TRUE(hw->imuMessage()->isEmpty()) << "the failed open's message is stale once an IMU opens";
  EXPECT_EQ(hw->imuConnectButton()->text(), "Disconnect IMU");
  hw->imuConnectButton()->click();
  EXPECT_FALSE(hw->imuSnapshot().open);
}

TEST_F(GuiTest, EmergencyStopStopsARunningCampaign) {
  MainWindow window(options_);
  nf::ui::CampaignPanel* panel = window.campaignPanel();
  ASSERT_TRUE(panel->plan().has_value());
  nf::bench::CampaignPlan paced = *panel->plan();
  paced.devices.simulation.speed = 20.0;  // a trial lasts about two wall seconds
  panel->setPlan(paced);
  window.show();
  QApplication::setActiveWindow(&window);
  ASSERT_TRUE(QTest::qWaitForWindowActive(&window));
  QSignalSpy ended(&window, &MainWindow::campaignEnded);
  panel->startButton()->click();
  const TrialQueueModel* queue = panel->queue();
  QTRY_VERIFY_WITH_TIMEOUT(queue->rows()[0].detail == "phase: coarse", 20000);
  QSignalSpy stored_action(&window, &MainWindow::operatorActionStored);
  QTest::keyClick(window.tabs(), Qt::Key_F12);  // the operator's shortcut, whichever tab has focus
  ASSERT_TRUE(ended.count() == 1 || ended.wait(20000));
  EXPECT_FALSE(ended.at(0).at(0).toBool());
  // Who pressed it is in the running campaign's stored trail, as for an e-stop between runs.
  QTRY_VERIFY_WITH_TIMEOUT(stored_action.count() >= 1, 10000);
  EXPECT_TRUE(stored_action.at(0).at(0).toBool())
      << "the operator's e-stop was not stored: " << window.eventLog()->lines().back().message.toStdString();
  EXPECT_TRUE(window.statusBar()->currentMessage().contains("emergency stop"))
      << window.statusBar()->currentMessage().toStdString();
  // The runner's reason in operator words on the Campaign tab, its own text behind Details….
  // A simulated campaign's table is made anew by Start: no fault to clear on a tab that is not
  // connected ("clear the fault on the Hardware tab" beside "not connected", with Clear fault off).
  EXPECT_EQ(panel->stopMessage()->sentence(),
            "the emergency stop is latched and the table is stopped: Start resumes the campaign (its simulated table "
            "starts without the fault)");
  EXPECT_TRUE(panel->stopMessage()->detail().startsWith("emergency stop: turntable emergency stop is latched"))
      << panel->stopMessage()->detail().toStdString();
  EXPECT_TRUE(window.statusBar()->currentMessage().contains(panel->stopMessage()->sentence()))
      << window.statusBar()->currentMessage().toStdString();

  nf::db::OpenMode mode;
  mode.read_only = true;
  const nf::db::Store store = nf::db::Store::open(options_.db_path.toStdString(), mode);
  const nf::bench::StoredReport stored = nf::bench::loadStoredReport(store);
  ASSERT_FALSE(stored.report.trials.empty());
  EXPECT_EQ(stored.report.trials[0].status, nf::bench::OutcomeStatus::kAborted);
  EXPECT_EQ(queue->rows()[0].status, "aborted");
  for (const auto& t : stored.report.trials) EXPECT_NE(t.status, nf::bench::OutcomeStatus::kCompleted);
  const auto events = store.events(*store.latestCampaignId());
  EXPECT_TRUE(std::any_of(events.begin(), events.end(), [](const nf::db::StoredEvent& e) {
    return e.event.kind == "estop" && e.event.message.rfind("EMERGENCY STOP (by ", 0) == 0;
  })) << "no stored line for the operator's e-stop";
  // A paced simulation keeps every live sample for display.
  window.livePanel()->drain();
  EXPECT_GT(window.livePanel()->samplesSeen(), 0u);
  EXPECT_EQ(window.livePanel()->samplesShown(), window.livePanel()->samplesSeen());
}

TEST_F(GuiTest, EscapeClosesADropDownAndNeverStopsTheTable) {
  MainWindow window(options_);
  window.show();
  QApplication::setActiveWindow(&window);
  ASSERT_TRUE(QTest::qWaitForWindowActive(&window));
  startSpinning(window);
  nf::ui::HardwarePanel* hw = window.hardwarePanel();
  QComboBox* combo = nullptr;
  for (QComboBox* c : hw->findChildren<QComboBox*>()) {
    if (combo == nullptr && c->isEnabled() && c->isVisible()) combo = c;
  }
  ASSERT_NE(combo, nullptr);
  combo->showPopup();
  QTRY_VERIFY_WITH_TIMEOUT(QApplication::activePopupWidget() != nullptr, 5000);
  QTest::keyClick(QApplication::activePopupWidget(), Qt::Key_Escape);
  QTRY_VERIFY_WITH_TIMEOUT(QApplication::activePopupWidget() == nullptr, 5000);
  QTest::keyClick(window.tabs(), Qt::Key_Escape);
  // Several polls later the table still turns and no e-stop bit is set.
  QTest::qWait(600);
  EXPECT_GT(std::abs(hw->lastStatus().rate_deg_s), 5.0);
  EXPECT_FALSE(hw->lastStatus().flags & nf::hal::status_bit::kEstop);
}

TEST_F(GuiTest, F12StopsTheTableWhileAMenuIsOpen) {
  MainWindow window(options_);
  window.show();
  QApplication::setActiveWindow(&window);
  ASSERT_TRUE(QTest::qWaitForWindowActive(&window));
  startSpinning(window);
  QMenu* file = window.menuBar()->findChild<QMenu*>();
  ASSERT_NE(file, nullptr);
  file->popup(window.mapToGlobal(QPoint(10, 10)));
  QTRY_VERIFY_WITH_TIMEOUT(QApplication::activePopupWidget() == file, 5000);
  QTest::keyClick(file, Qt::Key_F12);  // the popup holds the keyboard: a QAction shortcut would not fire
  QTRY_VERIFY_WITH_TIMEOUT(tableIsEstopped(window.hardwarePanel()), 10000);
  file->close();
}

TEST_F(GuiTest, F12StopsTheTableWhileAModalDialogIsOpen) {
  MainWindow window(options_);
  window.show();
  QApplication::setActiveWindow(&window);
  ASSERT_TRUE(QTest::qWaitForWindowActive(&window));
  startSpinning(window);
  QMessageBox box(QMessageBox::Information, "a dialog", "The operator reads this while the table turns.",
                  QMessageBox::Ok, &window);
  box.setWindowModality(Qt::ApplicationModal);
  box.show();
  QTRY_VERIFY_WITH_TIMEOUT(QApplication::activeModalWidget() == &box, 5000);
  QTest::keyClick(&box, Qt::Key_F12);
  QTRY_VERIFY_WITH_TIMEOUT(tableIsEstopped(window.hardwarePanel()), 10000);
  EXPECT_TRUE(box.isVisible());  // F12 stops the table; it does not answer the dialog
  const auto& lines = window.eventLog()->lines();
  EXPECT_TRUE(std::any_of(lines.begin(), lines.end(), [](const auto& l) { return l.kind == "estop"; }));
}

TEST_F(GuiTest, JogIsEnabledOnlyWhenItCanActAndTheEstopMessageClearsWithTheFault) {
  MainWindow window(options_);
  nf::ui::HardwarePanel* hw = window.hardwarePanel();
  EXPECT_FALSE(hw->runButton()->isEnabled());  // nothing connected
  EXPECT_FALSE(hw->stopButton()->isEnabled());
  startSpinning(window);
  EXPECT_TRUE(hw->moveButton()->isEnabled());
  EXPECT_FALSE(hw->clearFaultButton()->isEnabled());  // nothing to clear
  window.emergencyStop();
  QTRY_VERIFY_WITH_TIMEOUT(tableIsEstopped(hw), 10000);
  EXPECT_FALSE(hw->runButton()->isEnabled());
  EXPECT_FALSE(hw->moveButton()->isEnabled());
  EXPECT_TRUE(hw->stopButton()->isEnabled());
  EXPECT_TRUE(hw->clearFaultButton()->isEnabled());
  EXPECT_FALSE(hw->errorLabel()->text().isEmpty());
  hw->clearFaultButton()->click();
  QTRY_VERIFY_WITH_TIMEOUT((hw->lastStatus().flags & nf::hal::status_bit::kEstop) == 0, 10000);
  EXPECT_TRUE(hw->runButton()->isEnabled());
  EXPECT_FALSE(hw->clearFaultButton()->isEnabled());
  EXPECT_TRUE(hw->errorLabel()->text().isEmpty()) << hw->errorLabel()->text().toStdString();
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

TEST_F(GuiTest, UnsavedPlanEditsAskBeforeQuitting) {
  MainWindow window(options_);
  window.show();
  EXPECT_FALSE(window.campaignPanel()->isModified());
  window.campaignPanel()->repeatsField()->setValue(3);
  EXPECT_TRUE(window.campaignPanel()->isModified());
  answerNextMessageBox(QMessageBox::Cancel);
  EXPECT_FALSE(window.close());
  answerNextMessageBox(QMessageBox::Discard);
  EXPECT_TRUE(window.close());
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

// The log's red comes from the event's severity (stored or live) and, for the window's own lines,
// from their kind, never from the words: a failure's wording in an info line stays black, an alarm
// in plain words is red.
TEST(EventLogPanel, AlarmsAreRedByTheirSeverityNotByTheirWords) {
  nf::ui::EventLogPanel log;
  const auto red = [&log](int row) { return log.table()->item(row, 2)->foreground().color() == QColor(0xb0, 0, 0); };
  log.appendStored("2026-12-24T10:00:00.000Z", "trial", "trial 1 (fixed at 0 deg, attempt 1) ended", true);
  log.appendStored("2026-12-24T10:00:01.000Z", "info", "gate: x failed: wording of a failure, verdict fail", false);
  log.append("fault", "teardown: stop did not go out");
  log.append("estop", "emergency stop sent");
  log.append("error", "Allan: cannot read");
  log.append("info", "the words ' failed: ' and 'verdict fail' alone");
  const std::vector<bool> expected = {true, false, true, true, true, false};
  ASSERT_EQ(log.lines().size(), expected.size());
  for (std::size_t i = 0; i < expected.size(); ++i) {
    EXPECT_EQ(red(static_cast<int>(i)), expected[i]) << log.lines()[i].message.toStdString();
    EXPECT_EQ(log.lines()[i].alarm, expected[i]) << log.lines()[i].message.toStdString();
  }
  // A stored history: the same rule from the rows' severity.
  nf::db::StoredEvent alarm;
  alarm.event = nf::db::EventRecord("2026-12-24T10:00:02.000Z", "trial", "trial 2 finished: verdict pass",
                                    nf::db::EventSeverity::kAlarm);
  nf::db::StoredEvent info;
  info.event = nf::db::EventRecord("2026-12-24T10:00:03.000Z", "trial", "trial 3 failed: x");
  log.showStored({alarm, info});
  ASSERT_EQ(log.lines().size(), 2u);
  EXPECT_TRUE(red(0));
  EXPECT_FALSE(red(1));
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

TEST_F(GuiTest, CtrlSSavesThePlanToItsFileAndTheLastDatabaseComesBack) {
  const QString plan_copy = dir_.filePath("plan.json");
  ASSERT_TRUE(QFile::copy(kTinyCampaign, plan_copy));
  options_.campaign_path = plan_copy;
  {
    MainWindow window(options_);
    window.show();
    QApplication::setActiveWindow(&window);
    ASSERT_TRUE(QTest::qWaitForWindowActive(&window));
    window.campaignPanel()->repeatsField()->setValue(2);
    ASSERT_TRUE(window.campaignPanel()->isModified());
    QTest::keyClick(window.campaignPanel()->repeatsField(), Qt::Key_S, Qt::ControlModifier);
    EXPECT_FALSE(window.campaignPanel()->isModified());
    EXPECT_EQ(nf::bench::loadCampaignPlan(plan_copy.toStdString()).repeats, 2);
    EXPECT_TRUE(MainWindow::shortcutsText().contains("F12"));
  }
  // Relaunched without --db: the database of the last session, when it still exists.
  nf::db::Store::open(options_.db_path.toStdString());  // make it exist
  MainWindowOptions relaunch = options_;
  relaunch.db_path.clear();
  MainWindow again(relaunch);
  EXPECT_EQ(again.databasePath(), QFileInfo(options_.db_path).absoluteFilePath());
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

// Every field of the plan editor explains itself, and the ranges its tooltip gives are those of the
// plan's documentation (so the two cannot drift apart unnoticed).
TEST_F(GuiTest, EveryPlanFieldHasTheDocumentedTooltip) {
  nf::ui::CampaignPanel panel;
  int fields = 0;
  for (QGroupBox* box : {panel.planEditor(), panel.limitsEditor(), panel.labEditor()}) {
    for (QWidget* w : box->findChildren<QWidget*>()) {
      const bool input = qobject_cast<QAbstractSpinBox*>(w) || qobject_cast<QComboBox*>(w) ||
                         qobject_cast<QCheckBox*>(w) ||
                         (qobject_cast<QLineEdit*>(w) && !qobject_cast<QAbstractSpinBox*>(w->parentWidget()) &&
                          !qobject_cast<QComboBox*>(w->parentWidget()));
      if (!input) continue;
      ++fields;
      EXPECT_TRUE(w->toolTip().startsWith("campaign."))
          << w->metaObject()->className() << " " << w->toolTip().toStdString();
    }
  }
  EXPECT_EQ(fields, 2 + 1 + 4 + 3 + 1 + 2 + 2 + 1 + 4 * 2 + 2);  // name, azimuths, repeats, 4 algorithms, ..., lab

  QFile doc(QString(NF_DOCS_DIR) + "/campaign-plan.md");
  ASSERT_TRUE(doc.open(QIODevice::ReadOnly));
  const QStringList lines = QString::fromUtf8(doc.readAll()).split('\n');
  struct Field {
    const char* path;
    const char* doc_field;
    const char* allowed;
  };
  const Field checked[] = {
      {"campaign.name", "name", "1..200 characters"},
      {"campaign.azimuths_deg", "azimuths_deg", "in [0, 360)"},
      {"campaign.repeats", "repeats", "[1, 1000]"},
      {"campaign.durations.settle_s", "settle_s", "[0, 3600]"},
      {"campaign.durations.coarse_s", "coarse_s", "[1, 3600]"},
      {"campaign.durations.fine_s", "fine_s", "[1, 86400]"},
      {"campaign.rotation_rate_deg_s", "rotation_rate_deg_s", "[0.1, 360]"},
      {"campaign.two_position.flip_time_s", "flip_time_s", "[0, 86400]"},
      {"campaign.two_position.flip_duration_s", "flip_duration_s", "[0.1, 600]"},
      {"campaign.order.seed", "seed", "[0, 2^64 − 1]"},
      {"campaign.max_attempts", "max_attempts", "[1, 100]"},
      {"campaign.bench_id", "bench_id", "1..63 letters, digits"},
      {"campaign.publish_to", "publish_to", "connection string without a password"},
  };
  for (const Field& f : checked) {
    SCOPED_TRACE(f.path);
    const QString help = nf::ui::CampaignPanel::planFieldHelp(f.path);
    EXPECT_TRUE(help.contains(QString::fromUtf8(f.allowed))) << help.toStdString();
    QWidget* w = panel.fieldForPath(f.path);
    ASSERT_NE(w, nullptr);
    EXPECT_EQ(w->toolTip(), help);
    const QString row_start = QString("| `%1` |").arg(f.doc_field);
    EXPECT_TRUE(std::any_of(
        lines.begin(), lines.end(),
        [&](const QString& l) { return l.startsWith(row_start) && l.contains(QString::fromUtf8(f.allowed)); }))
        << "docs/campaign-plan.md has no row " << row_start.toStdString() << " allowing " << f.allowed;
  }
  EXPECT_TRUE(nf::ui::CampaignPanel::planFieldHelp("campaign.limits.fixed.pass_deg").contains("(0, 180]"));
}

// The editor is the plan's table: every field the table offers an editor has a widget, whose
// range lets the operator type beyond the plan's (so the plan's refusal, not the spin box, says
// what is allowed), which shows the table's default for a plan that leaves it out and whose
// tooltip is the table's help. A field added to the table is either in the form or among those
// the editor keeps from the file (docs/desktop-app.md "Campaign"), never silently neither.
TEST_F(GuiTest, EveryFieldOfThePlansTableIsInTheFormWithItsRangeDefaultAndHelp) {
  nf::ui::CampaignPanel panel;
  const nf::bench::CampaignPlan defaults = nf::bench::campaignPlanFromJson({{"name", "d"}, {"azimuths_deg", {0.0}}});
  panel.setPlan(defaults);
  const std::vector<std::string> kept_from_file = {
      "version",   "description", "unit_under_test.",       "operator", "bench.", "devices.",
      "mounting.", "gates.",      "converge_threshold_deg", "units"};
  int shown = 0;
  for (const nf::bench::PlanFieldInfo& f : nf::bench::planFields()) {
    SCOPED_TRACE(f.path);
    const std::string path = "campaign." + f.path;
    if (f.group == nf::bench::PlanFieldGroup::kFileOnly) {
      EXPECT_TRUE(std::any_of(kept_from_file.begin(), kept_from_file.end(), [&](const std::string& k) {
        return f.path.rfind(k, 0) == 0;
      })) << "a field neither in the editor nor kept from the file";
      EXPECT_EQ(panel.fieldForPath(path), nullptr);
      continue;
    }
    ++shown;
    QWidget* w = panel.fieldForPath(path);
    ASSERT_NE(w, nullptr) << "no widget";
    EXPECT_FALSE(f.label.empty());
    EXPECT_FALSE(f.help.empty());
    const QString help = nf::ui::CampaignPanel::planFieldHelp(path);
    EXPECT_TRUE(help.startsWith(QString::fromStdString(path + ": ")));
    if (f.kind == nf::bench::PlanFieldKind::kChoiceList) {
      const QList<QCheckBox*> boxes = w->findChildren<QCheckBox*>();
      int found = 0;
      for (const std::string& c : f.choices) {
        for (QCheckBox* b : boxes) {
          if (b->text().toStdString() != c) continue;
          ++found;
          EXPECT_EQ(b->toolTip(), help);
          EXPECT_EQ(b->isChecked(),
                    std::find(f.default_value.begin(), f.default_value.end(), c) != f.default_value.end());
        }
      }
      EXPECT_EQ(found, static_cast<int>(f.choices.size()));
      continue;
    }
    EXPECT_EQ(w->toolTip(), help);
    if (auto* spin = qobject_cast<QDoubleSpinBox*>(w)) {
      ASSERT_TRUE(f.range.has_value());
      EXPECT_LT(spin->minimum(), f.range->lo);
      EXPECT_GT(spin->maximum(), f.range->hi);
      EXPECT_DOUBLE_EQ(spin->value(), f.default_value.get<double>());
      EXPECT_TRUE(spin->suffix().endsWith(QString::fromStdString(f.unit)));
    } else if (auto* ispin = qobject_cast<QSpinBox*>(w)) {
      if (f.range) {
        EXPECT_LT(ispin->minimum(), f.range->lo);
        EXPECT_GT(ispin->maximum(), f.range->hi);
      }
      EXPECT_EQ(ispin->value(), f.default_value.get<int>());
    } else if (auto* combo = qobject_cast<QComboBox*>(w)) {
      ASSERT_EQ(combo->count(), static_cast<int>(f.choices.size()));
      for (int i = 0; i < combo->count(); ++i) EXPECT_EQ(combo->itemText(i).toStdString(), f.choices[i]);
      EXPECT_EQ(combo->currentText().toStdString(), f.default_value.get<std::string>());
    } else if (auto* line = qobject_cast<QLineEdit*>(w)) {
      if (f.kind == nf::bench::PlanFieldKind::kText && f.path != "name") {
        EXPECT_EQ(line->text().toStdString(), "");
      }
    } else {
      ADD_FAILURE() << "a widget of no known kind: " << w->metaObject()->className();
    }
  }
  EXPECT_EQ(shown, 13 + 4 * 2 + 2);  // the Plan box's 13 rows, 4 algorithms × 2 limits, the lab line
}

// On each screen the window's first size (MainWindow::firstSize: the screen less the frame's and
// the panels' share) holds the window's minimum in every state of a run, and there every table
// shows all its columns and rows without a horizontal scroll or a cut header or cell, on every tab
// and on every sub-tab of Results and Analysis; every label shows its whole text; a long stop
// message wraps instead of widening the window. Measured with the font of an X desktop (the issue's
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
    // A day's trail is read in the docked log: at least four of its rows show (the issue found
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

// The Hardware tab at 1280x800 with both devices connected and streaming: every label shows its
// whole text (a wrapped label is as tall as its text needs) inside its group box. The IMU box was
// cut off at the bottom with three address rows and a two-line note.
TEST_F(GuiTest, HardwareTabShowsEveryLabelWholeAt1280x800) {
  // The font of the screens the layout is made for (the offscreen one is a third wider; with it
  // the event log's four rows leave the connected devices' wrapped lines too little height).
  const nf_gui_test::DesktopFont font(nf_gui_test::DesktopFont::xDesktop());
  MainWindow window(options_);
  window.resize(1280, 800);
  window.show();
  ASSERT_TRUE(QTest::qWaitForWindowExposed(&window));
  nf::ui::HardwarePanel* hw = window.hardwarePanel();
  window.tabs()->setCurrentWidget(hw);
  hw->connectButton()->click();
  QTRY_VERIFY_WITH_TIMEOUT(hw->isConnected(), 10000);
  hw->imuConnectButton()->click();
  QTRY_VERIFY_WITH_TIMEOUT(hw->imuSnapshot().integrity.samples >= 20, 10000);
  QTest::qWait(500);  // a few refreshes of the live and integrity lines
  for (QLabel* label : hw->findChildren<QLabel*>()) {
    if (!label->isVisible() || label->text().isEmpty()) continue;
    SCOPED_TRACE(label->text().left(60).toStdString());
    if (label->wordWrap()) {
      EXPECT_GE(label->height(), label->heightForWidth(label->width())) << "wrapped text cut at the bottom";
    } else {
      EXPECT_GE(label->width(), label->sizeHint().width()) << "text cut at the right";
    }
    const QWidget* box = label->parentWidget();
    while (box != nullptr && qobject_cast<const QGroupBox*>(box) == nullptr && box != hw) box = box->parentWidget();
    ASSERT_NE(box, nullptr);
    const QRect in_box(label->mapTo(box, QPoint(0, 0)), label->size());
    EXPECT_TRUE(box->rect().contains(in_box)) << "label outside its box";
  }
  hw->imuConnectButton()->click();
  hw->connectButton()->click();
}

// A TCP port whose connects hang: a listener with a full accept queue (backlog 0 and connections
// nobody accepts), so the kernel drops further SYNs and a client waits for its connect timeout.
class BlackholePort {
 public:
  BlackholePort() {
    listener_ = socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    // Without the listener the test would measure a refused connect, not a hanging one.
    if (bind(listener_, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0 || listen(listener_, 0) != 0) {
      throw std::system_error(errno, std::generic_category(), "BlackholePort: bind/listen on 127.0.0.1");
    }
    socklen_t len = sizeof addr;
    getsockname(listener_, reinterpret_cast<sockaddr*>(&addr), &len);
    port_ = ntohs(addr.sin_port);
    for (int& fd : fillers_) {
      fd = socket(AF_INET, SOCK_STREAM, 0);
      fcntl(fd, F_SETFL, O_NONBLOCK);
      // Non-blocking: EINPROGRESS is the queue filling, anything else a port that would not hang.
      if (connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0 && errno != EINPROGRESS) {
        throw std::system_error(errno, std::generic_category(), "BlackholePort: filling the accept queue");
      }
    }
  }
  ~BlackholePort() {
    for (int fd : fillers_) close(fd);
    close(listener_);
  }
  int port() const { return port_; }

 private:
  int listener_ = -1;
  int port_ = 0;
  int fillers_[3] = {-1, -1, -1};
};

// Connecting takes the driver's retries (4 attempts of 1 s here): the panel shows it is busy, the
// window goes on handling events meanwhile, and the failure is told in operator words with the
// driver's text one click away and in the event log's line.
TEST_F(GuiTest, ConnectingShowsItIsBusyNeverBlocksTheWindowAndAnUnreachableTableIsToldInOperatorWords) {
  MainWindow window(options_);
  window.show();
  nf::ui::HardwarePanel* hw = window.hardwarePanel();
  const BlackholePort blackhole;
  hw->transportField()->setCurrentIndex(1);  // Modbus TCP
  hw->hostField()->setText("127.0.0.1");
  hw->portField()->setValue(blackhole.port());
  int live_ticks = 0;  // timer events handled while the connect was under way
  QTimer ticker;
  QObject::connect(&ticker, &QTimer::timeout, [&] {
    if (hw->connectBusy()->isVisibleTo(hw) && hw->errorMessage()->isEmpty()) ++live_ticks;
  });
  ticker.start(20);
  hw->connectButton()->click();
  EXPECT_TRUE(hw->connectBusy()->isVisibleTo(hw));
  EXPECT_FALSE(hw->connectButton()->isEnabled());
  QTRY_VERIFY_WITH_TIMEOUT(!hw->errorMessage()->isEmpty(), 30000);
  ticker.stop();
  // At 20 ms a tick, 25 ticks is half a second of a connect that took seconds.
  EXPECT_GE(live_ticks, 25);
  EXPECT_FALSE(hw->connectBusy()->isVisibleTo(hw));
  EXPECT_FALSE(hw->isConnected());
  EXPECT_EQ(hw->errorMessage()->sentence(),
            "cannot reach the turntable controller: check that it is on, the cable and the address");
  const QString url = QString("tcp://127.0.0.1:%1").arg(blackhole.port());
  EXPECT_TRUE(hw->errorMessage()->detail().startsWith("modbus: connect " + url + "?unit=1 failed after 4 attempt(s)"))
      << hw->errorMessage()->detail().toStdString();
  EXPECT_FALSE(hw->errorMessage()->detailLabel()->isVisibleTo(hw));
  hw->errorMessage()->detailsButton()->click();
  EXPECT_TRUE(hw->errorMessage()->detailLabel()->isVisibleTo(hw));
  EXPECT_EQ(hw->errorMessage()->detailLabel()->text(), hw->errorMessage()->detail());
  const auto& lines = window.eventLog()->lines();
  ASSERT_FALSE(lines.empty());
  EXPECT_EQ(lines.back().kind, "error");
  EXPECT_EQ(lines.back().message,
            "turntable: " + hw->errorMessage()->sentence() + " (" + hw->errorMessage()->detail() + ")");
  // It was never connected: no "disconnected" line before the error.
  EXPECT_TRUE(std::none_of(lines.begin(), lines.end(), [](const auto& l) { return l.kind == "disconnect"; }));
}

// The Hardware tab holds the table's ownership lock in the window's database while it is connected
// to a table on the bus (a real Modbus server here, the simulated rig's): another process's jog is
// refused the table meanwhile, naming this one; Disconnect releases it; and a table another process
// holds is refused at Connect, naming that process, with nothing sent to the table.
TEST_F(GuiTest, TheHardwareTabHoldsTheTablesLockWhileConnectedAndIsRefusedATableAnotherProcessHolds) {
  nf::bench::SimulatedRigConfig rc;
  rc.imu = false;
  rc.speed = 0.25;  // a quarter of wall time: the other process's move below lasts seconds
  nf::bench::SimulatedRig rig(rc);
  const QString url = QString("tcp://127.0.0.1:%1").arg(rig.serverPort());
  const QString db = options_.db_path;
  const std::string resource = "turntable:tcp:local:" + std::to_string(rig.serverPort());
  auto holders = [&] {
    nf::db::OpenMode m;
    m.create_if_missing = false;
    m.read_only = true;
    return nf::db::Store::open(db.toStdString(), m).locks();
  };
  MainWindow window(options_);
  nf::ui::HardwarePanel* hw = window.hardwarePanel();
  hw->transportField()->setCurrentIndex(1);  // Modbus TCP
  hw->hostField()->setText("127.0.0.1");
  hw->portField()->setValue(rig.serverPort());
  hw->connectButton()->click();
  QTRY_VERIFY_WITH_TIMEOUT(hw->isConnected(), 20000);
  std::vector<nf::db::LockHolder> held = holders();
  ASSERT_EQ(held.size(), 1u);
  EXPECT_EQ(held[0].resource, resource);
  EXPECT_EQ(held[0].pid, static_cast<std::int64_t>(getpid()));

  QProcess jog;
  jog.start(NF_NFBENCH, {"turntable", "--connect", url, "--db", db, "move", "10"});
  ASSERT_TRUE(jog.waitForFinished(30000));
  EXPECT_EQ(jog.exitCode(), 6);
  const QString refusal = QString::fromUtf8(jog.readAllStandardError());
  EXPECT_TRUE(refusal.contains(", test_gui; lock 'turntable:tcp:local:")) << refusal.toStdString();
  EXPECT_TRUE(refusal.contains(QString("is held by another nfbench process (pid %1 on host").arg(getpid())))
      << refusal.toStdString();
  EXPECT_EQ(refusal.count('\n'), 1) << refusal.toStdString();
  EXPECT_LT(std::abs(hw->lastStatus().angle_deg), 0.01);  // the refused move never reached the table

  hw->connectButton()->click();  // Disconnect
  QTRY_VERIFY_WITH_TIMEOUT(!hw->isConnected(), 20000);
  QTRY_VERIFY_WITH_TIMEOUT(holders().empty(), 10000);

  // Another process holds the table now (a move it waits for): Connect is refused, naming it.
  QProcess mover;
  mover.start(NF_NFBENCH, {"turntable", "--connect", url, "--db", db, "move", "180", "--wait", "--wait-timeout", "60"});
  QTRY_VERIFY_WITH_TIMEOUT(!holders().empty(), 20000);
  EXPECT_EQ(holders()[0].pid, mover.processId());
  hw->errorMessage()->clear();
  hw->connectButton()->click();
  QTRY_VERIFY_WITH_TIMEOUT(!hw->errorMessage()->isEmpty(), 20000);
  EXPECT_FALSE(hw->isConnected());
  const QString sentence = hw->errorMessage()->sentence();
  EXPECT_TRUE(sentence.startsWith("turntable " + url)) << sentence.toStdString();
  EXPECT_TRUE(sentence.contains(", nfbench; lock '" + QString::fromStdString(resource) + "' in " + db))
      << sentence.toStdString();
  EXPECT_TRUE(sentence.contains(QString("is held by another nfbench process (pid %1 on host").arg(mover.processId())))
      << sentence.toStdString();
  ASSERT_TRUE(mover.waitForFinished(60000));
  EXPECT_EQ(mover.exitCode(), 0) << mover.readAllStandardError().toStdString();
  EXPECT_TRUE(holders().empty());
}

// A command the table refuses for its latched e-stop: the operator's sentence, the Modbus exception
// behind Details…, and the message goes once the fault is cleared (a stale red line misleads).
TEST_F(GuiTest, ARefusedMoveSaysWhyInOperatorWordsAndItsMessageClearsWhenTheFaultDoes) {
  MainWindow window(options_);
  nf::ui::HardwarePanel* hw = window.hardwarePanel();
  startSpinning(window);
  window.emergencyStop();
  QTRY_VERIFY_WITH_TIMEOUT(tableIsEstopped(hw), 10000);
  // Move is disabled now; a command that raced the e-stop reaches the table all the same.
  nf::ui::TurntableController* c = hw->controller();
  QMetaObject::invokeMethod(
      c, [c] { c->moveTo(45.0); }, Qt::QueuedConnection);
  QTRY_VERIFY_WITH_TIMEOUT(hw->errorMessage()->sentence().contains("refused the move"), 10000);
  EXPECT_EQ(hw->errorMessage()->sentence(),
            "the turntable refused the move: the emergency stop is latched; clear the fault first");
  const QString detail = hw->errorMessage()->detail();
  EXPECT_TRUE(detail.contains("exception 4 server device failure")) << detail.toStdString();
  EXPECT_TRUE(detail.contains("refused while fault 'emergency stop' is latched")) << detail.toStdString();
  EXPECT_TRUE(hw->errorMessage()->detailsButton()->isVisibleTo(hw));
  const auto& lines = window.eventLog()->lines();
  EXPECT_TRUE(std::any_of(lines.begin(), lines.end(), [&](const auto& l) {
    return l.kind == "error" && l.message.contains("refused the move") && l.message.contains(detail);
  }));

  hw->clearFaultButton()->click();
  QTRY_VERIFY_WITH_TIMEOUT((hw->lastStatus().flags & nf::hal::status_bit::kEstop) == 0, 10000);
  EXPECT_TRUE(hw->errorMessage()->isEmpty()) << hw->errorMessage()->sentence().toStdString();
  EXPECT_TRUE(hw->errorLabel()->text().isEmpty());
}

// The Hardware tab during a campaign shows the campaign's table and IMU from the run's progress
// (the panel itself connects to nothing: no second Modbus master on the campaign's table), with
// jog off and the reason shown; after the run, the panel's own (here: no) connection again.
TEST_F(GuiTest, DuringACampaignTheHardwareTabShowsTheCampaignsDevicesAndAfterItThePanelsOwn) {
  MainWindow window(options_);
  window.show();
  nf::ui::HardwarePanel* hw = window.hardwarePanel();
  nf::ui::CampaignPanel* panel = window.campaignPanel();
  EXPECT_EQ(hw->angleLabel()->text(), "-");
  QSignalSpy ended(&window, &MainWindow::campaignEnded);
  startPacedCampaign(window);
  const TrialQueueModel* queue = panel->queue();
  QTRY_VERIFY_WITH_TIMEOUT(queue->rows()[0].detail == "phase: coarse" && hw->angleLabel()->text() != "-", 20000);
  EXPECT_TRUE(
      hw->statusSourceLabel()->text().startsWith("the campaign's turntable (read-only): modbus tcp://127.0.0.1:"))
      << hw->statusSourceLabel()->text().toStdString();
  EXPECT_TRUE(hw->statusSourceLabel()->text().contains("simulated at 20× wall time"))
      << hw->statusSourceLabel()->text().toStdString();
  // After the move and the settle the table stands at the trial's azimuth.
  const double angle_deg = hw->angleLabel()->text().section(' ', 0, 0).toDouble();
  const double azimuth_deg = queue->rows()[0].spec.azimuth_deg;
  EXPECT_LT(std::abs(std::remainder(angle_deg - azimuth_deg, 360.0)), 0.01) << angle_deg << " vs " << azimuth_deg;
  EXPECT_TRUE(hw->imuLiveLabel()->text().startsWith("the campaign's IMU: "))
      << hw->imuLiveLabel()->text().toStdString();
  EXPECT_TRUE(hw->imuLiveLabel()->text().endsWith(" at 100 Hz")) << hw->imuLiveLabel()->text().toStdString();
  QTRY_VERIFY_WITH_TIMEOUT(hw->imuIntegrityLabel()->text().startsWith("campaign trial 1: ") &&
                               !hw->imuIntegrityLabel()->text().startsWith("campaign trial 1: 0 samples"),
                           10000);
  EXPECT_FALSE(hw->isConnected());  // the panel opened no connection of its own
  EXPECT_FALSE(hw->moveButton()->isEnabled());
  EXPECT_TRUE(hw->jogReasonLabel()->isVisibleTo(hw));
  EXPECT_EQ(hw->jogReasonLabel()->text(), "Jog is off: a campaign owns the table while it runs.");
  EXPECT_FALSE(hw->connectButton()->isEnabled());  // the campaign owns the devices

  answerNextMessageBox(QMessageBox::Yes);  // "Abort the campaign?"

  window.abortAction()->trigger();
  ASSERT_TRUE(ended.count() == 1 || ended.wait(20000));
  EXPECT_EQ(hw->statusSourceLabel()->text(), "this panel's connection: not connected");
  EXPECT_EQ(hw->angleLabel()->text(), "-");
  EXPECT_EQ(hw->imuLiveLabel()->text(), "not connected");
  EXPECT_TRUE(hw->connectButton()->isEnabled());
  EXPECT_EQ(hw->jogReasonLabel()->text(), "Jog is off: connect the turntable first.");
}

// At speed max the runner reports progress hundreds of times a second: the campaign's devices are
// drawn at most at 10 Hz, the first report of a trial at once, and the last report of a burst when
// the burst ends, so the display never stays behind.
TEST_F(GuiTest, ABurstOfCampaignProgressIsDrawnAtTenHertzAndEndsOnItsLastReport) {
  nf::ui::HardwarePanel hw(true);
  hw.setCampaignRunning(true);
  nf::ui::ProgressInfo info;
  info.devices.known = true;
  info.devices.in_trial = true;
  info.devices.has_table_status = true;
  info.devices.table_identity = "simulated";
  info.devices.imu_identity = "simulated";
  info.devices.imu_rate_hz = 100.0;
  const auto shown = [](double rad) { return QString("%1 deg").arg(rad * nf::units::kDegPerRad, 0, 'f', 3); };
  for (int i = 0; i < 50; ++i) {
    info.devices.table.position = 0.01 * i;
    hw.showCampaignDevices(info);
  }
  EXPECT_EQ(hw.angleLabel()->text(), shown(0.0));  // the trial's first report; the rest are held
  QTRY_VERIFY_WITH_TIMEOUT(hw.angleLabel()->text() == shown(0.49), 2000);
  info.index = 1;
  info.devices.table.position = 1.0;
  hw.showCampaignDevices(info);
  EXPECT_EQ(hw.angleLabel()->text(), shown(1.0));  // a new trial at once
  EXPECT_TRUE(hw.imuIntegrityLabel()->text().startsWith("campaign trial 2"))
      << hw.imuIntegrityLabel()->text().toStdString();
}

// With the panel's own table connected, the reason jog is off during a campaign is the campaign.
TEST_F(GuiTest, JogIsOffDuringACampaignWithTheReasonShown) {
  MainWindow window(options_);
  window.show();
  nf::ui::HardwarePanel* hw = window.hardwarePanel();
  hw->connectButton()->click();
  QTRY_VERIFY_WITH_TIMEOUT(hw->isConnected(), 10000);
  EXPECT_FALSE(hw->jogReasonLabel()->isVisibleTo(hw));
  QSignalSpy ended(&window, &MainWindow::campaignEnded);
  startPacedCampaign(window);
  EXPECT_EQ(hw->jogReasonLabel()->text(),
            "Jog is off: a campaign owns the table while it runs (Stop and the e-stop still act).");
  // Its table may be the campaign's: the panel stops polling it (at 5 Hz it would answer 5 a second).
  QTest::qWait(300);  // a poll already under way may still answer
  QSignalSpy polls(hw, &nf::ui::HardwarePanel::statusUpdated);
  QTest::qWait(1000);
  EXPECT_EQ(polls.count(), 0);
  answerNextMessageBox(QMessageBox::Yes);  // "Abort the campaign?"
  window.abortAction()->trigger();
  ASSERT_TRUE(ended.count() == 1 || ended.wait(20000));
  QTRY_VERIFY_WITH_TIMEOUT(polls.count() >= 2, 5000);  // polling again
  EXPECT_FALSE(hw->jogReasonLabel()->isVisibleTo(hw));
  EXPECT_EQ(hw->statusSourceLabel()->text(), "this panel's connection");
  EXPECT_TRUE(hw->runButton()->isEnabled());
}

TEST_F(GuiTest, BeforeStartTheCampaignTabShowsTheDevicesTheRunWillUse) {
  {
    MainWindow window(options_);  // --sim
    nf::ui::CampaignPanel* panel = window.campaignPanel();
    window.show();
    EXPECT_TRUE(panel->devicesLabel()->isVisibleTo(panel));
    EXPECT_EQ(panel->devicesLabel()->text(), "Devices: simulated table and IMU, speed max, seed 5, 100 Hz");
    nf::bench::CampaignPlan plan = *panel->plan();
    plan.devices.simulation.speed = 20.0;
    panel->setPlan(plan);
    EXPECT_EQ(panel->devicesLabel()->text(), "Devices: simulated table and IMU, speed 20× wall time, seed 5, 100 Hz");
    plan.bench.reference = nf::bench::ReferenceSource::kSurveyed;  // 'truth' needs the simulated pair
    plan.bench.surveyed_heading_deg = 30.0;
    plan.devices.turntable.kind = nf::bench::TurntableKind::kModbus;
    plan.devices.turntable.url = "tcp://10.1.2.3:502";
    plan.devices.imu.kind = nf::bench::ImuKind::kSocketCan;
    plan.devices.imu.interface = "can1";
    plan.devices.imu.sample_rate_hz = 200.0;
    panel->setPlan(plan);
    ASSERT_TRUE(panel->plan().has_value()) << panel->validationMessage().toStdString();
    EXPECT_EQ(panel->devicesLabel()->text(),
              "Devices: simulated table and IMU (--sim, not the plan's), speed 20× wall time, seed 5, 200 Hz");
  }
  options_.simulated = false;
  MainWindow window(options_);
  nf::ui::CampaignPanel* panel = window.campaignPanel();
  nf::bench::CampaignPlan plan = *panel->plan();
  plan.bench.reference = nf::bench::ReferenceSource::kSurveyed;
  plan.bench.surveyed_heading_deg = 30.0;
  plan.devices.turntable.kind = nf::bench::TurntableKind::kModbus;
  plan.devices.turntable.url = "tcp://10.1.2.3:502";
  plan.devices.imu.kind = nf::bench::ImuKind::kSlcan;
  plan.devices.imu.port = "/dev/ttyACM1";
  plan.devices.imu.bitrate = 500000;
  panel->setPlan(plan);
  ASSERT_TRUE(panel->plan().has_value()) << panel->validationMessage().toStdString();
  EXPECT_EQ(panel->devicesLabel()->text(),
            "Devices: real, wall time: turntable Modbus tcp://10.1.2.3:502; IMU on SLCAN /dev/ttyACM1 at 500000 bit/s "
            "at 100 Hz");
}

// The IMU link's trouble (here: frames whose CRC fails, replayed from a candump log) is one sentence
// with the counts behind Details…, and the warning goes once the counter has stopped growing.
TEST_F(GuiTest, TheImuLinksTroubleIsToldInOperatorWordsAndClearsWhenItStops) {
  MainWindow window(options_);
  nf::ui::HardwarePanel* hw = window.hardwarePanel();
  const QString log = dir_.filePath("bad-crc.log");
  {
    QFile f(log);
    ASSERT_TRUE(f.open(QIODevice::WriteOnly));
    // Angle-increment frames (id 0x101) of zeros: their CRC byte 0 is not the CRC-8 of the rest.
    for (int i = 0; i < 3; ++i)
      f.write(QString("(1700000000.%1) can0 101#0000000000000000\n").arg(i * 10000, 6, 10, QChar('0')).toLatin1());
  }
  hw->imuSourceField()->setCurrentText("candump");
  hw->imuFileField()->setText(log);
  hw->imuConnectButton()->click();
  QTRY_VERIFY_WITH_TIMEOUT(!hw->imuMessage()->isEmpty(), 5000);
  QElapsedTimer shown;
  shown.start();
  EXPECT_EQ(hw->imuSnapshot().integrity.crc_errors, 3u);
  EXPECT_EQ(hw->imuMessage()->sentence(),
            "the IMU's frames fail their CRC check: check the CAN cable and its termination");
  EXPECT_EQ(hw->imuMessage()->detail(), "3 CRC error(s) (3 in all)");
  // The log has ended: no more errors, so the warning is stale after its hold (3 s).
  QTRY_VERIFY_WITH_TIMEOUT(hw->imuMessage()->isEmpty(), 10000);
  EXPECT_GE(shown.elapsed(), 2500);
  hw->imuConnectButton()->click();
}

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

// The ETA after a pause: frozen while held, and after Resume computed without the time held. The
// runner's estimate counts wall time since Start, so a panel passing it on would show the held
// time times the trials left: with 999 trials left, 1.5 s held is 25 minutes more.
TEST(CampaignPanelEta, AfterResumeTheEtaLeavesOutTheTimeHeld) {
  nf::ui::CampaignPanel panel;
  panel.setPlan(nf::bench::loadCampaignPlan(kTinyCampaign.toStdString()));
  const auto shown_eta = [&] {
    const QRegularExpressionMatch m =
        QRegularExpression("ETA (\\d+):(\\d\\d):(\\d\\d)").match(panel.progressLabel()->text());
    EXPECT_TRUE(m.hasMatch()) << panel.progressLabel()->text().toStdString();
    return m.captured(1).toDouble() * 3600 + m.captured(2).toDouble() * 60 + m.captured(3).toDouble();
  };
  constexpr int kLeft = 999;
  nf::ui::ProgressInfo p;
  p.position = 2;
  p.total = kLeft + 1;
  p.finished = 1;
  p.index = 1;
  p.algorithm = "fixed";
  p.phase = "coarse";
  QElapsedTimer since_start;
  panel.onStarted(false);
  since_start.start();
  QTest::qWait(500);
  // The runner's estimate: its run time per trial done × trials left.
  p.eta_s = since_start.elapsed() / 1000.0 * kLeft;
  panel.onProgress(p);
  const double before_pause = shown_eta();
  EXPECT_NEAR(before_pause, p.eta_s, 1.0);

  panel.setPausedState(true);
  nf::ui::ProgressInfo held = p;
  held.state = nf::bench::RunProgress::State::kPaused;
  held.phase = "paused";
  QElapsedTimer held_clock;
  panel.onProgress(held);
  held_clock.start();
  QTest::qWait(1500);
  panel.onProgress(held);
  EXPECT_EQ(shown_eta(), before_pause);  // frozen while paused
  panel.setPausedState(false);
  const double held_s = held_clock.elapsed() / 1000.0;

  const double run_s = since_start.elapsed() / 1000.0;
  p.eta_s = run_s * kLeft;  // the runner's, the held time in it
  panel.onProgress(p);
  const double expected = (run_s - held_s) * kLeft;
  // The clocks of the test and the panel differ by the few milliseconds between their reads: ×999
  // that is seconds; 5 % is loose for those and tight against the held time (+300 %).
  EXPECT_NEAR(shown_eta(), expected, 0.05 * expected);
  EXPECT_LT(shown_eta(), 0.5 * p.eta_s) << "the ETA counts the time held";
}

TEST(LivePanel, WaitsForDataLinksItsTimeAxesAndDrawsGyroZUnderXAndY) {
  nf::ui::LivePanel live;
  live.resize(1200, 700);
  const QList<nf::ui::PlotWidget*> plots = {live.headingPlot(), live.gyroPlot(), live.accPlot(), live.tablePlot()};
  for (nf::ui::PlotWidget* p : plots) {
    p->replotNow();
    EXPECT_TRUE(p->placeholderShown());
  }
  for (int i = 0; i <= 100; ++i) {
    for (nf::ui::PlotWidget* p : {live.gyroPlot(), live.accPlot(), live.tablePlot()})
      p->append(p->curveNames().first(), i, i * 0.5);
  }
  for (nf::ui::PlotWidget* p : plots) p->replotNow();
  EXPECT_FALSE(live.gyroPlot()->placeholderShown());
  live.gyroPlot()->zoomTo({10.0, 20.0}, {0.0, 5.0});
  for (nf::ui::PlotWidget* p : plots) {
    EXPECT_DOUBLE_EQ(p->xInterval().min, 10.0);
    EXPECT_DOUBLE_EQ(p->xInterval().max, 20.0);
  }
  live.tablePlot()->resetView();
  for (nf::ui::PlotWidget* p : plots) EXPECT_FALSE(p->isZoomed());
  const QStringList order = live.gyroPlot()->drawOrder();
  EXPECT_EQ(order.indexOf("gyro z"), 0) << order.join(", ").toStdString();
  EXPECT_GT(order.indexOf("gyro x"), order.indexOf("gyro y"));
}

}  // namespace

int main(int argc, char** argv) {
  return runGuiTests(argc, argv);
}
