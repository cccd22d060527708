// The desktop app's timing without a latch (docs/bench.md "Timing without a latch"), offscreen:
// the Hardware tab's Latency button measures the simulated lab's poll round trip that the loaded
// plan's devices.simulation.timing sets, its IMU monitor shows the simulated IMU's known clock
// error, and the Results tab shows each trial's stored timing record.
#include <gtest/gtest.h>

#include <QFile>
#include <QLabel>
#include <QPushButton>
#include <QRegularExpression>
#include <QSignalSpy>
#include <QStandardItemModel>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>

#include "nf/bench/campaign_plan.h"
#include "nf/bench/campaign_report.h"
#include "nf/database/store.h"
#include "nf/ui/campaign_panel.h"
#include "nf/ui/hardware_panel.h"
#include "nf/ui/main_window.h"
#include "nf/ui/plots/results_panel.h"

#include "gui_test_support.h"

namespace {

using namespace nf_gui_test;  // NOLINT(google-build-using-namespace): the suite's shared helpers

// The tiny campaign in a lab without a latch: request 8 ± 1 ms, response 12 ± 1 ms, the IMU's
// oscillator 50 ppm fast, and the algorithms `algorithms`.
QString writeLabPlan(const QTemporaryDir& dir, const nlohmann::json& algorithms) {
  QFile in(kTinyCampaign);
  EXPECT_TRUE(in.open(QIODevice::ReadOnly));
  nlohmann::json plan = nlohmann::json::parse(in.readAll().toStdString());
  plan["algorithms"] = algorithms;
  plan["devices"]["simulation"]["timing"] = {
      {"latch", false},
      {"modbus",
       {{"request_mean_ms", 8.0}, {"request_jitter_ms", 1.0}, {"response_mean_ms", 12.0}, {"response_jitter_ms", 1.0}}},
      {"imu_clock", {{"offset_ppm", 50.0}}}};
  const QString path = dir.filePath("lab-plan.json");
  std::ofstream(path.toStdString()) << plan.dump(2);
  return path;
}

double number(const QString& text, const QString& before) {
  const QRegularExpressionMatch m = QRegularExpression(before + " ([0-9.]+)").match(text);
  return m.hasMatch() ? m.captured(1).toDouble() : std::nan("");
}

TEST_F(GuiTest, TheLatencyButtonMeasuresThePlansSimulatedLab) {
  options_.campaign_path = writeLabPlan(dir_, {"fixed"});
  MainWindow window(options_);
  nf::ui::HardwarePanel* hw = window.hardwarePanel();
  EXPECT_FALSE(hw->latencyButton()->isEnabled());  // nothing connected
  hw->connectButton()->click();
  QTRY_VERIFY_WITH_TIMEOUT(hw->isConnected() && hw->latencyButton()->isEnabled(), 10000);
  hw->rateField()->setValue(20.0);
  hw->latencyButton()->click();
  QTRY_VERIFY_WITH_TIMEOUT(hw->latencyLabel()->text().startsWith("round trip median"), 20000);
  const QString text = hw->latencyLabel()->text();
  // 100 round trips of N(20, 2) ms: the median within ±0.5 ms (4 standard errors); loopback and a
  // loaded machine only add.
  const double median = number(text, "round trip median");
  EXPECT_GE(median, 19.5) << text.toStdString();
  EXPECT_LE(median, 25.0) << text.toStdString();
  // The costs at the jog's 20 deg/s follow from the measured figures (20 × median / 2).
  EXPECT_NEAR(number(text, "deg/s:"), 20.0 * median / 2000.0, 1e-4) << text.toStdString();
  EXPECT_TRUE(text.contains("with the line fit over a 600-s rotation")) << text.toStdString();
  EXPECT_TRUE(hw->latencyButton()->isEnabled());
}

TEST_F(GuiTest, TheImuMonitorShowsTheSimulatedImusClockError) {
  options_.campaign_path = writeLabPlan(dir_, {"fixed"});
  MainWindow window(options_);
  nf::ui::HardwarePanel* hw = window.hardwarePanel();
  hw->imuConnectButton()->click();
  // A second of samples: with the plan's receive times exact, the estimate is the 50 ppm.
  QTRY_VERIFY_WITH_TIMEOUT(hw->imuSnapshot().integrity.samples >= 100 && std::isfinite(hw->imuSnapshot().clock_ppm),
                           15000);
  QTRY_VERIFY_WITH_TIMEOUT(hw->imuClockLabel()->text().contains("ppm"), 5000);
  EXPECT_NEAR(hw->imuSnapshot().clock_ppm, 50.0, 0.1);
  const QString text = hw->imuClockLabel()->text();
  EXPECT_NEAR(number(text, "host's clock"), 50.0, 0.1) << text.toStdString();
  EXPECT_TRUE(text.contains("0 resync(s)")) << text.toStdString();
  hw->imuConnectButton()->click();
  EXPECT_EQ(hw->imuClockLabel()->text(), "-");
}

TEST_F(GuiTest, TheResultsTabShowsEachTrialsTimingRecord) {
  options_.campaign_path = writeLabPlan(dir_, {"fixed", "continuous"});
  MainWindow window(options_);
  QSignalSpy ended(&window, &MainWindow::campaignEnded);
  window.campaignPanel()->startButton()->click();
  ASSERT_TRUE(ended.wait(120000));
  ASSERT_TRUE(ended.at(0).at(0).toBool());

  nf::db::OpenMode mode;
  mode.read_only = true;
  const nf::db::Store store = nf::db::Store::open(options_.db_path.toStdString(), mode);
  const nf::bench::StoredReport stored = nf::bench::loadStoredReport(store);
  ASSERT_EQ(stored.report.trials.size(), 4u);
  const QStandardItemModel* timing = window.resultsPanel()->timingModel();
  ASSERT_EQ(timing->rowCount(), 4);
  // Row by row, the stored record: the trial's number, its method and its cost as the reports print them.
  for (int row = 0; row < timing->rowCount(); ++row) {
    const nf::bench::TrialOutcome& t = stored.report.trials[static_cast<std::size_t>(row)];
    SCOPED_TRACE(row);
    EXPECT_EQ(timing->item(row, 0)->text().toInt(), t.index + 1);
    EXPECT_EQ(timing->item(row, 2)->text().toStdString(), t.timing.method);
    EXPECT_EQ(t.timing.method, "timed");
    ASSERT_TRUE(t.timing.imu_clock_ppm.has_value());
    EXPECT_NEAR(timing->item(row, 7)->text().toDouble(), *t.timing.imu_clock_ppm, 0.051);
    EXPECT_NEAR(*t.timing.imu_clock_ppm, 50.0, 0.1);
    ASSERT_TRUE(t.timing.timing_cost_deg.has_value());
    EXPECT_NEAR(timing->item(row, 10)->text().toDouble(), *t.timing.timing_cost_deg, 5.1e-5);
    ASSERT_TRUE(t.timing.poll_rtt_median_ms.has_value());
    EXPECT_NEAR(*t.timing.poll_rtt_median_ms, 20.0, 1.0);  // the simulated host clock: no loopback added
  }
}

}  // namespace

int main(int argc, char** argv) {
  return runGuiTests(argc, argv);
}
