// The Results tab's exports: the report as CSV, Markdown or HTML, and its plots as files.
#include <QDir>
#include <QFile>
#include <QFileInfo>
#include <QSize>

#include <string>

#include "nf/bench/report.h"
#include "nf/ui/plots/report_plots.h"
#include "nf/ui/plots/results_panel.h"
#include "results_panel_impl.h"

namespace nf::ui {

using namespace results_detail;

bool ResultsPanel::exportReport(const QString& path) {
  if (!impl_->report) {
    fail(tr("no campaign shown"));
    return false;
  }
  const QString suffix = QFileInfo(path).suffix().toLower();
  std::string text;
  const bool several = !impl_->report->units.empty();
  if (several && (suffix == QLatin1String("csv") || suffix == QLatin1String("md") || suffix == QLatin1String("html") ||
                  suffix == QLatin1String("htm"))) {
    // Every unit's report and their comparison, as `nfbench report` writes a multi-unit campaign.
    text = bench::formatUnitsReport(*impl_->report, suffix == QLatin1String("htm") ? "html" : suffix.toStdString());
  } else if (suffix == QLatin1String("csv")) {
    text = bench::formatCsv(impl_->report->report);
  } else if (suffix == QLatin1String("md")) {
    text = bench::formatMarkdown(impl_->report->report);
  } else if (suffix == QLatin1String("html") || suffix == QLatin1String("htm")) {
    text = bench::formatHtml(impl_->report->report, impl_->report->allan);
  } else {
    fail(tr("%1: unknown report format '%2' (expected csv, md or html)").arg(path, suffix));
    return false;
  }
  QFile f(path);
  if (!f.open(QIODevice::WriteOnly | QIODevice::Truncate) ||
      f.write(text.data(), static_cast<qint64>(text.size())) != static_cast<qint64>(text.size())) {
    fail(tr("%1: cannot write").arg(path));
    return false;
  }
  succeed(tr("Report exported to %1").arg(QFileInfo(path).absoluteFilePath()));
  return true;
}

bool ResultsPanel::exportPlots(const QString& dir, const QString& format, bool say) {
  if (!impl_->report) {
    fail(tr("no campaign shown"));
    return false;
  }
  if (!QDir().mkpath(dir)) {
    fail(tr("%1: cannot create the directory").arg(dir));
    return false;
  }
  const QSize size(1000, 620);
  QString error;
  auto put = [&](PlotWidget& p, const QString& stem) {
    if (p.renderTo(QDir(dir).filePath(stem + QLatin1Char('.') + format), size, &error)) return true;
    fail(error);
    return false;
  };
  if (!put(*impl_->bars, QStringLiteral("rms-bars")) ||
      !put(*impl_->azimuth, QStringLiteral("heading-error-vs-azimuth")))
    return false;
  const bench::Report& r = impl_->report->report;
  PlotWidget conv;
  for (est::Algorithm a : r.algorithms) {
    buildConvergencePlot(conv, a, loadTrialSeries(impl_->seriesOf(), r, a), ConvergenceQuantity::kHeadingError,
                         r.info.converge_threshold_deg);
    if (!put(conv, QStringLiteral("convergence-") + algName(a))) return false;
  }
  if (say) succeed(tr("Plots exported to %1 (%2)").arg(QFileInfo(dir).absoluteFilePath(), format.toUpper()));
  return true;
}

}  // namespace nf::ui
