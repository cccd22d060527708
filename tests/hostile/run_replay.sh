#!/bin/sh
# Regression: a candump log replayed through `run` as the IMU, against a Modbus turntable
# (nfbench sim-turntable). Every trial replays the log from its start, so the same log gives the
# same result in every trial (it gave one finished trial with a 77.9 deg error and three "IMU
# stream ended"); the end of the log is the end of the data, said once: the campaign is paused
# (exit 5) at once, not suspended for 600 s and then aborted. An empty log likewise.
set -u
. "$(dirname "$0")/lib_devices.sh"

# A log to replay: the bus traffic of one simulated fixed trial at azimuth 0, 20 s longer than the
# replaying trials need.
plan "$tmp/rec.json" '{"azimuths_deg": [0.0], "algorithms": ["fixed"], "durations": {"fine_s": 60.0}}'
"$NFBENCH" run --campaign "$tmp/rec.json" --db "$tmp/rec.db" --quiet --bus-log >"$tmp/out" 2>"$tmp/err" ||
  fail "recording: exit $?: $(cat "$tmp/err")"
$py -c "
import sqlite3, sys
c = sqlite3.connect(sys.argv[1])
open(sys.argv[2], 'wb').write(c.execute('select data from trial_bus_logs').fetchone()[0])
" "$tmp/rec.db" "$tmp/full.log" || fail "no bus log recorded"
lines=$(wc -l <"$tmp/full.log")
head -n $((lines * 2 / 5)) "$tmp/full.log" >"$tmp/short.log"
: >"$tmp/empty.log"

"$NFBENCH" sim-turntable --listen 127.0.0.1:0 --speed 50 >"$tmp/table.out" 2>"$tmp/table.err" &
table=$!
trap 'kill "$table" 2>/dev/null; rm -rf "$tmp"' EXIT INT TERM
wait_for "$tmp/table.out" "listening on" 20 || fail "sim-turntable: $(cat "$tmp/table.err")"
url="tcp://$(sed -n 's/^listening on //p' "$tmp/table.out")"
# At the trials' azimuth before they start: a replay's phases then come from the log alone.
# The jog holds the table's lock in the database of the runs that follow while it moves, then lets go.
"$NFBENCH" turntable --connect "$url" --db "$tmp/full.db" move 0 --wait >/dev/null 2>"$tmp/err" || fail "move 0: $(cat "$tmp/err")"

replay_plan() {
  plan "$1" "{\"devices\": {\"turntable\": {\"kind\": \"modbus\", \"url\": \"$url\"},
    \"imu\": {\"kind\": \"candump\", \"file\": \"$2\"}},
    \"bench\": {\"reference\": \"surveyed\", \"surveyed_heading_deg\": 30.0},
    \"azimuths_deg\": [0.0], \"repeats\": 3, \"algorithms\": [\"fixed\"], \"max_attempts\": 1}"
}

# The whole log, three times: three finished trials with the same answer.
replay_plan "$tmp/full.json" "$tmp/full.log"
timeout 120 "$NFBENCH" run --campaign "$tmp/full.json" --db "$tmp/full.db" --quiet >"$tmp/out" 2>"$tmp/err"
rc=$?
[ "$rc" = 0 ] || fail "full log: exit $rc: $(cat "$tmp/err")"
grep -q "3 of 3 trials finished" "$tmp/out" || fail "full log: $(cat "$tmp/out")"
$py - "$tmp/full.db" "$tmp/rec.db" >"$tmp/db.txt" 2>&1 <<'PY' || fail "full log: $(cat "$tmp/db.txt")"
import sqlite3, sys
rows = sqlite3.connect(sys.argv[1]).execute(
    "select final_heading_deg, heading_sigma_deg, samples, frames from trials order by trial_index").fetchall()
assert len(rows) == 3 and len(set(rows)) == 1, rows
rec = sqlite3.connect(sys.argv[2]).execute("select final_heading_deg, samples from trials").fetchone()
# The recorded samples, aligned over a shorter fine time: near the recorded answer, nowhere near
# the 77.9 deg error a replay gave.
assert abs((rows[0][0] - rec[0] + 180) % 360 - 180) < 1.0, (rows[0], rec)
PY

# A log that ends mid-trial, and an empty one: paused at once, said once.
for kind in short empty; do
  replay_plan "$tmp/$kind.json" "$tmp/$kind.log"
  t0=$(now)
  timeout 120 "$NFBENCH" run --campaign "$tmp/$kind.json" --db "$tmp/$kind.db" --quiet >"$tmp/out" 2>"$tmp/err"
  rc=$?
  took=$(elapsed "$t0" "$(now)")
  echo "$kind log: exit $rc after $took s"
  [ "$rc" = 5 ] || fail "$kind log: exit $rc, expected 5 (paused): $(cat "$tmp/err")"
  one_line "$tmp/err" "$kind log"
  grep -q "paused: trial 1: the replayed log '$tmp/$kind.log' ended: IMU stream ended after" "$tmp/err" ||
    fail "$kind log: $(cat "$tmp/err")"
  lt "$took" 30 || fail "$kind log: took $took s (suspended?)"
  [ "$(q "$tmp/$kind.db" "select status from campaigns")" = paused ] || fail "$kind log: campaign not paused"
  [ "$(q "$tmp/$kind.db" "select group_concat(status) from trials")" = "aborted,planned,planned" ] ||
    fail "$kind log: trials $(q "$tmp/$kind.db" "select group_concat(status) from trials")"
done
grep -q "ended after 0.00 s of samples" "$tmp/err" || fail "empty log: $(cat "$tmp/err")"

finish hostile_run_replay
