// The Analysis tab of nf::ui_plots, offscreen: the form round-tripping and the budget as the
// closed form, the design's best sigma and shortest duration per algorithm, a north that cannot
// be found, and a measured gyro on the form. Its own main makes the QApplication.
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

using nf_plot_test::shot;

TEST(AnalysisPanel, FormRoundTripsAndBudgetIsTheClosedForm) {
  nf::ui::AnalysisPanel panel;
  const nf::est::Parameters ref = nf::est::Parameters::reference();
  const nf::est::Parameters shown = panel.parameters();
  EXPECT_NEAR(shown.imu.gyro.arw, ref.imu.gyro.arw, 1e-5 * nf::units::kDegPerRootHour);
  EXPECT_NEAR(shown.site.latitude, ref.site.latitude, 1e-4 * nf::units::kRadPerDeg);
  EXPECT_DOUBLE_EQ(shown.schedule.duration, ref.schedule.duration);
  QSignalSpy done(&panel, &nf::ui::AnalysisPanel::analysisFinished);
  panel.recompute();
  EXPECT_TRUE(panel.busy());  // the covariance analysis is off the GUI thread
  const nf::est::ErrorBudget budget = nf::est::azimuthErrorBudget(shown);
  const auto lines = budget.lines();
  ASSERT_EQ(panel.budgetModel()->rowCount(), static_cast<int>(lines.size()));
  for (size_t i = 0; i < lines.size(); ++i) {
    // Operator words on the row, never the budget's internal name; the name behind it.
    const QStandardItem* source = panel.budgetModel()->item(static_cast<int>(i), 0);
    EXPECT_EQ(source->data(Qt::UserRole).toString().toStdString(), lines[i].source);
    EXPECT_EQ(source->text(), nf::ui::AnalysisPanel::budgetSourceLabel(lines[i].source));
    EXPECT_FALSE(source->text().contains('_')) << source->text().toStdString();
    if (lines[i].source == "arw") {
      EXPECT_EQ(source->text(), "angle random walk");
    }
    EXPECT_DOUBLE_EQ(panel.budgetModel()->item(static_cast<int>(i), 1)->data(Qt::UserRole).toDouble(),
                     nf::units::radToDeg(lines[i].static_sigma));
  }
  ASSERT_TRUE(done.wait(60000));
  EXPECT_TRUE(panel.lastError().isEmpty()) << panel.lastError().toStdString();
  EXPECT_EQ(panel.plot()->curveNames().size(), 8);  // reported + true for the 4 algorithms
  // continuous and continuous-ext nearly coincide: continuous is drawn over the other.
  const QStringList order = panel.plot()->drawOrder();
  EXPECT_GT(order.indexOf("continuous reported"), order.indexOf("continuous-ext reported"));
  EXPECT_GT(order.indexOf("continuous true"), order.indexOf("continuous-ext true"));
  shot(panel, "analysis-panel");
}

TEST(AnalysisPanel, DesignShowsEachAlgorithmsBestSigmaAndTheShortestDurationMeetingTheTarget) {
  nf::ui::AnalysisPanel panel;
  nf::bench::DesignGridOptions grid;
  grid.rates_deg_s = {10.0};
  grid.max_fine_s = 120.0;
  grid.step_s = 60.0;
  panel.setDesignGrid(grid);
  panel.setDesignTarget(0.5);
  QSignalSpy done(&panel, &nf::ui::AnalysisPanel::designFinished);
  panel.runDesign();
  EXPECT_TRUE(panel.designBusy());  // off the GUI thread
  ASSERT_TRUE(done.wait(120000));
  EXPECT_TRUE(panel.lastError().isEmpty()) << panel.lastError().toStdString();
  const nf::bench::CampaignDesign& d = panel.lastDesign();
  ASSERT_EQ(d.grid.size(), 8u);  // 4 algorithms x 2 durations, one rate
  // A cell against an independent covariance run of exactly its schedule.
  nf::est::Parameters p = panel.parameters();
  p.schedule.duration = 120.0;
  p.schedule.rotation_rate = 10.0 * nf::units::kRadPerDeg;
  nf::est::CovarianceOptions o;
  o.report_times = {120.0};
  bool seen = false;
  for (const nf::bench::DesignCell& c : d.grid) {
    if (c.algorithm == nf::est::Algorithm::kContinuous && c.fine_s == 120.0) {
      // The filter starts from the 60-s coarse alignment's predicted σ, as in a trial.
      p.tuning.init_heading_sigma =
          nf::bench::fineHeadingPrior(p, c.algorithm, grid.coarse_s, p.schedule.rotation_rate).sigma;
      EXPECT_EQ(c.prior.sigma, p.tuning.init_heading_sigma);
      const double direct_deg = nf::units::radToDeg(
          nf::est::analyzeCovariance(nf::est::FilterVariant::kContinuous, p, o).back().true_heading_sigma);
      EXPECT_NEAR(c.sigma_deg, direct_deg, 1e-9 * direct_deg);
      seen = true;
    }
  }
  EXPECT_TRUE(seen);
  // The table: one row per algorithm, the shortest duration meeting 0.5 deg where there is one.
  QStandardItemModel* t = panel.designModel();
  ASSERT_EQ(t->rowCount(), 4);
  for (int r = 0; r < 4; ++r) {
    const nf::bench::DesignRecommendation& rec = d.recommendations[static_cast<size_t>(r)];
    EXPECT_EQ(t->item(r, 0)->text().toStdString(), std::string(nf::est::algorithmName(rec.algorithm)));
    if (rec.meets) {
      EXPECT_DOUBLE_EQ(t->item(r, 1)->data(Qt::UserRole).toDouble(), rec.meets->fine_s);
      EXPECT_LE(rec.meets->sigma_deg, 0.5);
    } else {
      EXPECT_EQ(t->item(r, 1)->text(), "not met");
    }
  }
  // The plot: one curve per algorithm over the two durations.
  ASSERT_EQ(panel.designPlot()->curveNames().size(), 4);
  for (const QString& name : panel.designPlot()->curveNames()) EXPECT_EQ(panel.designPlot()->sampleCount(name), 2);
  // continuous and continuous-ext predict nearly the same σ: in the algorithms' order the second
  // would be painted over the first and hide it; continuous goes over the wide translucent other.
  const QStringList order = panel.designPlot()->drawOrder();
  ASSERT_GE(order.indexOf("continuous-ext"), 0);
  EXPECT_GT(order.indexOf("continuous"), order.indexOf("continuous-ext"));
  shot(panel, "analysis-design");
}

// A MEMS gyro (an ADIS16405's ARW 2.4 deg/sqrt(h) and B 25 deg/h) at 48.1°: the Design page says in
// words that north cannot be found, for every algorithm.
TEST(AnalysisPanel, DesignSaysWhenNorthCannotBeFound) {
  nf::ui::AnalysisPanel panel;
  nf::est::Parameters p = panel.parameters();
  nf::bench::MeasuredGyroTerms terms;
  terms.arw_deg_rt_h = 2.4;
  terms.bias_instability_deg_h = 25.0;
  terms.curve_minimum_tau_s = 100.0;
  ASSERT_TRUE(panel.applyMeasuredGyro(terms, "ADIS16405 fit"));
  // The fit has no turn-on bias: the page names the one it keeps.
  bool named = false;
  for (const QLabel* l : panel.findChildren<QLabel*>())
    named |= l->text().contains("turn-on bias σ 0.1 deg/h is the form's");
  EXPECT_TRUE(named);
  p = panel.parameters();
  p.site.latitude = 48.1 * nf::units::kRadPerDeg;
  panel.setParameters(p);
  nf::bench::DesignGridOptions grid;
  grid.rates_deg_s = {10.0};
  grid.max_fine_s = 120.0;
  grid.step_s = 60.0;
  panel.setDesignGrid(grid);
  QSignalSpy done(&panel, &nf::ui::AnalysisPanel::designFinished);
  panel.runDesign();
  ASSERT_TRUE(done.wait(120000));
  for (const nf::bench::DesignRecommendation& r : panel.lastDesign().recommendations) EXPECT_FALSE(r.north_findable);
  // One line per reason, naming the algorithms it holds for: here one reason for all four.
  QString said;
  for (const QLabel* l : panel.findChildren<QLabel*>()) {
    if (l->text().contains(QStringLiteral("north cannot be found with this gyro in <= 120 s"))) said = l->text();
  }
  EXPECT_TRUE(said.contains(QStringLiteral("fixed, two-position, continuous, continuous-ext: north cannot be found")))
      << said.toStdString();
  shot(panel, "analysis-design-no-north");
}

TEST(AnalysisPanel, AMeasuredGyroGoesOnTheFormAndAMissingFitSaysWhy) {
  nf::ui::AnalysisPanel panel;
  nf::bench::MeasuredGyroTerms terms;
  terms.arw_deg_rt_h = 0.02;
  terms.rrw_deg_h_rt_h = 0.4;
  terms.bias_instability_deg_h = 0.05;
  terms.curve_minimum_tau_s = 189.0;
  ASSERT_TRUE(panel.applyMeasuredGyro(terms, "test data"));
  EXPECT_TRUE(panel.isEdited());
  const nf::est::GyroErrorModel g = panel.parameters().imu.gyro;
  // The form rounds to its decimals (5 for ARW and RRW, 4 for sigma, 1 for tau).
  EXPECT_NEAR(g.arw, 0.02 * nf::units::kDegPerRootHour, 1e-5 * nf::units::kDegPerRootHour);
  EXPECT_NEAR(g.rrw, 0.4 * nf::units::kDegPerHourPerRootHour, 1e-5 * nf::units::kDegPerHourPerRootHour);
  EXPECT_NEAR(g.markov_sigma, 0.664 / 0.6185 * 0.05 * nf::units::kDegPerHour, 1e-4 * nf::units::kDegPerHour);
  EXPECT_NEAR(g.markov_tau, 100.0, 0.05);

  QSignalSpy errors(&panel, &nf::ui::AnalysisPanel::errorOccurred);
  panel.setMeasuredGyroProvider([](nf::bench::MeasuredGyroTerms&, QString&, QString& why) {
    why = "Allan tab: no data loaded";
    return false;
  });
  EXPECT_FALSE(panel.loadMeasuredGyro());
  EXPECT_EQ(panel.lastError(), "Allan tab: no data loaded");
  ASSERT_EQ(errors.count(), 1);

  nf::bench::MeasuredGyroTerms no_arw = terms;
  no_arw.arw_deg_rt_h = 0.0;
  EXPECT_FALSE(panel.applyMeasuredGyro(no_arw, "bad data"));
  EXPECT_TRUE(panel.lastError().contains("ARW")) << panel.lastError().toStdString();
}

}  // namespace

int main(int argc, char** argv) {
  return nf_plot_test::runPlotTests(argc, argv);
}
