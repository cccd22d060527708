// The Hardware tab's turntable: its connection form, status (with the poll's round trip, the
// Latency button) and jog, and the tab's layout. The IMU box is in hardware_panel_imu.cpp, the
// campaign's devices while a run owns them in hardware_panel_campaign.cpp. The device work is
// TurntableController's and ImuMonitor's (their own threads); what the panel asks them to open is
// the plan's own device config (bench::TurntableConfig, bench::ImuConfig).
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
#include <QScrollArea>
#include <QSettings>
#include <QSpinBox>
#include <QStackedWidget>
#include <QStringList>
#include <QThread>
#include <QTimer>
#include <QVBoxLayout>
#include <QtConcurrent/QtConcurrent>

#include <cmath>
#include <exception>

#include "nf/bench/device_factory.h"
#include "nf/bench/operator_message.h"
#include "nf/bench/poll_latency.h"
#include "nf/core/units.h"
#include "nf/hal/device_url.h"
#include "nf/ui/detail_message.h"

namespace nf::ui {

namespace {
using nf::units::kDegPerRad;
// The table this bench connected to last: its transport and address come back at the next launch.
constexpr const char* kTableTransportKey = "hardware/table_transport";
constexpr const char* kTableHostKey = "hardware/table_host";
constexpr const char* kTablePortKey = "hardware/table_port";
constexpr const char* kTableDeviceKey = "hardware/table_device";
// The rows of the transport choice (and the pages of its address form), in this order.
constexpr int kSimulatedTransport = 0;
constexpr int kRtuTransport = 2;
// The Latency button: polls timed, and the rotation its line fit is costed over (the paper's
// 600-s fine alignment).
constexpr int kLatencyPolls = 100;
constexpr double kLatencyRotationS = 600.0;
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
  // The two columns scroll inside the tab rather than set the window's minimum: with the latency
  // and clock rows they stand a few pixels taller than a 1024x768 screen leaves the tab, and a
  // window taller than its screen hides the status bar and the event log instead.
  auto* content = new QWidget;
  auto* top = new QHBoxLayout(content);
  top->addLayout(left, 1);
  top->addLayout(right, 1);
  auto* scroll = new QScrollArea;
  scroll->setFrameShape(QFrame::NoFrame);
  scroll->setWidgetResizable(true);
  scroll->setWidget(content);
  auto* outer = new QVBoxLayout(this);
  outer->setContentsMargins(0, 0, 0, 0);
  outer->addWidget(scroll);

  updateJogButtons();
  connectTableControls();
  connectImuMonitor();
  connectCampaignDevices();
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
  // The poll's round trip, what a table without a latch costs in heading (docs/bench.md "Timing
  // without a latch"): as `nfbench turntable latency` measures it.
  latency_button_ = new QPushButton("Latency");
  latency_button_->setToolTip(QString("time %1 status polls back to back").arg(kLatencyPolls));
  latency_label_ = new QLabel("-");
  latency_label_->setWordWrap(true);
  latency_label_->setTextInteractionFlags(Qt::TextSelectableByMouse);
  auto* latency_row = new QHBoxLayout;
  latency_row->addWidget(latency_button_, 0, Qt::AlignTop);
  latency_row->addWidget(latency_label_, 1);
  status_form->addRow("Poll", latency_row);
}

void HardwarePanel::onLatency(double median_s, double p99_s, double jitter_s, int spikes, int polls) {
  latency_pending_ = false;
  updateJogButtons();
  bench::RoundTripSummary r;
  r.median_s = median_s;
  r.p99_s = p99_s;
  r.jitter_s = jitter_s;
  // The jog's rate when one is set, else the plan's default: what a rotating trial would turn at.
  const double rate_deg_s = std::abs(rate_field_->value()) > 0.0 ? std::abs(rate_field_->value()) : 10.0;
  const std::size_t fit_polls = static_cast<std::size_t>(kLatencyRotationS / bench::kSteadyPollGapS) + 1;
  const bench::LatencyHeadingCost cost = bench::latencyHeadingCost(r, rate_deg_s / kDegPerRad, fit_polls);
  latency_label_->setText(
      QString("round trip median %1 ms, p99 %2 ms, jitter %3 ms, %4 spike(s) in %5 polls. Without a latch at %6 "
              "deg/s: %7 deg bias on the last sample, %8 deg per poll at its middle, %9 deg with the line fit over "
              "a %10-s rotation")
          .arg(median_s * 1e3, 0, 'f', 2)
          .arg(p99_s * 1e3, 0, 'f', 2)
          .arg(jitter_s * 1e3, 0, 'f', 2)
          .arg(spikes)
          .arg(polls)
          .arg(rate_deg_s, 0, 'g', 4)
          .arg(cost.last_sample_rad * kDegPerRad, 0, 'f', 4)
          .arg(cost.per_poll_rad * kDegPerRad, 0, 'f', 4)
          .arg(cost.fitted_rad * kDegPerRad, 0, 'f', 4)
          .arg(kLatencyRotationS, 0, 'f', 0));
  emit eventLogged("info", "turntable poll latency: " + latency_label_->text());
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
  connect(controller_, &TurntableController::error, this, [this](const DeviceMessage& m) {
    showMessage(m);
    if (latency_pending_) {
      latency_pending_ = false;
      latency_label_->setText("-");
      updateJogButtons();
    }
  });
  connect(controller_, &TurntableController::latencyMeasured, this, &HardwarePanel::onLatency);
  connect(latency_button_, &QPushButton::clicked, this, [this] {
    latency_pending_ = true;
    latency_button_->setEnabled(false);
    latency_label_->setText(QString("timing %1 polls...").arg(kLatencyPolls));
    QMetaObject::invokeMethod(
        controller_, [c = controller_] { c->measureLatency(kLatencyPolls); }, Qt::QueuedConnection);
  });
}

void HardwarePanel::showMessage(const DeviceMessage& m) {
  message_->setMessage(m.sentence, m.detail);
  message_clears_ = m.clears;
  emit eventLogged("error", "turntable: " + m.sentence + (m.detail.isEmpty() ? QString() : " (" + m.detail + ")"));
}

QLabel* HardwarePanel::errorLabel() const {
  return message_->sentenceLabel();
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

void HardwarePanel::setSimulatedTiming(const hal::sim::SimTimingConfig& timing) {
  sim_timing_ = timing;
  QMetaObject::invokeMethod(
      controller_, [c = controller_, timing] { c->setSimulatedTiming(timing); }, Qt::QueuedConnection);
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
        controller_, [c = controller_, config, db = db_path_] { c->connectTable(config, db); }, Qt::QueuedConnection);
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

void HardwarePanel::updateJogButtons() {
  const bool jog = connected_ && !campaign_running_;
  move_button_->setEnabled(jog && !alarm_);
  run_button_->setEnabled(jog && !alarm_);
  clear_button_->setEnabled(jog && alarm_);
  stop_button_->setEnabled(connected_);  // stopping is always allowed
  latency_button_->setEnabled(jog && !latency_pending_);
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

}  // namespace nf::ui
