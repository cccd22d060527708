# Fuzzing the readers of operator files (docs/input-files.md): plan, parameter file, register
# profile, IMU file, rate file. test_fuzz_corpus (always built) replays every corpus file through
# the same readers; the libFuzzer targets need NF_BUILD_FUZZ and clang (a separate build dir:
# -DCMAKE_CXX_COMPILER=clang++ -DNF_BUILD_FUZZ=ON), see README.md here.
nf_add_test(test_fuzz_corpus.cpp LABELS unit DEPS nf::bench nf::hal_modbus)
target_compile_definitions(test_fuzz_corpus PRIVATE NF_FUZZ_CORPUS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/corpus")

if(NF_BUILD_FUZZ)
  # The readers' sources compiled again, instrumented; not the nf:: libraries, which would pull in
  # estimation/src/allan.cpp (clang 14 rejects its target_clones on a template).
  set(src ${PROJECT_SOURCE_DIR})
  add_library(nf_fuzz_readers STATIC
              ${src}/input/src/input_file.cpp ${src}/input/src/json_input.cpp
              ${src}/bench/src/campaign_plan.cpp ${src}/bench/src/plan_fields.cpp
              ${src}/bench/src/plan_rules.cpp ${src}/bench/src/parameter_file.cpp
              ${src}/bench/src/imu_file.cpp ${src}/bench/src/rate_file.cpp
              ${src}/estimation/src/algorithm.cpp ${src}/estimation/src/parameters.cpp
              ${src}/estimation/src/table_motion.cpp ${src}/estimation/src/imu_simulator.cpp
              ${src}/estimation/src/earth.cpp ${src}/estimation/src/rotation.cpp
              ${src}/hal/src/hal_error.cpp ${src}/hal/src/device_url.cpp ${src}/hal/modbus/src/register_profile.cpp
              ${src}/database/pg/src/lab_common.cpp)
  target_include_directories(nf_fuzz_readers PUBLIC ${src}/input/include ${src}/bench/include ${src}/estimation/include
                                                    ${src}/hal/include ${src}/hal/modbus/include ${src}/hal/sim/include
                                                    ${src}/database/include ${src}/database/pg/include)
  target_link_libraries(nf_fuzz_readers PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json fmt::fmt PkgConfig::PQXX)
  target_compile_options(nf_fuzz_readers PRIVATE -fsanitize=fuzzer-no-link,address,undefined)
  nf_setup_target(nf_fuzz_readers)
  foreach(target plan parameters register_profile imu_file rate_file)
    add_executable(fuzz_${target} fuzz_${target}.cpp)
    target_link_libraries(fuzz_${target} PRIVATE nf_fuzz_readers)
    target_compile_options(fuzz_${target} PRIVATE -fsanitize=fuzzer,address,undefined)
    target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer,address,undefined)
    nf_setup_target(fuzz_${target})
  endforeach()
endif()
