#!/bin/sh
# nfbench align --lever-arm-m / --misalignment-deg: a recording with the IMU off the table axis,
# aligned with and without its known mounting, against the same seed recorded without one (every
# random draw shared, so the pair differs only by the mounting: docs/theory.md §6.6).
# Needs NFBENCH and NF_SOURCE_DIR (set by CTest).
set -u
. "$(dirname "$0")/lib.sh"
: "${NF_SOURCE_DIR:?NF_SOURCE_DIR must point to the source tree}"
py=/usr/bin/python3

# The lever-arm campaign's mounting (its simulated truth equals what the lab knows), as X,Y,Z.
plan="$NF_SOURCE_DIR/examples/lever-arm-campaign.json"
vec() {
  $py -c 'import functools, json, sys
v = functools.reduce(lambda d, k: d[k], sys.argv[2:], json.load(open(sys.argv[1])))
print(",".join(repr(x) for x in v))' "$plan" "$@"
}
lever=$(vec mounting lever_arm_m)
misal=$(vec mounting misalignment_deg)
[ "$lever" = "0.1,0.0,0.03" ] || fail "campaign lever arm read as '$lever'"
[ "$lever,$misal" = "$(vec devices simulation lever_arm_m),$(vec devices simulation misalignment_deg)" ] ||
  fail "the campaign's simulated mounting is not its known one"

# error_deg of the last row of `nfbench align ARGS`
err() { "$NFBENCH" align "$@" 2>"$tmp/err" | tail -1 | cut -d, -f5; }
sim() { "$NFBENCH" simulate-imu --duration 744 --rate 100 --heading 123.4 --seed 7 "$@" 2>"$tmp/err" || fail "simulate-imu $*: $(cat "$tmp/err")"; }

# Two-position: the flip's velocity kicks and its centripetal force reach the zero-velocity
# updates uncompensated (docs/estimation.md "Lever arm": 1.33 deg RMS at 0.1 m against 0.28 deg).
sim --profile two-position --flip-time 444 --out "$tmp/plain.csv"
sim --profile two-position --flip-time 444 --lever-arm-m "$lever" --misalignment-deg "$misal" --out "$tmp/lever.csv"
plain=$(err --input "$tmp/plain.csv" --algorithm two-position)
bare=$(err --input "$tmp/lever.csv" --algorithm two-position)
known=$(err --input "$tmp/lever.csv" --algorithm two-position --lever-arm-m "$lever" --misalignment-deg "$misal")
echo "two-position error: no lever arm $plain, lever arm unknown $bare, known $known [deg]"
# Compensated, the error is the no-lever-arm run's: what is left is the encoder-rate approximation
# at the flip's edges (docs/theory.md §6.6), measured 3e-6 deg; 0.01 deg is 1/30 of sigma (0.29).
# Uncompensated it is off by about a degree (0.97 measured), so 0.5 deg cannot pass by chance.
awk -v p="$plain" -v b="$bare" -v k="$known" 'function abs(x) { return x < 0 ? -x : x }
  BEGIN { exit !(p != "" && b != "" && k != "" && abs(k - p) < 0.01 && abs(b - p) > 0.5 && abs(k) < abs(b)) }' ||
  fail "two-position with the known lever arm: $known, without: $bare, none in the data: $plain"

# Continuous-ext, the IMU turned 2 deg about the table axis: without the known misalignment the
# table zero's heading errs by exactly its yaw (docs/theory.md §6.6), with it the error is that
# of the aligned IMU's run within 0.02 deg (a fifth of sigma, 0.09; the body axes differ, so the
# biases project differently: 0.003 deg measured).
sim --profile continuous --out "$tmp/cplain.csv"
sim --profile continuous --misalignment-deg 0,0,2 --out "$tmp/cmis.csv"
plain=$(err --input "$tmp/cplain.csv" --algorithm continuous-ext)
bare=$(err --input "$tmp/cmis.csv" --algorithm continuous-ext)
known=$(err --input "$tmp/cmis.csv" --algorithm continuous-ext --misalignment-deg 0,0,2)
echo "continuous-ext error: aligned IMU $plain, 2 deg yaw unknown $bare, known $known [deg]"
awk -v p="$plain" -v b="$bare" -v k="$known" 'function abs(x) { return x < 0 ? -x : x }
  BEGIN { exit !(p != "" && b != "" && k != "" && abs(k - p) < 0.02 && abs(b - k - 2) < 0.001) }' ||
  fail "continuous-ext with the known misalignment: $known, without: $bare, aligned IMU: $plain"

# Bad values: one line naming the option, exit non-zero, nothing on stdout.
for spec in "--lever-arm-m|0.1,0|--lever-arm-m '0.1,0' must be three numbers X,Y,Z (body frame [m])" \
            "--lever-arm-m|2,0,0|--lever-arm-m x = 2 is out of range [-1, 1]" \
            "--misalignment-deg|0,x,0|--misalignment-deg '0,x,0': 'x' is not a number (rotation vector [deg])" \
            "--misalignment-deg|0,0,-6|--misalignment-deg z = -6 is out of range [-5, 5]"; do
  opt=${spec%%|*}; rest=${spec#*|}; value=${rest%%|*}; want=${rest#*|}
  if "$NFBENCH" align --input "$tmp/cmis.csv" --algorithm continuous-ext "$opt=$value" >"$tmp/out" 2>"$tmp/err"; then
    fail "$opt $value accepted"
  fi
  [ "$(cat "$tmp/err")" = "nfbench align: error: $want" ] || fail "$opt $value: $(cat "$tmp/err")"
  [ ! -s "$tmp/out" ] || fail "$opt $value printed: $(cat "$tmp/out")"
done
if "$NFBENCH" simulate-imu --duration 1 --out "$tmp/x.csv" --lever-arm-m 0,0 2>"$tmp/err"; then fail "simulate-imu took 0,0"; fi
grep -q -- "--lever-arm-m '0,0' must be three numbers" "$tmp/err" || fail "simulate-imu message: $(cat "$tmp/err")"

finish cli_align_mounting
