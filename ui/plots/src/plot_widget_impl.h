#pragma once
// PlotWidget's private half, shared by its two source files (plot_widget.cpp: set-up, view and
// curves; plot_widget_series.cpp: bands, bars, markers and rendering). Included by nothing else:
// Qwt stays inside ui/plots (docs/plots.md).
#include "nf/ui/plots/plot_widget.h"

#include <qwt_column_symbol.h>
#include <qwt_interval_symbol.h>
#include <qwt_legend.h>
#include <qwt_plot.h>
#include <qwt_plot_canvas.h>
#include <qwt_plot_curve.h>
#include <qwt_plot_grid.h>
#include <qwt_plot_intervalcurve.h>
#include <qwt_plot_layout.h>
#include <qwt_plot_magnifier.h>
#include <qwt_plot_marker.h>
#include <qwt_plot_multi_barchart.h>
#include <qwt_plot_panner.h>
#include <qwt_plot_renderer.h>
#include <qwt_plot_textlabel.h>
#include <qwt_plot_zoomer.h>
#include <qwt_scale_draw.h>
#include <qwt_scale_engine.h>
#include <qwt_symbol.h>
#include <qwt_text.h>
#include <tuple>

#include <QFileInfo>
#include <QImage>
#include <QPainter>
#include <QSvgGenerator>
#include <QTimer>
#include <QVBoxLayout>

#include <algorithm>
#include <cmath>
#include <functional>
#include <map>

namespace nf::ui {
namespace plot_detail {

// Qwt's default z of curves; CurveOptions::z is added to it (markers sit at 30, the grid at 10).
constexpr double kCurveZ = 20.0;

// Tableau-10: distinguishable on white and for the common colour-vision deficiencies.
inline const QColor kPalette[] = {
    QColor(31, 119, 180), QColor(255, 127, 14),  QColor(44, 160, 44),   QColor(214, 39, 40),  QColor(148, 103, 189),
    QColor(140, 86, 75),  QColor(227, 119, 194), QColor(127, 127, 127), QColor(188, 189, 34), QColor(23, 190, 207)};
constexpr int kPaletteSize = sizeof(kPalette) / sizeof(kPalette[0]);

// Bars are placed at x = 0, 1, 2, ...; this draws the category name instead of the index.
class CategoryScaleDraw : public QwtScaleDraw {
 public:
  explicit CategoryScaleDraw(QStringList names) : names_(std::move(names)) {}
  QwtText label(double v) const override {
    const double r = std::round(v);
    if (std::abs(v - r) > 1e-6) return QwtText();
    const int i = static_cast<int>(r);
    if (i < 0 || i >= names_.size()) return QwtText();
    return QwtText(names_[i]);
  }

 private:
  QStringList names_;
};

inline QwtSymbol::Style symbolStyle(MarkerShape shape) {
  switch (shape) {
    case MarkerShape::kCircle:
      return QwtSymbol::Ellipse;
    case MarkerShape::kSquare:
      return QwtSymbol::Rect;
    case MarkerShape::kTriangle:
      return QwtSymbol::Triangle;
    case MarkerShape::kDiamond:
      return QwtSymbol::Diamond;
    case MarkerShape::kHLine:
      return QwtSymbol::HLine;
  }
  return QwtSymbol::Ellipse;
}

inline QwtSymbol* makeSymbol(const CurveOptions& o, const QColor& color) {
  const int s = std::max(5, static_cast<int>(std::lround(o.width_px * 3)));
  if (o.marker == MarkerShape::kHLine) {
    // A tick across the bar: wide and thick enough to read against the bar's fill.
    return new QwtSymbol(QwtSymbol::HLine, QBrush(color), QPen(color, 2.5), QSize(3 * s, 3));
  }
  return new QwtSymbol(symbolStyle(o.marker), QBrush(color), QPen(color.darker(130)), QSize(s, s));
}

// Qwt's zoomer with the plot's own view as its base: the base is taken when a drag starts from an
// unzoomed view (the live plots autoscale, so the view at construction means nothing, and a
// rebuilt plot has new data), and "back to the base"
// (right click) is the owner's reset, which returns autoscaled axes to autoscale instead of
// freezing them at the last autoscaled interval as QwtPlotZoomer::zoom(0) would.
class Zoomer : public QwtPlotZoomer {
 public:
  Zoomer(QWidget* canvas, std::function<bool()> zoomed, std::function<void()> reset, std::function<void()> changed)
      : QwtPlotZoomer(canvas, false),
        zoomed_(std::move(zoomed)),
        reset_(std::move(reset)),
        changed_(std::move(changed)) {}
  void takeBaseIfUnzoomed() {
    if (!zoomed_()) setZoomBase(false);
  }
  void zoom(const QRectF& rect) override {
    QwtPlotZoomer::zoom(rect);
    changed_();
  }
  void zoom(int offset) override {
    const int target = offset == 0 ? 0 : static_cast<int>(zoomRectIndex()) + offset;
    if (target <= 0 || !zoomed_()) {
      reset_();
      return;
    }
    QwtPlotZoomer::zoom(offset);
    changed_();
  }

 protected:
  void begin() override {
    takeBaseIfUnzoomed();
    QwtPlotZoomer::begin();
  }

 private:
  std::function<bool()> zoomed_;
  std::function<void()> reset_;
  std::function<void()> changed_;
};

class Magnifier : public QwtPlotMagnifier {
 public:
  Magnifier(QWidget* canvas, std::function<void()> changed) : QwtPlotMagnifier(canvas), changed_(std::move(changed)) {}

 protected:
  void rescale(double factor) override {
    QwtPlotMagnifier::rescale(factor);
    changed_();
  }

 private:
  std::function<void()> changed_;
};

struct Curve {
  CurveOptions options;
  QColor color;
  QwtPlotCurve* curve = nullptr;             // Line / Points
  QwtPlotIntervalCurve* interval = nullptr;  // Band / ErrorBars
  QwtPlotCurve* centres = nullptr;           // ErrorBars: the markers at y
  QVector<QPointF> points;                   // Line / Points data, including pending
  bool dirty = false;
};

// Qwt places a text label by its one-line size: on a canvas narrower than the text ("waiting for
// data: ..." on the Live tab at 1024 px) it ran past both edges, cut, and never wrapped. The whole
// canvas is its rectangle here, so the text wraps inside it, centred.
class WrappedTextLabel final : public QwtPlotTextLabel {
 public:
  QRectF textRect(const QRectF& rect, const QSizeF& /*text_size*/) const override { return rect; }
};

}  // namespace plot_detail

using namespace plot_detail;

struct PlotWidget::Impl {
  PlotWidget* owner = nullptr;
  QwtPlot* plot = nullptr;
  Zoomer* zoomer = nullptr;
  QwtPlotPanner* panner = nullptr;
  Magnifier* magnifier = nullptr;
  QwtPlotTextLabel* placeholder = nullptr;
  std::vector<PlotWidget*> linked;
  bool zoomed = false;
  bool legend_right = false;
  bool propagating = false;  // a linked plot is being updated: do not bounce the change back
  double x_min = 0, x_max = 0, x_step = 0, y_min = 0, y_max = 0;
  int bar_categories = 0;
  int bar_series = 0;
  QwtPlotGrid* grid = nullptr;
  QwtLegend* legend = nullptr;
  QwtPlotMultiBarChart* bars = nullptr;
  std::vector<QwtPlotMarker*> markers;
  std::map<QString, Curve> curves;
  QStringList order;
  QTimer timer;
  int next_colour = 0;
  int replots = 0;
  bool log_x = false;
  bool log_y = false;
  bool x_fixed = false;
  bool y_fixed = false;

  QColor takeColour() { return kPalette[next_colour++ % kPaletteSize]; }

  void detach(Curve& c) {
    for (QwtPlotItem* item : {static_cast<QwtPlotItem*>(c.curve), static_cast<QwtPlotItem*>(c.interval),
                              static_cast<QwtPlotItem*>(c.centres)}) {
      if (item) {
        item->detach();
        delete item;
      }
    }
    c.curve = nullptr;
    c.interval = nullptr;
    c.centres = nullptr;
  }

  void build(const QString& name, Curve& c) {
    detach(c);
    const CurveOptions& o = c.options;
    QPen pen(c.color, o.width_px);
    if (o.dashed) pen.setStyle(o.dash);
    switch (o.style) {
      case CurveStyle::kLine:
      case CurveStyle::kPoints: {
        c.curve = new QwtPlotCurve(name);
        c.curve->setRenderHint(QwtPlotItem::RenderAntialiased, true);
        c.curve->setPen(pen);
        if (o.style == CurveStyle::kPoints) {
          c.curve->setStyle(QwtPlotCurve::NoCurve);
          c.curve->setSymbol(makeSymbol(o, c.color));
          c.curve->setLegendAttribute(QwtPlotCurve::LegendShowSymbol, true);
          c.curve->setLegendAttribute(QwtPlotCurve::LegendShowLine, false);
        } else {
          c.curve->setLegendAttribute(QwtPlotCurve::LegendShowLine, true);
          // Wide enough to tell a dashed "true" line from a solid "reported" one.
          c.curve->setLegendIconSize(QSize(28, 10));
        }
        c.curve->setItemAttribute(QwtPlotItem::Legend, o.in_legend);
        c.curve->setZ(kCurveZ + o.z);
        c.curve->attach(plot);
        break;
      }
      case CurveStyle::kBand: {
        c.interval = new QwtPlotIntervalCurve(name);
        c.interval->setStyle(QwtPlotIntervalCurve::Tube);
        QColor fill = c.color;
        fill.setAlpha(60);
        c.interval->setBrush(fill);
        QPen edge(c.color, 1.0);
        if (o.dashed) edge.setStyle(o.dash);
        c.interval->setPen(edge);
        c.interval->setRenderHint(QwtPlotItem::RenderAntialiased, true);
        c.interval->setItemAttribute(QwtPlotItem::Legend, o.in_legend);
        c.interval->setLegendIconSize(QSize(20, 10));
        c.interval->setZ(kCurveZ + o.z);
        c.interval->attach(plot);
        break;
      }
      case CurveStyle::kErrorBars: {
        c.interval = new QwtPlotIntervalCurve(name);
        c.interval->setStyle(QwtPlotIntervalCurve::NoCurve);
        auto* sym = new QwtIntervalSymbol(QwtIntervalSymbol::Bar);
        sym->setWidth(7);
        sym->setPen(QPen(c.color, 1.2));
        c.interval->setSymbol(sym);
        c.interval->setItemAttribute(QwtPlotItem::Legend, false);
        c.interval->setZ(kCurveZ + o.z);
        c.interval->attach(plot);
        c.centres = new QwtPlotCurve(name);
        c.centres->setStyle(QwtPlotCurve::NoCurve);
        c.centres->setSymbol(makeSymbol(o, c.color));
        c.centres->setLegendAttribute(QwtPlotCurve::LegendShowSymbol, true);
        c.centres->setItemAttribute(QwtPlotItem::Legend, o.in_legend);
        c.centres->setZ(kCurveZ + o.z);
        c.centres->attach(plot);
        break;
      }
    }
  }

  Curve& ensure(const QString& name, CurveStyle style) {
    auto it = curves.find(name);
    if (it != curves.end()) return it->second;
    Curve c;
    c.options.style = style;
    c.color = takeColour();
    auto [pos, inserted] = curves.emplace(name, std::move(c));
    (void)inserted;
    order.append(name);
    build(name, pos->second);
    return pos->second;
  }

  // Log axes cannot show values <= 0; Qwt would map them to -inf and draw garbage.
  bool drawable(const QPointF& p) const { return (!log_x || p.x() > 0) && (!log_y || p.y() > 0); }

  bool hasData() const {
    if (bars && bars->dataSize() > 0) return true;
    for (const auto& [name, c] : curves) {
      if (!c.points.isEmpty()) return true;
      if (c.interval && c.interval->dataSize() > 0) return true;
    }
    return false;
  }

  void restoreBaseAxes() {
    if (x_fixed) {
      plot->setAxisScale(QwtPlot::xBottom, x_min, x_max, x_step);
    } else {
      plot->setAxisAutoScale(QwtPlot::xBottom, true);
    }
    if (y_fixed) {
      plot->setAxisScale(QwtPlot::yLeft, y_min, y_max);
    } else {
      plot->setAxisAutoScale(QwtPlot::yLeft, true);
    }
  }

  // The operator's change of view reaches the linked plots (x only) and the panel.
  void viewChangedByOperator() {
    zoomed = true;
    if (!propagating) {
      const QwtInterval x = plot->axisInterval(QwtPlot::xBottom);
      for (PlotWidget* other : linked) {
        Impl& o = *other->impl_;
        o.propagating = true;
        o.plot->setAxisScale(QwtPlot::xBottom, x.minValue(), x.maxValue());
        o.zoomed = true;
        o.flush();
        emit other->viewChanged();
        o.propagating = false;
      }
    }
    emit owner->viewChanged();
  }

  void reset() {
    zoomed = false;
    restoreBaseAxes();
    flush();
    // The zoomer's stack restarts from the view now shown (already equal to it: nothing is fixed).
    zoomer->setZoomBase(false);
    if (!propagating) {
      for (PlotWidget* other : linked) {
        Impl& o = *other->impl_;
        o.propagating = true;
        o.reset();
        emit other->viewChanged();
        o.propagating = false;
      }
    }
    emit owner->viewChanged();
  }

  void flush() {
    for (auto& [name, c] : curves) {
      if (!c.dirty) continue;
      c.dirty = false;
      if (c.options.max_points > 0 && c.points.size() > c.options.max_points)
        c.points.remove(0, c.points.size() - c.options.max_points);
      if (c.curve) {
        if (log_x || log_y) {
          QVector<QPointF> shown;
          shown.reserve(c.points.size());
          for (const QPointF& p : c.points)
            if (drawable(p)) shown.append(p);
          c.curve->setSamples(shown);
        } else {
          c.curve->setSamples(c.points);
        }
      }
    }
    const bool empty = !hasData();
    if (!zoomed) {
      // An empty log axis autoscales to Qwt's floor (1e-100 and worse): one nominal decade says
      // "no data" instead, and autoscale comes back with the first point.
      for (const auto& [axis, log, fixed] :
           {std::tuple{QwtPlot::xBottom, log_x, x_fixed}, {QwtPlot::yLeft, log_y, y_fixed}}) {
        if (!log || fixed) continue;
        if (empty) {
          plot->setAxisScale(axis, 1.0, 10.0);
        } else if (!plot->axisAutoScale(axis)) {
          plot->setAxisAutoScale(axis, true);
        }
      }
    }
    if (placeholder) placeholder->setVisible(!placeholder->text().isEmpty() && empty);
    plot->replot();
    ++replots;
  }

  void schedule() {
    if (!timer.isActive()) timer.start();
  }
};

}  // namespace nf::ui
