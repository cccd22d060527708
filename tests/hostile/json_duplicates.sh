#!/bin/sh
# Regression: a key given twice in one JSON object was accepted, the last one winning
# ("repeats":1,"repeats":3 ran 24 trials; a second ARW moved the budget from 0.085 to 52.9 deg).
# Every JSON reader now refuses it, naming the key's path and both lines.
set -u
. "$(dirname "$0")/lib.sh"
plan="$NF_SOURCE_DIR/tests/hostile/data/tiny-campaign.json"

sed 's/"repeats": 1,/"repeats": 1,\n  "repeats": 3,/' "$plan" >"$tmp/repeats.json"
line=$(grep -n '"repeats": 3' "$tmp/repeats.json" | cut -d: -f1)
expect_refusal "$tmp/repeats.json:$line:" "duplicate key 'repeats'" "first at line $((line - 1))" -- \
  run --campaign "$tmp/repeats.json" --db "$tmp/run.db"
[ ! -e "$tmp/run.db" ] || fail "run created a database for a plan with a duplicate key"

# Nested: the path names the object the key is in.
sed 's/"fine_s": 20.0}/"fine_s": 20.0, "fine_s": 600.0}/' "$plan" >"$tmp/fine.json"
expect_refusal "$tmp/fine.json:" "duplicate key 'durations.fine_s'" -- run --campaign "$tmp/fine.json" --db "$tmp/run.db"

printf '{\n  "gyro": {\n    "arw_deg_rt_h": 0.005,\n    "arw_deg_rt_h": 5\n  }\n}\n' >"$tmp/arw.json"
expect_refusal "$tmp/arw.json:4:" "duplicate key 'gyro.arw_deg_rt_h'" "first at line 3" -- budget --params "$tmp/arw.json"
expect_refusal "$tmp/arw.json:4:" "duplicate key 'gyro.arw_deg_rt_h'" -- covariance --params "$tmp/arw.json"

# Two whole sections of the same name.
printf '{"gyro": {"arw_deg_rt_h": 0.005},\n "gyro": {"bias_sigma_deg_h": 0.01}}\n' >"$tmp/sections.json"
expect_refusal "$tmp/sections.json:2:" "duplicate key 'gyro'" -- budget --params "$tmp/sections.json"

sed 's/"unit_id": 1,/"unit_id": 1, "unit_id": 2,/' "$NF_SOURCE_DIR/hal/modbus/profiles/default.json" >"$tmp/profile.json"
expect_refusal "$tmp/profile.json:3:" "duplicate key 'unit_id'" -- sim-turntable --profile "$tmp/profile.json"
sed 's/"status": {"address": 4, "type": "uint16"},/&\n    "status": {"address": 40, "type": "uint16"},/' \
  "$NF_SOURCE_DIR/hal/modbus/profiles/default.json" >"$tmp/profile2.json"
expect_refusal "$tmp/profile2.json:" "duplicate key 'input.status'" -- \
  turntable --connect tcp://127.0.0.1:9 --profile "$tmp/profile2.json" status

# The same key in two different objects is not a duplicate.
printf '{"gyro": {"bias_sigma_deg_h": 0.01}, "accel": {"bias_sigma_ug": 10}}\n' >"$tmp/ok.json"
"$NFBENCH" budget --params "$tmp/ok.json" >/dev/null 2>"$tmp/err" || fail "same key in two sections refused: $(cat "$tmp/err")"

finish json_duplicates
