// The Results tab's lab store: opened on a worker thread (a server that does not answer must not
// hold the window), then its benches and units as filters.
#include <QSettings>
#include <QSignalBlocker>
#include <QtConcurrent/QtConcurrentRun>

#include <set>
#include <string>

#include "nf/ui/plots/results_panel.h"
#include "results_panel_impl.h"

namespace nf::ui {

using namespace results_detail;

ResultsPanel::LabOpening ResultsPanel::openLab(const QString& uri) {
  LabOpening out;
  try {
    const std::string text = uri.toStdString();
    if (!db::pg::isLabConnection(text)) {
      throw std::runtime_error("'" + db::pg::redactConninfo(text) + "' is not a libpq connection string");
    }
    db::pg::requireNoPassword(text, "lab store");
    out.lab = db::pg::LabReader::open(text, kLabTimeoutS);
    out.campaigns = out.lab->campaigns();
  } catch (const std::exception& e) {
    out.lab.reset();
    out.error = QString::fromStdString(e.what());
  }
  return out;
}

bool ResultsPanel::openLabStore(const QString& uri) {
  return showLab(uri, openLab(uri));
}

bool ResultsPanel::isOpeningLabStore() const {
  return impl_->lab_opening != nullptr;
}

void ResultsPanel::openLabStoreInBackground(const QString& uri) {
  if (impl_->lab_opening != nullptr) return;
  impl_->lab_opening = new QFutureWatcher<LabOpening>(this);
  impl_->source->setEnabled(false);
  impl_->action->showDone(tr("opening the lab store %1… (up to %2 s)").arg(uri).arg(kLabTimeoutS));
  connect(impl_->lab_opening, &QFutureWatcher<LabOpening>::finished, this, [this, uri] {
    LabOpening opened = impl_->lab_opening->result();
    impl_->lab_opening->deleteLater();
    impl_->lab_opening = nullptr;
    impl_->source->setEnabled(true);
    const bool ok = showLab(uri, std::move(opened));
    if (ok) {
      impl_->action->showDone(tr("lab store %1 open").arg(uri));
    } else {
      const QSignalBlocker block(impl_->source);
      impl_->source->setCurrentIndex(impl_->lab ? 1 : 0);
    }
    emit labStoreOpened(ok);
  });
  impl_->lab_opening->setFuture(QtConcurrent::run([uri] { return openLab(uri); }));
}

bool ResultsPanel::showLab(const QString& uri, LabOpening opened) {
  if (!opened.lab) {
    fail(opened.error);
    return false;
  }
  std::shared_ptr<db::pg::LabReader> lab = std::move(opened.lab);
  const std::vector<db::CampaignRecord>& all = opened.campaigns;
  impl_->lab = std::move(lab);
  impl_->lab_uri = QString::fromStdString(db::pg::redactConninfo(uri.toStdString()));
  QSettings().setValue(kLabUriKey, uri);
  std::set<std::string> benches, units;
  for (const db::CampaignRecord& c : all) {
    benches.insert(c.provenance.bench_id);
    if (!c.provenance.uut_serial.empty()) units.insert(c.provenance.uut_serial);
  }
  {
    const QSignalBlocker b1(impl_->bench_filter), b2(impl_->unit_filter), b3(impl_->source);
    impl_->bench_filter->clear();
    impl_->bench_filter->addItem(tr("all benches"), QString());
    for (const std::string& b : benches)
      impl_->bench_filter->addItem(QString::fromStdString(b), QString::fromStdString(b));
    impl_->unit_filter->clear();
    impl_->unit_filter->addItem(tr("all units"), QString());
    for (const std::string& u : units)
      impl_->unit_filter->addItem(QString::fromStdString(u), QString::fromStdString(u));
    impl_->source->setCurrentIndex(1);
  }
  impl_->lab_bar->show();
  return showCampaign(0);
}

}  // namespace nf::ui
