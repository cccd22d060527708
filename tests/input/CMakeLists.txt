# The input guard, the safe output and the JSON reader (input/).
nf_add_test(test_input_file.cpp LABELS unit DEPS nf::input)
nf_add_test(test_json_input.cpp LABELS unit DEPS nf::input)
nf_add_test(test_output_file.cpp LABELS unit DEPS nf::input)
