#!/bin/sh
# nfbench imu monitor's IMU clock: a native candump log recorded "just now" (its times are the
# receive times a live link would give, within the minute the bench takes them as the host's) from
# an IMU whose oscillator runs 80 ppm fast, with exponential receive delays; the last row's
# imu_clock_ppm is the known 80 ppm. A log from long ago has no host times: the column is empty.
set -u
. "$(dirname "$0")/lib.sh"
: "${NF_SOURCE_DIR:?NF_SOURCE_DIR must point to the source tree}"
py=/usr/bin/python3

write_log() {  # write_log FILE START_EPOCH_S PPM
  PYTHONPATH="$NF_SOURCE_DIR/tests/hal/can" $py - "$1" "$2" "$3" <<'PY'
import random, struct, sys
from can_protocol import encode_data, frame_crc, STATUS_ID
path, start, ppm = sys.argv[1], float(sys.argv[2]), float(sys.argv[3])
rng = random.Random(26)
rolling = [0] * 7
with open(path, "w") as log:
    for k in range(4000):  # 40 s at 100 Hz
        # Sample k ends at (k + 1) / (100 (1 + ε)) on the host's clock, and is received later.
        t = start + (k + 1) / (100.0 * (1.0 + ppm * 1e-6)) + rng.expovariate(1.0 / 0.0003)
        for i, ident in enumerate(range(0x101, 0x107)):
            log.write("(%.6f) can0 %03X#%s\n" % (t, ident, encode_data(ident, 1000 * (i + 1), k, rolling[i]).hex().upper()))
            rolling[i] = (rolling[i] + 1) % 16
        if (k + 1) % 100 == 0:
            body = struct.pack("<IHB", k & 0xFFFFFFFF, 400, rolling[6] << 4)
            rolling[6] = (rolling[6] + 1) % 16
            log.write("(%.6f) can0 %03X#%s\n" % (t, STATUS_ID, (body + bytes([frame_crc(STATUS_ID, body)])).hex().upper()))
PY
}

last_column() {  # last_column CSV NAME: NAME's value in the last row
  $py - "$1" "$2" <<'PY'
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
print(rows[-1][sys.argv[2]])
PY
}

# Ends 5 s ago: the bench reads it within the minute it trusts a frame's time as the host's.
write_log "$tmp/now.log" "$(date +%s.%N | awk '{ printf "%.6f", $1 - 45 }')" 80
"$NFBENCH" imu --connect "candump:$tmp/now.log" monitor >"$tmp/now.csv" 2>"$tmp/err" ||
  fail "monitor exited $?: $(cat "$tmp/err")"
head -1 "$tmp/now.csv" | grep -q ',counter_wrap_suspects,imu_clock_ppm,imu_clock_resyncs$' ||
  fail "monitor header: $(head -1 "$tmp/now.csv")"
ppm=$(last_column "$tmp/now.csv" imu_clock_ppm)
# 40 s of 0.3-ms exponential delays: the envelope's slope is good to a few hundredths of a ppm;
# the log's microsecond times add 0.03 ppm. ±0.5 ppm refuses a sign error or a wrong rate.
awk -v p="$ppm" 'BEGIN { exit !(p != "" && p >= 79.5 && p <= 80.5) }' || fail "imu_clock_ppm '$ppm' for an 80-ppm IMU"
[ "$(last_column "$tmp/now.csv" imu_clock_resyncs)" = 0 ] || fail "resyncs in a steady log"

# The same IMU recorded long ago: no host time, so no clock figure (and no resync).
write_log "$tmp/old.log" 1700000000 80
"$NFBENCH" imu --connect "candump:$tmp/old.log" monitor >"$tmp/old.csv" 2>"$tmp/err" ||
  fail "old monitor exited $?: $(cat "$tmp/err")"
[ -z "$(last_column "$tmp/old.csv" imu_clock_ppm)" ] || fail "a replay of long ago has a clock figure"

finish cli_imu_clock
