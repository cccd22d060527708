# Qwt wrapped once (plot widget with throttled replots), the results / Allan / analysis panels and
# the offscreen renderer behind `nfbench report --plots`.
nf_add_library(ui_plots
  SOURCES
    include/nf/ui/plots/plot_widget.h
    src/plot_widget.cpp
    include/nf/ui/plots/report_plots.h
    src/report_plots.cpp
  DEPS nf::bench nf::database nf::estimation Qt5::Widgets Qt5::Svg Qt5::PrintSupport Qwt::Qwt)
