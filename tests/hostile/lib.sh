# Shared by the hostile test scripts. Source it; end the script with `finish NAME`.
# Provides: $NFBENCH, $tmp (scratch directory removed on exit), fail, finish, and
#   expect_refusal WORD... -- nfbench-args...
# which asserts a non-zero exit, exactly one stderr line, no crash (exit < 128), no hang (killed
# after $HOSTILE_TIMEOUT s, default 60), and that the line contains every WORD (the file and the
# field, line or position the operator has to look at); and
#   digest FILE   a checksum, to show a refused command left a database byte for byte as it was.
: "${NFBENCH:?NFBENCH must point to the nfbench binary}"
tmp=$(mktemp -d) || exit 1
trap 'rm -rf "$tmp"' EXIT INT TERM
failures=0
fail() { echo "FAIL: $*" >&2; failures=$((failures + 1)); }
finish() {
  [ "$failures" -eq 0 ] && echo "$1: all checks passed"
  exit "$failures"
}

# expect_refusal WORD... -- ARGS...   (runs under `timeout` so a hang is a failure, not a stuck test)
expect_refusal() {
  words=""
  while [ "$#" -gt 0 ] && [ "$1" != "--" ]; do
    words="$words$1
"
    shift
  done
  [ "$#" -gt 0 ] || { fail "expect_refusal: missing --"; return; }
  shift
  timeout -s KILL "${HOSTILE_TIMEOUT:-60}" "$NFBENCH" "$@" >"$tmp/out" 2>"$tmp/err" </dev/null
  rc=$?
  if [ "$rc" -eq 0 ]; then fail "'$*' exited 0"; return; fi
  if [ "$rc" -eq 137 ]; then fail "'$*' hung (killed after ${HOSTILE_TIMEOUT:-60} s)"; return; fi
  if [ "$rc" -ge 128 ]; then fail "'$*' crashed (exit $rc): $(head -c 300 "$tmp/err")"; return; fi
  lines=$(wc -l <"$tmp/err")
  if [ "$lines" -ne 1 ]; then
    fail "'$*': expected one stderr line, got $lines: $(head -c 300 "$tmp/err")"
    return
  fi
  printf '%s' "$words" | while IFS= read -r w; do
    [ -z "$w" ] && continue
    grep -qF -- "$w" "$tmp/err" || echo "$w" >>"$tmp/missing"
  done
  if [ -s "$tmp/missing" ]; then
    fail "'$*': message lacks '$(tr '\n' ' ' <"$tmp/missing")': $(head -c 300 "$tmp/err")"
    rm -f "$tmp/missing"
  fi
  [ "$(wc -c <"$tmp/err")" -le 400 ] || fail "'$*': message longer than 400 bytes"
}

digest() { sha256sum <"$1" | cut -d' ' -f1; }
