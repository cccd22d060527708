cmake_minimum_required(VERSION 3.20)
project(nfbench VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(NF_BUILD_GUI "Build the Qt/Qwt desktop app (ui/, nfbench-gui) and nfbench report --plots" ON)
option(NF_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(NF_SANITIZE_THREAD "Build with ThreadSanitizer" OFF)
option(NF_WERROR "Treat warnings as errors" OFF)
option(NF_BUILD_BENCHMARKS "Build the Google Benchmark targets" ON)
option(NF_BUILD_FUZZ "Build the libFuzzer targets (needs clang)" OFF)
include(CTest)
if(NF_SANITIZE AND NF_SANITIZE_THREAD)
  message(FATAL_ERROR "NF_SANITIZE and NF_SANITIZE_THREAD cannot be combined")
endif()
# compile_commands.json for scripts/tidy.sh.
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(NfTargets)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 2.1 REQUIRED)
find_package(fmt 9 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(MODBUS REQUIRED IMPORTED_TARGET libmodbus>=3.1)
find_package(SQLiteCpp 3 REQUIRED)
find_package(Threads REQUIRED)

add_subdirectory(core)
add_subdirectory(estimation)
add_subdirectory(input)
add_subdirectory(hal)
add_subdirectory(database)
add_subdirectory(bench)
if(NF_BUILD_GUI)
  # Qt and Qwt belong to ui/ and app/ only (docs/architecture.md "Layers"); AUTOMOC is switched on in
  # those directories only.
  find_package(Qt5 5.15 REQUIRED COMPONENTS Core Gui Widgets Concurrent Svg PrintSupport Test)
  # Debian's Qwt has no CMake config (docs/toolchain.md): an imported target by hand.
  find_path(QWT_INCLUDE_DIR qwt_plot.h PATHS /usr/include/qwt /usr/include/qt5/qwt REQUIRED)
  find_library(QWT_LIBRARY NAMES qwt-qt5 qwt6-qt5 qwt REQUIRED)
  add_library(Qwt::Qwt UNKNOWN IMPORTED)
  set_target_properties(Qwt::Qwt PROPERTIES IMPORTED_LOCATION "${QWT_LIBRARY}"
                        INTERFACE_INCLUDE_DIRECTORIES "${QWT_INCLUDE_DIR}"
                        INTERFACE_LINK_LIBRARIES "Qt5::Widgets;Qt5::Svg;Qt5::PrintSupport")
  add_subdirectory(ui)
endif()
add_subdirectory(app)

if(BUILD_TESTING)
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(NF_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_subdirectory(benchmarks)
endif()
