#pragma once
// Who and what is tested, asked before a real run (docs/desktop-app.md "Unit under test"): the
// IMU's model and serial number (typed, or scanned: a barcode scanner is a keyboard that ends with
// Enter) and the operator's name. The plan's values come first, then what this bench used last;
// the serial and the operator are required, because a result without them cannot be traced.
// A plan of several units asks every unit's serial in turn (docs/desktop-app.md "Several units"):
// a scanner's Enter moves on to the next unit's field, and on the last one starts the campaign; a
// serial given twice is refused beside its field.
#include <QDialog>
#include <QPalette>
#include <QString>

#include <vector>

#include "nf/bench/campaign_plan.h"

class QDialogButtonBox;
class QLabel;
class QLineEdit;
class QPushButton;

namespace nf::ui {

struct UnitUnderTestInfo {
  QString model;
  QString serial;
  QString operator_name;
};

class UnitUnderTestDialog : public QDialog {
  Q_OBJECT

 public:
  explicit UnitUnderTestDialog(const UnitUnderTestInfo& initial, QWidget* parent = nullptr);
  /// Several units: the plan's units (their serials and models first) and the operator. Every
  /// unit's serial is required and its own.
  UnitUnderTestDialog(const std::vector<bench::UnitConfig>& units, const QString& operator_name,
                      QWidget* parent = nullptr);
  /// The single unit, or with several units the first one's model and serial; the operator.
  UnitUnderTestInfo info() const;
  /// Several units: each unit's model and serial, in plan order (for bench::setUnitSerials).
  std::vector<bench::UnitUnderTest> units() const;
  int unitCount() const { return static_cast<int>(serials_.size()); }
  /// Unit `unit`'s fields (0-based); serialField() and modelField() are unit 0's.
  QLineEdit* serialField(int unit) const { return serials_.at(static_cast<std::size_t>(unit)); }
  QLineEdit* modelField(int unit) const { return models_.at(static_cast<std::size_t>(unit)); }
  /// Why Start is off, one line naming the field ("Unit 3 serial: ..."); empty when it can start.
  QString problem() const { return problem_; }
  /// The field the problem is about, or nullptr.
  QLineEdit* problemField() const { return problem_field_; }

  /// The plan's values where it gives them, else the ones this bench used last (QSettings).
  static UnitUnderTestInfo initialValues(const UnitUnderTestInfo& from_plan);
  /// Remembers what was entered for the next run on this bench.
  static void remember(const UnitUnderTestInfo& info);
  /// Several units: only the operator is remembered (the plan names its units).
  static void rememberOperator(const QString& operator_name);

  QLineEdit* modelField() const { return models_.front(); }
  QLineEdit* serialField() const { return serials_.front(); }
  QLineEdit* operatorField() const { return operator_; }
  QDialogButtonBox* buttons() const { return buttons_; }

  /// Start continues a stopped campaign (`description`: which one and how far it got): its unit is
  /// fixed, because a campaign's results belong to one unit. "New campaign for another unit..."
  /// unlocks model and serial after a confirmation, and the run then starts a new campaign.
  void setResuming(const QString& description);
  /// The operator chose a new campaign for another unit instead of resuming.
  bool newCampaignChosen() const { return new_campaign_; }
  QPushButton* newCampaignButton() const { return new_campaign_button_; }
  QLabel* resumeLabel() const { return resume_label_; }

 protected:
  /// Several units: Enter in a unit's field moves on, and on the last one starts (when it can).
  bool eventFilter(QObject* watched, QEvent* event) override;

 private:
  void build(const QString& operator_name);
  void validate();
  void enterPressed(QLineEdit* field);
  void tryStart();

  std::vector<QLineEdit*> models_;
  std::vector<QLineEdit*> serials_;
  bool several_ = false;
  QLineEdit* operator_ = nullptr;
  QString problem_;
  QLineEdit* problem_field_ = nullptr;
  std::vector<bench::UnitConfig> plan_units_;  // several units: the plan's, for its own checks
  QPalette normal_palette_;
  QLabel* hint_ = nullptr;
  QDialogButtonBox* buttons_ = nullptr;
  QLabel* resume_label_ = nullptr;
  QPushButton* new_campaign_button_ = nullptr;
  bool new_campaign_ = false;
};

}  // namespace nf::ui
