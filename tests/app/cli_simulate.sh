#!/bin/sh
# nfbench simulate-imu: file layout (docs/imu-file-format.md), metadata, row count, determinism,
# stdout output, and one-line refusals of bad options.
set -u
: "${NFBENCH:?set NFBENCH to the nfbench binary}"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
failures=0
fail() { echo "FAIL: $*" >&2; failures=$((failures + 1)); }

header='t_s,dtheta_x_rad,dtheta_y_rad,dtheta_z_rad,dv_x_m_s,dv_y_m_s,dv_z_m_s,table_angle_deg'

# --- a continuous-rotation record -------------------------------------------------------------
if ! "$NFBENCH" simulate-imu --duration 10 --rate 25 --rotation-rate 10 --seed 7 --heading 30 \
     --tilt-pitch 1 --out "$tmp/a.csv" >"$tmp/stdout" 2>"$tmp/stderr"; then
  fail "simulate-imu exited non-zero: $(cat "$tmp/stderr")"
fi
[ -s "$tmp/stdout" ] && fail "stdout not empty with --out FILE"
[ "$(wc -l <"$tmp/stderr")" -eq 1 ] || fail "summary is not one line: $(cat "$tmp/stderr")"

grep -qx '# format=nfbench-imu-1' "$tmp/a.csv" || fail "missing format line"
for kv in rate_hz=25 profile=continuous rotation_rate_deg_s=10 seed=7 true_heading_deg=30 \
          true_pitch_deg=1 true_roll_deg=0 latitude_deg=28.22; do
  grep -qx "# $kv" "$tmp/a.csv" || fail "missing metadata '# $kv'"
done
first_data=$(grep -v '^#' "$tmp/a.csv" | head -n 1)
[ "$first_data" = "$header" ] || fail "header row is '$first_data'"
rows=$(grep -v '^#' "$tmp/a.csv" | tail -n +2 | wc -l)
[ "$rows" -eq 250 ] || fail "expected 250 data rows (10 s x 25 Hz), got $rows"
# Every row: 8 numeric fields; t steps by 1/25 s; the table turns 10 deg/s (100 deg at 10 s).
grep -v '^#' "$tmp/a.csv" | tail -n +2 | awk -F, '
  NF != 8 { print "row " NR ": " NF " fields"; bad = 1 }
  { for (i = 1; i <= 8; i++) if ($i !~ /^-?[0-9.]+(e[-+]?[0-9]+)?$/) { print "row " NR ": field " i " = " $i; bad = 1 } }
  { if (NR > 1 && ($1 - prev < 0.0399999 || $1 - prev > 0.0400001)) { print "row " NR ": t step " $1 - prev; bad = 1 }; prev = $1 }
  END {
    if ($1 < 9.9999999 || $1 > 10.0000001) { print "last t = " $1; bad = 1 }
    if ($8 < 99.999999 || $8 > 100.000001) { print "last table angle = " $8; bad = 1 }
    exit bad
  }' >"$tmp/awk.out" || fail "row check: $(cat "$tmp/awk.out")"

# --- determinism and stdout ---------------------------------------------------------------------
"$NFBENCH" simulate-imu --duration 10 --rate 25 --rotation-rate 10 --seed 7 --heading 30 \
  --tilt-pitch 1 --out "$tmp/b.csv" 2>/dev/null || fail "second run failed"
cmp -s "$tmp/a.csv" "$tmp/b.csv" || fail "same seed gave different files"
"$NFBENCH" simulate-imu --duration 10 --rate 25 --rotation-rate 10 --seed 8 --heading 30 \
  --tilt-pitch 1 --out "$tmp/c.csv" 2>/dev/null || fail "seed 8 run failed"
cmp -s "$tmp/a.csv" "$tmp/c.csv" && fail "different seeds gave identical files"
"$NFBENCH" simulate-imu --duration 10 --rate 25 --rotation-rate 10 --seed 7 --heading 30 \
  --tilt-pitch 1 --out - >"$tmp/d.csv" 2>/dev/null || fail "--out - failed"
cmp -s "$tmp/a.csv" "$tmp/d.csv" || fail "--out - differs from the file output"

# --- default profile: static, table angle 0 throughout -------------------------------------------
"$NFBENCH" simulate-imu --duration 2 --rate 50 --out "$tmp/s.csv" 2>/dev/null || fail "static run failed"
grep -qx '# profile=static' "$tmp/s.csv" || fail "default profile without --rotation-rate is not static"
[ "$(grep -v '^#' "$tmp/s.csv" | tail -n +2 | wc -l)" -eq 100 ] || fail "static: expected 100 rows"
grep -v '^#' "$tmp/s.csv" | tail -n +2 | awk -F, '$8 != 0 { exit 1 }' || fail "static table angle not 0"

# --- two-position: flip metadata ------------------------------------------------------------------
"$NFBENCH" simulate-imu --duration 100 --profile two-position --flip-time 40 --flip-duration 9 \
  --out "$tmp/t.csv" 2>/dev/null || fail "two-position run failed"
grep -qx '# flip_time_s=40' "$tmp/t.csv" && grep -qx '# flip_duration_s=9' "$tmp/t.csv" ||
  fail "two-position flip metadata missing"
grep -v '^#' "$tmp/t.csv" | tail -n 1 | awk -F, '$8 < 179.999999 || $8 > 180.000001 { exit 1 }' ||
  fail "two-position does not end at 180 deg"

# --- refusals: non-zero exit, one line on stderr naming the option, no output file ----------------
refuse() {
  option=$1
  shift
  rm -f "$tmp/bad.csv"
  if "$NFBENCH" simulate-imu "$@" --out "$tmp/bad.csv" >"$tmp/out" 2>"$tmp/err"; then
    fail "accepted: $*"
    return
  fi
  [ "$(wc -l <"$tmp/err")" -eq 1 ] || fail "error for '$*' is not one line: $(cat "$tmp/err")"
  grep -q -- "$option" "$tmp/err" || fail "error for '$*' does not name $option: $(cat "$tmp/err")"
  [ -e "$tmp/bad.csv" ] && fail "output file written despite the error for '$*'"
  [ -s "$tmp/out" ] && fail "stdout not empty for '$*'"
}
refuse --tilt-pitch --tilt-pitch 45
refuse --rate --rate 0
refuse --duration --duration -5
refuse --heading --heading 400
refuse --profile --profile spinning
refuse --rotation-rate --rotation-rate 0
refuse --rotation-rate --profile static --rotation-rate 10
refuse --flip-time --profile two-position --duration 100 --flip-time 95 --flip-duration 10
refuse --latitude --latitude 95
refuse "$tmp/missing.json" --params "$tmp/missing.json"

[ "$failures" -eq 0 ] || { echo "$failures failure(s)" >&2; exit 1; }
echo "cli_simulate: ok"
