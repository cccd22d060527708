add_subdirectory(sim)
add_subdirectory(modbus)
add_subdirectory(can)

# Which device an address reaches (the ownership locks' keys); resolves loopback names only.
nf_add_test(test_device_key.cpp LABELS unit DEPS nf::hal)
