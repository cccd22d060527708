# One helper per kind of target, so every target gets the same warnings, sanitizer flags and alias.

function(nf_setup_target target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic)
  if(NF_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
    if((NF_SANITIZE OR NF_SANITIZE_THREAD) AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
      # GCC's -Wmaybe-uninitialized misfires on sanitizer-instrumented code (GCC 12 reports
      # libstdc++'s own <regex> std::function state at -O1 with ASan); it stays a warning there and
      # an error in the plain build, where it is reliable.
      target_compile_options(${target} PRIVATE -Wno-error=maybe-uninitialized)
    endif()
  endif()
  if(NF_SANITIZE)
    target_compile_options(${target} PRIVATE -fsanitize=address,undefined -fno-omit-frame-pointer
                                             -fno-sanitize-recover=undefined)
    target_link_options(${target} PRIVATE -fsanitize=address,undefined)
  endif()
  if(NF_SANITIZE_THREAD)
    target_compile_options(${target} PRIVATE -fsanitize=thread -fno-omit-frame-pointer)
    target_link_options(${target} PRIVATE -fsanitize=thread)
  endif()
  if(NF_BUILD_FUZZ)
    # The fuzz build (clang, a build dir of its own) instruments every target, so the fuzzers link
    # the real libraries (nf_add_fuzzer) rather than compiling a list of their sources again.
    target_compile_options(${target} PRIVATE -fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                                             -fno-sanitize-recover=undefined)
    target_link_options(${target} PRIVATE -fsanitize=address,undefined)
  endif()
endfunction()

# nf_add_fuzzer(<name> <source.cpp> DEPS <targets...>): a libFuzzer executable on the real nf::
# libraries, instrumented by nf_setup_target in a build with NF_BUILD_FUZZ (clang only).
function(nf_add_fuzzer name source)
  cmake_parse_arguments(ARG "" "" "DEPS" ${ARGN})
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS})
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  nf_setup_target(${name})
endfunction()

# Test executables by label, so a sanitizer build can build only what it runs (tests_unit,
# tests_gui, tests_threaded; see tests/CMakeLists.txt).
function(nf_label_test target)
  foreach(label ${ARGN})
    set_property(GLOBAL APPEND PROPERTY NF_TESTS_${label} ${target})
  endforeach()
endfunction()

# nf_add_library(<name> SOURCES ... [DEPS ...] [PRIVATE_DEPS ...])
# Creates nf_<name> with the alias nf::<name>; public headers live in <dir>/include.
function(nf_add_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(nf_${name} STATIC ${ARG_SOURCES})
  add_library(nf::${name} ALIAS nf_${name})
  target_include_directories(nf_${name} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(nf_${name} PUBLIC ${ARG_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
  set_target_properties(nf_${name} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  nf_setup_target(nf_${name})
endfunction()

# nf_add_test(<source.cpp> LABELS <label...> DEPS <targets...>)
# One executable per test file, named after the file, registered with CTest under its labels.
function(nf_add_test source)
  cmake_parse_arguments(ARG "" "TIMEOUT" "LABELS;DEPS" ${ARGN})
  get_filename_component(stem ${source} NAME_WE)
  set(target ${stem})
  add_executable(${target} ${source})
  target_link_libraries(${target} PRIVATE ${ARG_DEPS} GTest::gtest GTest::gtest_main)
  nf_setup_target(${target})
  nf_label_test(${target} ${ARG_LABELS})
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 300)
  endif()
  gtest_discover_tests(${target} DISCOVERY_MODE PRE_TEST TEST_LIST ${target}_TESTS
                       PROPERTIES TIMEOUT ${ARG_TIMEOUT})
  # The labels are set by a script of our own that CTest reads after the discovered tests: passed
  # through gtest_discover_tests' PROPERTIES, a list value loses all but its first element (CMake
  # 3.25 splits it on the way into the generated script), and `ctest -L threaded` then selects
  # nothing. The discovery script defines <target>_TESTS, the names it registered.
  set(labels_script "${CMAKE_CURRENT_BINARY_DIR}/${target}_labels.cmake")
  file(WRITE "${labels_script}"
       "if(DEFINED ${target}_TESTS)\n  set_tests_properties(\${${target}_TESTS} PROPERTIES LABELS \"${ARG_LABELS}\")\nendif()\n")
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES "${labels_script}")
endfunction()
