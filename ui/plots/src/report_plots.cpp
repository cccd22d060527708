#include "nf/ui/plots/report_plots.h"

#include <QDir>
#include <QFile>
#include <QFileInfo>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <stdexcept>

#include "nf/core/units.h"
#include "nf/ui/plots/plot_widget.h"

namespace nf::ui {
namespace {

using nf::units::kDegPerRad;
using nf::units::kPi;

double wrapDeg(double a) {
  double w = std::fmod(a + 180.0, 360.0);
  if (w <= 0) w += 360.0;
  return w - 180.0;
}

QString q(const std::string& s) {
  return QString::fromStdString(s);
}
QString algName(est::Algorithm a) {
  return q(std::string(est::algorithmName(a)));
}

// Colour per algorithm, kept the same on every plot so an operator can read across them.
QColor algorithmColour(est::Algorithm a) {
  switch (a) {
    case est::Algorithm::kFixed:
      return QColor(31, 119, 180);
    case est::Algorithm::kTwoPosition:
      return QColor(255, 127, 14);
    case est::Algorithm::kContinuous:
      return QColor(44, 160, 44);
    case est::Algorithm::kContinuousExt:
      return QColor(214, 39, 40);
  }
  return Qt::black;
}

// The stored series is the heading of the table's zero mark (the filter's estimate), while the
// reference is the IMU's heading at the trial azimuth: the error adds the azimuth back.
double seriesError(const TrialSeries& t, const db::SeriesRow& p) {
  return wrapDeg(p.heading_deg + t.azimuth_deg - t.reference_heading_deg);
}

QString fmtValue(double v) {
  return QString::number(v, 'g', 3);
}

// A shape per algorithm as well as a colour, for overlaps and grey print.
MarkerShape algorithmMarker(est::Algorithm a) {
  switch (a) {
    case est::Algorithm::kFixed:
      return MarkerShape::kCircle;
    case est::Algorithm::kTwoPosition:
      return MarkerShape::kSquare;
    case est::Algorithm::kContinuous:
      return MarkerShape::kTriangle;
    case est::Algorithm::kContinuousExt:
      return MarkerShape::kDiamond;
  }
  return MarkerShape::kCircle;
}

// Dash pattern per algorithm: two ±RMS lines at nearly the same height (continuous and
// continuous-ext often agree) stay two lines.
Qt::PenStyle algorithmDash(est::Algorithm a) {
  switch (a) {
    case est::Algorithm::kFixed:
      return Qt::DashLine;
    case est::Algorithm::kTwoPosition:
      return Qt::DashDotLine;
    case est::Algorithm::kContinuous:
      return Qt::DotLine;
    case est::Algorithm::kContinuousExt:
      return Qt::DashDotDotLine;
  }
  return Qt::DashLine;
}

}  // namespace

int trialNumber(int index) {
  return index + 1;
}

double azimuthPlotX(const bench::Report& report, est::Algorithm algorithm, int repeat, double azimuth_deg) {
  // The group around an azimuth takes at most half the gap to its neighbour (and 16° at most), so
  // groups never overlap; each algorithm has a slot in it and the repeats share the slot's middle 70 %.
  double gap = 360.0;
  for (size_t i = 1; i < report.azimuths_deg.size(); ++i)
    gap = std::min(gap, report.azimuths_deg[i] - report.azimuths_deg[i - 1]);
  const double group = std::min(16.0, 0.5 * gap);
  const int n_alg = std::max<int>(1, static_cast<int>(report.algorithms.size()));
  const auto pos = std::find(report.algorithms.begin(), report.algorithms.end(), algorithm);
  const int slot = pos == report.algorithms.end() ? 0 : static_cast<int>(pos - report.algorithms.begin());
  const double slot_width = group / n_alg;
  int repeats = 1;
  for (const bench::TrialOutcome& t : report.trials) repeats = std::max(repeats, t.repeat + 1);
  const double spread = 0.7 * slot_width;
  const double within = repeats > 1 ? spread * (static_cast<double>(repeat) / (repeats - 1) - 0.5) : 0.0;
  return azimuth_deg - 0.5 * group + (slot + 0.5) * slot_width + within;
}

std::vector<TrialSeries> loadTrialSeries(const db::Store& store, const bench::Report& report,
                                         est::Algorithm algorithm) {
  return loadTrialSeries([&store](db::RowId id) { return store.trialSeries(id); }, report, algorithm);
}

std::vector<TrialSeries> loadTrialSeries(const std::function<std::vector<db::SeriesRow>(db::RowId)>& series_of,
                                         const bench::Report& report, est::Algorithm algorithm) {
  std::vector<TrialSeries> out;
  for (const bench::TrialOutcome& t : report.trials) {
    if (t.algorithm != algorithm || t.status != bench::OutcomeStatus::kCompleted) continue;
    TrialSeries s;
    s.trial_id = std::stoll(t.trial_id);
    s.index = t.index;
    s.azimuth_deg = t.azimuth_deg;
    s.repeat = t.repeat;
    s.reference_heading_deg = t.reference_heading_deg;
    s.series = series_of(s.trial_id);
    out.push_back(std::move(s));
  }
  return out;
}

void buildConvergencePlot(PlotWidget& plot, est::Algorithm algorithm, const std::vector<TrialSeries>& trials,
                          ConvergenceQuantity quantity, double converge_threshold_deg) {
  plot.clear();
  const bool error = quantity == ConvergenceQuantity::kHeadingError;
  plot.setTitle(QStringLiteral("Convergence, %1 (%2 trials)").arg(algName(algorithm)).arg(trials.size()));
  plot.setAxisTitles(QStringLiteral("time [s]"),
                     error ? QStringLiteral("heading error [deg]") : QStringLiteral("heading of the table zero [deg]"));
  plot.setLogLog(false);
  // Many trials make a legend useless; the azimuth is what distinguishes them.
  plot.setLegendVisible(trials.size() <= 12);
  for (const TrialSeries& t : trials) {
    const QString name =
        QStringLiteral("trial %1, az %2°, rep %3").arg(trialNumber(t.index)).arg(t.azimuth_deg).arg(t.repeat + 1);
    std::vector<double> x, y;
    x.reserve(t.series.size());
    y.reserve(t.series.size());
    for (const db::SeriesRow& p : t.series) {
      x.push_back(p.t_s);
      y.push_back(error ? seriesError(t, p) : p.heading_deg);
    }
    CurveOptions o;
    o.width_px = 1.2;
    plot.addCurve(name, o);
    plot.setData(name, x, y);
  }
  if (error && converge_threshold_deg > 0) {
    plot.addHorizontalMarker(converge_threshold_deg, QStringLiteral("+%1° threshold").arg(converge_threshold_deg));
    plot.addHorizontalMarker(-converge_threshold_deg, QStringLiteral("−%1° threshold").arg(converge_threshold_deg),
                             Qt::darkGray, Qt::AlignBottom);
  }
  // The first seconds (coarse alignment) can be off by tens of degrees; clamp so convergence shows.
  if (error) {
    double late_max = 0;
    for (const TrialSeries& t : trials) {
      for (const db::SeriesRow& p : t.series) {
        const double tail_start = t.series.empty() ? 0 : t.series.back().t_s * 0.3;
        if (p.t_s >= tail_start) late_max = std::max(late_max, std::abs(seriesError(t, p)));
      }
    }
    const double lim = std::max({late_max * 1.5, converge_threshold_deg * 3, 0.5});
    if (lim < 180) plot.setYRange(-lim, lim);
  }
  plot.replotNow();
}

void buildHeadingErrorVsAzimuth(PlotWidget& plot, const bench::Report& report, std::optional<est::Algorithm> only) {
  plot.clear();
  plot.setTitle(only ? QStringLiteral("Heading error against azimuth, %1").arg(algName(*only))
                     : QStringLiteral("Heading error against azimuth"));
  plot.setAxisTitles(QStringLiteral("table azimuth [deg]"), QStringLiteral("final heading error [deg]"));
  plot.setLegendVisible(true);
  double amax = 0;
  for (est::Algorithm a : report.algorithms) {
    if (only && a != *only) continue;
    std::vector<double> x, y;
    for (const bench::TrialOutcome& t : report.trials) {
      if (t.algorithm != a || t.status != bench::OutcomeStatus::kCompleted) continue;
      x.push_back(azimuthPlotX(report, a, t.repeat, t.azimuth_deg));
      y.push_back(t.heading_error_deg);
      amax = std::max(amax, std::abs(t.heading_error_deg));
    }
    CurveOptions o;
    o.style = CurveStyle::kPoints;
    o.color = algorithmColour(a);
    o.width_px = 2.2;
    o.marker = algorithmMarker(a);
    o.z = 1;  // the points over every ±RMS line
    plot.addCurve(algName(a), o);
    plot.setData(algName(a), x, y);
    if (const bench::ReportRow* all = bench::findRow(report, a, std::nullopt); all && std::isfinite(all->rms_deg)) {
      // Dashed ±RMS lines (filled bands of four algorithms would stack into mud), across the whole
      // x range: the points sit up to 8° either side of their azimuth.
      const double pad_az = report.azimuths_deg.size() > 1 ? 15.0 : 30.0;
      const double lo_az = (report.azimuths_deg.empty() ? 0 : report.azimuths_deg.front()) - pad_az;
      const double hi_az = (report.azimuths_deg.empty() ? 360 : report.azimuths_deg.back()) + pad_az;
      CurveOptions ol;
      ol.color = algorithmColour(a);
      ol.dashed = true;
      ol.dash = algorithmDash(a);
      ol.width_px = 1.2;
      const QString upper = QStringLiteral("%1 ±RMS (%2°)").arg(algName(a), fmtValue(all->rms_deg));
      plot.addCurve(upper, ol);
      plot.setData(upper, {lo_az, hi_az}, {all->rms_deg, all->rms_deg});
      ol.in_legend = false;
      const QString lower = QStringLiteral("%1 -RMS").arg(algName(a));
      plot.addCurve(lower, ol);
      plot.setData(lower, {lo_az, hi_az}, {-all->rms_deg, -all->rms_deg});
      amax = std::max(amax, all->rms_deg);
    }
  }
  plot.addHorizontalMarker(0.0, QString(), Qt::gray);
  const double pad = report.azimuths_deg.size() > 1 ? 15.0 : 30.0;
  const double lo_az = report.azimuths_deg.empty() ? 0 : report.azimuths_deg.front();
  const double hi_az = report.azimuths_deg.empty() ? 360 : report.azimuths_deg.back();
  plot.setXRange(lo_az - pad, hi_az + pad);
  const double lim = std::max(amax * 1.2, 0.05);
  plot.setYRange(-lim, lim);
  plot.replotNow();
}

void buildRmsBars(PlotWidget& plot, const bench::Report& report, bool log_y) {
  plot.clear();
  plot.setTitle(QStringLiteral("RMS heading error per algorithm and azimuth, 95 % interval, predicted σ"));
  plot.setAxisTitles(QStringLiteral("table azimuth [deg]"), QStringLiteral("RMS heading error [deg]"));
  plot.setLegendVisible(true);
  plot.setLogX(false);
  plot.setLogY(log_y);
  QStringList categories;
  for (double az : report.azimuths_deg) categories << QStringLiteral("%1°").arg(az);
  categories << QStringLiteral("all");
  QStringList series;
  for (est::Algorithm a : report.algorithms) series << algName(a);
  const double nan = std::nan("");
  std::vector<std::vector<double>> values, lower, upper, predicted;
  double vmax = 0;
  double value_max = 0;  // of the bars and predictions alone
  double vmin = std::numeric_limits<double>::infinity();
  for (int c = 0; c < categories.size(); ++c) {
    std::vector<double> row, lo, hi, pred;
    const std::optional<double> az =
        c < static_cast<int>(report.azimuths_deg.size()) ? std::optional<double>(report.azimuths_deg[c]) : std::nullopt;
    for (est::Algorithm a : report.algorithms) {
      const bench::ReportRow* r = bench::findRow(report, a, az);
      const bool has = r && std::isfinite(r->rms_deg);
      row.push_back(has ? r->rms_deg : 0.0);
      lo.push_back(has ? r->rms_lo_deg : nan);
      hi.push_back(has ? r->rms_hi_deg : nan);
      pred.push_back(r ? r->predicted_sigma_deg : nan);
      for (double v : {row.back(), pred.back()})
        if (std::isfinite(v)) value_max = std::max(value_max, v);
      for (double v : {row.back(), lo.back(), hi.back(), pred.back()}) {
        if (!std::isfinite(v) || v <= 0) continue;
        vmax = std::max(vmax, v);
        vmin = std::min(vmin, v);
      }
    }
    values.push_back(std::move(row));
    lower.push_back(std::move(lo));
    upper.push_back(std::move(hi));
    predicted.push_back(std::move(pred));
  }
  // Linear: the interval of two trials reaches 30 × its RMS, which would flatten every bar; the
  // axis ends at 2.5 × the tallest bar or prediction and longer intervals run off the top.
  double y_lo = 0.0;
  double y_hi = std::max(std::min(vmax, 2.5 * value_max) * 1.05, 0.01);
  if (log_y && std::isfinite(vmin)) {
    // Whole decades around every bar, interval end and prediction.
    y_lo = std::pow(10.0, std::floor(std::log10(vmin)));
    y_hi = std::pow(10.0, std::ceil(std::log10(vmax * 1.05)));
    // A group without trials has no bar: zero height at the bottom of the axis (log 0 is -inf).
    for (auto& row : values)
      for (double& v : row)
        if (v <= 0) v = y_lo;
  }
  plot.setBars(categories, series, values);
  plot.setBarIntervals(QString::fromUtf8(kRmsIntervalCurve), lower, upper);
  plot.setBarMarkers(QString::fromUtf8(kPredictedSigmaCurve), predicted);
  plot.setYRange(y_lo, y_hi);
  plot.replotNow();
}

std::vector<AllanSeries> allanSeriesFromRows(const std::vector<bench::AllanCurveRow>& rows) {
  std::vector<AllanSeries> out;
  std::map<std::string, size_t> at;
  for (const bench::AllanCurveRow& r : rows) {
    auto it = at.find(r.dataset);
    if (it == at.end()) {
      it = at.emplace(r.dataset, out.size()).first;
      out.push_back(AllanSeries{r.dataset, {}, {}, {}, {}});
    }
    AllanSeries& s = out[it->second];
    s.tau_s.push_back(r.tau_s);
    s.adev.push_back(r.adev);
    s.lo.push_back(r.lo);
    s.hi.push_back(r.hi);
  }
  return out;
}

std::vector<est::allan::Point> allanPointsFromSeries(const AllanSeries& s) {
  std::vector<est::allan::Point> pts;
  for (size_t i = 0; i < s.tau_s.size(); ++i) {
    est::allan::Point p;
    p.tau = s.tau_s[i];
    p.deviation = s.adev[i];
    p.lo = s.lo[i];
    p.hi = s.hi[i];
    const double half = 0.5 * (s.hi[i] - s.lo[i]);
    p.edf = half > 0 && s.adev[i] > 0 ? 0.5 * (s.adev[i] / half) * (s.adev[i] / half) : 1.0;
    pts.push_back(p);
  }
  return pts;
}

void buildAllanPlot(PlotWidget& plot, const std::vector<AllanSeries>& series, const std::vector<AllanFitLine>& fits,
                    const std::string& unit) {
  plot.clear();
  plot.setTitle(QStringLiteral("Allan deviation"));
  plot.setAxisTitles(QStringLiteral("averaging time τ [s]"), QStringLiteral("Allan deviation σ(τ) [%1]").arg(q(unit)));
  plot.setLogLog(true);
  plot.setLegendVisible(true);
  double tmin = 0, tmax = 0;
  for (const AllanSeries& s : series) {
    CurveOptions o;
    o.style = CurveStyle::kErrorBars;
    o.width_px = 1.6;
    plot.addCurve(q(s.name), o);
    plot.setErrorBars(q(s.name), s.tau_s, s.adev, s.lo, s.hi);
    for (double t : s.tau_s) {
      if (t <= 0) continue;
      tmin = tmin == 0 ? t : std::min(tmin, t);
      tmax = std::max(tmax, t);
    }
  }
  if (tmin <= 0 || tmax <= tmin) {
    plot.replotNow();
    return;
  }
  constexpr int kN = 60;
  std::vector<double> taus(kN);
  for (int i = 0; i < kN; ++i) taus[i] = tmin * std::pow(tmax / tmin, static_cast<double>(i) / (kN - 1));
  for (const AllanFitLine& f : fits) {
    std::vector<double> model(kN);
    for (int i = 0; i < kN; ++i) model[i] = est::allan::modelDeviation(f.fit, taus[i]);
    // The model is wide and translucent under its terms (z below them): where one term dominates,
    // its dashed line lies on the model and must stay visible on it.
    CurveOptions o;
    o.width_px = 4.0;
    o.color = QColor(40, 40, 40, 90);
    o.z = -1;
    const QString total = QStringLiteral("%1: fitted model").arg(q(f.name));
    plot.addCurve(total, o);
    plot.setData(total, taus, model);
    // Individual terms, dotted, labelled with their value in datasheet units.
    struct Line {
      bool on;
      QString label;
      double (*sigma)(double value, double tau);
      double value;
    };
    const est::allan::NoiseFit& n = f.fit;
    const Line lines[] = {
        {n.white_rate.fitted && n.white_rate.value > 0,
         QStringLiteral("ARW N = %1 deg/√h").arg(fmtValue(n.white_rate.value / 60.0)),
         [](double v, double t) { return v / std::sqrt(t); }, n.white_rate.value},
        {n.bias_instability.fitted && n.bias_instability.value > 0,
         QStringLiteral("bias instability B = %1 %2").arg(fmtValue(n.bias_instability.value), q(unit)),
         [](double v, double) { return v * std::sqrt(2.0 * std::log(2.0) / kPi); }, n.bias_instability.value},
        {n.rate_random_walk.fitted && n.rate_random_walk.value > 0,
         QStringLiteral("RRW K = %1 deg/h/√h").arg(fmtValue(n.rate_random_walk.value * 60.0)),
         [](double v, double t) { return v * std::sqrt(t / 3.0); }, n.rate_random_walk.value},
    };
    for (const Line& l : lines) {
      if (!l.on) continue;
      std::vector<double> y(kN);
      for (int i = 0; i < kN; ++i) y[i] = l.sigma(l.value, taus[i]);
      CurveOptions lo;
      lo.dashed = true;
      lo.width_px = 1.4;
      lo.z = 1;
      const QString name = QStringLiteral("%1: %2").arg(q(f.name), l.label);
      plot.addCurve(name, lo);
      plot.setData(name, taus, y);
    }
  }
  plot.replotNow();
}

void buildCovariancePlot(PlotWidget& plot, const std::vector<CovarianceCurve>& curves, bool log_y) {
  plot.clear();
  // Short: the legend beside the curves leaves the title the canvas width (solid / dashed are in it).
  plot.setTitle(QStringLiteral("Covariance analysis: heading σ"));
  plot.setAxisTitles(QStringLiteral("time [s]"), QStringLiteral("heading error 1σ [deg]"));
  plot.setLogX(false);
  plot.setLogY(log_y);
  plot.setLegendVisible(true);
  for (const CovarianceCurve& c : curves) {
    std::vector<double> t, rep, tru;
    for (const est::CovariancePoint& p : c.points) {
      t.push_back(p.time);
      rep.push_back(p.filter_heading_sigma * kDegPerRad);
      tru.push_back(p.true_heading_sigma * kDegPerRad);
    }
    CurveOptions o;
    o.color = algorithmColour(c.algorithm);
    o.width_px = 1.8;
    if (c.algorithm == est::Algorithm::kContinuousExt) {
      // continuous and continuous-ext predict nearly the same σ: drawn last at the same width the
      // red line hid the green one. It goes underneath, wide and translucent.
      o.color.setAlpha(140);
      o.width_px = 4.0;
      o.z = -1;
    }
    const QString reported = QStringLiteral("%1 reported").arg(algName(c.algorithm));
    plot.addCurve(reported, o);
    plot.setData(reported, t, rep);
    o.dashed = true;
    const QString truth = QStringLiteral("%1 true").arg(algName(c.algorithm));
    plot.addCurve(truth, o);
    plot.setData(truth, t, tru);
  }
  plot.replotNow();
}

void buildDesignPlot(PlotWidget& plot, const bench::CampaignDesign& design, double target_deg) {
  plot.clear();
  plot.setTitle(QStringLiteral("Design: true heading σ at the best rate"));
  plot.setAxisTitles(QStringLiteral("fine alignment [s]"), QStringLiteral("heading error 1σ [deg]"));
  plot.setLogX(false);
  plot.setLogY(true);
  plot.setLegendVisible(true);
  for (est::Algorithm a : est::kAllAlgorithms) {
    std::map<double, double> best;  // fine_s -> smallest σ over the rates
    for (const bench::DesignCell& c : design.grid) {
      if (c.algorithm != a) continue;
      auto it = best.find(c.fine_s);
      if (it == best.end() || c.sigma_deg < it->second) best[c.fine_s] = c.sigma_deg;
    }
    if (best.empty()) continue;
    std::vector<double> t, sigma;
    for (const auto& [fine, s] : best) {
      t.push_back(fine);
      sigma.push_back(s);
    }
    CurveOptions o;
    o.color = algorithmColour(a);
    o.width_px = 1.8;
    if (a == est::Algorithm::kContinuousExt) {
      // As on the covariance plot: continuous and continuous-ext nearly coincide.
      o.color.setAlpha(140);
      o.width_px = 4.0;
      o.z = -1;
    }
    plot.addCurve(algName(a), o);
    plot.setData(algName(a), t, sigma);
  }
  plot.addHorizontalMarker(target_deg, QStringLiteral("target %1°").arg(target_deg, 0, 'g', 3), Qt::darkRed);
  plot.replotNow();
}

std::vector<std::string> renderReportPlots(const db::Store& read, db::Store* write, db::RowId campaign_id,
                                           const std::string& dir, const std::vector<std::string>& formats) {
  for (const std::string& f : formats) {
    if (f != "png" && f != "svg" && f != "pdf")
      throw std::runtime_error("plot format '" + f + "' is not one of png, svg, pdf");
  }
  const QString qdir = q(dir);
  if (!QDir().mkpath(qdir)) throw std::runtime_error("--plots " + dir + ": cannot create the directory");
  const bench::StoredReport stored = bench::loadStoredReport(read, campaign_id);
  const QSize size(1000, 620);
  std::vector<std::string> written;

  PlotWidget plot;
  plot.resize(size);
  auto output = [&](const std::string& stem, const std::string& kind) {
    for (const std::string& f : formats) {
      const QString path = QDir(qdir).filePath(q(stem + "." + f));
      QString error;
      if (!plot.renderTo(path, size, &error)) throw std::runtime_error(error.toStdString());
      written.push_back(path.toStdString());
      if (write && !kind.empty()) {
        QFile file(path);
        if (!file.open(QIODevice::ReadOnly)) throw std::runtime_error(path.toStdString() + ": cannot read back");
        const QByteArray bytes = file.readAll();
        db::PlotRecord rec;
        rec.campaign_id = stored.campaign_id;
        rec.kind = kind;
        rec.format = f;
        rec.data.assign(bytes.begin(), bytes.end());
        write->storePlot(rec);
      }
    }
  };

  for (est::Algorithm a : stored.report.algorithms) {
    buildConvergencePlot(plot, a, loadTrialSeries(read, stored.report, a), ConvergenceQuantity::kHeadingError,
                         stored.report.info.converge_threshold_deg);
    const std::string name(est::algorithmName(a));
    output("convergence-" + name, "convergence-" + name);
  }
  buildHeadingErrorVsAzimuth(plot, stored.report);
  output("heading-error-vs-azimuth", "");
  buildRmsBars(plot, stored.report, /*log_y=*/true);
  output("rms-bars", "");
  if (!stored.allan.empty()) {
    const std::vector<AllanSeries> series = allanSeriesFromRows(stored.allan);
    std::vector<AllanFitLine> fits;
    // The fit of the compensated curve is what the datasheet comparison needs; fit the last
    // dataset (after compensation) only, so the plot does not drown in lines.
    const AllanSeries& last = series.back();
    const std::vector<est::allan::Point> pts = allanPointsFromSeries(last);
    if (pts.size() >= 4) {
      est::allan::FitOptions fo;
      fo.quantization = false;
      fo.rate_ramp = false;
      try {
        fits.push_back({last.name, est::allan::fitNoiseTerms(pts, fo)});
      } catch (const std::exception&) {
        // An unfit curve is still worth plotting; the panel shows the fit error.
      }
    }
    buildAllanPlot(plot, series, fits);
    output("allan-east-gyro", "allan");
  }
  return written;
}

}  // namespace nf::ui
