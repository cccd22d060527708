// The plot widget of nf::ui_plots, offscreen: coalesced replots, the rolling window, PNG, SVG and
// PDF exports, zoom and reset by code and by mouse, linked time axes, the waiting text, and an
// empty log axis. Its own main makes the QApplication (docs/toolchain.md).
#include <gtest/gtest.h>

#include <QApplication>
#include <QDir>
#include <QFile>
#include <QFileInfo>
#include <QImage>
#include <QLabel>
#include <QMouseEvent>
#include <QProcess>
#include <QSignalSpy>
#include <QStandardItemModel>
#include <QTabWidget>
#include <QTemporaryDir>
#include <QTest>
#include <QWheelEvent>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <map>
#include <random>

#include <nlohmann/json.hpp>

#include "nf/bench/campaign_design.h"
#include "nf/bench/campaign_plan.h"
#include "nf/bench/campaign_report.h"
#include "nf/bench/campaign_runner.h"
#include "nf/bench/device_session.h"
#include "nf/core/units.h"
#include "nf/database/store.h"
#include "nf/estimation/allan.h"
#include "nf/estimation/allan_fit.h"
#include "nf/estimation/covariance_analysis.h"
#include "nf/estimation/error_budget.h"
#include "nf/ui/plots/allan_panel.h"
#include "nf/ui/plots/analysis_panel.h"
#include "nf/ui/plots/plot_widget.h"
#include "nf/ui/plots/report_plots.h"
#include "nf/ui/plots/results_panel.h"

#include "plot_test_support.h"

namespace {

using nf::ui::PlotWidget;
using nf_plot_test::distinctColours;
using nf_plot_test::head;

void fillDemo(PlotWidget& p) {
  p.setTitle("demo");
  p.setAxisTitles("time [s]", "heading error [deg]");
  for (int i = 0; i < 50; ++i) p.append("a", i, std::sin(i * 0.2));
  p.setBand("band", {0, 49}, {-0.5, -0.5}, {0.5, 0.5});
}

TEST(PlotWidget, AppendIsCoalescedIntoOneReplot) {
  PlotWidget p;
  const int before = p.replotCount();
  for (int i = 0; i < 1000; ++i) p.append("live", i * 0.01, i);
  // Nothing is repainted per sample: the timer has not fired yet.
  EXPECT_EQ(p.replotCount(), before);
  QTest::qWait(PlotWidget::kReplotIntervalMs * 3);
  EXPECT_EQ(p.replotCount(), before + 1);
  EXPECT_EQ(p.sampleCount("live"), 1000);
}

TEST(PlotWidget, RollingWindowKeepsTheNewestPoints) {
  PlotWidget p;
  nf::ui::CurveOptions o;
  o.max_points = 100;
  p.addCurve("live", o);
  for (int i = 0; i < 1000; ++i) p.append("live", i, i);
  p.replotNow();
  EXPECT_EQ(p.sampleCount("live"), 100);
}

TEST(PlotWidget, PngHasTheRequestedSizeAndContent) {
  QTemporaryDir dir;
  PlotWidget p;
  fillDemo(p);
  const QString path = dir.filePath("a.png");
  QString error;
  ASSERT_TRUE(p.renderTo(path, QSize(640, 400), &error)) << error.toStdString();
  QImage image(path);
  ASSERT_FALSE(image.isNull());
  EXPECT_EQ(image.width(), 640);
  EXPECT_EQ(image.height(), 400);
  EXPECT_GT(distinctColours(image), 3);
}

TEST(PlotWidget, SvgAndPdfStartWithTheirMagic) {
  QTemporaryDir dir;
  PlotWidget p;
  fillDemo(p);
  ASSERT_TRUE(p.renderTo(dir.filePath("a.svg"), QSize(640, 400)));
  ASSERT_TRUE(p.renderTo(dir.filePath("a.pdf"), QSize(640, 400)));
  const QByteArray svg = head(dir.filePath("a.svg"), 200);
  EXPECT_TRUE(svg.startsWith("<?xml")) << svg.toStdString();
  EXPECT_TRUE(svg.contains("<svg"));
  EXPECT_TRUE(head(dir.filePath("a.pdf"), 5).startsWith("%PDF-"));
  EXPECT_GT(QFileInfo(dir.filePath("a.pdf")).size(), 1000);
}

TEST(PlotWidget, UnknownFormatIsRefusedNamingTheFile) {
  PlotWidget p;
  QString error;
  EXPECT_FALSE(p.renderTo("/tmp/x.bmpx", QSize(10, 10), &error));
  EXPECT_EQ(error.toStdString(), "/tmp/x.bmpx: unknown plot format 'bmpx' (expected png, svg or pdf)");
}

// Points 0..100 s of a sine, autoscaled.
void fillSine(PlotWidget& p) {
  for (int i = 0; i <= 100; ++i) p.append("a", i, std::sin(i * 0.1));
  p.replotNow();
}

QWidget* canvasOf(PlotWidget& p) {
  return p.findChild<QWidget*>("plot_canvas");
}

TEST(PlotWidget, ZoomSetsTheIntervalAndResetReturnsToAutoscale) {
  PlotWidget p;
  p.resize(600, 400);
  fillSine(p);
  const nf::ui::AxisRange x0 = p.xInterval();
  EXPECT_LE(x0.min, 0.0);
  EXPECT_GE(x0.max, 100.0);
  EXPECT_FALSE(p.isZoomed());
  p.zoomTo({20.0, 40.0}, {-0.5, 0.5});
  EXPECT_TRUE(p.isZoomed());
  EXPECT_DOUBLE_EQ(p.xInterval().min, 20.0);
  EXPECT_DOUBLE_EQ(p.xInterval().max, 40.0);
  EXPECT_DOUBLE_EQ(p.yInterval().max, 0.5);
  // Zoomed, new data does not move the view (the operator is reading it)...
  p.append("a", 200, 0.0);
  p.replotNow();
  EXPECT_DOUBLE_EQ(p.xInterval().max, 40.0);
  // ...and reset is autoscale again, not the interval autoscale had before the zoom.
  p.resetView();
  EXPECT_FALSE(p.isZoomed());
  EXPECT_GE(p.xInterval().max, 200.0);
  EXPECT_LE(p.xInterval().min, 0.0);
}

TEST(PlotWidget, ResetReturnsToTheBuildersFixedRange) {
  PlotWidget p;
  p.resize(600, 400);
  fillSine(p);
  p.setXRange(10.0, 60.0);
  p.setYRange(-2.0, 2.0);
  p.replotNow();
  p.zoomTo({20.0, 30.0}, {0.0, 1.0});
  EXPECT_DOUBLE_EQ(p.xInterval().max, 30.0);
  p.resetView();
  EXPECT_DOUBLE_EQ(p.xInterval().min, 10.0);
  EXPECT_DOUBLE_EQ(p.xInterval().max, 60.0);
  EXPECT_DOUBLE_EQ(p.yInterval().min, -2.0);
  EXPECT_DOUBLE_EQ(p.yInterval().max, 2.0);
}

// The mouse paths: a left drag zooms to the dragged rectangle, a right click resets, the wheel magnifies.
TEST(PlotWidget, MouseDragZoomsRightClickResetsWheelMagnifies) {
  PlotWidget p;
  p.resize(600, 400);
  p.show();
  ASSERT_TRUE(QTest::qWaitForWindowExposed(&p));
  fillSine(p);
  QWidget* canvas = canvasOf(p);
  ASSERT_NE(canvas, nullptr);
  const nf::ui::AxisRange x0 = p.xInterval();
  const QPoint a(canvas->width() / 4, canvas->height() / 4);
  const QPoint b(canvas->width() / 2, canvas->height() / 2);
  // QTest::mouseMove on a widget only moves the cursor (no event offscreen): the drag's moves are sent.
  QTest::mousePress(canvas, Qt::LeftButton, Qt::NoModifier, a);
  for (const QPoint& at : {(a + b) / 2, b}) {
    QMouseEvent move(QEvent::MouseMove, at, canvas->mapToGlobal(at), Qt::NoButton, Qt::LeftButton, Qt::NoModifier);
    QApplication::sendEvent(canvas, &move);
  }
  QTest::mouseRelease(canvas, Qt::LeftButton, Qt::NoModifier, b);
  ASSERT_TRUE(p.isZoomed());
  // A quarter to a half of the canvas width: a quarter of the x interval, starting a quarter in.
  const double w = x0.max - x0.min;
  EXPECT_NEAR(p.xInterval().min, x0.min + 0.25 * w, 0.02 * w);
  EXPECT_NEAR(p.xInterval().max, x0.min + 0.5 * w, 0.02 * w);
  QTest::mouseClick(canvas, Qt::RightButton, Qt::NoModifier, b);
  EXPECT_FALSE(p.isZoomed());
  EXPECT_DOUBLE_EQ(p.xInterval().min, x0.min);
  EXPECT_DOUBLE_EQ(p.xInterval().max, x0.max);
  QWheelEvent wheel(QPointF(b), QPointF(canvas->mapToGlobal(b)), QPoint(), QPoint(0, 120), Qt::NoButton, Qt::NoModifier,
                    Qt::NoScrollPhase, false);
  QApplication::sendEvent(canvas, &wheel);
  EXPECT_TRUE(p.isZoomed());
  EXPECT_LT(p.xInterval().max - p.xInterval().min, w);
}

TEST(PlotWidget, LinkedPlotsShareTheOperatorsTimeInterval) {
  PlotWidget a, b, c;
  for (PlotWidget* p : {&a, &b, &c}) {
    p->resize(500, 300);
    fillSine(*p);
  }
  c.append("a", 300, 0.0);  // c autoscales further out
  c.replotNow();
  a.linkXAxis(&b);
  QSignalSpy b_changed(&b, &PlotWidget::viewChanged);
  a.zoomTo({30.0, 50.0}, {-1.0, 1.0});
  EXPECT_DOUBLE_EQ(b.xInterval().min, 30.0);
  EXPECT_DOUBLE_EQ(b.xInterval().max, 50.0);
  EXPECT_TRUE(b.isZoomed());
  EXPECT_EQ(b_changed.count(), 1);
  EXPECT_FALSE(c.isZoomed());  // not linked
  b.resetView();               // either end resets both
  EXPECT_FALSE(a.isZoomed());
  EXPECT_GE(a.xInterval().max, 100.0);
}

TEST(PlotWidget, WaitingForDataUntilTheFirstSample) {
  PlotWidget p;
  p.setPlaceholderText("waiting for data");
  p.addCurve("live");
  p.replotNow();
  EXPECT_TRUE(p.placeholderShown());
  p.append("live", 0.0, 1.0);
  p.replotNow();
  EXPECT_FALSE(p.placeholderShown());
  p.clear();
  EXPECT_TRUE(p.placeholderShown());
}

// The Live tab's "waiting for data" on a canvas narrower than its one line (a 1024 px screen): it
// wraps inside the canvas. Qwt's own label ran past both edges, cut there.
TEST(PlotWidget, AWaitingTextWiderThanTheCanvasWrapsInsideIt) {
  PlotWidget p;
  p.setGridVisible(false);
  p.setLegendVisible(false);
  p.setPlaceholderText("Waiting for data: the running trial's samples appear here");
  p.addCurve("live");
  p.resize(300, 200);
  p.show();
  ASSERT_TRUE(QTest::qWaitForWindowExposed(&p));
  p.replotNow();
  QWidget* canvas = p.findChild<QWidget*>("plot_canvas");
  ASSERT_NE(canvas, nullptr);
  const QImage image = canvas->grab().toImage();
  // The text's columns: grey pixels (the placeholder is drawn in rgb 120) inside the canvas frame.
  int left = image.width(), right = -1;
  for (int y = 2; y < image.height() - 2; ++y) {
    for (int x = 2; x < image.width() - 2; ++x) {
      const QColor c = image.pixelColor(x, y);
      if (c.red() < 200 && std::abs(c.red() - c.green()) < 8 && std::abs(c.red() - c.blue()) < 8) {
        left = std::min(left, x);
        right = std::max(right, x);
      }
    }
  }
  ASSERT_GE(right, 0) << "no text drawn";
  EXPECT_GT(left, 4) << "the text runs past the canvas's left edge";
  EXPECT_LT(right, image.width() - 5) << "the text runs past the canvas's right edge";
}

TEST(PlotWidget, AnEmptyLogAxisShowsOneDecadeNotQwtsFloorAndDataBringAutoscaleBack) {
  nf::ui::PlotWidget plot;
  plot.resize(400, 300);
  plot.setLogX(true);
  plot.setLogY(true);
  plot.addCurve("adev", {});
  plot.replotNow();
  EXPECT_DOUBLE_EQ(plot.yInterval().min, 1.0);
  EXPECT_DOUBLE_EQ(plot.yInterval().max, 10.0);
  EXPECT_GE(plot.xInterval().min, 1.0);
  for (double tau : {0.01, 0.1, 1.0, 10.0, 100.0}) plot.append("adev", tau, 1e-3 / std::sqrt(tau));
  plot.replotNow();
  EXPECT_LE(plot.xInterval().min, 0.01 * 1.0001);
  EXPECT_GE(plot.xInterval().max, 100.0 * 0.9999);
  EXPECT_LE(plot.yInterval().min, 1e-4 * 1.0001);
}

}  // namespace

int main(int argc, char** argv) {
  return nf_plot_test::runPlotTests(argc, argv);
}
