#pragma once
// Who and what is tested, asked before a real run (docs/desktop-app.md "Unit under test"): the
// IMU's model and serial number (typed, or scanned: a barcode scanner is a keyboard that ends with
// Enter) and the operator's name. The plan's values come first, then what this bench used last;
// the serial and the operator are required, because a result without them cannot be traced.
#include <QDialog>
#include <QString>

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
  UnitUnderTestInfo info() const;

  /// The plan's values where it gives them, else the ones this bench used last (QSettings).
  static UnitUnderTestInfo initialValues(const UnitUnderTestInfo& from_plan);
  /// Remembers what was entered for the next run on this bench.
  static void remember(const UnitUnderTestInfo& info);

  QLineEdit* modelField() const { return model_; }
  QLineEdit* serialField() const { return serial_; }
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

 private:
  void validate();

  QLineEdit* model_ = nullptr;
  QLineEdit* serial_ = nullptr;
  QLineEdit* operator_ = nullptr;
  QLabel* hint_ = nullptr;
  QDialogButtonBox* buttons_ = nullptr;
  QLabel* resume_label_ = nullptr;
  QPushButton* new_campaign_button_ = nullptr;
  bool new_campaign_ = false;
};

}  // namespace nf::ui
