# The simulated world: truth shared by the simulated turntable (modbus/) and IMU (can/).
nf_add_library(hal_sim
  SOURCES src/table_model.cpp src/sim_world.cpp
  DEPS nf::hal nf::estimation Threads::Threads)
