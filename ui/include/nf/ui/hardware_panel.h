#pragma once
// The operator's hardware panel, widgets only: turntable connection (Modbus TCP / RTU, or the
// in-process simulated table that speaks real Modbus over loopback), IMU connection settings, live
// status, jog controls and the emergency stop. The devices are the TurntableController's (on its
// own QThread) and the ImuMonitor's (on its reader thread); the panel only posts to them and shows
// what they report.
#include <QElapsedTimer>
#include <QObject>
#include <QString>
#include <QWidget>

#include <optional>

#include "nf/hal/imu_source.h"
#include "nf/ui/bench_worker.h"
#include "nf/ui/imu_monitor.h"
#include "nf/ui/turntable_controller.h"

class QComboBox;
class QGroupBox;
class QDoubleSpinBox;
class QLabel;
class QLineEdit;
class QProgressBar;
class QPushButton;
class QSpinBox;
class QStackedWidget;
class QThread;
class QTimer;

namespace nf::ui {

class DetailMessage;

class HardwarePanel : public QWidget {
  Q_OBJECT

 public:
  /// `simulated_default`: --sim (the endpoint starts as the in-process simulated table).
  explicit HardwarePanel(bool simulated_default, QWidget* parent = nullptr);
  ~HardwarePanel() override;

  TurntableController* controller() const { return controller_; }
  /// Posts the e-stop off the GUI thread; the status follows at the next poll.
  void emergencyStop();
  /// The running campaign's IMU counters (the campaign owns the IMU while it runs).
  void showImuIntegrity(const hal::ImuIntegrity& integrity, const QString& source);
  bool isConnected() const { return connected_; }
  /// While a campaign runs it owns the table: the jog controls are disabled (the e-stop and Stop
  /// stay), so the operator cannot move a table a trial is using.
  void setCampaignRunning(bool running);
  /// During a campaign the status and IMU boxes show the campaign's devices from its progress (what
  /// its trial read; the panel asks them nothing); after it, the panel's own connection again.
  void showCampaignDevices(const nf::ui::ProgressInfo& info);
  const TableStatusInfo& lastStatus() const { return last_status_; }
  QString statusText() const;
  /// The bench's database, where a connection to a table on the bus holds the table's ownership
  /// lock (TurntableController::connectTable); from the next connect on.
  void setDatabasePath(const QString& path) { db_path_ = path; }

  // For tests and the main window: the widgets an operator uses.
  QComboBox* transportField() const { return table_kind_; }
  QLineEdit* hostField() const { return host_; }
  QSpinBox* portField() const { return port_; }
  QPushButton* connectButton() const { return connect_button_; }
  QPushButton* estopButton() const { return estop_button_; }
  QPushButton* runButton() const { return run_button_; }
  QPushButton* moveButton() const { return move_button_; }
  QPushButton* stopButton() const { return stop_button_; }
  QPushButton* clearFaultButton() const { return clear_button_; }
  /// The turntable message's sentence (empty when there is none); errorMessage() has its detail.
  QLabel* errorLabel() const;
  DetailMessage* errorMessage() const { return message_; }
  DetailMessage* imuMessage() const { return imu_message_; }
  QProgressBar* connectBusy() const { return busy_; }
  QProgressBar* imuConnectBusy() const { return imu_busy_; }
  QLabel* statusSourceLabel() const { return status_source_label_; }
  QLabel* jogReasonLabel() const { return jog_reason_label_; }
  QLabel* angleLabel() const { return angle_label_; }
  QLabel* imuIntegrityLabel() const { return imu_label_; }
  QDoubleSpinBox* rateField() const { return rate_field_; }
  QPushButton* imuConnectButton() const { return imu_connect_button_; }
  QComboBox* imuSourceField() const { return imu_kind_; }
  QLineEdit* imuFileField() const { return imu_file_; }
  /// The IMU profile file (empty: the native protocol) and its chooser; a bad profile's one line.
  QLineEdit* imuProfileField() const { return imu_profile_; }
  QPushButton* imuProfileButton() const { return imu_profile_button_; }
  QLabel* imuProfileError() const { return imu_profile_error_; }
  QLabel* imuLiveLabel() const { return imu_live_label_; }
  /// The IMU clock's rate error against the host's, of this panel's IMU (empty until known).
  QLabel* imuClockLabel() const { return imu_clock_label_; }
  /// The poll's round trip and its heading cost without a latch (the Latency button's readout).
  QPushButton* latencyButton() const { return latency_button_; }
  QLabel* latencyLabel() const { return latency_label_; }
  /// The lab timing the panel's simulated table and IMU run (the loaded plan's
  /// devices.simulation.timing), from their next connect.
  void setSimulatedTiming(const hal::sim::SimTimingConfig& timing);
  /// The panel's IMU monitor state (nothing open: open == false).
  ImuSnapshot imuSnapshot() const;

 signals:
  void statusUpdated(const nf::ui::TableStatusInfo& info);
  /// A line for the event log (kind: connect, disconnect, estop, fault, error, info).
  void eventLogged(const QString& kind, const QString& message);
  /// The operator commanded the table by hand ("move to 90 deg", "clear fault"): the window logs
  /// it with the operator's name, in the database too, so an auditor can tell who did what.
  void operatorAction(const QString& action);

 private:
  // The boxes of the tab, each built once by the constructor.
  QGroupBox* buildTableConnection(bool simulated_default);
  QGroupBox* buildImuConnection();
  void buildStatus();
  QGroupBox* buildJog();
  void connectTableControls();
  void connectImuMonitor();
  void connectCampaignDevices();
  /// The transport form as the plan's turntable config; the IMU source as the plan's IMU kind.
  bench::TurntableConfig tableConfig() const;
  bench::ImuKind imuKind() const;
  void onConnectClicked();
  void onConnectionChanged(bool connected, const QString& identity);
  void onStatus(const TableStatusInfo& info);
  void onLatency(double median_s, double p99_s, double jitter_s, int spikes, int polls);
  void onImuConnectClicked();
  void onImuOpenFailed(int session, const QString& sentence, const QString& detail);
  /// Loads the profile field's file: true when it is empty or valid (kept, and remembered in
  /// QSettings); else its one-line error beside the field and, with `log`, in the event log.
  bool checkImuProfile(bool log);
  void showMessage(const DeviceMessage& message);
  void showOwnSource();
  void showStatus(const hal::TurntableStatus& status);
  /// The IMU link's trouble between two snapshots in the IMU box; a warning clears once its counter
  /// has not grown for a while.
  void showImuTrouble(const hal::ImuIntegrity& before, const hal::ImuIntegrity& now);
  void showImuIdle(const QString& text);
  void refreshImu();
  /// Jog and clear-fault enabled only when they can act: connected, no campaign owning the table,
  /// moves not while the table is faulted or e-stopped, clear-fault only then.
  void updateJogButtons();

  QThread* thread_ = nullptr;
  TurntableController* controller_ = nullptr;
  bool connected_ = false;
  TableStatusInfo last_status_;
  bool campaign_running_ = false;
  bool connect_pending_ = false;  // a connect or disconnect is under way on the controller's thread
  bool alarm_ = false;            // the last status had the e-stop or fault bit
  DeviceMessage::Clears message_clears_ = DeviceMessage::Clears::kOnOperatorAction;  // of message_
  QString identity_;
  QString db_path_;  // where the table's lock is held while connected
  int campaign_trial_ = -1;
  hal::ImuIntegrity imu_previous_;   // the counters at the last refresh (this monitor's or the campaign's)
  QElapsedTimer imu_trouble_clock_;  // since an IMU counter last grew
  // At speed max the runner reports progress hundreds of times a second; the campaign's devices
  // are redrawn at most every kCampaignRedrawMs, and the last report of a burst is drawn when it
  // ends (the flush timer), so the display never stays behind.
  QElapsedTimer campaign_drawn_clock_;
  QTimer* campaign_flush_ = nullptr;
  std::optional<ProgressInfo> campaign_pending_;
  void drawCampaignDevices(const ProgressInfo& info);

  QComboBox* table_kind_ = nullptr;
  QStackedWidget* table_pages_ = nullptr;
  QLineEdit* host_ = nullptr;
  QSpinBox* port_ = nullptr;
  QLineEdit* device_ = nullptr;
  QComboBox* baud_ = nullptr;
  QComboBox* parity_ = nullptr;
  QSpinBox* unit_ = nullptr;
  QLineEdit* profile_ = nullptr;
  QComboBox* imu_kind_ = nullptr;
  QStackedWidget* imu_address_ = nullptr;
  QLineEdit* imu_interface_ = nullptr;
  QLineEdit* imu_port_ = nullptr;
  QLineEdit* imu_file_ = nullptr;
  QLineEdit* imu_profile_ = nullptr;
  QPushButton* imu_profile_button_ = nullptr;
  QLabel* imu_profile_error_ = nullptr;
  std::shared_ptr<const hal::can::ImuProfile> imu_profile_loaded_;
  QPushButton* connect_button_ = nullptr;
  QLabel* connection_label_ = nullptr;
  QLabel* angle_label_ = nullptr;
  QLabel* rate_label_ = nullptr;
  QLabel* flags_label_ = nullptr;
  QLabel* fault_label_ = nullptr;
  QLabel* imu_label_ = nullptr;
  QLabel* imu_live_label_ = nullptr;
  QLabel* imu_clock_label_ = nullptr;
  QPushButton* latency_button_ = nullptr;
  QLabel* latency_label_ = nullptr;
  hal::sim::SimTimingConfig sim_timing_;
  bool latency_pending_ = false;  // the controller is timing polls
  QPushButton* imu_connect_button_ = nullptr;
  QTimer* imu_timer_ = nullptr;
  ImuMonitor* imu_ = nullptr;
  DetailMessage* message_ = nullptr;
  DetailMessage* imu_message_ = nullptr;
  QProgressBar* busy_ = nullptr;
  QProgressBar* imu_busy_ = nullptr;
  QGroupBox* status_box_ = nullptr;
  QLabel* status_source_label_ = nullptr;
  QLabel* jog_reason_label_ = nullptr;
  QDoubleSpinBox* angle_field_ = nullptr;
  QDoubleSpinBox* rate_field_ = nullptr;
  QPushButton* move_button_ = nullptr;
  QPushButton* run_button_ = nullptr;
  QPushButton* stop_button_ = nullptr;
  QPushButton* clear_button_ = nullptr;
  QPushButton* estop_button_ = nullptr;
};

}  // namespace nf::ui
