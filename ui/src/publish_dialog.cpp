#include "nf/ui/publish_dialog.h"

#include <QCheckBox>
#include <QDialogButtonBox>
#include <QFormLayout>
#include <QLabel>
#include <QLineEdit>
#include <QProgressBar>
#include <QPushButton>
#include <QSettings>
#include <QTimer>
#include <QVBoxLayout>

#include <atomic>
#include <cmath>
#include <mutex>
#include <thread>

#include "nf/database/pg/lab_store.h"
#include "nf/database/store.h"

namespace nf::ui {
namespace {

constexpr const char* kLabUriKey = "lab/uri";  // shared with the Results tab's lab store
constexpr int kBarSteps = 1000;

// What the worker thread and the dialog share: the dialog polls it (10 Hz), so the worker never
// touches a widget and outlives nothing it points to.
struct Shared {
  std::atomic<bool> cancel{false};
  std::mutex mutex;
  double fraction = 0.0;
  bool ended = false;
  bool ok = false;
  std::string line;
};

}  // namespace

struct PublishDialog::Impl {
  QString db_path;
  QLineEdit* uri = nullptr;
  QCheckBox* raw = nullptr;
  QPushButton* publish = nullptr;
  QPushButton* cancel = nullptr;
  QProgressBar* bar = nullptr;
  QLabel* result = nullptr;
  QTimer* poll = nullptr;
  std::shared_ptr<Shared> shared;
  std::thread worker;

  void join() {
    if (worker.joinable()) worker.join();
  }
};

PublishDialog::PublishDialog(const QString& db_path, QWidget* parent)
    : QDialog(parent), impl_(std::make_unique<Impl>()) {
  setWindowTitle(tr("Publish to lab store"));
  impl_->db_path = db_path;
  impl_->uri = new QLineEdit(QSettings().value(kLabUriKey).toString());
  impl_->uri->setPlaceholderText(QStringLiteral("postgresql://bench-3@labserver/nfbench_lab"));
  impl_->uri->setToolTip(
      tr("The lab's PostgreSQL store (docs/lab-store.md). No password here: libpq takes it from ~/.pgpass "
         "(PGPASSFILE), a service file or PGPASSWORD"));
  impl_->uri->setMinimumWidth(420);
  impl_->raw = new QCheckBox(tr("also the raw IMU recordings and bus logs"));
  impl_->bar = new QProgressBar;
  impl_->bar->setRange(0, kBarSteps);
  impl_->bar->setValue(0);
  impl_->result = new QLabel(tr("Copies every campaign of %1 that the lab store does not have yet; the file is only "
                                "read.")
                                 .arg(db_path));
  impl_->result->setWordWrap(true);
  // Room for the longest summary (with raw chunks) from the start: a dialog does not grow with a
  // word-wrapped label, which would squeeze the URI field instead.
  impl_->result->setMinimumHeight(6 * impl_->result->fontMetrics().lineSpacing());
  impl_->result->setAlignment(Qt::AlignLeft | Qt::AlignTop);
  impl_->result->setTextInteractionFlags(Qt::TextSelectableByMouse);
  auto* buttons = new QDialogButtonBox;
  impl_->publish = buttons->addButton(tr("Publish"), QDialogButtonBox::AcceptRole);
  impl_->cancel = buttons->addButton(tr("Cancel publish"), QDialogButtonBox::ActionRole);
  impl_->cancel->setEnabled(false);
  impl_->cancel->setToolTip(tr("Stops before the next trial; what is published stays, the next publish goes on"));
  QPushButton* close = buttons->addButton(QDialogButtonBox::Close);
  auto* form = new QFormLayout;
  form->addRow(tr("Database:"), new QLabel(db_path));
  form->addRow(tr("Lab store:"), impl_->uri);
  form->addRow(QString(), impl_->raw);
  auto* layout = new QVBoxLayout(this);
  layout->addLayout(form);
  layout->addWidget(impl_->bar);
  layout->addWidget(impl_->result);
  layout->addWidget(buttons);

  impl_->poll = new QTimer(this);
  impl_->poll->setInterval(100);
  connect(impl_->poll, &QTimer::timeout, this, &PublishDialog::poll);
  connect(impl_->publish, &QPushButton::clicked, this, &PublishDialog::start);
  connect(impl_->cancel, &QPushButton::clicked, this, &PublishDialog::cancel);
  connect(close, &QPushButton::clicked, this, &PublishDialog::reject);
}

PublishDialog::~PublishDialog() {
  if (impl_->shared) impl_->shared->cancel = true;
  impl_->join();
}

QLineEdit* PublishDialog::uriEdit() const {
  return impl_->uri;
}
QCheckBox* PublishDialog::rawBox() const {
  return impl_->raw;
}
QPushButton* PublishDialog::publishButton() const {
  return impl_->publish;
}
QPushButton* PublishDialog::cancelButton() const {
  return impl_->cancel;
}
QProgressBar* PublishDialog::progressBar() const {
  return impl_->bar;
}
QString PublishDialog::resultText() const {
  return impl_->result->text();
}
bool PublishDialog::isPublishing() const {
  return impl_->worker.joinable();
}

bool PublishDialog::start() {
  if (isPublishing()) return false;
  const std::string uri = impl_->uri->text().trimmed().toStdString();
  try {
    if (!db::pg::isLabConnection(uri)) {
      throw std::runtime_error("lab store: '" + db::pg::redactConninfo(uri) + "' is not a libpq connection string");
    }
    db::pg::requireNoPassword(uri, "lab store");
  } catch (const std::exception& e) {
    end(false, QString::fromStdString(e.what()));
    return false;
  }
  QSettings().setValue(kLabUriKey, QString::fromStdString(uri));
  auto shared = std::make_shared<Shared>();
  impl_->shared = shared;
  const std::string db_path = impl_->db_path.toStdString();
  const bool raw = impl_->raw->isChecked();
  impl_->worker = std::thread([shared, db_path, uri, raw] {
    bool ok = false;
    std::string line;
    try {
      db::OpenMode mode;
      mode.create_if_missing = false;
      mode.read_only = true;
      const db::Store local = db::Store::open(db_path, mode);
      db::pg::PublishOptions options;
      options.raw = raw;
      // A lab server that stops answering fails the publish in seconds, not the TCP default.
      options.network_timeout_s = 10.0;
      options.cancelled = [shared] { return shared->cancel.load(); };
      options.step = [shared](int campaign, int campaigns, std::size_t trial, std::size_t trials) {
        const std::lock_guard<std::mutex> lock(shared->mutex);
        shared->fraction = (campaign + static_cast<double>(trial - 1) / static_cast<double>(trials)) / campaigns;
      };
      const db::pg::PublishSummary s = db::pg::publish(local, uri, options);
      line = (s.cancelled ? "publish cancelled before the end (run it again to go on): published " : "published ") +
             db_path + " to " + db::pg::redactConninfo(uri) + ": " + db::pg::describe(s, raw);
      ok = !s.cancelled;
    } catch (const std::exception& e) {
      line = e.what();
    }
    const std::lock_guard<std::mutex> lock(shared->mutex);
    shared->ended = true;
    shared->ok = ok;
    shared->line = line;
    if (ok) shared->fraction = 1.0;
  });
  impl_->bar->setValue(0);
  impl_->result->setText(tr("Publishing to %1 …").arg(QString::fromStdString(db::pg::redactConninfo(uri))));
  impl_->publish->setEnabled(false);
  impl_->uri->setEnabled(false);
  impl_->raw->setEnabled(false);
  impl_->cancel->setEnabled(true);
  impl_->poll->start();
  return true;
}

void PublishDialog::cancel() {
  if (!impl_->shared || !isPublishing()) return;
  impl_->shared->cancel = true;
  impl_->cancel->setEnabled(false);
  impl_->result->setText(tr("Cancelling: the publish stops before the next trial …"));
}

void PublishDialog::reject() {
  if (isPublishing()) {
    // Closing mid-publish: stop between two trials and wait for that (the network timeout bounds it).
    impl_->shared->cancel = true;
    impl_->join();
    poll();
  }
  QDialog::reject();
}

void PublishDialog::poll() {
  if (!impl_->shared) return;
  bool ended = false;
  bool ok = false;
  std::string line;
  double fraction = 0.0;
  {
    const std::lock_guard<std::mutex> lock(impl_->shared->mutex);
    ended = impl_->shared->ended;
    ok = impl_->shared->ok;
    line = impl_->shared->line;
    fraction = impl_->shared->fraction;
  }
  impl_->bar->setValue(static_cast<int>(std::lround(fraction * kBarSteps)));
  if (!ended) return;
  impl_->join();
  impl_->poll->stop();
  end(ok, QString::fromStdString(line));
}

void PublishDialog::end(bool ok, const QString& line) {
  impl_->shared.reset();
  impl_->result->setText(line);
  impl_->publish->setEnabled(true);
  impl_->uri->setEnabled(true);
  impl_->raw->setEnabled(true);
  impl_->cancel->setEnabled(false);
  emit publishEnded(ok, line);
}

}  // namespace nf::ui
