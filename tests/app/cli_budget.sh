#!/bin/sh
# nfbench budget: the CLI contract of docs/architecture.md (header, sources, one-line errors) and the
# reference numbers of docs/theory.md Table 2R / §3.4 through the real binary.
# Needs NFBENCH = path to the nfbench executable (set by CTest).
set -u

: "${NFBENCH:?NFBENCH must point to the nfbench binary}"
PYTHON=/usr/bin/python3  # Debian's interpreter, not a pyenv shim (docs/toolchain.md)

tmp=$(mktemp -d) || exit 1
trap 'rm -rf "$tmp"' EXIT INT TERM
failures=0

fail() {
  echo "FAIL: $*" >&2
  failures=$((failures + 1))
}

# value SOURCE COLUMN FILE -> the number in that row (column 2 static, 3 rotating)
value() {
  awk -F, -v src="$1" -v col="$2" '$1 == src { print $col; found = 1 } END { if (!found) exit 1 }' "$3"
}

# near VALUE EXPECTED TOL -> exit 0 if |VALUE - EXPECTED| <= TOL
near() {
  awk -v v="$1" -v e="$2" -v t="$3" 'BEGIN { d = v - e; if (d < 0) d = -d; exit !(v != "" && d <= t) }'
}

expect_near() {  # what source column expected tol file
  got=$(value "$2" "$3" "$6") || { fail "$1: no row '$2'"; return; }
  near "$got" "$4" "$5" || fail "$1: $2 column $3 = $got, expected $4 +- $5"
}

# --- default run: CSV contract and reference numbers ------------------------------------------
if ! "$NFBENCH" budget >"$tmp/out.csv" 2>"$tmp/err"; then
  fail "nfbench budget exited non-zero: $(cat "$tmp/err")"
fi
[ -s "$tmp/err" ] && fail "nfbench budget wrote to stderr: $(cat "$tmp/err")"

header=$(sed -n 1p "$tmp/out.csv")
[ "$header" = "source,static_deg,rotating_deg" ] || fail "header is '$header'"

# The five contract sources first and in order; extras (documented in docs/error-budget.md) after.
sources=$(sed 1d "$tmp/out.csv" | cut -d, -f1 | tr '\n' ' ')
[ "$sources" = "bias arw rrw markov total markov_drive markov_init accel " ] || fail "sources are '$sources'"
awk -F, 'NR > 1 && NF != 3 { exit 1 }' "$tmp/out.csv" || fail "a data row does not have 3 fields"

# Table 2R (static) and §3.4 (rotating), at docs/theory.md's printed precision.
expect_near default total 2 0.945 0.0005 "$tmp/out.csv"
expect_near default total 3 0.089 0.0005 "$tmp/out.csv"
expect_near default bias 2 0.432 0.0005 "$tmp/out.csv"
expect_near default rrw 2 0.815 0.0005 "$tmp/out.csv"
expect_near default rrw 3 0.0191 0.00005 "$tmp/out.csv"
expect_near default markov 3 0.0193 0.00005 "$tmp/out.csv"

# --- the overrides reach the computation ------------------------------------------------------
# RRW static σ ∝ sqrt(T): 0.815° → 0.576° at 300 s; the constant-bias σ does not depend on T.
"$NFBENCH" budget --duration 300 >"$tmp/t300.csv" 2>/dev/null || fail "--duration 300 exited non-zero"
expect_near duration300 rrw 2 0.5764 0.0005 "$tmp/t300.csv"
expect_near duration300 bias 2 0.432 0.0005 "$tmp/t300.csv"
# At the equator the bias term is σ_b/Ω = 0.1/15.04107 rad = 0.3809°.
"$NFBENCH" budget --latitude 0 >"$tmp/eq.csv" 2>/dev/null || fail "--latitude 0 exited non-zero"
expect_near latitude0 bias 2 0.3809 0.0005 "$tmp/eq.csv"
# Rotating RRW ≈ sqrt(2) K/(ω0 sqrt(T) Ω cos L) ∝ 1/ω0: 0.0191° → 0.0096° at 20 deg/s.
"$NFBENCH" budget --rotation-rate 20 >"$tmp/w20.csv" 2>/dev/null || fail "--rotation-rate 20 exited non-zero"
expect_near rate20 rrw 3 0.0096 0.0002 "$tmp/w20.csv"
# A parameter file without RRW removes that line and lowers the total to the RSS of the rest.
printf '{"gyro": {"rrw_deg_h_rt_h": 0}}\n' >"$tmp/norrw.json"
"$NFBENCH" budget --params "$tmp/norrw.json" >"$tmp/norrw.csv" 2>"$tmp/err" ||
  fail "--params exited non-zero: $(cat "$tmp/err")"
expect_near params rrw 2 0 0.0000005 "$tmp/norrw.csv"
expect_near params total 2 0.4772 0.0005 "$tmp/norrw.csv"

# --- JSON -------------------------------------------------------------------------------------
if "$NFBENCH" budget --format json >"$tmp/out.json" 2>"$tmp/err"; then
  "$PYTHON" -c 'import json,sys; json.load(sys.stdin)' <"$tmp/out.json" || fail "--format json is not valid JSON"
  "$PYTHON" -c '
import json, sys
doc = json.load(sys.stdin)
rows = {r["source"]: r for r in doc["sources"]}
assert [r["source"] for r in doc["sources"]][:5] == ["bias", "arw", "rrw", "markov", "total"], rows.keys()
assert abs(rows["total"]["static_deg"] - 0.945) <= 0.0005, rows["total"]
assert abs(rows["total"]["rotating_deg"] - 0.089) <= 0.0005, rows["total"]
assert abs(doc["duration_s"] - 600) < 1e-9 and abs(doc["rotation_rate_deg_s"] - 10) < 1e-9, doc
' <"$tmp/out.json" || fail "--format json content does not match the CSV numbers"
else
  fail "--format json exited non-zero: $(cat "$tmp/err")"
fi

# --- bad values: non-zero exit, nothing on stdout, exactly one stderr line naming the option ---
expect_error() {  # option-name args...
  name=$1
  shift
  if "$NFBENCH" budget "$@" >"$tmp/bad.out" 2>"$tmp/bad.err"; then
    fail "'$*' exited 0"
  fi
  lines=$(wc -l <"$tmp/bad.err")
  [ "$lines" -eq 1 ] || fail "'$*' wrote $lines lines to stderr: $(cat "$tmp/bad.err")"
  grep -q -e "$name" "$tmp/bad.err" || fail "'$*' error does not name $name: $(cat "$tmp/bad.err")"
  [ -s "$tmp/bad.out" ] && fail "'$*' wrote to stdout: $(cat "$tmp/bad.out")"
  return 0
}
expect_error --duration --duration -5
expect_error --duration --duration=0
expect_error --format --format xml
expect_error --latitude --latitude 89
expect_error --latitude --latitude -120
expect_error --rotation-rate --rotation-rate 0
expect_error --rotation-rate --rotation-rate -3

if [ "$failures" -ne 0 ]; then
  echo "cli_budget: $failures check(s) failed" >&2
  exit 1
fi
echo "cli_budget: all checks passed"
