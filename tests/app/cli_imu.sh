#!/bin/sh
# nfbench imu monitor / record through an IMU profile: a candump log of J1939 frames written here
# by hand from the DBC's scaling (not by the bench's encoder), one sample's frames left out.
set -u
. "$(dirname "$0")/lib.sh"
: "${NF_SOURCE_DIR:?NF_SOURCE_DIR must point to the source tree}"
profile="$NF_SOURCE_DIR/examples/imu-profiles/j1939-imu.json"
py=/usr/bin/python3

# 300 samples at 100 Hz: yaw rate 10 deg/s, roll rate -2.5 deg/s, vertical acceleration 9.81 m/s^2;
# raw = (physical - offset) / factor per the DBC. Sample 150 is lost whole.
$py - "$tmp/j1939.log" <<'PY'
import struct, sys
def rate(deg_s): return round((deg_s + 250.0) * 128.0)
def acc(m_s2): return round((m_s2 + 320.0) / 0.01)
with open(sys.argv[1], "w") as log:
    t = 1700000000.0
    for k in range(300):
        t += 0.01
        if k == 150:
            continue
        ari = struct.pack("<HHHBB", rate(0.0), rate(-2.5), rate(10.0), 0, 0)   # pitch, roll, yaw
        accs = struct.pack("<HHHBB", acc(0.0), acc(0.0), acc(9.81), 0, 0)      # lateral, longitudinal, vertical
        status = struct.pack("<HBBxxxB", k & 0xFFFF, 25 + 40, 0, k % 16)       # counter, 25 degC
        for ident, data in ((0x0CF02A80, ari), (0x0CF02D80, accs), (0x18FF1080, status)):
            log.write("(%.6f) can0 %08X#%s\n" % (t, ident, data.hex().upper()))
PY

"$NFBENCH" imu --connect "candump:$tmp/j1939.log" --profile "$profile" monitor --every 100 >"$tmp/mon.csv" 2>"$tmp/err" ||
  fail "monitor exited $?: $(cat "$tmp/err")"
head -1 "$tmp/mon.csv" | grep -q '^seq,t_s,gyro_x_deg_s,gyro_y_deg_s,gyro_z_deg_s,accel_x_m_s2' ||
  fail "monitor header: $(head -1 "$tmp/mon.csv")"
$py - "$tmp/mon.csv" >"$tmp/check" 2>&1 <<'PY' || fail "monitor rows: $(cat "$tmp/check")"
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
assert len(rows) >= 3, rows
for r in rows:
    assert abs(float(r["gyro_x_deg_s"]) + 2.5) < 1e-9, r
    assert abs(float(r["gyro_y_deg_s"])) < 1e-9, r
    assert abs(float(r["gyro_z_deg_s"]) - 10.0) < 1e-9, r
    assert abs(float(r["accel_z_m_s2"]) - 9.81) < 1e-9, r
    assert float(r["temperature_c"]) == 25.0, r
last = rows[-1]
assert last["seq"] == "299" and last["samples"] == "299" and last["dropped"] == "1", last
assert last["incomplete"] == "0" and last["unknown_frames"] == "0", last
PY

"$NFBENCH" imu --connect "candump:$tmp/j1939.log" --profile "$profile" record "$tmp/rec.csv" 2>"$tmp/err" ||
  fail "record exited $?: $(cat "$tmp/err")"
grep -q "recorded 299 samples" "$tmp/err" || fail "record summary: $(cat "$tmp/err")"
[ "$(grep -vc '^#' "$tmp/rec.csv")" -eq 300 ] || fail "record rows (header + 299): $(grep -vc '^#' "$tmp/rec.csv")"

# The native protocol joined mid-stream: an IMU at counter 1e6 (15 * 65536 + 16960), the log begins
# at sample 1000037. Rows before the first status frame (after sample 1000099) are provisional, then
# seq and t_s are the IMU's absolute ones (docs/can-imu-protocol.md §7.1).
PYTHONPATH="$NF_SOURCE_DIR/tests/hal/can" $py - "$tmp/native.log" <<'PY'
import struct, sys
from can_protocol import encode_data, frame_crc, STATUS_ID
rolling = [0] * 7
with open(sys.argv[1], "w") as log:
    for k in range(1000037, 1000300):
        t = 1700000000.0 + (k - 1000000) * 0.01
        for i, ident in enumerate(range(0x101, 0x107)):
            log.write("(%.6f) can0 %03X#%s\n" % (t, ident, encode_data(ident, 1000 * (i + 1), k, rolling[i]).hex().upper()))
            rolling[i] = (rolling[i] + 1) % 16
        if (k + 1) % 100 == 0:
            body = struct.pack("<IHB", k & 0xFFFFFFFF, 400, rolling[6] << 4)  # 25 degC, no flags
            rolling[6] = (rolling[6] + 1) % 16
            log.write("(%.6f) can0 %03X#%s\n" % (t, STATUS_ID, (body + bytes([frame_crc(STATUS_ID, body)])).hex().upper()))
PY
"$NFBENCH" imu --connect "candump:$tmp/native.log" monitor --every 1 >"$tmp/native.csv" 2>"$tmp/err" ||
  fail "native monitor exited $?: $(cat "$tmp/err")"
$py - "$tmp/native.csv" >"$tmp/check" 2>&1 <<'PY' || fail "native join rows: $(cat "$tmp/check")"
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
assert len(rows) == 263, len(rows)
for i, r in enumerate(rows):
    truth = 1000037 + i
    if r["seq_provisional"] == "1":
        assert truth <= 1000099 and int(r["seq"]) == truth - 15 * 65536, (i, r)
    else:
        assert int(r["seq"]) == truth, (i, r)
        assert abs(float(r["t_s"]) - (truth + 1) / 100.0) < 1e-6, (i, r)
last = rows[-1]
assert last["seq_provisional"] == "0" and last["resyncs"] == "0" and last["dropped"] == "0", last
assert int(last["provisional_samples"]) <= 63, last
assert last["error_frames"] == "0" and last["bad_lines"] == "0", last
PY

# The same log through the native profile's decoder numbers and counts every row as the native
# receiver did (docs/imu-profiles.md "Decoding and counting").
"$NFBENCH" imu --connect "candump:$tmp/native.log" --profile "$NF_SOURCE_DIR/examples/imu-profiles/nfbench-native.json" \
  monitor --every 1 >"$tmp/native_profile.csv" 2>"$tmp/err" || fail "native-profile monitor exited $?: $(cat "$tmp/err")"
cmp -s "$tmp/native.csv" "$tmp/native_profile.csv" ||
  fail "native profile differs from the native receiver: $(diff "$tmp/native.csv" "$tmp/native_profile.csv" | head -5)"
tail -1 "$tmp/native_profile.csv" | grep -q '^1000299,' || fail "native profile last row: $(tail -1 "$tmp/native_profile.csv")"

# Errors: one line naming the option.
if "$NFBENCH" imu --connect "can0" monitor 2>"$tmp/err"; then fail "bad --connect accepted"; fi
grep -q -- "--connect 'can0'" "$tmp/err" || fail "bad --connect message: $(cat "$tmp/err")"
if "$NFBENCH" imu --connect "candump:$tmp/j1939.log" --profile "$tmp/none.json" monitor 2>"$tmp/err"; then
  fail "missing profile accepted"
fi
grep -q -- "--profile: " "$tmp/err" || fail "missing profile message: $(cat "$tmp/err")"
[ "$(wc -l <"$tmp/err")" -eq 1 ] || fail "error is not one line: $(cat "$tmp/err")"
# A device error: the operator's sentence, then the driver's text (file and line) in parentheses.
printf '(0.0) can0 123#0011\n' >"$tmp/bad.log"
if "$NFBENCH" imu --connect "candump:$tmp/bad.log" monitor >/dev/null 2>"$tmp/err"; then fail "malformed log accepted"; fi
grep -q "^nfbench imu: error: the IMU's data could not be read: malformed frames or log lines ($tmp/bad.log:1: " \
  "$tmp/err" || fail "malformed log message: $(cat "$tmp/err")"
[ "$(wc -l <"$tmp/err")" -eq 1 ] || fail "error is not one line: $(cat "$tmp/err")"

# Nothing decodes (the native log read through the J1939 profile): a failure, with the frames that
# came named by identifier, instead of a header and exit 0.
if "$NFBENCH" imu --connect "candump:$tmp/native.log" --profile "$profile" monitor >"$tmp/none.csv" 2>"$tmp/err"; then
  fail "a log in which nothing decodes exited 0"
fi
grep -q "no sample decoded through --profile $profile from [0-9]* frames: 0 of the IMU's messages" "$tmp/err" ||
  fail "nothing-decoded message: $(cat "$tmp/err")"
grep -q "unknown frames: 0x101 ([0-9]*), 0x102 " "$tmp/err" || fail "unknown identifiers not named: $(cat "$tmp/err")"
[ "$(wc -l <"$tmp/err")" -eq 1 ] || fail "error is not one line: $(cat "$tmp/err")"
if "$NFBENCH" imu --connect "candump:$tmp/native.log" --profile "$profile" record "$tmp/none.imu" 2>"$tmp/err"; then
  fail "record of a log in which nothing decodes exited 0"
fi
grep -q "no sample decoded" "$tmp/err" || fail "record nothing-decoded message: $(cat "$tmp/err")"
# A --rate other than the profile's is refused with both values (it would be half applied: the
# decoder's dt and time stamps are the profile's).
if "$NFBENCH" imu --connect "candump:$tmp/j1939.log" --profile "$profile" --rate 200 monitor >/dev/null 2>"$tmp/err"; then
  fail "--rate 200 against a 100 Hz profile accepted"
fi
grep -q -- "--rate: 200 Hz, but the IMU profile $profile says 100 Hz" "$tmp/err" || fail "--rate message: $(cat "$tmp/err")"
"$NFBENCH" imu --connect "candump:$tmp/j1939.log" --profile "$profile" --rate 100 monitor >/dev/null 2>"$tmp/err" ||
  fail "--rate equal to the profile's refused: $(cat "$tmp/err")"
finish cli_imu
