#!/bin/sh
# nfbench design: on the reference model it reproduces `nfbench covariance` (the same analysis,
# reported at many times in one run); with 10x the rate random walk it picks a shorter fine time
# or a higher rotation rate (docs/theory.md §3.4: the rotated RRW grows as K²T/ω0²); the written
# plan loads; bad models are refused in one line. Needs NFBENCH (set by CTest).
set -u
. "$(dirname "$0")/lib.sh"
PYTHON=/usr/bin/python3
examples="$(dirname "$0")/../../examples"

"$NFBENCH" design --model "$examples/reference-params.json" --latitude 28.22 --target 0.1 --rates 5,10 \
  --max-fine 600 --step 150 --format csv >"$tmp/grid.csv" 2>"$tmp/err" || fail "design: $(cat "$tmp/err")"
[ "$(sed -n 1p "$tmp/grid.csv")" = "algorithm,rotation_rate_deg_s,fine_s,predicted_sigma_deg,limiting_source,prior_sigma_deg,north_findable" ] \
  || fail "header: $(sed -n 1p "$tmp/grid.csv")"
"$NFBENCH" covariance --params "$examples/reference-params.json" --algorithm all --times 150,300,600 --format json \
  >"$tmp/cov.json" 2>/dev/null || fail "covariance failed"
$PYTHON - "$tmp/grid.csv" "$tmp/cov.json" <<'PY' || fail "design differs from covariance"
import csv, json, sys
grid = {(r["algorithm"], float(r["rotation_rate_deg_s"]), float(r["fine_s"])): float(r["predicted_sigma_deg"])
        for r in csv.DictReader(open(sys.argv[1]))}
cov = json.load(open(sys.argv[2]))
checked = 0
for row in cov:
    a, t = row["algorithm"], row["time_s"]
    # The reference schedule rotates at 10 deg/s; the two-position flip is at 300 s, i.e. T/2 only at 600 s.
    if a == "two-position" and t != 600:
        continue
    rate = 10.0 if a.startswith("continuous") else 0.0
    got = grid[(a, rate, t)]
    assert abs(got - row["true_sigma_deg"]) <= 1e-5 * row["true_sigma_deg"], (a, t, got, row["true_sigma_deg"])
    checked += 1
assert checked == 10, checked
PY

# 10x RRW (8 deg/h/sqrt(h)): for the continuous filter (RRW not observable per turn, §3.4) the
# sigma-minimising fine time shortens or the best rate rises; continuous-ext estimates the drift
# every turn, so only its sigma must grow (its best is at the grid's longest time and highest rate
# in both cases: a finding in docs/design.md, not a design change).
$PYTHON - "$examples/reference-params.json" "$tmp/rrw10.json" <<'PY'
import json, sys
p = json.load(open(sys.argv[1]))
p["gyro"]["rrw_deg_h_rt_h"] *= 10
json.dump(p, open(sys.argv[2], "w"))
PY
for m in reference-params rrw10; do
  model="$examples/reference-params.json"; [ $m = rrw10 ] && model="$tmp/rrw10.json"
  "$NFBENCH" design --model "$model" --latitude 28.22 --target 0.2 --format json --rates 5,45 \
    --max-fine 900 --step 60 >"$tmp/$m.out" 2>"$tmp/err" || fail "design $m: $(cat "$tmp/err")"
done
$PYTHON - "$tmp/reference-params.out" "$tmp/rrw10.out" <<'PY' || fail "10x RRW did not move the design"
import json, sys
ref, big = (json.load(open(f)) for f in sys.argv[1:3])
for a in ("continuous", "continuous-ext"):
    r = next(x for x in ref["recommendation"] if x["algorithm"] == a)
    b = next(x for x in big["recommendation"] if x["algorithm"] == a)
    assert b["best_sigma_deg"] > r["best_sigma_deg"], (r, b)
    if a == "continuous":
        assert b["best_fine_s"] < r["best_fine_s"] or b["best_rotation_rate_deg_s"] > r["best_rotation_rate_deg_s"], (r, b)
PY

# The plan loads (design validates it with loadCampaignPlan; `run` refuses a bad one before any trial).
"$NFBENCH" design --model "$examples/reference-params.json" --latitude 45 --target 0.3 --rates 10 --max-fine 600 \
  --step 300 --write-plan "$tmp/plan.json" >/dev/null 2>"$tmp/err" || fail "--write-plan: $(cat "$tmp/err")"
$PYTHON - "$tmp/plan.json" <<'PY' || fail "plan content: $(head -c 300 "$tmp/plan.json")"
import json, sys
p = json.load(open(sys.argv[1]))
assert p["bench"]["latitude_deg"] == 45
assert p["durations"]["fine_s"] in (300, 600)
assert "continuous-ext" in p["algorithms"]
PY

# An allan fit as the model: a resolved ARW is required, units are checked.
printf '{"fit": {"arw": {"value": 0.008, "unit": "deg/h"}}}\n' >"$tmp/badunit.json"
printf '{"fit": {"arw": {"upper_bound": 0.01, "unit": "deg/sqrt(h)", "resolved": false}}}\n' >"$tmp/noarw.json"
printf '{"fit": {"arw": {"value": 0.008, "unit": "deg/sqrt(h)", "resolved": true}, "rrw": {"value": 0.8, "unit": "deg/h/sqrt(h)", "resolved": true}}}\n' >"$tmp/fit.json"
expect_error() {
  word=$1; shift
  if "$NFBENCH" design "$@" >/dev/null 2>"$tmp/err"; then fail "'$*' exited 0"; return; fi
  [ "$(wc -l <"$tmp/err")" -eq 1 ] || fail "'$*': expected one stderr line, got: $(cat "$tmp/err")"
  grep -q -- "$word" "$tmp/err" || fail "'$*': message lacks '$word': $(cat "$tmp/err")"
}
expect_error "badunit.json: fit.arw.unit" --model "$tmp/badunit.json" --latitude 30 --target 0.1
expect_error "noarw.json: fit.arw" --model "$tmp/noarw.json" --latitude 30 --target 0.1
expect_error "--latitude" --model "$tmp/fit.json" --target 0.1
expect_error "--latitude" --model "$tmp/fit.json" --latitude 95 --target 0.1
"$NFBENCH" design --model "$tmp/fit.json" --latitude 30 --target 0.1 --rates 10 --max-fine 300 --step 300 >/dev/null 2>"$tmp/err" \
  || fail "design from an allan fit: $(cat "$tmp/err")"

# An ADIS16405's Allan fit (ARW 2.4 deg/sqrt(h), B 25 deg/h) at 48.1 deg: two such gyros cannot
# beat N/(Omega cos L sqrt(T)) = 47 deg in 300 s, and 60 s of coarse alignment leave no heading
# information (docs/theory.md §8.1), so every output says north cannot be found; the turn-on bias
# an Allan curve cannot show is named as assumed, or taken from --turn-on-bias-deg-h.
printf '{"fit": {"arw": {"value": 2.4, "unit": "deg/sqrt(h)", "resolved": true}, "bias_instability": {"value": 25, "unit": "deg/h", "resolved": true}}, "ieee": {"tau_min_s": 100}}\n' >"$tmp/adis.json"
"$NFBENCH" design --model "$tmp/adis.json" --latitude 48.1 --target 1 --rates 10 --max-fine 300 --step 300 \
  >"$tmp/adis.txt" 2>"$tmp/err" || fail "design adis: $(cat "$tmp/err")"
grep -q "^north cannot be found with this gyro in <= 300 s" "$tmp/adis.txt" || fail "table: $(cat "$tmp/adis.txt")"
[ "$(grep -c "^[a-z-]*: north cannot be found with this gyro in <= 300 s" "$tmp/adis.txt")" -eq 4 ] ||
  fail "table: one sentence per algorithm expected: $(cat "$tmp/adis.txt")"
grep -q "turn-on bias 0.1 deg/h (assumed" "$tmp/adis.txt" || fail "table does not name the assumed turn-on bias"
"$NFBENCH" design --model "$tmp/adis.json" --latitude 48.1 --target 1 --rates 10 --max-fine 300 --step 300 \
  --turn-on-bias-deg-h 50 --format json >"$tmp/adis.out" 2>"$tmp/err" || fail "design adis json: $(cat "$tmp/err")"
$PYTHON - "$tmp/adis.out" <<'PY' || fail "adis json: $(head -c 600 "$tmp/adis.out")"
import json, math, sys
d = json.load(open(sys.argv[1]))
assert d["north_findable"] is False
assert d["turn_on_bias_deg_h"] == 50 and d["turn_on_bias_source"] == "--turn-on-bias-deg-h", d
omega_h = 7.292115e-5 * math.cos(math.radians(48.1))  # WGS-84 Earth rate, horizontal
arw = math.radians(2.4 / 60)  # rad/sqrt(s)
for r in d["recommendation"]:
    assert r["north_findable"] is False and "north cannot be found with this gyro in <= 300 s" in r["reason"], r
    assert r["shortest_fine_s"] is None
for c in d["grid"]:
    assert c["north_findable"] is False
    # no sigma below the information bound: the gyros' (Omega cos L)^2 T / N^2 plus the prior's
    info = omega_h**2 * c["fine_s"] / arw**2 + 1 / math.radians(c["prior_sigma_deg"])**2
    assert c["predicted_sigma_deg"] >= math.degrees(1 / math.sqrt(info)), c
PY
"$NFBENCH" design --model "$tmp/adis.json" --latitude 48.1 --target 1 --turn-on-bias-deg-h -1 >/dev/null 2>"$tmp/err" &&
  fail "--turn-on-bias-deg-h -1 accepted"
grep -q -- "--turn-on-bias-deg-h" "$tmp/err" || fail "refusal does not name the option: $(cat "$tmp/err")"

finish cli_design
