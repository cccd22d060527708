#!/bin/bash
# nfbench sim-turntable + nfbench turntable, TCP and RTU: the CLI contract of docs/architecture.md
# (status CSV header, one-line errors, exit codes) over the real protocol.
. "$(dirname "$0")/lib_modbus.sh"

start_sim --speed 1
url="tcp://$sim_addr"
"$NFBENCH" turntable --connect "$url" status >"$tmp/s0.csv" || fail "status exit $?"
head -1 "$tmp/s0.csv" | grep -q '^position_deg,rate_deg_s,status,fault_code' || fail "status header: $(head -1 "$tmp/s0.csv")"
[ "$(field status "$tmp/s0.csv")" = 1 ] || fail "initial status bits $(field status "$tmp/s0.csv") != 1 (ready)"

# 5 deg at 20 deg/s^2: a 1 s triangle and 0.5 s settle, in wall time at --speed 1.
"$NFBENCH" turntable --connect "$url" --no-lock move 5 --wait --wait-timeout 20 >"$tmp/s1.csv" || fail "move --wait exit $?"
near "$(field position_deg "$tmp/s1.csv")" 5 0.0001 || fail "after move: position $(field position_deg "$tmp/s1.csv")"
[ "$(field command_ack "$tmp/s1.csv")" = 1 ] || fail "command_ack after move"

"$NFBENCH" turntable --connect "$url" --no-lock rate 10 || fail "rate exit $?"
"$NFBENCH" turntable --connect "$url" estop || fail "estop exit $?"
"$NFBENCH" turntable --connect "$url" status >"$tmp/s2.csv"
[ "$(field fault_code "$tmp/s2.csv")" = 3 ] || fail "fault_code after estop: $(field fault_code "$tmp/s2.csv")"
# bit4 fault + bit5 estop, whatever the motion bits
[ $(( $(field status "$tmp/s2.csv") & 48 )) -eq 48 ] || fail "estop bits in $(field status "$tmp/s2.csv")"
"$NFBENCH" turntable --connect "$url" --no-lock move 1 2>"$tmp/err" && fail "move while e-stopped succeeded"
[ "$(wc -l <"$tmp/err")" -eq 1 ] || fail "refusal is not one line"
# The operator's sentence first, the driver's text after it in parentheses, on the one line.
grep -q "^nfbench turntable: error: the turntable refused the move: the emergency stop is latched; clear the fault first (modbus: write single register 'command' (addr 0, unit 1): exception 4 server device failure: refused while fault 'emergency stop' is latched (clear it first))$" "$tmp/err" ||
  fail "refusal text: $(cat "$tmp/err")"
stop_sim

"$NFBENCH" turntable --connect "ftp://x" status 2>"$tmp/err" && fail "bad URL accepted"
grep -q "^nfbench turntable: error: the turntable settings cannot be used: fix the address or the register-map profile (url 'ftp://x': unknown scheme" "$tmp/err" ||
  fail "bad URL: $(cat "$tmp/err")"
"$NFBENCH" turntable --connect tcp://127.0.0.1:1 --timeout-ms 200 status 2>"$tmp/err" && fail "closed port accepted"
grep -q "^nfbench turntable: error: cannot reach the turntable controller: check that it is on, the cable and the address (modbus: connect tcp://127.0.0.1:1 failed" "$tmp/err" ||
  fail "closed port: $(cat "$tmp/err")"
[ "$(wc -l <"$tmp/err")" -eq 1 ] || fail "closed port: not one line"
"$NFBENCH" sim-turntable --listen nonsense 2>"$tmp/err" && fail "bad --listen accepted"
grep -q "expected HOST:PORT" "$tmp/err" || fail "bad --listen: $(cat "$tmp/err")"

# RTU over a pty, with the CDAB profile on both ends.
start_sim --rtu --profile "$NF_MODBUS_PROFILE_DIR/example-cdab.json"
case "$sim_addr" in rtu:/dev/*) ;; *) fail "rtu address '$sim_addr'" ;; esac
"$NFBENCH" turntable --connect "$sim_addr" --profile "$NF_MODBUS_PROFILE_DIR/example-cdab.json" --no-lock rate -4.5 ||
  fail "rtu rate exit $?"
sleep 0.6  # 4.5 deg/s at 20 deg/s^2 is reached in 0.225 s
"$NFBENCH" turntable --connect "$sim_addr" --profile "$NF_MODBUS_PROFILE_DIR/example-cdab.json" status >"$tmp/r.csv" ||
  fail "rtu status exit $?"
near "$(field rate_deg_s "$tmp/r.csv")" -4.5 0.001 || fail "rtu rate $(field rate_deg_s "$tmp/r.csv")"
stop_sim

finish cli_turntable
