#include "nf/ui/hardware_panel.h"

#include <QComboBox>
#include <QDoubleSpinBox>
#include <QFormLayout>
#include <QGridLayout>
#include <QGroupBox>
#include <QHBoxLayout>
#include <QLabel>
#include <QLineEdit>
#include <QMetaType>
#include <QPushButton>
#include <QSpinBox>
#include <QStackedWidget>
#include <QThread>
#include <QTimer>
#include <QVBoxLayout>
#include <QtConcurrent/QtConcurrent>

#include <cmath>
#include <exception>

#include <sys/socket.h>

#include <cerrno>
#include <cstring>

#include "nf/hal/can/can_imu_source.h"
#include "nf/hal/can/candump.h"
#include "nf/hal/can/frame_io.h"
#include "nf/hal/can/sim_imu.h"
#include "nf/hal/can/slcan.h"
#include "nf/hal/device_url.h"
#include "nf/hal/hal_error.h"
#include "nf/hal/ignored_errors.h"
#include "nf/hal/modbus/modbus_turntable.h"
#include "nf/hal/modbus/register_profile.h"
#include "nf/hal/modbus/sim_turntable_server.h"
#include "nf/hal/sim/sim_world.h"

namespace nf::ui {

namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr double kDegPerRad = 180.0 / kPi;
/// Status poll period: fast enough to watch a move, slow enough to leave the bus to a campaign.
constexpr int kPollPeriodMs = 200;
/// The simulated table's world runs at wall time, so the jog controls behave like the lab's table.
constexpr double kSimulatedSpeed = 1.0;
constexpr std::uint64_t kSimulatedSeed = 1;

QString flagNames(quint16 flags) {
  namespace b = hal::status_bit;
  QStringList names;
  const std::pair<std::uint16_t, const char*> bits[] = {
      {b::kReady, "ready"},    {b::kMoving, "moving"}, {b::kInPosition, "in-position"},
      {b::kAtRate, "at-rate"}, {b::kFault, "fault"},   {b::kEstop, "estop"},
      {b::kHomed, "homed"}};
  for (const auto& [bit, name] : bits) {
    if ((flags & bit) != 0) names << name;
  }
  return names.isEmpty() ? QStringLiteral("-") : names.join(' ');
}

int registerTypes() {
  qRegisterMetaType<TurntableEndpoint>("nf::ui::TurntableEndpoint");
  qRegisterMetaType<TableStatusInfo>("nf::ui::TableStatusInfo");
  return 0;
}
}  // namespace

QString TurntableEndpoint::url() const {
  hal::ModbusUrl u;
  if (kind == Kind::kRtu) {
    u.transport = hal::ModbusUrl::Transport::kRtu;
    u.device = device.toStdString();
    u.baud = baud;
    u.parity = parity.toLatin1();
  } else {
    u.host = host.toStdString();
    u.port = port;
  }
  u.unit = unit;
  return QString::fromStdString(u.toString());
}

// ---------------------------------------------------------------------------------------------

TurntableController::TurntableController(QObject* parent) : QObject(parent) {
  static const int registered = registerTypes();
  (void)registered;
}

TurntableController::~TurntableController() {
  teardown();
}

bool TurntableController::emergencyStop() {
  std::shared_ptr<hal::Turntable> table;
  {
    std::lock_guard<std::mutex> lock(table_mutex_);
    table = table_;
  }
  if (!table) return false;
  try {
    table->emergencyStop();
  } catch (const std::exception& e) {
    emit error(QString("emergency stop: %1").arg(e.what()));
  }
  return true;
}

void TurntableController::teardown() {
  if (poll_timer_ != nullptr) poll_timer_->stop();
  std::shared_ptr<hal::Turntable> table;
  {
    std::lock_guard<std::mutex> lock(table_mutex_);
    table.swap(table_);
  }
  if (table) {
    try {
      table->disconnect();  // sends stop first: a table left spinning is a hazard
    } catch (const std::exception& e) {
      // The panel is closing the table; its watchdog stops it if the stop could not be sent.
      hal::noteIgnoredError("hardware panel: turntable disconnect", e.what());
    }
  }
  table.reset();
  server_.reset();
  pacing_.store(false);
  if (pacer_.joinable()) pacer_.join();
  world_.reset();
}

void TurntableController::connectTable(const TurntableEndpoint& endpoint) {
  teardown();
  try {
    const hal::modbus::RegisterProfile profile =
        endpoint.profile_file.isEmpty() ? hal::modbus::RegisterProfile::defaults()
                                        : hal::modbus::RegisterProfile::load(endpoint.profile_file.toStdString());
    std::string url = endpoint.url().toStdString();
    if (endpoint.kind == TurntableEndpoint::Kind::kSimulated) {
      // As `nfbench sim-turntable` does: the world's clock paced to wall time by a thread standing
      // in for the IMU, served over Modbus TCP on loopback, so the panel holds a real conversation.
      world_ = std::make_unique<hal::sim::SimWorld>(hal::sim::SimWorldConfig::reference(kSimulatedSeed));
      world_->setSpeed(kSimulatedSpeed);
      server_ = std::make_unique<hal::modbus::SimTurntableServer>(*world_, profile, "127.0.0.1", 0);
      pacing_.store(true);
      pacer_ = std::thread([this] {
        while (pacing_.load()) world_->nextSample();
      });
      url = "tcp://127.0.0.1:" + std::to_string(server_->port());
    }
    auto table = std::make_shared<hal::modbus::ModbusTurntable>(url, profile);
    table->connect();
    {
      std::lock_guard<std::mutex> lock(table_mutex_);
      table_ = table;
    }
    if (poll_timer_ == nullptr) {
      poll_timer_ = new QTimer(this);
      connect(poll_timer_, &QTimer::timeout, this, &TurntableController::poll);
    }
    poll_timer_->start(kPollPeriodMs);
    QString identity = QString::fromStdString(table->identity());
    if (endpoint.kind == TurntableEndpoint::Kind::kSimulated) identity = "simulated table, " + identity;
    emit connectionChanged(true, identity);
    poll();
  } catch (const std::exception& e) {
    teardown();
    emit connectionChanged(false, QString());
    emit error(QString("connect: %1").arg(e.what()));
  }
}

void TurntableController::disconnectTable() {
  teardown();
  emit connectionChanged(false, QString());
}

template <typename F>
void TurntableController::command(const char* what, F&& f) {
  std::shared_ptr<hal::Turntable> table;
  {
    std::lock_guard<std::mutex> lock(table_mutex_);
    table = table_;
  }
  if (!table) {
    emit error(QString("%1: not connected").arg(what));
    return;
  }
  try {
    f(*table);
  } catch (const std::exception& e) {
    emit error(QString("%1: %2").arg(what, e.what()));
  }
}

void TurntableController::moveTo(double angle_deg) {
  command("move",
          [&](hal::Turntable& t) { t.moveTo(std::fmod(std::fmod(angle_deg, 360.0) + 360.0, 360.0) / kDegPerRad); });
  poll();
}
void TurntableController::runAtRate(double rate_deg_s) {
  command("run", [&](hal::Turntable& t) { t.runAtRate(rate_deg_s / kDegPerRad); });
  poll();
}
void TurntableController::stop() {
  command("stop", [](hal::Turntable& t) { t.stop(); });
  poll();
}
void TurntableController::clearFault() {
  command("clear fault", [](hal::Turntable& t) { t.clearFault(); });
  poll();
}

void TurntableController::poll() {
  command("status", [&](hal::Turntable& t) {
    const hal::TurntableStatus s = t.status();
    TableStatusInfo info;
    info.angle_deg = s.position * kDegPerRad;
    info.rate_deg_s = s.rate * kDegPerRad;
    info.flags = s.flags;
    info.fault = QString::fromLatin1(hal::toString(s.fault));
    info.flag_names = flagNames(s.flags);
    emit status(info);
  });
}

// ---------------------------------------------------------------------------------------------

struct ImuMonitor::Devices {
  // The simulated IMU: its own world at wall speed, real CAN frames over a socketpair.
  std::unique_ptr<hal::sim::SimWorld> world;
  std::unique_ptr<hal::can::FdFrameIo> tx;
  std::unique_ptr<hal::can::SimImu> sim_imu;
  std::unique_ptr<hal::can::FrameIo> io;
  std::unique_ptr<hal::can::CanImuSource> imu;
};

ImuMonitor::ImuMonitor() = default;
ImuMonitor::~ImuMonitor() {
  close();
}

void ImuMonitor::open(const ImuEndpoint& e) {
  close();
  auto d = std::make_unique<Devices>();
  QString identity;
  switch (e.kind) {
    case ImuEndpoint::Kind::kSimulated: {
      int fds[2];
      if (::socketpair(AF_UNIX, SOCK_STREAM, 0, fds) != 0) {
        throw hal::HalError(hal::HalErrorKind::kSystem, std::string("socketpair: ") + std::strerror(errno));
      }
      hal::sim::SimWorldConfig c = hal::sim::SimWorldConfig::reference(kSimulatedSeed);
      c.speed = kSimulatedSpeed;
      d->world = std::make_unique<hal::sim::SimWorld>(c);
      d->tx = std::make_unique<hal::can::FdFrameIo>(fds[0], "simulated IMU bus (socketpair)");
      d->io = std::make_unique<hal::can::FdFrameIo>(fds[1], "simulated IMU bus (socketpair)");
      hal::can::SimImuConfig imu_config;
      imu_config.sample_rate = c.sample_rate;
      d->sim_imu = std::make_unique<hal::can::SimImu>(*d->tx, hal::can::SimImu::fromWorld(*d->world), imu_config);
      identity = "simulated IMU (CAN frames over a socketpair)";
      break;
    }
    case ImuEndpoint::Kind::kSocketCan:
      d->io = hal::can::openSocketCan(e.interface);
      identity = QString::fromStdString("SocketCAN " + e.interface);
      break;
    case ImuEndpoint::Kind::kSlcan:
      d->io = hal::can::openSlcan(e.port);
      identity = QString::fromStdString("SLCAN " + e.port);
      break;
    case ImuEndpoint::Kind::kCandump:
      d->io = std::make_unique<hal::can::CandumpReplayIo>(e.file);
      identity = QString::fromStdString("candump replay " + e.file);
      break;
  }
  d->imu = std::make_unique<hal::can::CanImuSource>(*d->io, e.sample_rate_hz);
  if (d->sim_imu) d->sim_imu->start();
  {
    std::lock_guard<std::mutex> lock(mutex_);
    snapshot_ = ImuSnapshot{};
    snapshot_.open = true;
    snapshot_.identity = identity;
  }
  devices_ = std::move(d);
  running_.store(true);
  hal::ImuSource* imu = devices_->imu.get();
  reader_ = std::thread([this, imu] {
    constexpr double kReadTimeoutS = 0.2;  // lets close() end the loop promptly
    constexpr double kDegPerRadLocal = 180.0 / 3.14159265358979323846;
    while (running_.load()) {
      est::ImuSample sample;
      try {
        const hal::ReadStatus status = imu->read(sample, kReadTimeoutS);
        std::lock_guard<std::mutex> lock(mutex_);
        snapshot_.integrity = imu->integrity();
        if (status == hal::ReadStatus::kEndOfStream) {
          snapshot_.ended = true;
          break;
        }
        if (status == hal::ReadStatus::kSample && sample.dt > 0) {
          snapshot_.t_s = sample.t;
          for (int i = 0; i < 3; ++i) {
            snapshot_.gyro_deg_s[i] = sample.dtheta[i] / sample.dt * kDegPerRadLocal;
            snapshot_.acc_m_s2[i] = sample.dv[i] / sample.dt;
          }
        }
      } catch (const std::exception& ex) {
        std::lock_guard<std::mutex> lock(mutex_);
        snapshot_.error = QString::fromStdString(ex.what());
        break;
      }
    }
  });
}

void ImuMonitor::close() {
  running_.store(false);
  if (devices_ && devices_->sim_imu) devices_->sim_imu->stop();
  if (devices_ && devices_->io) devices_->io->interrupt();
  if (reader_.joinable()) reader_.join();
  devices_.reset();
  std::lock_guard<std::mutex> lock(mutex_);
  snapshot_.open = false;
}

ImuSnapshot ImuMonitor::snapshot() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return snapshot_;
}

// ---------------------------------------------------------------------------------------------

HardwarePanel::HardwarePanel(bool simulated_default, QWidget* parent) : QWidget(parent) {
  thread_ = new QThread(this);
  thread_->setObjectName("turntable");
  controller_ = new TurntableController;
  controller_->moveToThread(thread_);
  connect(thread_, &QThread::finished, controller_, &QObject::deleteLater);
  thread_->start();

  // --- turntable connection
  auto* table_box = new QGroupBox("Turntable connection");
  auto* table_form = new QFormLayout(table_box);
  table_kind_ = new QComboBox;
  table_kind_->addItems({"Simulated (in-process, Modbus TCP on loopback)", "Modbus TCP", "Modbus RTU"});
  table_kind_->setCurrentIndex(simulated_default ? 0 : 1);
  table_form->addRow("Transport", table_kind_);
  table_pages_ = new QStackedWidget;
  table_pages_->addWidget(new QLabel("A simulated table at wall speed; the panel talks Modbus to it."));
  {
    auto* page = new QWidget;
    auto* f = new QFormLayout(page);
    f->setContentsMargins(0, 0, 0, 0);
    host_ = new QLineEdit("127.0.0.1");
    port_ = new QSpinBox;
    port_->setRange(1, 65535);
    port_->setValue(502);
    f->addRow("Host", host_);
    f->addRow("Port", port_);
    table_pages_->addWidget(page);
  }
  {
    auto* page = new QWidget;
    auto* f = new QFormLayout(page);
    f->setContentsMargins(0, 0, 0, 0);
    device_ = new QLineEdit("/dev/ttyUSB0");
    baud_ = new QComboBox;
    baud_->addItems({"9600", "19200", "38400", "57600", "115200"});
    baud_->setCurrentText(QString::number(hal::ModbusUrl::kDefaultBaud));
    parity_ = new QComboBox;
    parity_->addItems({"N", "E", "O"});
    unit_ = new QSpinBox;
    unit_->setRange(1, 247);
    unit_->setValue(1);
    f->addRow("Device", device_);
    f->addRow("Baud [bit/s]", baud_);
    f->addRow("Parity", parity_);
    f->addRow("Unit id", unit_);
    table_pages_->addWidget(page);
  }
  table_pages_->setCurrentIndex(table_kind_->currentIndex());
  connect(table_kind_, qOverload<int>(&QComboBox::currentIndexChanged), table_pages_, &QStackedWidget::setCurrentIndex);
  table_form->addRow(table_pages_);
  profile_ = new QLineEdit;
  profile_->setPlaceholderText("default register map (docs/turntable-modbus.md)");
  table_form->addRow("Profile file", profile_);
  auto* connect_row = new QHBoxLayout;
  connect_button_ = new QPushButton("Connect");
  connection_label_ = new QLabel("not connected");
  connection_label_->setWordWrap(true);
  connect_row->addWidget(connect_button_);
  connect_row->addWidget(connection_label_, 1);
  table_form->addRow(connect_row);

  // --- IMU connection (the campaign opens the IMU itself; these settings describe it)
  auto* imu_box = new QGroupBox("IMU connection");
  auto* imu_form = new QFormLayout(imu_box);
  auto* imu_note = new QLabel(
      "A campaign opens the IMU named by its plan's devices (or the simulated one with --sim). "
      "Connect here monitors an IMU on its own; disconnect it before a campaign uses the same bus.");
  imu_note->setWordWrap(true);
  imu_note->setStyleSheet("color: #555555;");
  imu_form->addRow(imu_note);
  imu_kind_ = new QComboBox;
  imu_kind_->addItems({"simulated", "socketcan", "slcan", "candump"});
  imu_kind_->setCurrentIndex(0);
  imu_interface_ = new QLineEdit("can0");
  imu_port_ = new QLineEdit("/dev/ttyACM0");
  imu_file_ = new QLineEdit;
  imu_file_->setPlaceholderText("candump -l log to replay");
  imu_form->addRow("Source", imu_kind_);
  imu_form->addRow("SocketCAN interface", imu_interface_);
  imu_form->addRow("SLCAN port", imu_port_);
  imu_form->addRow("candump file", imu_file_);
  auto* imu_row = new QHBoxLayout;
  imu_connect_button_ = new QPushButton("Connect IMU");
  imu_live_label_ = new QLabel("not connected");
  imu_live_label_->setWordWrap(true);
  imu_row->addWidget(imu_connect_button_);
  imu_row->addWidget(imu_live_label_, 1);
  imu_form->addRow(imu_row);
  imu_label_ = new QLabel("no IMU data yet");
  imu_label_->setWordWrap(true);
  imu_form->addRow("Integrity", imu_label_);
  imu_timer_ = new QTimer(this);
  imu_timer_->setInterval(kPollPeriodMs);
  connect(imu_timer_, &QTimer::timeout, this, &HardwarePanel::refreshImu);
  connect(imu_connect_button_, &QPushButton::clicked, this, &HardwarePanel::onImuConnectClicked);
  auto update_imu_fields = [this] {
    const QString k = imu_kind_->currentText();
    imu_interface_->setEnabled(k == "socketcan");
    imu_port_->setEnabled(k == "slcan");
    imu_file_->setEnabled(k == "candump");
  };
  connect(imu_kind_, &QComboBox::currentTextChanged, this, update_imu_fields);
  update_imu_fields();

  // --- live status
  auto* status_box = new QGroupBox("Turntable status");
  auto* status_form = new QFormLayout(status_box);
  angle_label_ = new QLabel("-");
  rate_label_ = new QLabel("-");
  flags_label_ = new QLabel("-");
  fault_label_ = new QLabel("-");
  for (QLabel* l : {angle_label_, rate_label_, flags_label_, fault_label_}) {
    l->setTextInteractionFlags(Qt::TextSelectableByMouse);
    QFont f = l->font();
    f.setPointSize(f.pointSize() + 2);
    l->setFont(f);
  }
  status_form->addRow("Angle", angle_label_);
  status_form->addRow("Rate", rate_label_);
  status_form->addRow("Status flags", flags_label_);
  status_form->addRow("Fault", fault_label_);

  // --- jog
  auto* jog_box = new QGroupBox("Jog");
  auto* jog = new QGridLayout(jog_box);
  angle_field_ = new QDoubleSpinBox;
  angle_field_->setRange(0.0, 359.999);
  angle_field_->setDecimals(3);
  angle_field_->setSuffix(" deg");
  rate_field_ = new QDoubleSpinBox;
  rate_field_->setRange(-360.0, 360.0);
  rate_field_->setDecimals(2);
  rate_field_->setValue(10.0);
  rate_field_->setSuffix(" deg/s");
  move_button_ = new QPushButton("Move to angle");
  run_button_ = new QPushButton("Run at rate");
  stop_button_ = new QPushButton("Stop");
  clear_button_ = new QPushButton("Clear fault");
  jog->addWidget(new QLabel("Angle"), 0, 0);
  jog->addWidget(angle_field_, 0, 1);
  jog->addWidget(move_button_, 0, 2);
  jog->addWidget(new QLabel("Rate"), 1, 0);
  jog->addWidget(rate_field_, 1, 1);
  jog->addWidget(run_button_, 1, 2);
  jog->addWidget(stop_button_, 2, 1);
  jog->addWidget(clear_button_, 2, 2);
  estop_button_ = new QPushButton("EMERGENCY STOP");
  estop_button_->setStyleSheet(
      "QPushButton { background: #c00000; color: white; font-weight: bold; padding: 10px; }"
      "QPushButton:pressed { background: #800000; }");
  jog->addWidget(estop_button_, 3, 0, 1, 3);

  error_label_ = new QLabel;
  error_label_->setStyleSheet("color: #b00000;");
  error_label_->setWordWrap(true);

  auto* left = new QVBoxLayout;
  left->addWidget(table_box);
  left->addWidget(status_box);
  left->addWidget(error_label_);
  left->addStretch(1);
  auto* right = new QVBoxLayout;
  right->addWidget(jog_box);
  right->addWidget(imu_box);
  right->addStretch(1);
  auto* top = new QHBoxLayout(this);
  top->addLayout(left, 1);
  top->addLayout(right, 1);

  updateJogButtons();

  connect(connect_button_, &QPushButton::clicked, this, &HardwarePanel::onConnectClicked);
  connect(move_button_, &QPushButton::clicked, this, [this] {
    const double a = angle_field_->value();
    QMetaObject::invokeMethod(
        controller_, [c = controller_, a] { c->moveTo(a); }, Qt::QueuedConnection);
  });
  connect(run_button_, &QPushButton::clicked, this, [this] {
    const double r = rate_field_->value();
    QMetaObject::invokeMethod(
        controller_, [c = controller_, r] { c->runAtRate(r); }, Qt::QueuedConnection);
  });
  connect(stop_button_, &QPushButton::clicked, this,
          [this] { QMetaObject::invokeMethod(controller_, &TurntableController::stop, Qt::QueuedConnection); });
  connect(clear_button_, &QPushButton::clicked, this,
          [this] { QMetaObject::invokeMethod(controller_, &TurntableController::clearFault, Qt::QueuedConnection); });
  connect(estop_button_, &QPushButton::clicked, this, &HardwarePanel::emergencyStop);
  connect(controller_, &TurntableController::connectionChanged, this, &HardwarePanel::onConnectionChanged);
  connect(controller_, &TurntableController::status, this, &HardwarePanel::onStatus);
  connect(controller_, &TurntableController::error, this, [this](const QString& m) {
    error_label_->setText(m);
    alarm_message_ = false;
    emit eventLogged("error", "turntable: " + m);
  });
}

void HardwarePanel::onImuConnectClicked() {
  if (imu_ && imu_->snapshot().open) {
    imu_timer_->stop();
    imu_->close();
    imu_connect_button_->setText("Connect IMU");
    imu_live_label_->setText("not connected");
    imu_kind_->setEnabled(true);
    return;
  }
  ImuEndpoint e;
  e.kind = static_cast<ImuEndpoint::Kind>(imu_kind_->currentIndex());
  e.interface = imu_interface_->text().trimmed().toStdString();
  e.port = imu_port_->text().trimmed().toStdString();
  e.file = imu_file_->text().trimmed().toStdString();
  if (!imu_) imu_ = std::make_unique<ImuMonitor>();
  try {
    // Opening is quick (a socket, a serial port or a file); the reads run on the monitor's thread.
    imu_->open(e);
  } catch (const std::exception& ex) {
    imu_live_label_->setText(QString("cannot open: %1").arg(ex.what()));
    return;
  }
  imu_connect_button_->setText("Disconnect IMU");
  imu_kind_->setEnabled(false);
  imu_timer_->start();
  refreshImu();
}

void HardwarePanel::refreshImu() {
  if (!imu_) return;
  const ImuSnapshot s = imu_->snapshot();
  QString live = s.identity + QString(": t %1 s, gyro %2 %3 %4 deg/s, acc %5 %6 %7 m/s²")
                                  .arg(s.t_s, 0, 'f', 2)
                                  .arg(s.gyro_deg_s[0], 0, 'f', 4)
                                  .arg(s.gyro_deg_s[1], 0, 'f', 4)
                                  .arg(s.gyro_deg_s[2], 0, 'f', 4)
                                  .arg(s.acc_m_s2[0], 0, 'f', 3)
                                  .arg(s.acc_m_s2[1], 0, 'f', 3)
                                  .arg(s.acc_m_s2[2], 0, 'f', 3);
  if (s.ended) live += " (end of stream)";
  if (!s.error.isEmpty()) live += " — error: " + s.error;
  imu_live_label_->setText(live);
  showImuIntegrity(s.integrity, "this panel's IMU");
}

ImuSnapshot HardwarePanel::imuSnapshot() const {
  return imu_ ? imu_->snapshot() : ImuSnapshot{};
}

HardwarePanel::~HardwarePanel() {
  if (imu_) imu_->close();
  // Disconnect on the controller's thread (it stops the table), then end the thread.
  QMetaObject::invokeMethod(controller_, &TurntableController::disconnectTable, Qt::BlockingQueuedConnection);
  thread_->quit();
  thread_->wait();
}

TurntableEndpoint HardwarePanel::endpoint() const {
  TurntableEndpoint e;
  e.kind = static_cast<TurntableEndpoint::Kind>(table_kind_->currentIndex());
  e.host = host_->text().trimmed();
  e.port = port_->value();
  e.device = device_->text().trimmed();
  e.baud = baud_->currentText().toInt();
  e.parity = parity_->currentText().at(0);
  e.unit = unit_->value();
  e.profile_file = profile_->text().trimmed();
  return e;
}

void HardwarePanel::onConnectClicked() {
  error_label_->clear();
  connect_button_->setEnabled(false);
  if (connected_) {
    connection_label_->setText("disconnecting (stopping the table first)...");
    QMetaObject::invokeMethod(controller_, &TurntableController::disconnectTable, Qt::QueuedConnection);
  } else {
    connection_label_->setText("connecting...");
    const TurntableEndpoint e = endpoint();
    QMetaObject::invokeMethod(
        controller_, [c = controller_, e] { c->connectTable(e); }, Qt::QueuedConnection);
  }
}

void HardwarePanel::onConnectionChanged(bool connected, const QString& identity) {
  connected_ = connected;
  connect_button_->setEnabled(true);
  connect_button_->setText(connected ? "Disconnect" : "Connect");
  connection_label_->setText(connected ? identity : QStringLiteral("not connected"));
  if (!connected) alarm_ = false;
  updateJogButtons();
  emit eventLogged(connected ? "connect" : "disconnect",
                   connected ? "turntable connected: " + identity : QStringLiteral("turntable disconnected"));
  table_kind_->setEnabled(!connected);
  table_pages_->setEnabled(!connected);
  profile_->setEnabled(!connected);
  if (!connected) {
    for (QLabel* l : {angle_label_, rate_label_, flags_label_, fault_label_}) l->setText("-");
  }
}

void HardwarePanel::onStatus(const TableStatusInfo& info) {
  last_status_ = info;
  angle_label_->setText(QString("%1 deg").arg(info.angle_deg, 0, 'f', 3));
  rate_label_->setText(QString("%1 deg/s").arg(info.rate_deg_s, 0, 'f', 3));
  flags_label_->setText(info.flag_names);
  const bool alarm = (info.flags & (hal::status_bit::kEstop | hal::status_bit::kFault)) != 0;
  flags_label_->setStyleSheet(alarm ? "color: #c00000; font-weight: bold;" : "");
  fault_label_->setText(info.fault);
  if (alarm != alarm_) {
    if (alarm)
      emit eventLogged("fault", "turntable: " + info.flag_names + (info.fault.isEmpty() ? "" : ", " + info.fault));
    if (!alarm && alarm_message_) {
      // The e-stop message is stale once the table reports the alarm cleared.
      error_label_->clear();
      alarm_message_ = false;
    }
    alarm_ = alarm;
    updateJogButtons();
  }
  emit statusUpdated(info);
}

void HardwarePanel::setCampaignRunning(bool running) {
  campaign_running_ = running;
  updateJogButtons();
}

void HardwarePanel::updateJogButtons() {
  const bool jog = connected_ && !campaign_running_;
  move_button_->setEnabled(jog && !alarm_);
  run_button_->setEnabled(jog && !alarm_);
  clear_button_->setEnabled(jog && alarm_);
  stop_button_->setEnabled(connected_);  // stopping is always allowed
  const QString why = !connected_         ? QStringLiteral("connect the turntable first")
                      : campaign_running_ ? QStringLiteral("a campaign owns the table while it runs")
                      : alarm_            ? QStringLiteral("the table is faulted or e-stopped: clear the fault first")
                                          : QString();
  for (QPushButton* b : {move_button_, run_button_}) b->setToolTip(why);
}

QString HardwarePanel::statusText() const {
  return QString("%1 | %2 | %3 | %4")
      .arg(angle_label_->text(), rate_label_->text(), flags_label_->text(), fault_label_->text());
}

void HardwarePanel::emergencyStop() {
  // Off the GUI thread and not queued behind a poll on the controller's thread: the driver's
  // emergencyStop has its own channel and may run concurrently with a blocked call.
  TurntableController* c = controller_;
  QtConcurrent::run([c] { c->emergencyStop(); });
  error_label_->setText("EMERGENCY STOP sent; clear the fault to move again");
  alarm_message_ = true;
}

void HardwarePanel::showImuIntegrity(const hal::ImuIntegrity& i, const QString& source) {
  imu_label_->setText(QString("%1: %2 samples, %3 frames, dropped %4, duplicated %5, out of order %6, incomplete %7, "
                              "CRC errors %8, bad DLC %9, rolling counter %10, bad lines %11, max gap %12 s")
                          .arg(source)
                          .arg(i.samples)
                          .arg(i.frames)
                          .arg(i.dropped_samples)
                          .arg(i.duplicated_samples)
                          .arg(i.out_of_order_samples)
                          .arg(i.incomplete_samples)
                          .arg(i.crc_errors)
                          .arg(i.bad_dlc)
                          .arg(i.rolling_counter_errors)
                          .arg(i.bad_lines)
                          .arg(i.max_gap_s, 0, 'f', 3));
}

}  // namespace nf::ui
