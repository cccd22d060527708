#pragma once
// The line under a panel's tool bar that says what the operator's last action did there: a
// failure in red, a success (where an export went) in the normal colour, hidden until there is
// something to say. The Allan and Results tabs share it.
#include <QLabel>
#include <QString>

namespace nf::ui {

class ActionLine : public QLabel {
 public:
  explicit ActionLine(QWidget* parent = nullptr) : QLabel(parent) {
    setWordWrap(true);
    hide();
  }
  void showError(const QString& message) { showText(message, QStringLiteral("color: #b00000")); }
  void showDone(const QString& message) { showText(message, QString()); }
  /// What the line says; empty before any action.
  QString shownText() const { return isHidden() ? QString() : text(); }

 private:
  void showText(const QString& message, const QString& style) {
    setStyleSheet(style);
    setText(message);
    show();
  }
};

}  // namespace nf::ui
