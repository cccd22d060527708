#!/bin/sh
# Regression: /dev/zero or /dev/urandom as a plan, parameter or IMU file hung or ended in
# bad_alloc, a FIFO blocked forever, a directory read as a generic library error (messages such as
# "basic_filebuf::underflow ... Is a directory" and "DIR: 0 samples"). Every reader of an operator's file
# now refuses a non-regular file, or one beyond its size limit (docs/input-files.md), before
# reading it, in one line naming the file and what it was meant to be.
set -u
. "$(dirname "$0")/lib.sh"

mkdir "$tmp/dir"
mkfifo "$tmp/fifo"
# Sparse: no disk is used, but stat() reports the size the limits are about.
truncate -s 17M "$tmp/big.json"
truncate -s 5G "$tmp/big.csv"

# role_check FILE WORDS...: FILE as each of the five kinds of input file.
role_check() {
  f=$1
  shift
  expect_refusal "$f" "campaign plan" "$@" -- run --campaign "$f" --db "$tmp/run.db"
  [ ! -e "$tmp/run.db" ] || fail "$f: run created a database for a refused plan"
  expect_refusal "$f" "parameter file" "$@" -- covariance --params "$f"
  expect_refusal "$f" "parameter file" "$@" -- simulate-imu --params "$f" --duration 1 --rate 10 --out "$tmp/x.csv"
  expect_refusal "$f" "register profile" "$@" -- turntable --connect tcp://127.0.0.1:9 --profile "$f" status
  expect_refusal "$f" "IMU profile" "$@" -- imu --connect candump:/dev/null --profile "$f" monitor
  expect_refusal "$f" "IMU file" "$@" -- align --input "$f" --algorithm fixed
  expect_refusal "$f" "rate file" "$@" -- allan --input "$f" --rate 100
  expect_refusal "$f" "rate file" "$@" -- allan --input "$f" --rate 100 --binary
}

for dev in /dev/zero /dev/urandom /dev/null; do role_check "$dev" "a character device, not a regular file"; done
role_check "$tmp/dir" "a directory, not a regular file"
role_check "$tmp/fifo" "a FIFO, not a regular file"
role_check "$tmp/missing.json" "No such file or directory"

# Size limits: 16 MiB for JSON configuration, 4 GiB for data files.
expect_refusal "$tmp/big.json" "exceeds the limit of 16 MiB" -- run --campaign "$tmp/big.json" --db "$tmp/run.db"
expect_refusal "$tmp/big.json" "exceeds the limit of 16 MiB" -- budget --params "$tmp/big.json"
expect_refusal "$tmp/big.json" "exceeds the limit of 16 MiB" -- sim-turntable --profile "$tmp/big.json"
expect_refusal "$tmp/big.csv" "IMU file" "exceeds the limit of 4 GiB" -- align --input "$tmp/big.csv" --algorithm fixed
expect_refusal "$tmp/big.csv" "rate file" "exceeds the limit of 4 GiB" -- allan --input "$tmp/big.csv" --rate 100
expect_refusal "$tmp/big.csv" "rate file" "exceeds the limit of 4 GiB" -- allan --input "$tmp/big.csv" --rate 100 --binary

# A plan naming a special file as its parameters_file: the plan's field and the file both named.
sed 's|"seed": 3,|"seed": 3, "parameters_file": "/dev/zero",|' "$NF_SOURCE_DIR/tests/hostile/data/tiny-campaign.json" >"$tmp/plan-zero.json"
expect_refusal "$tmp/plan-zero.json" "campaign.devices.simulation.parameters_file" "/dev/zero" \
  "a character device" -- run --campaign "$tmp/plan-zero.json" --db "$tmp/run.db"
[ ! -e "$tmp/run.db" ] || fail "run created a database for a plan with /dev/zero parameters"

# A plan naming a special file as its IMU profile: the plan's field and the file both named.
sed 's|"kind": "simulated", "sample_rate_hz"|"kind": "simulated", "profile": "/dev/zero", "sample_rate_hz"|' \
  "$NF_SOURCE_DIR/tests/hostile/data/tiny-campaign.json" >"$tmp/plan-imu-zero.json"
if grep -q '"profile": "/dev/zero"' "$tmp/plan-imu-zero.json"; then
  expect_refusal /dev/zero "campaign.devices.imu.profile" "a character device" -- \
    run --campaign "$tmp/plan-imu-zero.json" --db "$tmp/run-imu.db"
else
  fail "tiny-campaign.json has no simulated imu with a sample rate to give a profile"
fi

# A symlink to a regular file is a regular file.
ln -s "$NF_SOURCE_DIR/examples/reference-params.json" "$tmp/link.json"
"$NFBENCH" budget --params "$tmp/link.json" >/dev/null 2>"$tmp/err" || fail "a symlinked parameter file: $(cat "$tmp/err")"

finish special_files
