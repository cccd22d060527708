#!/bin/bash
# nfbench turntable latency against the simulated server with a lab's timing (its plan's
# devices.simulation.timing, held on the wall at --speed 1; its latch registers kept, as the
# default profile reads them): the known legs come back as the measured round trip, and the
# heading figures are the rate times what was measured.
. "$(dirname "$0")/lib_modbus.sh"

# Request 8 ± 1 ms, response 12 ± 1 ms: a round trip of 20 ms, σ = √2 ms.
cat >"$tmp/plan.json" <<'JSON'
{"name": "latency", "azimuths_deg": [0],
 "devices": {"simulation": {"seed": 7, "timing": {
   "modbus": {"request_mean_ms": 8, "request_jitter_ms": 1, "response_mean_ms": 12, "response_jitter_ms": 1}}}}}
JSON
start_sim --speed 1 --plan "$tmp/plan.json"
"$NFBENCH" turntable --connect "tcp://$sim_addr" latency --count 80 --gap-ms 2 --rate-deg-s 10 >"$tmp/out" 2>"$tmp/err" ||
  fail "latency exit $?: $(cat "$tmp/err")"
num() { sed -n "s/.*$1 \([0-9.]*\) ms.*/\1/p" "$tmp/out" | head -1; }
median=$(num "round trip median")
jitter=$(num "jitter")
[ -n "$median" ] && [ -n "$jitter" ] || fail "no figures in: $(cat "$tmp/out")"
# The median of 80 round trips of N(20, 2) ms is within ±0.6 ms (4 standard errors); loopback and
# the scheduler only add, up to a few ms on a loaded machine.
awk -v m="$median" 'BEGIN { exit !(m >= 19.4 && m <= 24.0) }' || fail "median $median ms for a 20 ms round trip"
# σ = 1.41 ms; its estimate from 80 is above 1.0 ms with 4σ to spare. The scheduler adds.
awk -v j="$jitter" 'BEGIN { exit !(j >= 1.0 && j <= 6.0) }' || fail "jitter $jitter ms for σ = 1.41 ms"
# The costs follow from the measured figures: 10 deg/s × median/2, and × jitter/2.
bias=$(sed -n 's/.*without a latch: \([0-9.]*\) deg bias.*/\1/p' "$tmp/out")
per_poll=$(sed -n 's/.*, \([0-9.]*\) deg per poll.*/\1/p' "$tmp/out")
near "$bias" "$(awk -v m="$median" 'BEGIN { print 10 * m / 2000 }')" 0.0002 || fail "bias $bias for median $median ms"
near "$per_poll" "$(awk -v j="$jitter" 'BEGIN { print 10 * j / 2000 }')" 0.0002 || fail "per poll $per_poll for jitter $jitter ms"
grep -q "line fit over a 600-s rotation (301 polls)" "$tmp/out" || fail "fit line: $(cat "$tmp/out")"
stop_sim

# Bad input: one line naming the option, non-zero exit, before any connection.
"$NFBENCH" turntable --connect tcp://127.0.0.1:1 latency --count 1 2>"$tmp/err" && fail "--count 1 accepted"
[ "$(wc -l <"$tmp/err")" -eq 1 ] && grep -q -- "--count" "$tmp/err" || fail "--count 1: $(cat "$tmp/err")"
"$NFBENCH" turntable --connect tcp://127.0.0.1:1 latency --rate-deg-s nan 2>"$tmp/err" && fail "--rate-deg-s nan accepted"
[ "$(wc -l <"$tmp/err")" -eq 1 ] && grep -q -- "--rate-deg-s" "$tmp/err" || fail "--rate-deg-s nan: $(cat "$tmp/err")"
# A plan whose timing cannot occur: the server refuses it naming the field.
sed 's/"request_jitter_ms": 1/"request_jitter_ms": -1/' "$tmp/plan.json" >"$tmp/bad.json"
"$NFBENCH" sim-turntable --listen 127.0.0.1:0 --plan "$tmp/bad.json" 2>"$tmp/err" && fail "negative jitter accepted"
[ "$(wc -l <"$tmp/err")" -eq 1 ] && grep -q "request_jitter_ms" "$tmp/err" || fail "bad plan: $(cat "$tmp/err")"

finish cli_turntable_latency
