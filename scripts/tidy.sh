#!/bin/sh
# clang-tidy (.clang-tidy: every finding is an error) over the project's own sources in
# compile_commands.json of a configured and built tree (./build or $1; the GUI's moc files must
# exist). Runs one clang-tidy per core. Exits non-zero on any finding; .ci/run treats that as
# advisory until the tree is clean (NF_TIDY_STRICT=1 makes it fatal there).
set -eu
cd "$(dirname "$0")/.."
root=$(pwd)
build_dir=${1:-build}
runner=$(command -v run-clang-tidy-14 || command -v run-clang-tidy || true)
tidy=$(command -v clang-tidy-14 || command -v clang-tidy || true)
if [ -z "$runner" ] || [ -z "$tidy" ]; then
  echo "tidy: clang-tidy-14 / run-clang-tidy-14 not found (scripts/install-deps.sh --ci installs them)" >&2
  exit 1
fi
if [ ! -f "$build_dir/compile_commands.json" ]; then
  echo "tidy: $build_dir/compile_commands.json missing: configure and build first (scripts/build.sh)" >&2
  exit 1
fi
# Generated sources (moc, autogen) live in the build tree and are not ours to tidy.
"$runner" -clang-tidy-binary "$tidy" -p "$build_dir" -quiet -j "$(nproc)" \
  "^$root/(app|ui|estimation|hal|database|bench|tests|benchmarks)/" >"$build_dir/tidy.log" 2>&1 || {
  grep -E "(warning|error):" "$build_dir/tidy.log" | sort -u >&2 || true
  echo "tidy: findings above (full log: $build_dir/tidy.log)" >&2
  exit 1
}
echo "tidy: clean ($(grep -c '"file"' "$build_dir/compile_commands.json") translation units in the database)"
