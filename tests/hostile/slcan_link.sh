#!/bin/sh
# Regression: over SLCAN, a link that delivers nothing usable is an error with its reason,
# never an empty success. A fake adapter on loopback TCP acknowledges the host's setup commands
# (C, Sn, O) as a Lawicel adapter does, sends what the case says, then closes (or stays open).
set -u
. "$(dirname "$0")/lib_devices.sh"

# adapter MODE: serves one connection on a free port (printed first), then exits.
adapter() {
  $py - "$1" <<'PY' &
import socket, sys, time
mode = sys.argv[1]
srv = socket.socket()
srv.bind(("127.0.0.1", 0))
srv.listen(1)
print(srv.getsockname()[1], flush=True)
srv.settimeout(30)
c, _ = srv.accept()
c.settimeout(1.0)
got = b""
end = time.monotonic() + 2.0
while got.count(b"\r") < 3 and time.monotonic() < end:  # C, S8, O
    try:
        got += c.recv(64)
    except socket.timeout:
        break
c.sendall(b"\r" * got.count(b"\r"))
if mode == "garbage":
    c.sendall(b"tXYZ8\r" * 40)
elif mode == "noise":
    c.sendall(b"hello, world\r" * 25)
elif mode == "foreign":
    c.sendall(b"t7FF80011223344556677\r" * 30)
elif mode == "garbage-open":
    try:
        for _ in range(40):
            c.sendall(b"tXYZ8\r")
            time.sleep(0.05)
        time.sleep(5)
    except OSError:
        pass  # the host gave up first (its --timeout)
time.sleep(0.2)
c.close()
PY
}

# link_case MODE WORD...: `imu monitor` over the fake adapter ends with one line naming the reason.
link_case() {
  mode=$1
  shift
  adapter "$mode" >"$tmp/port.$mode"
  apid=$!
  wait_for "$tmp/port.$mode" "[0-9]" 10 || fail "$mode: the fake adapter did not start"
  port=$(head -1 "$tmp/port.$mode")
  expect_refusal "127.0.0.1:$port" "$@" -- imu --connect "slcan:tcp://127.0.0.1:$port" --timeout 1.5 monitor
  echo "$mode: $(cat "$tmp/err")"
  grep -q "^seq," "$tmp/out" || fail "$mode: no CSV header on stdout: $(head -c 200 "$tmp/out")"
  [ "$(wc -l <"$tmp/out")" -eq 1 ] || fail "$mode: rows printed: $(head -c 300 "$tmp/out")"
  wait "$apid"
}

link_case garbage "no frame decoded" "all 40 lines unparsable"
link_case noise "no frame decoded" "all 25 lines unparsable"
link_case foreign "no frame decoded" "30 frames, none with the IMU's identifiers"
link_case closed "no frame decoded" "nothing received"
# Open but useless: the --timeout error says what came.
link_case garbage-open "no sample for 1.5 s" "lines unparsable"

# record: the same refusal, and no recording left behind that holds nothing.
adapter garbage >"$tmp/port.rec"
apid=$!
wait_for "$tmp/port.rec" "[0-9]" 10 || fail "record: the fake adapter did not start"
port=$(head -1 "$tmp/port.rec")
expect_refusal "no frame decoded" "all 40 lines unparsable" -- imu --connect "slcan:tcp://127.0.0.1:$port" record "$tmp/rec.imu"
wait "$apid"

finish hostile_slcan_link
