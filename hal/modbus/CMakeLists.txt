# Modbus turntable: register-map profiles, the libmodbus driver (TCP, RTU) and the simulated
# turntable server over the simulated world.
nf_add_library(hal_modbus
  SOURCES src/register_profile.cpp src/modbus_turntable.cpp src/sim_turntable_server.cpp
  DEPS nf::hal nf::hal_sim nf::input nlohmann_json::nlohmann_json
  PRIVATE_DEPS PkgConfig::MODBUS Threads::Threads)
