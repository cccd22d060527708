#pragma once
// What the desktop app's offscreen tests share: a QTRY that fails the gtest test, answering the
// next modal dialog from the event loop, the fixture with a tiny simulated plan, a paced campaign
// and a spinning table, and the test main (offscreen, QSettings kept apart per process).
#include <gtest/gtest.h>

#include <QApplication>
#include <QDoubleSpinBox>
#include <QFont>
#include <QMessageBox>
#include <QPushButton>
#include <QSettings>
#include <QStandardPaths>
#include <QTemporaryDir>
#include <QTest>
#include <QTimer>

#include <cmath>
#include <cstdlib>
#include <string>

#include "nf/bench/lab_link_pg.h"
#include "nf/hal/turntable.h"
#include "nf/ui/campaign_panel.h"
#include "nf/ui/event_log_panel.h"
#include "nf/ui/hardware_panel.h"
#include "nf/ui/main_window.h"

// QTest's own QTRY_VERIFY_WITH_TIMEOUT reports a timeout to QTest's result log, which gtest never
// reads, and returns: a wait that timed out ended its test early, and the test passed. This one
// fails the gtest test, naming the condition.
#undef QTRY_VERIFY_WITH_TIMEOUT
#define QTRY_VERIFY_WITH_TIMEOUT(expr, timeout_ms) \
  ASSERT_TRUE(QTest::qWaitFor([&]() -> bool { return static_cast<bool>(expr); }, timeout_ms)) << "timed out: " #expr

namespace nf_gui_test {

using nf::ui::MainWindow;
using nf::ui::MainWindowOptions;
using nf::ui::TrialQueueModel;

inline const QString kTinyCampaign = QString(NF_TEST_DATA_DIR) + "/tiny-campaign.json";

// Clicks `button` of the next QMessageBox that opens (within 10 s), from the event loop, so a test
// can drive a dialog that exec() blocks on.
inline void answerNextMessageBox(QMessageBox::StandardButton button) {
  auto* timer = new QTimer;
  auto* waited = new int(0);
  QObject::connect(timer, &QTimer::timeout, [timer, waited, button] {
    auto* box = qobject_cast<QMessageBox*>(QApplication::activeModalWidget());
    if (box == nullptr && ++*waited < 500) return;
    timer->stop();
    timer->deleteLater();
    delete waited;
    if (box != nullptr) box->button(button)->click();
  });
  timer->start(20);
}

// Runs `act` on the next modal dialog of type T that opens (within 10 s), from the event loop.
template <typename T, typename F>
inline void onNextModal(F act) {
  auto* timer = new QTimer;
  auto* waited = new int(0);
  QObject::connect(timer, &QTimer::timeout, [timer, waited, act] {
    auto* dialog = qobject_cast<T*>(QApplication::activeModalWidget());
    if (dialog == nullptr && ++*waited < 500) return;
    timer->stop();
    timer->deleteLater();
    delete waited;
    if (dialog != nullptr) act(dialog);
  });
  timer->start(20);
}

// The font an X desktop without a platform theme gives every widget (Qt's generic Unix theme:
// "Sans Serif" 9 pt, DejaVu Sans at 13 px on Xvfb's 100 dpi): the font of the screens the layout is
// made for. The offscreen platform has no theme and falls back to 12 pt (17 px), a third wider, so a
// test of what fits on an X screen sets this one for its lifetime, whatever platform it runs on.
class DesktopFont {
 public:
  explicit DesktopFont(const QFont& font) : saved_(QApplication::font()) { QApplication::setFont(font); }
  ~DesktopFont() { QApplication::setFont(saved_); }
  DesktopFont(const DesktopFont&) = delete;
  DesktopFont& operator=(const DesktopFont&) = delete;
  static QFont xDesktop() { return QFont("Sans Serif", 9); }

 private:
  QFont saved_;
};

// The window's event log, one line per entry: what a failed expectation about a run prints, since
// the log says why a run or a view of its results went wrong.
inline std::string eventLogText(const MainWindow& window) {
  std::string out;
  for (const nf::ui::EventLogPanel::Line& l : window.eventLog()->lines())
    out += "\n  [" + l.kind.toStdString() + "] " + l.message.toStdString();
  return out;
}

inline bool tableIsEstopped(const nf::ui::HardwarePanel* hw) {
  return (hw->lastStatus().flags & nf::hal::status_bit::kEstop) != 0 && hw->lastStatus().rate_deg_s == 0.0;
}

class GuiTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(dir_.isValid());
    options_.simulated = true;
    options_.db_path = dir_.filePath("gui.db");
    options_.campaign_path = kTinyCampaign;
  }
  QTemporaryDir dir_;
  MainWindowOptions options_;
};

inline void startPacedCampaign(MainWindow& window) {
  nf::ui::CampaignPanel* panel = window.campaignPanel();
  ASSERT_TRUE(panel->plan().has_value());
  nf::bench::CampaignPlan paced = *panel->plan();
  paced.devices.simulation.speed = 20.0;
  panel->setPlan(paced);
  panel->startButton()->click();
  QTRY_VERIFY_WITH_TIMEOUT(panel->queue()->rows()[0].status.startsWith("running"), 20000);
}

// The table turning under the hardware panel's jog, for the e-stop key tests.
inline void startSpinning(MainWindow& window) {
  nf::ui::HardwarePanel* hw = window.hardwarePanel();
  hw->connectButton()->click();
  QTRY_VERIFY_WITH_TIMEOUT(hw->isConnected(), 10000);
  hw->rateField()->setValue(10.0);
  hw->runButton()->click();
  QTRY_VERIFY_WITH_TIMEOUT(std::abs(hw->lastStatus().rate_deg_s) > 5.0, 10000);
}

}  // namespace nf_gui_test

inline int runGuiTests(int argc, char** argv) {
  nf::bench::setLabLink(nf::bench::postgresLabLink());  // as nfbench-gui's main() does
  if (std::getenv("QT_QPA_PLATFORM") == nullptr) setenv("QT_QPA_PLATFORM", "offscreen", 1);
  QTemporaryDir runtime_dir;  // silences Qt's XDG_RUNTIME_DIR warning
  if (std::getenv("XDG_RUNTIME_DIR") == nullptr) setenv("XDG_RUNTIME_DIR", runtime_dir.path().toUtf8().constData(), 1);
  QApplication app(argc, argv);
  QApplication::setOrganizationName("nfbench-test");
  QStandardPaths::setTestModeEnabled(true);  // QSettings off the user's real configuration
  // And off every other test's: ctest runs the tests in parallel processes, and one that saves its
  // "last database" while another relaunches would hand that one the wrong file.
  QTemporaryDir settings_dir;
  QSettings::setPath(QSettings::NativeFormat, QSettings::UserScope, settings_dir.path());
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
