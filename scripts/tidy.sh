#!/bin/sh
# clang-tidy (.clang-tidy: every finding is an error) over the project's own translation units in
# compile_commands.json of a configured and built tree (./build or $1; the GUI's moc files must
# exist): every source under app/ ui/ estimation/ input/ hal/ database/ bench/ tests/ benchmarks/,
# app/'s unity-built sources one by one with their batch's flags (scripts/tidy_units.py), generated
# moc and autogen files left out. Exits non-zero on any finding; .ci/run fails on a finding in the
# units a change touches, and reports the full pass (every unit) as advisory.
#
#   NF_TIDY_BASE=REV  only the units whose source, or a header they include (ninja's record of the
#                     last build), differs from the merge base of REV and HEAD, uncommitted changes
#                     included; a change to .clang-tidy or to this script means every unit
#   NF_TIDY_TOUCHED_ONLY=1  with NF_TIDY_BASE: the touched units even when the tidy setup changed
#                     (CI's fatal step; its full pass, advisory, covers the rest)
#   NF_TIDY_JOBS=N    clang-tidy processes at a time (default: the number of cores)
#
# A full run is about 30 CPU-minutes (docs/contributing.md §7); one unit takes 1 to 70 s.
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
units_dir=$build_dir/tidy
mkdir -p "$units_dir"
scope="every unit"
if [ -n "${NF_TIDY_BASE:-}" ]; then
  if ! base=$(git merge-base "$NF_TIDY_BASE" HEAD 2>/dev/null); then
    echo "tidy: NF_TIDY_BASE=$NF_TIDY_BASE: no merge base with HEAD (not a revision, or a shallow clone)" >&2
    exit 1
  fi
  changed=$( (git diff --name-only "$base" && git ls-files --others --exclude-standard) | sort -u)
  if [ "${NF_TIDY_TOUCHED_ONLY:-0}" != 1 ] &&
    printf '%s\n' "$changed" | grep -qxE '\.clang-tidy|scripts/tidy\.sh|scripts/tidy_units\.py'; then
    scope="every unit (the tidy setup changed since $(git rev-parse --short "$base"))"
  else
    sources=$(printf '%s\n' "$changed" | grep -E '\.(h|hpp|cpp|cxx|cc)$' || true)
    if [ -z "$sources" ]; then
      echo "tidy: no C++ source changed since $(git rev-parse --short "$base")"
      exit 0
    fi
    # Word splitting is wanted: one argument per path (the tree has no spaces in names).
    # shellcheck disable=SC2086
    python3 scripts/tidy_units.py "$root" "$build_dir" "$units_dir" $sources >"$units_dir/units.txt"
    scope="the units touched since $(git rev-parse --short "$base")"
  fi
fi
if [ "$scope" = "${scope#the units}" ]; then
  python3 scripts/tidy_units.py "$root" "$build_dir" "$units_dir" >"$units_dir/units.txt"
fi
count=$(grep -c . "$units_dir/units.txt" || true)
if [ "$count" -eq 0 ]; then
  echo "tidy: no translation unit includes what changed"
  exit 0
fi
echo "tidy: $count translation units, $scope"
t0=$(date +%s)
rc=0
"$runner" -clang-tidy-binary "$tidy" -p "$units_dir" -quiet -j "${NF_TIDY_JOBS:-$(nproc)}" >"$build_dir/tidy.log" 2>&1 || rc=$?
echo "tidy: $(($(date +%s) - t0)) s wall; CPU time of this shell and of its children (user, system):"
times
if [ "$rc" -ne 0 ]; then
  # run-clang-tidy-14 always asks for colour; the summary is plain text.
  esc=$(printf '\033')
  sed "s/$esc\[[0-9;]*m//g" "$build_dir/tidy.log" | grep -E "^/.*: (warning|error): " | sed "s|^$root/||" | sort -u >&2 || true
  echo "tidy: findings above (full log: $build_dir/tidy.log)" >&2
  exit 1
fi
echo "tidy: clean"
