set(CMAKE_AUTOMOC ON)
add_subdirectory(plots)

# The desktop app through its widgets, offscreen, one executable per group of tests: the window and
# a campaign run from it (test_gui), its Hardware tab and e-stop, its plan editor, its panels
# without a window. Each has its own main() that makes the QApplication (and defaults
# QT_QPA_PLATFORM=offscreen, so test discovery cannot fail on a headless machine).
foreach(test test_gui test_gui_hardware test_gui_plan test_gui_panels)
  add_executable(${test} ${test}.cpp)
  target_link_libraries(${test} PRIVATE nf::ui nf::bench_lab Qt5::Test GTest::gtest)
  target_compile_definitions(${test} PRIVATE NF_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")
  nf_setup_target(${test})
  nf_label_test(${test} gui)
  gtest_discover_tests(${test} DISCOVERY_MODE PRE_TEST
                       PROPERTIES LABELS "gui" TIMEOUT 120 ENVIRONMENT "QT_QPA_PLATFORM=offscreen")
endforeach()
# The editor's tooltips against the plan's documentation.
target_compile_definitions(test_gui_plan PRIVATE NF_DOCS_DIR="${PROJECT_SOURCE_DIR}/docs")
target_compile_definitions(test_gui_hardware PRIVATE NF_EXAMPLES_DIR="${PROJECT_SOURCE_DIR}/examples"
                                                     NF_NFBENCH="$<TARGET_FILE:nfbench>")
# The Hardware tab's turntable lock against another process's jog (nfbench turntable).
add_dependencies(test_gui_hardware nfbench)

# The desktop app over a lab's day: relaunch and resume, nothing swapped under a run, the e-stop
# key, the stored operator trail, the first size.
add_executable(test_gui_day test_gui_day.cpp)
target_link_libraries(test_gui_day PRIVATE nf::ui nf::bench_lab Qt5::Test GTest::gtest)
target_compile_definitions(test_gui_day PRIVATE NF_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")
nf_setup_target(test_gui_day)
nf_label_test(test_gui_day gui)
gtest_discover_tests(test_gui_day DISCOVERY_MODE PRE_TEST
                     PROPERTIES LABELS "gui" TIMEOUT 120 ENVIRONMENT "QT_QPA_PLATFORM=offscreen")

# Timing without a latch in the desktop app: the Latency button, the IMU clock, the Results tab's
# timing records.
add_executable(test_gui_timing test_gui_timing.cpp)
target_link_libraries(test_gui_timing PRIVATE nf::ui nf::bench_lab nlohmann_json::nlohmann_json Qt5::Test GTest::gtest)
target_compile_definitions(test_gui_timing PRIVATE NF_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")
nf_setup_target(test_gui_timing)
nf_label_test(test_gui_timing gui)
gtest_discover_tests(test_gui_timing DISCOVERY_MODE PRE_TEST
                     PROPERTIES LABELS "gui" TIMEOUT 180 ENVIRONMENT "QT_QPA_PLATFORM=offscreen")

# Several units on one table from the desktop app: a four-unit campaign from the window into the
# store, the unit pickers, the unit dialog's scanner path, the units' event lines.
add_executable(test_gui_units test_gui_units.cpp)
target_link_libraries(test_gui_units PRIVATE nf::ui nf::bench_lab Qt5::Test GTest::gtest)
target_compile_definitions(test_gui_units PRIVATE NF_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
                                                  NF_EXAMPLES_DIR="${PROJECT_SOURCE_DIR}/examples")
nf_setup_target(test_gui_units)
nf_label_test(test_gui_units gui)
gtest_discover_tests(test_gui_units DISCOVERY_MODE PRE_TEST
                     PROPERTIES LABELS "gui" TIMEOUT 180 ENVIRONMENT "QT_QPA_PLATFORM=offscreen")

# The lab store from the desktop app (Publish, the Results tab's lab store) against a real
# PostgreSQL server; skipped with the reason without one.
add_executable(test_gui_lab test_gui_lab.cpp)
target_link_libraries(test_gui_lab PRIVATE nf::ui nf::bench_lab nf::db_pg PkgConfig::PQXX nlohmann_json::nlohmann_json Qt5::Test
                                           GTest::gtest)
target_compile_definitions(test_gui_lab PRIVATE NF_NFBENCH="$<TARGET_FILE:nfbench>"
                                                NF_DEMO_PLAN="${PROJECT_SOURCE_DIR}/examples/demo-campaign.json")
add_dependencies(test_gui_lab nfbench)
nf_setup_target(test_gui_lab)
nf_label_test(test_gui_lab gui)
gtest_discover_tests(test_gui_lab DISCOVERY_MODE PRE_TEST
                     PROPERTIES LABELS "gui;integration" TIMEOUT 300 ENVIRONMENT "QT_QPA_PLATFORM=offscreen")
