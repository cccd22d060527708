# CAN IMU tests (owned with hal/can).
nf_add_test(test_can_codec.cpp LABELS unit DEPS nf::hal_can nf::estimation)
nf_add_test(test_can_assembler.cpp LABELS unit DEPS nf::hal_can)
nf_add_test(test_can_fd_io.cpp LABELS unit DEPS nf::hal_can)
nf_add_test(test_can_slcan.cpp LABELS unit DEPS nf::hal_can)
nf_add_test(test_can_candump.cpp LABELS unit DEPS nf::hal_can)
nf_add_test(test_can_sim_imu.cpp LABELS unit DEPS nf::hal_can nf::hal_sim TIMEOUT 60)
