#include "nf/ui/detail_message.h"

#include <QHBoxLayout>
#include <QLabel>
#include <QPushButton>
#include <QVBoxLayout>

namespace nf::ui {

DetailMessage::DetailMessage(QWidget* parent) : QWidget(parent) {
  sentence_label_ = new QLabel;
  sentence_label_->setStyleSheet("color: #b00000;");
  sentence_label_->setWordWrap(true);
  sentence_label_->setTextFormat(Qt::PlainText);
  // A long message wraps; it never widens the window.
  sentence_label_->setSizePolicy(QSizePolicy::Ignored, QSizePolicy::Preferred);
  details_button_ = new QPushButton(QString::fromUtf8("Details…"));
  details_button_->setCheckable(true);
  details_button_->setFlat(true);
  details_button_->setToolTip("The device's own message (for the service engineer)");
  detail_label_ = new QLabel;
  detail_label_->setWordWrap(true);
  detail_label_->setTextFormat(Qt::PlainText);
  detail_label_->setTextInteractionFlags(Qt::TextSelectableByMouse);
  detail_label_->setStyleSheet("color: #555555; font-family: monospace;");
  detail_label_->setSizePolicy(QSizePolicy::Ignored, QSizePolicy::Preferred);

  auto* row = new QHBoxLayout;
  row->setContentsMargins(0, 0, 0, 0);
  row->addWidget(sentence_label_, 1);
  row->addWidget(details_button_, 0, Qt::AlignTop);
  auto* column = new QVBoxLayout(this);
  column->setContentsMargins(0, 0, 0, 0);
  column->addLayout(row);
  column->addWidget(detail_label_);
  connect(details_button_, &QPushButton::toggled, this, &DetailMessage::showDetail);
  clear();
}

void DetailMessage::setMessage(const QString& sentence, const QString& detail) {
  sentence_ = sentence;
  detail_ = detail;
  sentence_label_->setText(sentence);
  detail_label_->setText(detail);
  details_button_->setChecked(false);
  details_button_->setVisible(!detail.isEmpty());
  showDetail(false);
  setVisible(!sentence.isEmpty());
}

void DetailMessage::clear() {
  setMessage({}, {});
}

void DetailMessage::showDetail(bool shown) {
  detail_label_->setVisible(shown && !detail_.isEmpty());
  details_button_->setText(QString::fromUtf8(shown ? "Hide details" : "Details…"));
}

}  // namespace nf::ui
