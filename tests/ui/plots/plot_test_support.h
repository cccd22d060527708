#pragma once
// What the plot tests share (test_ui_plots.cpp, test_plot_widget.cpp, test_analysis_panel.cpp): an
// image's distinct colours, a file's first bytes, and screenshots for a human.
#include <QApplication>
#include <QByteArray>
#include <QDir>
#include <QFile>
#include <QImage>
#include <QSet>
#include <QString>
#include <QWidget>

#include <cstdlib>

namespace nf_plot_test {

// Pixels that differ from the corner (background) colour: a blank or one-colour image has none.
inline int distinctColours(const QImage& image) {
  QSet<QRgb> colours;
  for (int y = 0; y < image.height(); y += 3)
    for (int x = 0; x < image.width(); x += 3) colours.insert(image.pixel(x, y));
  return colours.size();
}

inline QByteArray head(const QString& path, int n) {
  QFile f(path);
  if (!f.open(QIODevice::ReadOnly)) return {};
  return f.read(n);
}

// Where screenshots for a human go (NF_UI_SHOTS_DIR); nothing is written when unset.
inline void shot(QWidget& w, const QString& name) {
  const char* dir = std::getenv("NF_UI_SHOTS_DIR");
  if (!dir) return;
  w.resize(1200, 800);
  w.show();
  QApplication::processEvents();
  w.grab().save(QDir(dir).filePath(name + ".png"));
}

}  // namespace nf_plot_test
