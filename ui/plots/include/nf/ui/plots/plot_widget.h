#pragma once
// The one place Qwt is wrapped (docs/contributing.md §6): panels and the offscreen renderer speak in curves,
// axes and files; QwtPlot stays behind the pimpl. Replots are coalesced by a single-shot timer so a
// live feed at 100 Hz costs at most ~10 repaints a second.

#include <QColor>
#include <QSize>
#include <QString>
#include <QStringList>
#include <QWidget>

#include <memory>
#include <vector>

class QImage;

namespace nf::ui {

enum class CurveStyle {
  Line,       // polyline through the samples
  Points,     // markers only
  Band,       // filled area between a lower and an upper curve (e.g. +/- 1 sigma)
  ErrorBars,  // markers with vertical intervals (Allan deviation confidence intervals)
};

struct CurveOptions {
  CurveStyle style = CurveStyle::Line;
  QColor color;           // invalid = next colour of the palette
  double width_px = 1.5;  // line width or marker size
  bool dashed = false;
  bool in_legend = true;
  int max_points = 0;  // > 0: append() keeps only the newest max_points (live rolling window)
};

class PlotWidget : public QWidget {
  Q_OBJECT
 public:
  // Replot coalescing period; appends between two ticks cost one repaint.
  static constexpr int kReplotIntervalMs = 100;

  explicit PlotWidget(QWidget* parent = nullptr);
  ~PlotWidget() override;

  void setTitle(const QString& title);
  // Titles carry the unit, e.g. "time [s]", "heading error [deg]".
  void setAxisTitles(const QString& x_title, const QString& y_title);
  void setLogX(bool on);
  void setLogY(bool on);
  void setLogLog(bool on) {
    setLogX(on);
    setLogY(on);
  }
  void setLegendVisible(bool on);
  void setGridVisible(bool on);
  // Fixed axis ranges; an unset axis autoscales. clearRanges() returns both to autoscale.
  void setXRange(double min, double max);
  void setYRange(double min, double max);
  void clearRanges();

  // Curves are addressed by their name (the legend text). Adding an existing name replaces its style.
  void addCurve(const QString& name, const CurveOptions& options = {});
  bool hasCurve(const QString& name) const;
  void removeCurve(const QString& name);
  void clear();  // every curve, bar chart and marker; axes back to autoscale
  QStringList curveNames() const;
  // Number of samples held by a curve (for tests and status bars); 0 for an unknown name.
  int sampleCount(const QString& name) const;

  // Buffered: the point appears at the next timer tick. Creates a Line curve if `name` is unknown.
  void append(const QString& name, double x, double y);
  // Whole-series setters (replace the data; replot is coalesced as for append).
  void setData(const QString& name, const std::vector<double>& x, const std::vector<double>& y);
  // Band: filled between lower[i] and upper[i] at x[i].
  void setBand(const QString& name, const std::vector<double>& x, const std::vector<double>& lower,
               const std::vector<double>& upper);
  // ErrorBars: y[i] with the interval [lower[i], upper[i]] at x[i].
  void setErrorBars(const QString& name, const std::vector<double>& x, const std::vector<double>& y,
                    const std::vector<double>& lower, const std::vector<double>& upper);
  // Grouped bar chart: one group per category (x axis labels), one bar per series in each group;
  // values[category][series]. Replaces any previous bar chart.
  void setBars(const QStringList& categories, const QStringList& series,
               const std::vector<std::vector<double>>& values);
  // A vertical or horizontal reference line with a label (e.g. the true heading); the label sits
  // above (AlignTop) or below (AlignBottom) a horizontal line, right of a vertical one.
  void addVerticalMarker(double x, const QString& label, const QColor& color = Qt::darkGray);
  void addHorizontalMarker(double y, const QString& label, const QColor& color = Qt::darkGray,
                           Qt::Alignment side = Qt::AlignTop);

  // Repaint now instead of at the next tick (before grab() or renderTo()).
  void replotNow();
  // Number of repaints done since construction (tests check the coalescing).
  int replotCount() const;

  // Offscreen-safe rendering of the plot (not the surrounding widget) at `size` pixels:
  // .png (QImage), .svg (QSvgGenerator), .pdf (QwtPlotRenderer::renderDocument). Returns false
  // and sets *error to a one-line message (unknown suffix, file not writable).
  bool renderTo(const QString& path, const QSize& size, QString* error = nullptr);
  QImage renderImage(const QSize& size);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace nf::ui
