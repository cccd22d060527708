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
namespace {

// Qwt's default z of curves; CurveOptions::z is added to it (markers sit at 30, the grid at 10).
constexpr double kCurveZ = 20.0;

// Tableau-10: distinguishable on white and for the common colour-vision deficiencies.
const QColor kPalette[] = {QColor(31, 119, 180),  QColor(255, 127, 14), QColor(44, 160, 44),   QColor(214, 39, 40),
                           QColor(148, 103, 189), QColor(140, 86, 75),  QColor(227, 119, 194), QColor(127, 127, 127),
                           QColor(188, 189, 34),  QColor(23, 190, 207)};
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

QwtSymbol::Style symbolStyle(MarkerShape shape) {
  switch (shape) {
    case MarkerShape::Circle:
      return QwtSymbol::Ellipse;
    case MarkerShape::Square:
      return QwtSymbol::Rect;
    case MarkerShape::Triangle:
      return QwtSymbol::Triangle;
    case MarkerShape::Diamond:
      return QwtSymbol::Diamond;
    case MarkerShape::HLine:
      return QwtSymbol::HLine;
  }
  return QwtSymbol::Ellipse;
}

QwtSymbol* makeSymbol(const CurveOptions& o, const QColor& color) {
  const int s = std::max(5, static_cast<int>(std::lround(o.width_px * 3)));
  if (o.marker == MarkerShape::HLine) {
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

}  // namespace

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
      case CurveStyle::Line:
      case CurveStyle::Points: {
        c.curve = new QwtPlotCurve(name);
        c.curve->setRenderHint(QwtPlotItem::RenderAntialiased, true);
        c.curve->setPen(pen);
        if (o.style == CurveStyle::Points) {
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
      case CurveStyle::Band: {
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
      case CurveStyle::ErrorBars: {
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
    if (placeholder) placeholder->setVisible(!placeholder->text().isEmpty() && !hasData());
    plot->replot();
    ++replots;
  }

  void schedule() {
    if (!timer.isActive()) timer.start();
  }
};

PlotWidget::PlotWidget(QWidget* parent) : QWidget(parent), impl_(std::make_unique<Impl>()) {
  impl_->owner = this;
  auto* layout = new QVBoxLayout(this);
  layout->setContentsMargins(0, 0, 0, 0);
  impl_->plot = new QwtPlot(this);
  layout->addWidget(impl_->plot);
  impl_->plot->setCanvasBackground(Qt::white);
  impl_->plot->setAutoReplot(false);
  if (auto* canvas = qobject_cast<QwtPlotCanvas*>(impl_->plot->canvas()))
    canvas->setFrameStyle(QFrame::Box | QFrame::Plain);
  impl_->grid = new QwtPlotGrid;
  impl_->grid->setMajorPen(QColor(210, 210, 210), 0.0, Qt::DotLine);
  impl_->grid->setMinorPen(QColor(235, 235, 235), 0.0, Qt::DotLine);
  impl_->grid->attach(impl_->plot);
  impl_->timer.setSingleShot(true);
  impl_->timer.setInterval(kReplotIntervalMs);
  connect(&impl_->timer, &QTimer::timeout, this, [this] { impl_->flush(); });

  QWidget* canvas = impl_->plot->canvas();
  canvas->setObjectName(QStringLiteral("plot_canvas"));
  impl_->zoomer = new Zoomer(
      canvas, [this] { return impl_->zoomed; }, [this] { impl_->reset(); }, [this] { impl_->viewChangedByOperator(); });
  impl_->zoomer->setRubberBandPen(QPen(QColor(60, 60, 60), 1.0, Qt::DashLine));
  impl_->zoomer->setTrackerMode(QwtPicker::ActiveOnly);
  impl_->zoomer->setTrackerPen(QPen(QColor(60, 60, 60)));
  // Left drag zooms, right click resets; middle click is one zoom level back.
  impl_->zoomer->setMousePattern(QwtEventPattern::MouseSelect2, Qt::RightButton);
  impl_->zoomer->setMousePattern(QwtEventPattern::MouseSelect3, Qt::MiddleButton, Qt::ShiftModifier);
  impl_->panner = new QwtPlotPanner(canvas);
  // Ctrl+left drag pans (a laptop has no middle button); the middle button pans as well.
  impl_->panner->setMouseButton(Qt::LeftButton, Qt::ControlModifier);
  connect(impl_->panner, &QwtPanner::panned, this, [this](int, int) { impl_->viewChangedByOperator(); });
  auto* middle_panner = new QwtPlotPanner(canvas);
  middle_panner->setMouseButton(Qt::MiddleButton);
  connect(middle_panner, &QwtPanner::panned, this, [this](int, int) { impl_->viewChangedByOperator(); });
  impl_->magnifier = new Magnifier(canvas, [this] { impl_->viewChangedByOperator(); });
  impl_->magnifier->setMouseButton(Qt::NoButton);  // the right button is the zoomer's reset
  // Wheel away from the operator zooms in (Qwt's default factor zooms out on it).
  impl_->magnifier->setWheelFactor(1.0 / 0.9);
  // +/- are the zoomer's redo/undo; the magnifier taking them too would do both at once.
  impl_->magnifier->setZoomInKey(Qt::Key_unknown, Qt::NoModifier);
  impl_->magnifier->setZoomOutKey(Qt::Key_unknown, Qt::NoModifier);
  canvas->setToolTip(tr("Drag: zoom · Ctrl+drag or middle drag: pan · wheel: zoom in/out · right click: reset"));

  impl_->placeholder = new QwtPlotTextLabel;
  impl_->placeholder->setZ(100);
  impl_->placeholder->attach(impl_->plot);
  impl_->placeholder->setVisible(false);
  setLegendVisible(true);
}

PlotWidget::~PlotWidget() {
  for (PlotWidget* other : impl_->linked) {
    auto& v = other->impl_->linked;
    v.erase(std::remove(v.begin(), v.end(), this), v.end());
  }
}

void PlotWidget::setTitle(const QString& title) {
  QwtText t(title);
  QFont f = t.font();
  f.setPointSizeF(11);
  f.setBold(true);
  t.setFont(f);
  impl_->plot->setTitle(t);
  impl_->schedule();
}

void PlotWidget::setAxisTitles(const QString& x_title, const QString& y_title) {
  impl_->plot->setAxisTitle(QwtPlot::xBottom, x_title);
  impl_->plot->setAxisTitle(QwtPlot::yLeft, y_title);
  impl_->schedule();
}

void PlotWidget::setLogX(bool on) {
  impl_->log_x = on;
  impl_->plot->setAxisScaleEngine(QwtPlot::xBottom, on ? static_cast<QwtScaleEngine*>(new QwtLogScaleEngine)
                                                       : static_cast<QwtScaleEngine*>(new QwtLinearScaleEngine));
  for (auto& [n, c] : impl_->curves) c.dirty = true;
  impl_->schedule();
}

void PlotWidget::setLogY(bool on) {
  impl_->log_y = on;
  impl_->plot->setAxisScaleEngine(QwtPlot::yLeft, on ? static_cast<QwtScaleEngine*>(new QwtLogScaleEngine)
                                                     : static_cast<QwtScaleEngine*>(new QwtLinearScaleEngine));
  for (auto& [n, c] : impl_->curves) c.dirty = true;
  impl_->schedule();
}

void PlotWidget::setLegendAtRight(bool on) {
  if (impl_->legend_right == on) return;
  impl_->legend_right = on;
  if (impl_->legend) {
    setLegendVisible(false);
    setLegendVisible(true);
  }
}

void PlotWidget::setMinimumPlotHeight(int px) {
  impl_->plot->setMinimumHeight(px);
}

void PlotWidget::setLegendVisible(bool on) {
  if (on && !impl_->legend) {
    impl_->legend = new QwtLegend;
    impl_->plot->insertLegend(impl_->legend, impl_->legend_right ? QwtPlot::RightLegend : QwtPlot::BottomLegend);
  } else if (!on && impl_->legend) {
    impl_->plot->insertLegend(nullptr);
    impl_->legend = nullptr;
  }
  impl_->schedule();
}

void PlotWidget::setGridVisible(bool on) {
  impl_->grid->setVisible(on);
  impl_->schedule();
}

void PlotWidget::setXRange(double min, double max) {
  impl_->x_fixed = true;
  impl_->x_min = min;
  impl_->x_max = max;
  impl_->x_step = 0;
  impl_->plot->setAxisScale(QwtPlot::xBottom, min, max);
  impl_->zoomed = false;
  impl_->schedule();
}

void PlotWidget::setYRange(double min, double max) {
  impl_->y_fixed = true;
  impl_->y_min = min;
  impl_->y_max = max;
  impl_->plot->setAxisScale(QwtPlot::yLeft, min, max);
  if (impl_->bars && impl_->log_y) impl_->bars->setBaseline(min);
  impl_->zoomed = false;
  impl_->schedule();
}

void PlotWidget::clearRanges() {
  impl_->x_fixed = impl_->y_fixed = false;
  impl_->plot->setAxisAutoScale(QwtPlot::xBottom, true);
  impl_->plot->setAxisAutoScale(QwtPlot::yLeft, true);
  impl_->zoomed = false;
  impl_->schedule();
}

AxisRange PlotWidget::xInterval() const {
  const QwtInterval i = impl_->plot->axisInterval(QwtPlot::xBottom);
  return {i.minValue(), i.maxValue()};
}

AxisRange PlotWidget::yInterval() const {
  const QwtInterval i = impl_->plot->axisInterval(QwtPlot::yLeft);
  return {i.minValue(), i.maxValue()};
}

void PlotWidget::zoomTo(const AxisRange& x, const AxisRange& y) {
  // Through the zoomer, so its stack (middle click: one level back) knows the step.
  replotNow();
  impl_->zoomer->takeBaseIfUnzoomed();
  impl_->zoomer->zoom(QRectF(QPointF(x.min, y.min), QPointF(x.max, y.max)).normalized());
}

void PlotWidget::resetView() {
  impl_->timer.stop();
  impl_->reset();
}

bool PlotWidget::isZoomed() const {
  return impl_->zoomed;
}

void PlotWidget::linkXAxis(PlotWidget* other) {
  if (other == nullptr || other == this) return;
  auto add = [](std::vector<PlotWidget*>& v, PlotWidget* p) {
    if (std::find(v.begin(), v.end(), p) == v.end()) v.push_back(p);
  };
  add(impl_->linked, other);
  add(other->impl_->linked, this);
}

void PlotWidget::setPlaceholderText(const QString& text) {
  QwtText t(text);
  QFont f = t.font();
  f.setPointSizeF(13);
  t.setFont(f);
  t.setColor(QColor(120, 120, 120));
  t.setRenderFlags(Qt::AlignCenter | Qt::TextWordWrap);
  impl_->placeholder->setText(t);
  impl_->schedule();
}

bool PlotWidget::placeholderShown() const {
  return !impl_->placeholder->text().isEmpty() && !impl_->hasData();
}

std::vector<QPointF> PlotWidget::points(const QString& name) const {
  auto it = impl_->curves.find(name);
  if (it == impl_->curves.end()) return {};
  const Curve& c = it->second;
  std::vector<QPointF> out;
  if (c.centres) {
    for (size_t i = 0; i < c.centres->dataSize(); ++i) out.push_back(c.centres->sample(static_cast<int>(i)));
    return out;
  }
  const int first = c.options.max_points > 0 ? std::max(0, c.points.size() - c.options.max_points) : 0;
  for (int i = first; i < c.points.size(); ++i) out.push_back(c.points[i]);
  return out;
}

std::vector<IntervalSample> PlotWidget::intervals(const QString& name) const {
  auto it = impl_->curves.find(name);
  if (it == impl_->curves.end() || !it->second.interval) return {};
  std::vector<IntervalSample> out;
  const QwtPlotIntervalCurve* c = it->second.interval;
  for (size_t i = 0; i < c->dataSize(); ++i) {
    const QwtIntervalSample s = c->sample(static_cast<int>(i));
    out.push_back({s.value, s.interval.minValue(), s.interval.maxValue()});
  }
  return out;
}

QStringList PlotWidget::drawOrder() const {
  // QwtPlotDict keeps its items sorted by z, equal z in attach order: the order they are painted.
  std::map<const QwtPlotItem*, QString> owner;
  for (const auto& [name, c] : impl_->curves) {
    for (const QwtPlotItem* item :
         {static_cast<const QwtPlotItem*>(c.curve), static_cast<const QwtPlotItem*>(c.interval),
          static_cast<const QwtPlotItem*>(c.centres)}) {
      if (item) owner[item] = name;
    }
  }
  QStringList out;
  for (const QwtPlotItem* item : impl_->plot->itemList()) {
    const auto it = owner.find(item);
    if (it != owner.end() && !out.contains(it->second)) out << it->second;
  }
  return out;
}

void PlotWidget::addCurve(const QString& name, const CurveOptions& options) {
  auto it = impl_->curves.find(name);
  Curve* c = nullptr;
  if (it == impl_->curves.end()) {
    c = &impl_->ensure(name, options.style);
  } else {
    c = &it->second;
  }
  const bool style_changed = c->options.style != options.style;
  c->options = options;
  if (options.color.isValid()) c->color = options.color;
  impl_->build(name, *c);
  if (style_changed && (options.style == CurveStyle::Band || options.style == CurveStyle::ErrorBars)) c->points.clear();
  c->dirty = true;
  impl_->schedule();
}

bool PlotWidget::hasCurve(const QString& name) const {
  return impl_->curves.count(name) != 0;
}

void PlotWidget::removeCurve(const QString& name) {
  auto it = impl_->curves.find(name);
  if (it == impl_->curves.end()) return;
  impl_->detach(it->second);
  impl_->curves.erase(it);
  impl_->order.removeAll(name);
  impl_->schedule();
}

void PlotWidget::clear() {
  for (auto& [n, c] : impl_->curves) impl_->detach(c);
  impl_->curves.clear();
  impl_->order.clear();
  impl_->next_colour = 0;
  if (impl_->bars) {
    impl_->bars->detach();
    delete impl_->bars;
    impl_->bars = nullptr;
    impl_->bar_categories = impl_->bar_series = 0;
    impl_->plot->setAxisScaleDraw(QwtPlot::xBottom, new QwtScaleDraw);
    impl_->plot->setAxisMaxMinor(QwtPlot::xBottom, 5);
  }
  for (QwtPlotMarker* m : impl_->markers) {
    m->detach();
    delete m;
  }
  impl_->markers.clear();
  clearRanges();
}

QStringList PlotWidget::curveNames() const {
  return impl_->order;
}

int PlotWidget::sampleCount(const QString& name) const {
  auto it = impl_->curves.find(name);
  if (it == impl_->curves.end()) return 0;
  const Curve& c = it->second;
  if (c.interval) return static_cast<int>(c.interval->dataSize());
  int n = c.points.size();
  if (c.options.max_points > 0) n = std::min(n, c.options.max_points);
  return n;
}

void PlotWidget::append(const QString& name, double x, double y) {
  Curve& c = impl_->ensure(name, CurveStyle::Line);
  if (!c.curve) return;  // a Band / ErrorBars curve takes whole series only
  c.points.append(QPointF(x, y));
  c.dirty = true;
  impl_->schedule();
}

void PlotWidget::setData(const QString& name, const std::vector<double>& x, const std::vector<double>& y) {
  Curve& c = impl_->ensure(name, CurveStyle::Line);
  if (!c.curve) return;
  const size_t n = std::min(x.size(), y.size());
  c.points.clear();
  c.points.reserve(static_cast<int>(n));
  for (size_t i = 0; i < n; ++i) c.points.append(QPointF(x[i], y[i]));
  c.dirty = true;
  impl_->schedule();
}

void PlotWidget::setBand(const QString& name, const std::vector<double>& x, const std::vector<double>& lower,
                         const std::vector<double>& upper) {
  Curve& c = impl_->ensure(name, CurveStyle::Band);
  if (c.options.style != CurveStyle::Band) {
    CurveOptions o = c.options;
    o.style = CurveStyle::Band;
    addCurve(name, o);
  }
  const size_t n = std::min({x.size(), lower.size(), upper.size()});
  QVector<QwtIntervalSample> s;
  s.reserve(static_cast<int>(n));
  for (size_t i = 0; i < n; ++i) {
    if (impl_->log_x && x[i] <= 0) continue;
    if (impl_->log_y && lower[i] <= 0) continue;
    s.append(QwtIntervalSample(x[i], lower[i], upper[i]));
  }
  c.interval->setSamples(s);
  impl_->schedule();
}

void PlotWidget::setErrorBars(const QString& name, const std::vector<double>& x, const std::vector<double>& y,
                              const std::vector<double>& lower, const std::vector<double>& upper) {
  Curve& c = impl_->ensure(name, CurveStyle::ErrorBars);
  if (c.options.style != CurveStyle::ErrorBars) {
    CurveOptions o = c.options;
    o.style = CurveStyle::ErrorBars;
    addCurve(name, o);
  }
  const size_t n = std::min({x.size(), y.size(), lower.size(), upper.size()});
  QVector<QwtIntervalSample> s;
  QVector<QPointF> p;
  for (size_t i = 0; i < n; ++i) {
    if (impl_->log_x && x[i] <= 0) continue;
    if (impl_->log_y && (lower[i] <= 0 || y[i] <= 0)) continue;
    s.append(QwtIntervalSample(x[i], lower[i], upper[i]));
    p.append(QPointF(x[i], y[i]));
  }
  c.interval->setSamples(s);
  c.centres->setSamples(p);
  impl_->schedule();
}

void PlotWidget::setBars(const QStringList& categories, const QStringList& series,
                         const std::vector<std::vector<double>>& values) {
  if (impl_->bars) {
    impl_->bars->detach();
    delete impl_->bars;
  }
  auto* bars = new QwtPlotMultiBarChart;
  impl_->bars = bars;
  bars->setStyle(QwtPlotMultiBarChart::Grouped);
  // Groups kBarGroupWidth wide in plot units: the bars stay under their intervals and markers
  // (placed in plot units) at every widget size and zoom.
  bars->setLayoutPolicy(QwtPlotMultiBarChart::ScaleSamplesToAxes);
  bars->setLayoutHint(kBarGroupWidth);
  bars->setSpacing(0);
  bars->setMargin(0);
  // On a log axis a bar starts at the bottom of the axis, not at 0 (which is -infinity there).
  bars->setBaseline(impl_->log_y ? 1e-300 : 0.0);
  QList<QwtText> titles;
  for (const QString& s : series) titles.append(QwtText(s));
  bars->setBarTitles(titles);
  bars->setLegendIconSize(QSize(12, 12));
  for (int i = 0; i < series.size(); ++i) {
    auto* sym = new QwtColumnSymbol(QwtColumnSymbol::Box);
    sym->setLineWidth(1);
    sym->setFrameStyle(QwtColumnSymbol::Plain);
    sym->setPalette(QPalette(kPalette[i % kPaletteSize]));
    bars->setSymbol(i, sym);
  }
  QVector<QVector<double>> samples;
  for (const auto& row : values) samples.append(QVector<double>(row.begin(), row.end()));
  bars->setSamples(samples);
  bars->attach(impl_->plot);
  impl_->bar_categories = categories.size();
  impl_->bar_series = series.size();
  impl_->plot->setAxisScaleDraw(QwtPlot::xBottom, new CategoryScaleDraw(categories));
  impl_->plot->setAxisScale(QwtPlot::xBottom, -0.5, categories.size() - 0.5, 1.0);
  impl_->plot->setAxisMaxMinor(QwtPlot::xBottom, 0);
  impl_->x_fixed = true;
  impl_->x_min = -0.5;
  impl_->x_max = categories.size() - 0.5;
  impl_->x_step = 1.0;
  impl_->schedule();
}

double PlotWidget::barCentre(int category, int series) const {
  // QwtPlotMultiBarChart (Grouped) splits a group of width w centred on the category evenly.
  const int n = std::max(1, impl_->bar_series);
  return category - 0.5 * kBarGroupWidth + (series + 0.5) * kBarGroupWidth / n;
}

void PlotWidget::setBarIntervals(const QString& name, const std::vector<std::vector<double>>& lower,
                                 const std::vector<std::vector<double>>& upper, const QColor& color) {
  CurveOptions o;
  o.style = CurveStyle::ErrorBars;
  o.color = color;
  o.in_legend = false;
  o.z = 1;  // over the bars (whose z is 19)
  addCurve(name, o);
  Curve& c = impl_->curves.at(name);
  QVector<QwtIntervalSample> s;
  for (size_t i = 0; i < lower.size() && i < upper.size(); ++i) {
    for (size_t j = 0; j < lower[i].size() && j < upper[i].size(); ++j) {
      const double lo = lower[i][j], hi = upper[i][j];
      if (!std::isfinite(lo) || !std::isfinite(hi) || (impl_->log_y && lo <= 0)) continue;
      s.append(QwtIntervalSample(barCentre(static_cast<int>(i), static_cast<int>(j)), lo, hi));
    }
  }
  c.interval->setSamples(s);
  c.centres->setSamples(QVector<QPointF>());
  impl_->schedule();
}

void PlotWidget::setBarMarkers(const QString& name, const std::vector<std::vector<double>>& values, const QColor& color,
                               MarkerShape shape) {
  CurveOptions o;
  o.style = CurveStyle::Points;
  o.color = color;
  o.marker = shape;
  o.z = 2;
  addCurve(name, o);
  std::vector<double> x, y;
  for (size_t i = 0; i < values.size(); ++i) {
    for (size_t j = 0; j < values[i].size(); ++j) {
      if (!std::isfinite(values[i][j])) continue;
      x.push_back(barCentre(static_cast<int>(i), static_cast<int>(j)));
      y.push_back(values[i][j]);
    }
  }
  setData(name, x, y);
}

static QwtPlotMarker* makeMarker(const QString& label, const QColor& color, QwtPlotMarker::LineStyle style) {
  auto* m = new QwtPlotMarker(label);
  m->setLineStyle(style);
  m->setLinePen(QPen(color, 1.2, Qt::DashLine));
  QwtText t(label);
  t.setColor(color);
  m->setLabel(t);
  m->setLabelAlignment(style == QwtPlotMarker::VLine ? (Qt::AlignRight | Qt::AlignTop)
                                                     : (Qt::AlignLeft | Qt::AlignTop));
  return m;
}

void PlotWidget::addVerticalMarker(double x, const QString& label, const QColor& color) {
  auto* m = makeMarker(label, color, QwtPlotMarker::VLine);
  m->setXValue(x);
  m->attach(impl_->plot);
  impl_->markers.push_back(m);
  impl_->schedule();
}

void PlotWidget::addHorizontalMarker(double y, const QString& label, const QColor& color, Qt::Alignment side) {
  auto* m = makeMarker(label, color, QwtPlotMarker::HLine);
  m->setLabelAlignment(Qt::AlignLeft | (side & Qt::AlignBottom ? Qt::AlignBottom : Qt::AlignTop));
  m->setYValue(y);
  m->attach(impl_->plot);
  impl_->markers.push_back(m);
  impl_->schedule();
}

void PlotWidget::replotNow() {
  impl_->timer.stop();
  impl_->flush();
}

int PlotWidget::replotCount() const {
  return impl_->replots;
}

QImage PlotWidget::renderImage(const QSize& size) {
  replotNow();
  QImage image(size, QImage::Format_ARGB32);
  image.fill(Qt::white);
  QwtPlotRenderer renderer;
  renderer.setDiscardFlag(QwtPlotRenderer::DiscardBackground, false);
  QPainter painter(&image);
  renderer.render(impl_->plot, &painter, QRectF(0, 0, size.width(), size.height()));
  painter.end();
  return image;
}

bool PlotWidget::renderTo(const QString& path, const QSize& size, QString* error) {
  const QString suffix = QFileInfo(path).suffix().toLower();
  auto fail = [&](const QString& message) {
    if (error) *error = message;
    return false;
  };
  if (size.width() <= 0 || size.height() <= 0)
    return fail(QStringLiteral("%1: plot size %2x%3 must be positive").arg(path).arg(size.width()).arg(size.height()));
  replotNow();
  if (suffix == QLatin1String("png")) {
    const QImage image = renderImage(size);
    if (!image.save(path, "PNG")) return fail(QStringLiteral("%1: cannot write PNG").arg(path));
    return true;
  }
  if (suffix == QLatin1String("svg")) {
    QSvgGenerator generator;
    generator.setFileName(path);
    generator.setSize(size);
    generator.setViewBox(QRect(QPoint(0, 0), size));
    generator.setTitle(impl_->plot->title().text());
    QPainter painter;
    if (!painter.begin(&generator)) return fail(QStringLiteral("%1: cannot write SVG").arg(path));
    painter.fillRect(QRect(QPoint(0, 0), size), Qt::white);
    QwtPlotRenderer renderer;
    renderer.render(impl_->plot, &painter, QRectF(0, 0, size.width(), size.height()));
    painter.end();
    if (QFileInfo(path).size() <= 0) return fail(QStringLiteral("%1: cannot write SVG").arg(path));
    return true;
  }
  if (suffix == QLatin1String("pdf")) {
    // 96 dpi: the pixel size maps to the same physical layout as on screen.
    constexpr int kDpi = 96;
    const QSizeF size_mm(size.width() * 25.4 / kDpi, size.height() * 25.4 / kDpi);
    QwtPlotRenderer renderer;
    renderer.renderDocument(impl_->plot, path, QStringLiteral("pdf"), size_mm, kDpi);
    const QFileInfo info(path);
    if (!info.exists() || info.size() <= 0) return fail(QStringLiteral("%1: cannot write PDF").arg(path));
    return true;
  }
  return fail(QStringLiteral("%1: unknown plot format '%2' (expected png, svg or pdf)").arg(path, suffix));
}

}  // namespace nf::ui
