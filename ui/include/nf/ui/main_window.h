#pragma once
// The desktop app's window: composes the panels as tabs and wires them to the campaign worker and
// to each other; it holds no bench logic of its own. The emergency stop sits in the toolbar (red)
// and on F12, caught by an application-wide event filter so it works from every tab, menu, popup
// and dialog; Esc is not used (docs/desktop-app.md "Emergency stop": Esc is the key people press
// to close a drop-down or cancel a dialog). It reaches both the hardware panel's table and a
// running campaign's table.
#include <QFutureSynchronizer>
#include <QMainWindow>
#include <QString>
#include <QStringList>

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "nf/bench/campaign_plan.h"
#include "nf/bench/campaign_report.h"
#include "nf/bench/resumable_campaigns.h"
#include "nf/bench/stop_cause.h"

class QAction;
class QCloseEvent;
class QDockWidget;
class QLabel;
class QMenu;
class QTabWidget;
class QThread;

namespace nf::ui {

class AllanPanel;
class AnalysisPanel;
class BenchWorker;
struct CampaignJob;
class CampaignPanel;
class EventLogPanel;
class ResultsPanel;
class HardwarePanel;
class LivePanel;

struct MainWindowOptions {
  bool simulated = false;  ///< --sim: simulated devices for campaigns and the hardware panel
  /// empty: the last database this bench used, if it still exists, else nfbench.db in the
  /// working directory (File > Recent databases has the others)
  QString db_path;
  /// where the default nfbench.db is when db_path is empty and no last database exists; empty:
  /// the working directory (--user-data: the user's XDG data directory, created if missing)
  QString default_db_dir;
  QString version;        ///< shown by Help > About (the build's git describe)
  QString campaign_path;  ///< empty: the last plan (QSettings), if any
  /// When Start asks for the unit under test: before runs on real devices (the lab), always
  /// (--ask-unit, training), or never (tests of other things).
  enum class UnitPrompt { kRealRuns, kAlways, kNever };
  UnitPrompt unit_prompt = UnitPrompt::kRealRuns;
};

class MainWindow : public QMainWindow {
  Q_OBJECT

 public:
  explicit MainWindow(const MainWindowOptions& options, QWidget* parent = nullptr);
  ~MainWindow() override;

  HardwarePanel* hardwarePanel() const { return hardware_; }
  CampaignPanel* campaignPanel() const { return campaign_; }
  LivePanel* livePanel() const { return live_; }
  ResultsPanel* resultsPanel() const { return results_; }
  AllanPanel* allanPanel() const { return allan_; }
  AnalysisPanel* analysisPanel() const { return analysis_; }
  EventLogPanel* eventLog() const { return event_log_; }
  QTabWidget* tabs() const { return tabs_; }
  QAction* estopAction() const { return estop_action_; }
  QAction* startAction() const { return start_action_; }
  QAction* pauseAction() const { return pause_action_; }
  QAction* abortAction() const { return abort_action_; }
  /// The key that fires the emergency stop from anywhere in the application.
  static constexpr int kEmergencyStopKey = Qt::Key_F12;
  QString databasePath() const { return db_path_; }
  void setDatabasePath(const QString& path);
  /// File > Open database: an existing nfbench database only; false with the reason in the
  /// status bar and the event log (a file that is not one is never written to).
  bool openDatabase(const QString& path);
  /// File > Save plan (Ctrl+S): to the plan's file, or asks for one; false when not saved.
  bool savePlan();
  /// Help > Keyboard shortcuts: the text the dialog shows.
  static QString shortcutsText();
  /// The last campaign report (after a run ends), or nullptr.
  std::shared_ptr<const bench::StoredReport> lastReport() const { return last_report_; }
  /// Saves a PNG of every tab to `dir` as <n>-<tab>.png; returns the files written.
  QStringList saveScreenshots(const QString& dir);
  /// The actions that would change what the window shows about a running campaign (open a plan,
  /// open or create a database, the recent databases): disabled while it runs.
  QList<QAction*> campaignBoundActions() const { return campaign_bound_actions_; }
  QDockWidget* eventDock() const { return event_dock_; }
  /// The first size: the last one used on this screen, else 1280 x 800 shrunk to fit the screen's
  /// available area (a 1024 x 768 screen keeps every control on screen).
  void fitToScreen();
  /// The first size on a screen of `available` size for a window of `minimum` size.
  static QSize firstSize(const QSize& available, const QSize& minimum);
  /// SIGTERM, SIGHUP or SIGINT to the app (a logout, a shutdown): as the CLI does, the table is
  /// stopped, the running trial marked aborted and the campaign left resumable; then the app quits
  /// without asking. The trial's stored cause names the signal (bench::abortCause).
  void shutDownForSignal(int signal_number);
  /// File > Save a copy of the database: one self-contained file (no -wal beside it) through
  /// SQLite's backup API, safe while a campaign writes; never over an existing file. Runs off the
  /// GUI thread; copyEnded says how it went (also in the event log).
  void saveDatabaseCopy(const QString& path);
  /// Looks up the database's unfinished campaigns of the editor's plan for the Campaign tab.
  void refreshResumable();
  /// The Analysis tab's form starts from the loaded plan's parameters (unless the operator edited it).
  void offerPlanToAnalysis();
  /// The queue shows the trials of the campaign Start would continue (or the plan's, for a new one).
  void showResumeQueue();
  /// The directory resolving the plan's relative names: its file's (bench::planDirOf), "." for a
  /// plan never saved.
  std::string planDir() const;

 public slots:
  void startCampaign();
  void emergencyStop();

 signals:
  /// A campaign run ended (completed, stopped, or refused).
  void campaignEnded(bool completed);
  void copyEnded(bool ok, const QString& message);
  /// An operator's action reached the database (false: the event log says why not).
  void operatorActionStored(bool ok);

 protected:
  /// Asks before quitting during a run (the trial is then aborted and the table stopped; the
  /// campaign stays resumable) and before dropping unsaved plan edits.
  void closeEvent(QCloseEvent* event) override;

 private:
  /// A message for the operator: the status bar and a line in the event log.
  void notify(const QString& kind, const QString& message, int timeout_ms = 10000);
  void syncRunActions();
  void buildActions();
  void updateRecentMenu();
  /// Shows the database's campaign (<= 0: the latest) in the results and Allan tabs.
  void showStoredCampaign(long long campaign_id);
  /// The event history of the database's latest campaign into the event log.
  void showStoredEvents();
  /// An operator's action on the devices: the event log and the database (the running campaign's
  /// events, else the latest campaign's), with the operator's name.
  /// `alarm`: an e-stop, logged as kind `estop` (red); otherwise kind `operator`.
  // Shown, and stored with the campaign the table serves, with the operator's name; `kind` is the
  // stored event's ("operator", "estop", "abort").
  void logOperatorAction(const QString& action, const QString& kind = "operator");
  /// What the program did on its own (a signal's stop), stored in the trail as the operator's
  /// actions are, but without "(by …)": nobody at the bench asked for it.
  void logBenchAction(const QString& line, const QString& kind);
  void saveGeometryForScreen();
  void onFinished(qint64 campaign_id, bool completed, const bench::StopCause& stop,
                  const std::shared_ptr<const bench::StoredReport>& report);
  /// Several units: the unit dialog asks every unit's serial; they go into the job's plan (or the
  /// resumed campaign keeps its own). False: cancelled or refused (said in the event log).
  bool askUnits(CampaignJob& job, std::optional<bench::ResumableCampaign>& resume, QString& session_operator);

  MainWindowOptions options_;
  QString db_path_;
  QThread* worker_thread_ = nullptr;
  BenchWorker* worker_ = nullptr;
  // The e-stops sent to the worker off the GUI thread: waited for before the worker goes, which
  // they use.
  QFutureSynchronizer<void> worker_estops_;
  // The operator's actions being stored: the destructor waits for them.
  QFutureSynchronizer<QString> operator_writes_;
  // The operator's actions during a run (an e-stop, an abort, a quit, a signal), stored once the
  // run has let the database go: a trial's writer holds the write lock for seconds, and a second
  // writer gave up after its busy timeout, so the e-stop's "by whom" was lost. Each keeps its time.
  struct HeldEvent {
    qint64 campaign_id = 0;  ///< 0: the database's latest campaign when stored
    std::string time_utc, kind, message;
  };
  std::vector<HeldEvent> held_events_;
  void storeOperatorEvents(std::vector<HeldEvent> events, bool wait);
  QTabWidget* tabs_ = nullptr;
  HardwarePanel* hardware_ = nullptr;
  CampaignPanel* campaign_ = nullptr;
  LivePanel* live_ = nullptr;
  ResultsPanel* results_ = nullptr;
  AllanPanel* allan_ = nullptr;
  AnalysisPanel* analysis_ = nullptr;
  EventLogPanel* event_log_ = nullptr;
  QDockWidget* event_dock_ = nullptr;
  QObject* estop_key_filter_ = nullptr;
  QLabel* db_label_ = nullptr;
  QMenu* recent_menu_ = nullptr;
  QAction* estop_action_ = nullptr;
  QAction* start_action_ = nullptr;
  QAction* pause_action_ = nullptr;
  QAction* abort_action_ = nullptr;
  bool paused_ = false;
  qint64 running_campaign_id_ = 0;
  QString operator_name_;  // who started the running or last campaign
  QList<QAction*> campaign_bound_actions_;
  std::shared_ptr<const bench::StoredReport> last_report_;
};

}  // namespace nf::ui
