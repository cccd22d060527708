#pragma once
// The one place Qwt is wrapped (docs/contributing.md §6): panels and the offscreen renderer speak in curves,
// axes and files; QwtPlot stays behind the pimpl. Replots are coalesced by a single-shot timer so a
// live feed at 100 Hz costs at most ~10 repaints a second. Every plot zooms (drag a rectangle), pans
// (Ctrl+drag or the middle button) and magnifies (wheel); a right click returns to the plot's own
// view (docs/plots.md "Zoom, pan and reset").

#include <QColor>
#include <QPointF>
#include <QSize>
#include <QString>
#include <QStringList>
#include <QWidget>

#include <memory>
#include <vector>

class QImage;

namespace nf::ui {

enum class CurveStyle {
  kLine,       // polyline through the samples
  kPoints,     // markers only
  kBand,       // filled area between a lower and an upper curve (e.g. +/- 1 sigma)
  kErrorBars,  // markers with vertical intervals (Allan deviation confidence intervals)
};

// Marker of a Points / ErrorBars curve: four algorithms on one plot need four shapes, not only four
// colours, to be told apart where they overlap and in grey print.
enum class MarkerShape { kCircle, kSquare, kTriangle, kDiamond, kHLine };

struct CurveOptions {
  CurveStyle style = CurveStyle::kLine;
  QColor color;           // invalid = next colour of the palette (its alpha is kept: translucent lines)
  double width_px = 1.5;  // line width or marker size
  bool dashed = false;
  Qt::PenStyle dash = Qt::DashLine;  // the pattern of a dashed line (two dashed lines on one plot differ)
  bool in_legend = true;
  int max_points = 0;  // > 0: append() keeps only the newest max_points (live rolling window)
  MarkerShape marker = MarkerShape::kCircle;
  int z = 0;  // draw order: a higher z is painted over a lower one; equal z in the order added
};

// One interval of a Band / ErrorBars curve as drawn.
struct IntervalSample {
  double x = 0.0;
  double lower = 0.0;
  double upper = 0.0;
};

// A closed axis interval [min, max].
struct AxisRange {
  double min = 0.0;
  double max = 0.0;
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
  // The legend beside the canvas (a plot over a table: eight entries below it cost three rows).
  void setLegendAtRight(bool on);
  // Below Qwt's own minimum (title, axes, legend at their hints): the canvas gets smaller.
  void setMinimumPlotHeight(int px);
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
  // What a curve draws: the points of a Line / Points curve (the centres of ErrorBars), the
  // intervals of a Band / ErrorBars curve.
  std::vector<QPointF> points(const QString& name) const;
  std::vector<IntervalSample> intervals(const QString& name) const;
  // Curve names in the order they are painted (the last is on top).
  QStringList drawOrder() const;

  // Shown in the middle of the plot while no curve or bar has data ("waiting for data").
  void setPlaceholderText(const QString& text);
  bool placeholderShown() const;

  // The axes' current intervals (after zoom, pan, autoscale or a fixed range).
  AxisRange xInterval() const;
  AxisRange yInterval() const;
  // Zoom to a rectangle as the mouse does (also what a drag on the canvas calls).
  void zoomTo(const AxisRange& x, const AxisRange& y);
  // Back to the plot's own view: autoscale, or the ranges the builder fixed. A right click does this.
  void resetView();
  // The operator zoomed, panned or magnified since the last reset.
  bool isZoomed() const;
  // Linked plots share the operator's x interval: zoom or pan one and the others follow, reset one
  // and all reset (the Live tab's time axes). The link is symmetric.
  void linkXAxis(PlotWidget* other);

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
  // values[category][series]. Replaces any previous bar chart. Category c is centred at x = c and
  // its bars share kBarGroupWidth, so a bar's centre does not depend on the widget's size.
  static constexpr double kBarGroupWidth = 0.8;
  void setBars(const QStringList& categories, const QStringList& series,
               const std::vector<std::vector<double>>& values);
  // The x of bar `series` in group `category` (for intervals and markers drawn on the bars).
  double barCentre(int category, int series) const;
  // Vertical intervals on the bars of setBars (e.g. the 95 % interval of each RMS), lower/upper
  // [category][series]; a NaN end leaves that bar without an interval. ErrorBars curve `name`.
  void setBarIntervals(const QString& name, const std::vector<std::vector<double>>& lower,
                       const std::vector<std::vector<double>>& upper, const QColor& color = Qt::black);
  // One marker per bar at values[category][series] (e.g. the predicted σ); NaN: none. Points curve `name`.
  void setBarMarkers(const QString& name, const std::vector<std::vector<double>>& values,
                     const QColor& color = Qt::black, MarkerShape shape = MarkerShape::kHLine);
  // A vertical or horizontal reference line with a label (e.g. the true heading); the label sits
  // above (AlignTop) or below (AlignBottom) a horizontal line, at its left end (or AlignRight: its
  // right end), right of a vertical one.
  void addVerticalMarker(double x, const QString& label, const QColor& color = Qt::darkGray);
  void addHorizontalMarker(double y, const QString& label, const QColor& color = Qt::darkGray,
                           Qt::Alignment side = Qt::AlignTop);
  // The reference lines drawn, as (label, value) in the order they were added.
  std::vector<std::pair<QString, double>> markers() const;

  // Repaint now instead of at the next tick (before grab() or renderTo()).
  void replotNow();
  // Number of repaints done since construction (tests check the coalescing).
  int replotCount() const;

  // Offscreen-safe rendering of the plot (not the surrounding widget) at `size` pixels:
  // .png (QImage), .svg (QSvgGenerator), .pdf (QwtPlotRenderer::renderDocument). Returns false
  // and sets *error to a one-line message (unknown suffix, file not writable).
  bool renderTo(const QString& path, const QSize& size, QString* error = nullptr);
  QImage renderImage(const QSize& size);

 signals:
  // The operator changed the view (zoom, pan, wheel, reset), or a linked plot did.
  void viewChanged();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace nf::ui
