set(deps nf::estimation)
# "arithmetic": fixed-size Eigen numerics run for minutes (covariance propagation, filter Monte
# Carlo, coarse-alignment statistics, the Allan fit's Monte-Carlo statements). They run in the
# plain build; .ci/run's ASan step leaves them out (by label), where at -O1 they took 20 of its 24
# CPU-minutes and hold no buffers or threads of their own. test_allan_model keeps a one-record
# test of each behaviour of test_allan_model_mc in the unit set.
nf_add_test(test_rotation_earth.cpp LABELS unit DEPS ${deps})
nf_add_test(test_imu_simulator.cpp LABELS unit DEPS ${deps})
nf_add_test(test_strapdown.cpp LABELS unit DEPS ${deps})
nf_add_test(test_coarse_alignment.cpp LABELS unit arithmetic DEPS ${deps})
nf_add_test(test_error_budget.cpp LABELS unit DEPS ${deps})
nf_add_test(test_covariance_analysis.cpp LABELS unit arithmetic DEPS ${deps})
nf_add_test(test_statistics.cpp LABELS unit DEPS ${deps})
nf_add_test(test_allan.cpp LABELS unit DEPS ${deps})
nf_add_test(test_allan_fit.cpp LABELS unit DEPS ${deps})
nf_add_test(test_allan_model.cpp LABELS unit DEPS ${deps})
nf_add_test(test_allan_selective.cpp LABELS unit DEPS ${deps})
nf_add_test(test_allan_model_mc.cpp LABELS unit arithmetic DEPS ${deps})
nf_add_test(test_independent_noise.cpp LABELS unit DEPS ${deps})
nf_add_test(test_east_gyro.cpp LABELS unit arithmetic DEPS ${deps})
nf_add_test(test_alignment_filter.cpp LABELS unit arithmetic DEPS ${deps})
nf_add_test(test_kalman.cpp LABELS unit DEPS ${deps})
nf_add_test(test_table_motion.cpp LABELS unit DEPS ${deps})
nf_add_test(test_enum_names.cpp LABELS unit DEPS ${deps})
nf_add_test(test_units.cpp LABELS unit DEPS ${deps})
nf_add_test(test_monte_carlo_slow.cpp LABELS slow DEPS ${deps} TIMEOUT 1800)
nf_add_test(test_lever_arm_slow.cpp LABELS slow DEPS ${deps} TIMEOUT 1800)
nf_add_test(test_allan_slow.cpp LABELS slow DEPS ${deps} TIMEOUT 900)
