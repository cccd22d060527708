#!/bin/sh
# simulate-imu | align round trip through files: each algorithm finds the simulated heading within
# a few of its reported σ (a single fixed-seed run per algorithm: 4σ, or 4 × the 5-state
# filter's true σ of 0.95°, keeps the false-alarm rate < 1e-4). Needs NFBENCH (set by CTest).
set -u
. "$(dirname "$0")/lib.sh"

for spec in fixed:static:3.8 two-position:two-position:1.2 continuous:continuous:0.4 continuous-ext:continuous:0.4; do
  alg=${spec%%:*}; rest=${spec#*:}; profile=${rest%%:*}; bound=${rest#*:}
  extra=""
  [ "$profile" = two-position ] && extra="--flip-time 444"
  # shellcheck disable=SC2086
  "$NFBENCH" simulate-imu --duration 744 --rate 100 --profile "$profile" --heading 123.4 --seed 7 \
    --out "$tmp/$alg.csv" $extra 2>"$tmp/err" || { fail "simulate-imu $profile: $(cat "$tmp/err")"; continue; }
  "$NFBENCH" align --input "$tmp/$alg.csv" --algorithm "$alg" >"$tmp/$alg.out" 2>"$tmp/err" \
    || { fail "align $alg: $(cat "$tmp/err")"; continue; }
  [ "$(sed -n 1p "$tmp/$alg.out")" = "algorithm,time_s,heading_deg,sigma_deg,error_deg" ] || fail "$alg header"
  row=$(sed -n 2p "$tmp/$alg.out")
  echo "$row"
  echo "$row" | awk -F, -v b="$bound" '{ e = $5; if (e < 0) e = -e; exit !($1 != "" && $2 == 744 && e <= b) }' \
    || fail "$alg: |error| above $bound deg: $row"
done

# --every prints a time series; the algorithm must match the recording's motion.
"$NFBENCH" align --input "$tmp/continuous.csv" --algorithm continuous --every 100 >"$tmp/series.out" 2>/dev/null
[ "$(($(wc -l <"$tmp/series.out") - 1))" -eq 6 ] || fail "--every 100 over 600 s: expected 6 rows, got $(cat "$tmp/series.out")"
if "$NFBENCH" align --input "$tmp/fixed.csv" --algorithm continuous >/dev/null 2>"$tmp/err"; then
  fail "align accepted a static recording for continuous"
fi
grep -q "needs a continuous recording" "$tmp/err" || fail "mismatch message: $(cat "$tmp/err")"

finish cli_simulate_align
