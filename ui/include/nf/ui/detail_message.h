#pragma once
// A hardware or run message as the operator reads it: the sentence in red, and a "Details…"
// button that shows the driver's own text (Modbus function and register, errno) underneath, so the
// technical detail is one click away without crowding the sentence (docs/desktop-app.md "Hardware
// messages"). Empty, the widget takes no space.
#include <QString>
#include <QWidget>

class QLabel;
class QPushButton;

namespace nf::ui {

class DetailMessage : public QWidget {
  Q_OBJECT

 public:
  explicit DetailMessage(QWidget* parent = nullptr);

  /// Shows `sentence`; "Details…" only when there is a `detail` (it starts folded).
  void setMessage(const QString& sentence, const QString& detail = {});
  void clear();
  bool isEmpty() const { return sentence_.isEmpty(); }
  QString sentence() const { return sentence_; }
  QString detail() const { return detail_; }

  QLabel* sentenceLabel() const { return sentence_label_; }
  QPushButton* detailsButton() const { return details_button_; }
  QLabel* detailLabel() const { return detail_label_; }

 private:
  void showDetail(bool shown);

  QString sentence_;
  QString detail_;
  QLabel* sentence_label_ = nullptr;
  QPushButton* details_button_ = nullptr;
  QLabel* detail_label_ = nullptr;
};

}  // namespace nf::ui
