set(CMAKE_AUTOMOC ON)
# The desktop app's library: the bench worker thread, the main window and its panels.
add_subdirectory(plots)
nf_add_library(ui
  SOURCES src/placeholder.cpp
  DEPS nf::ui_plots nf::bench nf::bench_devices nf::database Qt5::Widgets Qt5::Concurrent Qwt::Qwt)
