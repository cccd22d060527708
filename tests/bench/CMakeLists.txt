nf_add_test(test_parameter_file.cpp LABELS unit DEPS nf::bench)
nf_add_test(test_imu_file.cpp LABELS unit DEPS nf::bench)
