#pragma once
// Results of a stored campaign: the RMS table per algorithm x azimuth (the numbers of `nfbench
// report`, from loadStoredReport), its bar chart, the per-trial list, the convergence overlay per
// algorithm and the heading error against azimuth; exports the report (CSV/Markdown/HTML) and the
// plots (PNG/SVG/PDF). Reads the database read-only, on the GUI thread (no device is touched). The
// database is the window's (File > Open database); the panel has no Open of its own, so the tabs
// never show two databases. Beside it, "Lab store…" opens the lab's PostgreSQL store read-only
// (docs/lab-store.md) with bench and unit filters; the raw recordings stay on each bench's file.
// A campaign of several units shows one unit at a time (the unit picker: its RMS table, trials,
// plots and verdict) and the units side by side (the "Units compared" tab).
#include <QString>
#include <QWidget>

#include <memory>

class QCheckBox;
class QComboBox;
class QLabel;
class QStandardItemModel;
class QTabWidget;

namespace nf::bench {
struct Report;
struct StoredReport;
}  // namespace nf::bench

namespace nf::ui {

class PlotWidget;

class ResultsPanel : public QWidget {
  Q_OBJECT
 public:
  /// Qt::UserRole of an RMS cell holds rms_deg as a double (the text adds the 95 % interval).
  static constexpr int kValueRole = Qt::UserRole;

  explicit ResultsPanel(QWidget* parent = nullptr);
  ~ResultsPanel() override;

  /// The loaded report, or nullptr before a successful showCampaign().
  const bench::StoredReport* report() const;
  QStandardItemModel* rmsModel() const;     ///< rows algorithms, columns azimuths then "all"
  QStandardItemModel* trialsModel() const;  ///< one row per plan trial
  /// One row per trial without the latch (bench::timingTable: method, poll round trip, IMU clock,
  /// angle residual, heading cost); its tab says when every trial had the latch.
  QStandardItemModel* timingModel() const;
  PlotWidget* barsPlot() const;
  PlotWidget* convergencePlot() const;
  PlotWidget* azimuthPlot() const;
  QComboBox* campaignList() const;  ///< "#id name — date time UTC — status — serial", newest last
  QCheckBox* logScaleBox() const;   ///< the bar chart's log RMS axis (on by default)
  QComboBox* sourceList() const;    ///< "This bench's database" | "Lab store…"
  QComboBox* benchFilter() const;   ///< lab store only: "all benches", then each bench id
  QComboBox* unitFilter() const;    ///< lab store only: "all units", then each serial
  /// A multi-unit campaign: the unit shown ("1 · SN-A", plan order; hidden for a single unit),
  /// the shown unit's verdict line, and the units compared (rows units, columns serial, model,
  /// each algorithm's RMS of all azimuths, verdict; kValueRole of an RMS cell is rms_deg).
  QComboBox* unitPicker() const;
  QLabel* unitVerdictLabel() const;
  QStandardItemModel* unitsModel() const;
  QTabWidget* viewTabs() const;  ///< RMS, Trials, Convergence, Error against azimuth, Units compared
  /// The shown unit (0-based; 0 for a single unit).
  int shownUnit() const;
  bool showsLabStore() const;
  QString lastError() const;
  /// The line under the title: what the last export did, or the last error (empty before any).
  QString actionText() const;

  /// Report by suffix: .csv (statistics), .md, .html. False with lastError() set on failure.
  bool exportReport(const QString& path);
  /// The three plots plus one convergence plot per algorithm into `dir`, format png | svg | pdf.
  /// say: the success is reported (shown and noticeOccurred); the Export button says it once for all formats.
  bool exportPlots(const QString& dir, const QString& format, bool say = true);

 public slots:
  /// Opens `path` read-only and shows its latest campaign (the window calls this when its database
  /// changes). False with lastError() on failure.
  bool setDatabase(const QString& path);
  /// Opens the lab store at `uri` read-only (a postgresql:// URI without a password; 10 s network
  /// timeout) and shows its latest campaign; setDatabase() returns to the bench's file. False with
  /// lastError() on failure (the panel keeps what it showed).
  bool openLabStore(const QString& uri);
  /// The same on a worker thread, as the source list does: a lab server that does not answer holds
  /// the panel's source list (disabled, "opening…" under the title) for up to the 10 s timeout, not
  /// the window. labStoreOpened(ok) when done.
  void openLabStoreInBackground(const QString& uri);
  bool isOpeningLabStore() const;
  /// Shows campaign `id` (<= 0: the latest, of the filters' selection in the lab store) of the open
  /// database or lab store; call after a campaign run.
  bool showCampaign(long long id);
  /// Re-reads the shown campaign (e.g. while or after it runs).
  void reload();
  /// Shows unit `unit` (0-based) of the shown multi-unit campaign, as the picker does; false for
  /// a unit it does not have.
  bool showUnit(int unit);

 signals:
  void errorOccurred(const QString& message);
  /// An action succeeded (an export: where the files went), for the event log.
  void noticeOccurred(const QString& message);
  /// A campaign of the bench's file is shown (not sent for the lab store, whose ids are its own).
  void campaignShown(long long id);
  /// openLabStoreInBackground() finished: the lab store is shown (true) or lastError() says why not.
  void labStoreOpened(bool ok);

 private:
  void fail(const QString& message);
  void succeed(const QString& message);
  void showConvergenceFor(int algorithm_row);
  void showTiming(const nf::bench::Report& report);
  void fillCampaignList(long long shown_id);
  /// The unit picker, the shown unit's verdict and the units compared (results_panel_units.cpp).
  void fillUnits();
  void buildUnits(QTabWidget* tabs);
  struct LabOpening;
  static LabOpening openLab(const QString& uri);
  bool showLab(const QString& uri, LabOpening opened);
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace nf::ui
