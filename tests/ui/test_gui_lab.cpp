// The desktop app and the lab store (docs/desktop-app.md "Lab store"), offscreen against a real
// PostgreSQL server (tests/database/pg/pg_server.h; skipped with the reason without one): File >
// Publish to lab store shows what it published and the lab then holds exactly the bench's trials,
// a cancelled publish leaves nothing half-done, and the Results tab over the lab store lists the
// benches' campaigns, filters them by bench and unit and shows the bench's own numbers.
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <QAction>
#include <QApplication>
#include <QCheckBox>
#include <QComboBox>
#include <QElapsedTimer>
#include <QLabel>
#include <QLineEdit>
#include <QProgressBar>
#include <QPushButton>
#include <QSettings>
#include <QSignalSpy>
#include <QStandardItemModel>
#include <QStandardPaths>
#include <QTemporaryDir>
#include <QTest>
#include <QTimer>

#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "../database/pg/pg_server.h"
#include "nf/bench/campaign_report.h"
#include "nf/bench/lab_link_pg.h"
#include "nf/database/pg/lab_store.h"
#include "nf/database/store.h"
#include "nf/ui/campaign_panel.h"
#include "nf/ui/event_log_panel.h"
#include "nf/ui/main_window.h"
#include "nf/ui/plots/plot_widget.h"
#include "nf/ui/plots/results_panel.h"
#include "nf/ui/publish_dialog.h"

namespace {

using nf::db::testing::PgServer;
using nf::db::testing::PgSuite;

// Runs `nfbench run --sim` of the demo plan (8 trials) into `db` as bench `bench`, unit `serial`.
void runDemo(const std::string& db, const std::string& bench, const std::string& serial) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    if (!std::freopen("/dev/null", "w", stdout) || !std::freopen("/dev/null", "w", stderr)) ::_exit(126);
    ::execl(NF_NFBENCH, NF_NFBENCH, "run", "--campaign", NF_DEMO_PLAN, "--db", db.c_str(), "--sim", "--quiet",
            "--bench-id", bench.c_str(), "--uut-serial", serial.c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  int status = 0;
  ::waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "nfbench run into " << db;
}

nf::db::Store openReadOnly(const std::string& path) {
  nf::db::OpenMode mode;
  mode.create_if_missing = false;
  mode.read_only = true;
  return nf::db::Store::open(path, mode);
}

class GuiLab : public PgSuite<GuiLab> {
 protected:
  GuiLab() : PgSuite("g") {}
  void SetUp() override {
    PgSuite::SetUp();
    if (IsSkipped()) return;
    ASSERT_TRUE(dir_.isValid());
  }
  std::string uri() const { return server_->uri(db_); }
  std::string file(const char* name) const { return dir_.filePath(name).toStdString(); }
  long long count(const std::string& sql) const {
    pqxx::connection c(uri());
    pqxx::work w(c);
    return w.exec1(sql)[0].as<long long>();
  }

  QTemporaryDir dir_;
};

TEST_F(GuiLab, ThePublishActionShowsWhatItPublishedAndTheLabHoldsEveryTrialOnce) {
  const std::string db = file("bench.db");
  runDemo(db, "bench-a", "SN-A");
  nf::ui::MainWindowOptions options;
  options.simulated = true;
  options.db_path = QString::fromStdString(db);
  options.campaign_path = NF_DEMO_PLAN;
  nf::ui::MainWindow window(options);
  window.show();
  auto* action = window.findChild<QAction*>("publish_action");
  ASSERT_NE(action, nullptr);
  action->trigger();
  auto* dialog = window.findChild<nf::ui::PublishDialog*>();
  ASSERT_NE(dialog, nullptr);
  ASSERT_TRUE(dialog->isVisible());

  // A password in the URI is refused before anything connects, in the dialog's own words.
  dialog->uriEdit()->setText("postgresql://nfadmin:hunter2@127.0.0.1/lab");
  QTest::mouseClick(dialog->publishButton(), Qt::LeftButton);
  EXPECT_FALSE(dialog->isPublishing());
  EXPECT_EQ(dialog->resultText().toStdString(),
            "lab store: the connection string holds a password; give it in PGPASSFILE (~/.pgpass), a service file "
            "(PGSERVICEFILE) or PGPASSWORD instead, so it is never stored or shown");

  QSignalSpy ended(dialog, &nf::ui::PublishDialog::publishEnded);
  dialog->uriEdit()->setText(QString::fromStdString(uri()));
  QTest::mouseClick(dialog->publishButton(), Qt::LeftButton);
  EXPECT_TRUE(dialog->isPublishing());
  EXPECT_FALSE(dialog->publishButton()->isEnabled());
  ASSERT_TRUE(ended.wait(60000));
  const std::string line =
      "published " + db + " to " + uri() + ": campaigns 1 new, 0 already there; trials 8 new, 0 already there; events ";
  EXPECT_EQ(dialog->resultText().toStdString().rfind(line, 0), 0u) << dialog->resultText().toStdString();
  EXPECT_EQ(ended.at(0).at(0).toBool(), true);
  EXPECT_EQ(dialog->progressBar()->value(), dialog->progressBar()->maximum());
  EXPECT_TRUE(dialog->publishButton()->isEnabled());
  // The event log shows the same line (not stored: a publish is no campaign's).
  const std::vector<nf::ui::EventLogPanel::Line>& log = window.eventLog()->lines();
  ASSERT_FALSE(log.empty());
  EXPECT_EQ(log.back().kind, "publish");
  EXPECT_EQ(log.back().message, dialog->resultText());
  // The lab holds the bench's finished trials, each once.
  const nf::db::Store local = openReadOnly(db);
  EXPECT_EQ(local.finishedTrials(local.campaigns().at(0).id).size(), 8u);
  EXPECT_EQ(count("SELECT count(*) FROM trials"), 8);
  EXPECT_EQ(count("SELECT count(DISTINCT uuid) FROM trials"), 8);
  // The URI is remembered for the next dialog (and the Results tab's lab store).
  EXPECT_EQ(QSettings().value("lab/uri").toString().toStdString(), uri());

  QTest::mouseClick(dialog->publishButton(), Qt::LeftButton);
  ASSERT_TRUE(ended.wait(60000));
  EXPECT_NE(dialog->resultText().toStdString().find("trials 0 new, 8 already there;"), std::string::npos)
      << dialog->resultText().toStdString();
}

// The plan's publish_to acts from the window as from `nfbench run`: the runner publishes, not the
// command line.
TEST_F(GuiLab, ACampaignStartedFromTheWindowPublishesToThePlansLabStore) {
  nlohmann::json plan;
  {
    std::ifstream in(NF_DEMO_PLAN);
    in >> plan;
  }
  plan["publish_to"] = uri();
  const std::string plan_path = file("plan.json");
  std::ofstream(plan_path) << plan.dump(2);
  nf::ui::MainWindowOptions options;
  options.simulated = true;
  options.db_path = QString::fromStdString(file("gui.db"));
  options.campaign_path = QString::fromStdString(plan_path);
  nf::ui::MainWindow window(options);
  window.show();
  QSignalSpy ended(&window, &nf::ui::MainWindow::campaignEnded);
  window.campaignPanel()->startButton()->click();
  ASSERT_TRUE(ended.wait(120000));
  ASSERT_TRUE(ended.at(0).at(0).toBool());
  EXPECT_EQ(count("SELECT count(*) FROM trials"), 8);
  EXPECT_EQ(count("SELECT count(DISTINCT uuid) FROM trials"), 8);
  EXPECT_EQ(count("SELECT count(*) FROM campaigns WHERE status = 'completed'"), 1);
  // The end line is the campaign's last publish event, in the window's event log as stored.
  bool found = false;
  for (const nf::ui::EventLogPanel::Line& l : window.eventLog()->lines()) {
    if (l.kind == "publish" &&
        l.message.startsWith(QString::fromStdString("published to lab store '" + uri() + "': trials 8 new, 8 of 8")))
      found = true;
  }
  EXPECT_TRUE(found);
}

TEST_F(GuiLab, ACancelledPublishLeavesWholeTrialsAndThePublishAfterCompletesIt) {
  const std::string db = file("bench.db");
  runDemo(db, "bench-a", "SN-A");
  nf::ui::PublishDialog dialog(QString::fromStdString(db));
  dialog.uriEdit()->setText(QString::fromStdString(uri()));
  dialog.rawBox()->setChecked(true);
  QSignalSpy ended(&dialog, &nf::ui::PublishDialog::publishEnded);
  // Cancelled at once: the worker is still connecting and migrating the fresh store, so the
  // publish stops before its first trial (the library test LabPublishTo.ACancelledPublish… stops
  // one between two trials).
  ASSERT_TRUE(dialog.start());
  dialog.cancel();
  EXPECT_FALSE(dialog.cancelButton()->isEnabled());
  ASSERT_TRUE(ended.wait(60000));
  const std::string text = dialog.resultText().toStdString();
  EXPECT_EQ(text.rfind("publish cancelled before the end (run it again to go on): published " + db + " to " + uri() +
                           ": campaigns 0 new, 0 already there; trials 0 new",
                       0),
            0u)
      << text;
  EXPECT_FALSE(ended.at(0).at(0).toBool());
  const long long there = count("SELECT count(*) FROM trials");
  EXPECT_EQ(there, 0);
  // Whatever committed is whole: each trial there has its whole recording.
  const nf::db::Store local = openReadOnly(db);
  const auto finished = local.finishedTrials(local.campaigns().at(0).id);
  const long long chunks_per_trial = static_cast<long long>(local.recordingChunks(finished.at(0).row.id).size());
  EXPECT_EQ(count("SELECT count(*) FROM imu_recordings"), there * chunks_per_trial);

  ASSERT_TRUE(dialog.start());
  ASSERT_TRUE(ended.wait(60000));
  EXPECT_TRUE(ended.last().at(0).toBool()) << dialog.resultText().toStdString();
  EXPECT_EQ(count("SELECT count(*) FROM trials"), 8);
  EXPECT_EQ(count("SELECT count(DISTINCT uuid) FROM trials"), 8);
  EXPECT_EQ(count("SELECT count(*) FROM imu_recordings"), 8 * chunks_per_trial);
}

TEST_F(GuiLab, TheResultsTabOverTheLabStoreListsTheCampaignsAndFiltersByBenchAndUnit) {
  const std::string a = file("a.db"), b = file("b.db");
  runDemo(a, "bench-a", "SN-A");
  runDemo(b, "bench-b", "SN-B");
  for (const std::string& path : {a, b}) nf::db::pg::publish(openReadOnly(path), uri());

  nf::ui::ResultsPanel panel;
  panel.resize(1200, 760);
  panel.show();
  QSignalSpy shown(&panel, &nf::ui::ResultsPanel::campaignShown);
  ASSERT_TRUE(panel.setDatabase(QString::fromStdString(a))) << panel.lastError().toStdString();
  EXPECT_EQ(shown.count(), 1);
  EXPECT_FALSE(panel.showsLabStore());
  EXPECT_FALSE(panel.benchFilter()->isVisible());

  const QString bad = "postgresql://nfadmin:pw@127.0.0.1/lab";
  EXPECT_FALSE(panel.openLabStore(bad));
  EXPECT_FALSE(panel.showsLabStore());
  EXPECT_EQ(panel.lastError().toStdString(),
            "lab store: the connection string holds a password; give it in PGPASSFILE (~/.pgpass), a service file "
            "(PGSERVICEFILE) or PGPASSWORD instead, so it is never stored or shown");

  ASSERT_TRUE(panel.openLabStore(QString::fromStdString(uri()))) << panel.lastError().toStdString();
  EXPECT_TRUE(panel.showsLabStore());
  EXPECT_EQ(panel.sourceList()->currentIndex(), 1);
  EXPECT_TRUE(panel.benchFilter()->isVisible());
  // The lab's ids are not the bench file's: the Allan tab (which reads the file) is not told.
  EXPECT_EQ(shown.count(), 1);
  QComboBox* list = panel.campaignList();
  ASSERT_EQ(list->count(), 2);
  EXPECT_TRUE(list->itemText(0).contains("bench bench-a — SN-A")) << list->itemText(0).toStdString();
  EXPECT_TRUE(list->itemText(1).contains("bench bench-b — SN-B")) << list->itemText(1).toStdString();
  ASSERT_EQ(panel.benchFilter()->count(), 3);
  EXPECT_EQ(panel.benchFilter()->itemText(1), "bench-a");
  EXPECT_EQ(panel.benchFilter()->itemText(2), "bench-b");
  ASSERT_EQ(panel.unitFilter()->count(), 3);

  // Bench b only: its one campaign, with the numbers of b's own file.
  panel.benchFilter()->setCurrentIndex(2);
  emit panel.benchFilter()->activated(2);
  ASSERT_EQ(list->count(), 1);
  EXPECT_TRUE(list->itemText(0).contains("bench-b"));
  ASSERT_NE(panel.report(), nullptr);
  const nf::bench::StoredReport mine = nf::bench::loadStoredReport(openReadOnly(b));
  const nf::bench::Report& lab = panel.report()->report;
  ASSERT_EQ(lab.rows.size(), mine.report.rows.size());
  for (std::size_t i = 0; i < lab.rows.size(); ++i) {
    EXPECT_EQ(lab.rows[i].rms_deg, mine.report.rows[i].rms_deg) << i;
    EXPECT_EQ(lab.rows[i].n, mine.report.rows[i].n) << i;
  }
  EXPECT_EQ(panel.trialsModel()->rowCount(), 8);
  EXPECT_TRUE(panel.rmsModel()->rowCount() > 0);
  // The convergence overlay comes from the lab's series: one curve per trial of the algorithm.
  EXPECT_FALSE(panel.convergencePlot()->placeholderShown());

  // Unit SN-A with bench b: nothing; with every bench: a's campaign.
  panel.unitFilter()->setCurrentIndex(panel.unitFilter()->findText("SN-A"));
  emit panel.unitFilter()->activated(panel.unitFilter()->currentIndex());
  EXPECT_EQ(list->count(), 0);
  EXPECT_EQ(panel.report(), nullptr);
  EXPECT_EQ(panel.lastError().toStdString(), "lab store '" + uri() + "': no campaign matches the selection");
  panel.benchFilter()->setCurrentIndex(0);
  emit panel.benchFilter()->activated(0);
  ASSERT_EQ(list->count(), 1);
  EXPECT_TRUE(list->itemText(0).contains("bench-a — SN-A"));
  ASSERT_NE(panel.report(), nullptr);
  EXPECT_EQ(panel.report()->report.info.unit_under_test.serial, "SN-A");

  // Back to the bench's file: its own campaign, and the Allan tab hears of it again.
  ASSERT_TRUE(panel.setDatabase(QString::fromStdString(a)));
  EXPECT_FALSE(panel.showsLabStore());
  EXPECT_FALSE(panel.benchFilter()->isVisible());
  EXPECT_EQ(shown.count(), 2);
  EXPECT_TRUE(list->itemText(0).startsWith("#1 demo"));
}

// A lab server that accepts the connection and never answers (a socket that listens and never
// accepts: the kernel completes the handshake) holds only the source list, for the 10-s timeout;
// the window goes on handling events meanwhile. Needs no PostgreSQL.
TEST(GuiLabStoreOpen, AServerThatNeverAnswersHoldsOnlyTheSourceList) {
  const int listener = ::socket(AF_INET, SOCK_STREAM, 0);
  ASSERT_GE(listener, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ASSERT_EQ(::bind(listener, reinterpret_cast<sockaddr*>(&addr), sizeof addr), 0);
  ASSERT_EQ(::listen(listener, 4), 0);
  socklen_t len = sizeof addr;
  ASSERT_EQ(::getsockname(listener, reinterpret_cast<sockaddr*>(&addr), &len), 0);
  const QString uri = QString("postgresql://nobody@127.0.0.1:%1/lab").arg(ntohs(addr.sin_port));

  nf::ui::ResultsPanel panel;
  panel.show();
  QSignalSpy opened(&panel, &nf::ui::ResultsPanel::labStoreOpened);
  QElapsedTimer clock;
  clock.start();
  panel.openLabStoreInBackground(uri);
  EXPECT_LT(clock.elapsed(), 2000);  // returned at once, not after the timeout
  EXPECT_TRUE(panel.isOpeningLabStore());
  EXPECT_FALSE(panel.sourceList()->isEnabled());
  EXPECT_TRUE(panel.actionText().startsWith("opening the lab store")) << panel.actionText().toStdString();
  bool timer_ran = false;
  QTimer::singleShot(100, [&] { timer_ran = true; });
  QTest::qWait(500);
  EXPECT_TRUE(timer_ran);  // the event loop runs while the worker waits for the server
  EXPECT_TRUE(panel.isOpeningLabStore());

  ASSERT_TRUE(opened.wait(30000));
  EXPECT_FALSE(opened.first().at(0).toBool());
  EXPECT_GE(clock.elapsed(), 9000) << "refused at once, not a server that never answers";
  EXPECT_FALSE(panel.isOpeningLabStore());
  EXPECT_TRUE(panel.sourceList()->isEnabled());
  EXPECT_EQ(panel.sourceList()->currentIndex(), 0);
  EXPECT_FALSE(panel.showsLabStore());
  EXPECT_FALSE(panel.lastError().isEmpty());
  ::close(listener);
}

}  // namespace

int main(int argc, char** argv) {
  nf::bench::setLabLink(nf::bench::postgresLabLink());  // as nfbench-gui's main() does
  if (std::getenv("QT_QPA_PLATFORM") == nullptr) setenv("QT_QPA_PLATFORM", "offscreen", 1);
  QTemporaryDir runtime_dir;  // silences Qt's XDG_RUNTIME_DIR warning
  if (std::getenv("XDG_RUNTIME_DIR") == nullptr) setenv("XDG_RUNTIME_DIR", runtime_dir.path().toUtf8().constData(), 1);
  QApplication app(argc, argv);
  QApplication::setOrganizationName("nfbench-test");
  QStandardPaths::setTestModeEnabled(true);
  QTemporaryDir settings_dir;  // QSettings of its own (the lab URI it remembers)
  QSettings::setPath(QSettings::NativeFormat, QSettings::UserScope, settings_dir.path());
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
