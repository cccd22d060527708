# Device interfaces (this target), the simulated world (sim/), the Modbus turntable (modbus/) and
# the CAN IMU (can/). Each is its own library; none links Qt.
# device_url.cpp: the one grammar of device addresses, here so that the plan, the CLI and the GUI
# parse them without linking a driver (or libmodbus).
# device_key.cpp: which device an address reaches (resolved), for the ownership locks.
nf_add_library(hal SOURCES src/hal_error.cpp src/device_url.cpp src/device_key.cpp src/ignored_errors.cpp src/imu_source.cpp
               src/sim_timing.cpp
               DEPS nf::core nf::estimation)
add_subdirectory(sim)
add_subdirectory(modbus)
add_subdirectory(can)
