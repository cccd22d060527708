// The campaign tab's trial queue: one row per planned trial, filled from the runner's progress
// and results (the campaign panel's widgets live in campaign_panel.cpp).
#include <string>

#include "nf/ui/campaign_panel.h"

namespace nf::ui {

// --- TrialQueueModel ---------------------------------------------------------------------------

void TrialQueueModel::setPlan(const bench::CampaignPlan& plan) {
  beginResetModel();
  rows_.clear();
  limits_ = plan.limits;
  for (const bench::TrialSpec& s : bench::planTrials(plan)) {
    Row r;
    r.spec = s;
    rows_.push_back(r);
  }
  endResetModel();
}

void TrialQueueModel::clear() {
  beginResetModel();
  rows_.clear();
  endResetModel();
}

void TrialQueueModel::resumePlan(const bench::CampaignPlan& plan) {
  const std::vector<bench::TrialSpec> specs = bench::planTrials(plan);
  bool same = specs.size() == rows_.size();
  for (std::size_t i = 0; same && i < specs.size(); ++i) same = specs[i] == rows_[i].spec;
  if (!same) {
    setPlan(plan);
    return;
  }
  beginResetModel();
  limits_ = plan.limits;
  for (Row& r : rows_) {
    if (r.status == "completed") continue;
    Row fresh;
    fresh.spec = r.spec;
    r = fresh;
  }
  endResetModel();
}

void TrialQueueModel::changed(int row) {
  emit dataChanged(index(row, 0), index(row, kColumns - 1));
}

void TrialQueueModel::clearPaused() {
  for (std::size_t i = 0; i < rows_.size(); ++i) {
    if (!rows_[i].paused) continue;
    rows_[i].paused = false;
    rows_[i].status = "pending";
    changed(static_cast<int>(i));
  }
}

void TrialQueueModel::onProgress(const ProgressInfo& info) {
  if (info.index < 0 || info.index >= static_cast<int>(rows_.size())) return;
  Row& r = rows_[static_cast<std::size_t>(info.index)];
  r.paused = info.state == bench::RunProgress::State::kPaused;
  if (r.paused) {
    // The runner holds before this trial: it has not started, so it keeps its attempt count.
    r.status = "paused";
  } else if (info.state == bench::RunProgress::State::kSuspended) {
    // The runner waits for the devices: why is the phase's text ("suspended: <why>").
    r.status = "suspended";
    r.detail = info.phase;
    r.attempt = info.attempt;
  } else {
    // The share done in Status, the phase in Detail: "running: spin-up 100%" did not fit the
    // Status column beside the editor at 1024 px, and Detail, empty while a trial runs, has room.
    r.status = QString("running %1%").arg(100.0 * info.trial_fraction, 0, 'f', 0);
    r.detail = info.phase.isEmpty() ? QString() : "phase: " + info.phase;
    r.attempt = info.attempt;
  }
  changed(info.index);
}

void TrialQueueModel::onTrialDone(const TrialDoneInfo& info) {
  if (info.index < 0 || info.index >= static_cast<int>(rows_.size())) return;
  Row& r = rows_[static_cast<std::size_t>(info.index)];
  r.status = info.status;
  r.paused = false;
  // An aborted or failed trial has no estimate: its σ would read 0.0000, a value it never had.
  const bool finished = info.status == "finished" || info.status == "completed";
  r.heading_error_deg = info.has_error ? std::optional<double>(info.heading_error_deg) : std::nullopt;
  r.sigma_deg = finished ? std::optional<double>(info.heading_sigma_deg) : std::nullopt;
  r.detail = info.reason;
  r.verdict.clear();
  if (info.has_error && (info.status == "finished" || info.status == "completed")) {
    const auto l = limits_.find(r.spec.algorithm);
    const bench::AcceptanceLimits limits = l != limits_.end() ? l->second : bench::defaultLimits(r.spec.algorithm);
    r.verdict = QString::fromStdString(std::string(bench::verdictName(bench::judge(limits, info.heading_error_deg))));
  }
  changed(info.index);
}

void TrialQueueModel::setReport(const bench::StoredReport& report) {
  beginResetModel();
  for (const bench::TrialOutcome& t : report.report.trials) {
    if (t.index < 0 || t.index >= static_cast<int>(rows_.size())) continue;
    Row& r = rows_[static_cast<std::size_t>(t.index)];
    r.status = QString::fromStdString(std::string(bench::outcomeStatusName(t.status)));
    if (t.status == bench::OutcomeStatus::kCompleted) {
      r.heading_error_deg = t.heading_error_deg;
      r.sigma_deg = t.heading_sigma_deg;
    } else {
      r.heading_error_deg.reset();
      r.sigma_deg.reset();
    }
    r.attempt = t.attempts;
    const auto v = report.report.verdicts.find(t.index);
    r.verdict = v == report.report.verdicts.end() ? QString()
                                                  : QString::fromStdString(std::string(bench::verdictName(v->second)));
  }
  endResetModel();
}

int TrialQueueModel::rowCount(const QModelIndex& parent) const {
  return parent.isValid() ? 0 : static_cast<int>(rows_.size());
}
int TrialQueueModel::columnCount(const QModelIndex& parent) const {
  return parent.isValid() ? 0 : kColumns;
}

QVariant TrialQueueModel::data(const QModelIndex& index, int role) const {
  if (!index.isValid() || index.row() >= static_cast<int>(rows_.size())) return {};
  const Row& r = rows_[static_cast<std::size_t>(index.row())];
  if (role == Qt::DisplayRole || role == Qt::UserRole) {
    const bool raw = role == Qt::UserRole;
    switch (index.column()) {
      case kIndex:
        return r.spec.index + 1;
      case kAzimuth:
        return raw ? QVariant(r.spec.azimuth_deg) : QVariant(QString::number(r.spec.azimuth_deg, 'f', 1));
      case kAlgorithm:
        return QString::fromStdString(std::string(est::algorithmName(r.spec.algorithm)));
      case kRepeat:
        return r.spec.repeat + 1;
      case kStatus:
        return r.status;
      case kAttempt:
        return r.attempt > 0 ? QVariant(r.attempt) : QVariant();
      case kError:
        if (!r.heading_error_deg) return {};
        return raw ? QVariant(*r.heading_error_deg) : QVariant(QString::number(*r.heading_error_deg, 'f', 4));
      case kSigma:
        if (!r.sigma_deg) return {};
        return raw ? QVariant(*r.sigma_deg) : QVariant(QString::number(*r.sigma_deg, 'f', 4));
      case kVerdict:
        return r.verdict;
      case kDetail:
        return r.detail;
      default:
        return {};
    }
  }
  if (role == Qt::ToolTipRole && (index.column() == kDetail || index.column() == kStatus)) {
    // The column shows the start of a long reason; the whole of it is here.
    const QString text = index.column() == kDetail ? r.detail : r.status;
    return text.isEmpty() ? QVariant() : QVariant(text);
  }
  if (role == Qt::TextAlignmentRole && index.column() != kDetail && index.column() != kStatus) {
    return int(Qt::AlignRight | Qt::AlignVCenter);
  }
  if (role == Qt::ForegroundRole) {
    if (r.verdict == "fail" || r.status == "failed" || r.status == "aborted") return QColor(0xb0, 0, 0);
    if (r.verdict == "marginal") return QColor(0xa0, 0x60, 0);
    if (r.verdict == "pass") return QColor(0, 0x80, 0);
    if (r.paused) return QColor(0xa0, 0x60, 0);
  }
  return {};
}

QVariant TrialQueueModel::headerData(int section, Qt::Orientation orientation, int role) const {
  if (orientation != Qt::Horizontal || role != Qt::DisplayRole) return {};
  // Degrees as ° in the headers: with [deg] the columns did not fit beside the editor at 1280 px.
  // "Tries", not "Attempt": beside the editor at 1024 px the queue had no room for the longer word.
  static const char* names[kColumns] = {"#",         "Az [°]", "Algorithm", "Rep",   "Status",
                                        "Error [°]", "σ [°]",  "Verdict",   "Tries", "Detail"};
  return section >= 0 && section < kColumns ? QVariant(QString::fromUtf8(names[section])) : QVariant();
}

}  // namespace nf::ui
