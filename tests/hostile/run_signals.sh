#!/bin/sh
# Regression: SIGINT acts within a second in every state of the runner — a trial running, the
# IMU silent inside its read timeout, the runner suspended waiting for the devices — exits 4
# (aborted) with one line, leaves the campaign aborted (never "completed" with trials unfinished),
# and --resume then finishes every trial: nothing stored is lost.
# Regression: SIGHUP and SIGTERM do the same as SIGINT mid-trial (the trial aborted, the
# campaign resumable), and a progress pipe closed by its reader (`| head -1`) neither kills the
# run nor stops it: it runs to its end and exits with the campaign's code.
set -u
. "$(dirname "$0")/lib_devices.sh"
bound=1.5  # "within a second", plus the scheduling margin of a loaded 2-core machine

plan "$tmp/short.json" '{}'
plan "$tmp/patient.json" '{"devices": {"imu": {"read_timeout_s": 30.0}}}'

# case NAME PLAN READY ARGS...: start a run, wait until READY (a shell test) holds, SIGINT it.
sigint_case() {
  name=$1 plan_file=$2 ready=$3
  shift 3
  db="$tmp/$name.db"
  "$NFBENCH" run --campaign "$plan_file" --db "$db" --quiet "$@" >"$tmp/$name.out" 2>"$tmp/$name.err" &
  pid=$!
  i=0
  until eval "$ready"; do
    i=$((i + 1))
    if [ "$i" -gt 1200 ]; then
      fail "$name: never reached its state: $(cat "$tmp/$name.err")"
      kill -9 "$pid"
      wait "$pid"
      return
    fi
    sleep 0.05
  done
  t0=$(now)
  kill -"$sig" "$pid"
  wait "$pid"
  rc=$?
  t1=$(now)
  took=$(elapsed "$t0" "$t1")
  echo "$name: SIG$sig to exit in $took s"
  lt "$took" "$bound" || fail "$name: SIGINT took $took s (bound $bound s)"
  [ "$rc" = 4 ] || fail "$name: exit $rc, expected 4 (aborted): $(cat "$tmp/$name.err")"
  grep -Ev '^nfbench run: (suspended|resumed after|trial .* failed)' "$tmp/$name.err" >"$tmp/$name.last"
  one_line "$tmp/$name.last" "$name"
  grep -q "aborted" "$tmp/$name.last" || fail "$name: $(cat "$tmp/$name.last")"
  [ "$(q "$db" "select status from campaigns")" = aborted ] ||
    fail "$name: campaign $(q "$db" "select status from campaigns"), expected aborted"
  [ "$(q "$db" "select count(*) from trials where status = 'finished'")" -lt 8 ] ||
    fail "$name: all trials finished before the signal (the case tests nothing)"
  if [ "$sig" != INT ]; then
    # Mid-trial: that trial is aborted (the table told to stop), none is left "running".
    [ "$(q "$db" "select count(*) from trials where status = 'aborted'")" = 1 ] ||
      fail "$name: trials $(q "$db" "select group_concat(status) from trials"), expected one aborted"
    [ "$(q "$db" "select count(*) from trials where status = 'running'")" = 0 ] || fail "$name: a trial left running"
    # The stored cause names the signal, not the operator: a logout is not someone pressing Abort.
    [ "$(q "$db" "select stop_action from trials where status = 'aborted'")" = "SIG$sig" ] ||
      fail "$name: stored cause $(q "$db" "select stop_device, stop_action, last_error from trials where status = 'aborted'")"
  fi
  "$NFBENCH" run --campaign "$plan_file" --db "$db" --quiet --resume >"$tmp/$name.out" 2>"$tmp/$name.err" ||
    fail "$name: --resume exited $?: $(cat "$tmp/$name.err")"
  grep -q "8 of 8 trials finished" "$tmp/$name.out" || fail "$name: resume: $(cat "$tmp/$name.out")"
  [ "$(q "$db" "select count(*) from campaigns")" = 1 ] || fail "$name: resume made a new campaign"
}

running() { [ "$(q "$db" "select count(*) from trials where status = 'running'" 2>/dev/null)" = 1 ]; }

sig=INT
# 1. A trial running (paced, so it is mid-trial when the signal comes).
sigint_case running "$tmp/short.json" 'running && sleep 0.3' --speed 20

# 1b. The same with SIGHUP (the terminal closed) and SIGTERM: treated as SIGINT.
sig=HUP
sigint_case hangup "$tmp/short.json" 'running && sleep 0.3' --speed 20
sig=TERM
sigint_case term "$tmp/short.json" 'running && sleep 0.3' --speed 20
sig=INT

# 1c. The progress piped into `head -1`: its reader gone after the first line, the run goes on to
#     its end (SIGPIPE ignored, EPIPE stops the printing) and exits 0.
db="$tmp/pipe.db"
("$NFBENCH" run --campaign "$tmp/short.json" --db "$db" 2>&1 >"$tmp/pipe.out"
  echo $? >"$tmp/pipe.rc") | head -1 >"$tmp/pipe.head"
[ "$(cat "$tmp/pipe.rc")" = 0 ] || fail "progress into head -1: exit $(cat "$tmp/pipe.rc"), expected 0"
grep -q "^trial 1 of 8" "$tmp/pipe.head" || fail "progress into head -1: first line $(cat "$tmp/pipe.head")"
grep -q "8 of 8 trials finished" "$tmp/pipe.out" || fail "progress into head -1: $(cat "$tmp/pipe.out")"
[ "$(q "$db" "select status from campaigns")" = completed ] ||
  fail "progress into head -1: campaign $(q "$db" "select status from campaigns")"

# 2. The IMU silent, inside a 30 s read timeout: the trial has not noticed yet.
sigint_case silent "$tmp/patient.json" 'running && sleep 1' --sim-fault imu-stall:0:5:120

# 3. The IMU stalled for 120 s: the trial fails on its 1 s read timeout and the stalled devices are
#    torn down (that teardown waited for the stall to end, holding off the signal).
sigint_case stalled "$tmp/short.json" 'grep -q "trial 1 attempt 1 failed: IMU silent" "$tmp/stalled.err"' \
  --sim-fault imu-stall:0:5:120

# 4. Suspended on a latched turntable fault: real devices (nfbench sim-turntable over Modbus, a
#    replayed candump log as the IMU); the runner asks them to recover every 0.5 s.
plan "$tmp/rec.json" '{"azimuths_deg": [0.0], "algorithms": ["fixed"], "durations": {"fine_s": 60.0}}'
"$NFBENCH" run --campaign "$tmp/rec.json" --db "$tmp/rec.db" --quiet --bus-log >/dev/null 2>"$tmp/rec.err" ||
  fail "recording a bus log: $(cat "$tmp/rec.err")"
$py -c "
import sqlite3, sys
open(sys.argv[2], 'wb').write(sqlite3.connect(sys.argv[1]).execute('select data from trial_bus_logs').fetchone()[0])
" "$tmp/rec.db" "$tmp/rec.log" || fail "no bus log"
"$NFBENCH" sim-turntable --listen 127.0.0.1:0 --speed 20 >"$tmp/table.out" 2>"$tmp/table.err" &
table=$!
trap 'kill "$table" 2>/dev/null; rm -rf "$tmp"' EXIT INT TERM
wait_for "$tmp/table.out" "listening on" 20 || fail "sim-turntable: $(cat "$tmp/table.err")"
port=$(sed -n 's/^listening on 127\.0\.0\.1:\([0-9]*\)$/\1/p' "$tmp/table.out")
# modbus PORT ACTION: raw Modbus/TCP to the table. latch: a watchdog fault (100 ms timeout, run
# at 10 deg/s, no heartbeat); clear: wait for rest, then command 5 (clear fault).
modbus() {
  $py - "$@" <<'PY'
import socket, struct, sys, time
port, action = int(sys.argv[1]), sys.argv[2]
s = socket.create_connection(("127.0.0.1", port), timeout=2.0)
def req(pdu):
    s.sendall(struct.pack(">HHHB", 1, 0, len(pdu) + 1, 1) + pdu)
    h = s.recv(7)
    body = s.recv(struct.unpack(">H", h[4:6])[0] - 1)
    assert not body[0] & 0x80, "exception %d" % body[1]
    return body
def inputs():
    b = req(struct.pack(">BHH", 4, 0, 6))
    return struct.unpack(">6H", b[2:14])
if action == "latch":
    req(struct.pack(">BHH", 6, 8, 100))
    hi, lo = struct.unpack(">HH", struct.pack(">f", 10.0))
    req(struct.pack(">BHHBHH", 16, 3, 2, 4, hi, lo))
    req(struct.pack(">BHH", 6, 0, 2))
    for _ in range(100):
        if inputs()[5] == 1:
            sys.exit(0)
        time.sleep(0.05)
    sys.exit("no watchdog fault")
else:
    req(struct.pack(">BHH", 6, 8, 0))
    for _ in range(200):
        r = inputs()
        if r[2] == 0 and r[3] == 0:
            break
        time.sleep(0.05)
    req(struct.pack(">BHH", 6, 0, 5))
    assert inputs()[5] == 0, "fault not cleared"
PY
}
modbus "$port" latch || fail "could not latch a watchdog fault on the table"
plan "$tmp/hw.json" "{\"devices\": {\"turntable\": {\"kind\": \"modbus\", \"url\": \"tcp://127.0.0.1:$port\"},
  \"imu\": {\"kind\": \"candump\", \"file\": \"$tmp/rec.log\"}},
  \"bench\": {\"reference\": \"surveyed\", \"surveyed_heading_deg\": 30.0},
  \"azimuths_deg\": [0.0], \"algorithms\": [\"fixed\"]}"
hw_db="$tmp/latched.db"
"$NFBENCH" run --campaign "$tmp/hw.json" --db "$hw_db" --quiet >"$tmp/latched.out" 2>"$tmp/latched.err" &
pid=$!
if wait_for "$tmp/latched.err" "suspended: turntable fault: watchdog" 30; then
  sleep 1.2  # a few recovery attempts
  t0=$(now)
  kill -INT "$pid"
  wait "$pid"
  rc=$?
  took=$(elapsed "$t0" "$(now)")
  echo "latched fault: SIGINT to exit in $took s"
  lt "$took" "$bound" || fail "latched fault: SIGINT took $took s (bound $bound s)"
  [ "$rc" = 4 ] || fail "latched fault: exit $rc, expected 4: $(cat "$tmp/latched.err")"
  grep -q "campaign 1 aborted" "$tmp/latched.err" || fail "latched fault: $(cat "$tmp/latched.err")"
  [ "$(q "$hw_db" "select status from campaigns")" = aborted ] || fail "latched fault: campaign not aborted"
  modbus "$port" clear || fail "could not clear the fault"
  # Back at the azimuth: the replayed log runs as fast as it is read, faster than a table moves.
  "$NFBENCH" turntable --connect "tcp://127.0.0.1:$port" --db "$hw_db" move 0 --wait >/dev/null 2>"$tmp/move.err" ||
    fail "move 0: $(cat "$tmp/move.err")"
  "$NFBENCH" run --campaign "$tmp/hw.json" --db "$hw_db" --quiet --resume >"$tmp/latched.out" 2>"$tmp/latched.err" ||
    fail "latched fault: --resume exited $?: $(cat "$tmp/latched.err")"
  grep -q "1 of 1 trials finished" "$tmp/latched.out" || fail "latched fault: resume: $(cat "$tmp/latched.out")"
else
  fail "latched fault: never suspended: $(cat "$tmp/latched.err")"
  kill -9 "$pid"
  wait "$pid"
fi

finish hostile_run_signals
