# The CLI's contract (docs/architecture.md "CLI contract"): exit codes, one-line errors, CSV headers. Each test runs the
# real nfbench binary through a shell script.
set(cli_test_env "NFBENCH=$<TARGET_FILE:nfbench>")
foreach(script cli_covariance cli_budget cli_simulate_align cli_errors cli_allan cli_simulate cli_run cli_run_crash cli_run_faults
               cli_run_deterministic cli_run_pause)
  add_test(NAME ${script} COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/${script}.sh)
  set_tests_properties(${script} PROPERTIES LABELS integration ENVIRONMENT "${cli_test_env}" TIMEOUT 300)
endforeach()
# The campaign through each shipped IMU profile (docs/imu-profiles.md).
add_test(NAME cli_run_profiles COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli_run_profiles.sh)
add_test(NAME cli_imu COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli_imu.sh)
# The IMU clock monitor against a log of known oscillator error (docs/bench.md "Timing without a latch").
add_test(NAME cli_imu_clock COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli_imu_clock.sh)
# align with the lever-arm campaign's known mounting (docs/theory.md §6.6).
add_test(NAME cli_align_mounting COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli_align_mounting.sh)
set_tests_properties(cli_run_profiles cli_imu cli_imu_clock cli_align_mounting PROPERTIES LABELS integration TIMEOUT 300
                     ENVIRONMENT "${cli_test_env};NF_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
# A grid of covariance analyses: minutes on a loaded 2-core machine (docs/design.md "Speed").
add_test(NAME cli_design COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli_design.sh)
set_tests_properties(cli_design PROPERTIES LABELS integration ENVIRONMENT "${cli_test_env}" TIMEOUT 1200)
add_test(NAME cli_paper_campaign_slow COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli_paper_campaign_slow.sh)
set_tests_properties(cli_paper_campaign_slow PROPERTIES LABELS slow ENVIRONMENT "${cli_test_env}" TIMEOUT 2400)
# The exported report against the screen: numbering, attempts, verdict banner, event trail.
add_test(NAME cli_report_trail COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli_report_trail.sh)
set_tests_properties(cli_report_trail PROPERTIES LABELS integration TIMEOUT 300
                     ENVIRONMENT "${cli_test_env};NF_TEST_DATA_DIR=${PROJECT_SOURCE_DIR}/tests/ui/data")
# The desktop app's process: SIGTERM / SIGHUP mid-run leave a resumable campaign in a .db that is
# whole on its own, and the headless relaunch resumes it.
if(TARGET nfbench-gui)
  add_test(NAME gui_signals COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/gui_signals.sh)
  set_tests_properties(gui_signals PROPERTIES LABELS "integration;gui" TIMEOUT 300
                       ENVIRONMENT "${cli_test_env};NFBENCH_GUI=$<TARGET_FILE:nfbench-gui>;NF_TEST_DATA_DIR=${PROJECT_SOURCE_DIR}/tests/ui/data")
endif()
