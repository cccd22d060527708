# Shared by the Modbus integration scripts: tests/app/lib.sh (NFBENCH, scratch dir, fail/finish)
# plus a simulated turntable server started on a free port and stopped on exit.
here=$(cd "$(dirname "$0")" && pwd)
. "$here/../../app/lib.sh"
sim_pid=""
trap '[ -n "$sim_pid" ] && kill "$sim_pid" 2>/dev/null; rm -rf "$tmp"' EXIT INT TERM

# start_sim [sim-turntable options...]: sets sim_addr (HOST:PORT, or the rtu: URL with --rtu).
start_sim() {
  "$NFBENCH" sim-turntable --listen 127.0.0.1:0 "$@" >"$tmp/sim.out" 2>"$tmp/sim.err" &
  sim_pid=$!
  for _ in $(seq 200); do
    grep -q '^listening on ' "$tmp/sim.out" 2>/dev/null && break
    sleep 0.05
  done
  sim_addr=$(sed -n 's/^listening on //p' "$tmp/sim.out")
  [ -n "$sim_addr" ] || { echo "sim-turntable did not start: $(cat "$tmp/sim.err")" >&2; exit 1; }
}

# stop_sim: SIGTERM must end it cleanly (exit 0).
stop_sim() {
  kill -TERM "$sim_pid"
  wait "$sim_pid"
  rc=$?
  sim_pid=""
  [ "$rc" -eq 0 ] || fail "sim-turntable exited $rc on SIGTERM"
}

# field NAME CSV_FILE: the value of column NAME in the first data row.
field() {
  awk -F, -v name="$1" 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == name) c = i } NR == 2 { print $c }' "$2"
}

# near A B TOL: |A - B| <= TOL
near() { awk -v a="$1" -v b="$2" -v t="$3" 'BEGIN { d = a - b; if (d < 0) d = -d; exit !(d <= t) }'; }
