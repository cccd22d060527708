# CAN IMU tests (owned with hal/can).
nf_add_test(test_can_codec.cpp LABELS unit DEPS nf::hal_can nf::estimation)
nf_add_test(test_can_assembler.cpp LABELS unit DEPS nf::hal_can)
nf_add_test(test_can_fd_io.cpp LABELS unit DEPS nf::hal_can)
nf_add_test(test_can_slcan.cpp LABELS unit DEPS nf::hal_can)
nf_add_test(test_can_candump.cpp LABELS unit DEPS nf::hal_can)
nf_add_test(test_can_sim_imu.cpp LABELS unit DEPS nf::hal_can nf::hal_sim TIMEOUT 60)

# Peers (programs we did not write): python-can, can-utils, the kernel's vcan where available.
add_executable(can_peer_tool can_peer_tool.cpp)
target_link_libraries(can_peer_tool PRIVATE nf::hal_can)
nf_setup_target(can_peer_tool)
set(can_peer_env "CAN_PEER_TOOL=$<TARGET_FILE:can_peer_tool>")
add_test(NAME can_peer_candump COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/peer_candump.py)
add_test(NAME can_peer_slcan_host COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/peer_slcan.py host)
add_test(NAME can_peer_slcan_adapter COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/peer_slcan.py adapter)
add_test(NAME can_peer_socketcan COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/peer_socketcan.sh)
set_tests_properties(can_peer_candump can_peer_slcan_host can_peer_slcan_adapter can_peer_socketcan
                     PROPERTIES LABELS integration ENVIRONMENT "${can_peer_env}" TIMEOUT 120 SKIP_RETURN_CODE 77)
