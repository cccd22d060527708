#include "plot_widget_impl.h"

namespace nf::ui {

void PlotWidget::setBand(const QString& name, const std::vector<double>& x, const std::vector<double>& lower,
                         const std::vector<double>& upper) {
  Curve& c = impl_->ensure(name, CurveStyle::kBand);
  if (c.options.style != CurveStyle::kBand) {
    CurveOptions o = c.options;
    o.style = CurveStyle::kBand;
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
  Curve& c = impl_->ensure(name, CurveStyle::kErrorBars);
  if (c.options.style != CurveStyle::kErrorBars) {
    CurveOptions o = c.options;
    o.style = CurveStyle::kErrorBars;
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
  o.style = CurveStyle::kErrorBars;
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
  o.style = CurveStyle::kPoints;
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

namespace {
QwtPlotMarker* makeMarker(const QString& label, const QColor& color, QwtPlotMarker::LineStyle style) {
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
}  // namespace

void PlotWidget::addVerticalMarker(double x, const QString& label, const QColor& color) {
  auto* m = makeMarker(label, color, QwtPlotMarker::VLine);
  m->setXValue(x);
  m->attach(impl_->plot);
  impl_->markers.push_back(m);
  impl_->schedule();
}

void PlotWidget::addHorizontalMarker(double y, const QString& label, const QColor& color, Qt::Alignment side) {
  auto* m = makeMarker(label, color, QwtPlotMarker::HLine);
  m->setLabelAlignment((side & Qt::AlignRight ? Qt::AlignRight : Qt::AlignLeft) |
                       (side & Qt::AlignBottom ? Qt::AlignBottom : Qt::AlignTop));
  m->setYValue(y);
  m->attach(impl_->plot);
  impl_->markers.push_back(m);
  impl_->schedule();
}

std::vector<std::pair<QString, double>> PlotWidget::markers() const {
  std::vector<std::pair<QString, double>> out;
  for (const QwtPlotMarker* m : impl_->markers) {
    out.emplace_back(m->label().text(), m->lineStyle() == QwtPlotMarker::VLine ? m->xValue() : m->yValue());
  }
  return out;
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
