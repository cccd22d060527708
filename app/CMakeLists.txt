add_executable(nfbench
  main.cpp
  cmd_covariance.cpp
  cmd_budget.cpp
  cmd_simulate_imu.cpp
  cmd_align.cpp
  cmd_allan.cpp
  cmd_sim_turntable.cpp
  cmd_turntable.cpp)
target_link_libraries(nfbench PRIVATE nf::bench nf::hal_modbus nf::hal_can nf::estimation CLI11::CLI11)
target_compile_definitions(nfbench PRIVATE NF_VERSION="${PROJECT_VERSION}")
nf_setup_target(nfbench)
