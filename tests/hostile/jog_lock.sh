#!/bin/sh
# A jog takes the turntable lock a campaign takes (docs/bench.md "Ownership"): two processes on one
# table, the simulated turntable server (a real Modbus server) between them.
# - While a campaign drives the table, `nfbench turntable --db` move, rate, home and clear are
#   refused with one line naming the campaign, its pid and host (exit 6), on any spelling of the
#   table's address, and nothing reaches the table; status still reads it.
# - While a jog holds the table (a move it waits for), a campaign on it is refused (exit 6), naming
#   the jog's process; the jog's lock is gone when it ends.
# - A command that moves the table without --db is refused; --no-lock is the explicit way.
set -u
. "$(dirname "$0")/lib_devices.sh"
# Half wall time: the jog's move below lasts seconds.
"$NFBENCH" sim-turntable --listen 127.0.0.1:0 --speed 0.5 >"$tmp/table.out" 2>"$tmp/table.err" &
table=$!
mkfifo "$tmp/imu.fifo"
# The campaign's IMU: a FIFO whose writer sends nothing, so its trial waits on the IMU meanwhile.
sleep 120 >"$tmp/imu.fifo" &
writer=$!
trap 'kill "$table" "$writer" 2>/dev/null; rm -rf "$tmp"' EXIT INT TERM
wait_for "$tmp/table.out" "listening on" 20 || fail "sim-turntable: $(cat "$tmp/table.err")"
port=$(sed -n 's/^listening on 127\.0\.0\.1:\([0-9]*\)$/\1/p' "$tmp/table.out")
url="tcp://127.0.0.1:$port"
hw_plan() { # hw_plan FILE IMU_FILE
  plan "$1" "{'devices': {'turntable': {'kind': 'modbus', 'url': '$url'},
    'imu': {'kind': 'candump', 'file': '$2', 'read_timeout_s': 60.0}},
    'bench': {'reference': 'surveyed', 'surveyed_heading_deg': 30.0}, 'azimuths_deg': [0.0], 'algorithms': ['fixed']}"
}
angle() { "$NFBENCH" turntable --connect "$url" status | sed -n 2p | cut -d, -f1; }
db="$tmp/bench.db"
host=$(hostname)

# 1. A campaign drives the table.
hw_plan "$tmp/own.json" "$tmp/imu.fifo"
"$NFBENCH" run --campaign "$tmp/own.json" --db "$db" --quiet >"$tmp/own.out" 2>"$tmp/own.err" &
own=$!
i=0
until [ "$(q "$db" "select count(*) from trials where status = 'running'" 2>/dev/null)" = 1 ]; do
  i=$((i + 1))
  [ "$i" -gt 600 ] && break
  sleep 0.05
done
[ "$(q "$db" "select count(*) from trials where status = 'running'")" = 1 ] ||
  fail "the campaign never ran a trial: $(cat "$tmp/own.err")"
before=$(angle) || fail "status while a campaign runs: exit $?"
for command in "move 10" "rate 5" "home" "clear"; do
  for spelling in "$url" "tcp://localhost:$port?unit=2"; do
    # shellcheck disable=SC2086
    timeout -s KILL 30 "$NFBENCH" turntable --connect "$spelling" --db "$db" $command >"$tmp/jog.out" 2>"$tmp/jog.err"
    rc=$?
    [ "$rc" = 6 ] || fail "$command on $spelling: exit $rc, expected 6: $(cat "$tmp/jog.err")"
    one_line "$tmp/jog.err" "$command on $spelling"
    grep -qF "is held by another nfbench process (pid $own on host '$host' since " "$tmp/jog.err" ||
      fail "$command: the refusal does not name the campaign's process: $(cat "$tmp/jog.err")"
    grep -qF ", campaign 1; lock 'turntable:tcp:local:$port' in $db): a jog waits for it to end" "$tmp/jog.err" ||
      fail "$command: the refusal does not name the lock: $(cat "$tmp/jog.err")"
  done
done
[ "$(angle)" = "$before" ] || fail "a refused jog moved the table: $before -> $(angle)"
[ "$(q "$db" "select campaign_id from locks where resource = 'turntable:tcp:local:$port'")" = 1 ] ||
  fail "the campaign's table lock does not name the campaign"

# 2. Without --db, a command that moves the table is refused before it connects.
expect_refusal "move moves the table: give the bench's database with --db FILE" "or --no-lock" -- \
  turntable --connect "$url" move 10
[ "$(angle)" = "$before" ] || fail "a jog without --db moved the table"

kill -INT "$own"
kill "$writer"
wait "$own"
[ "$(q "$db" "select count(*) from locks")" = 0 ] || fail "the campaign left a lock behind"

# 3. A jog holds the table: a campaign on it is refused, naming the jog's process.
"$NFBENCH" turntable --connect "$url" --db "$db" move 180 --wait --wait-timeout 60 >"$tmp/move.out" 2>"$tmp/move.err" &
jog=$!
i=0
until [ "$(q "$db" "select pid from locks" 2>/dev/null)" = "$jog" ]; do
  i=$((i + 1))
  [ "$i" -gt 400 ] && break
  sleep 0.02
done
: >"$tmp/empty.log"
hw_plan "$tmp/next.json" "$tmp/empty.log"
timeout -s KILL 30 "$NFBENCH" run --campaign "$tmp/next.json" --db "$db" --quiet >"$tmp/next.out" 2>"$tmp/next.err"
rc=$?
[ "$rc" = 6 ] || fail "a campaign while a jog holds the table: exit $rc, expected 6: $(cat "$tmp/next.err")"
one_line "$tmp/next.err" "campaign during a jog"
grep -qF "the bench's turntable:tcp:local:$port is owned by another nfbench process (pid $jog on host '$host' since " \
  "$tmp/next.err" || fail "the campaign's refusal does not name the jog: $(cat "$tmp/next.err")"
grep -qF ", nfbench): wait for it to end or stop it" "$tmp/next.err" || fail "the jog's program: $(cat "$tmp/next.err")"
[ "$(q "$db" "select count(*) from campaigns")" = 1 ] || fail "the refused campaign was stored"
wait "$jog" || fail "the jog's move: $(cat "$tmp/move.err")"
[ "$(q "$db" "select count(*) from locks")" = 0 ] || fail "the jog left its lock behind"

# 4. --no-lock moves without a database; with --db it is a usage error.
"$NFBENCH" turntable --connect "$url" --no-lock move 0 --wait >/dev/null 2>"$tmp/err" || fail "--no-lock: $(cat "$tmp/err")"
"$NFBENCH" turntable --connect "$url" --no-lock --db "$db" move 0 >/dev/null 2>"$tmp/err"
[ "$?" = 2 ] || fail "--no-lock with --db: $(cat "$tmp/err")"

finish hostile_jog_lock
