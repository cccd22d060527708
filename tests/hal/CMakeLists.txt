add_subdirectory(sim)
add_subdirectory(modbus)
add_subdirectory(can)
