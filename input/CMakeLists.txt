# The one way an input file comes in: the regular-file and size guard, and the JSON reader with
# its depth, duplicate-key and number-range checks (docs/input-files.md). No Qt, no Eigen.
nf_add_library(input SOURCES src/input_file.cpp src/json_input.cpp DEPS nlohmann_json::nlohmann_json)
