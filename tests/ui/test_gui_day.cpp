// The desktop app over a lab's day, offscreen: a campaign stopped in one session and resumed after
// a relaunch from the database alone, a resume that never silently changes the unit, nothing that
// swaps the plan or the database under a running campaign, one e-stop per press of F12 whatever
// the auto-repeat, the operator's jog actions in the stored trail, and a first size that fits.
#include <gtest/gtest.h>

#include <cmath>

#include <QAction>
#include <QComboBox>
#include <QDialogButtonBox>
#include <QDockWidget>
#include <QFile>
#include <QFileInfo>
#include <QKeyEvent>
#include <QLabel>
#include <QLineEdit>
#include <QPushButton>
#include <QSettings>
#include <QSignalSpy>

#include <algorithm>

#include "nf/bench/campaign_plan.h"
#include "nf/bench/campaign_runner.h"
#include "nf/database/store.h"
#include "nf/ui/event_log_panel.h"
#include "nf/ui/live_panel.h"
#include "nf/ui/plots/analysis_panel.h"
#include "nf/ui/plots/plot_widget.h"
#include "nf/ui/unit_dialog.h"

#include "gui_test_support.h"

namespace {

using namespace nf_gui_test;  // NOLINT(google-build-using-namespace): the suite's shared helpers

nf::db::Store readStore(const QString& path) {
  nf::db::OpenMode mode;
  mode.read_only = true;
  mode.create_if_missing = false;
  return nf::db::Store::open(path.toStdString(), mode);
}

// The first window's session: a paced run held after its first trial, then aborted, then closed.
void runOneTrialAndStop(const MainWindowOptions& options) {
  MainWindow window(options);
  window.show();
  nf::ui::CampaignPanel* panel = window.campaignPanel();
  QSignalSpy ended(&window, &MainWindow::campaignEnded);
  startPacedCampaign(window);
  panel->pauseButton()->click();
  QTRY_VERIFY_WITH_TIMEOUT(panel->isHeld(), 30000);
  answerNextMessageBox(QMessageBox::Yes);  // "Abort the campaign?"
  window.abortAction()->trigger();
  ASSERT_TRUE(ended.count() == 1 || ended.wait(20000));
}

int countEstops(const nf::ui::EventLogPanel* log) {
  return static_cast<int>(
      std::count_if(log->lines().begin(), log->lines().end(), [](const auto& line) { return line.kind == "estop"; }));
}

TEST_F(GuiTest, AfterARelaunchStartResumesTheStoppedCampaignFromTheDatabase) {
  runOneTrialAndStop(options_);
  {
    const nf::db::Store store = readStore(options_.db_path);
    ASSERT_EQ(store.campaigns().size(), 1u);
    ASSERT_EQ(store.finishedTrials(1).size(), 1u);
  }
  // A new window knows nothing of the first one's run but what the database holds.
  MainWindow window(options_);
  window.show();
  nf::ui::CampaignPanel* panel = window.campaignPanel();
  ASSERT_TRUE(panel->resumeChoice()->isVisibleTo(panel));
  const QString offered = panel->resumeChoice()->currentText();
  EXPECT_TRUE(offered.startsWith("campaign 1 (")) << offered.toStdString();
  EXPECT_TRUE(offered.contains("1 of 4 trials finished")) << offered.toStdString();
  EXPECT_TRUE(panel->progressLabel()->text().contains("Start resumes it"))
      << panel->progressLabel()->text().toStdString();
  // The finished trial's row comes back as soon as the run starts, not from trial 1 again.
  QSignalSpy ended(&window, &MainWindow::campaignEnded);
  panel->startButton()->click();
  EXPECT_EQ(panel->queue()->rows()[0].status, "completed");
  ASSERT_TRUE(ended.wait(60000));
  EXPECT_TRUE(ended.at(0).at(0).toBool());
  // What the screen says once it is over: nothing of the run's last phase or notice.
  EXPECT_EQ(window.livePanel()->phaseText(), "phase: campaign completed");
  // ...and still, after the Live tab's drains (every 100 ms) that carry the worker's last phase.
  QTest::qWait(500);
  EXPECT_EQ(window.livePanel()->phaseText(), "phase: campaign completed");
  const nf::db::Store store = readStore(options_.db_path);
  ASSERT_EQ(store.campaigns().size(), 1u) << "Start after a relaunch created a new campaign";
  EXPECT_EQ(store.campaign(1)->status, nf::db::CampaignStatus::kCompleted);
  const auto trials = store.trials(1);
  ASSERT_EQ(trials.size(), 4u);
  EXPECT_EQ(trials[0].attempts, 1) << "the finished trial was run again";
  EXPECT_FALSE(panel->resumeChoice()->isVisibleTo(panel)) << "a completed campaign is still offered";
}

TEST_F(GuiTest, ResumingAnotherUnitsCampaignIsAnExplicitNewCampaign) {
  options_.unit_prompt = MainWindowOptions::UnitPrompt::kAlways;
  onNextModal<nf::ui::UnitUnderTestDialog>([](nf::ui::UnitUnderTestDialog* d) {
    d->serialField()->setText("SN-A");
    d->operatorField()->setText("Ada");
    d->buttons()->button(QDialogButtonBox::Ok)->click();
  });
  runOneTrialAndStop(options_);

  MainWindow window(options_);
  window.show();
  nf::ui::CampaignPanel* panel = window.campaignPanel();
  ASSERT_TRUE(panel->resumeChoice()->currentText().contains("serial SN-A"))
      << panel->resumeChoice()->currentText().toStdString();
  bool serial_was_locked = false;
  QString said;
  onNextModal<nf::ui::UnitUnderTestDialog>([&](nf::ui::UnitUnderTestDialog* d) {
    serial_was_locked = d->serialField()->isReadOnly() && d->serialField()->text() == "SN-A";
    said = d->resumeLabel()->text();
    answerNextMessageBox(QMessageBox::Yes);  // "Start a new campaign?"
    d->newCampaignButton()->click();
    d->serialField()->setText("SN-B");
    d->buttons()->button(QDialogButtonBox::Ok)->click();
  });
  QSignalSpy ended(&window, &MainWindow::campaignEnded);
  panel->startButton()->click();
  ASSERT_TRUE(ended.count() == 1 || ended.wait(60000));
  EXPECT_TRUE(serial_was_locked) << "the resumed campaign's unit could be edited";
  EXPECT_TRUE(said.contains("campaign 1")) << said.toStdString();
  const nf::db::Store store = readStore(options_.db_path);
  ASSERT_EQ(store.campaigns().size(), 2u);
  EXPECT_EQ(store.campaign(1)->provenance.uut_serial, "SN-A");
  EXPECT_NE(store.campaign(1)->status, nf::db::CampaignStatus::kCompleted) << "campaign 1 is left unfinished";
  EXPECT_EQ(store.campaign(2)->provenance.uut_serial, "SN-B");
  EXPECT_EQ(store.finishedTrials(1).size(), 1u);
}

TEST_F(GuiTest, WhileACampaignRunsNeitherThePlanNorTheDatabaseCanBeSwapped) {
  MainWindow window(options_);
  window.show();
  for (QAction* a : window.campaignBoundActions()) EXPECT_TRUE(a->isEnabled()) << a->text().toStdString();
  QSignalSpy ended(&window, &MainWindow::campaignEnded);
  startPacedCampaign(window);
  ASSERT_EQ(window.campaignBoundActions().size(), 4);
  for (QAction* a : window.campaignBoundActions()) {
    EXPECT_FALSE(a->isEnabled()) << a->text().toStdString();
    EXPECT_TRUE(a->toolTip().contains("campaign runs")) << a->text().toStdString();
  }
  // Ctrl+O is the operator's path to Open plan: it must open nothing now.
  QApplication::setActiveWindow(&window);
  QTest::keyClick(&window, Qt::Key_O, Qt::ControlModifier);
  QTest::qWait(300);
  EXPECT_EQ(QApplication::activeModalWidget(), nullptr) << "a dialog opened during the run";
  answerNextMessageBox(QMessageBox::Yes);  // "Abort the campaign?"
  window.abortAction()->trigger();
  ASSERT_TRUE(ended.count() == 1 || ended.wait(20000));
  for (QAction* a : window.campaignBoundActions()) EXPECT_TRUE(a->isEnabled()) << a->text().toStdString();
}

TEST_F(GuiTest, AbortAsksFirstAndCancelKeepsTheRunGoing) {
  MainWindow window(options_);
  window.show();
  QSignalSpy ended(&window, &MainWindow::campaignEnded);
  startPacedCampaign(window);
  answerNextMessageBox(QMessageBox::Cancel);
  window.abortAction()->trigger();
  QTest::qWait(300);
  EXPECT_TRUE(window.campaignPanel()->isRunning()) << "Cancel aborted the campaign";
  EXPECT_EQ(ended.count(), 0);
  answerNextMessageBox(QMessageBox::Yes);
  window.abortAction()->trigger();
  ASSERT_TRUE(ended.count() == 1 || ended.wait(20000));
  EXPECT_FALSE(ended.at(0).at(0).toBool());
  // The aborted trial has no estimate: no σ of 0.0000 in its row.
  const auto& rows = window.campaignPanel()->queue()->rows();
  for (const auto& r : rows) {
    if (r.status == "aborted") {
      EXPECT_FALSE(r.sigma_deg.has_value()) << "an aborted trial shows a sigma";
    }
  }
  EXPECT_TRUE(std::any_of(rows.begin(), rows.end(), [](const auto& r) { return r.status == "aborted"; }));
}

TEST_F(GuiTest, HoldingF12SendsOneStopEvenWhenTheRepeatsArriveApart) {
  MainWindow window(options_);
  window.show();
  // X11's auto-repeat is a release and a press with one timestamp; under load they reach Qt apart
  // and neither is flagged as a repeat.
  auto send = [&](QEvent::Type type, unsigned long ms) {
    QKeyEvent e(type, Qt::Key_F12, Qt::NoModifier);
    e.setTimestamp(ms);
    QApplication::sendEvent(window.tabs(), &e);
  };
  send(QEvent::KeyPress, 1000);
  for (unsigned long t = 1500; t < 2500; t += 33) {
    send(QEvent::KeyRelease, t);
    send(QEvent::KeyPress, t);
  }
  send(QEvent::KeyRelease, 2600);
  EXPECT_EQ(countEstops(window.eventLog()), 1);
  send(QEvent::KeyPress, 3000);  // a second, real press
  EXPECT_EQ(countEstops(window.eventLog()), 2);
}

TEST_F(GuiTest, TheOperatorsJogActionsAreStoredWithTheirName) {
  {
    // A campaign first: the stored trail belongs to the database's campaigns.
    MainWindow window(options_);
    window.show();
    QSignalSpy ended(&window, &MainWindow::campaignEnded);
    window.campaignPanel()->startButton()->click();
    ASSERT_TRUE(ended.wait(60000));
  }
  nf::ui::UnitUnderTestDialog::remember({"", "", "Grace"});
  MainWindow window(options_);
  window.show();
  nf::ui::HardwarePanel* hw = window.hardwarePanel();
  hw->connectButton()->click();
  QTRY_VERIFY_WITH_TIMEOUT(hw->isConnected(), 10000);
  QSignalSpy stored_signal(&window, &MainWindow::operatorActionStored);
  hw->stopButton()->click();
  window.estopAction()->trigger();
  QTRY_VERIFY_WITH_TIMEOUT(stored_signal.count() >= 2, 10000);
  const nf::db::Store store = readStore(options_.db_path);
  const auto events = store.events(*store.latestCampaignId());
  auto stored = [&](const std::string& text) {
    return std::any_of(events.begin(), events.end(),
                       [&](const nf::db::StoredEvent& e) { return e.event.message == text; });
  };
  EXPECT_TRUE(stored("turntable: stop (by Grace)"));
  EXPECT_TRUE(stored("EMERGENCY STOP (by Grace)"));
}

TEST_F(GuiTest, SaveACopyGivesOneWholeFileWhileACampaignRunsAndNeverOverwrites) {
  MainWindow window(options_);
  window.show();
  QSignalSpy ended(&window, &MainWindow::campaignEnded);
  QSignalSpy copied(&window, &MainWindow::copyEnded);
  startPacedCampaign(window);
  const QString copy = dir_.filePath("copy.db");
  window.saveDatabaseCopy(copy);  // mid-run
  ASSERT_TRUE(copied.wait(20000));
  EXPECT_TRUE(copied.at(0).at(0).toBool()) << copied.at(0).at(1).toString().toStdString();
  EXPECT_FALSE(QFileInfo::exists(copy + "-wal")) << "the copy needs a -wal beside it";
  {
    const nf::db::Store store = readStore(copy);
    ASSERT_EQ(store.campaigns().size(), 1u);
    EXPECT_EQ(store.trials(1).size(), 4u);
  }
  window.saveDatabaseCopy(copy);  // again: refused, the first copy kept
  ASSERT_TRUE(copied.wait(20000));
  EXPECT_FALSE(copied.at(1).at(0).toBool());
  answerNextMessageBox(QMessageBox::Yes);
  window.abortAction()->trigger();
  ASSERT_TRUE(ended.count() == 1 || ended.wait(20000));
}

TEST_F(GuiTest, TheTablesTransportComesBackAndWithoutSimTheScreenSaysSimulationExists) {
  {
    MainWindow window(options_);  // --sim: the simulated table
    nf::ui::HardwarePanel* hw = window.hardwarePanel();
    EXPECT_EQ(hw->findChild<QLabel*>("simulation_hint"), nullptr);
    hw->connectButton()->click();
    QTRY_VERIFY_WITH_TIMEOUT(hw->isConnected(), 10000);
  }
  QSettings().setValue("hardware/table_transport", 1);  // as a Modbus TCP connect leaves it
  QSettings().setValue("hardware/table_host", "10.1.2.3");
  options_.simulated = false;
  MainWindow window(options_);
  nf::ui::HardwarePanel* hw = window.hardwarePanel();
  ASSERT_NE(hw->findChild<QLabel*>("simulation_hint"), nullptr);
  EXPECT_TRUE(hw->findChild<QLabel*>("simulation_hint")->text().contains("--sim"));
  auto* transport = hw->findChild<QComboBox*>();
  ASSERT_NE(transport, nullptr);
  EXPECT_EQ(transport->currentText(), "Modbus TCP");
  bool host_restored = false;
  for (const QLineEdit* e : hw->findChildren<QLineEdit*>()) host_restored = host_restored || e->text() == "10.1.2.3";
  EXPECT_TRUE(host_restored);
}

TEST_F(GuiTest, TheAnalysisFormStartsFromTheLoadedPlan) {
  MainWindow window(options_);
  const nf::est::Parameters expected = nf::bench::planParameters(*window.campaignPanel()->plan(), NF_TEST_DATA_DIR);
  const nf::est::Parameters shown = window.analysisPanel()->parameters();
  // The tiny plan's site is 28.22 deg and its fine alignment 30 s: not the reference set's 600 s.
  EXPECT_DOUBLE_EQ(shown.schedule.duration, expected.schedule.duration);
  EXPECT_DOUBLE_EQ(shown.schedule.duration, 30.0);
  EXPECT_NEAR(shown.site.latitude, expected.site.latitude, 1e-9);
}

// The case as it was found: a database opened through File > Open database, campaigns run
// in it, then an idle Ctrl+Q. The Results tab's read-only connection closed last, SQLite did not
// checkpoint from it, and the .db alone was 4 KB with no tables. Now it holds every campaign.
TEST_F(GuiTest, AfterOpenDatabaseTwoRunsAndAnIdleQuitTheDbAloneHoldsEveryCampaign) {
  const QString opened = dir_.filePath("opened.db");
  {
    MainWindowOptions first = options_;
    first.db_path = opened;
    MainWindow window(first);
    QSignalSpy ended(&window, &MainWindow::campaignEnded);
    window.campaignPanel()->startButton()->click();
    ASSERT_TRUE(ended.wait(60000));
  }
  {
    MainWindow window(options_);  // another database first, as after a relaunch
    window.show();
    ASSERT_TRUE(window.openDatabase(opened));
    QSignalSpy ended(&window, &MainWindow::campaignEnded);
    for (int run = 0; run < 2; ++run) {
      QTRY_VERIFY_WITH_TIMEOUT(window.campaignPanel()->startButton()->isEnabled(), 10000);
      window.campaignPanel()->startButton()->click();
      ASSERT_TRUE(ended.wait(60000));
    }
    EXPECT_TRUE(window.close());  // Ctrl+Q: idle, no unsaved edits
  }
  EXPECT_EQ(QFileInfo(opened + "-wal").exists() ? QFileInfo(opened + "-wal").size() : 0, 0);
  const QString copy = dir_.filePath("copy-of-opened.db");
  ASSERT_TRUE(QFile::copy(opened, copy));  // the .db ONLY
  const nf::db::Store original = readStore(opened);
  const nf::db::Store alone = readStore(copy);
  ASSERT_EQ(original.campaigns().size(), 3u);
  ASSERT_EQ(alone.campaigns().size(), original.campaigns().size());
  for (const nf::db::CampaignRecord& c : original.campaigns()) {
    SCOPED_TRACE("campaign " + std::to_string(c.id));
    const auto want = original.trials(c.id);
    const auto got = alone.trials(c.id);
    ASSERT_EQ(got.size(), want.size());
    for (std::size_t i = 0; i < want.size(); ++i) {
      EXPECT_EQ(got[i].status, want[i].status);
      EXPECT_EQ(got[i].status, nf::db::TrialStatus::kFinished);
    }
    EXPECT_EQ(alone.events(c.id).size(), original.events(c.id).size());
  }
}

TEST(MainWindowSize, TheFirstSizeFitsTheScreensAvailableArea) {
  // The window's minimum under Xvfb at 1024 x 768 was 976 x 751 (docs/desktop-app.md).
  const QSize minimum(976, 720);
  const QSize small = MainWindow::firstSize({1024, 768}, minimum);
  EXPECT_LE(small.width(), 1024);
  EXPECT_LE(small.height(), 768);
  EXPECT_GE(small.width(), minimum.width());
  EXPECT_EQ(MainWindow::firstSize({1920, 1080}, minimum), QSize(1280, 800));
  EXPECT_EQ(MainWindow::firstSize({1280, 800}, minimum), QSize(1264, 760));
}

TEST_F(GuiTest, TheEventLogFloatsAndDocksBackFromTheViewMenu) {
  MainWindow window(options_);
  window.show();
  EXPECT_TRUE(window.eventDock()->features().testFlag(QDockWidget::DockWidgetFloatable));
  auto* float_log = window.findChild<QAction*>("float_log_action");
  ASSERT_NE(float_log, nullptr);
  float_log->trigger();
  EXPECT_TRUE(window.eventDock()->isFloating());
  // Floating, it has a title bar to be moved by (docked, the table's header names it).
  EXPECT_EQ(window.eventDock()->titleBarWidget(), nullptr);
  float_log->trigger();
  EXPECT_FALSE(window.eventDock()->isFloating());
}

TEST_F(GuiTest, AZoomedLivePlotSaysSoAndFollowResumesAndTheHeadingPlotShowsItsReference) {
  MainWindow window(options_);
  window.show();
  QSignalSpy ended(&window, &MainWindow::campaignEnded);
  startPacedCampaign(window);
  nf::ui::LivePanel* live = window.livePanel();
  QTRY_VERIFY_WITH_TIMEOUT(live->samplesSeen() > 0, 20000);
  live->drain();
  // The tiny plan's truth is 30 deg; its first trial is fixed, whose default pass limit is 2 deg.
  const auto markers = live->headingPlot()->markers();
  ASSERT_EQ(markers.size(), 3u);
  EXPECT_DOUBLE_EQ(markers[0].second, 30.0);
  EXPECT_DOUBLE_EQ(markers[1].second - markers[0].second,
                   nf::bench::defaultLimits(nf::est::Algorithm::kFixed).pass_deg);
  EXPECT_FALSE(live->zoomBar()->isVisibleTo(live));
  live->gyroPlot()->zoomTo({0.0, 1.0}, {-1.0, 1.0});
  EXPECT_TRUE(live->zoomBar()->isVisibleTo(live)) << "a zoomed plot freezes without a word";
  live->followButton()->click();
  EXPECT_FALSE(live->zoomBar()->isVisibleTo(live));
  for (const nf::ui::PlotWidget* p : {live->headingPlot(), live->gyroPlot(), live->accPlot(), live->tablePlot()})
    EXPECT_FALSE(p->isZoomed());
  answerNextMessageBox(QMessageBox::Yes);
  window.abortAction()->trigger();
  ASSERT_TRUE(ended.count() == 1 || ended.wait(20000));
}

// A table heading of 0 deg: the estimates on either side of north are drawn within half a turn of
// the reference (359.9 deg is -0.1 deg there), not 360 deg apart across the plot.
TEST_F(GuiTest, TheLiveHeadingNearNorthIsDrawnBesideItsReferenceNotATurnAway) {
  MainWindow window(options_);
  window.show();
  nf::ui::CampaignPanel* panel = window.campaignPanel();
  ASSERT_TRUE(panel->plan().has_value());
  nf::bench::CampaignPlan north = *panel->plan();
  north.bench.table_heading_deg = 0.0;
  panel->setPlan(north);
  QSignalSpy ended(&window, &MainWindow::campaignEnded);
  startPacedCampaign(window);
  nf::ui::LivePanel* live = window.livePanel();
  QTRY_VERIFY_WITH_TIMEOUT((live->drain(), live->headingPlot()->points("heading of table zero").size() > 5), 30000);
  const auto markers = live->headingPlot()->markers();
  ASSERT_FALSE(markers.empty());
  const double reference = markers[0].second;
  EXPECT_NEAR(std::remainder(reference, 360.0), 0.0, 1e-9);
  for (const QPointF& p : live->headingPlot()->points("heading of table zero")) {
    EXPECT_LE(std::abs(p.y() - reference), 180.0) << "at t = " << p.x() << " s: " << p.y() << " deg";
  }
  answerNextMessageBox(QMessageBox::Yes);
  window.abortAction()->trigger();
  ASSERT_TRUE(ended.count() == 1 || ended.wait(20000));
}

}  // namespace

int main(int argc, char** argv) {
  return runGuiTests(argc, argv);
}
