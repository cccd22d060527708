# Modbus turntable tests (owned with hal/modbus): profile codec and parsing, the libmodbus driver
# against the simulated server on loopback (ephemeral ports) and over a pty (RTU), and the
# third-party peers (mbpoll, npm modbus-serial) as integration scripts.
set(modbus_profile_dir "${PROJECT_SOURCE_DIR}/hal/modbus/profiles")
foreach(test test_register_profile test_modbus_turntable test_modbus_rtu test_modbus_bad_replies)
  nf_add_test(${test}.cpp LABELS unit threaded DEPS nf::hal_modbus_sim TIMEOUT 60)
  target_compile_definitions(${test} PRIVATE NF_MODBUS_PROFILE_DIR="${modbus_profile_dir}")
endforeach()

set(peer_env "NFBENCH=$<TARGET_FILE:nfbench>" "NF_MODBUS_PROFILE_DIR=${modbus_profile_dir}"
             "NF_MODBUS_SERIAL_DIR=${PROJECT_SOURCE_DIR}/tests/peers/modbus-serial")
foreach(script peer_mbpoll peer_modbus_serial cli_turntable cli_turntable_latency)
  add_test(NAME modbus_${script} COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/${script}.sh)
  set_tests_properties(modbus_${script} PROPERTIES LABELS integration ENVIRONMENT "${peer_env}"
                       TIMEOUT 120 SKIP_RETURN_CODE 77)
endforeach()
