// The Hardware tab's widgets: the turntable's connection form, status and jog, the IMU monitor's
// form and counters, and the campaign's devices while a run owns them, each box built by its own
// builder. The device work is in TurntableController and ImuMonitor (their own threads and files);
// what the panel asks them to open is the plan's own device config (bench::TurntableConfig,
// bench::ImuConfig).
#include "nf/ui/hardware_panel.h"

#include <QComboBox>
#include <QDoubleSpinBox>
#include <QFileDialog>
#include <QFileInfo>
#include <QFormLayout>
#include <QGridLayout>
#include <QGroupBox>
#include <QHBoxLayout>
#include <QLabel>
#include <QLineEdit>
#include <QProgressBar>
#include <QPushButton>
#include <QSettings>
#include <QSpinBox>
#include <QStackedWidget>
#include <QStringList>
#include <QThread>
#include <QTimer>
#include <QVBoxLayout>
#include <QtConcurrent/QtConcurrent>

#include <exception>

#include "nf/bench/device_factory.h"
#include "nf/bench/operator_message.h"
#include "nf/core/units.h"
#include "nf/hal/device_url.h"
#include "nf/ui/detail_message.h"

namespace nf::ui {

namespace {
using nf::units::kDegPerRad;
/// How often the IMU snapshot is shown.
constexpr int kImuRefreshMs = 200;
/// An IMU link warning stays this long after its counter last grew: long enough to be read, and
/// then it is stale (the condition cleared).
constexpr qint64 kImuTroubleHoldMs = 3000;
// 10 Hz: as fast as a person reads a changing number.
constexpr qint64 kCampaignRedrawMs = 100;
/// Where the IMU profile chosen last is remembered.
constexpr const char* kImuProfileKey = "hardware/imu_profile";
// The table this bench connected to last: its transport and address come back at the next launch.
constexpr const char* kTableTransportKey = "hardware/table_transport";
constexpr const char* kTableHostKey = "hardware/table_host";
constexpr const char* kTablePortKey = "hardware/table_port";
constexpr const char* kTableDeviceKey = "hardware/table_device";
// The rows of the transport choice (and the pages of its address form), in this order.
constexpr int kSimulatedTransport = 0;
constexpr int kRtuTransport = 2;

QString joined(const std::vector<bench::OperatorMessage>& messages, bool details) {
  QStringList parts;
  for (const bench::OperatorMessage& m : messages) parts << QString::fromStdString(details ? m.detail : m.sentence);
  return parts.join("; ");
}
}  // namespace

HardwarePanel::HardwarePanel(bool simulated_default, QWidget* parent) : QWidget(parent) {
  thread_ = new QThread(this);
  thread_->setObjectName("turntable");
  controller_ = new TurntableController;
  controller_->moveToThread(thread_);
  connect(thread_, &QThread::finished, controller_, &QObject::deleteLater);
  thread_->start();

  QGroupBox* table_box = buildTableConnection(simulated_default);
  QGroupBox* imu_box = buildImuConnection();
  buildStatus();
  QGroupBox* jog_box = buildJog();
  message_ = new DetailMessage;

  auto* left = new QVBoxLayout;
  left->addWidget(table_box);
  left->addWidget(status_box_);
  left->addWidget(message_);
  left->addStretch(1);
  auto* right = new QVBoxLayout;
  right->addWidget(jog_box);
  right->addWidget(imu_box);
  right->addStretch(1);
  auto* top = new QHBoxLayout(this);
  top->addLayout(left, 1);
  top->addLayout(right, 1);

  updateJogButtons();
  connectTableControls();
  connectImuMonitor();
}

QGroupBox* HardwarePanel::buildTableConnection(bool simulated_default) {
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
  if (!simulated_default) {
    // --sim means the simulated table whatever was used last; otherwise the last one comes back.
    const QSettings settings;
    const int last = settings.value(kTableTransportKey, -1).toInt();
    if (last >= 0 && last < table_kind_->count()) table_kind_->setCurrentIndex(last);
    if (settings.contains(kTableHostKey)) host_->setText(settings.value(kTableHostKey).toString());
    if (settings.contains(kTablePortKey)) port_->setValue(settings.value(kTablePortKey).toInt());
    if (settings.contains(kTableDeviceKey)) device_->setText(settings.value(kTableDeviceKey).toString());
    // A first launch without --sim and without a table: say that simulation exists.
    auto* hint = new QLabel(
        "No turntable here? Choose <i>Simulated</i> above, or run<br><tt>nfbench-gui --sim</tt> "
        "for a simulated table and IMU throughout, campaigns included.");
    hint->setObjectName("simulation_hint");
    hint->setWordWrap(true);
    table_form->addRow(hint);
  }
  table_pages_->setCurrentIndex(table_kind_->currentIndex());
  // As tall as the transport shown: sized for the largest page (RTU's four rows) the box left a
  // blank under the simulated table's one line, and squeezed the tab's wrapped labels at 1024x768.
  auto fit_pages = [this](int shown) {
    for (int i = 0; i < table_pages_->count(); ++i)
      table_pages_->widget(i)->setSizePolicy(QSizePolicy::Preferred,
                                             i == shown ? QSizePolicy::Preferred : QSizePolicy::Ignored);
    table_pages_->setCurrentIndex(shown);
    table_pages_->updateGeometry();
  };
  fit_pages(table_kind_->currentIndex());
  connect(table_kind_, qOverload<int>(&QComboBox::currentIndexChanged), table_pages_, fit_pages);
  table_form->addRow(table_pages_);
  profile_ = new QLineEdit;
  profile_->setPlaceholderText("default register map (docs/turntable-modbus.md)");
  table_form->addRow("Profile file", profile_);
  auto* connect_row = new QHBoxLayout;
  connect_button_ = new QPushButton("Connect");
  connection_label_ = new QLabel("not connected");
  connection_label_->setWordWrap(true);
  // Connecting runs on the controller's thread and may take seconds (the driver's retries): the
  // bar says it is under way while the window stays usable.
  busy_ = new QProgressBar;
  busy_->setRange(0, 0);
  busy_->setTextVisible(false);
  busy_->setMaximumWidth(80);
  busy_->setMaximumHeight(12);
  busy_->hide();
  connect_row->addWidget(connect_button_);
  connect_row->addWidget(busy_);
  connect_row->addWidget(connection_label_, 1);
  table_form->addRow(connect_row);

  return table_box;
}

// The panel's own IMU monitor; a campaign opens its plan's IMU itself.
QGroupBox* HardwarePanel::buildImuConnection() {
  auto* imu_box = new QGroupBox("IMU connection");
  auto* imu_form = new QFormLayout(imu_box);
  // One line, and only the address field of the chosen source: at 1280x800 the
  // three fields, a two-line note and a wrapped status did not fit beside the
  // jog box and were cut off.
  // One line at 1024 px too: on two, beside the jog box, the tab's wrapped lines were squeezed.
  auto* imu_note = new QLabel("Monitor only: a campaign opens its plan's own IMU (disconnect first).");
  imu_note->setWordWrap(true);
  imu_note->setStyleSheet("color: #555555;");
  imu_form->addRow(imu_note);
  imu_kind_ = new QComboBox;
  // The plan's IMU kinds by their plan names; the address stack below is in the same order.
  for (bench::ImuKind k :
       {bench::ImuKind::kSimulated, bench::ImuKind::kSocketCan, bench::ImuKind::kSlcan, bench::ImuKind::kCandump}) {
    imu_kind_->addItem(QString::fromStdString(std::string(bench::imuKindName(k))), static_cast<int>(k));
  }
  imu_kind_->setCurrentIndex(0);
  imu_interface_ = new QLineEdit("can0");
  imu_interface_->setToolTip("SocketCAN interface, e.g. can0");
  imu_port_ = new QLineEdit("/dev/ttyACM0");
  imu_port_->setToolTip("SLCAN adapter: a serial port, or tcp://HOST:PORT");
  imu_file_ = new QLineEdit;
  imu_file_->setPlaceholderText("candump -l log to replay");
  // Same order as imu_kind_'s items.
  auto* imu_address = imu_address_ = new QStackedWidget;
  imu_address->addWidget(new QLabel("in-process, CAN frames over a socketpair"));
  imu_address->addWidget(imu_interface_);
  imu_address->addWidget(imu_port_);
  imu_address->addWidget(imu_file_);
  imu_form->addRow("Source", imu_kind_);
  imu_form->addRow("Address", imu_address);
  imu_profile_ = new QLineEdit(QSettings().value(kImuProfileKey).toString());
  imu_profile_->setPlaceholderText("native protocol (docs/can-imu-protocol.md)");
  imu_profile_->setToolTip("An IMU profile (docs/imu-profiles.md): the IMU's CAN protocol through a DBC file");
  imu_profile_button_ = new QPushButton("Choose...");
  auto* imu_profile_row = new QHBoxLayout;
  imu_profile_row->addWidget(imu_profile_, 1);
  imu_profile_row->addWidget(imu_profile_button_);
  imu_form->addRow("Profile", imu_profile_row);
  imu_profile_error_ = new QLabel;
  imu_profile_error_->setWordWrap(true);
  imu_profile_error_->setStyleSheet("color: #b00020;");
  imu_profile_error_->hide();
  imu_form->addRow(imu_profile_error_);
  connect(imu_profile_, &QLineEdit::editingFinished, this, [this] { checkImuProfile(true); });
  connect(imu_profile_button_, &QPushButton::clicked, this, [this] {
    const QString start = imu_profile_->text().trimmed();
    const QString path = QFileDialog::getOpenFileName(this, "IMU profile", QFileInfo(start).path(),
                                                      "IMU profiles (*.json);;All files (*)");
    if (path.isEmpty()) return;
    imu_profile_->setText(path);
    checkImuProfile(true);
  });
  imu_connect_button_ = new QPushButton("Connect IMU");
  // Opening a serial port or a TCP adapter may take a while (on the monitor's thread).
  imu_busy_ = new QProgressBar;
  imu_busy_->setRange(0, 0);
  imu_busy_->setTextVisible(false);
  imu_busy_->setMaximumWidth(80);
  imu_busy_->setMaximumHeight(12);
  imu_busy_->hide();
  auto* imu_connect_row = new QHBoxLayout;
  imu_connect_row->addWidget(imu_connect_button_, 1);
  imu_connect_row->addWidget(imu_busy_);
  imu_form->addRow(imu_connect_row);
  imu_live_label_ = new QLabel("not connected");
  imu_live_label_->setWordWrap(true);
  imu_form->addRow(imu_live_label_);
  imu_label_ = new QLabel("no IMU data yet");
  imu_label_->setWordWrap(true);
  imu_form->addRow(imu_label_);
  imu_message_ = new DetailMessage;
  imu_form->addRow(imu_message_);
  auto update_imu_fields = [this] {
    imu_address_->setCurrentIndex(imu_kind_->currentIndex());
    const bench::ImuKind k = imuKind();
    imu_interface_->setEnabled(k == bench::ImuKind::kSocketCan);
    imu_port_->setEnabled(k == bench::ImuKind::kSlcan);
    imu_file_->setEnabled(k == bench::ImuKind::kCandump);
  };
  connect(imu_kind_, &QComboBox::currentTextChanged, this, update_imu_fields);
  update_imu_fields();
  if (!imu_profile_->text().isEmpty()) checkImuProfile(false);  // a remembered file gone bad says so

  return imu_box;
}

void HardwarePanel::connectImuMonitor() {
  campaign_flush_ = new QTimer(this);
  campaign_flush_->setSingleShot(true);
  connect(campaign_flush_, &QTimer::timeout, this, [this] {
    if (campaign_running_ && campaign_pending_) drawCampaignDevices(*campaign_pending_);
  });
  imu_timer_ = new QTimer(this);
  imu_timer_->setInterval(kImuRefreshMs);
  imu_ = new ImuMonitor(this);
  connect(imu_, &ImuMonitor::openFailed, this, &HardwarePanel::onImuOpenFailed);
  connect(imu_, &ImuMonitor::opened, this, [this](int session, const QString&) {
    if (session == imu_->session()) imu_busy_->hide();
  });
  connect(imu_timer_, &QTimer::timeout, this, &HardwarePanel::refreshImu);
  connect(imu_connect_button_, &QPushButton::clicked, this, &HardwarePanel::onImuConnectClicked);
}

void HardwarePanel::buildStatus() {
  status_box_ = new QGroupBox("Turntable status");
  auto* status_form = new QFormLayout(status_box_);
  status_source_label_ = new QLabel("this panel's connection");
  status_source_label_->setWordWrap(true);
  status_source_label_->setStyleSheet("color: #555555;");
  status_form->addRow(status_source_label_);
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
}

QGroupBox* HardwarePanel::buildJog() {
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
      "QPushButton { background: #c00000; color: "
      "white; font-weight: bold; padding: 10px; }"
      "QPushButton:pressed { background: #800000; }");
  jog->addWidget(estop_button_, 3, 0, 1, 3);
  jog_reason_label_ = new QLabel;
  jog_reason_label_->setWordWrap(true);
  jog_reason_label_->setStyleSheet("color: #555555;");
  jog->addWidget(jog_reason_label_, 4, 0, 1, 3);

  return jog_box;
}

void HardwarePanel::connectTableControls() {
  connect(connect_button_, &QPushButton::clicked, this, &HardwarePanel::onConnectClicked);
  // A refused command's message stays until the operator's next command.
  auto commanded = [this] {
    if (message_clears_ == DeviceMessage::Clears::kOnOperatorAction) message_->clear();
  };
  connect(move_button_, &QPushButton::clicked, this, [this, commanded] {
    commanded();
    const double a = angle_field_->value();
    emit operatorAction(QString("turntable: move to %1 deg").arg(a));
    QMetaObject::invokeMethod(
        controller_, [c = controller_, a] { c->moveTo(a); }, Qt::QueuedConnection);
  });
  connect(run_button_, &QPushButton::clicked, this, [this, commanded] {
    commanded();
    const double r = rate_field_->value();
    emit operatorAction(QString("turntable: run at %1 deg/s").arg(r));
    QMetaObject::invokeMethod(
        controller_, [c = controller_, r] { c->runAtRate(r); }, Qt::QueuedConnection);
  });
  connect(stop_button_, &QPushButton::clicked, this, [this, commanded] {
    commanded();
    emit operatorAction("turntable: stop");
    QMetaObject::invokeMethod(controller_, &TurntableController::stop, Qt::QueuedConnection);
  });
  connect(clear_button_, &QPushButton::clicked, this, [this, commanded] {
    commanded();
    emit operatorAction("turntable: clear fault");
    QMetaObject::invokeMethod(controller_, &TurntableController::clearFault, Qt::QueuedConnection);
  });
  connect(estop_button_, &QPushButton::clicked, this, &HardwarePanel::emergencyStop);
  connect(controller_, &TurntableController::connectionChanged, this, &HardwarePanel::onConnectionChanged);
  connect(controller_, &TurntableController::status, this, &HardwarePanel::onStatus);
  connect(controller_, &TurntableController::error, this, &HardwarePanel::showMessage);
}

void HardwarePanel::showMessage(const DeviceMessage& m) {
  message_->setMessage(m.sentence, m.detail);
  message_clears_ = m.clears;
  emit eventLogged("error", "turntable: " + m.sentence + (m.detail.isEmpty() ? QString() : " (" + m.detail + ")"));
}

QLabel* HardwarePanel::errorLabel() const {
  return message_->sentenceLabel();
}

bool HardwarePanel::checkImuProfile(bool log) {
  const QString path = imu_profile_->text().trimmed();
  if (path.isEmpty()) {
    imu_profile_loaded_.reset();
    imu_profile_error_->hide();
    QSettings().setValue(kImuProfileKey, QString());
    return true;
  }
  // A file edited since it was loaded is read again at every connect.
  bench::ImuConfig c;
  c.profile = path.toStdString();
  bench::ImuNames names;
  names.profile = "IMU profile";
  try {
    imu_profile_loaded_ = bench::loadImuProfile(c, "", names);
  } catch (const std::exception& e) {
    // Once per error: leaving the field and then connecting would say it twice.
    const QString line = QString::fromStdString(e.what());
    const bool repeated = imu_profile_error_->isVisibleTo(this) && imu_profile_error_->text() == line;
    imu_profile_loaded_.reset();
    imu_profile_error_->setText(line);
    imu_profile_error_->show();
    if (log && !repeated) emit eventLogged("error", line);
    return false;
  }
  imu_profile_error_->hide();
  QSettings().setValue(kImuProfileKey, path);
  return true;
}

void HardwarePanel::onImuConnectClicked() {
  if (imu_->isActive()) {
    imu_->close();
    showImuIdle("not connected");
    return;
  }
  bench::ImuConfig c;  // the SLCAN bit rate is the plan's default: the panel has no field for it
  c.kind = imuKind();
  c.interface = imu_interface_->text().trimmed().toStdString();
  c.port = imu_port_->text().trimmed().toStdString();
  c.file = imu_file_->text().trimmed().toStdString();
  if (!checkImuProfile(true)) return;
  // Opened on the monitor's thread (a serial port or a TCP adapter may take a
  // while); a failure comes back as openFailed.
  imu_->open(c, imu_profile_loaded_);
  imu_message_->clear();
  imu_previous_ = hal::ImuIntegrity{};
  imu_live_label_->setText("connecting...");
  imu_busy_->show();
  imu_connect_button_->setText("Disconnect IMU");
  imu_kind_->setEnabled(false);
  imu_profile_->setEnabled(false);
  imu_profile_button_->setEnabled(false);
  imu_timer_->start();
}

void HardwarePanel::onImuOpenFailed(int session, const QString& sentence, const QString& detail) {
  if (session != imu_->session()) return;  // an earlier open, already closed and replaced
  imu_->close();
  showImuIdle("not connected");
  imu_message_->setMessage("cannot open the IMU: " + sentence, detail);
  emit eventLogged("error", "IMU: cannot open: " + sentence + (detail.isEmpty() ? QString() : " (" + detail + ")"));
}

void HardwarePanel::showImuIdle(const QString& text) {
  imu_busy_->hide();
  imu_timer_->stop();
  imu_connect_button_->setText("Connect IMU");
  imu_live_label_->setText(text);
  imu_kind_->setEnabled(true);
  imu_profile_->setEnabled(true);
  imu_profile_button_->setEnabled(true);
}

void HardwarePanel::refreshImu() {
  const ImuSnapshot s = imu_->snapshot();
  if (!s.open) return;  // still opening
  // While a campaign runs the box shows the campaign's IMU; this monitor goes on reading.
  if (campaign_running_) return;
  if (!s.error.isEmpty()) {
    if (imu_message_->sentence() != s.error) imu_message_->setMessage(s.error, s.error_detail);
  } else {
    showImuTrouble(imu_previous_, s.integrity);
  }
  imu_previous_ = s.integrity;
  QString live = s.identity + QString(": t %1 s, gyro %2 %3 %4 deg/s, acc %5 %6 %7 m/s²")
                                  .arg(s.t_s, 0, 'f', 2)
                                  .arg(s.gyro_deg_s[0], 0, 'f', 4)
                                  .arg(s.gyro_deg_s[1], 0, 'f', 4)
                                  .arg(s.gyro_deg_s[2], 0, 'f', 4)
                                  .arg(s.acc_m_s2[0], 0, 'f', 3)
                                  .arg(s.acc_m_s2[1], 0, 'f', 3)
                                  .arg(s.acc_m_s2[2], 0, 'f', 3);
  if (s.ended) live += " (end of stream)";
  imu_live_label_->setText(live);
  showImuIntegrity(s.integrity, "this panel's IMU");
}

ImuSnapshot HardwarePanel::imuSnapshot() const {
  return imu_->snapshot();
}

HardwarePanel::~HardwarePanel() {
  imu_->close();
  // Disconnect on the controller's thread (it stops the table), then end the
  // thread.
  QMetaObject::invokeMethod(controller_, &TurntableController::disconnectTable, Qt::BlockingQueuedConnection);
  thread_->quit();
  thread_->wait();
}

bench::TurntableConfig HardwarePanel::tableConfig() const {
  bench::TurntableConfig c;
  c.profile = profile_->text().trimmed().toStdString();
  if (table_kind_->currentIndex() == kSimulatedTransport) {
    c.kind = bench::TurntableKind::kSimulated;  // in-process: its url is not used
    return c;
  }
  c.kind = bench::TurntableKind::kModbus;
  hal::ModbusUrl u;
  if (table_kind_->currentIndex() == kRtuTransport) {
    u.transport = hal::ModbusUrl::Transport::kRtu;
    u.device = device_->text().trimmed().toStdString();
    u.baud = baud_->currentText().toInt();
    u.parity = parity_->currentText().at(0).toLatin1();
  } else {
    u.host = host_->text().trimmed().toStdString();
    u.port = port_->value();
  }
  u.unit = unit_->value();
  c.url = u.toString();
  return c;
}

bench::ImuKind HardwarePanel::imuKind() const {
  return static_cast<bench::ImuKind>(imu_kind_->currentData().toInt());
}

void HardwarePanel::onConnectClicked() {
  message_->clear();
  connect_button_->setEnabled(false);
  connect_pending_ = true;
  busy_->show();
  if (connected_) {
    connection_label_->setText("disconnecting (stopping the table first)...");
    QMetaObject::invokeMethod(controller_, &TurntableController::disconnectTable, Qt::QueuedConnection);
  } else {
    const bench::TurntableConfig config = tableConfig();
    connection_label_->setText(config.kind == bench::TurntableKind::kSimulated
                                   ? QString("connecting...")
                                   : "connecting to " + QString::fromStdString(config.url) + "...");
    QMetaObject::invokeMethod(
        controller_, [c = controller_, config] { c->connectTable(config); }, Qt::QueuedConnection);
  }
}

void HardwarePanel::onConnectionChanged(bool connected, const QString& identity) {
  const bool was_connected = connected_;
  if (connected) {
    QSettings settings;
    settings.setValue(kTableTransportKey, table_kind_->currentIndex());
    settings.setValue(kTableHostKey, host_->text().trimmed());
    settings.setValue(kTablePortKey, port_->value());
    settings.setValue(kTableDeviceKey, device_->text().trimmed());
  }
  connected_ = connected;
  connect_pending_ = false;
  busy_->hide();
  connect_button_->setText(connected ? "Disconnect" : "Connect");
  connection_label_->setText(connected ? identity : QStringLiteral("not connected"));
  identity_ = connected ? identity : QString();
  if (!connected) alarm_ = false;
  updateJogButtons();
  // A connect that failed was never a connection: its error line says why, no "disconnected" before it.
  if (connected || was_connected) {
    emit eventLogged(connected ? "connect" : "disconnect",
                     connected ? "turntable connected: " + identity : QStringLiteral("turntable disconnected"));
  }
  table_kind_->setEnabled(!connected);
  table_pages_->setEnabled(!connected);
  profile_->setEnabled(!connected);
  if (!connected && !campaign_running_) {
    for (QLabel* l : {angle_label_, rate_label_, flags_label_, fault_label_}) l->setText("-");
  }
  if (!campaign_running_) showOwnSource();
}

void HardwarePanel::showOwnSource() {
  status_box_->setTitle("Turntable status");
  status_source_label_->setText(connected_ ? "this panel's connection" : "this panel's connection: not connected");
}

void HardwarePanel::showStatus(const hal::TurntableStatus& s) {
  angle_label_->setText(QString("%1 deg").arg(s.position * kDegPerRad, 0, 'f', 3));
  rate_label_->setText(QString("%1 deg/s").arg(s.rate * kDegPerRad, 0, 'f', 3));
  flags_label_->setText(flagNames(s.flags));
  const bool alarm = s.has(hal::status_bit::kEstop) || s.has(hal::status_bit::kFault);
  flags_label_->setStyleSheet(alarm ? "color: #c00000; font-weight: bold;" : "");
  fault_label_->setText(QString::fromLatin1(hal::toString(s.fault)));
}

void HardwarePanel::onStatus(const TableStatusInfo& info) {
  last_status_ = info;
  const bool alarm = (info.flags & (hal::status_bit::kEstop | hal::status_bit::kFault)) != 0;
  if (!campaign_running_) {
    angle_label_->setText(QString("%1 deg").arg(info.angle_deg, 0, 'f', 3));
    rate_label_->setText(QString("%1 deg/s").arg(info.rate_deg_s, 0, 'f', 3));
    flags_label_->setText(info.flag_names);
    flags_label_->setStyleSheet(alarm ? "color: #c00000; font-weight: bold;" : "");
    fault_label_->setText(info.fault);
  }
  // A message is stale once its condition is gone: the link's trouble when a poll answers, a
  // refusal for a latched fault when the table reports it cleared.
  if (!message_->isEmpty() && (message_clears_ == DeviceMessage::Clears::kWhenPollSucceeds ||
                               (!alarm && message_clears_ == DeviceMessage::Clears::kWhenAlarmClears))) {
    message_->clear();
  }
  if (alarm != alarm_) {
    if (alarm) {
      emit eventLogged("fault", "turntable: " + info.alarm + " (" + info.flag_names +
                                    (info.fault.isEmpty() ? "" : ", " + info.fault) + ")");
      // The table's own alarm, unless a message already says more (the e-stop just sent, a refusal).
      if (message_->isEmpty()) {
        message_->setMessage(info.alarm);
        message_clears_ = DeviceMessage::Clears::kWhenAlarmClears;
      }
    }
    alarm_ = alarm;
    updateJogButtons();
  }
  emit statusUpdated(info);
}

void HardwarePanel::showCampaignDevices(const ProgressInfo& info) {
  if (!campaign_running_ || !info.devices.known) return;
  // A new trial is drawn at once: its counters restart, and the change is the news.
  if (info.index == campaign_trial_ && campaign_drawn_clock_.isValid() &&
      campaign_drawn_clock_.elapsed() < kCampaignRedrawMs) {
    campaign_pending_ = info;
    if (!campaign_flush_->isActive()) {
      campaign_flush_->start(static_cast<int>(kCampaignRedrawMs - campaign_drawn_clock_.elapsed()));
    }
    return;
  }
  drawCampaignDevices(info);
}

void HardwarePanel::drawCampaignDevices(const ProgressInfo& info) {
  campaign_drawn_clock_.start();
  campaign_pending_.reset();
  const CampaignDevices& d = info.devices;
  QString source = "the campaign's turntable (read-only): " + d.table_identity;
  if (d.simulated) {
    source +=
        d.speed > 0.0 ? QString(", simulated at %1× wall time").arg(d.speed) : QString(", simulated at speed max");
  }
  if (!d.in_trial) source += " — between trials, as the last trial left it";
  status_source_label_->setText(source);
  if (d.has_table_status) showStatus(d.table);
  imu_live_label_->setText(QString("the campaign's IMU: %1 at %2 Hz").arg(d.imu_identity).arg(d.imu_rate_hz));
  showImuIntegrity(d.imu_integrity, QString("campaign trial %1").arg(info.index + 1));
  if (info.index != campaign_trial_) {
    // A new trial opens its own stream (its counters start at 0).
    campaign_trial_ = info.index;
    imu_previous_ = hal::ImuIntegrity{};
  }
  showImuTrouble(imu_previous_, d.imu_integrity);
  imu_previous_ = d.imu_integrity;
}

void HardwarePanel::showImuTrouble(const hal::ImuIntegrity& before, const hal::ImuIntegrity& now) {
  const std::vector<bench::OperatorMessage> trouble = bench::explainImuIntegrity(before, now);
  if (!trouble.empty()) {
    imu_message_->setMessage(joined(trouble, false), joined(trouble, true));
    imu_trouble_clock_.start();
  } else if (!imu_message_->isEmpty() && imu_trouble_clock_.isValid() &&
             imu_trouble_clock_.elapsed() > kImuTroubleHoldMs) {
    imu_message_->clear();
    imu_trouble_clock_.invalidate();
  }
}

void HardwarePanel::setCampaignRunning(bool running) {
  if (running == campaign_running_) return;
  campaign_running_ = running;
  campaign_trial_ = -1;
  campaign_flush_->stop();
  campaign_pending_.reset();
  campaign_drawn_clock_.invalidate();
  QMetaObject::invokeMethod(
      controller_, [c = controller_, running] { c->setPolling(!running); }, Qt::QueuedConnection);
  imu_previous_ = hal::ImuIntegrity{};
  if (running) {
    status_box_->setTitle("Turntable status: the campaign's table");
    status_source_label_->setText("the campaign's turntable (read-only): waiting for its first trial");
    for (QLabel* l : {angle_label_, rate_label_, flags_label_, fault_label_}) l->setText("-");
    imu_live_label_->setText("the campaign's IMU: waiting for its first trial");
  } else {
    // Back to the panel's own connection (the campaign's devices are closed now).
    showOwnSource();
    if (connected_) {
      onStatus(last_status_);
    } else {
      for (QLabel* l : {angle_label_, rate_label_, flags_label_, fault_label_}) l->setText("-");
    }
    imu_live_label_->setText(imu_->isActive() ? QString("reading this panel's IMU...") : QString("not connected"));
  }
  updateJogButtons();
}

void HardwarePanel::updateJogButtons() {
  const bool jog = connected_ && !campaign_running_;
  move_button_->setEnabled(jog && !alarm_);
  run_button_->setEnabled(jog && !alarm_);
  clear_button_->setEnabled(jog && alarm_);
  stop_button_->setEnabled(connected_);  // stopping is always allowed
  const QString why = campaign_running_ ? QStringLiteral("a campaign owns the table while it runs")
                      : !connected_     ? QStringLiteral("connect the turntable first")
                      : alarm_          ? QStringLiteral("the table is faulted or e-stopped: clear the fault first")
                                        : QString();
  for (QPushButton* b : {move_button_, run_button_}) b->setToolTip(why);
  jog_reason_label_->setText(why.isEmpty() ? QString()
                             : campaign_running_ && connected_
                                 ? "Jog is off: " + why + " (Stop and the e-stop still act)."
                                 : "Jog is off: " + why + ".");
  jog_reason_label_->setVisible(!why.isEmpty());
  // The panel's own connection is made outside a campaign: during one, its table may be the
  // campaign's, and the tab shows the campaign's devices anyway.
  if (!connect_pending_) connect_button_->setEnabled(connected_ || !campaign_running_);
  connect_button_->setToolTip(campaign_running_ && !connected_ ? "connect after the campaign: it owns the devices"
                                                               : QString());
}

QString HardwarePanel::statusText() const {
  return QString("%1 | %2 | %3 | %4")
      .arg(angle_label_->text(), rate_label_->text(), flags_label_->text(), fault_label_->text());
}

void HardwarePanel::emergencyStop() {
  // Off the GUI thread and not queued behind a poll on the controller's thread:
  // the driver's emergencyStop has its own channel and may run concurrently
  // with a blocked call.
  TurntableController* c = controller_;
  QtConcurrent::run([c] { c->emergencyStop(); });
  if (connected_) {
    message_->setMessage("EMERGENCY STOP sent: clear the fault to move again");
    message_clears_ = DeviceMessage::Clears::kWhenAlarmClears;
  } else {
    // This panel drives no table: the stop went to the campaign's, and there is no fault to clear here.
    message_->setMessage(campaign_running_ ? "EMERGENCY STOP sent to the campaign's table (this panel is not "
                                             "connected)"
                                           : "EMERGENCY STOP sent (this panel is not connected to a table)");
    message_clears_ = DeviceMessage::Clears::kOnOperatorAction;
  }
}

void HardwarePanel::showImuIntegrity(const hal::ImuIntegrity& i, const QString& source) {
  imu_label_->setText(QString("%1: %2 samples, %3 frames, dropped %4, "
                              "duplicated %5, out of order %6, incomplete %7, "
                              "CRC errors %8, bad DLC %9, rolling counter %10, "
                              "bad lines %11, max gap %12 s")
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
