// The campaign tab's trial queue: one row per planned trial, filled from the runner's progress
// and results (the campaign panel's widgets live in campaign_panel.cpp). With several units each
// row holds every unit's own outcome (docs/desktop-app.md "Several units").
#include <QApplication>
#include <QPainter>
#include <QPainterPath>
#include <QStyle>

#include <algorithm>
#include <string>

#include "nf/ui/campaign_panel.h"

namespace nf::ui {

namespace {

QString stateWord(TrialQueueModel::UnitState s) {
  using S = TrialQueueModel::UnitState;
  switch (s) {
    case S::kWaiting:
      return QStringLiteral("waiting");
    case S::kRunning:
      return QStringLiteral("running");
    case S::kFinished:
      return QStringLiteral("finished");
    case S::kFailed:
      return QStringLiteral("failed");
  }
  return {};
}

TrialQueueModel::UnitState stateOfOutcome(bench::OutcomeStatus s) {
  using S = TrialQueueModel::UnitState;
  switch (s) {
    case bench::OutcomeStatus::kCompleted:
      return S::kFinished;
    case bench::OutcomeStatus::kFailed:
      return S::kFailed;
    default:
      return S::kWaiting;
  }
}

}  // namespace

// --- TrialQueueModel ---------------------------------------------------------------------------

void TrialQueueModel::setUnitsOf(const bench::CampaignPlan& plan) {
  unit_names_.clear();
  unit_serials_.clear();
  if (bench::hasUnits(plan)) {
    for (const bench::UnitConfig& u : plan.units) {
      unit_serials_ << QString::fromStdString(u.serial);
      unit_names_ << QString("%1 · %2").arg(unit_names_.size() + 1).arg(unit_serials_.back());
    }
  }
  if (shown_unit_ >= unitCount()) shown_unit_ = 0;
}

void TrialQueueModel::setPlan(const bench::CampaignPlan& plan) {
  beginResetModel();
  rows_.clear();
  limits_ = plan.limits;
  setUnitsOf(plan);
  for (const bench::TrialSpec& s : bench::planTrials(plan)) {
    Row r;
    r.spec = s;
    r.units.resize(static_cast<std::size_t>(unitCount()));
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
  for (std::size_t i = 0; same && i < specs.size(); ++i) {
    same = specs[i] == rows_[i].spec && rows_[i].units.size() == (bench::hasUnits(plan) ? plan.units.size() : 0);
  }
  if (!same) {
    setPlan(plan);
    return;
  }
  beginResetModel();
  limits_ = plan.limits;
  setUnitsOf(plan);
  for (Row& r : rows_) {
    if (r.units.empty()) {
      if (r.status == "completed") continue;
      Row fresh;
      fresh.spec = r.spec;
      r = fresh;
      continue;
    }
    // Each unit keeps what it completed; the others run again.
    r.paused = false;
    for (UnitCell& c : r.units) {
      if (c.status != "completed") c = UnitCell{};
    }
    mirror(r);
  }
  endResetModel();
}

void TrialQueueModel::setUnitNames(const bench::CampaignPlan& plan) {
  if ((bench::hasUnits(plan) ? static_cast<int>(plan.units.size()) : 0) != unitCount()) return;
  setUnitsOf(plan);
}

void TrialQueueModel::setShownUnit(int unit) {
  if (unit < 0 || unit >= unitCount() || unit == shown_unit_) return;
  shown_unit_ = unit;
  for (Row& r : rows_) mirror(r);
  if (!rows_.empty()) emit dataChanged(index(0, 0), index(static_cast<int>(rows_.size()) - 1, kColumns - 1));
}

void TrialQueueModel::mirror(Row& r) const {
  if (r.units.empty()) return;
  const UnitCell& c = r.units[static_cast<std::size_t>(std::min(shown_unit_, static_cast<int>(r.units.size()) - 1))];
  r.status = r.paused ? QStringLiteral("paused") : c.status;
  r.attempt = c.attempt;
  r.heading_error_deg = c.heading_error_deg;
  r.sigma_deg = c.sigma_deg;
  r.verdict = c.verdict;
  r.detail = c.detail;
}

void TrialQueueModel::changed(int row) {
  emit dataChanged(index(row, 0), index(row, kColumns - 1));
}

void TrialQueueModel::clearPaused() {
  for (std::size_t i = 0; i < rows_.size(); ++i) {
    if (!rows_[i].paused) continue;
    rows_[i].paused = false;
    rows_[i].status = "pending";
    mirror(rows_[i]);
    changed(static_cast<int>(i));
  }
}

void TrialQueueModel::onProgress(const ProgressInfo& info) {
  if (info.index < 0 || info.index >= static_cast<int>(rows_.size())) return;
  Row& r = rows_[static_cast<std::size_t>(info.index)];
  r.paused = info.state == bench::RunProgress::State::kPaused;
  if (!r.units.empty()) {
    for (const bench::UnitProgress& u : info.units) {
      if (u.unit < 0 || u.unit >= static_cast<int>(r.units.size())) continue;
      UnitCell& c = r.units[static_cast<std::size_t>(u.unit)];
      switch (u.state) {
        case UnitState::kRunning:
          c.state = UnitState::kRunning;
          c.fraction = u.trial_fraction;
          c.attempt = u.attempt;
          c.status =
              QString("running: %1 %2%").arg(QString::fromStdString(u.phase)).arg(100.0 * u.trial_fraction, 0, 'f', 0);
          break;
        case UnitState::kFailed:
          c.state = UnitState::kFailed;
          if (!u.detail.empty()) c.detail = QString::fromStdString(u.detail);
          break;
        case UnitState::kFinished:
          c.state = UnitState::kFinished;
          break;
        case UnitState::kWaiting:
          // Not in this attempt: it finished before or was given up, and keeps what it had.
          break;
      }
    }
    mirror(r);
    changed(info.index);
    return;
  }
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

QString TrialQueueModel::verdictOf(const Row& r, double heading_error_deg) const {
  const auto l = limits_.find(r.spec.algorithm);
  const bench::AcceptanceLimits limits = l != limits_.end() ? l->second : bench::defaultLimits(r.spec.algorithm);
  return QString::fromStdString(std::string(bench::verdictName(bench::judge(limits, heading_error_deg))));
}

void TrialQueueModel::onTrialDone(const TrialDoneInfo& info) {
  if (info.index < 0 || info.index >= static_cast<int>(rows_.size())) return;
  Row& r = rows_[static_cast<std::size_t>(info.index)];
  r.paused = false;
  // An aborted or failed trial has no estimate: its σ would read 0.0000, a value it never had.
  const bool finished = info.status == "finished" || info.status == "completed";
  const std::optional<double> error = info.has_error ? std::optional<double>(info.heading_error_deg) : std::nullopt;
  const std::optional<double> sigma = finished ? std::optional<double>(info.heading_sigma_deg) : std::nullopt;
  const QString verdict = info.has_error && finished ? verdictOf(r, info.heading_error_deg) : QString();
  if (!r.units.empty()) {
    if (info.unit < 0 || info.unit >= static_cast<int>(r.units.size())) return;
    UnitCell& c = r.units[static_cast<std::size_t>(info.unit)];
    c.state = finished ? UnitState::kFinished : UnitState::kFailed;
    c.status = info.status;
    c.fraction = finished ? 1.0 : c.fraction;
    c.heading_error_deg = error;
    c.sigma_deg = sigma;
    c.detail = info.reason;
    c.verdict = verdict;
    mirror(r);
    changed(info.index);
    return;
  }
  r.status = info.status;
  r.heading_error_deg = error;
  r.sigma_deg = sigma;
  r.detail = info.reason;
  r.verdict = verdict;
  changed(info.index);
}

void TrialQueueModel::setReport(const bench::StoredReport& report) {
  beginResetModel();
  // A single unit's report, or each unit's own (their trials' index is the plan's, as the rows').
  std::vector<const bench::Report*> reports;
  if (report.units.empty()) {
    reports.push_back(&report.report);
  } else {
    for (const bench::UnitReport& u : report.units) reports.push_back(&u.report);
  }
  for (std::size_t u = 0; u < reports.size(); ++u) {
    const bench::Report& rep = *reports[u];
    for (const bench::TrialOutcome& t : rep.trials) {
      if (t.index < 0 || t.index >= static_cast<int>(rows_.size())) continue;
      Row& r = rows_[static_cast<std::size_t>(t.index)];
      const bool multi = !report.units.empty();
      if (multi && u >= r.units.size()) continue;
      const bool done = t.status == bench::OutcomeStatus::kCompleted;
      const auto v = rep.verdicts.find(t.index);
      const QString verdict =
          v == rep.verdicts.end() ? QString() : QString::fromStdString(std::string(bench::verdictName(v->second)));
      const QString status = QString::fromStdString(std::string(bench::outcomeStatusName(t.status)));
      if (multi) {
        UnitCell& c = r.units[u];
        c.state = stateOfOutcome(t.status);
        c.status = status;
        c.heading_error_deg = done ? std::optional<double>(t.heading_error_deg) : std::nullopt;
        c.sigma_deg = done ? std::optional<double>(t.heading_sigma_deg) : std::nullopt;
        c.attempt = t.attempts;
        c.verdict = verdict;
        c.fraction = done ? 1.0 : 0.0;
        mirror(r);
        continue;
      }
      r.status = status;
      if (done) {
        r.heading_error_deg = t.heading_error_deg;
        r.sigma_deg = t.heading_sigma_deg;
      } else {
        r.heading_error_deg.reset();
        r.sigma_deg.reset();
      }
      r.attempt = t.attempts;
      r.verdict = verdict;
    }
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
  if (index.column() == kUnits) {
    if (role == kUnitStatesRole) {
      QVariantList states;
      for (const UnitCell& c : r.units) states << static_cast<int>(c.state);
      return states;
    }
    if (role == kUnitFractionsRole) {
      QVariantList fractions;
      for (const UnitCell& c : r.units) fractions << c.fraction;
      return fractions;
    }
    if (role == Qt::DisplayRole || role == Qt::ToolTipRole) {
      // In words: the chips' meaning, one unit a line in the tooltip.
      QStringList parts;
      for (std::size_t u = 0; u < r.units.size(); ++u) {
        const UnitCell& c = r.units[u];
        QString part = QString("unit %1").arg(u + 1);
        if (role == Qt::ToolTipRole && static_cast<int>(u) < unit_serials_.size())
          part += QString(" (%1)").arg(unit_serials_[static_cast<int>(u)]);
        part += ": " + stateWord(c.state);
        if (role == Qt::ToolTipRole) {
          if (c.state == UnitState::kRunning) part += QString(", %1 %").arg(100.0 * c.fraction, 0, 'f', 0);
          if (c.heading_error_deg) part += QString(", error %1°").arg(*c.heading_error_deg, 0, 'f', 4);
          if (!c.verdict.isEmpty()) part += ", " + c.verdict;
          if (c.state == UnitState::kFailed && !c.detail.isEmpty()) part += ": " + c.detail;
        }
        parts << part;
      }
      return parts.isEmpty() ? QVariant() : QVariant(parts.join(role == Qt::ToolTipRole ? "\n" : " · "));
    }
    return {};
  }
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
    QString text = index.column() == kDetail ? r.detail : r.status;
    if (!text.isEmpty() && !r.units.empty() && shown_unit_ < unit_serials_.size()) {
      text = QString("unit %1 (%2): %3").arg(shown_unit_ + 1).arg(unit_serials_[shown_unit_], text);
    }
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
  if (orientation != Qt::Horizontal) return {};
  if (role == Qt::ToolTipRole && section == kUnits) {
    return QStringLiteral(
        "Each unit's state in this trial: green = finished, red and struck through = failed, blue outline filled "
        "by its progress = running, grey = waiting. The other columns show the unit picked on the Live tab.");
  }
  if (role != Qt::DisplayRole) return {};
  // Degrees as ° in the headers: with [deg] the columns did not fit beside the editor at 1280 px.
  // "Tries", not "Attempt": beside the editor at 1024 px the queue had no room for the longer word.
  static const char* names[kColumns] = {"#",     "Az [°]",  "Algorithm", "Rep",   "Status", "Error [°]",
                                        "σ [°]", "Verdict", "Tries",     "Units", "Detail"};
  return section >= 0 && section < kColumns ? QVariant(QString::fromUtf8(names[section])) : QVariant();
}

// --- UnitStatesDelegate ------------------------------------------------------------------------

namespace {
constexpr int kChipGap = 3;
constexpr int kChipPadding = 4;
int chipWidth(const QFontMetrics& fm) {
  return fm.horizontalAdvance(QStringLiteral("8")) + 2 * kChipPadding;
}
}  // namespace

int UnitStatesDelegate::width(const QFontMetrics& fm, int units) {
  return units * (chipWidth(fm) + kChipGap) + 2 * kChipPadding;
}

QSize UnitStatesDelegate::sizeHint(const QStyleOptionViewItem& option, const QModelIndex& index) const {
  const int units = static_cast<int>(index.data(TrialQueueModel::kUnitStatesRole).toList().size());
  return {width(option.fontMetrics, units), option.fontMetrics.height() + 4};
}

void UnitStatesDelegate::paint(QPainter* painter, const QStyleOptionViewItem& option, const QModelIndex& index) const {
  // The selection's background first, as every other cell has it, without the cell's text (the
  // chips say it; QStyledItemDelegate::paint would draw the text under them).
  QStyleOptionViewItem base = option;
  initStyleOption(&base, index);
  base.text.clear();
  const QStyle* style = option.widget != nullptr ? option.widget->style() : QApplication::style();
  style->drawPrimitive(QStyle::PE_PanelItemViewItem, &base, painter, option.widget);
  const QVariantList states = index.data(TrialQueueModel::kUnitStatesRole).toList();
  const QVariantList fractions = index.data(TrialQueueModel::kUnitFractionsRole).toList();
  const QFontMetrics& fm = option.fontMetrics;
  const int w = chipWidth(fm);
  const int h = std::min(option.rect.height() - 4, fm.height() + 2);
  const int top = option.rect.top() + (option.rect.height() - h) / 2;
  painter->save();
  painter->setRenderHint(QPainter::Antialiasing, true);
  using S = TrialQueueModel::UnitState;
  for (int u = 0; u < states.size(); ++u) {
    const QRectF chip(option.rect.left() + kChipPadding + u * (w + kChipGap), top, w, h);
    const auto state = static_cast<S>(states[u].toInt());
    QColor fill = Qt::transparent;
    QColor edge(0x90, 0x90, 0x90);
    QColor text(0x70, 0x70, 0x70);
    if (state == S::kFinished) fill = edge = QColor(0x2c, 0x8c, 0x2c), text = Qt::white;
    if (state == S::kFailed) fill = edge = QColor(0xb0, 0x00, 0x00), text = Qt::white;
    if (state == S::kRunning) edge = text = QColor(0x1f, 0x66, 0xb4);
    painter->setPen(QPen(edge, 1.2));
    painter->setBrush(fill);
    painter->drawRoundedRect(chip, 3, 3);
    if (state == S::kRunning && u < fractions.size()) {
      // Filled from below by the unit's share of the trial.
      const double f = std::clamp(fractions[u].toDouble(), 0.0, 1.0);
      QRectF done = chip.adjusted(1, 1, -1, -1);
      done.setTop(done.bottom() - f * done.height());
      painter->setPen(Qt::NoPen);
      painter->setBrush(QColor(0x1f, 0x66, 0xb4, 70));
      painter->drawRect(done);
    }
    painter->setPen(text);
    painter->drawText(chip, Qt::AlignCenter, QString::number(u + 1));
    if (state == S::kFailed) {
      painter->setPen(QPen(Qt::white, 1.2));
      painter->drawLine(chip.bottomLeft() + QPointF(2, -2), chip.topRight() + QPointF(-2, 2));
    }
  }
  painter->restore();
}

}  // namespace nf::ui
