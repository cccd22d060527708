#pragma once
// The operator's hardware panel: turntable connection (Modbus TCP / RTU, or the in-process simulated
// table that speaks real Modbus over loopback), IMU connection settings, live status polled on a
// worker thread, jog controls and the emergency stop.
#include <QObject>
#include <QString>
#include <QWidget>

#include <atomic>
#include <memory>
#include <mutex>
#include <thread>

#include "nf/hal/imu_source.h"
#include "nf/hal/turntable.h"

class QComboBox;
class QDoubleSpinBox;
class QLabel;
class QLineEdit;
class QPushButton;
class QSpinBox;
class QStackedWidget;
class QThread;
class QTimer;

namespace nf::hal::sim {
class SimWorld;
}
namespace nf::hal::modbus {
class SimTurntableServer;
}

namespace nf::ui {

/// How to reach the turntable.
struct TurntableEndpoint {
  enum class Kind { kSimulated, kTcp, kRtu };
  Kind kind = Kind::kSimulated;
  QString host = "127.0.0.1";
  int port = 502;
  QString device = "/dev/ttyUSB0";
  int baud = 115200;
  QChar parity = 'N';
  int unit = 1;
  QString profile_file;  ///< empty: the default register map
  /// The Modbus URL for kTcp / kRtu (ModbusUrl syntax).
  QString url() const;
};

/// A status poll, in the panel's units.
struct TableStatusInfo {
  double angle_deg = 0.0;
  double rate_deg_s = 0.0;
  quint16 flags = 0;
  QString fault;
  QString flag_names;  ///< "ready moving estop"
};

/// Owns the turntable (and, in simulation, the world, its Modbus server and the pacer thread) on
/// its own QThread: every device call happens there, never on the GUI thread.
class TurntableController : public QObject {
  Q_OBJECT

 public:
  explicit TurntableController(QObject* parent = nullptr);
  ~TurntableController() override;
  /// Any thread, never waits for a blocked poll (the driver's e-stop has its own channel).
  /// Returns false when nothing is connected.
  bool emergencyStop();

 public slots:
  void connectTable(const nf::ui::TurntableEndpoint& endpoint);
  void disconnectTable();
  void moveTo(double angle_deg);
  void runAtRate(double rate_deg_s);
  void stop();
  void clearFault();
  void poll();

 signals:
  void connectionChanged(bool connected, const QString& identity);
  void status(const nf::ui::TableStatusInfo& info);
  void error(const QString& message);

 private:
  template <typename F>
  void command(const char* what, F&& f);
  void teardown();

  std::mutex table_mutex_;  // guards the pointer for emergencyStop from other threads
  std::shared_ptr<hal::Turntable> table_;
  std::unique_ptr<hal::sim::SimWorld> world_;
  std::unique_ptr<hal::modbus::SimTurntableServer> server_;
  std::atomic<bool> pacing_{false};
  std::thread pacer_;
  QTimer* poll_timer_ = nullptr;
};

/// How to reach the IMU for the panel's own monitor (the campaign opens its IMU from the plan).
struct ImuEndpoint {
  enum class Kind { kSimulated, kSocketCan, kSlcan, kCandump };
  Kind kind = Kind::kSimulated;
  std::string interface = "can0";
  std::string port;
  std::string file;
  double sample_rate_hz = 100.0;
};

/// What the IMU monitor saw so far (copied under its lock by the GUI's timer).
struct ImuSnapshot {
  bool open = false;
  bool ended = false;  ///< end of stream (a replayed log is done)
  QString error;       ///< last transport error, one line
  QString identity;
  hal::ImuIntegrity integrity;
  double t_s = 0.0;
  double gyro_deg_s[3] = {0, 0, 0};
  double acc_m_s2[3] = {0, 0, 0};
};

/// Reads the IMU on its own thread (every ImuSource call happens there) and keeps a snapshot.
class ImuMonitor {
 public:
  ImuMonitor();
  ~ImuMonitor();
  ImuMonitor(const ImuMonitor&) = delete;
  ImuMonitor& operator=(const ImuMonitor&) = delete;
  /// Opens the transport and starts reading; throws HalError with one line when it cannot open.
  void open(const ImuEndpoint& endpoint);
  void close();
  ImuSnapshot snapshot() const;

 private:
  struct Devices;
  std::unique_ptr<Devices> devices_;
  std::atomic<bool> running_{false};
  std::thread reader_;
  mutable std::mutex mutex_;
  ImuSnapshot snapshot_;
};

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
  const TableStatusInfo& lastStatus() const { return last_status_; }
  QString statusText() const;

  // For tests and the main window: the widgets an operator uses.
  QPushButton* connectButton() const { return connect_button_; }
  QPushButton* estopButton() const { return estop_button_; }
  QPushButton* runButton() const { return run_button_; }
  QPushButton* moveButton() const { return move_button_; }
  QPushButton* stopButton() const { return stop_button_; }
  QPushButton* clearFaultButton() const { return clear_button_; }
  QLabel* errorLabel() const { return error_label_; }
  QDoubleSpinBox* rateField() const { return rate_field_; }
  QPushButton* imuConnectButton() const { return imu_connect_button_; }
  /// The panel's IMU monitor state (nothing open: open == false).
  ImuSnapshot imuSnapshot() const;

 signals:
  void statusUpdated(const nf::ui::TableStatusInfo& info);
  /// A line for the event log (kind: connect, disconnect, estop, fault, error, info).
  void eventLogged(const QString& kind, const QString& message);

 private:
  TurntableEndpoint endpoint() const;
  void onConnectClicked();
  void onConnectionChanged(bool connected, const QString& identity);
  void onStatus(const TableStatusInfo& info);
  void onImuConnectClicked();
  void refreshImu();
  /// Jog and clear-fault enabled only when they can act: connected, no campaign owning the table,
  /// moves not while the table is faulted or e-stopped, clear-fault only then.
  void updateJogButtons();

  QThread* thread_ = nullptr;
  TurntableController* controller_ = nullptr;
  bool connected_ = false;
  TableStatusInfo last_status_;
  bool campaign_running_ = false;
  bool alarm_ = false;          // the last status had the e-stop or fault bit
  bool alarm_message_ = false;  // error_label_ shows an alarm message that clears with the alarm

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
  QLineEdit* imu_interface_ = nullptr;
  QLineEdit* imu_port_ = nullptr;
  QLineEdit* imu_file_ = nullptr;
  QPushButton* connect_button_ = nullptr;
  QLabel* connection_label_ = nullptr;
  QLabel* angle_label_ = nullptr;
  QLabel* rate_label_ = nullptr;
  QLabel* flags_label_ = nullptr;
  QLabel* fault_label_ = nullptr;
  QLabel* imu_label_ = nullptr;
  QLabel* imu_live_label_ = nullptr;
  QPushButton* imu_connect_button_ = nullptr;
  QTimer* imu_timer_ = nullptr;
  std::unique_ptr<ImuMonitor> imu_;
  QLabel* error_label_ = nullptr;
  QDoubleSpinBox* angle_field_ = nullptr;
  QDoubleSpinBox* rate_field_ = nullptr;
  QPushButton* move_button_ = nullptr;
  QPushButton* run_button_ = nullptr;
  QPushButton* stop_button_ = nullptr;
  QPushButton* clear_button_ = nullptr;
  QPushButton* estop_button_ = nullptr;
};

}  // namespace nf::ui

Q_DECLARE_METATYPE(nf::ui::TurntableEndpoint)
Q_DECLARE_METATYPE(nf::ui::TableStatusInfo)
