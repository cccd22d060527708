# Plot tests: offscreen widgets, each executable with a QApplication main (hence GTest::gtest, not
# gtest_main).
set(ui_plots_env "QT_QPA_PLATFORM=offscreen;XDG_RUNTIME_DIR=${CMAKE_CURRENT_BINARY_DIR}/xdg")
file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/xdg)
add_executable(test_ui_plots test_ui_plots.cpp)
target_link_libraries(test_ui_plots PRIVATE nf::ui_plots nf::bench_devices nlohmann_json::nlohmann_json Qt5::Test
                                            GTest::gtest SQLiteCpp)
# Older databases written by the library's own migrations (tests/database/older_schema.h).
target_include_directories(test_ui_plots PRIVATE ${PROJECT_SOURCE_DIR}/tests/database ${PROJECT_SOURCE_DIR}/database/src)
target_compile_definitions(test_ui_plots PRIVATE NF_DEMO_PLAN="${PROJECT_SOURCE_DIR}/examples/demo-campaign.json"
                                                 NF_EXAMPLES_DIR="${PROJECT_SOURCE_DIR}/examples"
                                                 NF_NFBENCH="$<TARGET_FILE:nfbench>")
# The Allan tab against `nfbench allan` on the same record.
add_dependencies(test_ui_plots nfbench)
# The plot widget itself, and the Analysis tab: no campaign, no database.
add_executable(test_plot_widget test_plot_widget.cpp)
add_executable(test_analysis_panel test_analysis_panel.cpp)
foreach(test test_plot_widget test_analysis_panel)
  target_link_libraries(${test} PRIVATE nf::ui_plots Qt5::Test GTest::gtest)
endforeach()
foreach(test test_ui_plots test_plot_widget test_analysis_panel)
  nf_setup_target(${test})
  nf_label_test(${test} gui)
  gtest_discover_tests(${test} DISCOVERY_MODE PRE_TEST
                       PROPERTIES LABELS gui ENVIRONMENT "${ui_plots_env}" TIMEOUT 120)
endforeach()

# `nfbench report --plots DIR` end to end through the binary.
add_test(NAME cli_report_plots COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli_report_plots.sh)
set_tests_properties(cli_report_plots PROPERTIES LABELS "gui;integration" TIMEOUT 300
                     ENVIRONMENT "NFBENCH=$<TARGET_FILE:nfbench>;DEMO_PLAN=${PROJECT_SOURCE_DIR}/examples/demo-campaign.json;${ui_plots_env}")
