#!/bin/sh
# One whole simulated campaign through each shipped IMU profile (docs/imu-profiles.md): the
# simulated IMU encodes the profile's frames through its DBC, the bench decodes them with the
# profile decoder. Every trial must complete, with its heading error within the plan's limits
# (about 3 and 4 predicted sigma for 40 s of fine alignment) and no sample lost.
set -u
. "$(dirname "$0")/lib.sh"
: "${NF_SOURCE_DIR:?NF_SOURCE_DIR must point to the source tree}"
profiles="$NF_SOURCE_DIR/examples/imu-profiles"
py=/usr/bin/python3

for name in ${NF_PROFILES:-nfbench-native j1939-imu float-imu}; do
  rate=$($py -c 'import json,sys; print(json.load(open(sys.argv[1]))["sample_rate_hz"])' "$profiles/$name.json")
  cat >"$tmp/$name-plan.json" <<PLAN
{
  "name": "profile campaign $name",
  "bench": {"latitude_deg": 28.22, "reference": "truth", "table_heading_deg": 30.0},
  "devices": {
    "turntable": {"kind": "simulated"},
    "imu": {"kind": "simulated", "sample_rate_hz": $rate, "profile": "$profiles/$name.json"},
    "simulation": {"seed": 11, "speed": "max"}
  },
  "azimuths_deg": [0.0, 120.0],
  "repeats": 1,
  "algorithms": ["two-position", "continuous"],
  "durations": {"settle_s": 1.0, "coarse_s": 18.0, "fine_s": 40.0},
  "two_position": {"flip_time_s": 20.0, "flip_duration_s": 9.0},
  "rotation_rate_deg_s": 20.0,
  "limits": {"two-position": {"pass_deg": 2.7, "marginal_deg": 3.5},
             "continuous": {"pass_deg": 1.8, "marginal_deg": 2.4}},
  "max_attempts": 1
}
PLAN
  db="$tmp/$name.db"
  if ! "$NFBENCH" run --campaign "$tmp/$name-plan.json" --db "$db" --speed max >"$tmp/out" 2>"$tmp/err"; then
    fail "$name: run exited: $(cat "$tmp/err")"
    continue
  fi
  grep -q "4 of 4 trials finished" "$tmp/out" || fail "$name: run summary: $(cat "$tmp/out")"
  "$NFBENCH" report --db "$db" --format csv --trials >"$tmp/trials.csv" || fail "$name: report exited $?"
  $py - "$tmp/trials.csv" "$name" "$db" >"$tmp/check" 2>&1 <<'PY' || fail "$name: $(cat "$tmp/check")"
import csv, sqlite3, sys
rows = list(csv.DictReader(open(sys.argv[1])))
assert len(rows) == 4, rows
for r in rows:
    assert r["status"] == "completed", r
    assert r["verdict"] in ("pass", "marginal"), r
    print(sys.argv[2], r["algorithm"], r["azimuth_deg"], "error", r["heading_error_deg"], "deg", r["verdict"])
db = sqlite3.connect(sys.argv[3])
for c in ("dropped", "duplicated", "out_of_order", "crc_errors", "bad_dlc"):
    n = db.execute(f"SELECT SUM({c}) FROM trials").fetchone()[0]
    assert n == 0, f"{c} = {n}"
n = db.execute("SELECT MIN(samples) FROM trials").fetchone()[0]
assert n > 0, n
PY
  cat "$tmp/check"
done
finish cli_run_profiles
