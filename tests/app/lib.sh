# Shared by the CLI test scripts: NFBENCH check, a scratch directory removed on exit, and a
# failure counter. Source it; end the script with `finish NAME`.
: "${NFBENCH:?NFBENCH must point to the nfbench binary}"
tmp=$(mktemp -d) || exit 1
trap 'rm -rf "$tmp"' EXIT INT TERM
failures=0
fail() { echo "FAIL: $*" >&2; failures=$((failures + 1)); }
finish() {
  [ "$failures" -eq 0 ] && echo "$1: all checks passed"
  exit "$failures"
}
