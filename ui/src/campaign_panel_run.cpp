// The campaign tab's run display: started, progress with its ETA (held time left out), each
// trial's row, the end banner and the stop reason in operator words. The other half of
// CampaignPanel; the editor is in campaign_panel.cpp.
#include <QLabel>
#include <QProgressBar>
#include <QPushButton>

#include <cmath>

#include "nf/bench/operator_message.h"
#include "nf/ui/campaign_panel.h"
#include "nf/ui/detail_message.h"

namespace nf::ui {

namespace {

QString clock(double s) {
  if (s < 0) return "--:--:--";
  const long t = std::lround(s);
  return QString("%1:%2:%3")
      .arg(t / 3600, 2, 10, QChar('0'))
      .arg((t / 60) % 60, 2, 10, QChar('0'))
      .arg(t % 60, 2, 10, QChar('0'));
}

}  // namespace

void CampaignPanel::onStarted(bool resume) {
  // The worker's "started" arrives after the window's own call: the queue is set up once.
  if (running_) return;
  running_ = true;
  paused_ = false;
  held_ = false;
  held_total_s_ = 0.0;
  frozen_eta_s_ = last_eta_s_ = -1.0;
  run_clock_.start();
  if (plan_) {
    if (resume) {
      queue_->resumePlan(*plan_);
    } else {
      queue_->setPlan(*plan_);
    }
  }
  progress_->setValue(0);
  progress_label_->setText(resume ? "resuming..." : "starting...");
  stop_message_->clear();
  banner_label_->hide();
  log_label_->clear();
  updateButtons();
  emit pauseStateChanged(false, false);
}

QString CampaignPanel::progressText(const ProgressInfo& info, double eta_s) const {
  // The label is rich text (PAUSED is bold), where runs of spaces collapse: "·" separates.
  return QString("trial %1 of %2: %3 at %4 deg, %5 %6% · finished %7 · ETA %8")
      .arg(info.position)
      .arg(info.total)
      .arg(info.algorithm)
      .arg(info.azimuth_deg, 0, 'f', 1)
      .arg(info.phase)
      .arg(100.0 * info.trial_fraction, 0, 'f', 0)
      .arg(info.finished)
      .arg(clock(eta_s));
}

void CampaignPanel::onProgress(const ProgressInfo& info) {
  queue_->onProgress(info);
  const double done = info.total > 0 ? (info.finished + info.trial_fraction) / info.total : 0.0;
  if (info.state == bench::RunProgress::State::kPaused) {
    if (!held_) {
      held_ = true;
      held_clock_.start();
      frozen_eta_s_ = last_eta_s_;
    }
    progress_label_->setText(QString("<b>PAUSED</b> before trial %1 of %2 (%3 at %4 deg) · finished %5 · "
                                     "ETA %6 (frozen while paused) · Resume (Ctrl+P) continues")
                                 .arg(info.position)
                                 .arg(info.total)
                                 .arg(info.algorithm)
                                 .arg(info.azimuth_deg, 0, 'f', 1)
                                 .arg(info.finished)
                                 .arg(clock(frozen_eta_s_)));
    emit pauseStateChanged(true, true);
    return;
  }
  progress_->setValue(static_cast<int>(std::lround(1000.0 * std::min(1.0, done))));
  // The runner's ETA is its run time per trial done × trials left, and its run time includes the
  // time held: take the held share out, or every pause would lengthen the estimate.
  double eta = info.eta_s;
  const double elapsed_s = run_clock_.isValid() ? run_clock_.elapsed() / 1000.0 : 0.0;
  if (eta > 0 && held_total_s_ > 0 && elapsed_s > held_total_s_) eta *= (elapsed_s - held_total_s_) / elapsed_s;
  last_eta_s_ = eta;
  QString text = progressText(info, eta);
  if (paused_) text += " · (pausing before the next trial)";
  progress_label_->setText(text);
}

void CampaignPanel::onTrialDone(const TrialDoneInfo& info) {
  queue_->onTrialDone(info);
}

void CampaignPanel::onFinished(bool completed, const bench::StopCause& stop,
                               const std::shared_ptr<const bench::StoredReport>& report) {
  running_ = false;
  paused_ = false;
  held_ = false;
  if (report) queue_->setReport(*report);
  // The runner's last notice ("resuming campaign 2") belonged to the run; it is over.
  log_label_->clear();
  if (completed) progress_->setValue(1000);
  if (completed) {
    progress_label_->setText(QString("campaign %1 completed").arg(report ? report->campaign_id : 0));
    stop_message_->clear();
  } else {
    // Why, in the operator's words; the runner's own reason (the driver's text) behind Details….
    const bench::OperatorMessage why = bench::explainStopCause(stop, tableSimulated());
    progress_label_->setText("<b>stopped</b> (Start resumes it):");
    stop_message_->setMessage(QString::fromStdString(why.sentence), QString::fromStdString(why.detail));
  }
  if (report && !report->units.empty()) {
    // Several units: each has its own verdict (a unit that fails fails alone), worst colour first.
    QStringList parts;
    QStringList tips;
    QString colour = "#008000";
    for (const bench::UnitReport& u : report->units) {
      const bench::CampaignVerdict& v = u.verdict;
      const QString c = v.fail > 0 || !completed ? "#b00000" : v.marginal > 0 ? "#a06000" : "#008000";
      if (c == "#b00000" || (c == "#a06000" && colour == "#008000")) colour = c;
      const QString name = QString("unit %1 (%2)").arg(u.unit.unit + 1).arg(QString::fromStdString(u.unit.serial));
      parts << QString("%1 <span style='color:%2'><b>%3</b></span>")
                   .arg(name.toHtmlEscaped(), c, QString::fromStdString(v.word).toHtmlEscaped());
      tips << name + ": " + QString::fromStdString(v.word) + " — " +
                  QString::fromStdString(bench::campaignVerdictCounts(v));
    }
    banner_label_->setText(QString("<b>Campaign %1</b>, %2 units: %3")
                               .arg(report->campaign_id)
                               .arg(report->units.size())
                               .arg(parts.join(" · ")));
    banner_label_->setStyleSheet(QString("QLabel { border: 2px solid %1; padding: 4px; }").arg(colour));
    banner_label_->setToolTip(tips.join("\n"));
    banner_label_->show();
  } else if (report) {
    const bench::CampaignVerdict v = bench::campaignVerdict(report->report, completed);
    const QString colour = v.fail > 0 || !completed ? "#b00000" : v.marginal > 0 ? "#a06000" : "#008000";
    // "Campaign 3: PASS" in bold, the counts after it: the same line every report carries.
    const QString head = QString::fromStdString(bench::campaignVerdictHead(v, report->campaign_id));
    const QString rest = QString::fromUtf8(" \u2014 ") + QString::fromStdString(bench::campaignVerdictCounts(v));
    banner_label_->setText(
        QString("<span style='color:%1'><b>%2</b></span>%3").arg(colour, head.toHtmlEscaped(), rest.toHtmlEscaped()));
    banner_label_->setStyleSheet(QString("QLabel { border: 2px solid %1; padding: 4px; }").arg(colour));
    const bool all_pass = completed && v.marginal == 0 && v.fail == 0 && v.without_result == 0;
    banner_label_->setToolTip(all_pass ? "every trial within its pass limit" : "see the queue's Verdict column");
    banner_label_->show();
  }
  updateButtons();
  emit pauseStateChanged(false, false);
}

void CampaignPanel::onFailed(const bench::StopCause& cause) {
  running_ = false;
  paused_ = false;
  progress_label_->setText("<span style='color:#c00000'><b>Run refused:</b></span>");
  const bench::OperatorMessage why = bench::explainStopCause(cause, tableSimulated());
  stop_message_->setMessage(QString::fromStdString(why.sentence), QString::fromStdString(why.detail));
  updateButtons();
}

void CampaignPanel::onLog(const QString& line) {
  log_label_->setText(line);
}

void CampaignPanel::setPausedState(bool paused) {
  paused_ = paused;
  if (paused) {
    if (!held_) progress_label_->setText(progress_label_->text() + " · (pausing before the next trial)");
  } else if (held_) {
    held_ = false;
    held_total_s_ += held_clock_.elapsed() / 1000.0;
    progress_label_->setText("resuming...");
    queue_->clearPaused();
  }
  updateButtons();
  emit pauseStateChanged(paused_, held_);
}

}  // namespace nf::ui
