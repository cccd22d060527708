#include "nf/ui/event_log_panel.h"

#include <QHeaderView>
#include <QScrollBar>
#include <QTableWidget>
#include <QTimer>
#include <QVBoxLayout>

namespace nf::ui {

namespace {
constexpr int kMinimumRows = 4;
}  // namespace

EventLogPanel::EventLogPanel(QWidget* parent) : QWidget(parent) {
  table_ = new QTableWidget(0, 3);
  table_->setObjectName("event_log");
  // The header names the log: the dock has no title bar of its own (its height is the tabs').
  table_->setHorizontalHeaderLabels({"Time", "Kind", "Event log"});
  table_->verticalHeader()->hide();
  table_->setEditTriggers(QAbstractItemView::NoEditTriggers);
  table_->setSelectionBehavior(QAbstractItemView::SelectRows);
  table_->setWordWrap(true);
  table_->horizontalHeader()->setSectionResizeMode(0, QHeaderView::ResizeToContents);
  table_->horizontalHeader()->setSectionResizeMode(1, QHeaderView::ResizeToContents);
  table_->horizontalHeader()->setStretchLastSection(true);
  // Compact rows and a short dock, so the tabs keep their room at 1280 x 800; the dock's splitter
  // enlarges it.
  table_->verticalHeader()->setDefaultSectionSize(table_->fontMetrics().height() + 6);
  // Four rows at least, whatever the screen: with one, the tabs took the rest of a 1024 x 768 or
  // 1280 x 800 window and the splitter had nothing to give (the tabs' minimum is kept below what
  // these screens leave them; a test checks both at the first window size).
  table_->setMinimumHeight(table_->horizontalHeader()->sizeHint().height() +
                           kMinimumRows * table_->verticalHeader()->defaultSectionSize() + 2 * table_->frameWidth());
  auto* layout = new QVBoxLayout(this);
  layout->setContentsMargins(0, 0, 0, 0);
  layout->addWidget(table_);
}

bool EventLogPanel::isAlarmKind(const QString& kind) {
  return kind == "fault" || kind == "estop" || kind == "error";
}

void EventLogPanel::append(const QString& kind, const QString& message, const QDateTime& time_utc) {
  add(kind, message, time_utc, isAlarmKind(kind));
}

void EventLogPanel::add(const QString& kind, const QString& text, const QDateTime& time_utc, bool alarm,
                        std::optional<int> unit) {
  const QDateTime t = time_utc.isValid() ? time_utc : QDateTime::currentDateTimeUtc();
  QString message = text;
  if (unit) {
    // A unit's line names its unit: the runner's own text starts with "unit N (serial): "; one
    // that does not (an older nfbench's, another writer's) gets the number in front.
    const QString prefix = QString("unit %1").arg(*unit + 1);
    if (!message.startsWith(prefix + " ") && !message.startsWith(prefix + ":")) message = prefix + ": " + message;
  }
  if (static_cast<int>(lines_.size()) >= kMaxLines) {
    lines_.erase(lines_.begin());
    table_->removeRow(0);
  }
  // The log follows its newest line unless the operator scrolled up to read an older one.
  const QScrollBar* bar = table_->verticalScrollBar();
  const bool follow = bar->value() >= bar->maximum() - 2;
  lines_.push_back({t, kind, message, alarm, unit});
  const int row = table_->rowCount();
  table_->insertRow(row);
  // Local time for the operator (the clock on the lab's wall); the tooltip and the database keep UTC.
  auto* when = new QTableWidgetItem(t.toLocalTime().toString("yyyy-MM-dd HH:mm:ss"));
  when->setToolTip(t.toString(Qt::ISODate));
  table_->setItem(row, 0, when);
  table_->setItem(row, 1, new QTableWidgetItem(kind));
  table_->setItem(row, 2, new QTableWidgetItem(message));
  if (alarm) {
    for (int c = 0; c < 3; ++c) table_->item(row, c)->setForeground(QColor(0xb0, 0, 0));
  }
  if (follow) table_->scrollToBottom();
}

void EventLogPanel::appendStored(const QString& time_utc, const QString& kind, const QString& message, bool alarm,
                                 int unit) {
  QDateTime t = QDateTime::fromString(time_utc, Qt::ISODateWithMs);
  if (!t.isValid()) t = QDateTime::fromString(time_utc, Qt::ISODate);
  t.setTimeSpec(Qt::UTC);
  add(kind, message, t, alarm, unit >= 0 ? std::optional<int>(unit) : std::nullopt);
}

void EventLogPanel::showStored(const std::vector<db::StoredEvent>& events) {
  lines_.clear();
  table_->setRowCount(0);
  for (const db::StoredEvent& e : events) {
    appendStored(QString::fromStdString(e.event.time_utc), QString::fromStdString(e.event.kind),
                 QString::fromStdString(e.event.message), e.event.severity == db::EventSeverity::kAlarm,
                 e.event.unit.value_or(-1));
  }
  // A database's history opens at its newest line; after the layout, which a scroll before the
  // first show would not survive.
  table_->scrollToBottom();
  QTimer::singleShot(0, table_, [t = table_] { t->scrollToBottom(); });
}

}  // namespace nf::ui
