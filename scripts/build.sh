#!/bin/sh
# Configure and build into ./build (or $NF_BUILD_DIR). Extra arguments go to CMake's configure;
# $NF_BUILD_TARGETS (space-separated) builds only those targets, e.g. "tests_unit tests_gui".
set -eu
cd "$(dirname "$0")/.."
build_dir=${NF_BUILD_DIR:-build}
scripts/install-deps.sh
# ccache, when the machine has it, makes rebuilds in a second checkout or build directory cheap;
# the base directory makes its hashes independent of where the checkout lives.
launcher=""
if command -v ccache >/dev/null 2>&1; then
  launcher="-DCMAKE_CXX_COMPILER_LAUNCHER=ccache"
  # Without NOHASHDIR the debug info's build directory enters every hash, and no second checkout
  # ever hits.
  CCACHE_BASEDIR="$(pwd)"
  CCACHE_NOHASHDIR=1
  export CCACHE_BASEDIR CCACHE_NOHASHDIR
fi
cmake -S . -B "$build_dir" -G Ninja -DCMAKE_BUILD_TYPE=${NF_BUILD_TYPE:-RelWithDebInfo} $launcher "$@" >/dev/null
if [ -n "${NF_BUILD_TARGETS:-}" ]; then
  # shellcheck disable=SC2086
  cmake --build "$build_dir" -j "$(nproc)" --target $NF_BUILD_TARGETS
else
  cmake --build "$build_dir" -j "$(nproc)"
fi
