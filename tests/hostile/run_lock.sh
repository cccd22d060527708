#!/bin/sh
# Regression: a campaign is owned by one process at a time. A second `run --resume` of a
# campaign another live process runs is refused at once with one line naming the owner (exit 6)
# and writes nothing; after the owner is killed (-9) its stale lock is taken over by the next
# --resume, which finishes every trial exactly once; of two --resume started together exactly one
# runs.
set -u
. "$(dirname "$0")/lib_devices.sh"
plan "$tmp/short.json" '{}'
db="$tmp/lock.db"

snapshot() {
  $py - "$db" <<'PY'
import sqlite3, sys
c = sqlite3.connect(sys.argv[1])
print(c.execute("select count(*) from events where message = 'campaign resumed'").fetchone()[0],
      c.execute("select count(*) from campaigns").fetchone()[0],
      c.execute("select group_concat(status || attempts) from trials where trial_index > 0").fetchone()[0])
PY
}

# Owner: paced so it is still in its first trial while the second process tries.
"$NFBENCH" run --campaign "$tmp/short.json" --db "$db" --quiet --speed 5 >"$tmp/a.out" 2>"$tmp/a.err" &
owner=$!
i=0
until [ "$(q "$db" "select count(*) from trials where status = 'running'" 2>/dev/null)" = 1 ]; do
  i=$((i + 1))
  [ "$i" -gt 1200 ] && break
  sleep 0.05
done
before=$(snapshot)
t0=$(now)
"$NFBENCH" run --campaign "$tmp/short.json" --db "$db" --quiet --resume >"$tmp/b.out" 2>"$tmp/b.err"
rc=$?
took=$(elapsed "$t0" "$(now)")
[ "$rc" = 6 ] || fail "second --resume: exit $rc, expected 6: $(cat "$tmp/b.err")"
one_line "$tmp/b.err" "second --resume"
grep -q "campaign 1 is owned by another nfbench process (pid $owner on host '$(hostname)'" "$tmp/b.err" ||
  fail "second --resume: message: $(cat "$tmp/b.err")"
after=$(snapshot)
[ "$before" = "$after" ] || fail "the refused --resume wrote to the database: $before -> $after"
echo "refused in $took s"

# The owner dies holding the lock: the next --resume takes it over and completes the campaign.
kill -9 "$owner"
wait "$owner" 2>/dev/null
[ "$(q "$db" "select pid from locks where resource = 'campaign:1'")" = "$owner" ] || fail "no lock of the dead owner"
"$NFBENCH" run --campaign "$tmp/short.json" --db "$db" --quiet --resume --speed 100 >"$tmp/c.out" 2>"$tmp/c.err" &
c=$!
"$NFBENCH" run --campaign "$tmp/short.json" --db "$db" --quiet --resume --speed 100 >"$tmp/d.out" 2>"$tmp/d.err" &
d=$!
wait "$c"
rc_c=$?
wait "$d"
rc_d=$?
case "$rc_c $rc_d" in
  "0 6" | "6 0") ;;
  *) fail "two --resume at once: exits $rc_c and $rc_d, expected one 0 and one 6: $(cat "$tmp/c.err" "$tmp/d.err")" ;;
esac
cat "$tmp/c.out" "$tmp/d.out" | grep -q "8 of 8 trials finished" || fail "resume: $(cat "$tmp/c.out" "$tmp/d.out")"
cat "$tmp/c.err" "$tmp/d.err" | grep -q "took over the lock of campaign 1 from pid $owner on host '$(hostname)' (no longer running: pid $owner is not running)" ||
  fail "the stale lock's takeover was not said: $(cat "$tmp/c.err" "$tmp/d.err")"
$py - "$db" >"$tmp/db.txt" 2>&1 <<'PY' || fail "$(cat "$tmp/db.txt")"
import sqlite3, sys
db = sqlite3.connect(sys.argv[1])
assert db.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
assert db.execute("select status from campaigns").fetchall() == [("completed",)]
rows = db.execute("select trial_index, status from trials order by trial_index").fetchall()
assert rows == [(i, "finished") for i in range(8)], rows
# Each trial was started by one process at a time: attempts are 1, or 2 for the one the kill cut.
attempts = [a for (a,) in db.execute("select attempts from trials order by trial_index")]
assert sum(a > 1 for a in attempts) <= 1 and max(attempts) <= 2, attempts
assert db.execute("select count(*) from locks").fetchone()[0] == 0, "a lock left behind"
PY

# Regression: the table's lock is the endpoint, not its spelling. While one campaign drives
# the table at tcp://127.0.0.1:PORT (a real server, nfbench sim-turntable; its IMU a FIFO whose
# writer sends nothing, so the trial waits inside a 30 s read timeout), a campaign on any other
# spelling of that table is refused (exit 6) and names the owner.
"$NFBENCH" sim-turntable --listen 127.0.0.1:0 --speed 20 >"$tmp/table.out" 2>"$tmp/table.err" &
table=$!
mkfifo "$tmp/imu.fifo"
sleep 90 >"$tmp/imu.fifo" &
writer=$!
trap 'kill "$table" "$writer" 2>/dev/null; rm -rf "$tmp"' EXIT INT TERM
wait_for "$tmp/table.out" "listening on" 20 || fail "sim-turntable: $(cat "$tmp/table.err")"
port=$(sed -n 's/^listening on 127\.0\.0\.1:\([0-9]*\)$/\1/p' "$tmp/table.out")
: >"$tmp/empty.log"
hw_plan() {  # hw_plan FILE URL IMU_FILE
  plan "$1" "{'devices': {'turntable': {'kind': 'modbus', 'url': '$2'},
    'imu': {'kind': 'candump', 'file': '$3', 'read_timeout_s': 30.0}},
    'bench': {'reference': 'surveyed', 'surveyed_heading_deg': 30.0}, 'azimuths_deg': [0.0], 'algorithms': ['fixed']}"
}
tdb="$tmp/table.db"
hw_plan "$tmp/own.json" "tcp://127.0.0.1:$port" "$tmp/imu.fifo"
"$NFBENCH" run --campaign "$tmp/own.json" --db "$tdb" --quiet >"$tmp/own.out" 2>"$tmp/own.err" &
own=$!
i=0
until [ "$(q "$tdb" "select count(*) from trials where status = 'running'" 2>/dev/null)" = 1 ]; do
  i=$((i + 1))
  [ "$i" -gt 600 ] && break
  sleep 0.05
done
[ "$(q "$tdb" "select count(*) from trials where status = 'running'")" = 1 ] ||
  fail "the owner never ran a trial: $(cat "$tmp/own.err")"
n=0
for url in "tcp://127.0.0.1:$port?unit=1" "tcp://127.0.0.1:$port?unit=2" "tcp://localhost:$port" "tcp://127.1:$port" \
  "tcp://0:$port" "tcp://0.0.0.0:$port" "tcp://::ffff:127.0.0.1:$port"; do
  n=$((n + 1))
  hw_plan "$tmp/other$n.json" "$url" "$tmp/empty.log"
  timeout -s KILL 30 "$NFBENCH" run --campaign "$tmp/other$n.json" --db "$tdb" --quiet >"$tmp/other.out" 2>"$tmp/other.err"
  rc=$?
  [ "$rc" = 6 ] || fail "$url: exit $rc, expected 6 (the table is owned): $(cat "$tmp/other.err")"
  one_line "$tmp/other.err" "$url"
  grep -q "the bench's turntable:tcp:local:$port is owned by another nfbench process (pid $own " "$tmp/other.err" ||
    fail "$url: message: $(cat "$tmp/other.err")"
done
[ "$(q "$tdb" "select count(*) from campaigns")" = 1 ] || fail "a refused campaign was stored"
# The FIFO's writer goes too: a candump source blocks on a FIFO until its writer closes it.
kill -INT "$own"
kill "$writer"
wait "$own"
[ "$(q "$tdb" "select count(*) from locks")" = 0 ] || fail "the owner left a lock behind"

finish hostile_run_lock
