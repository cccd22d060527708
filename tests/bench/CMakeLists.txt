nf_add_test(test_parameter_file.cpp LABELS unit DEPS nf::bench)
target_compile_definitions(test_parameter_file PRIVATE NF_EXAMPLES_DIR="${PROJECT_SOURCE_DIR}/examples")
nf_add_test(test_imu_file.cpp LABELS unit DEPS nf::bench)
nf_add_test(test_rate_file.cpp LABELS unit DEPS nf::bench)
