#!/bin/bash
# Our driver (`nfbench turntable`) against a Modbus server written by others: npm modbus-serial's
# ServerTCP scripted to the default map (tests/peers/modbus-serial/turntable-server.js). Checks
# the status decoding and the exact words and order of the writes a command produces.
. "$(dirname "$0")/lib_modbus.sh"
peer=${NF_MODBUS_SERIAL_DIR:?}
command -v node >/dev/null || { echo "SKIP: node is not installed"; exit 77; }
[ -d "$peer/node_modules/modbus-serial" ] ||
  { echo "SKIP: modbus-serial is not installed (run: npm ci --omit=optional in $peer)"; exit 77; }

node "$peer/turntable-server.js" >"$tmp/peer.out" 2>"$tmp/peer.err" &
peer_pid=$!
trap 'kill "$peer_pid" 2>/dev/null; rm -rf "$tmp"' EXIT INT TERM
for _ in $(seq 200); do grep -q '^listening on ' "$tmp/peer.out" && break; sleep 0.05; done
addr=$(sed -n 's/^listening on //p' "$tmp/peer.out")
[ -n "$addr" ] || { echo "modbus-serial server did not start: $(cat "$tmp/peer.err")" >&2; exit 1; }
url="tcp://$addr"
writes() { grep '^write ' "$tmp/peer.out" | tr '\n' ';'; }

"$NFBENCH" turntable --connect "$url" status >"$tmp/s.csv" || fail "status exit $?"
near "$(field position_deg "$tmp/s.csv")" 12.5 0 || fail "position_deg $(field position_deg "$tmp/s.csv")"
[ "$(field status "$tmp/s.csv")" = 5 ] || fail "status $(field status "$tmp/s.csv")"
[ "$(field encoder_counts "$tmp/s.csv")" = 1193046 ] || fail "encoder_counts (0x00123456 ABCD) $(field encoder_counts "$tmp/s.csv")"
[ "$(field command_ack "$tmp/s.csv")" = 7 ] || fail "command_ack $(field command_ack "$tmp/s.csv")"
[ -z "$(writes)" ] || fail "status wrote registers: $(writes)"

# 33.5f = 0x42060000 -> words 16902, 0 at 1-2, then command 1: targets first, command last.
"$NFBENCH" turntable --connect "$url" --no-lock move 33.5 || fail "move exit $?"
[ "$(writes)" = "write 1 16902;write 2 0;write 0 1;" ] || fail "move writes: $(writes)"
"$NFBENCH" turntable --connect "$url" status >"$tmp/s.csv"
near "$(field position_deg "$tmp/s.csv")" 33.5 0 || fail "position after move $(field position_deg "$tmp/s.csv")"
[ "$(field command_ack "$tmp/s.csv")" = 8 ] || fail "command_ack after move $(field command_ack "$tmp/s.csv")"

# -2.25f = 0xC0100000 -> 49168, 0 at 3-4, command 2.
"$NFBENCH" turntable --connect "$url" --no-lock rate -2.25 || fail "rate exit $?"
grep -q "write 3 49168;write 4 0;write 0 2;" <<<"$(writes)" || fail "rate writes: $(writes)"
"$NFBENCH" turntable --connect "$url" status >"$tmp/s.csv"
near "$(field rate_deg_s "$tmp/s.csv")" -2.25 0 || fail "rate_deg_s $(field rate_deg_s "$tmp/s.csv")"

"$NFBENCH" turntable --connect "$url" estop || fail "estop exit $?"
[ "$(grep -c '^write ' "$tmp/peer.out")" -eq 7 ] || fail "estop: expected exactly one more write: $(writes)"
grep -q "write 0 4;$" <<<"$(writes)" || fail "estop write: $(writes)"
"$NFBENCH" turntable --connect "$url" status >"$tmp/s.csv"
[ "$(field fault_code "$tmp/s.csv")" = 3 ] || fail "fault_code after estop $(field fault_code "$tmp/s.csv")"
# The peer refuses a move while e-stopped with exception 4; our error says so on one line.
"$NFBENCH" turntable --connect "$url" --no-lock move 1 2>"$tmp/err" && fail "move accepted while e-stopped"
grep -q "exception 4 server device failure: refused while fault 'emergency stop' is latched" "$tmp/err" ||
  fail "refusal: $(cat "$tmp/err")"
finish peer_modbus_serial
