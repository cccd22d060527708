#include "nf/ui/unit_dialog.h"

#include <QDialogButtonBox>
#include <QFormLayout>
#include <QGridLayout>
#include <QKeyEvent>
#include <QLabel>
#include <QLineEdit>
#include <QMessageBox>
#include <QPushButton>
#include <QSettings>
#include <QVBoxLayout>

#include <string>

#include "nf/bench/parameter_file.h"
#include "nf/bench/plan_file.h"

namespace nf::ui {

namespace {
constexpr const char* kModelKey = "unit_under_test/model";
constexpr const char* kSerialKey = "unit_under_test/serial";
constexpr const char* kOperatorKey = "unit_under_test/operator";
constexpr int kMaxLength = 200;  // the plan's limit (docs/campaign-plan.md)
}  // namespace

UnitUnderTestDialog::UnitUnderTestDialog(const UnitUnderTestInfo& initial, QWidget* parent) : QDialog(parent) {
  models_.push_back(new QLineEdit(initial.model));
  serials_.push_back(new QLineEdit(initial.serial));
  build(initial.operator_name);
  // A scanner types the serial and presses Enter: the cursor goes on to the operator, not to Start.
  connect(serials_.front(), &QLineEdit::returnPressed, this, [this] {
    if (operator_->text().trimmed().isEmpty()) operator_->setFocus();
  });
  (initial.serial.isEmpty() ? serials_.front() : operator_)->setFocus();
  validate();
}

UnitUnderTestDialog::UnitUnderTestDialog(const std::vector<bench::UnitConfig>& units, const QString& operator_name,
                                         QWidget* parent)
    : QDialog(parent), several_(true), plan_units_(units) {
  for (const bench::UnitConfig& u : units) {
    models_.push_back(new QLineEdit(QString::fromStdString(u.model)));
    serials_.push_back(new QLineEdit(QString::fromStdString(u.serial)));
  }
  build(operator_name);
  // Enter is the dialog's own here (eventFilter): a scanner ends every serial with it.
  for (QLineEdit* f : models_) f->installEventFilter(this);
  for (QLineEdit* f : serials_) f->installEventFilter(this);
  operator_->installEventFilter(this);
  serials_.front()->setFocus();
  serials_.front()->selectAll();
  validate();
}

void UnitUnderTestDialog::build(const QString& operator_name) {
  setWindowTitle(several_ ? "Units under test" : "Unit under test");
  setObjectName("unit_under_test_dialog");
  operator_ = new QLineEdit(operator_name);
  operator_->setPlaceholderText("your name");
  operator_->setMaxLength(kMaxLength);
  operator_->setMinimumWidth(320);
  normal_palette_ = operator_->palette();
  for (std::size_t i = 0; i < serials_.size(); ++i) {
    QLineEdit* model = models_[i];
    QLineEdit* serial = serials_[i];
    model->setPlaceholderText("e.g. FOG-IMU 3000");
    serial->setPlaceholderText("type or scan the serial number");
    model->setMaxLength(kMaxLength);
    serial->setMaxLength(kMaxLength);
    model->setObjectName(QString("unit_model_%1").arg(i + 1));
    serial->setObjectName(QString("unit_serial_%1").arg(i + 1));
    model->setMinimumWidth(several_ ? 200 : 320);
    serial->setMinimumWidth(several_ ? 240 : 320);
  }
  hint_ = new QLabel;
  hint_->setObjectName("unit_hint");
  hint_->setWordWrap(true);
  buttons_ = new QDialogButtonBox(QDialogButtonBox::Ok | QDialogButtonBox::Cancel);
  buttons_->button(QDialogButtonBox::Ok)->setText("Start the campaign");
  auto* layout = new QVBoxLayout(this);
  auto* intro = new QLabel(
      several_ ? QString("The campaign's results are stored and reported with each unit they were measured on and "
                         "who ran it. Type or scan every unit's serial number: Enter moves on to the next unit, and "
                         "on the last one starts the campaign.")
               : QString("The campaign's results are stored and reported with the unit they were measured on and who "
                         "ran it."));
  intro->setWordWrap(true);
  layout->addWidget(intro);
  resume_label_ = new QLabel;
  resume_label_->setObjectName("resume_label");
  resume_label_->setWordWrap(true);
  resume_label_->hide();
  layout->addWidget(resume_label_);
  if (several_) {
    // One row a unit, in plan order (the order a fixture's positions are numbered).
    auto* grid = new QGridLayout;
    grid->addWidget(new QLabel("<b>IMU model</b>"), 0, 1);
    grid->addWidget(new QLabel("<b>Serial number</b>"), 0, 2);
    for (std::size_t i = 0; i < serials_.size(); ++i) {
      const int row = static_cast<int>(i) + 1;
      auto* caption = new QLabel(QString("Unit %1").arg(row));
      caption->setBuddy(serials_[i]);
      grid->addWidget(caption, row, 0);
      grid->addWidget(models_[i], row, 1);
      grid->addWidget(serials_[i], row, 2);
    }
    grid->setColumnStretch(2, 1);
    layout->addLayout(grid);
    auto* form = new QFormLayout;
    form->addRow("Operator", operator_);
    layout->addLayout(form);
  } else {
    auto* form = new QFormLayout;
    form->addRow("IMU model", models_.front());
    form->addRow("Serial number", serials_.front());
    form->addRow("Operator", operator_);
    layout->addLayout(form);
  }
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
    for (QLineEdit* f : models_) f->setReadOnly(false);
    for (QLineEdit* f : serials_) f->setReadOnly(false);
    validate();
    new_campaign_button_->hide();
    resume_label_->setText(several_ ? "<b>A new campaign</b> starts from trial 1 for the units entered here."
                                    : "<b>A new campaign</b> starts from trial 1 for the unit entered here.");
    buttons_->button(QDialogButtonBox::Ok)->setText("Start the new campaign");
    serials_.front()->selectAll();
    serials_.front()->setFocus();
  });
  layout->addWidget(buttons_);
  // Several units: Start goes through tryStart, which names the field a refusal is about.
  connect(buttons_, &QDialogButtonBox::accepted, this, [this] {
    if (several_) {
      tryStart();
    } else {
      accept();
    }
  });
  connect(buttons_, &QDialogButtonBox::rejected, this, &QDialog::reject);
  for (QLineEdit* f : models_) connect(f, &QLineEdit::textChanged, this, [this] { validate(); });
  for (QLineEdit* f : serials_) connect(f, &QLineEdit::textChanged, this, [this] { validate(); });
  connect(operator_, &QLineEdit::textChanged, this, [this] { validate(); });
}

bool UnitUnderTestDialog::eventFilter(QObject* watched, QEvent* event) {
  if (several_ && event->type() == QEvent::KeyPress) {
    const auto* key = static_cast<QKeyEvent*>(event);
    auto* field = qobject_cast<QLineEdit*>(watched);
    if (field != nullptr && (key->key() == Qt::Key_Return || key->key() == Qt::Key_Enter)) {
      enterPressed(field);
      return true;  // never the dialog's default button: Enter moves on
    }
  }
  return QDialog::eventFilter(watched, event);
}

void UnitUnderTestDialog::enterPressed(QLineEdit* field) {
  const auto next = [](QLineEdit* f) {
    f->setFocus();
    f->selectAll();  // a scan replaces what was there
  };
  for (std::size_t i = 0; i < serials_.size(); ++i) {
    if (field == models_[i]) return next(serials_[i]);
    if (field != serials_[i]) continue;
    if (i + 1 < serials_.size()) return next(serials_[i + 1]);
    // The last unit: start, unless the operator is still to be named.
    if (operator_->text().trimmed().isEmpty()) return next(operator_);
    return tryStart();
  }
  if (field == operator_) tryStart();
}

void UnitUnderTestDialog::tryStart() {
  validate();
  if (problem_.isEmpty()) {
    accept();
    return;
  }
  if (problem_field_ != nullptr) {
    problem_field_->setFocus();
    problem_field_->selectAll();
  }
}

void UnitUnderTestDialog::setResuming(const QString& description) {
  new_campaign_ = false;
  resume_label_->setText("<b>Resumes " + description.toHtmlEscaped() +
                         "</b>: its finished trials are kept. The unit is the campaign's own; a new campaign "
                         "for another unit is a separate choice.");
  resume_label_->show();
  for (QLineEdit* f : models_) f->setReadOnly(true);
  for (QLineEdit* f : serials_) f->setReadOnly(true);
  new_campaign_button_->show();
  buttons_->button(QDialogButtonBox::Ok)->setText("Resume the campaign");
  validate();
  operator_->setFocus();
}

void UnitUnderTestDialog::validate() {
  problem_.clear();
  problem_field_ = nullptr;
  if (!several_) {
    QStringList missing;
    // Resuming, the serial is the campaign's own and locked: a campaign stored without one (a
    // simulated run that did not ask) must still be resumable, not held by a field nobody may fill.
    if (!serials_.front()->isReadOnly() && serials_.front()->text().trimmed().isEmpty()) missing << "the serial number";
    if (operator_->text().trimmed().isEmpty()) missing << "the operator";
    if (!missing.isEmpty()) problem_ = "Required: " + missing.join(" and ") + ".";
    buttons_->button(QDialogButtonBox::Ok)->setEnabled(missing.isEmpty());
    hint_->setText(problem_.isEmpty() ? QString() : "<span style='color:#c00000'>" + problem_ + "</span>");
    return;
  }
  // The first problem in the order a scanner fills the fields, naming the field in the dialog's
  // words; the plan's own rules (bench::setUnitSerials) for what the dialog does not check itself.
  const auto fail = [this](QLineEdit* field, const QString& what) {
    if (!problem_.isEmpty()) return;
    problem_ = what;
    problem_field_ = field;
  };
  for (std::size_t i = 0; i < serials_.size(); ++i) {
    const QString serial = serials_[i]->text().trimmed();
    const QString name = QString("Unit %1 serial").arg(i + 1);
    if (serial.isEmpty()) fail(serials_[i], name + ": required (type or scan it)");
    for (std::size_t j = 0; j < i && !serial.isEmpty(); ++j) {
      if (serials_[j]->text().trimmed() == serial) {
        fail(serials_[i],
             QString("%1: '%2' is unit %3's serial too; every unit has its own").arg(name, serial).arg(j + 1));
      }
    }
  }
  if (problem_.isEmpty()) {
    bench::CampaignPlan check;
    check.units = plan_units_;
    try {
      bench::setUnitSerials(check, units(), "units under test");
    } catch (const bench::ConfigError& e) {
      // The field from the refusal's path (campaign.units[i].serial or .model), never its words.
      QLineEdit* field = nullptr;
      const std::string& path = e.field();
      for (std::size_t i = 0; i < serials_.size() && field == nullptr; ++i) {
        const std::string at = "campaign.units[" + std::to_string(i) + "]";
        if (path == at + ".serial") field = serials_[i];
        if (path == at + ".model") field = models_[i];
      }
      fail(field, QString::fromStdString(e.what()));
    }
  }
  if (operator_->text().trimmed().isEmpty()) fail(operator_, "Operator: required");
  for (QLineEdit* f : models_) f->setPalette(normal_palette_);
  for (QLineEdit* f : serials_) f->setPalette(normal_palette_);
  operator_->setPalette(normal_palette_);
  if (problem_field_ != nullptr) {
    // Tinted through its palette, as the Campaign tab marks a bad field.
    QPalette bad = normal_palette_;
    bad.setColor(QPalette::Base, QColor(0xff, 0xd8, 0xd8));
    problem_field_->setPalette(bad);
  }
  buttons_->button(QDialogButtonBox::Ok)->setEnabled(problem_.isEmpty());
  hint_->setText(problem_.isEmpty() ? QString()
                                    : "<span style='color:#c00000'>" + problem_.toHtmlEscaped() + "</span>");
}

UnitUnderTestInfo UnitUnderTestDialog::info() const {
  return {models_.front()->text().trimmed(), serials_.front()->text().trimmed(), operator_->text().trimmed()};
}

std::vector<bench::UnitUnderTest> UnitUnderTestDialog::units() const {
  std::vector<bench::UnitUnderTest> out;
  for (std::size_t i = 0; i < serials_.size(); ++i) {
    out.push_back({models_[i]->text().trimmed().toStdString(), serials_[i]->text().trimmed().toStdString()});
  }
  return out;
}

UnitUnderTestInfo UnitUnderTestDialog::initialValues(const UnitUnderTestInfo& from_plan) {
  const QSettings settings;
  auto pick = [&](const QString& plan_value, const char* key) {
    return plan_value.isEmpty() ? settings.value(key).toString() : plan_value;
  };
  return {pick(from_plan.model, kModelKey), pick(from_plan.serial, kSerialKey),
          pick(from_plan.operator_name, kOperatorKey)};
}

void UnitUnderTestDialog::rememberOperator(const QString& operator_name) {
  QSettings().setValue(kOperatorKey, operator_name);
}

void UnitUnderTestDialog::remember(const UnitUnderTestInfo& info) {
  QSettings settings;
  settings.setValue(kModelKey, info.model);
  settings.setValue(kSerialKey, info.serial);
  settings.setValue(kOperatorKey, info.operator_name);
}

}  // namespace nf::ui
