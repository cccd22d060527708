#include "plot_widget_impl.h"

namespace nf::ui {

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

  impl_->placeholder = new plot_detail::WrappedTextLabel;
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
  if (style_changed && (options.style == CurveStyle::kBand || options.style == CurveStyle::kErrorBars))
    c->points.clear();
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
  Curve& c = impl_->ensure(name, CurveStyle::kLine);
  if (!c.curve) return;  // a Band / ErrorBars curve takes whole series only
  c.points.append(QPointF(x, y));
  c.dirty = true;
  impl_->schedule();
}

void PlotWidget::setData(const QString& name, const std::vector<double>& x, const std::vector<double>& y) {
  Curve& c = impl_->ensure(name, CurveStyle::kLine);
  if (!c.curve) return;
  const size_t n = std::min(x.size(), y.size());
  c.points.clear();
  c.points.reserve(static_cast<int>(n));
  for (size_t i = 0; i < n; ++i) c.points.append(QPointF(x[i], y[i]));
  c.dirty = true;
  impl_->schedule();
}

}  // namespace nf::ui
