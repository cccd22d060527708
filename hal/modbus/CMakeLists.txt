# Modbus turntable: register-map profiles, the libmodbus driver (TCP, RTU) and the simulated
# turntable server over the simulated world.
nf_add_library(hal_modbus
  SOURCES src/placeholder.cpp
  DEPS nf::hal nf::hal_sim nlohmann_json::nlohmann_json
  PRIVATE_DEPS PkgConfig::MODBUS Threads::Threads)
