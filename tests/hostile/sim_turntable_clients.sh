#!/bin/sh
# Regression: abusive clients of the simulated Modbus server (`nfbench sim-turntable`).
# - 1,100 connections at once (it aborted at about 1,020: FD_SETSIZE in select): the excess is
#   refused cleanly, the server lives on and serves again once they go.
# - 8 slow clients (one byte every 0.4 s): the others are still answered at once, and the watchdog
#   still stops the table within its timeout after the controlling client dies (it came 15.7 s
#   late while the table kept turning).
set -u
. "$(dirname "$0")/lib_devices.sh"

"$NFBENCH" sim-turntable --listen 127.0.0.1:0 >"$tmp/out" 2>"$tmp/err" &
server=$!
trap 'kill "$server" 2>/dev/null; rm -rf "$tmp"' EXIT INT TERM
wait_for "$tmp/out" "listening on" 20 || fail "sim-turntable: $(cat "$tmp/err")"
port=$(sed -n 's/^listening on 127\.0\.0\.1:\([0-9]*\)$/\1/p' "$tmp/out")

$py - "$port" >"$tmp/py.txt" 2>&1 <<'PY'
import resource, socket, struct, sys, threading, time

port = int(sys.argv[1])
tid = 0

def connect():
    s = socket.create_connection(("127.0.0.1", port), timeout=2.0)
    s.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
    return s

def frame(pdu):
    global tid
    tid = (tid + 1) & 0xFFFF
    return struct.pack(">HHHB", tid, 0, len(pdu) + 1, 1) + pdu

def recv_exact(s, n):
    b = b""
    while len(b) < n:
        c = s.recv(n - len(b))
        if not c:
            raise EOFError("closed")
        b += c
    return b

def request(s, pdu):
    s.sendall(frame(pdu))
    head = recv_exact(s, 7)
    body = recv_exact(s, struct.unpack(">H", head[4:6])[0] - 1)
    if body[0] & 0x80:
        raise RuntimeError("exception %d" % body[1])
    return body

def read_inputs(s, addr, n):
    body = request(s, struct.pack(">BHH", 4, addr, n))
    return struct.unpack(">%dH" % n, body[2:2 + 2 * n])

def write1(s, addr, value):
    request(s, struct.pack(">BHH", 6, addr, value))

def write_float(s, addr, value):
    hi, lo = struct.unpack(">HH", struct.pack(">f", value))
    request(s, struct.pack(">BHHBHH", 16, addr, 2, 4, hi, lo))

failures = []

# 1. 1,100 connections at once.
soft, hard = resource.getrlimit(resource.RLIMIT_NOFILE)
resource.setrlimit(resource.RLIMIT_NOFILE, (min(hard, 4096), hard))
many, refused = [], 0
for i in range(1100):
    try:
        many.append(socket.create_connection(("127.0.0.1", port), timeout=2.0))
    except OSError:
        refused += 1
time.sleep(0.5)
kept = 0
for s in many:
    s.settimeout(0.0)
    try:
        if s.recv(1) == b"":
            refused += 1  # accepted and closed at once: refused cleanly
            continue
    except BlockingIOError:
        pass
    except OSError:
        refused += 1
        continue
    kept += 1
print("1100 connections: %d kept, %d refused" % (kept, refused))
if refused == 0:
    failures.append("no connection of 1,100 was refused")
for s in many:
    s.close()
time.sleep(0.5)
try:
    s = connect()
    read_inputs(s, 0, 6)
    s.close()
except Exception as e:
    failures.append("server not answering after 1,100 connections: %r" % e)
    print("\n".join(failures))
    sys.exit(1)

# 2. Slow clients: a valid read request, one byte every 0.4 s, from 8 connections.
stop = threading.Event()
def slow():
    try:
        s = socket.create_connection(("127.0.0.1", port), timeout=2.0)
        for b in frame(struct.pack(">BHH", 4, 0, 6)):
            if stop.wait(0.4):
                break
            s.send(bytes([b]))
        s.close()
    except OSError:
        pass  # dropped by the server: what a partial-frame timeout does
slows = [threading.Thread(target=slow) for _ in range(8)]
for t in slows:
    t.start()
time.sleep(0.3)

monitor = connect()
worst = 0.0
for i in range(4):
    t0 = time.monotonic()
    read_inputs(monitor, 0, 6)
    worst = max(worst, time.monotonic() - t0)
    time.sleep(0.2)
print("status reads with 8 slow clients: worst %.3f s" % worst)
if worst > 0.5:
    failures.append("a status read took %.3f s with slow clients" % worst)

# The controlling client: watchdog 1000 ms, run at 10 deg/s, a few heartbeats, then it dies.
ctl = connect()
write1(ctl, 8, 1000)
write_float(ctl, 3, 10.0)
write1(ctl, 0, 2)
for k in range(5):
    if k:
        time.sleep(0.2)
    write1(ctl, 7, k + 1)
    last_beat = time.monotonic()  # the timeout counts from the last counter change
ctl.close()
fault_at = None
while time.monotonic() - last_beat < 20.0:
    regs = read_inputs(monitor, 0, 6)
    if regs[5] == 1:  # fault_code 1: watchdog
        fault_at = time.monotonic() - last_beat
        break
    time.sleep(0.02)
stop.set()
for t in slows:
    t.join()
if fault_at is None:
    failures.append("no watchdog fault within 20 s of the last heartbeat")
else:
    print("watchdog fault %.3f s after the last heartbeat (timeout 1.000 s)" % fault_at)
    if not 0.9 <= fault_at <= 1.5:
        failures.append("watchdog fault %.3f s after the last heartbeat (timeout 1 s)" % fault_at)
print("\n".join(failures))
sys.exit(1 if failures else 0)
PY
rc=$?
cat "$tmp/py.txt"
[ "$rc" = 0 ] || fail "abusive clients: $(tail -3 "$tmp/py.txt")"
kill -0 "$server" 2>/dev/null || fail "sim-turntable died: $(cat "$tmp/err")"
kill -INT "$server"
wait "$server" || fail "sim-turntable exited $? on SIGINT: $(cat "$tmp/err")"

finish hostile_sim_turntable_clients
