nf_add_test(test_table_model.cpp LABELS unit DEPS nf::hal_sim)
nf_add_test(test_sim_world.cpp LABELS unit DEPS nf::hal_sim)
nf_add_test(test_sim_timing.cpp LABELS unit DEPS nf::hal_sim)
