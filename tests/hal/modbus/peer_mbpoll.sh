#!/bin/bash
# A third-party Modbus client (mbpoll) against `nfbench sim-turntable` on the default map: it reads
# the status registers and commands a move through the holding registers, ABCD floats (-B).
. "$(dirname "$0")/lib_modbus.sh"
command -v mbpoll >/dev/null || { echo "SKIP: mbpoll is not installed (apt-get install mbpoll)"; exit 77; }

start_sim --speed 1
port=${sim_addr##*:}
poll() { mbpoll -m tcp -a 1 -0 -1 -p "$port" "$@" 127.0.0.1; }
# put REG VALUE OPTIONS...: write one holding register (mbpoll takes the values after the host).
put() {
  local reg=$1 val=$2
  shift 2
  mbpoll -m tcp -a 1 -0 -1 -p "$port" -r "$reg" "$@" 127.0.0.1 "$val"
}
# value REG FILE: the value mbpoll printed for register REG ("[REG]: <tab>VALUE").
value() { sed -n "s/^\[$1\]:[[:space:]]*\([-0-9.]*\).*/\1/p" "$2"; }

poll -r 0 -c 9 -t 3 >"$tmp/in.txt" || fail "mbpoll read input registers exit $?"
[ "$(value 4 "$tmp/in.txt")" = 1 ] || fail "status register: '$(value 4 "$tmp/in.txt")' (want 1 = ready)"
[ "$(value 5 "$tmp/in.txt")" = 0 ] || fail "fault_code register: '$(value 5 "$tmp/in.txt")'"

# A command is its targets first, then `command` = 1 (move).
put 1 7.5 -t 4:float -B >/dev/null || fail "mbpoll write target_position_deg exit $?"
put 0 1 -t 4 >/dev/null || fail "mbpoll write command exit $?"
sleep 2.5  # 7.5 deg: a 1.22 s triangle + 0.5 s settle at --speed 1
poll -r 0 -c 2 -t 3:float -B >"$tmp/f.txt" || fail "mbpoll read floats exit $?"
near "$(value 0 "$tmp/f.txt")" 7.5 0.0001 || fail "position_deg read by mbpoll: '$(value 0 "$tmp/f.txt")'"
near "$(value 2 "$tmp/f.txt")" 0 0 || fail "rate_deg_s read by mbpoll: '$(value 2 "$tmp/f.txt")'"
poll -r 4 -c 5 -t 3 >"$tmp/in2.txt"
[ $(( $(value 4 "$tmp/in2.txt") & 4 )) -eq 4 ] || fail "in_position bit not set: status $(value 4 "$tmp/in2.txt")"
[ "$(value 8 "$tmp/in2.txt")" = 1 ] || fail "command_ack: '$(value 8 "$tmp/in2.txt")'"
# encoder_counts (uint32, ABCD) = floor(7.5/360 * 2^24) = 349525
poll -r 6 -c 1 -t 3:int -B >"$tmp/enc.txt"
[ "$(value 6 "$tmp/enc.txt")" = 349525 ] || fail "encoder_counts: '$(value 6 "$tmp/enc.txt")'"

# A value the table refuses comes back to mbpoll as an exception (illegal data value).
put 3 500 -t 4:float -B >/dev/null
put 0 2 -t 4 >"$tmp/bad.txt" 2>&1 && fail "rate 500 deg/s accepted"
grep -qi "illegal data value" "$tmp/bad.txt" || fail "mbpoll did not report the exception: $(cat "$tmp/bad.txt")"
stop_sim
finish peer_mbpoll
