# CAN IMU tests (owned with hal/can).
nf_add_test(test_can_codec.cpp LABELS unit DEPS nf::hal_can nf::estimation)
nf_add_test(test_can_assembler.cpp LABELS unit DEPS nf::hal_can)
nf_add_test(test_can_resync.cpp LABELS unit DEPS nf::hal_can_sim)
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

# libFuzzer target (needs clang: configure a separate build dir with CMAKE_CXX_COMPILER=clang++).
# It compiles the codec, SLCAN and candump sources itself, instrumented, and does not link
# nf::hal_can: that would pull in nf::estimation, whose allan.cpp clang 14 rejects
# (target_clones on a template).
if(NF_BUILD_FUZZ)
  set(can_src ${PROJECT_SOURCE_DIR}/hal/can/src)
  add_executable(fuzz_can_frames fuzz_can_frames.cpp ${can_src}/codec.cpp ${can_src}/sample_numbering.cpp ${can_src}/slcan.cpp
                                 ${can_src}/candump.cpp ${can_src}/frame_io.cpp ${PROJECT_SOURCE_DIR}/input/src/input_file.cpp
                                 ${PROJECT_SOURCE_DIR}/hal/src/device_url.cpp ${PROJECT_SOURCE_DIR}/hal/src/ignored_errors.cpp)
  target_include_directories(fuzz_can_frames PRIVATE $<TARGET_PROPERTY:nf_hal_can,INTERFACE_INCLUDE_DIRECTORIES>
                                                   ${PROJECT_SOURCE_DIR}/input/include)
  target_link_libraries(fuzz_can_frames PRIVATE Eigen3::Eigen fmt::fmt)
  target_compile_options(fuzz_can_frames PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_options(fuzz_can_frames PRIVATE -fsanitize=fuzzer,address,undefined)
  nf_setup_target(fuzz_can_frames)

  # The DBC reader needs only its own source and nf::input's file guard.
  add_executable(fuzz_dbc fuzz_dbc.cpp ${can_src}/dbc.cpp ${can_src}/dbc_signal.cpp ${PROJECT_SOURCE_DIR}/input/src/input_file.cpp)
  target_include_directories(fuzz_dbc PRIVATE ${PROJECT_SOURCE_DIR}/hal/can/include ${PROJECT_SOURCE_DIR}/input/include)
  target_compile_options(fuzz_dbc PRIVATE -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined)
  target_link_options(fuzz_dbc PRIVATE -fsanitize=fuzzer,address,undefined)
  nf_setup_target(fuzz_dbc)

  # The profile decoder through the shared SampleNumbering, on the shipped profiles (read at start
  # from examples/imu-profiles/); its corpus (tests/fuzz/corpus/profile_decoder/) is replayed by
  # test_can_profile_counter in every build.
  add_executable(fuzz_profile_decoder fuzz_profile_decoder.cpp ${can_src}/profile_codec.cpp ${can_src}/imu_profile.cpp
                                      ${can_src}/dbc.cpp ${can_src}/dbc_signal.cpp ${can_src}/sample_numbering.cpp
                                      ${can_src}/codec.cpp ${PROJECT_SOURCE_DIR}/hal/src/hal_error.cpp
                                      ${PROJECT_SOURCE_DIR}/input/src/input_file.cpp
                                      ${PROJECT_SOURCE_DIR}/input/src/json_input.cpp)
  target_include_directories(fuzz_profile_decoder PRIVATE $<TARGET_PROPERTY:nf_hal_can,INTERFACE_INCLUDE_DIRECTORIES>
                                                          ${PROJECT_SOURCE_DIR}/input/include)
  target_compile_definitions(fuzz_profile_decoder PRIVATE NF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_link_libraries(fuzz_profile_decoder PRIVATE Eigen3::Eigen fmt::fmt nlohmann_json::nlohmann_json)
  target_compile_options(fuzz_profile_decoder PRIVATE -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined)
  target_link_options(fuzz_profile_decoder PRIVATE -fsanitize=fuzzer,address,undefined)
  nf_setup_target(fuzz_profile_decoder)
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
