#pragma once
// The campaign editor and run control: the plan's fields with units, validated on every edit by
// campaignPlanFromJson (the offending field turns red and the ConfigError line is shown; Start is
// disabled while the plan is invalid), load/save JSON, Start/Pause/Resume/Abort, progress with ETA
// and the trial queue with each trial's status updated live.
#include <QAbstractTableModel>
#include <QElapsedTimer>
#include <QString>
#include <QStringList>
#include <QStyledItemDelegate>
#include <QWidget>

#include <map>
#include <memory>
#include <optional>
#include <vector>

#include <nlohmann/json.hpp>

#include "nf/bench/campaign_plan.h"
#include "nf/bench/campaign_report.h"
#include "nf/bench/plan_fields.h"
#include "nf/bench/resumable_campaigns.h"
#include "nf/bench/stop_cause.h"
#include "nf/ui/bench_worker.h"

class QCheckBox;
class QComboBox;
class QDoubleSpinBox;
class QFormLayout;
class QGroupBox;
class QLabel;
class QLineEdit;
class QProgressBar;
class QPushButton;
class QSpinBox;
class QTableView;

namespace nf::ui {

class DetailMessage;

/// The plan's trials in run order and what became of each. With several units every unit has its
/// own outcome of each trial: the Units column shows each unit's state, and the other columns show
/// the unit picked on the Live tab (setShownUnit).
class TrialQueueModel : public QAbstractTableModel {
  Q_OBJECT

 public:
  enum Column {
    kIndex,
    kAzimuth,
    kAlgorithm,
    kRepeat,
    kStatus,
    kError,
    kSigma,
    kVerdict,
    kAttempt,
    kUnits,
    kDetail,
    kColumns
  };
  using UnitState = bench::UnitProgress::State;
  /// The Units column: each unit's state (UnitState as int) as a QVariantList, unit order.
  static constexpr int kUnitStatesRole = Qt::UserRole + 1;
  /// The Units column: each running unit's share of the trial done (double), unit order.
  static constexpr int kUnitFractionsRole = Qt::UserRole + 2;
  /// One unit's outcome of a trial (several units).
  struct UnitCell {
    UnitState state = UnitState::kWaiting;  ///< waiting (pending or not in this attempt), running, finished, failed
    QString status = "pending";
    int attempt = 0;
    double fraction = 0.0;  ///< running: its share of the trial done
    std::optional<double> heading_error_deg;
    std::optional<double> sigma_deg;
    QString verdict;
    QString detail;
  };
  struct Row {
    bench::TrialSpec spec;
    // With several units: the shown unit's (units[shownUnit()]), as the columns show them.
    QString status = "pending";
    int attempt = 0;
    std::optional<double> heading_error_deg;
    std::optional<double> sigma_deg;
    QString verdict;
    QString detail;
    bool paused = false;          ///< the runner holds before this trial
    std::vector<UnitCell> units;  ///< several units: each unit's own; empty for a single unit
  };

  using QAbstractTableModel::QAbstractTableModel;
  void setPlan(const bench::CampaignPlan& plan);
  /// No rows: an invalid plan has no trials.
  void clear();
  /// A resumed run: the completed trials keep their status, values, verdict and attempt count;
  /// the others go back to pending.
  void resumePlan(const bench::CampaignPlan& plan);
  void onProgress(const ProgressInfo& info);
  /// Resume: the row held as "paused (next)" is pending again.
  void clearPaused();
  /// Also judges the trial against the plan's limits at once (the verdict the report will give).
  void onTrialDone(const TrialDoneInfo& info);
  /// The stored campaign's outcomes replace the live ones (the same numbers `nfbench report` gives).
  void setReport(const bench::StoredReport& report);
  const std::vector<Row>& rows() const { return rows_; }
  /// The plan's units (0 for a plan without `units`), and the shown one.
  int unitCount() const { return static_cast<int>(unit_names_.size()); }
  QStringList unitNames() const { return unit_names_; }  ///< "1 · SN-A", as the pickers list them
  int shownUnit() const { return shown_unit_; }
  void setShownUnit(int unit);
  /// The run's serials (the unit dialog's) for the same units as the plan's.
  void setUnitNames(const bench::CampaignPlan& plan);

  int rowCount(const QModelIndex& parent = {}) const override;
  int columnCount(const QModelIndex& parent = {}) const override;
  QVariant data(const QModelIndex& index, int role) const override;
  QVariant headerData(int section, Qt::Orientation orientation, int role) const override;

 private:
  void changed(int row);
  void setUnitsOf(const bench::CampaignPlan& plan);
  /// The row's columns from its shown unit's cell (several units).
  void mirror(Row& r) const;
  QString verdictOf(const Row& r, double heading_error_deg) const;
  std::vector<Row> rows_;
  std::map<est::Algorithm, bench::AcceptanceLimits> limits_;
  QStringList unit_names_;
  QStringList unit_serials_;
  int shown_unit_ = 0;
};

/// Paints the queue's Units column: one numbered chip per unit, filled green when finished, red
/// and struck through when failed, outlined blue and filled by its share when running, grey when
/// waiting (the cell's tooltip says it in words).
class UnitStatesDelegate : public QStyledItemDelegate {
  Q_OBJECT

 public:
  using QStyledItemDelegate::QStyledItemDelegate;
  void paint(QPainter* painter, const QStyleOptionViewItem& option, const QModelIndex& index) const override;
  QSize sizeHint(const QStyleOptionViewItem& option, const QModelIndex& index) const override;
  /// The column's width for `units` chips in `fm`.
  static int width(const QFontMetrics& fm, int units);
};

class CampaignPanel : public QWidget {
  Q_OBJECT

 public:
  explicit CampaignPanel(QWidget* parent = nullptr);

  /// Loads a plan file into the editor; false with `error` (one line) when it does not parse.
  bool loadPlanFile(const QString& path, QString* error = nullptr);
  bool savePlanFile(const QString& path, QString* error = nullptr);
  void setPlan(const bench::CampaignPlan& plan, const QString& path = {});
  /// The editor's plan when valid.
  const std::optional<bench::CampaignPlan>& plan() const { return plan_; }
  QString planPath() const { return plan_path_; }
  QString validationMessage() const;
  bool isRunning() const { return running_; }
  /// --sim: the run uses the simulated pair whatever the plan's devices (the devices line says so).
  void setForceSimulated(bool force);
  /// Whether the run's turntable is simulated (--sim, or the plan's): a stop's advice differs.
  bool tableSimulated() const;
  /// The devices the run will use, one line ("Devices: simulated turntable and IMU, speed 20× ...").
  QString devicesText() const;
  /// The tooltip of the editor's field for a plan path ("campaign.repeats", "campaign.limits.fixed.pass_deg"):
  /// the path and the help of the plan's own field table (bench/plan_fields.h); empty for a path not in it.
  static QString planFieldHelp(const std::string& path);
  /// The editor's widget for a JSON path of the plan (the one an error message names), or nullptr.
  QWidget* fieldForPath(const std::string& path) const;
  /// The field is tinted as the one the refusal names.
  static bool isMarkedInvalid(const QWidget* field);
  /// The operator edited a field since the plan was loaded or saved.
  bool isModified() const { return modified_; }
  TrialQueueModel* queue() const { return queue_; }

  // Run state, driven by the main window from the worker's signals. `resume`: the run continues a
  // stopped campaign, whose completed trials keep their rows.
  void onStarted(bool resume = false);
  void onProgress(const ProgressInfo& info);
  void onTrialDone(const TrialDoneInfo& info);
  void onFinished(bool completed, const bench::StopCause& stop,
                  const std::shared_ptr<const bench::StoredReport>& report);
  void onFailed(const bench::StopCause& cause);
  void onLog(const QString& line);
  void setPausedState(bool paused);

  /// The database's unfinished campaigns of this plan (the main window looks them up whenever the
  /// plan or the database changes): Start resumes the one chosen, or starts a new campaign when
  /// the operator chose that. Newest first; the first is preselected.
  void setResumable(const std::vector<bench::ResumableCampaign>& campaigns);
  /// The campaign Start continues, or none: a new campaign.
  std::optional<bench::ResumableCampaign> chosenResume() const;
  QComboBox* resumeChoice() const { return resume_combo_; }

  // Widgets (tests drive them like an operator).
  QPushButton* startButton() const { return start_button_; }
  QPushButton* pauseButton() const { return pause_button_; }
  QPushButton* abortButton() const { return abort_button_; }
  QSpinBox* repeatsField() const;
  QLineEdit* azimuthsField() const;
  QLineEdit* benchIdField() const;
  QLineEdit* publishToField() const;
  QLabel* validationLabel() const { return validation_label_; }
  QLabel* progressLabel() const { return progress_label_; }
  QLabel* devicesLabel() const { return devices_label_; }
  /// Why the run stopped or was refused, in operator words, the runner's reason behind Details….
  DetailMessage* stopMessage() const { return stop_message_; }
  /// The end-of-campaign banner: counts of pass / marginal / fail (hidden during a run).
  QLabel* bannerLabel() const { return banner_label_; }
  QTableView* queueView() const { return queue_view_; }
  /// Held between trials by Pause (the runner reported "paused"), not only asked to pause.
  bool isHeld() const { return held_; }
  QGroupBox* planEditor() const { return plan_box_; }
  QGroupBox* limitsEditor() const { return limits_box_; }
  QGroupBox* labEditor() const { return lab_box_; }

 signals:
  /// Start with the valid plan (the main window runs plan() from the directory of planPath()).
  void startRequested();
  void pauseRequested(bool paused);
  void abortRequested();
  void planPathChanged(const QString& path);
  /// The editor's plan changed (an edit, a load); the unfinished campaigns may be others now.
  void planChanged();
  /// Start, Pause or Abort changed whether it can act (the window's menu and toolbar follow).
  void runControlsChanged();
  /// Pause asked for (`requested`) and whether the runner now holds before the next trial (`held`);
  /// the Live tab shows the same state.
  void pauseStateChanged(bool requested, bool held);

 private:
  /// One widget of the editor for one row of the plan's field table (campaign_panel.cpp).
  struct EditorField;
  void buildEditor();
  /// The widget of `field`, connected to revalidate on every edit; null for a kind no editor shows.
  std::shared_ptr<EditorField> makeField(const bench::PlanFieldInfo& field);
  void fillFields(const bench::CampaignPlan& plan);
  void validate();
  void updateButtons();
  void showDevices();

  nlohmann::json base_;  // the loaded plan's document: fields the editor does not show are kept
  std::optional<bench::CampaignPlan> plan_;
  QString plan_path_;
  QString error_;
  bool filling_ = false;
  bool running_ = false;
  bool paused_ = false;
  bool held_ = false;
  bool modified_ = false;
  bool force_simulated_ = false;
  double frozen_eta_s_ = -1.0;  // the ETA when the run was held; shown unchanged while held
  double last_eta_s_ = -1.0;    // the last ETA of a running trial
  double held_total_s_ = 0.0;   // time held so far in this run (the runner's ETA counts it)
  QElapsedTimer run_clock_;     // since Start
  QElapsedTimer held_clock_;    // since the hold began
  QString progressText(const ProgressInfo& info, double eta_s) const;
  QWidget* bad_field_ = nullptr;
  QGroupBox* plan_box_ = nullptr;
  QGroupBox* limits_box_ = nullptr;
  QGroupBox* lab_box_ = nullptr;
  // The editor's fields, in the table's order: every field of the plan's table an editor shows.
  std::vector<std::shared_ptr<EditorField>> fields_;
  QLabel* validation_label_ = nullptr;
  QLabel* devices_label_ = nullptr;
  DetailMessage* stop_message_ = nullptr;
  QPushButton* load_button_ = nullptr;
  QPushButton* save_button_ = nullptr;
  QPushButton* start_button_ = nullptr;
  QWidget* resume_row_ = nullptr;
  QComboBox* resume_combo_ = nullptr;
  std::vector<bench::ResumableCampaign> resumable_;
  QPushButton* pause_button_ = nullptr;
  QPushButton* abort_button_ = nullptr;
  QProgressBar* progress_ = nullptr;
  QLabel* progress_label_ = nullptr;
  QLabel* banner_label_ = nullptr;
  QLabel* log_label_ = nullptr;
  QTableView* queue_view_ = nullptr;
  TrialQueueModel* queue_ = nullptr;
};

}  // namespace nf::ui

Q_DECLARE_METATYPE(nf::bench::CampaignPlan)
