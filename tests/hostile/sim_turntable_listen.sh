#!/bin/sh
# Regression: `sim-turntable --listen HOST:PORT` resolves HOST (getaddrinfo) and binds and
# prints what it names (localhost bound 255.255.255.255 and printed "listening on localhost");
# a name that does not resolve is refused with one line naming it.
set -u
. "$(dirname "$0")/lib_devices.sh"

"$NFBENCH" sim-turntable --listen localhost:0 >"$tmp/out" 2>"$tmp/err" &
pid=$!
wait_for "$tmp/out" "listening on" 20 || fail "no 'listening on' line: $(cat "$tmp/out" "$tmp/err")"
grep -Eq '^listening on 127\.0\.0\.1:[0-9]+$' "$tmp/out" || fail "localhost: $(cat "$tmp/out")"
port=$(sed -n 's/^listening on 127\.0\.0\.1:\([0-9]*\)$/\1/p' "$tmp/out")
"$NFBENCH" turntable --connect "tcp://127.0.0.1:$port" status >"$tmp/status" 2>"$tmp/err2" ||
  fail "the printed address does not answer: $(cat "$tmp/err2")"
[ "$(wc -l <"$tmp/status")" = 2 ] || fail "status: $(cat "$tmp/status")"
kill -INT "$pid"
wait "$pid" || fail "sim-turntable exited $? on SIGINT"

"$NFBENCH" sim-turntable --listen no-such-host.invalid:0 >"$tmp/out" 2>"$tmp/err" &
pid=$!
( sleep 20; kill -9 "$pid" 2>/dev/null ) &
watchdog=$!
wait "$pid"
rc=$?
kill "$watchdog" 2>/dev/null
[ "$rc" = 1 ] || fail "unresolvable name: exit $rc, expected 1: $(cat "$tmp/out" "$tmp/err")"
one_line "$tmp/err" "unresolvable name"
grep -q "listen address 'no-such-host.invalid' does not resolve" "$tmp/err" || fail "unresolvable: $(cat "$tmp/err")"
[ -s "$tmp/out" ] && fail "unresolvable name printed: $(cat "$tmp/out")"

finish hostile_sim_turntable_listen
