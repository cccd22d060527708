#!/bin/sh
# SIGUSR1 pauses `nfbench run` before its next trial (the campaign stored as paused, no trial
# running) and the next SIGUSR1 resumes it: the signal reaches the campaign session's pause.
set -u
. "$(dirname "$0")/lib.sh"
plan="$(dirname "$0")/data/short-campaign.json"  # 8 trials of about 60 s of IMU time
db="$tmp/pause.db"
py=/usr/bin/python3
q() { $py -c "import sqlite3,sys; c=sqlite3.connect(sys.argv[1]); r=c.execute(sys.argv[2]).fetchone(); print(r[0] if r else '')" "$db" "$1" 2>/dev/null; }

# Paced at 30 x wall time, a trial takes about 2 s: the pause lands with trials still to run.
"$NFBENCH" run --campaign "$plan" --db "$db" --quiet --speed 30 >"$tmp/out" 2>"$tmp/err" &
pid=$!
sleep 1
kill -USR1 "$pid"
paused=
for _ in $(seq 1 200); do
  [ "$(q "select status from campaigns")" = paused ] && { paused=1; break; }
  sleep 0.1
done
[ -n "$paused" ] || fail "SIGUSR1 did not pause the campaign: $(q "select status from campaigns")"
held=$(q "select count(*) from trials where status = 'finished'")
sleep 2
[ "$(q "select count(*) from trials where status = 'finished'")" = "$held" ] || fail "trials ran while paused"
[ "$(q "select count(*) from trials where status = 'running'")" = 0 ] || fail "a trial is running while paused"
kill -USR1 "$pid"
wait "$pid"
rc=$?
[ "$rc" -eq 0 ] || fail "the resumed run exited $rc: $(cat "$tmp/err")"
grep -q "8 of 8 trials finished" "$tmp/out" || fail "not completed: $(cat "$tmp/out")"
[ "$(q "select group_concat(message, '|') from (select message from events where kind in ('pause', 'resume') order by id)")" = \
  "paused by the operator|resumed by the operator" ] || fail "events: $(q "select group_concat(kind || ': ' || message, '|') from events")"
finish cli_run_pause
