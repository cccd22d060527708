#!/bin/sh
# nfbench allan: CSV contract (tau_s,adev,adev_lo,adev_hi,n), the white-rate law σ(τ) = N/√τ on
# generated data, the fit's ARW, text and binary input, and the one-line refusals.
# Needs NFBENCH (set by CTest).
set -u
. "$(dirname "$0")/lib.sh"
PYTHON=/usr/bin/python3

# 40 000 white-rate samples at 10 Hz, σ = 3 deg/h per sample: N = 3/√10 deg/h·√s, so
# σ(1 s) = 0.9487 deg/h and N = 0.9487/60 deg/√h = 0.015811 deg/√h. Fixed seed.
$PYTHON - "$tmp" <<'PY'
import random, struct, sys
random.seed(1234)
d = sys.argv[1]
v = [random.gauss(0.0, 3.0) for _ in range(40000)]
with open(d + "/white.csv", "w") as f:
    f.write("# white rate noise, deg/h\ntime_s,rate_deg_h\n")
    for i, x in enumerate(v):
        f.write("%.3f,%.17g\n" % (i / 10.0, x))
with open(d + "/white.bin", "wb") as f:
    f.write(struct.pack("<%dd" % len(v), *v))
with open(d + "/nan.csv", "w") as f:
    f.write("1\n2\nnan\n4\n")
with open(d + "/short.csv", "w") as f:
    f.write("\n".join(str(x) for x in v[:10]) + "\n")
PY

"$NFBENCH" allan --input "$tmp/white.csv" --column 2 --rate 10 --taus octave >"$tmp/out.csv" 2>"$tmp/err" \
  || fail "allan exited non-zero: $(cat "$tmp/err")"
case $(sed -n 1p "$tmp/out.csv") in
  tau_s,adev,adev_lo,adev_hi,n,edf,noise,unit) ;;
  *) fail "header: $(sed -n 1p "$tmp/out.csv")" ;;
esac
# τ = 0.8 s (m = 8): expected 0.9487/sqrt(0.8) = 1.0607; 1σ of the estimate ≈ 0.4 %, check 3 %.
awk -F, 'NR > 1 && $1 == 0.8 { found = 1; e = 1.0607; d = $2 - e; if (d < 0) d = -d; if (d > 0.03 * e) exit 1;
         if (!($3 < $2 && $2 < $4)) exit 1 } END { exit !found }' "$tmp/out.csv" \
  || fail "adev at 0.8 s off the white-rate law: $(grep '^0.8,' "$tmp/out.csv")"

"$NFBENCH" allan --input "$tmp/white.bin" --binary --units deg/h --rate 10 --taus octave >"$tmp/bin.csv" 2>/dev/null || fail "--binary failed"
cmp -s "$tmp/out.csv" "$tmp/bin.csv" || fail "text and binary input give different curves"

# The unit came from the header rate_deg_h and is named on every row; values keep 17 digits.
awk -F, 'NR == 2 { if ($8 != "deg/h") exit 1; d = $2; gsub(/[-.]/, "", d); sub(/e.*/, "", d); sub(/^0+/, "", d);
         if (length(d) < 15) exit 1 }' "$tmp/out.csv" || fail "unit column or precision: $(sed -n 2p "$tmp/out.csv")"

"$NFBENCH" allan --input "$tmp/white.csv" --column 2 --rate 10 --taus 1,10,100 >"$tmp/list.csv" 2>/dev/null || fail "--taus list failed"
[ "$(cut -d, -f1 "$tmp/list.csv" | tail -n +2 | tr '\n' ' ')" = "1 10 100 " ] || fail "--taus 1,10,100 gave: $(cut -d, -f1 "$tmp/list.csv" | tr '\n' ' ')"

# The fit's ARW (deg/√h) must be within 3 % of 0.015811 and its interval must contain it.
"$NFBENCH" allan --input "$tmp/white.csv" --column 2 --rate 10 --fit --format json >"$tmp/fit.json" 2>"$tmp/err" \
  || fail "--fit failed: $(cat "$tmp/err")"
$PYTHON - "$tmp/fit.json" <<'PY' || fail "fit json: $(head -c 400 "$tmp/fit.json")"
import json, sys
d = json.load(open(sys.argv[1]))
n = d["fit"]["arw"]
assert abs(n["value"] - 0.015811) < 0.03 * 0.015811, n
assert n["lo"] <= 0.015811 <= n["hi"], n
assert d["fit"]["arw"]["unit"] == "deg/sqrt(h)"
assert len(d["curve"]) > 10
assert d["units"] == "deg/h"
# White rate noise only: ARW resolved, the others not (an upper bound, no value), no misfit.
for t in ("bias_instability", "rrw", "rate_ramp", "quantization"):
    assert d["fit"][t]["resolved"] is False and "value" not in d["fit"][t], (t, d["fit"][t])
assert d["fit_misfit"] is False and d["fit_reduced_chi_square"] > 0, d["fit_reduced_chi_square"]
lo, hi = d["fit_tau_range_s"]
assert lo == d["curve"][0]["tau_s"] and hi < d["curve"][-1]["tau_s"], (lo, hi)
assert d["spikes"]["count"] == 0
PY

# 30 spikes of 100 sigma: counted and warned without --despike, replaced and recorded with it.
$PYTHON - "$tmp" <<'PY'
import random, sys
random.seed(99)
d = sys.argv[1]
v = [random.gauss(0.0, 3.0) for _ in range(40000)]
for i in random.sample(range(40000), 30):
    v[i] += 300.0 * random.choice((-1, 1))
with open(d + "/spiky.csv", "w") as f:
    f.write("rate_deg_s\n" + "\n".join("%.17g" % x for x in v) + "\n")
with open(d + "/nounit.csv", "w") as f:
    f.write("\n".join("%.17g" % x for x in v[:1000]) + "\n")
PY
"$NFBENCH" allan --input "$tmp/spiky.csv" --rate 10 --fit >"$tmp/spiky.out" 2>"$tmp/err" || fail "spiky: $(cat "$tmp/err")"
grep -q "30 samples beyond 10 robust sigma" "$tmp/err" || fail "no spike warning: $(cat "$tmp/err")"
grep -q "^spikes,30,,,.*,deg/s,counted$" "$tmp/spiky.out" || fail "spike row: $(grep '^spikes' "$tmp/spiky.out")"
"$NFBENCH" allan --input "$tmp/spiky.csv" --rate 10 --fit --despike 8 >"$tmp/despiked.out" 2>"$tmp/err" || fail "--despike: $(cat "$tmp/err")"
grep -q "^spikes,30,,,.*,deg/s,replaced$" "$tmp/despiked.out" || fail "despike row: $(grep '^spikes' "$tmp/despiked.out")"
grep -q "^reduced_chi_square," "$tmp/despiked.out" || fail "no reduced_chi_square row"

# An nfbench IMU file read directly: angle increments of the x gyro, 3 h at 10 Hz, Table 1R errors.
# ARW is estimated to ≈ 0.3 % from 1e5 samples, so the fit must land within 3 % of 0.008 deg/√h.
"$NFBENCH" simulate-imu --duration 10800 --rate 10 --seed 5 --out "$tmp/imu.csv" 2>/dev/null || fail "simulate-imu failed"
"$NFBENCH" allan --input "$tmp/imu.csv" --column 2 --increments --units rad/s --rate 10 --taus octave --fit \
  --markov-tau 60 >"$tmp/imu_fit.csv" 2>"$tmp/err" || fail "allan on an IMU file: $(cat "$tmp/err")"
awk -F, '$1 == "arw" { found = 1; d = $2 - 0.008; if (d < 0) d = -d; if (d > 0.03 * 0.008 || $5 != "deg/sqrt(h)") exit 1 }
         END { exit !found }' "$tmp/imu_fit.csv" || fail "ARW from the IMU file: $(grep '^arw' "$tmp/imu_fit.csv")"

expect_error() {
  word=$1; shift
  if "$NFBENCH" allan "$@" >/dev/null 2>"$tmp/err"; then fail "'$*' exited 0"; return; fi
  [ "$(wc -l <"$tmp/err")" -eq 1 ] || fail "'$*': expected one stderr line, got: $(cat "$tmp/err")"
  grep -q -- "$word" "$tmp/err" || fail "'$*': message lacks '$word': $(cat "$tmp/err")"
}
expect_error "nan.csv:3" --input "$tmp/nan.csv" --rate 10
expect_error "at least 18" --input "$tmp/short.csv" --rate 10
expect_error "--taus" --input "$tmp/white.csv" --column 2 --rate 10 --taus 1,x
expect_error "--units" --input "$tmp/white.csv" --column 2 --rate 10 --fit --units mph
expect_error "--rate" --input "$tmp/white.csv" --column 2 --rate 0
expect_error "not a multiple of 8" --input "$tmp/nan.csv" --binary --rate 10
expect_error "nounit.csv: no rate unit" --input "$tmp/nounit.csv" --rate 10
expect_error "white.bin: no rate unit" --input "$tmp/white.bin" --binary --rate 10

finish cli_allan
