#!/bin/sh
# Regression: files the CLI writes. `imu record FILE` and `simulate-imu --out`
# deleted FILE on any error (an old recording, a symlink's target, a device node as root); an
# output over an input (`report --db b.db --out b.db`) destroyed the database with exit 0; a
# report on a full disk exited 0 with an empty file; `candump:/dev/zero` grew by 1 GB/s. Every
# output now goes through input::OutputFile (docs/input-files.md "Output files").
set -u
. "$(dirname "$0")/lib.sh"
: "${NF_SOURCE_DIR:?NF_SOURCE_DIR must point to the source tree}"
plan="$NF_SOURCE_DIR/tests/hostile/data/tiny-campaign.json"
profile="$NF_SOURCE_DIR/examples/imu-profiles/j1939-imu.json"

"$NFBENCH" run --campaign "$plan" --db "$tmp/b.db" >/dev/null 2>"$tmp/err" || fail "tiny campaign: $(cat "$tmp/err")"
db_sum=$(digest "$tmp/b.db")

# --- Outputs over inputs: refused in one line, the input byte for byte as it was. ---
ln "$tmp/b.db" "$tmp/hard.db"
ln -s "$tmp/b.db" "$tmp/soft.db"
mkdir "$tmp/sub"
for out in "$tmp/b.db" "$tmp/hard.db" "$tmp/soft.db" "$tmp/sub/../b.db" "$tmp/b.db-wal" "$tmp/b.db-shm"; do
  expect_refusal -- report --db "$tmp/b.db" --out "$out"
  grep -qF -- "--out $out: is the same file as --db" "$tmp/err" || fail "report --out $out: $(cat "$tmp/err")"
  expect_refusal "same file" -- report --db "$tmp/b.db" --format md --out "$out"
done
[ "$(digest "$tmp/b.db")" = "$db_sum" ] || fail "a refused report changed the database"
[ ! -e "$tmp/b.db-wal" ] || fail "a refused report created b.db-wal"

printf '{}\n' >"$tmp/params.json"
params_sum=$(digest "$tmp/params.json")
expect_refusal "--out $tmp/params.json" "same file as --params" -- \
  simulate-imu --params "$tmp/params.json" --duration 1 --rate 10 --out "$tmp/params.json"
[ "$(digest "$tmp/params.json")" = "$params_sum" ] || fail "simulate-imu overwrote its parameter file"

cp "$NF_SOURCE_DIR/examples/reference-params.json" "$tmp/model.json"
model_sum=$(digest "$tmp/model.json")
expect_refusal "--write-plan $tmp/model.json" "same file as --model" -- \
  design --model "$tmp/model.json" --latitude 45 --target 1 --write-plan "$tmp/model.json"
[ "$(digest "$tmp/model.json")" = "$model_sum" ] || fail "design overwrote its model"

# 300 J1939 samples (as tests/app/cli_imu.sh writes them), then a line that is not candump: the
# recording ends there.
python3 - "$tmp/j1939.log" <<'PY'
import struct, sys
def rate(deg_s): return round((deg_s + 250.0) * 128.0)
def acc(m_s2): return round((m_s2 + 320.0) / 0.01)
with open(sys.argv[1], "w") as log:
    t = 1700000000.0
    for k in range(300):
        t += 0.01
        ari = struct.pack("<HHHBB", rate(0.0), rate(-2.5), rate(10.0), 0, 0)
        accs = struct.pack("<HHHBB", acc(0.0), acc(0.0), acc(9.81), 0, 0)
        status = struct.pack("<HBBxxxB", k & 0xFFFF, 25 + 40, 0, k % 16)
        for ident, data in ((0x0CF02A80, ari), (0x0CF02D80, accs), (0x18FF1080, status)):
            log.write("(%.6f) can0 %08X#%s\n" % (t, ident, data.hex().upper()))
PY
cp "$tmp/j1939.log" "$tmp/dropout.log"
echo "the cable fell out" >>"$tmp/dropout.log"
log_sum=$(digest "$tmp/j1939.log")
expect_refusal "FILE $tmp/j1939.log" "same file as --connect candump:" -- \
  imu --connect "candump:$tmp/j1939.log" --profile "$profile" record "$tmp/j1939.log"
[ "$(digest "$tmp/j1939.log")" = "$log_sum" ] || fail "imu record overwrote the log it reads"

# --- Special files: refused, and still there afterwards (as root the old code deleted them). ---
# A device node of our own (the null device's numbers) when root can make one: never the system's
# /dev/null, which a binary without the fix would delete.
mkfifo "$tmp/fifo"
specials="$tmp/fifo"
mknod "$tmp/null" c 1 3 2>/dev/null && specials="$tmp/null $specials"
for out in $specials; do
  expect_refusal "$out" "not a regular file" -- simulate-imu --duration 1 --rate 10 --out "$out"
  expect_refusal "$out" "not a regular file" -- imu --connect "candump:$tmp/j1939.log" --profile "$profile" record "$out"
  expect_refusal "$out" "not a regular file" -- report --db "$tmp/b.db" --out "$out"
done
case $specials in "$tmp/null "*) [ -c "$tmp/null" ] || fail "the device node given as an output is gone" ;; esac
[ -p "$tmp/fifo" ] || fail "the FIFO given as an output is gone"

# --- An error keeps the old file and leaves nothing beside it. ---
mkdir "$tmp/o"
echo "an hour of recording" >"$tmp/o/rec.csv"
rec_sum=$(digest "$tmp/o/rec.csv")
printf 'not a candump line\n' >"$tmp/bad.log"
expect_refusal "$tmp/bad.log:1" "nothing recorded" -- imu --connect "candump:$tmp/bad.log" --profile "$profile" record "$tmp/o/rec.csv"
[ "$(digest "$tmp/o/rec.csv")" = "$rec_sum" ] || fail "a failed imu record changed the old recording"
expect_refusal "--rate" -- simulate-imu --duration 1 --rate 0 --out "$tmp/o/rec.csv"
[ "$(digest "$tmp/o/rec.csv")" = "$rec_sum" ] || fail "a refused simulate-imu changed the old recording"
[ "$(ls -A "$tmp/o")" = "rec.csv" ] || fail "files left beside the output: $(ls -A "$tmp/o")"

# A symlink's target is replaced whole; the link stays a link.
echo old >"$tmp/o/target.csv"
ln -s "$tmp/o/target.csv" "$tmp/o/link.csv"
"$NFBENCH" simulate-imu --duration 1 --rate 10 --out "$tmp/o/link.csv" 2>"$tmp/err" || fail "simulate-imu via a symlink: $(cat "$tmp/err")"
[ -L "$tmp/o/link.csv" ] || fail "the symlink given as --out is no longer a link"
grep -q '^# format=nfbench-imu-1' "$tmp/o/target.csv" || fail "the symlink's target was not written: $(head -2 "$tmp/o/target.csv")"

# --- A dropout keeps the samples before it, says so, and exits non-zero. ---
expect_refusal "$tmp/dropout.log:901" "partial" "holds the 300 samples" -- \
  imu --connect "candump:$tmp/dropout.log" --profile "$profile" record "$tmp/o/partial.csv"
[ "$(grep -vc '^#' "$tmp/o/partial.csv")" -eq 301 ] ||
  fail "the partial recording does not hold header + 300 rows: $(grep -vc '^#' "$tmp/o/partial.csv")"

# --- A stop signal on an open-ended recording keeps it: a FIFO that delivers 300 samples and
# then stays open, as `candump -L can0 >fifo` would between frames. ---
timeout 30 sh -c "cat '$tmp/j1939.log'; sleep 25" >"$tmp/fifo" 2>/dev/null &
writer=$!
"$NFBENCH" imu --connect "candump:$tmp/fifo" --profile "$profile" record "$tmp/o/stopped.csv" 2>"$tmp/err" &
recorder=$!
# The temporary file appears just before the stop signals are taken over; then the 300 samples
# take milliseconds.
n=0
while [ "$n" -lt 200 ] && ! ls "$tmp/o/".stopped.csv.nfbench-* >/dev/null 2>&1; do
  sleep 0.1
  n=$((n + 1))
done
sleep 1
kill -TERM "$recorder"
wait "$recorder"
rc=$?
kill "$writer" 2>/dev/null
[ "$rc" -eq 130 ] || fail "a recording stopped by SIGTERM exited $rc, not 130: $(cat "$tmp/err")"
grep -q "interrupted: the recording is partial: $tmp/o/stopped.csv holds 300 samples" "$tmp/err" ||
  fail "a recording stopped by SIGTERM: $(cat "$tmp/err")"
[ "$(grep -vc '^#' "$tmp/o/stopped.csv" 2>/dev/null)" = 301 ] || fail "the stopped recording does not hold its 300 rows"
[ "$(ls -A "$tmp/o" | grep -c nfbench-)" -eq 0 ] || fail "temporary files left: $(ls -A "$tmp/o")"

# --- A full disk: /dev/full behind stdout. ---
if [ -w /dev/full ]; then
  # (expect_refusal sends stdout to a file: these run by hand.)
  "$NFBENCH" report --db "$tmp/b.db" >/dev/full 2>"$tmp/err"
  [ $? -eq 1 ] || fail "report >/dev/full did not exit 1: $(cat "$tmp/err")"
  grep -q "No space left on device" "$tmp/err" || fail "report >/dev/full: $(cat "$tmp/err")"
  "$NFBENCH" simulate-imu --duration 1 --rate 10 --out - >/dev/full 2>"$tmp/err"
  [ $? -eq 1 ] || fail "simulate-imu --out - >/dev/full did not exit 1: $(cat "$tmp/err")"
fi

# --- candump logs: the input guard, a bounded line, pipes still read. ---
# Under a 1 GiB address-space limit: a binary without the bound would read /dev/zero into memory
# at about 1 GB/s, on a machine other jobs share.
real_nfbench=$NFBENCH
printf '#!/bin/sh\nulimit -v 1048576\nexec "%s" "$@"\n' "$real_nfbench" >"$tmp/limited"
chmod +x "$tmp/limited"
NFBENCH="$tmp/limited"
HOSTILE_TIMEOUT=20 expect_refusal /dev/zero "a character device" -- imu --connect candump:/dev/zero monitor
head -c 100000 /dev/zero >"$tmp/nul.log"
expect_refusal "$tmp/nul.log:1" "line longer than 4096 bytes" -- imu --connect "candump:$tmp/nul.log" monitor
# A FIFO fed from /dev/zero: refused at the bound, not read into memory.
# (Writers to the FIFO are bounded in time: one whose reader never came would block for ever.)
(timeout 30 sh -c "head -c 50000000 /dev/zero >'$tmp/fifo'" >/dev/null 2>&1 &)
HOSTILE_TIMEOUT=20 expect_refusal "$tmp/fifo:1" "line longer than 4096 bytes" -- imu --connect "candump:$tmp/fifo" monitor
NFBENCH=$real_nfbench
"$NFBENCH" imu --connect candump:- --profile "$profile" monitor --every 100 <"$tmp/j1939.log" >"$tmp/mon.csv" 2>"$tmp/err" ||
  fail "candump:- from a pipe: $(cat "$tmp/err")"
[ "$(tail -1 "$tmp/mon.csv" | cut -d, -f1)" = "299" ] || fail "candump:- did not read every sample: $(tail -1 "$tmp/mon.csv")"
(timeout 30 sh -c "cat '$tmp/j1939.log' >'$tmp/fifo'" >/dev/null 2>&1 &)
"$NFBENCH" imu --connect "candump:$tmp/fifo" --profile "$profile" record "$tmp/o/fifo.csv" 2>"$tmp/err" ||
  fail "candump from a FIFO: $(cat "$tmp/err")"
grep -q "recorded 300 samples" "$tmp/err" || fail "candump from a FIFO: $(cat "$tmp/err")"

finish outputs
