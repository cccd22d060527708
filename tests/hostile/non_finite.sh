#!/bin/sh
# Regression (and the "kalmanGain: ..." and "fitNoiseTerms: ..." messages once printed): a result
# that is not a finite number is an error naming the input that made it so, never a NaN printed
# with exit 0 (allan on a file holding one value of 1e308 printed -nan), nor a library's message.
set -u
. "$(dirname "$0")/lib.sh"

python3 - "$tmp" <<'PY'
import random, struct, sys
d = sys.argv[1]
random.seed(7)
v = [random.gauss(0.0, 1.0) for _ in range(200)]
v[100] = 1e308
open(d + "/one-huge.txt", "w").write("\n".join(repr(x) for x in v) + "\n")
open(d + "/one-huge.bin", "wb").write(struct.pack("<%dd" % len(v), *v))
open(d + "/constant.txt", "w").write("5\n" * 200)
PY
expect_refusal "$tmp/one-huge.txt" "Allan deviation at tau = 0.01 s is not finite" -- allan --input "$tmp/one-huge.txt" --units deg/h --rate 100
expect_refusal "$tmp/one-huge.bin" "is not finite" -- allan --input "$tmp/one-huge.bin" --units deg/h --rate 100 --binary
expect_refusal "$tmp/one-huge.txt" "is not finite" -- allan --input "$tmp/one-huge.txt" --units deg/h --rate 100 --format json
expect_refusal "$tmp/one-huge.txt" "is not finite" -- allan --input "$tmp/one-huge.txt" --units deg/h --rate 100 --fit
# Without --fit constant data have an Allan deviation of 0, which is a result; --fit has nothing to fit.
"$NFBENCH" allan --input "$tmp/constant.txt" --units deg/h --rate 100 >/dev/null 2>"$tmp/err" || fail "allan on constant data: $(cat "$tmp/err")"
expect_refusal "$tmp/constant.txt" "--fit" "constant" -- allan --input "$tmp/constant.txt" --units deg/h --rate 100 --fit

# A noise model with no velocity noise left: the filters' innovation covariance is not positive
# definite. covariance said "kalmanGain: ...", align printed sigma -nan with exit 0.
cat >"$tmp/no-noise.json" <<'JSON'
{"gyro": {"arw_deg_rt_h": 0, "bias_sigma_deg_h": 0, "rrw_deg_h_rt_h": 0, "markov_sigma_deg_h": 0},
 "accel": {"vrw_ug_rt_hz": 0, "bias_sigma_ug": 0},
 "filter": {"velocity_meas_sigma_m_s": 1e-300, "init_velocity_sigma_m_s": 1e-300}}
JSON
expect_refusal "$tmp/no-noise.json" "filter.velocity_meas_sigma_m_s = 1e-300" "accel.vrw_ug_rt_hz = 0" -- \
  covariance --params "$tmp/no-noise.json"
"$NFBENCH" simulate-imu --profile static --rate 25 --duration 160 --out "$tmp/static.csv" 2>/dev/null ||
  fail "simulate-imu failed"
expect_refusal "$tmp/static.csv" "at t_s = " "filter.velocity_meas_sigma_m_s = 1e-300" "$tmp/no-noise.json" -- \
  align --input "$tmp/static.csv" --algorithm fixed --params "$tmp/no-noise.json"

finish non_finite
