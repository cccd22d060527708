# Fuzzing the readers of operator files (docs/input-files.md): plan, parameter file, register
# profile, IMU file, rate file. test_fuzz_corpus (always built) replays every corpus file through
# the same readers; the libFuzzer targets need NF_BUILD_FUZZ and clang (a separate build dir:
# -DCMAKE_CXX_COMPILER=clang++ -DNF_BUILD_FUZZ=ON), see docs/input-files.md "Fuzzing". They link the
# real libraries, which that build instruments (nf_add_fuzzer, cmake/NfTargets.cmake).
nf_add_test(test_fuzz_corpus.cpp LABELS unit DEPS nf::bench nf::hal_modbus)
target_compile_definitions(test_fuzz_corpus PRIVATE NF_FUZZ_CORPUS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/corpus")

if(NF_BUILD_FUZZ)
  # The readers as the programs link them: nf::bench (which links no database client,
  # nf/bench/lab_link.h) and the register-profile reader of nf::hal_modbus.
  foreach(target plan parameters imu_file rate_file)
    nf_add_fuzzer(fuzz_${target} fuzz_${target}.cpp DEPS nf::bench nf::hal_modbus)
  endforeach()
  nf_add_fuzzer(fuzz_register_profile fuzz_register_profile.cpp DEPS nf::hal_modbus)
endif()
