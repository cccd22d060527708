#include "nf/ui/unit_dialog.h"

#include <QDialogButtonBox>
#include <QFormLayout>
#include <QLabel>
#include <QLineEdit>
#include <QMessageBox>
#include <QPushButton>
#include <QSettings>
#include <QVBoxLayout>

namespace nf::ui {

namespace {
constexpr const char* kModelKey = "unit_under_test/model";
constexpr const char* kSerialKey = "unit_under_test/serial";
constexpr const char* kOperatorKey = "unit_under_test/operator";
constexpr int kMaxLength = 200;  // the plan's limit (docs/campaign-plan.md)
}  // namespace

UnitUnderTestDialog::UnitUnderTestDialog(const UnitUnderTestInfo& initial, QWidget* parent) : QDialog(parent) {
  setWindowTitle("Unit under test");
  setObjectName("unit_under_test_dialog");
  model_ = new QLineEdit(initial.model);
  serial_ = new QLineEdit(initial.serial);
  operator_ = new QLineEdit(initial.operator_name);
  model_->setPlaceholderText("e.g. FOG-IMU 3000");
  serial_->setPlaceholderText("type or scan the serial number");
  operator_->setPlaceholderText("your name");
  for (QLineEdit* f : {model_, serial_, operator_}) {
    f->setMaxLength(kMaxLength);
    f->setMinimumWidth(320);
  }
  auto* form = new QFormLayout;
  form->addRow("IMU model", model_);
  form->addRow("Serial number", serial_);
  form->addRow("Operator", operator_);
  hint_ = new QLabel;
  hint_->setWordWrap(true);
  buttons_ = new QDialogButtonBox(QDialogButtonBox::Ok | QDialogButtonBox::Cancel);
  buttons_->button(QDialogButtonBox::Ok)->setText("Start the campaign");
  auto* layout = new QVBoxLayout(this);
  auto* intro =
      new QLabel("The campaign's results are stored and reported with the unit they were measured on and who ran it.");
  intro->setWordWrap(true);
  layout->addWidget(intro);
  resume_label_ = new QLabel;
  resume_label_->setObjectName("resume_label");
  resume_label_->setWordWrap(true);
  resume_label_->hide();
  layout->addWidget(resume_label_);
  layout->addLayout(form);
  layout->addWidget(hint_);
  new_campaign_button_ = buttons_->addButton("New campaign for another unit...", QDialogButtonBox::ActionRole);
  new_campaign_button_->setObjectName("new_campaign_button");
  new_campaign_button_->setAutoDefault(false);
  new_campaign_button_->hide();
  connect(new_campaign_button_, &QPushButton::clicked, this, [this] {
    const auto answer = QMessageBox::question(
        this, "New campaign for another unit?",
        "The stopped campaign stays unfinished in the database, and a new campaign starts from trial 1 for the "
        "unit you enter. Start a new campaign?",
        QMessageBox::Yes | QMessageBox::Cancel, QMessageBox::Cancel);
    if (answer != QMessageBox::Yes) return;
    new_campaign_ = true;
    model_->setReadOnly(false);
    serial_->setReadOnly(false);
    new_campaign_button_->hide();
    resume_label_->setText("<b>A new campaign</b> starts from trial 1 for the unit entered here.");
    buttons_->button(QDialogButtonBox::Ok)->setText("Start the new campaign");
    serial_->selectAll();
    serial_->setFocus();
  });
  layout->addWidget(buttons_);
  connect(buttons_, &QDialogButtonBox::accepted, this, &QDialog::accept);
  connect(buttons_, &QDialogButtonBox::rejected, this, &QDialog::reject);
  for (QLineEdit* f : {model_, serial_, operator_}) connect(f, &QLineEdit::textChanged, this, [this] { validate(); });
  // A scanner types the serial and presses Enter: the cursor goes on to the operator, not to Start.
  connect(serial_, &QLineEdit::returnPressed, this, [this] {
    if (operator_->text().trimmed().isEmpty()) operator_->setFocus();
  });
  (initial.serial.isEmpty() ? serial_ : operator_)->setFocus();
  validate();
}

void UnitUnderTestDialog::setResuming(const QString& description) {
  new_campaign_ = false;
  resume_label_->setText("<b>Resumes " + description.toHtmlEscaped() +
                         "</b>: its finished trials are kept. The unit is the campaign's own; a new campaign "
                         "for another unit is a separate choice.");
  resume_label_->show();
  model_->setReadOnly(true);
  serial_->setReadOnly(true);
  new_campaign_button_->show();
  buttons_->button(QDialogButtonBox::Ok)->setText("Resume the campaign");
  operator_->setFocus();
}

void UnitUnderTestDialog::validate() {
  QStringList missing;
  if (serial_->text().trimmed().isEmpty()) missing << "the serial number";
  if (operator_->text().trimmed().isEmpty()) missing << "the operator";
  buttons_->button(QDialogButtonBox::Ok)->setEnabled(missing.isEmpty());
  hint_->setText(missing.isEmpty() ? QString()
                                   : "<span style='color:#c00000'>Required: " + missing.join(" and ") + ".</span>");
}

UnitUnderTestInfo UnitUnderTestDialog::info() const {
  return {model_->text().trimmed(), serial_->text().trimmed(), operator_->text().trimmed()};
}

UnitUnderTestInfo UnitUnderTestDialog::initialValues(const UnitUnderTestInfo& from_plan) {
  const QSettings settings;
  auto pick = [&](const QString& plan_value, const char* key) {
    return plan_value.isEmpty() ? settings.value(key).toString() : plan_value;
  };
  return {pick(from_plan.model, kModelKey), pick(from_plan.serial, kSerialKey),
          pick(from_plan.operator_name, kOperatorKey)};
}

void UnitUnderTestDialog::remember(const UnitUnderTestInfo& info) {
  QSettings settings;
  settings.setValue(kModelKey, info.model);
  settings.setValue(kSerialKey, info.serial);
  settings.setValue(kOperatorKey, info.operator_name);
}

}  // namespace nf::ui
