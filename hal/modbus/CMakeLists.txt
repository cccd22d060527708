# Modbus turntable: register-map profiles and the libmodbus driver (TCP, RTU). The simulated
# turntable server over the simulated world is its own target, so the driver links no simulator.
nf_add_library(hal_modbus
  SOURCES src/register_profile.cpp src/modbus_turntable.cpp
  DEPS nf::hal nf::input nlohmann_json::nlohmann_json
  PRIVATE_DEPS PkgConfig::MODBUS Threads::Threads)
nf_add_library(hal_modbus_sim
  SOURCES src/sim_turntable_server.cpp src/sim_turntable_requests.cpp src/sim_turntable_faults.cpp
  DEPS nf::hal_modbus nf::hal_sim
  PRIVATE_DEPS PkgConfig::MODBUS Threads::Threads)
