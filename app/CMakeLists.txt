add_executable(nfbench
  main.cpp
  cmd_covariance.cpp
  cmd_budget.cpp
  cmd_simulate_imu.cpp
  cmd_align.cpp
  cmd_allan.cpp
  cmd_design.cpp
  cmd_sim_turntable.cpp
  cmd_turntable.cpp
  cmd_imu.cpp
  cmd_run.cpp
  cmd_report.cpp
  cmd_publish.cpp
  cmd_reprocess.cpp
  cmd_db.cpp)
target_link_libraries(nfbench PRIVATE nf::bench nf::bench_devices nf::bench_lab nf::database nf::db_pg nf::estimation CLI11::CLI11)
target_compile_definitions(nfbench PRIVATE NF_VERSION="${PROJECT_VERSION}")
nf_setup_target(nfbench)
# Each command's file spends about 15 of its 20 compile seconds on CLI11 (header-only in Debian
# 12, without its precompiled mode) and nlohmann-json; compiled in batches of four, the tool
# builds in a third of the CPU time, which CI's 45-minute budget needs twice (plain and ASan).
set_target_properties(nfbench PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 4)

# `git describe` of the build, for each campaign's provenance (docs/database.md).
execute_process(COMMAND git describe --always --dirty --tags WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
                OUTPUT_VARIABLE NF_GIT_DESCRIBE OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(NOT NF_GIT_DESCRIBE)
  set(NF_GIT_DESCRIBE "${PROJECT_VERSION}")
endif()
target_compile_definitions(nfbench PRIVATE NF_GIT_DESCRIBE="${PROJECT_VERSION}-${NF_GIT_DESCRIBE}")

if(NF_BUILD_GUI)
  # `nfbench report --plots` renders the same Qwt plots as the desktop app, offscreen.
  target_link_libraries(nfbench PRIVATE nf::ui_plots)
  target_compile_definitions(nfbench PRIVATE NF_WITH_GUI=1)
  add_executable(nfbench-gui gui_main.cpp)
  set_target_properties(nfbench-gui PROPERTIES AUTOMOC ON)
  target_link_libraries(nfbench-gui PRIVATE nf::ui nf::bench_lab CLI11::CLI11)
  target_compile_definitions(nfbench-gui PRIVATE NF_GIT_DESCRIBE="${PROJECT_VERSION}-${NF_GIT_DESCRIBE}")
  nf_setup_target(nfbench-gui)
endif()
