# Device interfaces (this target), the simulated world (sim/), the Modbus turntable (modbus/) and
# the CAN IMU (can/). Each is its own library; none links Qt.
nf_add_library(hal SOURCES src/hal_error.cpp DEPS nf::estimation)
add_subdirectory(sim)
add_subdirectory(modbus)
add_subdirectory(can)
