// GUI tests of nf::ui_plots, offscreen: the report plots, the Results panel and the renderer on a
// stored campaign, the Allan panel. The plot widget: test_plot_widget.cpp; the Analysis tab:
// test_analysis_panel.cpp. A QApplication must exist before any widget, so this file has its own
// main (docs/toolchain.md: gtest discovery runs the binary too, hence no work in statics).
#include <gtest/gtest.h>

#include <QApplication>
#include <QFile>
#include <QFileInfo>
#include <QImage>
#include <QLabel>
#include <QProcess>
#include <QScrollArea>
#include <QSignalSpy>
#include <QStandardItemModel>
#include <QTabWidget>
#include <QTemporaryDir>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <map>
#include <random>

#include <nlohmann/json.hpp>

#include "../../estimation/independent_noise.h"
#include "nf/bench/campaign_design.h"
#include "nf/bench/campaign_plan.h"
#include "nf/bench/campaign_report.h"
#include "nf/bench/campaign_runner.h"
#include "nf/bench/device_session.h"
#include "nf/database/store.h"
#include "nf/estimation/allan.h"
#include "nf/estimation/allan_fit.h"
#include "nf/ui/plots/allan_panel.h"
#include "nf/ui/plots/plot_widget.h"
#include "nf/ui/plots/report_plots.h"
#include "nf/ui/plots/results_panel.h"
#include "older_schema.h"

#include "plot_test_support.h"

namespace {

using nf::ui::PlotWidget;
using nf_plot_test::distinctColours;
using nf_plot_test::head;
using nf_plot_test::shot;

// A report of 2 azimuths x 3 repeats x 4 algorithms whose trials all have the same error: drawn at
// their azimuth they would be 3 x 4 points on one spot.
nf::bench::Report sameErrorReport() {
  std::vector<nf::bench::TrialOutcome> outcomes;
  int index = 0;
  for (int rep = 0; rep < 3; ++rep) {
    for (double az : {0.0, 90.0}) {
      for (nf::est::Algorithm a : nf::est::kAllAlgorithms) {
        nf::bench::TrialOutcome t;
        t.trial_id = std::to_string(index + 1);
        t.index = index++;
        t.algorithm = a;
        t.azimuth_deg = az;
        t.repeat = rep;
        t.heading_error_deg = 0.25;
        t.heading_sigma_deg = 0.2;
        t.predicted_sigma_deg = 0.3;
        outcomes.push_back(t);
      }
    }
  }
  return nf::bench::computeReport(outcomes, {});
}

TEST(ReportPlots, AzimuthPlotSpreadsRepeatsAndAlgorithmsTheSameWayEveryTime) {
  const nf::bench::Report r = sameErrorReport();
  PlotWidget p;
  nf::ui::buildHeadingErrorVsAzimuth(p, r);
  std::vector<double> xs;
  for (nf::est::Algorithm a : r.algorithms) {
    const auto pts = p.points(QString::fromStdString(std::string(nf::est::algorithmName(a))));
    ASSERT_EQ(pts.size(), 6u);
    for (const QPointF& pt : pts) {
      // Near its own azimuth: within the group of half the 90° gap at most (16° wide).
      const double az = pt.x() < 45.0 ? 0.0 : 90.0;
      EXPECT_LE(std::abs(pt.x() - az), 8.0);
      xs.push_back(pt.x());
    }
  }
  std::sort(xs.begin(), xs.end());
  // 24 points at one height: no two on one spot; half a degree is 4 px on the 1000 px export of
  // this 120° axis, where a marker is about 7 px wide, so neighbours may touch but none hides another.
  for (size_t i = 1; i < xs.size(); ++i) EXPECT_GT(xs[i] - xs[i - 1], 0.5) << "x " << xs[i];
  PlotWidget again;
  nf::ui::buildHeadingErrorVsAzimuth(again, r);
  for (nf::est::Algorithm a : r.algorithms) {
    const QString name = QString::fromStdString(std::string(nf::est::algorithmName(a)));
    EXPECT_EQ(again.points(name), p.points(name));
  }
  // The points are painted over every ±RMS line.
  const QStringList order = p.drawOrder();
  EXPECT_GT(order.indexOf("continuous-ext"), order.indexOf(QString::fromUtf8("continuous ±RMS (0.25°)")));
  EXPECT_GT(order.indexOf("continuous"), order.indexOf(QString::fromUtf8("continuous-ext ±RMS (0.25°)")));
}

TEST(ReportPlots, AllanTermLinesAreDrawnOverTheFittedModel) {
  nf::ui::AllanSeries s{"after", {1, 10, 100}, {1.0, 0.32, 0.1}, {0.9, 0.28, 0.08}, {1.1, 0.36, 0.12}};
  nf::est::allan::NoiseFit fit;
  fit.white_rate.fitted = true;
  fit.white_rate.value = 1.0;
  PlotWidget p;
  nf::ui::buildAllanPlot(p, {s}, {{"after", fit}});
  const QStringList order = p.drawOrder();
  const int model = order.indexOf("after: fitted model");
  int arw = -1;
  for (int i = 0; i < order.size(); ++i)
    if (order[i].startsWith("after: ARW")) arw = i;
  ASSERT_GE(model, 0);
  ASSERT_GE(arw, 0);
  EXPECT_GT(arw, model);
}

// A short simulated campaign through the real runner, once for the whole file.
class PlotsCampaign : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new QTemporaryDir;
    db_path_ = dir_->filePath("c.db").toStdString();
    nf::bench::CampaignPlan plan = nf::bench::loadCampaignPlan(NF_DEMO_PLAN);
    const nf::est::Parameters params = nf::bench::planParameters(plan, NF_EXAMPLES_DIR);
    auto session = nf::bench::openDeviceSession(plan, params, NF_EXAMPLES_DIR, /*force_simulated=*/true);
    nf::db::Store store = nf::db::Store::open(db_path_);
    summary_ = nf::bench::runCampaign(plan, params, store, *session, {});
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  static nf::db::Store readOnly() {
    nf::db::OpenMode m;
    m.create_if_missing = false;
    m.read_only = true;
    return nf::db::Store::open(db_path_, m);
  }
  static QTemporaryDir* dir_;
  static std::string db_path_;
  static nf::bench::RunSummary summary_;
};
QTemporaryDir* PlotsCampaign::dir_ = nullptr;
std::string PlotsCampaign::db_path_;
nf::bench::RunSummary PlotsCampaign::summary_;

TEST_F(PlotsCampaign, ResultsPanelRmsTableIsTheStoredReport) {
  ASSERT_TRUE(summary_.completed) << summary_.stop.detail;
  nf::ui::ResultsPanel panel;
  ASSERT_TRUE(panel.setDatabase(QString::fromStdString(db_path_))) << panel.lastError().toStdString();
  const nf::db::Store store = readOnly();
  const nf::bench::StoredReport expected = nf::bench::loadStoredReport(store);
  const nf::bench::Report& r = expected.report;
  const QStandardItemModel* m = panel.rmsModel();
  ASSERT_EQ(m->rowCount(), static_cast<int>(r.algorithms.size()));
  ASSERT_GE(m->columnCount(), static_cast<int>(r.azimuths_deg.size()) + 1);
  int compared = 0;
  for (size_t a = 0; a < r.algorithms.size(); ++a) {
    EXPECT_EQ(m->verticalHeaderItem(static_cast<int>(a))->text().toStdString(),
              std::string(nf::est::algorithmName(r.algorithms[a])));
    for (size_t c = 0; c <= r.azimuths_deg.size(); ++c) {
      const std::optional<double> az =
          c < r.azimuths_deg.size() ? std::optional<double>(r.azimuths_deg[c]) : std::nullopt;
      const nf::bench::ReportRow* row = nf::bench::findRow(r, r.algorithms[a], az);
      ASSERT_NE(row, nullptr);
      const QVariant v = m->item(static_cast<int>(a), static_cast<int>(c))->data(nf::ui::ResultsPanel::kValueRole);
      ASSERT_TRUE(v.isValid());
      EXPECT_DOUBLE_EQ(v.toDouble(), row->rms_deg);
      ++compared;
    }
  }
  EXPECT_EQ(compared, 4 * 3);  // demo plan: 4 algorithms x (2 azimuths + all)
  EXPECT_EQ(panel.trialsModel()->rowCount(), static_cast<int>(r.trials.size()));
  EXPECT_EQ(panel.convergencePlot()->curveNames().size(), 2);  // 2 trials of the first algorithm
  shot(panel, "results-panel");
  if (auto* tabs = panel.findChild<QTabWidget*>()) {
    for (int i = 1; i < tabs->count(); ++i) {
      tabs->setCurrentIndex(i);
      shot(panel, QString("results-panel-tab%1").arg(i));
    }
  }
}

// The bar chart's error bars are the report's 95 % χ² interval and its ticks the predicted σ,
// one per bar, at the bar's centre; on the log axis every bar and interval end is inside the axis.
TEST_F(PlotsCampaign, RmsBarsCarryTheIntervalAndThePredictedSigma) {
  const nf::db::Store store = readOnly();
  const nf::bench::Report r = nf::bench::loadStoredReport(store).report;
  for (bool log_y : {false, true}) {
    SCOPED_TRACE(log_y);
    PlotWidget p;
    nf::ui::buildRmsBars(p, r, log_y);
    const auto intervals = p.intervals(QString::fromUtf8(nf::ui::kRmsIntervalCurve));
    const auto ticks = p.points(QString::fromUtf8(nf::ui::kPredictedSigmaCurve));
    ASSERT_EQ(intervals.size(), r.rows.size());
    ASSERT_EQ(ticks.size(), r.rows.size());
    size_t k = 0;
    for (size_t c = 0; c <= r.azimuths_deg.size(); ++c) {
      const std::optional<double> az =
          c < r.azimuths_deg.size() ? std::optional<double>(r.azimuths_deg[c]) : std::nullopt;
      for (size_t a = 0; a < r.algorithms.size(); ++a, ++k) {
        const nf::bench::ReportRow* row = nf::bench::findRow(r, r.algorithms[a], az);
        ASSERT_NE(row, nullptr);
        // Group c spans [c - 0.4, c + 0.4], four bars of 0.2: centres c - 0.3, c - 0.1, ...
        const double centre = static_cast<double>(c) - 0.4 + 0.2 * (static_cast<double>(a) + 0.5);
        EXPECT_NEAR(intervals[k].x, centre, 1e-12);
        EXPECT_DOUBLE_EQ(intervals[k].lower, row->rms_lo_deg);
        EXPECT_DOUBLE_EQ(intervals[k].upper, row->rms_hi_deg);
        EXPECT_LT(intervals[k].lower, row->rms_deg);
        EXPECT_GT(intervals[k].upper, row->rms_deg);
        EXPECT_NEAR(ticks[k].x(), centre, 1e-12);
        EXPECT_DOUBLE_EQ(ticks[k].y(), row->predicted_sigma_deg);
        if (log_y) {
          EXPECT_LE(p.yInterval().min, row->rms_lo_deg);
          EXPECT_GE(p.yInterval().max, row->rms_hi_deg);
        }
      }
    }
    EXPECT_EQ(p.yInterval().min > 0, log_y);
  }
}

TEST_F(PlotsCampaign, ResultsPanelExportsTheReportFormatters) {
  nf::ui::ResultsPanel panel;
  ASSERT_TRUE(panel.setDatabase(QString::fromStdString(db_path_)));
  QTemporaryDir out;
  QSignalSpy notices(&panel, &nf::ui::ResultsPanel::noticeOccurred);
  EXPECT_TRUE(panel.actionText().isEmpty());
  ASSERT_TRUE(panel.exportReport(out.filePath("r.csv")));
  // Where the file went: on the panel, and as a notice for the event log.
  ASSERT_EQ(notices.count(), 1);
  EXPECT_EQ(panel.actionText(), "Report exported to " + QFileInfo(out.filePath("r.csv")).absoluteFilePath());
  QFile f(out.filePath("r.csv"));
  ASSERT_TRUE(f.open(QIODevice::ReadOnly));
  const nf::db::Store store = readOnly();
  EXPECT_EQ(f.readAll().toStdString(), nf::bench::formatCsv(nf::bench::loadStoredReport(store).report));
  EXPECT_FALSE(panel.exportReport(out.filePath("r.doc")));
  EXPECT_EQ(panel.lastError().toStdString(),
            out.filePath("r.doc").toStdString() + ": unknown report format 'doc' (expected csv, md or html)");
  EXPECT_EQ(panel.actionText(), panel.lastError());  // the failure is shown where it was asked for
  EXPECT_EQ(notices.count(), 1);
  ASSERT_TRUE(panel.exportPlots(out.path(), "png"));
  EXPECT_EQ(panel.actionText(), "Plots exported to " + QFileInfo(out.path()).absoluteFilePath() + " (PNG)");
  EXPECT_EQ(QImage(out.filePath("rms-bars.png")).size(), QSize(1000, 620));
}

TEST_F(PlotsCampaign, ResultsPanelRefusesAMissingDatabase) {
  nf::ui::ResultsPanel panel;
  QSignalSpy spy(&panel, &nf::ui::ResultsPanel::errorOccurred);
  EXPECT_FALSE(panel.setDatabase("/nonexistent/x.db"));
  EXPECT_EQ(spy.count(), 1);
  EXPECT_TRUE(panel.lastError().contains("/nonexistent/x.db")) << panel.lastError().toStdString();
}

// A database before its first run (a new file, or one the Hardware tab's lock created) is no
// error: the title says there is no campaign yet, and nothing goes red in the event log.
TEST(ResultsPanel, ADatabaseWithoutACampaignYetIsNoError) {
  QTemporaryDir dir;
  const QString path = dir.filePath("new.db");
  { const nf::db::Store created = nf::db::Store::open(path.toStdString()); }
  nf::ui::ResultsPanel panel;
  QSignalSpy errors(&panel, &nf::ui::ResultsPanel::errorOccurred);
  EXPECT_FALSE(panel.setDatabase(path));  // no campaign shown
  EXPECT_EQ(errors.count(), 0) << errors.at(0).at(0).toString().toStdString();
  EXPECT_TRUE(panel.lastError().isEmpty()) << panel.lastError().toStdString();
  EXPECT_TRUE(panel.actionText().isEmpty()) << panel.actionText().toStdString();
  bool said = false;
  for (QLabel* l : panel.findChildren<QLabel*>())
    said = said || l->text().startsWith("No campaign in this database yet");
  EXPECT_TRUE(said);
}

// The Results tab on a database of every older schema version: shown through a private migrated
// copy, said once (not again at a reopen), the same trials as the file migrated by a writer, and
// the file's bytes as they were.
TEST(ResultsPanel, AnOlderDatabaseIsShownThroughAMigratedCopySaidOnceAndKeepsItsBytes) {
  QFile plan_file(NF_DEMO_PLAN);
  ASSERT_TRUE(plan_file.open(QIODevice::ReadOnly));
  const std::string plan_json = plan_file.readAll().toStdString();
  for (int version = 1; version < nf::db::kSchemaVersion; ++version) {
    SCOPED_TRACE("schema version " + std::to_string(version));
    QTemporaryDir dir;
    const QString path = dir.filePath("old.db");
    nf::db::testing::writeAtSchemaVersion(path.toStdString(), version, plan_json, true);
    auto bytes = [](const QString& p) {
      QFile f(p);
      return f.open(QIODevice::ReadOnly) ? f.readAll() : QByteArray();
    };
    const QByteArray before = bytes(path);
    const QByteArray wal_before = bytes(path + "-wal");

    nf::ui::ResultsPanel panel;
    QSignalSpy notices(&panel, &nf::ui::ResultsPanel::noticeOccurred);
    ASSERT_TRUE(panel.setDatabase(path)) << panel.lastError().toStdString();
    ASSERT_EQ(notices.count(), 1);
    const QString notice = notices.at(0).at(0).toString();
    EXPECT_TRUE(notice.startsWith(
        QString("database '%1' has schema version %2: read through a private copy").arg(path).arg(version)))
        << notice.toStdString();
    EXPECT_EQ(panel.actionText(), notice);
    ASSERT_TRUE(panel.setDatabase(path));  // the window reopens its database after each run
    EXPECT_EQ(notices.count(), 1);

    // The same as the file migrated in place by a writer shows.
    const QString migrated = dir.filePath("migrated.db");
    ASSERT_TRUE(QFile::copy(path, migrated));
    if (QFile::exists(path + "-wal")) {
      ASSERT_TRUE(QFile::copy(path + "-wal", migrated + "-wal"));
    }
    const nf::db::Store writer = nf::db::Store::open(migrated.toStdString());
    const nf::bench::StoredReport expected = nf::bench::loadStoredReport(writer);
    EXPECT_EQ(panel.trialsModel()->rowCount(), static_cast<int>(expected.report.trials.size()));
    EXPECT_EQ(panel.trialsModel()->rowCount(), 2);

    panel.setDatabase(migrated);  // let go of the old file before reading it
    EXPECT_EQ(bytes(path), before);
    EXPECT_EQ(bytes(path + "-wal"), wal_before);
  }
}

TEST_F(PlotsCampaign, RendererWritesFilesAndStoresPlotRows) {
  QTemporaryDir out;
  nf::db::OpenMode m;
  m.create_if_missing = false;
  nf::db::Store store = nf::db::Store::open(db_path_, m);
  const auto before = store.plots(summary_.campaign_id).size();
  const std::vector<std::string> written =
      nf::ui::renderReportPlots(store, &store, summary_.campaign_id, out.path().toStdString(), {"png", "svg", "pdf"});
  // 4 convergence + azimuth + bars + Allan, 3 formats each.
  EXPECT_EQ(written.size(), 7u * 3u);
  const QImage allan(out.filePath("allan-east-gyro.png"));
  EXPECT_EQ(allan.size(), QSize(1000, 620));
  EXPECT_GT(distinctColours(allan), 3);
  EXPECT_TRUE(head(out.filePath("rms-bars.pdf"), 5).startsWith("%PDF-"));
  EXPECT_TRUE(head(out.filePath("convergence-fixed.svg"), 200).contains("<svg"));
  const std::vector<nf::db::PlotRecord> rows = store.plots(summary_.campaign_id);
  ASSERT_EQ(rows.size() - before, 5u * 3u);  // Allan + 4 convergence, 3 formats
  int allan_png = 0;
  for (const nf::db::PlotRecord& r : rows) {
    if (r.kind != "allan" || r.format != "png") continue;
    ++allan_png;
    QImage decoded;
    ASSERT_TRUE(decoded.loadFromData(r.data.data(), static_cast<int>(r.data.size()), "PNG"));
    EXPECT_EQ(decoded.size(), QSize(1000, 620));
  }
  EXPECT_EQ(allan_png, 1);
}

// The panel against fitNoiseModel on the same stored curve: the same fit when one can be made, else
// the curves shown with the fit's reason and no terms.
TEST_F(PlotsCampaign, AllanPanelFitsTheStoredCurveLikeTheFitItself) {
  nf::ui::AllanPanel panel;
  ASSERT_TRUE(panel.loadStoredCurves(QString::fromStdString(db_path_), 0)) << panel.lastError().toStdString();
  const nf::db::Store store = readOnly();
  const auto series = nf::ui::allanSeriesFromRows(nf::bench::loadStoredReport(store).allan);
  ASSERT_EQ(series.size(), 2u);
  // The curves are shown whether or not the fit can be made.
  EXPECT_EQ(panel.fittedCurve().size(), nf::ui::allanPointsFromSeries(series.back()).size());
  nf::est::allan::ModelFitOptions mo;
  mo.terms = panel.fitOptions();
  try {
    const auto fit = nf::est::allan::fitNoiseModel(nf::ui::allanPointsFromSeries(series.back()), mo).fit;
    ASSERT_TRUE(panel.fitValid()) << panel.warningText().toStdString();
    EXPECT_DOUBLE_EQ(panel.fit().white_rate.value, fit.white_rate.value);
    EXPECT_GT(panel.termsModel()->rowCount(), 0);
  } catch (const std::exception& e) {
    // This short campaign's compensated curve leaves too few points in the fitted range: the
    // panel says so in operator words (no developer text on the line), with the fit's own reason
    // behind it, and shows no terms.
    EXPECT_FALSE(panel.fitValid());
    EXPECT_TRUE(panel.warningText().startsWith("No noise terms can be read from this curve"))
        << panel.warningText().toStdString();
    EXPECT_FALSE(panel.warningText().contains("fitNoiseModel")) << panel.warningText().toStdString();
    EXPECT_EQ(panel.warningDetail(), QString::fromStdString(e.what()));
    EXPECT_EQ(panel.termsModel()->rowCount(), 0);
  }
  shot(panel, "allan-panel-stored");
}

TEST_F(PlotsCampaign, AllanPanelTrialEastGyroIsTheStoredBeforeCurve) {
  // The runner stores "before compensation" from the first fixed trial's raw data through the
  // same reprocessing; the panel's curve of that trial must be the same numbers.
  const nf::db::Store store = readOnly();
  const auto curves = store.allanCurves(summary_.campaign_id);
  const nf::db::AllanCurveRecord* before = nullptr;
  for (const auto& c : curves)
    if (c.dataset == "east-gyro before compensation") before = &c;
  ASSERT_NE(before, nullptr);
  ASSERT_TRUE(before->trial_id.has_value());
  nf::ui::AllanPanel panel;
  ASSERT_TRUE(panel.loadTrialEastGyro(QString::fromStdString(db_path_), *before->trial_id, NF_EXAMPLES_DIR))
      << panel.lastError().toStdString();
  const auto& mine = panel.fittedCurve();
  ASSERT_EQ(mine.size(), before->points.size());
  for (size_t i = 0; i < mine.size(); ++i) {
    EXPECT_DOUBLE_EQ(mine[i].tau, before->points[i].tau_s);
    EXPECT_NEAR(mine[i].deviation, before->points[i].adev, 1e-9 * before->points[i].adev);
  }
}

TEST(AllanPanel, FitOfWhiteNoiseEqualsEstimationAndRecoversTheArw) {
  // White rate noise of known N: σ_rate = N·sqrt(fs). N = 0.01 deg/√h = 0.6 (deg/h)·√s.
  const double fs = 100.0;
  const double n_deg_h_rs = 0.6;
  std::mt19937_64 rng(42);
  std::normal_distribution<double> g(0.0, n_deg_h_rs * std::sqrt(fs));
  std::vector<double> rate(200000);
  for (double& v : rate) v = g(rng);
  nf::ui::AllanPanel panel;
  panel.setRateData("white", rate, fs, nf::ui::AllanPanel::RateUnit::kDegPerHour);
  ASSERT_TRUE(panel.fitValid()) << panel.lastError().toStdString();
  const auto curve = nf::est::allan::deviation(rate, fs, nf::est::allan::octaveClusterSizes(200000));
  nf::est::allan::ModelFitOptions mo;
  mo.terms = panel.fitOptions();
  const auto fit = nf::est::allan::fitNoiseModel(curve, mo).fit;
  EXPECT_DOUBLE_EQ(panel.fit().white_rate.value, fit.white_rate.value);
  EXPECT_NEAR(panel.fit().white_rate.value, n_deg_h_rs, 0.05 * n_deg_h_rs);
  // The table shows N in deg/√h: (deg/h)·√s / 60.
  const QStandardItemModel* t = panel.termsModel();
  bool found = false;
  for (int r = 0; r < t->rowCount(); ++r) {
    if (!t->item(r, 0)->text().startsWith("angle random walk")) continue;
    found = true;
    EXPECT_NEAR(t->item(r, 1)->data(Qt::UserRole).toDouble(), fit.white_rate.value / 60.0, 1e-15);
    EXPECT_EQ(t->item(r, 4)->text(), QString::fromUtf8("deg/√h"));
  }
  EXPECT_TRUE(found);
  // deg/s input is the same curve scaled by 3600.
  std::vector<double> deg_s(rate.size());
  for (size_t i = 0; i < rate.size(); ++i) deg_s[i] = rate[i] / 3600.0;
  nf::ui::AllanPanel panel2;
  panel2.setRateData("white", deg_s, fs, nf::ui::AllanPanel::RateUnit::kDegPerSecond);
  EXPECT_NEAR(panel2.fit().white_rate.value, fit.white_rate.value, 1e-9 * fit.white_rate.value);
  shot(panel, "allan-panel-white");
}

// A tactical FOG record whose fit has two notes of two lines each (B's value above its range, and
// a record too short for the RRW): they sit beside the terms table, and at 1024 x 700 every line
// of them shows whole. Under the table, in a one-line pane, they were cut through.
TEST(AllanPanel, TwoLongNotesShowWholeBesideTheTerms) {
  const nf::testing::NoiseSpec fog = nf::testing::datasheetSpec(0.02, 0.1, 0.5);
  const std::vector<double> rate = nf::testing::generateNoise(fog, 1000000, 20261224u + 7919u * 14u);
  nf::ui::AllanPanel panel;
  panel.resize(1024, 620);
  panel.setRateData("fog", rate, 100.0, nf::ui::AllanPanel::RateUnit::kDegPerHour);
  ASSERT_TRUE(panel.fitValid()) << panel.lastError().toStdString();
  ASSERT_EQ(panel.model().value_outside_interval, std::vector<std::string>{"bias_instability"});
  ASSERT_TRUE(panel.model().record_too_short);
  panel.show();
  QApplication::processEvents();
  QLabel* line = nullptr;
  for (QLabel* l : panel.findChildren<QLabel*>())
    if (l->text() == panel.warningText()) line = l;
  ASSERT_NE(line, nullptr);
  EXPECT_TRUE(line->text().contains("lies outside its range")) << line->text().toStdString();
  const auto* area = qobject_cast<QScrollArea*>(line->parentWidget()->parentWidget());
  ASSERT_NE(area, nullptr);
  EXPECT_GE(area->viewport()->height(), line->heightForWidth(area->viewport()->width()))
      << "the notes need " << line->heightForWidth(area->viewport()->width()) << " px, their pane has "
      << area->viewport()->height();
  EXPECT_GE(line->width(), 300) << "beside the table the notes have the rest of the row";
}

TEST(AllanPanel, SixtySecondsSaysRecordTooShortInsteadOfAnRrw) {
  // 60 s at 100 Hz of the reference gyro (N = 0.008 deg/√h, K = 0.8 deg/h/√h): the curve never
  // turns up, so no RRW can be read from it; the table and the warning line say so.
  const double fs = 100.0;
  std::mt19937_64 rng(7);
  std::normal_distribution<double> g(0.0, 0.48 * std::sqrt(fs));  // 0.008 deg/√h = 0.48 (deg/h)·√s
  std::vector<double> rate(6000);
  for (double& v : rate) v = g(rng);
  nf::ui::AllanPanel panel;
  panel.setRateData("60 s", rate, fs, nf::ui::AllanPanel::RateUnit::kDegPerHour);
  ASSERT_TRUE(panel.fitValid()) << panel.lastError().toStdString();
  EXPECT_TRUE(panel.model().record_too_short);
  // Operator words on the line, in the window's text colour (nothing here asks the operator to
  // act); the fit's own warning behind it.
  EXPECT_TRUE(panel.warningText().contains("The record is too short to show the rate random walk"))
      << panel.warningText().toStdString();
  EXPECT_FALSE(panel.warningText().contains("tau =")) << panel.warningText().toStdString();
  EXPECT_TRUE(panel.warningDetail().contains("record too short: the curve still falls at tau = "))
      << panel.warningDetail().toStdString();
  panel.show();
  QLabel* line = nullptr;
  for (QLabel* l : panel.findChildren<QLabel*>()) {
    if (l->text() == panel.warningText()) line = l;
  }
  ASSERT_NE(line, nullptr);
  line->ensurePolished();
  EXPECT_EQ(line->palette().color(line->foregroundRole()), QApplication::palette(line).color(QPalette::WindowText))
      << "the warning line is coloured " << line->palette().color(line->foregroundRole()).name().toStdString();
  const QStandardItemModel* t = panel.termsModel();
  bool rrw = false, chi2 = false;
  for (int r = 0; r < t->rowCount(); ++r) {
    const QString name = t->item(r, 0)->text();
    if (name.startsWith("rate random walk")) {
      rrw = true;
      EXPECT_EQ(t->item(r, 1)->text(), QStringLiteral("record too short"));
    }
    if (name.startsWith(QString::fromUtf8("reduced χ²"))) chi2 = true;
  }
  EXPECT_TRUE(rrw);
  EXPECT_TRUE(chi2);
}

TEST(AllanPanel, BadFileNamesTheFileAndLine) {
  QTemporaryDir dir;
  const QString path = dir.filePath("g.csv");
  QFile f(path);
  ASSERT_TRUE(f.open(QIODevice::WriteOnly));
  f.write("rate\n1.0\nabc\n");
  f.close();
  nf::ui::AllanPanel panel;
  EXPECT_FALSE(panel.loadRateFile(path, 1, 100.0, nf::ui::AllanPanel::RateUnit::kDegPerHour));
  EXPECT_TRUE(panel.lastError().startsWith(path + ":3")) << panel.lastError().toStdString();
}

TEST(AllanPanel, ExportsSayWhereTheFileWentFailuresSayWhyAndTheFitFeedsADesign) {
  const double fs = 100.0;
  std::mt19937_64 rng(7);
  std::normal_distribution<double> g(0.0, 0.6 * std::sqrt(fs));  // N = 0.01 deg/sqrt(h)
  std::vector<double> rate(100000);
  for (double& v : rate) v = g(rng);
  nf::ui::AllanPanel panel;
  EXPECT_TRUE(panel.actionText().isEmpty());
  panel.setRateData("white", rate, fs, nf::ui::AllanPanel::RateUnit::kDegPerHour);
  ASSERT_TRUE(panel.fitValid()) << panel.lastError().toStdString();
  QSignalSpy notices(&panel, &nf::ui::AllanPanel::noticeOccurred);
  QSignalSpy errors(&panel, &nf::ui::AllanPanel::errorOccurred);
  QTemporaryDir dir;
  const QString terms = dir.filePath("terms.csv");
  ASSERT_TRUE(panel.exportTerms(terms));
  EXPECT_TRUE(QFile::exists(terms));
  ASSERT_EQ(notices.count(), 1);
  EXPECT_EQ(panel.actionText(), "Noise terms exported to " + QFileInfo(terms).absoluteFilePath());
  const QString nowhere = dir.filePath("no/such/dir/terms.csv");
  EXPECT_FALSE(panel.exportTerms(nowhere));
  ASSERT_EQ(errors.count(), 1);
  EXPECT_TRUE(panel.actionText().startsWith(nowhere + ": cannot write")) << panel.actionText().toStdString();
  EXPECT_EQ(notices.count(), 1);

  // The design's "Allan tab's fit": ARW in deg/sqrt(h) is the fit's (deg/h)·sqrt(s) over 60.
  nf::bench::MeasuredGyroTerms measured;
  QString why;
  ASSERT_TRUE(panel.measuredGyroTerms(measured, why)) << why.toStdString();
  EXPECT_DOUBLE_EQ(measured.arw_deg_rt_h, panel.fit().white_rate.value / 60.0);
  EXPECT_NEAR(measured.arw_deg_rt_h, 0.01, 0.001);
  nf::ui::AllanPanel empty;
  EXPECT_FALSE(empty.measuredGyroTerms(measured, why));
  EXPECT_FALSE(why.isEmpty());
}

// The CLI and the Allan tab run one analysis (bench/allan_analysis.h): the same record gives the
// same terms, to the last bit, in `nfbench allan --fit --format json` and in the tab's table (its
// quantization in arcsec, the CLI's in deg). A second fit or unit table in either would differ.
TEST(AllanPanel, SameTermsAsTheCliFromTheSameRecord) {
  const double fs = 100.0;
  std::mt19937_64 rng(11);
  std::normal_distribution<double> g(0.0, 1.0);
  QTemporaryDir dir;
  const QString path = dir.filePath("gyro.csv");
  {
    QFile f(path);
    ASSERT_TRUE(f.open(QIODevice::WriteOnly));
    QByteArray text = "t_s,rate_deg_h\n";
    // N = 0.01 deg/sqrt(h) = 0.6 (deg/h)·sqrt(s) and a rate random walk of K = 20 deg/h/sqrt(h)
    // (the curve's minimum near 3N/K = 5 s, well inside the record).
    double walk = 0.0;
    for (int i = 0; i < 100000; ++i) {
      walk += (20.0 / 60.0) * g(rng) / std::sqrt(fs);
      text += QByteArray::number(i / fs, 'g', 17) + ',' +
              QByteArray::number(0.6 * std::sqrt(fs) * g(rng) + walk, 'g', 17) + '\n';
    }
    f.write(text);
  }
  QProcess cli;
  cli.start(NF_NFBENCH, {"allan", "--input", path, "--column", "2", "--rate", "100", "--taus", "octave", "--fit",
                         "--format", "json"});
  ASSERT_TRUE(cli.waitForFinished(60000));
  ASSERT_EQ(cli.exitCode(), 0) << cli.readAllStandardError().toStdString();
  const nlohmann::json doc = nlohmann::json::parse(cli.readAllStandardOutput().toStdString());
  ASSERT_EQ(doc.at("units"), "deg/h");

  nf::ui::AllanPanel panel;
  panel.setFitOptions(nf::est::allan::FitOptions{});  // the CLI's terms: all but Gauss-Markov
  ASSERT_TRUE(panel.loadRateFile(path, 2, fs, nf::ui::AllanPanel::RateUnit::kDegPerHour))
      << panel.lastError().toStdString();
  ASSERT_TRUE(panel.fitValid()) << panel.warningText().toStdString();
  const std::map<QString, std::pair<std::string, double>> cli_name = {
      {"quantization Q", {"quantization", 3600.0}},  // arcsec in the tab
      {"angle random walk N", {"arw", 1.0}},        {"bias instability B", {"bias_instability", 1.0}},
      {"rate random walk K", {"rrw", 1.0}},         {"rate ramp R", {"rate_ramp", 1.0}},
      {"Gauss-Markov σ", {"markov_sigma", 1.0}},  // a candidate of the selection in both
      {"Gauss-Markov τ", {"markov_tau", 1.0}},
  };
  const QStandardItemModel* t = panel.termsModel();
  int compared = 0, resolved = 0;
  for (int r = 0; r < t->rowCount(); ++r) {
    const QString label = t->item(r, 0)->text();
    if (!cli_name.count(label)) continue;
    const auto& [key, k] = cli_name.at(label);
    ASSERT_TRUE(doc.at("fit").contains(key)) << key;
    const nlohmann::json& term = doc.at("fit").at(key);
    const double hi = t->item(r, 3)->data(Qt::UserRole).toDouble();
    ++compared;
    if (term.at("resolved").get<bool>()) {
      ++resolved;
      EXPECT_EQ(t->item(r, 1)->data(Qt::UserRole).toDouble(), term.at("value").get<double>() * k) << key;
      EXPECT_EQ(t->item(r, 2)->data(Qt::UserRole).toDouble(), term.at("lo").get<double>() * k) << key;
      EXPECT_EQ(hi, term.at("hi").get<double>() * k) << key;
    } else {
      EXPECT_TRUE(t->item(r, 1)->text() == "not resolved" || t->item(r, 1)->text() == "record too short") << key;
      if (!term.at("upper_bound").is_null()) {
        EXPECT_EQ(hi, term.at("upper_bound").get<double>() * k) << key;
      }
    }
  }
  EXPECT_GE(compared, 5);
  EXPECT_EQ(static_cast<std::size_t>(compared), doc.at("fit").size());
  EXPECT_GE(resolved, 2);  // at least N and K, which the record has
  EXPECT_NEAR(panel.fit().white_rate.value, 0.6, 0.05 * 0.6);
  EXPECT_TRUE(panel.fit().rate_random_walk.resolved);
}

}  // namespace

int main(int argc, char** argv) {
  return nf_plot_test::runPlotTests(argc, argv);
}
