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
#include <qwt_plot_marker.h>
#include <qwt_plot_multi_barchart.h>
#include <qwt_plot_renderer.h>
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

#include <cmath>
#include <map>

namespace nf::ui {
namespace {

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
  QwtPlot* plot = nullptr;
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
    if (o.dashed) pen.setStyle(Qt::DashLine);
    switch (o.style) {
      case CurveStyle::Line:
      case CurveStyle::Points: {
        c.curve = new QwtPlotCurve(name);
        c.curve->setRenderHint(QwtPlotItem::RenderAntialiased, true);
        c.curve->setPen(pen);
        if (o.style == CurveStyle::Points) {
          c.curve->setStyle(QwtPlotCurve::NoCurve);
          const int s = std::max(5, static_cast<int>(std::lround(o.width_px * 3)));
          c.curve->setSymbol(
              new QwtSymbol(QwtSymbol::Ellipse, QBrush(c.color), QPen(c.color.darker(130)), QSize(s, s)));
          c.curve->setLegendAttribute(QwtPlotCurve::LegendShowSymbol, true);
          c.curve->setLegendAttribute(QwtPlotCurve::LegendShowLine, false);
        } else {
          c.curve->setLegendAttribute(QwtPlotCurve::LegendShowLine, true);
          // Wide enough to tell a dashed "true" line from a solid "reported" one.
          c.curve->setLegendIconSize(QSize(28, 10));
        }
        c.curve->setItemAttribute(QwtPlotItem::Legend, o.in_legend);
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
        if (o.dashed) edge.setStyle(Qt::DashLine);
        c.interval->setPen(edge);
        c.interval->setRenderHint(QwtPlotItem::RenderAntialiased, true);
        c.interval->setItemAttribute(QwtPlotItem::Legend, o.in_legend);
        c.interval->setLegendIconSize(QSize(20, 10));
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
        c.interval->attach(plot);
        c.centres = new QwtPlotCurve(name);
        c.centres->setStyle(QwtPlotCurve::NoCurve);
        const int s = std::max(5, static_cast<int>(std::lround(o.width_px * 3)));
        c.centres->setSymbol(
            new QwtSymbol(QwtSymbol::Ellipse, QBrush(c.color), QPen(c.color.darker(130)), QSize(s, s)));
        c.centres->setLegendAttribute(QwtPlotCurve::LegendShowSymbol, true);
        c.centres->setItemAttribute(QwtPlotItem::Legend, o.in_legend);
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
    plot->replot();
    ++replots;
  }

  void schedule() {
    if (!timer.isActive()) timer.start();
  }
};

PlotWidget::PlotWidget(QWidget* parent) : QWidget(parent), impl_(std::make_unique<Impl>()) {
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
  setLegendVisible(true);
}

PlotWidget::~PlotWidget() = default;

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

void PlotWidget::setLegendVisible(bool on) {
  if (on && !impl_->legend) {
    impl_->legend = new QwtLegend;
    impl_->plot->insertLegend(impl_->legend, QwtPlot::BottomLegend);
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
  impl_->plot->setAxisScale(QwtPlot::xBottom, min, max);
  impl_->schedule();
}

void PlotWidget::setYRange(double min, double max) {
  impl_->y_fixed = true;
  impl_->plot->setAxisScale(QwtPlot::yLeft, min, max);
  impl_->schedule();
}

void PlotWidget::clearRanges() {
  impl_->x_fixed = impl_->y_fixed = false;
  impl_->plot->setAxisAutoScale(QwtPlot::xBottom, true);
  impl_->plot->setAxisAutoScale(QwtPlot::yLeft, true);
  impl_->schedule();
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
  bars->setLayoutPolicy(QwtPlotMultiBarChart::AutoAdjustSamples);
  bars->setSpacing(12);
  bars->setMargin(4);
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
  impl_->plot->setAxisScaleDraw(QwtPlot::xBottom, new CategoryScaleDraw(categories));
  impl_->plot->setAxisScale(QwtPlot::xBottom, -0.5, categories.size() - 0.5, 1.0);
  impl_->plot->setAxisMaxMinor(QwtPlot::xBottom, 0);
  impl_->x_fixed = true;
  impl_->schedule();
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
