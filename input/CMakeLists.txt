# The one way an input file comes in and an output file goes out: the regular-file and size guard,
# the safe output (temporary file, rename on success), and the JSON reader with
# its depth, duplicate-key and number-range checks (docs/input-files.md). No Qt, no Eigen.
nf_add_library(input SOURCES src/input_file.cpp src/json_input.cpp src/output_file.cpp DEPS nlohmann_json::nlohmann_json)
