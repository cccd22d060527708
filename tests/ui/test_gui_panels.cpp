// The desktop app's panels on their own, without a window, offscreen: the event log's red from the
// event's severity, the campaign panel's ETA across a pause, the Live tab's plots.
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
