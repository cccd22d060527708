#pragma once
// The campaign's worker (docs/desktop-app.md): a QObject moved to its own QThread that
// runs one nf::bench::CampaignSession there (the same session `nfbench run` drives) and hands
// everything back to the GUI by queued signals. Live samples arrive far faster than a display can
// use at speed max (hundreds of thousands per second), so they are buffered here and drained by
// the GUI's timer (takeLive) rather than signalled one by one.
#include <QObject>
#include <QString>

#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "nf/bench/campaign_plan.h"
#include "nf/bench/campaign_report.h"
#include "nf/bench/campaign_runner.h"
#include "nf/bench/plan_file.h"
#include "nf/hal/imu_source.h"
#include "nf/hal/turntable.h"

namespace nf::bench {
class CampaignSession;
}

namespace nf::ui {

/// What to run: the validated plan and where its results go.
struct CampaignJob {
  bench::PlanFile plan;  ///< the plan (a resumed campaign's stored one) and the directory of its file
  /// Run at this simulation speed without storing it: a resumed campaign keeps its stored plan when
  /// the run's speed differs, as `nfbench run --speed` does.
  std::optional<double> speed;
  std::string db_path;
  bool force_simulated = false;  ///< --sim: the simulated pair whatever the plan's devices say
  bool resume = false;
  /// With resume: this campaign (the one the operator picked), else the latest unfinished one of
  /// the plan, as `nfbench run --resume` chooses.
  std::optional<db::RowId> campaign_id;
};

/// The campaign's devices as its running trial last saw them, for the Hardware tab: what the trial
/// itself read (the table's status at its polls, the IMU's counters), never a request of its own
/// to a device the campaign drives (docs/desktop-app.md "The campaign's devices").
struct CampaignDevices {
  bool known = false;     ///< a trial has had its devices at least once
  bool in_trial = false;  ///< false between trials (paused, suspended): the last trial's values
  bool simulated = false;
  double speed = 0.0;  ///< the simulated world's speed (0: max); real devices run at wall time
  QString table_identity;
  bool has_table_status = false;
  hal::TurntableStatus table;
  QString imu_identity;
  double imu_rate_hz = 0.0;
  hal::ImuIntegrity imu_integrity;  ///< the trial's IMU stream since it was opened
};

/// RunProgress in Qt-friendly form (queued signals copy it).
struct ProgressInfo {
  int position = 0;
  int total = 0;
  int finished = 0;
  int index = 0;  ///< 0-based run-order index of the trial (the queue's row)
  int attempt = 1;
  double azimuth_deg = 0.0;
  QString algorithm;
  bench::RunProgress::State state = bench::RunProgress::State::kTrial;
  QString phase;
  double trial_fraction = 0.0;
  double eta_s = -1.0;
  CampaignDevices devices;
  /// A multi-unit campaign's units in the running trial (state, phase, attempt, failure), unit
  /// order; empty for a single unit.
  std::vector<bench::UnitProgress> units;
};

/// One finished (or failed/aborted) trial attempt as the queue shows it.
struct TrialDoneInfo {
  int index = 0;
  int unit = 0;  ///< whose result (several units: trialDone comes once per unit of the attempt)
  qint64 trial_id = 0;
  QString status;  ///< "finished", "failed", "aborted"
  bool has_error = false;
  double heading_error_deg = 0.0;
  double heading_sigma_deg = 0.0;
  QString reason;          ///< the cause's detail, as the queue shows it
  bench::StopCause cause;  ///< why it did not finish (kind kNone when it did)
  hal::ImuIntegrity integrity;
};

/// One unit's live samples gathered since the last drain: columns of equal length, angles in degrees.
struct LiveBatch {
  QString trial_label;  ///< "trial 3 of 8: fixed at 90.0 deg"; changes when a new trial starts
  QString phase;
  int trial_index = -1;
  std::optional<est::Algorithm> algorithm;                                          ///< the running trial's
  std::vector<double> t_s, gyro_x, gyro_y, gyro_z, acc_x, acc_y, acc_z, table_deg;  ///< rates in deg/s, m/s²
  std::vector<double> est_t_s, est_heading_deg, est_sigma_deg;  ///< fine alignment (t since the trial's start)
  std::uint64_t samples_seen = 0;  ///< every sample of this unit delivered by the runner since the run started
  std::uint64_t samples_kept = 0;  ///< of which buffered for display
  bool empty() const { return t_s.empty() && est_t_s.empty(); }
};

class BenchWorker : public QObject {
  Q_OBJECT

 public:
  explicit BenchWorker(QObject* parent = nullptr);
  ~BenchWorker() override;

  /// Thread-safe: the running session's pause (held before the next trial; kept for the next run)
  /// and abort (at once; signal_number as CampaignSession::abort: 0 the operator, else the signal).
  void setPaused(bool paused);
  void requestAbort(int signal_number = 0);
  bool running() const { return running_.load(); }
  /// Any thread (never blocks on the worker): the running session's emergencyStop(): e-stops the
  /// running trial's turntable (the runner then pauses the campaign), or between trials aborts the
  /// run so no further trial moves the table. Returns false when no trial holds a turntable.
  bool emergencyStop();
  /// GUI thread, from its drain timer: everything buffered since the previous call, one batch per
  /// unit (index: the unit; one for a single unit).
  std::vector<LiveBatch> takeLive();

  /// At speed max one sample in this many is kept for display (all are counted); at a finite
  /// speed every sample is kept.
  static constexpr int kMaxSpeedDecimation = 10;
  /// Display buffer bound at speed max between drains (the oldest kept points go first).
  static constexpr std::size_t kMaxSpeedBufferedPoints = 50000;

 public slots:
  /// Runs the whole campaign on this object's thread; emits finished() or failed() at the end.
  void run(const nf::ui::CampaignJob& job);

 signals:
  void started(qint64 planned_trials);
  void progress(const nf::ui::ProgressInfo& info);
  void logLine(const QString& line);
  /// An event the runner stored in the campaign's events table (ISO-8601 UTC time); `alarm`: its
  /// severity is db::EventSeverity::kAlarm; `unit`: the unit it is about (db::EventRecord::unit),
  /// -1 for the campaign's or the table's.
  void eventStored(const QString& time_utc, const QString& kind, const QString& message, bool alarm, int unit);
  void trialDone(const nf::ui::TrialDoneInfo& info);
  /// The run ended (completed or stopped: why in `stop`); `report` is loadStoredReport of the campaign.
  void finished(qint64 campaign_id, bool completed, const nf::bench::StopCause& stop,
                std::shared_ptr<const nf::bench::StoredReport> report);
  /// The run was refused or threw (bad plan, device unreachable, database error): kind kRefused,
  /// the one line as its detail.
  void failed(const nf::bench::StopCause& cause);

 private:
  class Running;
  void addLive(const bench::RunProgress& p, const bench::LiveSample& s, bool keep_all);

  std::atomic<bool> running_{false};

  // The session of the running campaign: set on the worker thread for the time run() uses it,
  // reached from any thread under this lock, so it cannot go while a control call uses it. The
  // flags are what the controls asked before the session existed (pause also for the next run).
  std::mutex session_mutex_;
  bench::CampaignSession* session_ = nullptr;
  bool pause_ = false;
  bool abort_ = false;
  int abort_signal_ = 0;

  std::mutex live_mutex_;
  std::vector<LiveBatch> live_;    // one per unit
  std::vector<int> live_counter_;  // per unit: the decimation's count
};

}  // namespace nf::ui

Q_DECLARE_METATYPE(nf::ui::CampaignJob)
Q_DECLARE_METATYPE(nf::ui::ProgressInfo)
Q_DECLARE_METATYPE(nf::ui::TrialDoneInfo)
Q_DECLARE_METATYPE(nf::bench::StopCause)
Q_DECLARE_METATYPE(std::shared_ptr<const nf::bench::StoredReport>)
