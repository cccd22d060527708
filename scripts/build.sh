#!/bin/sh
# Configure and build into ./build (or $NF_BUILD_DIR). Extra arguments go to CMake's configure.
set -eu
cd "$(dirname "$0")/.."
build_dir=${NF_BUILD_DIR:-build}
scripts/install-deps.sh
cmake -S . -B "$build_dir" -G Ninja -DCMAKE_BUILD_TYPE=${NF_BUILD_TYPE:-RelWithDebInfo} "$@" >/dev/null
cmake --build "$build_dir" -j "$(nproc)"
