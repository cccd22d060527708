#pragma once
// File > Publish to lab store: copies the window's database to the lab's PostgreSQL store
// (db::pg::publish, docs/lab-store.md) on a worker thread, with a progress bar. The URI is
// remembered (QSettings "lab/uri", shared with the Results tab's lab store); a password in it is
// refused before anything connects. Cancel stops between two trials (each trial is one
// transaction, so nothing is half-published; the next publish goes on from there); closing the
// dialog while it runs cancels and waits for that.
#include <QDialog>
#include <QString>

#include <memory>

class QCheckBox;
class QLabel;
class QLineEdit;
class QProgressBar;
class QPushButton;

namespace nf::ui {

class PublishDialog : public QDialog {
  Q_OBJECT
 public:
  /// Publishes `db_path` (opened read-only).
  explicit PublishDialog(const QString& db_path, QWidget* parent = nullptr);
  ~PublishDialog() override;

  QLineEdit* uriEdit() const;
  QCheckBox* rawBox() const;
  QPushButton* publishButton() const;
  QPushButton* cancelButton() const;
  QProgressBar* progressBar() const;
  QString resultText() const;  ///< the last run's line (summary or error), as the dialog shows it
  bool isPublishing() const;

 public slots:
  /// Starts publishing (false when the URI is refused or a publish runs already).
  bool start();
  /// Asks the running publish to stop before its next trial.
  void cancel();

 signals:
  /// The publish ended: ok with the summary line, or the error's line (also when cancelled).
  void publishEnded(bool ok, const QString& line);

 protected:
  void reject() override;

 private:
  void poll();
  void end(bool ok, const QString& line);
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace nf::ui
