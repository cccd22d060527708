// The Hardware tab while a campaign runs: the campaign owns the devices, so the status and IMU
// boxes show what its trials read (from the runner's progress, redrawn at most at 10 Hz) and the
// jog is off; afterwards the panel's own connection again.
#include <QGroupBox>
#include <QLabel>
#include <QTimer>

#include <optional>
#include <utility>

#include "nf/ui/detail_message.h"
#include "nf/ui/hardware_panel.h"

namespace nf::ui {

namespace {
// 10 Hz: as fast as a person reads a changing number.
constexpr qint64 kCampaignRedrawMs = 100;
}  // namespace

void HardwarePanel::connectCampaignDevices() {
  campaign_flush_ = new QTimer(this);
  campaign_flush_->setSingleShot(true);
  connect(campaign_flush_, &QTimer::timeout, this, [this] {
    if (!campaign_running_ || !campaign_pending_) return;
    // Taken out first: drawing clears the pending progress, which a reference into it would
    // outlive (the table's identity read from freed memory, a crash at the end of a fast run).
    const ProgressInfo pending = *std::exchange(campaign_pending_, std::nullopt);
    drawCampaignDevices(pending);
  });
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
    imu_clock_label_->setText("the campaign's: in each trial's timing record (Results tab, Timing)");
  } else {
    // Back to the panel's own connection (the campaign's devices are closed now).
    showOwnSource();
    if (connected_) {
      onStatus(last_status_);
    } else {
      for (QLabel* l : {angle_label_, rate_label_, flags_label_, fault_label_}) l->setText("-");
    }
    imu_live_label_->setText(imu_->isActive() ? QString("reading this panel's IMU...") : QString("not connected"));
    imu_clock_label_->setText("-");
  }
  updateJogButtons();
}

}  // namespace nf::ui
