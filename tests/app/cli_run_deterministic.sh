#!/bin/sh
# The same plan and seed give the same campaign, bit for bit, at --speed max: the simulated world
# runs in lockstep with the trial (docs/bench.md "Determinism"), so thread timing cannot move a
# command or a status read in IMU time. The demo campaign is run three times (the third with the
# recording of the raw samples and the bus log switched on, which changes the reader's timing but
# must not change a bit of the result) and every trial's stored heading error, reported sigma,
# final heading, convergence time and sample count are compared as exact text (%.17g).
set -u
. "$(dirname "$0")/lib.sh"
plan="$(dirname "$0")/../../examples/demo-campaign.json"
py=/usr/bin/python3

for run in 1 2 3; do
  extra=""
  [ "$run" -eq 3 ] && extra="--bus-log"
  # shellcheck disable=SC2086
  "$NFBENCH" run --campaign "$plan" --sim --db "$tmp/run$run.db" --quiet $extra >"$tmp/out$run" 2>"$tmp/err$run" ||
    fail "run $run exited $?: $(cat "$tmp/err$run")"
  $py - "$tmp/run$run.db" >"$tmp/trials$run.txt" 2>"$tmp/pyerr" <<'PY' || fail "reading run $run: $(cat "$tmp/pyerr")"
import sqlite3, sys
db = sqlite3.connect(sys.argv[1])
rows = db.execute(
    "SELECT trial_index, algorithm, status, heading_error_deg, heading_sigma_deg, final_heading_deg,"
    " converge_time_s, samples FROM trials WHERE derived_from_trial_id IS NULL ORDER BY trial_index").fetchall()
assert len(rows) == 8, rows
for r in rows:
    print(" ".join(x if isinstance(x, str) else "null" if x is None else "%.17g" % x for x in r))
PY
done
cmp -s "$tmp/trials1.txt" "$tmp/trials2.txt" || fail "runs 1 and 2 differ: $(diff "$tmp/trials1.txt" "$tmp/trials2.txt" | head -5)"
cmp -s "$tmp/trials1.txt" "$tmp/trials3.txt" || fail "runs 1 and 3 differ: $(diff "$tmp/trials1.txt" "$tmp/trials3.txt" | head -5)"
[ "$(grep -c ' finished ' "$tmp/trials1.txt")" -eq 8 ] || fail "8 finished trials expected: $(cat "$tmp/trials1.txt")"
finish cli_run_deterministic
