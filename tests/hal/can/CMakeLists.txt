# CAN IMU tests (owned with hal/can).
nf_add_test(test_can_codec.cpp LABELS unit DEPS nf::hal_can nf::estimation)
nf_add_test(test_can_assembler.cpp LABELS unit DEPS nf::hal_can)
nf_add_test(test_can_resync.cpp LABELS unit DEPS nf::hal_can_sim)
# The corpus of fuzz_can_frames, replayed through the fuzzer's body (fuzz_can_frames.h).
target_compile_definitions(test_can_resync PRIVATE NF_CAN_FRAMES_CORPUS_DIR="${PROJECT_SOURCE_DIR}/tests/fuzz/corpus/can_frames")
nf_add_test(test_can_fd_io.cpp LABELS unit threaded DEPS nf::hal_can)
nf_add_test(test_can_slcan.cpp LABELS unit DEPS nf::hal_can)
nf_add_test(test_can_candump.cpp LABELS unit DEPS nf::hal_can)
nf_add_test(test_can_sim_imu.cpp LABELS unit threaded DEPS nf::hal_can_sim TIMEOUT 60)
nf_add_test(test_can_profile.cpp LABELS unit threaded DEPS nf::hal_can_sim nlohmann_json::nlohmann_json TIMEOUT 60)
target_compile_definitions(test_can_profile PRIVATE NF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# Counters that cannot be believed, non-finite values, per-message counters, multiplexed status.
nf_add_test(test_can_profile_counter.cpp LABELS unit DEPS nf::hal_can nlohmann_json::nlohmann_json)
target_compile_definitions(test_can_profile_counter PRIVATE NF_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                           NF_PROFILE_CORPUS_DIR="${PROJECT_SOURCE_DIR}/tests/fuzz/corpus/profile_decoder")
# The native receiver's suites once more, through the native IMU profile's ProfileDecoder.
nf_add_test(test_can_assembler_profile.cpp LABELS unit DEPS nf::hal_can)
nf_add_test(test_can_sim_imu_profile.cpp LABELS unit threaded DEPS nf::hal_can_sim TIMEOUT 60)
nf_add_test(test_can_resync_profile.cpp LABELS unit DEPS nf::hal_can_sim)
foreach(t test_can_assembler_profile test_can_sim_imu_profile test_can_resync_profile)
  target_compile_definitions(${t} PRIVATE NF_NATIVE_PROFILE="${PROJECT_SOURCE_DIR}/examples/imu-profiles/nfbench-native.json")
endforeach()

# Peers (programs we did not write): python-can, can-utils, the kernel's vcan where available.
add_executable(can_peer_tool can_peer_tool.cpp)
target_link_libraries(can_peer_tool PRIVATE nf::hal_can_sim)
nf_setup_target(can_peer_tool)
set(can_peer_env "CAN_PEER_TOOL=$<TARGET_FILE:can_peer_tool>")
add_test(NAME can_peer_candump COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/peer_candump.py)
add_test(NAME can_peer_slcan_host COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/peer_slcan.py host)
add_test(NAME can_peer_slcan_adapter COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/peer_slcan.py adapter)
add_test(NAME can_peer_socketcan COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/peer_socketcan.sh)
add_test(NAME can_peer_dbc COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/peer_dbc.py)
set_tests_properties(can_peer_candump can_peer_slcan_host can_peer_slcan_adapter can_peer_socketcan can_peer_dbc
                     PROPERTIES LABELS integration TIMEOUT 120 SKIP_RETURN_CODE 77
                     ENVIRONMENT "${can_peer_env};NF_IMU_DBC=${PROJECT_SOURCE_DIR}/docs/nfbench-imu.dbc")

# libFuzzer targets (needs clang: configure a separate build dir with CMAKE_CXX_COMPILER=clang++
# and NF_BUILD_FUZZ=ON), on the real libraries, which that build instruments.
if(NF_BUILD_FUZZ)
  # The native receiver; its corpus (tests/fuzz/corpus/can_frames/) is replayed by test_can_resync.
  nf_add_fuzzer(fuzz_can_frames fuzz_can_frames.cpp DEPS nf::hal_can)
  # The DBC reader alone: nf::can_dbc and nf::input's file guard.
  nf_add_fuzzer(fuzz_dbc fuzz_dbc.cpp DEPS nf::can_dbc nf::input)
  # The profile decoder through the shared SampleNumbering, on the shipped profiles (read at start
  # from examples/imu-profiles/); its corpus (tests/fuzz/corpus/profile_decoder/) is replayed by
  # test_can_profile_counter in every build.
  nf_add_fuzzer(fuzz_profile_decoder fuzz_profile_decoder.cpp DEPS nf::hal_can nf::input nlohmann_json::nlohmann_json)
  target_compile_definitions(fuzz_profile_decoder PRIVATE NF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()

# The DBC reader; test_can_dbc checks docs/nfbench-imu.dbc against the codec above and replays
# the fuzz corpus of fuzz_dbc.
nf_add_test(test_can_dbc.cpp LABELS unit DEPS nf::can_dbc nf::hal_can)
target_compile_definitions(test_can_dbc PRIVATE NF_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                                NF_DBC_CORPUS_DIR="${PROJECT_SOURCE_DIR}/tests/fuzz/corpus/dbc")

# Peer of the DBC reader: canmatrix encodes and decodes the same frames (python3-canmatrix).
add_executable(dbc_peer_tool dbc_peer_tool.cpp)
target_link_libraries(dbc_peer_tool PRIVATE nf::can_dbc)
nf_setup_target(dbc_peer_tool)
add_test(NAME can_peer_dbc_canmatrix COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/peer_dbc_canmatrix.py)
set_tests_properties(can_peer_dbc_canmatrix PROPERTIES LABELS integration TIMEOUT 120 SKIP_RETURN_CODE 77
                     ENVIRONMENT "DBC_PEER_TOOL=$<TARGET_FILE:dbc_peer_tool>;NF_SOURCE_DIR=${PROJECT_SOURCE_DIR}")

# Peer of the profile decoder's multiplexed status: canmatrix encodes and decodes the status pages.
add_executable(profile_peer_tool profile_peer_tool.cpp)
target_link_libraries(profile_peer_tool PRIVATE nf::hal_can)
nf_setup_target(profile_peer_tool)
add_test(NAME can_peer_profile_canmatrix COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/peer_profile_canmatrix.py)
set_tests_properties(can_peer_profile_canmatrix PROPERTIES LABELS integration TIMEOUT 120 SKIP_RETURN_CODE 77
                     ENVIRONMENT "PROFILE_PEER_TOOL=$<TARGET_FILE:profile_peer_tool>;NF_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
