// The desktop app's plan editor, offscreen: the lab fields reaching the plan, a bad field blocking
// Start with its field marked, unsaved edits asking before quitting, Ctrl+S saving the plan, and
// every field of the plan's table in the form with its documented range, default and tooltip.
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

}  // namespace

int main(int argc, char** argv) {
  return runGuiTests(argc, argv);
}
