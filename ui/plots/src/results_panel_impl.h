#pragma once
// Internal to the Results tab (results_panel*.cpp): the panel's state and the small helpers its
// files share.
#include <QCheckBox>
#include <QComboBox>
#include <QFutureWatcher>
#include <QLabel>
#include <QSplitter>
#include <QStandardItemModel>
#include <QString>
#include <QTableView>

#include <cmath>
#include <functional>
#include <memory>
#include <optional>
#include <vector>

#include "nf/bench/campaign_report.h"
#include "nf/bench/lab_report.h"
#include "nf/database/pg/lab_store.h"
#include "nf/database/store.h"
#include "nf/ui/plots/action_line.h"
#include "nf/ui/plots/plot_widget.h"
#include "nf/ui/plots/results_panel.h"

namespace nf::ui {
namespace results_detail {

inline QString num(double v, int decimals = 3) {
  return std::isfinite(v) ? QString::number(v, 'f', decimals) : QStringLiteral("—");
}

inline QString algName(est::Algorithm a) {
  return QString::fromStdString(std::string(est::algorithmName(a)));
}

// The lab store's URI, shared with File > Publish to lab store.
constexpr const char* kLabUriKey = "lab/uri";
// A lab server that does not answer holds the window this long at most.
constexpr double kLabTimeoutS = 10.0;

inline QString dateOf(const std::string& utc) {
  QString d = QString::fromStdString(utc.substr(0, 16));
  d.replace(QLatin1Char('T'), QLatin1Char(' '));
  return d;
}

}  // namespace results_detail

// What opening the lab store gives, made on a worker thread: shared, as a QFuture's result is
// copied.
struct ResultsPanel::LabOpening {
  std::shared_ptr<db::pg::LabReader> lab;
  std::vector<db::CampaignRecord> campaigns;
  QString error;
};

struct ResultsPanel::Impl {
  QTableView* rms_view = nullptr;
  QTableView* trials_view = nullptr;
  QSplitter* rms_split = nullptr;
  std::optional<db::Store> store;
  QString db_path;
  QString copy_noticed;                               // the older file whose migrated copy the panel has said it reads
  std::shared_ptr<db::pg::LabReader> lab;             // set while the lab store is shown
  QFutureWatcher<LabOpening>* lab_opening = nullptr;  // set while a background open runs
  QString lab_uri;
  QComboBox* source = nullptr;
  QComboBox* bench_filter = nullptr;
  QComboBox* unit_filter = nullptr;
  QWidget* lab_bar = nullptr;

  const db::ResultSource* shown() const {
    if (lab) return lab.get();
    return store ? &*store : nullptr;
  }
  std::function<std::vector<db::SeriesRow>(db::RowId)> seriesOf() const {
    if (lab) return [r = lab.get()](db::RowId id) { return r->trialSeries(id); };
    return [s = &*store](db::RowId id) { return s->trialSeries(id); };
  }
  bench::CampaignSelection selection() const {
    bench::CampaignSelection sel;
    sel.bench_id = bench_filter->currentData().toString().toStdString();
    sel.uut_serial = unit_filter->currentData().toString().toStdString();
    return sel;
  }
  std::optional<bench::StoredReport> report;
  long long shown_id = 0;
  int unit = 0;  // the shown unit of a multi-unit campaign
  QWidget* unit_bar = nullptr;
  QComboBox* unit_picker = nullptr;
  QLabel* unit_verdict = nullptr;
  QStandardItemModel* units = nullptr;
  QTabWidget* tabs = nullptr;
  int units_tab = -1;
  QString last_error;

  QLabel* title = nullptr;
  ActionLine* action = nullptr;  // what the last export or open did, where the operator pressed it
  QComboBox* campaigns = nullptr;
  QComboBox* convergence_algorithm = nullptr;
  QComboBox* convergence_quantity = nullptr;
  QCheckBox* log_scale = nullptr;
  QStandardItemModel* rms = nullptr;
  QStandardItemModel* trials = nullptr;
  QStandardItemModel* timing = nullptr;
  QLabel* timing_note = nullptr;
  PlotWidget* bars = nullptr;
  PlotWidget* convergence = nullptr;
  PlotWidget* azimuth = nullptr;
};

}  // namespace nf::ui
