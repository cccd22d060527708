#!/bin/sh
# Regression: align accepted time gaps silently (1 s of rows removed: 0.76 deg of error, a
# 1000 s jump: -5.6 deg, both exit 0 with sigma unchanged). The time column is now held to the
# file's rate_hz (docs/imu-file-format.md): a gap is an error naming the line, or with --allow-gaps
# is counted and reported on stderr.
set -u
. "$(dirname "$0")/lib.sh"

"$NFBENCH" simulate-imu --profile static --rate 25 --duration 160 --out "$tmp/imu.csv" 2>/dev/null || fail "simulate-imu failed"
header=$(grep -n '^t_s,' "$tmp/imu.csv" | cut -d: -f1)
# Rows 2001..2025 (1 s at 25 Hz) removed: the next row is at file line header + 2001.
awk -v h="$header" 'NR <= h + 2000 || NR > h + 2025' "$tmp/imu.csv" >"$tmp/gap.csv"
expect_refusal "$tmp/gap.csv:$((header + 2001)):" "column t_s" "time gap of 1.04 s after 80" "about 25 rows missing" -- \
  align --input "$tmp/gap.csv" --algorithm fixed

# A 1000 s jump in the time column from row 3001 on.
awk -F, -v OFS=, -v h="$header" 'NR > h + 3000 { $1 = $1 + 1000 } { print }' "$tmp/imu.csv" >"$tmp/jump.csv"
expect_refusal "$tmp/jump.csv:$((header + 3001)):" "time gap of 1000.04 s" -- align --input "$tmp/jump.csv" --algorithm fixed

# Rows closer than half a period: the file's rate_hz does not describe it.
sed "s/^# rate_hz=25$/# rate_hz=10/" "$tmp/imu.csv" >"$tmp/rate.csv"
expect_refusal "$tmp/rate.csv:$((header + 2)):" "shorter than half the sample period" -- align --input "$tmp/rate.csv" --algorithm fixed

# --allow-gaps: accepted, and the gaps are reported in one line on stderr.
"$NFBENCH" align --input "$tmp/gap.csv" --algorithm fixed --allow-gaps >"$tmp/out" 2>"$tmp/err" ||
  fail "--allow-gaps refused: $(cat "$tmp/err")"
[ "$(wc -l <"$tmp/err")" -eq 1 ] || fail "--allow-gaps: expected one stderr line: $(cat "$tmp/err")"
grep -qF "$tmp/gap.csv: 1 time gap (about 25 rows, 1 s missing; first at line $((header + 2001)))" "$tmp/err" ||
  fail "--allow-gaps report: $(cat "$tmp/err")"
grep -q '^fixed,160,' "$tmp/out" || fail "--allow-gaps output: $(cat "$tmp/out")"
# An intact file gives no warning.
"$NFBENCH" align --input "$tmp/imu.csv" --algorithm fixed --allow-gaps >/dev/null 2>"$tmp/err" || fail "intact file refused"
[ ! -s "$tmp/err" ] || fail "intact file warned: $(cat "$tmp/err")"

finish align_gaps
