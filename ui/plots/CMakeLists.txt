# Qwt wrapped once (plot widget with throttled replots), the results / Allan / analysis panels and
# the offscreen renderer behind `nfbench report --plots`.
nf_add_library(ui_plots
  SOURCES
    include/nf/ui/plots/plot_widget.h
    src/plot_widget.cpp
    src/plot_widget_series.cpp
    include/nf/ui/plots/report_plots.h
    src/report_plots.cpp
    include/nf/ui/plots/results_panel.h
    src/results_panel.cpp
    src/results_panel_lab.cpp
    src/results_panel_export.cpp
    src/results_panel_units.cpp
    include/nf/ui/plots/action_line.h
    include/nf/ui/plots/allan_panel.h
    src/allan_panel.cpp
    include/nf/ui/plots/analysis_panel.h
    src/analysis_panel.cpp
  DEPS nf::core nf::bench nf::database nf::db_pg nf::estimation Qt5::Widgets Qt5::Concurrent Qt5::Svg Qt5::PrintSupport Qwt::Qwt)
