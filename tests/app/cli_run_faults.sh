#!/bin/sh
# Device faults during a campaign, injected into the simulated devices: a dropped Modbus
# connection fails the trial with its reason and the campaign completes after a retry; a stalled
# IMU suspends the campaign until it talks again; an e-stop pauses the campaign in a safe state
# and --resume finishes it.
set -u
. "$(dirname "$0")/lib.sh"
plan="$(dirname "$0")/data/short-campaign.json"
py=/usr/bin/python3

q() { $py -c "import sqlite3,sys; c=sqlite3.connect(sys.argv[1]); print(c.execute(sys.argv[2]).fetchone()[0])" "$@"; }

# 1. Turntable connection dropped in trial 1, 30 s into it.
"$NFBENCH" run --campaign "$plan" --db "$tmp/drop.db" --quiet --sim-fault turntable-drop:1:30 >"$tmp/out" 2>"$tmp/err" ||
  fail "drop: run exited $?: $(cat "$tmp/err")"
grep -q "8 of 8 trials finished" "$tmp/out" || fail "drop: $(cat "$tmp/out")"
# Which way the drop shows depends on where the poll is when it happens: a read in flight gets the
# reset ("modbus: ... Connection reset by peer"), a later poll finds the socket closed and the
# re-established link fails the trial ("turntable link lost"). Either way the trial fails, naming it.
grep -Eq "trial 2 attempt 1 failed: (turntable link lost|modbus: .*(reset|closed|Connection))" "$tmp/err" ||
  fail "drop: no failure with the reason: $(cat "$tmp/err")"
[ "$(q "$tmp/drop.db" "select attempts from trials where trial_index = 1")" = 2 ] || fail "drop: trial 1 not retried once"

# 2. IMU silent for 3 s of wall time in trial 0: suspended, resumed, completed.
"$NFBENCH" run --campaign "$plan" --db "$tmp/stall.db" --quiet --sim-fault imu-stall:0:20:3 >"$tmp/out" 2>"$tmp/err" ||
  fail "stall: run exited $?: $(cat "$tmp/err")"
grep -q "suspended: IMU silent" "$tmp/err" || fail "stall: not suspended: $(cat "$tmp/err")"
grep -q "resumed after" "$tmp/err" || fail "stall: not resumed: $(cat "$tmp/err")"
grep -q "8 of 8 trials finished" "$tmp/out" || fail "stall: $(cat "$tmp/out")"

# 2b. A drive fault raised by the turntable in trial 3: the trial fails naming the fault, the
#     runner suspends until the devices are healthy, and the retry finishes it.
"$NFBENCH" run --campaign "$plan" --db "$tmp/drive.db" --quiet --sim-fault drive-fault:3:25 >"$tmp/out" 2>"$tmp/err" ||
  fail "drive fault: run exited $?: $(cat "$tmp/err")"
grep -q "trial 4 attempt 1 failed: turntable fault: drive fault" "$tmp/err" || fail "drive fault: $(cat "$tmp/err")"
grep -q "8 of 8 trials finished" "$tmp/out" || fail "drive fault: $(cat "$tmp/out")"

# 3. E-stop in trial 2: the campaign pauses (exit 1, one line saying why), the table is stopped;
#    --resume runs the rest.
if "$NFBENCH" run --campaign "$plan" --db "$tmp/estop.db" --quiet --sim-fault estop:2:25 >"$tmp/out" 2>"$tmp/err"; then
  fail "estop: run exited 0"
fi
grep -q "emergency stop" "$tmp/err" || fail "estop: message: $(cat "$tmp/err")"
[ "$(q "$tmp/estop.db" "select status from campaigns")" = paused ] || fail "estop: campaign not paused"
[ "$(q "$tmp/estop.db" "select status from trials where trial_index = 2")" = aborted ] || fail "estop: trial 2 not aborted"
"$NFBENCH" run --campaign "$plan" --db "$tmp/estop.db" --quiet --resume >"$tmp/out" 2>"$tmp/err" ||
  fail "estop: resume exited $?: $(cat "$tmp/err")"
grep -q "8 of 8 trials finished" "$tmp/out" || fail "estop resume: $(cat "$tmp/out")"
[ "$(q "$tmp/estop.db" "select count(*) from campaigns")" = 1 ] || fail "estop: resume created a new campaign"

finish cli_run_faults
