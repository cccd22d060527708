#!/bin/sh
# Every nfbench error is one line on stderr with a non-zero exit, and names what was wrong
# (docs/architecture.md "CLI contract"). Needs NFBENCH (set by CTest).
set -u
. "$(dirname "$0")/lib.sh"

# expect_error "WORD THAT MUST APPEAR" nfbench-args...
expect_error() {
  word=$1; shift
  if "$NFBENCH" "$@" >/dev/null 2>"$tmp/err"; then fail "'$*' exited 0"; return; fi
  [ "$(wc -l <"$tmp/err")" -eq 1 ] || fail "'$*': expected one stderr line, got: $(cat "$tmp/err")"
  grep -q -- "$word" "$tmp/err" || fail "'$*': message lacks '$word': $(cat "$tmp/err")"
}

printf '{"gyro": {"arw_deg_rt_h": -2}}' >"$tmp/neg.json"
printf '{"gyro": {"arw_deg_rt_h": 0.01,}}' >"$tmp/broken.json"
printf '{"gyro": {"bias": 0.1}}' >"$tmp/unknown.json"
printf 't_s,dtheta_x_rad\n1,2\n' >"$tmp/bad_imu.csv"

expect_error "subcommand"
expect_error "nosuch" nosuch
expect_error "gyro.arw_deg_rt_h" covariance --params "$tmp/neg.json"
expect_error "[0, 10]" budget --params "$tmp/neg.json"
expect_error "broken.json:1" covariance --params "$tmp/broken.json"
expect_error "gyro.bias" simulate-imu --params "$tmp/unknown.json" --duration 1 --rate 10 --out "$tmp/x.csv"
expect_error "missing.json" covariance --params "$tmp/missing.json"
expect_error "--duration" budget --duration abc
expect_error "bad_imu.csv" align --input "$tmp/bad_imu.csv" --algorithm fixed
expect_error "--algorithm" align --input "$tmp/bad_imu.csv" --algorithm north
expect_error "--rate" simulate-imu --duration 10 --rate 0 --out "$tmp/x.csv"

"$NFBENCH" --help >/dev/null 2>&1 || fail "--help exited non-zero"
"$NFBENCH" --version >/dev/null 2>&1 || fail "--version exited non-zero"

finish cli_errors
