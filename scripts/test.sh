#!/bin/sh
# Build, then run the whole test suite (unit, integration and the slow Monte-Carlo runs).
set -eu
cd "$(dirname "$0")/.."
scripts/build.sh
export XDG_RUNTIME_DIR="${XDG_RUNTIME_DIR:-$(mktemp -d)}"
cd "${NF_BUILD_DIR:-build}"
ctest --output-on-failure -j "$(nproc)" "$@"
