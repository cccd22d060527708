#!/bin/sh
# nfbench run / report / reprocess as real processes: a shortened paper campaign through the
# simulated turntable over Modbus TCP and the simulated IMU over CAN frames into a real SQLite
# file; the report's rows and counts; reprocessing; refusals of bad plans and bad database files.
set -u
. "$(dirname "$0")/lib.sh"
plan="$(dirname "$0")/data/short-campaign.json"
py=/usr/bin/python3

"$NFBENCH" run --campaign "$plan" --db "$tmp/bench.db" >"$tmp/out" 2>"$tmp/err" || fail "run exited $?: $(cat "$tmp/err")"
grep -q "8 of 8 trials finished" "$tmp/out" || fail "run summary: $(cat "$tmp/out")"
grep -q "^continuous-ext " "$tmp/out" || fail "RMS table lacks continuous-ext: $(cat "$tmp/out")"

"$NFBENCH" report --db "$tmp/bench.db" --format csv >"$tmp/report.csv" || fail "report exited $?"
head -1 "$tmp/report.csv" | grep -q '^algorithm,azimuth_deg,n,rms_deg,rms_lo_deg,rms_hi_deg,mean_deg,std_deg,max_abs_deg,predicted_sigma_deg' ||
  fail "report header: $(head -1 "$tmp/report.csv")"
# 4 algorithms x (2 azimuth rows + 1 overall row), each azimuth row n=1, each overall row n=2.
[ "$(tail -n +2 "$tmp/report.csv" | wc -l)" -eq 12 ] || fail "expected 12 report rows: $(cat "$tmp/report.csv")"
[ "$(grep -Ec '^[a-z-]+,all,2,' "$tmp/report.csv")" -eq 4 ] || fail "overall rows with n=2: $(cat "$tmp/report.csv")"
[ "$(grep -Ec '^[a-z-]+,(0|90),1,' "$tmp/report.csv")" -eq 8 ] || fail "azimuth rows with n=1: $(cat "$tmp/report.csv")"

"$NFBENCH" report --db "$tmp/bench.db" --format csv --trials >"$tmp/trials.csv" || fail "report --trials exited $?"
[ "$(grep -c ',completed,' "$tmp/trials.csv")" -eq 8 ] || fail "8 completed trials expected: $(cat "$tmp/trials.csv")"
"$NFBENCH" report --db "$tmp/bench.db" --format md --out "$tmp/report.md" || fail "report md exited $?"
grep -q '^|' "$tmp/report.md" || fail "markdown report has no table"
"$NFBENCH" report --db "$tmp/bench.db" --format html --out "$tmp/report.html" || fail "report html exited $?"
grep -q '<svg' "$tmp/report.html" || fail "html report has no svg"

# --events: the stored history, read beside the events table itself (python's sqlite3): every row,
# in id order, each trial's start and its finish with the verdict the per-trial table gives it.
"$NFBENCH" report --db "$tmp/bench.db" --events >"$tmp/events.csv" || fail "report --events exited $?"
$py - "$tmp/bench.db" "$tmp/events.csv" "$tmp/trials.csv" >"$tmp/ev.txt" 2>&1 <<'PY' || fail "events: $(cat "$tmp/ev.txt")"
import csv, sqlite3, sys
db = sqlite3.connect(sys.argv[1])
rows = list(csv.DictReader(open(sys.argv[2])))
stored = db.execute("SELECT e.time_utc, t.trial_index, e.kind, e.message FROM events e "
                    "LEFT JOIN trials t ON t.id = e.trial_id ORDER BY e.id").fetchall()
assert len(rows) == len(stored), (len(rows), len(stored))
for r, (time, idx, kind, message) in zip(rows, stored):
    assert (r["time_utc"], r["trial"], r["kind"], r["message"]) == (time, "" if idx is None else str(idx + 1), kind, message), (r, time, idx, kind, message)
for t in csv.DictReader(open(sys.argv[3])):
    # --trials numbers trials as the events and the screen do, from 1.
    mine = [r["message"] for r in rows if r["trial"] == t["trial"] and r["kind"] == "trial"]
    name = "trial %s (" % t["trial"]
    assert any(m.startswith(name) and m.endswith(" started") for m in mine), (t["trial"], mine)
    assert any(m.startswith(name) and m.endswith("verdict " + t["verdict"]) for m in mine), (t["trial"], t["verdict"], mine)
PY
if "$NFBENCH" report --db "$tmp/bench.db" --events --format html 2>"$tmp/err"; then fail "--events --format html accepted"; fi
grep -q -- "--events writes csv or md" "$tmp/err" || fail "--events html message: $(cat "$tmp/err")"

# The unit under test and the operator from the command line: stored with the campaign, on every
# CSV row, under the Markdown title; an unprintable serial refused in one line naming the field.
"$NFBENCH" run --campaign "$plan" --db "$tmp/uut.db" --quiet --uut-model "FOG-3000, rev B" --uut-serial SN-0042 \
  --operator "A. Lab" >/dev/null 2>"$tmp/err" || fail "run with --uut-*: $(cat "$tmp/err")"
$py - "$tmp/uut.db" >"$tmp/uut.txt" 2>&1 <<'PY' || fail "uut columns: $(cat "$tmp/uut.txt")"
import sqlite3, sys
row = sqlite3.connect(sys.argv[1]).execute("SELECT uut_model, uut_serial, operator_name FROM campaigns").fetchall()
assert row == [("FOG-3000, rev B", "SN-0042", "A. Lab")], row
PY
"$NFBENCH" report --db "$tmp/uut.db" --format csv | tail -n +2 >"$tmp/uut.csv"
[ "$(grep -Ec ',"FOG-3000, rev B",SN-0042,A. Lab,[A-Z]+$' "$tmp/uut.csv")" -eq "$(wc -l <"$tmp/uut.csv")" ] ||
  fail "every CSV row names the unit: $(cat "$tmp/uut.csv")"
"$NFBENCH" report --db "$tmp/uut.db" --format md | grep -qx 'Unit under test: FOG-3000, rev B, serial SN-0042. Operator: A. Lab.' ||
  fail "markdown names the unit: $("$NFBENCH" report --db "$tmp/uut.db" --format md | head -4)"
if "$NFBENCH" run --campaign "$plan" --db "$tmp/uut2.db" --uut-serial "$(printf 'SN\t1')" 2>"$tmp/err"; then
  fail "a tab in the serial was accepted"
fi
[ "$(wc -l <"$tmp/err")" -eq 1 ] && grep -q "campaign.unit_under_test.serial: control character at position 2" "$tmp/err" ||
  fail "unprintable serial message: $(cat "$tmp/err")"
[ ! -e "$tmp/uut2.db" ] || fail "a refused run created its database"

# The database: integrity, one result per planned trial, raw recordings for every trial.
$py - "$tmp/bench.db" >"$tmp/db.txt" 2>&1 <<'PY' || fail "database check: $(cat "$tmp/db.txt")"
import sqlite3, sys
db = sqlite3.connect(sys.argv[1])
assert db.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
assert db.execute("PRAGMA journal_mode").fetchone()[0] == "wal"
rows = db.execute("SELECT status, COUNT(*) FROM trials WHERE derived_from_trial_id IS NULL GROUP BY status").fetchall()
assert rows == [("finished", 8)], rows
n = db.execute("SELECT COUNT(DISTINCT trial_id) FROM imu_recordings").fetchone()[0]
assert n == 8, n
PY

# Reprocess trial 3 (continuous at azimuth 0 in interleaved order, or whichever is continuous).
trial=$("$NFBENCH" report --db "$tmp/bench.db" --format csv --trials | awk -F, '$2=="continuous" {print $14; exit}')
"$NFBENCH" reprocess --db "$tmp/bench.db" --trial "$trial" --algorithm continuous-ext >"$tmp/rep.csv" 2>"$tmp/err" ||
  fail "reprocess exited $?: $(cat "$tmp/err")"
grep -q "^$trial,[0-9]*,continuous-ext," "$tmp/rep.csv" || fail "reprocess output: $(cat "$tmp/rep.csv")"
if "$NFBENCH" reprocess --db "$tmp/bench.db" --trial "$trial" --algorithm north 2>"$tmp/err"; then fail "bad algorithm accepted"; fi
grep -q -- "--algorithm 'north'" "$tmp/err" || fail "bad algorithm message: $(cat "$tmp/err")"
fixed=$("$NFBENCH" report --db "$tmp/bench.db" --format csv --trials | awk -F, '$2=="fixed" {print $14; exit}')
if "$NFBENCH" reprocess --db "$tmp/bench.db" --trial "$fixed" --algorithm continuous 2>"$tmp/err"; then
  fail "rotating algorithm on a static record accepted"
fi
grep -q "at rest" "$tmp/err" || fail "static-record message: $(cat "$tmp/err")"

# Bad plans: one line naming the field; no database written.
sed 's/"repeats": 1/"repeats": 0/' "$plan" >"$tmp/bad1.json"
sed 's/"rotation_rate_deg_s"/"rotation_speed"/' "$plan" >"$tmp/bad2.json"
for bad in bad1 bad2; do
  if "$NFBENCH" run --campaign "$tmp/$bad.json" --db "$tmp/$bad.db" >/dev/null 2>"$tmp/err"; then fail "$bad accepted"; fi
  [ "$(wc -l <"$tmp/err")" -eq 1 ] || fail "$bad: expected one stderr line: $(cat "$tmp/err")"
  [ ! -e "$tmp/$bad.db" ] || fail "$bad: a database was created"
done
grep -q "repeats" "$tmp/err" || true
"$NFBENCH" run --campaign "$tmp/bad1.json" --db "$tmp/x.db" 2>&1 | grep -q "repeats" || fail "bad1 does not name repeats"
"$NFBENCH" run --campaign "$tmp/bad2.json" --db "$tmp/x.db" 2>&1 | grep -q "rotation_speed" || fail "bad2 does not name the unknown field"

# Bad database files: refused with one line, the file unchanged.
head -c 4096 /dev/urandom >"$tmp/random.db"
cp "$tmp/random.db" "$tmp/random.copy"
$py -c "import sqlite3; c=sqlite3.connect('$tmp/other.db'); c.execute('create table t(x)'); c.commit()"
cp "$tmp/other.db" "$tmp/other.copy"
for f in random other; do
  if "$NFBENCH" run --campaign "$plan" --db "$tmp/$f.db" >/dev/null 2>"$tmp/err"; then fail "$f.db accepted"; fi
  [ "$(wc -l <"$tmp/err")" -eq 1 ] || fail "$f.db: expected one stderr line: $(cat "$tmp/err")"
  cmp -s "$tmp/$f.db" "$tmp/$f.copy" || fail "$f.db was modified"
  if "$NFBENCH" report --db "$tmp/$f.db" >/dev/null 2>&1; then fail "report on $f.db accepted"; fi
done
if "$NFBENCH" report --db "$tmp/missing.db" >/dev/null 2>"$tmp/err"; then fail "report on a missing db accepted"; fi
[ ! -e "$tmp/missing.db" ] || fail "report created a database"

finish cli_run
