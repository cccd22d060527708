#pragma once
// The operator's event log (docs/desktop-app.md "Event log"): one time-stamped line per thing that
// happened — connect and disconnect, each trial's start and finish with its verdict, retries, gate
// failures, faults, e-stops, pause and resume, exports, errors. A campaign's own events are the
// rows the runner stores in the database's events table (`nfbench report --events` reads the same
// history); the window's own actions outside a campaign are shown here only.
#include <QDateTime>
#include <QString>
#include <QWidget>

#include <optional>
#include <vector>

#include "nf/database/records.h"

class QTableWidget;

namespace nf::ui {

class EventLogPanel : public QWidget {
  Q_OBJECT

 public:
  explicit EventLogPanel(QWidget* parent = nullptr);

  struct Line {
    QDateTime time_utc;
    QString kind;
    QString message;
    bool alarm = false;  ///< shown red
    /// The unit of a multi-unit campaign the line is about (db::EventRecord::unit, 0-based); the
    /// line's text names it ("unit 2 (SN-B): ..."). None: the campaign's, the table's, the window's.
    std::optional<int> unit;
  };
  /// Appends one of the window's own lines; an invalid time is now. Its kind says whether it is an
  /// alarm (isAlarmKind).
  void append(const QString& kind, const QString& message, const QDateTime& time_utc = {});
  /// A line the runner stored: `time_utc` as the database stores it (ISO 8601); `alarm` its
  /// severity (db::EventSeverity::kAlarm); `unit` the unit it is about (< 0: none).
  void appendStored(const QString& time_utc, const QString& kind, const QString& message, bool alarm, int unit = -1);
  /// The window's own kinds that are alarms: `fault`, `estop`, `error`.
  static bool isAlarmKind(const QString& kind);
  /// Replaces the log with a stored campaign's history.
  void showStored(const std::vector<db::StoredEvent>& events);
  const std::vector<Line>& lines() const { return lines_; }
  QTableWidget* table() const { return table_; }

  /// The oldest lines go first beyond this many (a week-long run must not grow the window).
  static constexpr int kMaxLines = 20000;

 private:
  void add(const QString& kind, const QString& message, const QDateTime& time_utc, bool alarm,
           std::optional<int> unit = std::nullopt);

  QTableWidget* table_ = nullptr;
  std::vector<Line> lines_;
};

}  // namespace nf::ui
