// The desktop app's Hardware tab and e-stop, offscreen: the toolbar e-stop and F12 against the
// simulated table's Modbus status (with a menu or a modal dialog open, during a campaign), Esc never
// stopping it, jog following connection, fault and campaign; the IMU monitor on a simulated stream,
// a bad profile and an IMU that cannot open; connecting to a table that does not answer, the
// table's lock against another process's jog, a refused move, the IMU link's trouble, and the tab
// during a campaign showing the campaign's devices.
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
  // This program as /proc/PID/comm names it: the kernel keeps 15 characters of test_gui_hardware.
  EXPECT_TRUE(refusal.contains(", test_gui_hardwa; lock 'turntable:tcp:local:")) << refusal.toStdString();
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
// the burst ends, so the display never stays behind. Each report is its own copy, as a queued
// signal delivers it: the held one is the only owner of its strings when the burst is drawn (a draw
// that read them after letting the report go crashed a fast run).
TEST_F(GuiTest, ABurstOfCampaignProgressIsDrawnAtTenHertzAndEndsOnItsLastReport) {
  nf::ui::HardwarePanel hw(true);
  hw.setCampaignRunning(true);
  const auto report = [](int trial, int i) {
    nf::ui::ProgressInfo info;
    info.index = trial;
    info.devices.known = true;
    info.devices.in_trial = true;
    info.devices.has_table_status = true;
    info.devices.table_identity = QString("simulated table, report %1").arg(i);
    info.devices.imu_identity = QString("simulated IMU, report %1").arg(i);
    info.devices.imu_rate_hz = 100.0;
    info.devices.table.position = 0.01 * i;
    return info;
  };
  const auto shown = [](double rad) { return QString("%1 deg").arg(rad * nf::units::kDegPerRad, 0, 'f', 3); };
  for (int i = 0; i < 50; ++i) hw.showCampaignDevices(report(0, i));
  EXPECT_EQ(hw.angleLabel()->text(), shown(0.0));  // the trial's first report; the rest are held
  QTRY_VERIFY_WITH_TIMEOUT(hw.angleLabel()->text() == shown(0.49), 2000);
  EXPECT_EQ(hw.imuLiveLabel()->text().toStdString(), "the campaign's IMU: simulated IMU, report 49 at 100 Hz");
  EXPECT_TRUE(hw.statusSourceLabel()->text().contains("simulated table, report 49"))
      << hw.statusSourceLabel()->text().toStdString();
  hw.showCampaignDevices(report(1, 100));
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

}  // namespace

int main(int argc, char** argv) {
  return runGuiTests(argc, argv);
}
