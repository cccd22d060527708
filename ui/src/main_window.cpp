#include "nf/ui/main_window.h"

#include <QAction>
#include <QApplication>
#include <QCloseEvent>
#include <QComboBox>
#include <QDir>
#include <QDockWidget>
#include <QElapsedTimer>
#include <QFileDialog>
#include <QFileInfo>
#include <QFutureWatcher>
#include <QKeyEvent>
#include <QLabel>
#include <QMenuBar>
#include <QMessageBox>
#include <QPushButton>
#include <QScreen>
#include <QSettings>
#include <QStatusBar>
#include <QTabWidget>
#include <QThread>
#include <QToolBar>
#include <QToolButton>
#include <QtConcurrent/QtConcurrent>

#include <utility>

#include "nf/bench/build_info.h"
#include "nf/bench/device_factory.h"
#include "nf/bench/operator_message.h"
#include "nf/bench/resumable_campaigns.h"
#include "nf/database/store.h"
#include "nf/ui/bench_worker.h"
#include "nf/ui/campaign_panel.h"
#include "nf/ui/event_log_panel.h"
#include "nf/ui/hardware_panel.h"
#include "nf/ui/live_panel.h"
#include "nf/ui/plots/allan_panel.h"
#include "nf/ui/plots/analysis_panel.h"
#include "nf/ui/plots/plot_widget.h"
#include "nf/ui/plots/results_panel.h"
#include "nf/ui/publish_dialog.h"
#include "nf/ui/unit_dialog.h"
#include "open_for_reading.h"

namespace nf::ui {

namespace {
constexpr int kMaxRecentDatabases = 8;
constexpr int kScreenshotWaitMs = 60000;

constexpr const char* kLastPlanKey = "campaign/last_plan";
constexpr const char* kLastDbKey = "database/last";
constexpr const char* kRecentDbKey = "database/recent";

// Installed on the QApplication, so it sees every key press before any widget, menu, popup or
// modal dialog does: a QAction shortcut does not fire while a popup holds the keyboard or a modal
// dialog blocks the window, and the e-stop must.
class EmergencyStopKeyFilter : public QObject {
 public:
  explicit EmergencyStopKeyFilter(MainWindow* window) : QObject(window), window_(window) {}

 protected:
  bool eventFilter(QObject* watched, QEvent* event) override {
    if (event->type() == QEvent::KeyPress || event->type() == QEvent::KeyRelease) {
      auto* key = static_cast<QKeyEvent*>(event);
      if (key->key() == MainWindow::kEmergencyStopKey) {
        if (event->type() == QEvent::KeyRelease) {
          if (!key->isAutoRepeat()) last_release_ms_ = key->timestamp();
          return true;
        }
        // One press, one stop. Qt flags an auto-repeat only when the X server's repeated release
        // and press reach it together; under CPU load they arrive apart and each looks like a
        // new press. A repeat's press carries its release's timestamp, a finger's never does.
        const bool repeat = key->isAutoRepeat() || (last_release_ms_ != 0 && key->timestamp() == last_release_ms_);
        if (!repeat) window_->emergencyStop();
        return true;
      }
    }
    return QObject::eventFilter(watched, event);
  }

 private:
  MainWindow* window_;
  unsigned long last_release_ms_ = 0;
};
}  // namespace

MainWindow::MainWindow(const MainWindowOptions& options, QWidget* parent) : QMainWindow(parent), options_(options) {
  setWindowTitle("nfbench — north-finding test bench");
  QSettings settings;

  worker_thread_ = new QThread(this);
  worker_thread_->setObjectName("campaign");
  worker_ = new BenchWorker;
  worker_->moveToThread(worker_thread_);
  connect(worker_thread_, &QThread::finished, worker_, &QObject::deleteLater);
  worker_thread_->start();

  hardware_ = new HardwarePanel(options.simulated);
  campaign_ = new CampaignPanel;
  campaign_->setForceSimulated(options.simulated);
  live_ = new LivePanel;
  live_->setWorker(worker_);

  tabs_ = new QTabWidget;
  tabs_->addTab(hardware_, "Hardware");
  tabs_->addTab(campaign_, "Campaign");
  tabs_->addTab(live_, "Live");
  results_ = new ResultsPanel;
  allan_ = new AllanPanel;
  analysis_ = new AnalysisPanel;
  // One database for the window: the campaign chosen on the Results tab is the Allan tab's too.
  connect(results_, &ResultsPanel::campaignShown, this,
          [this](long long id) { allan_->loadStoredCurves(db_path_, id); });
  tabs_->addTab(results_, "Results");
  tabs_->addTab(allan_, "Allan");
  tabs_->addTab(analysis_, "Analysis");
  // A panel's failure is shown where the action was taken, and logged here.
  connect(allan_, &AllanPanel::errorOccurred, this,
          [this](const QString& m) { event_log_->append("error", "Allan: " + m); });
  connect(allan_, &AllanPanel::noticeOccurred, this, [this](const QString& m) { event_log_->append("export", m); });
  connect(results_, &ResultsPanel::noticeOccurred, this, [this](const QString& m) { event_log_->append("export", m); });
  connect(analysis_, &AnalysisPanel::errorOccurred, this,
          [this](const QString& m) { event_log_->append("error", "Analysis: " + m); });
  connect(results_, &ResultsPanel::errorOccurred, this,
          [this](const QString& m) { event_log_->append("error", "Results: " + m); });
  analysis_->setMeasuredGyroProvider([this](bench::MeasuredGyroTerms& terms, QString& source, QString& why) {
    if (!allan_->measuredGyroTerms(terms, why)) {
      why = tr("Allan tab: %1").arg(why);
      return false;
    }
    source = tr("the Allan tab's fit of %1").arg(allan_->sourceText());
    return true;
  });
  setCentralWidget(tabs_);

  event_log_ = new EventLogPanel;
  event_dock_ = new QDockWidget("Event log", this);
  event_dock_->setObjectName("event_log_dock");
  event_dock_->setWidget(event_log_);
  // A day's trail is read here: the dock floats (onto a second screen, View > Float the event log)
  // and is resized by its splitter; closing it is not offered, the log must stay in reach. Docked
  // it has no title bar (the table's header names it), so the window's minimum height fits a
  // 1024 x 768 screen; floating, it has the ordinary one, to be moved and docked back.
  event_dock_->setFeatures(QDockWidget::DockWidgetMovable | QDockWidget::DockWidgetFloatable);
  event_dock_->setTitleBarWidget(new QWidget);
  connect(event_dock_, &QDockWidget::topLevelChanged, this, [this](bool floating) {
    QWidget* old = event_dock_->titleBarWidget();
    event_dock_->setTitleBarWidget(floating ? nullptr : new QWidget);
    if (old != nullptr) old->deleteLater();
  });
  addDockWidget(Qt::BottomDockWidgetArea, event_dock_);
  resizeDocks({event_dock_}, {160}, Qt::Vertical);

  estop_key_filter_ = new EmergencyStopKeyFilter(this);
  qApp->installEventFilter(estop_key_filter_);

  db_label_ = new QLabel;
  statusBar()->addPermanentWidget(db_label_);
  buildActions();

  QString db = options.db_path;
  bool user_data_db = false;
  if (db.isEmpty()) {
    // The operator's database survives a relaunch; a file gone since falls back to the default.
    const QString last = settings.value(kLastDbKey).toString();
    if (!last.isEmpty() && QFileInfo(last).isFile()) {
      db = last;
    } else if (!options.default_db_dir.isEmpty()) {
      // Started from the desktop menu, the working directory is the home directory or /: the
      // user's data directory keeps the database out of both, and the log says where it is.
      QDir().mkpath(options.default_db_dir);
      db = QDir(options.default_db_dir).absoluteFilePath("nfbench.db");
      user_data_db = true;
    } else {
      db = QDir::current().absoluteFilePath("nfbench.db");
    }
  }
  setDatabasePath(db);
  if (user_data_db)
    notify("info", "Database " + db_path_ + " (in your data directory; File > Open database for another)");
  QString plan_path = options.campaign_path;
  if (plan_path.isEmpty()) plan_path = settings.value(kLastPlanKey).toString();
  if (!plan_path.isEmpty()) {
    QString error;
    if (!campaign_->loadPlanFile(plan_path, &error)) notify("error", "Cannot load plan: " + error);
  }

  connect(campaign_, &CampaignPanel::startRequested, this, [this] { startCampaign(); });
  connect(campaign_, &CampaignPanel::pauseRequested, this, [this](bool paused) {
    paused_ = paused;
    worker_->setPaused(paused);
    campaign_->setPausedState(paused);
    pause_action_->setText(paused ? "Resume" : "Pause");
    event_log_->append(paused ? "pause" : "resume",
                       paused ? "pause requested: the campaign holds before the next trial" : "resume requested");
  });
  connect(campaign_, &CampaignPanel::abortRequested, this, [this] {
    // A misclick must not cost a 12-minute trial: Abort asks, and Cancel is the default.
    QMessageBox box(QMessageBox::Question, "Abort the campaign?",
                    "Abort now? The table stops and the running trial is marked aborted; the campaign stays in "
                    "the database and Start continues it later.",
                    QMessageBox::Yes | QMessageBox::Cancel, this);
    box.setDefaultButton(QMessageBox::Cancel);
    box.button(QMessageBox::Yes)->setText("Abort");
    if (box.exec() != QMessageBox::Yes || !campaign_->isRunning()) return;
    logOperatorAction("abort requested: the table stops and the running trial is marked aborted");
    worker_->requestAbort();
  });
  connect(campaign_, &CampaignPanel::runControlsChanged, this, &MainWindow::syncRunActions);
  connect(campaign_, &CampaignPanel::pauseStateChanged, live_, &LivePanel::showPauseState);

  connect(hardware_, &HardwarePanel::operatorAction, this,
          [this](const QString& action) { logOperatorAction(action); });
  connect(campaign_, &CampaignPanel::planChanged, this, &MainWindow::refreshResumable);
  connect(campaign_, &CampaignPanel::planChanged, this, &MainWindow::offerPlanToAnalysis);
  // The Hardware tab's simulated devices rehearse the plan's lab: its latency, its IMU's clock.
  const auto rehearse_plans_lab = [this] {
    if (const std::optional<bench::CampaignPlan>& plan = campaign_->plan()) {
      hardware_->setSimulatedTiming(bench::simulatedTiming(plan->devices.simulation.timing));
    }
  };
  connect(campaign_, &CampaignPanel::planChanged, this, rehearse_plans_lab);
  rehearse_plans_lab();  // the plan loaded above, before this connection
  connect(campaign_->resumeChoice(), qOverload<int>(&QComboBox::activated), this, [this] { showResumeQueue(); });
  connect(hardware_, &HardwarePanel::eventLogged, this,
          [this](const QString& kind, const QString& message) { event_log_->append(kind, message); });
  connect(worker_, &BenchWorker::eventStored, event_log_, &EventLogPanel::appendStored);
  connect(campaign_, &CampaignPanel::planPathChanged, this,
          [](const QString& path) { QSettings().setValue(kLastPlanKey, QFileInfo(path).absoluteFilePath()); });

  connect(worker_, &BenchWorker::started, campaign_, [this](qint64) { campaign_->onStarted(); });
  connect(worker_, &BenchWorker::progress, campaign_, &CampaignPanel::onProgress);
  connect(worker_, &BenchWorker::progress, live_, &LivePanel::showProgress);
  // The queue's columns show the unit the Live tab shows (several units).
  connect(live_, &LivePanel::unitPicked, campaign_->queue(), &TrialQueueModel::setShownUnit);
  connect(worker_, &BenchWorker::progress, hardware_, &HardwarePanel::showCampaignDevices);
  connect(worker_, &BenchWorker::trialDone, campaign_, &CampaignPanel::onTrialDone);
  connect(worker_, &BenchWorker::trialDone, hardware_, [this](const TrialDoneInfo& info) {
    hardware_->showImuIntegrity(info.integrity, QString("campaign trial %1").arg(info.index + 1));
  });
  connect(worker_, &BenchWorker::logLine, campaign_, &CampaignPanel::onLog);
  connect(worker_, &BenchWorker::logLine, this, [this](const QString& line) { statusBar()->showMessage(line, 10000); });
  connect(worker_, &BenchWorker::finished, this, &MainWindow::onFinished);
  connect(worker_, &BenchWorker::failed, this, [this](const bench::StopCause& cause) {
    storeOperatorEvents(std::exchange(held_events_, {}), false);
    const QString message = QString::fromStdString(cause.detail);
    campaign_->onFailed(cause);
    syncRunActions();
    refreshResumable();
    hardware_->setCampaignRunning(false);
    notify("error", "Run refused: " + message, 15000);
    emit campaignEnded(false);
  });
  syncRunActions();
  // The plan and the database are both known now: what Start would continue is shown at once,
  // and the Analysis tab starts from the loaded plan's parameters.
  refreshResumable();
  offerPlanToAnalysis();
}

MainWindow::~MainWindow() {
  qApp->removeEventFilter(estop_key_filter_);
  worker_estops_.waitForFinished();
  // A campaign still running is aborted (its table stopped, the trial marked aborted) before the
  // thread ends, so the database is left resumable.
  worker_->requestAbort();
  // The worker is deleted when its thread ends; the Live tab's drain timer outlives this body.
  live_->setWorker(nullptr);
  worker_thread_->quit();
  worker_thread_->wait();
  // The run's writer is closed: what the operator did meanwhile (the quit itself, a signal) goes in.
  operator_writes_.waitForFinished();
  storeOperatorEvents(std::exchange(held_events_, {}), true);
}

void MainWindow::buildActions() {
  QMenu* file = menuBar()->addMenu("&File");
  // The reason a disabled action is disabled is its tooltip (a campaign runs).
  file->setToolTipsVisible(true);
  QAction* open_plan = file->addAction("Open plan...");
  open_plan->setShortcut(QKeySequence::Open);
  connect(open_plan, &QAction::triggered, this, [this] {
    const QString path = QFileDialog::getOpenFileName(this, "Open campaign plan", {}, "Campaign plans (*.json)");
    QString error;
    if (!path.isEmpty() && !campaign_->loadPlanFile(path, &error)) notify("error", "Cannot load plan: " + error);
  });
  QAction* save = file->addAction("Save plan");
  save->setShortcut(QKeySequence::Save);
  connect(save, &QAction::triggered, this, [this] { savePlan(); });
  QAction* save_plan = file->addAction("Save plan as...");
  save_plan->setShortcut(QKeySequence::SaveAs);
  connect(save_plan, &QAction::triggered, this, [this] {
    const QString path = QFileDialog::getSaveFileName(this, "Save campaign plan", {}, "Campaign plans (*.json)");
    QString error;
    if (path.isEmpty()) return;
    if (campaign_->savePlanFile(path, &error)) {
      notify("info", "Plan saved to " + QFileInfo(path).absoluteFilePath());
    } else {
      notify("error", "Cannot save the plan: " + error);
    }
  });
  file->addSeparator();
  QAction* open_db = file->addAction("Open database...");
  connect(open_db, &QAction::triggered, this, [this] {
    const QString path = QFileDialog::getOpenFileName(this, "Open an nfbench database", QFileInfo(db_path_).path(),
                                                      "nfbench databases (*.db);;All files (*)");
    if (!path.isEmpty()) openDatabase(path);
  });
  QAction* new_db = file->addAction("New database...");
  connect(new_db, &QAction::triggered, this, [this] {
    const QString path = QFileDialog::getSaveFileName(this, "New database (created by the next campaign)",
                                                      QFileInfo(db_path_).path(), "nfbench databases (*.db)");
    if (path.isEmpty()) return;
    if (QFileInfo::exists(path)) {
      notify("error", path + ": exists already; File > Open database opens it");
      return;
    }
    setDatabasePath(path);
    notify("info", "New database " + db_path_ + ": the next campaign creates it");
  });
  recent_menu_ = file->addMenu("Recent databases");
  QAction* save_copy = file->addAction("Save a copy of the database...");
  save_copy->setObjectName("save_copy_action");
  save_copy->setToolTip("One self-contained file to back up or send (safe while a campaign runs)");
  connect(save_copy, &QAction::triggered, this, [this] {
    const QFileInfo db(db_path_);
    const QString path = QFileDialog::getSaveFileName(
        this, "Save a copy of the database", db.dir().filePath(db.completeBaseName() + "-copy.db"),
        "nfbench databases (*.db)", nullptr, QFileDialog::DontConfirmOverwrite);
    if (!path.isEmpty()) saveDatabaseCopy(path);
  });
  QAction* publish = file->addAction("Publish to lab store...");
  publish->setObjectName("publish_action");
  connect(publish, &QAction::triggered, this, [this] {
    auto* dialog = new PublishDialog(db_path_, this);
    dialog->setAttribute(Qt::WA_DeleteOnClose);
    // Not stored in the database: a publish belongs to no campaign (docs/desktop-app.md "Event log").
    connect(dialog, &PublishDialog::publishEnded, this,
            [this](bool ok, const QString& line) { event_log_->append(ok ? "publish" : "error", line); });
    dialog->show();
  });
  file->addSeparator();
  QAction* quit = file->addAction("Quit");
  quit->setShortcut(QKeySequence::Quit);
  connect(quit, &QAction::triggered, this, &QWidget::close);
  campaign_bound_actions_ = {open_plan, open_db, new_db, recent_menu_->menuAction()};
  open_plan->setObjectName("open_plan_action");
  open_db->setObjectName("open_db_action");
  new_db->setObjectName("new_db_action");
  recent_menu_->menuAction()->setObjectName("recent_db_menu");

  QMenu* run = menuBar()->addMenu("&Campaign");
  start_action_ = run->addAction("Start");
  start_action_->setShortcut(QKeySequence("Ctrl+R"));
  connect(start_action_, &QAction::triggered, this, &MainWindow::startCampaign);
  pause_action_ = run->addAction("Pause");
  pause_action_->setShortcut(QKeySequence("Ctrl+P"));
  connect(pause_action_, &QAction::triggered, campaign_->pauseButton(), &QPushButton::click);
  abort_action_ = run->addAction("Abort");
  abort_action_->setShortcut(QKeySequence("Ctrl+."));
  connect(abort_action_, &QAction::triggered, campaign_->abortButton(), &QPushButton::click);

  QMenu* view = menuBar()->addMenu("&View");
  QAction* float_log = view->addAction("Float the event log");
  float_log->setObjectName("float_log_action");
  float_log->setCheckable(true);
  float_log->setShortcut(QKeySequence("Ctrl+Shift+L"));
  connect(float_log, &QAction::toggled, event_dock_, &QDockWidget::setFloating);
  connect(event_dock_, &QDockWidget::topLevelChanged, float_log, &QAction::setChecked);

  QMenu* help = menuBar()->addMenu("&Help");
  connect(help->addAction("Keyboard shortcuts"), &QAction::triggered, this,
          [this] { QMessageBox::information(this, "Keyboard shortcuts", shortcutsText()); });
  connect(help->addAction("About nfbench"), &QAction::triggered, this, [this] {
    QMessageBox::about(
        this, "About nfbench",
        QString("<b>nfbench</b> %1<br>North-finding test bench: campaigns of north-finding trials on a "
                "turntable, stored in SQLite, reported as RMS heading error per algorithm and "
                "azimuth.<br><br>The manual is in %2: README.md, docs/desktop-app.md for this window, "
                "docs/campaign-plan.md for the plan's fields; the example plans are in %3.")
            .arg(options_.version.isEmpty() ? QString::fromUtf8(bench::version().data(), int(bench::version().size()))
                                            : options_.version,
                 QString::fromUtf8(bench::docRoot().data(), int(bench::docRoot().size())),
                 QString::fromUtf8(bench::examplesDir().data(), int(bench::examplesDir().size()))));
  });

  QToolBar* bar = addToolBar("Emergency stop");
  bar->setMovable(false);
  bar->setObjectName("estop_toolbar");
  // No QAction shortcut: F12 is caught by EmergencyStopKeyFilter, which also works while a popup
  // or a modal dialog is open; a shortcut as well would fire the stop twice.
  estop_action_ = new QAction("EMERGENCY STOP  (F12)", this);
  estop_action_->setToolTip("Stop the turntable now (hardware panel and running campaign); F12 from anywhere");
  connect(estop_action_, &QAction::triggered, this, &MainWindow::emergencyStop);
  bar->addAction(estop_action_);
  if (auto* button = qobject_cast<QToolButton*>(bar->widgetForAction(estop_action_))) {
    button->setObjectName("estop_button");
    button->setStyleSheet(
        "QToolButton { background: #c00000; color: white; font-weight: bold; font-size: 14pt;"
        " padding: 6px 24px; border-radius: 4px; } QToolButton:pressed { background: #800000; }");
  }
  bar->addSeparator();
  bar->addAction(start_action_);
  bar->addAction(pause_action_);
  bar->addAction(abort_action_);
  syncRunActions();
}

QString MainWindow::shortcutsText() {
  return "F12\tEMERGENCY STOP, from every tab, menu and dialog (Esc is not a stop key)\n"
         "Ctrl+R\tStart (or resume) the campaign\n"
         "Ctrl+P\tPause / resume before the next trial\n"
         "Ctrl+.\tAbort the campaign (the table stops, the trial is marked aborted)\n"
         "Ctrl+O\tOpen a plan\n"
         "Ctrl+S\tSave the plan (Ctrl+Shift+S: save as)\n"
         "Ctrl+Shift+L\tFloat the event log (again: dock it back)\n"
         "Ctrl+Q\tQuit (asks during a run and with unsaved plan edits)";
}

bool MainWindow::openDatabase(const QString& path) {
  try {
    openForReading(path);
  } catch (const std::exception& e) {
    notify("error", QString("Cannot open %1: %2").arg(path, e.what()));
    return false;
  }
  setDatabasePath(path);
  notify("info", "Database " + db_path_);
  return true;
}

bool MainWindow::savePlan() {
  QString path = campaign_->planPath();
  if (path.isEmpty()) path = QFileDialog::getSaveFileName(this, "Save campaign plan", {}, "Campaign plans (*.json)");
  if (path.isEmpty()) return false;
  QString error;
  if (!campaign_->savePlanFile(path, &error)) {
    notify("error", "Cannot save the plan: " + error);
    return false;
  }
  notify("info", "Plan saved to " + QFileInfo(path).absoluteFilePath());
  return true;
}

void MainWindow::syncRunActions() {
  start_action_->setEnabled(campaign_->startButton()->isEnabled());
  pause_action_->setEnabled(campaign_->pauseButton()->isEnabled());
  abort_action_->setEnabled(campaign_->abortButton()->isEnabled());
  // What the window shows is the running campaign's plan and database: swapping either mid-run
  // would show another plan, or another database's history mixed with this run's lines.
  const bool running = campaign_->isRunning();
  for (QAction* a : campaign_bound_actions_) {
    a->setEnabled(!running);
    a->setToolTip(running ? QString("Not while a campaign runs: it would change what the window shows about the "
                                    "running campaign (abort or let it finish first)")
                          : QString());
  }
}

void MainWindow::notify(const QString& kind, const QString& message, int timeout_ms) {
  statusBar()->showMessage(message, timeout_ms);
  event_log_->append(kind, message);
}

void MainWindow::closeEvent(QCloseEvent* event) {
  if (campaign_->isRunning()) {
    QMessageBox box(QMessageBox::Question, "Quit during a campaign?",
                    "A campaign is running. Quit now?\n\nThe running trial is aborted and the table stopped; "
                    "the campaign stays in the database and Start (or nfbench run --resume) continues it.",
                    QMessageBox::Yes | QMessageBox::Cancel, this);
    box.setDefaultButton(QMessageBox::Cancel);
    // The run may end while the operator reads: the question must not go on saying it runs.
    const QMetaObject::Connection ended = connect(this, &MainWindow::campaignEnded, &box, [&box] {
      box.setText("The campaign has ended meanwhile (see the event log). Quit now?");
    });
    const int answer = box.exec();
    disconnect(ended);
    if (answer != QMessageBox::Yes) {
      event->ignore();
      return;
    }
    // An operator's action like the others: the campaign's stored trail says who quit, and when.
    if (campaign_->isRunning()) logOperatorAction("quit during the run: the running trial is aborted", "abort");
    statusBar()->showMessage("Stopping the campaign before quitting...");
    // The destructor waits for the worker, which stops the table and marks the trial aborted.
    worker_->requestAbort();
    saveGeometryForScreen();
  } else if (campaign_->isModified()) {
    const auto answer = QMessageBox::question(
        this, "Unsaved plan edits", "The campaign plan has edits that are not saved. Save them first?",
        QMessageBox::Save | QMessageBox::Discard | QMessageBox::Cancel, QMessageBox::Save);
    if (answer == QMessageBox::Cancel) {
      event->ignore();
      return;
    }
    if (answer == QMessageBox::Save && !savePlan()) {
      event->ignore();
      return;
    }
  }
  saveGeometryForScreen();
  event->accept();
}

void MainWindow::showStoredCampaign(long long campaign_id) {
  if (!QFileInfo::exists(db_path_)) return;
  // The Allan tab follows through ResultsPanel::campaignShown.
  if (results_->setDatabase(db_path_) && campaign_id > 0) results_->showCampaign(campaign_id);
}

void MainWindow::showStoredEvents() {
  if (!QFileInfo::exists(db_path_)) return;
  try {
    const db::Store store = openForReading(db_path_);
    if (const auto id = store.latestCampaignId()) event_log_->showStored(store.events(*id));
  } catch (const std::exception& e) {
    notify("error", QString("Cannot read the event history of %1: %2").arg(db_path_, e.what()));
  }
}

void MainWindow::setDatabasePath(const QString& path) {
  db_path_ = QFileInfo(path).absoluteFilePath();
  hardware_->setDatabasePath(db_path_);  // the table's lock, at the next connect
  db_label_->setText("Database: " + db_path_);
  QSettings settings;
  settings.setValue(kLastDbKey, db_path_);
  QStringList recent = settings.value(kRecentDbKey).toStringList();
  recent.removeAll(db_path_);
  recent.prepend(db_path_);
  while (recent.size() > kMaxRecentDatabases) recent.removeLast();
  settings.setValue(kRecentDbKey, recent);
  updateRecentMenu();
  showStoredCampaign(0);
  showStoredEvents();
  refreshResumable();
}

void MainWindow::updateRecentMenu() {
  recent_menu_->clear();
  for (const QString& path : QSettings().value(kRecentDbKey).toStringList()) {
    QAction* a = recent_menu_->addAction(path);
    connect(a, &QAction::triggered, this, [this, path] { setDatabasePath(path); });
  }
}

void MainWindow::saveDatabaseCopy(const QString& path) {
  const QString from = db_path_;
  const std::string to = path.toStdString();
  auto* watcher = new QFutureWatcher<QString>(this);
  connect(watcher, &QFutureWatcher<QString>::finished, this, [this, watcher, path] {
    const QString error = watcher->result();
    watcher->deleteLater();
    const bool ok = error.isEmpty();
    const QString line = ok ? QString("Database copied to %1 (one file, complete as of the copy)").arg(path)
                            : QString("Cannot copy the database: %1").arg(error);
    notify(ok ? "info" : "error", line);
    emit copyEnded(ok, line);
  });
  watcher->setFuture(QtConcurrent::run([from, to]() -> QString {
    try {
      openForReading(from).backupTo(to);
      return {};
    } catch (const std::exception& e) {
      return QString::fromUtf8(e.what());
    }
  }));
}

void MainWindow::emergencyStop() {
  // The stops first: nothing, not even writing down who pressed it, goes before them.
  hardware_->emergencyStop();
  // Off the GUI thread: the worker's e-stop takes a lock the worker holds while it swaps tables.
  BenchWorker* w = worker_;
  worker_estops_.addFuture(QtConcurrent::run([w] { w->emergencyStop(); }));
  statusBar()->showMessage("EMERGENCY STOP sent", 15000);
  logOperatorAction("EMERGENCY STOP", "estop");
}

void MainWindow::logOperatorAction(const QString& action, const QString& kind) {
  QString who = operator_name_;
  if (who.isEmpty()) who = UnitUnderTestDialog::initialValues({}).operator_name;
  if (who.isEmpty()) who = "an operator who gave no name";
  logBenchAction(QString("%1 (by %2)").arg(action, who), kind);
}

void MainWindow::logBenchAction(const QString& line, const QString& kind) {
  event_log_->append(kind, line);
  // Stored with the campaign the table serves (the running one, else the latest): the events
  // table belongs to campaigns, and an auditor reads a campaign's trail.
  HeldEvent e;
  e.campaign_id = campaign_->isRunning() ? running_campaign_id_ : 0;
  e.time_utc = db::nowUtc();
  e.kind = kind.toStdString();
  e.message = line.toStdString();
  if (campaign_->isRunning()) {
    held_events_.push_back(std::move(e));
    return;
  }
  storeOperatorEvents({std::move(e)}, false);
}

void MainWindow::storeOperatorEvents(std::vector<HeldEvent> events, bool wait) {
  if (events.empty() || !QFileInfo(db_path_).isFile()) return;
  const std::string path = db_path_.toStdString();
  auto store = [path, events = std::move(events)]() -> QString {
    try {
      db::OpenMode mode;
      mode.create_if_missing = false;
      db::Store store = db::Store::open(path, mode);
      for (const HeldEvent& h : events) {
        const std::optional<db::RowId> id = h.campaign_id > 0 ? h.campaign_id : store.latestCampaignId();
        if (id) store.addEvent(*id, std::nullopt, db::EventRecord(h.time_utc, h.kind, h.message));
      }
      return {};
    } catch (const std::exception& ex) {
      return QString::fromStdString(path) + ": " + QString::fromUtf8(ex.what());
    }
  };
  if (wait) {
    // The window is closing: no event loop is left to hear of the write.
    const QString error = store();
    if (!error.isEmpty()) qWarning("nfbench-gui: the operator's actions are not stored: %s", qPrintable(error));
    return;
  }
  // Off the GUI thread: the window (its F12 above all) never waits on the database.
  auto* watcher = new QFutureWatcher<QString>(this);
  connect(watcher, &QFutureWatcher<QString>::finished, this, [this, watcher] {
    const QString error = watcher->result();
    watcher->deleteLater();
    if (!error.isEmpty()) event_log_->append("error", "The operator's action is not stored: " + error);
    emit operatorActionStored(error.isEmpty());
  });
  const QFuture<QString> write = QtConcurrent::run(store);
  watcher->setFuture(write);
  operator_writes_.addFuture(write);
}

namespace {
QString geometryKey(const QScreen* screen) {
  const QRect a = screen != nullptr ? screen->availableGeometry() : QRect();
  return QString("window/geometry/%1-%2x%3")
      .arg(screen != nullptr ? screen->name() : QString())
      .arg(a.width())
      .arg(a.height());
}
}  // namespace

QSize MainWindow::firstSize(const QSize& available, const QSize& minimum) {
  // The frame and the desktop's panels take their share of the available area; below the window's
  // minimum nothing helps, and the minimum wins.
  const QSize room(available.width() - 16, available.height() - 40);
  return QSize(1280, 800).boundedTo(room).expandedTo(minimum);
}

void MainWindow::fitToScreen() {
  const QScreen* screen = this->screen() != nullptr ? this->screen() : QGuiApplication::primaryScreen();
  const QByteArray saved = QSettings().value(geometryKey(screen)).toByteArray();
  if (!saved.isEmpty() && restoreGeometry(saved)) return;
  if (screen == nullptr) {
    resize(1280, 800);
    return;
  }
  const QRect area = screen->availableGeometry();
  resize(firstSize(area.size(), minimumSizeHint()));
  move(area.center() - QPoint(width() / 2, height() / 2));
}

void MainWindow::saveGeometryForScreen() {
  QSettings().setValue(geometryKey(screen()), saveGeometry());
}

QStringList MainWindow::saveScreenshots(const QString& dir) {
  QDir().mkpath(dir);
  // The analysis tab's covariance run (a few seconds on its worker) belongs in its screenshot.
  QElapsedTimer waited;
  waited.start();
  while (analysis_->busy() && waited.elapsed() < kScreenshotWaitMs) {
    QApplication::processEvents(QEventLoop::AllEvents, 50);
    QThread::msleep(20);
  }
  QStringList written;
  const int current = tabs_->currentIndex();
  for (int i = 0; i < tabs_->count(); ++i) {
    tabs_->setCurrentIndex(i);
    QApplication::processEvents();
    for (PlotWidget* plot : tabs_->widget(i)->findChildren<PlotWidget*>()) plot->replotNow();
    QApplication::processEvents();
    const QString name = QString("%1-%2.png").arg(i + 1).arg(tabs_->tabText(i).toLower());
    const QString path = QDir(dir).filePath(name);
    if (grab().save(path)) written << path;
  }
  tabs_->setCurrentIndex(current);
  return written;
}

}  // namespace nf::ui
