#!/bin/sh
# Regression: `nfbench run` exits per outcome (docs/bench.md "Exit codes": 0 all
# finished, 3 some failed, 4 aborted, 5 paused, 6 owned elsewhere; 1 refused input, 2 usage), each
# non-zero exit with one line; --sim-fault that could never fire and --campaign-id without
# --resume are refused before anything is written.
set -u
. "$(dirname "$0")/lib_devices.sh"

# 3: every trial fails its tilt gate (1 deg of pitch against a 0.001 deg limit), no retries.
plan "$tmp/tilted.json" '{"bench": {"tilt": {"pitch_deg": 1.0}}, "gates": {"max_tilt_deg": 0.001},
  "azimuths_deg": [0.0], "algorithms": ["fixed", "continuous"], "max_attempts": 1}'
"$NFBENCH" run --campaign "$tmp/tilted.json" --db "$tmp/tilted.db" --quiet >"$tmp/out" 2>"$tmp/err"
rc=$?
[ "$rc" = 3 ] || fail "failed trials: exit $rc, expected 3: $(cat "$tmp/err")"
grep -v "failed: gate tilt failed" "$tmp/err" >"$tmp/last"
one_line "$tmp/last" "failed trials"
grep -q "campaign 1 completed with 2 trial(s) failed after all attempts" "$tmp/last" || fail "failed: $(cat "$tmp/last")"
[ "$(q "$tmp/tilted.db" "select status from campaigns")" = completed ] || fail "failed trials: campaign not completed"

# 5: an e-stop pauses the campaign.
plan "$tmp/short.json" '{}'
"$NFBENCH" run --campaign "$tmp/short.json" --db "$tmp/estop.db" --quiet --sim-fault estop:2:25 >"$tmp/out" 2>"$tmp/err"
rc=$?
[ "$rc" = 5 ] || fail "e-stop: exit $rc, expected 5: $(cat "$tmp/err")"
one_line "$tmp/err" "e-stop"
grep -q "campaign 1 paused: emergency stop" "$tmp/err" || fail "e-stop: $(cat "$tmp/err")"
[ "$(q "$tmp/estop.db" "select status from campaigns")" = paused ] || fail "e-stop: campaign not paused"

# 0: and --resume of it finishes it.
"$NFBENCH" run --campaign "$tmp/short.json" --db "$tmp/estop.db" --quiet --resume --campaign-id 1 >"$tmp/out" 2>"$tmp/err"
rc=$?
[ "$rc" = 0 ] || fail "resume: exit $rc: $(cat "$tmp/err")"

# 1: --resume --campaign-id of a completed campaign, of no campaign, of another plan's campaign.
cp "$tmp/estop.db" "$tmp/estop.before"
for id in 1 7; do
  "$NFBENCH" run --campaign "$tmp/short.json" --db "$tmp/estop.db" --quiet --resume --campaign-id "$id" >"$tmp/out" 2>"$tmp/err"
  rc=$?
  [ "$rc" = 1 ] || fail "--campaign-id $id: exit $rc, expected 1: $(cat "$tmp/err")"
  one_line "$tmp/err" "--campaign-id $id"
done
grep -q "campaign-id 7: the database has no such campaign" "$tmp/err" || fail "--campaign-id 7: $(cat "$tmp/err")"
"$NFBENCH" run --campaign "$tmp/tilted.json" --db "$tmp/estop.db" --quiet --resume --campaign-id 1 >"$tmp/out" 2>"$tmp/err"
[ $? = 1 ] && grep -q "campaign-id 1: the campaign is completed" "$tmp/err" || fail "completed: $(cat "$tmp/err")"
cmp -s "$tmp/estop.db" "$tmp/estop.before" || fail "a refused --campaign-id changed the database"

# 2: --campaign-id without --resume (it was silently ignored, starting a new campaign).
"$NFBENCH" run --campaign "$tmp/short.json" --db "$tmp/estop.db" --quiet --campaign-id 1 >"$tmp/out" 2>"$tmp/err"
rc=$?
[ "$rc" = 2 ] || fail "--campaign-id without --resume: exit $rc, expected 2: $(cat "$tmp/err")"
one_line "$tmp/err" "--campaign-id without --resume"
grep -q -- "--campaign-id requires --resume" "$tmp/err" || fail "--campaign-id: $(cat "$tmp/err")"
[ "$(q "$tmp/estop.db" "select count(*) from campaigns")" = 1 ] || fail "--campaign-id without --resume ran a campaign"

# 1: faults that could never fire: a trial beyond the plan (8 trials), a time beyond any trial,
# real devices.
for spec in estop:8:25 imu-stall:99:5:1 drive-fault:0:100000; do
  "$NFBENCH" run --campaign "$tmp/short.json" --db "$tmp/never.db" --quiet --sim-fault "$spec" >"$tmp/out" 2>"$tmp/err"
  rc=$?
  [ "$rc" = 1 ] || fail "--sim-fault $spec: exit $rc, expected 1: $(cat "$tmp/err")"
  one_line "$tmp/err" "--sim-fault $spec"
  grep -q -- "--sim-fault '$spec'" "$tmp/err" || fail "--sim-fault $spec: $(cat "$tmp/err")"
  [ -e "$tmp/never.db" ] && fail "--sim-fault $spec: the database was created"
done
grep -q "beyond the longest trial" "$tmp/err" || fail "time beyond: $(cat "$tmp/err")"
plan "$tmp/real.json" '{"devices": {"turntable": {"kind": "modbus", "url": "tcp://127.0.0.1:1"},
  "imu": {"kind": "candump", "file": "none.log"}}, "bench": {"reference": "surveyed", "surveyed_heading_deg": 30.0}}'
"$NFBENCH" run --campaign "$tmp/real.json" --db "$tmp/never.db" --quiet --sim-fault estop:0:5 >"$tmp/out" 2>"$tmp/err"
[ $? = 1 ] && grep -q "faults go into simulated devices only" "$tmp/err" || fail "real devices: $(cat "$tmp/err")"

# --help documents the codes.
"$NFBENCH" run --help | grep -q "3 completed, some trials failed" || fail "--help does not give the exit codes"

finish hostile_run_exit_codes
