#pragma once
// What the plot tests share (test_ui_plots.cpp, test_plot_widget.cpp, test_analysis_panel.cpp): an
// image's distinct colours, a file's first bytes, screenshots for a human, and their main().
#include <gtest/gtest.h>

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

/// Each plot test's main(): offscreen unless a display is asked for (test discovery cannot fail on
/// a headless machine), one QApplication around the tests.
inline int runPlotTests(int argc, char** argv) {
  if (!std::getenv("QT_QPA_PLATFORM")) setenv("QT_QPA_PLATFORM", "offscreen", 1);
  QApplication app(argc, argv);
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}

}  // namespace nf_plot_test
