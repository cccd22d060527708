// The Hardware tab's IMU box: the panel's own IMU monitor (its source, address and profile, the
// live sample, the clock's rate error against the host's and the integrity counters). The reading
// is ImuMonitor's, on its own thread; a campaign opens its plan's IMU itself
// (hardware_panel_campaign.cpp shows it).
#include <QComboBox>
#include <QFileDialog>
#include <QFileInfo>
#include <QFormLayout>
#include <QGroupBox>
#include <QHBoxLayout>
#include <QLabel>
#include <QLineEdit>
#include <QProgressBar>
#include <QPushButton>
#include <QSettings>
#include <QStackedWidget>
#include <QStringList>
#include <QTimer>

#include <cmath>
#include <exception>

#include "nf/bench/device_factory.h"
#include "nf/bench/operator_message.h"
#include "nf/ui/detail_message.h"
#include "nf/ui/hardware_panel.h"

namespace nf::ui {

namespace {
/// How often the IMU snapshot is shown.
constexpr int kImuRefreshMs = 200;
/// An IMU link warning stays this long after its counter last grew: long enough to be read, and
/// then it is stale (the condition cleared).
constexpr qint64 kImuTroubleHoldMs = 3000;
/// Where the IMU profile chosen last is remembered.
constexpr const char* kImuProfileKey = "hardware/imu_profile";

QString joined(const std::vector<bench::OperatorMessage>& messages, bool details) {
  QStringList parts;
  for (const bench::OperatorMessage& m : messages) parts << QString::fromStdString(details ? m.detail : m.sentence);
  return parts.join("; ");
}
}  // namespace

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
  // The IMU's oscillator against the host's clock, as a bench without a latch estimates it for
  // every trial (docs/bench.md "Timing without a latch").
  imu_clock_label_ = new QLabel("-");
  imu_clock_label_->setWordWrap(true);
  imu_clock_label_->setTextInteractionFlags(Qt::TextSelectableByMouse);
  imu_form->addRow("Clock", imu_clock_label_);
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
  imu_->open(c, imu_profile_loaded_, sim_timing_);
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
  imu_clock_label_->setText("-");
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
  if (std::isnan(s.clock_ppm)) {
    imu_clock_label_->setText("rate error against the host's clock: not known (no receive times yet, or a replay)");
  } else {
    imu_clock_label_->setText(QString("rate error against the host's clock %1 ppm, %2 resync(s)%3")
                                  .arg(s.clock_ppm, 0, 'f', 2)
                                  .arg(s.clock_resyncs)
                                  .arg(s.clock_resync.isEmpty() ? QString() : " (last: " + s.clock_resync + ")"));
  }
  showImuIntegrity(s.integrity, "this panel's IMU");
}

ImuSnapshot HardwarePanel::imuSnapshot() const {
  return imu_->snapshot();
}

bench::ImuKind HardwarePanel::imuKind() const {
  return static_cast<bench::ImuKind>(imu_kind_->currentData().toInt());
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
