#!/bin/sh
# Crash safety: kill -9 a running `nfbench run` at seeded random moments, then resume until done:
# every planned trial is finished exactly once (none lost, none duplicated) and the database
# passes PRAGMA integrity_check.
set -u
. "$(dirname "$0")/lib.sh"
plan="$(dirname "$0")/data/crash-campaign.json"  # 48 trials
db="$tmp/crash.db"
py=/usr/bin/python3

has_campaign() {
  [ -e "$db" ] && $py -c "import sqlite3,sys; c=sqlite3.connect('$db'); sys.exit(0 if c.execute('select count(*) from campaigns').fetchone()[0] else 1)" 2>/dev/null
}
completed() {
  $py -c "import sqlite3,sys; c=sqlite3.connect('$db'); sys.exit(0 if c.execute(\"select count(*) from campaigns where status='completed'\").fetchone()[0] else 1)" 2>/dev/null
}

# Kill delays in seconds, from a fixed seed (awk's rand is deterministic for a given srand).
# The campaign runs paced at 300 x wall time (48 trials of ~60 s: about 10 s a run), so the kills
# land inside it whatever the machine's speed at `max`.
delays=$(awk 'BEGIN { srand(20261213); for (i = 0; i < 4; i++) printf "%.2f ", 0.3 + 4.0 * rand() }')
kills=0
for d in $delays; do
  if has_campaign; then resume=--resume; else resume=; fi
  "$NFBENCH" run --campaign "$plan" --db "$db" --quiet --speed 300 $resume >/dev/null 2>"$tmp/err" &
  pid=$!
  sleep "$d"
  if kill -9 "$pid" 2>/dev/null; then kills=$((kills + 1)); fi
  wait "$pid" 2>/dev/null
  if completed; then break; fi
done
echo "killed $kills runs (delays $delays)"
[ "$kills" -ge 2 ] || fail "only $kills runs were killed mid-campaign (delays: $delays)"

if ! completed; then
  if has_campaign; then resume=--resume; else resume=; fi
  "$NFBENCH" run --campaign "$plan" --db "$db" --quiet $resume >"$tmp/out" 2>"$tmp/err" ||
    fail "final run exited $?: $(cat "$tmp/err")"
fi

$py - "$db" >"$tmp/db.txt" 2>&1 <<'PY' || fail "after $kills kills: $(cat "$tmp/db.txt")"
import sqlite3, sys
db = sqlite3.connect(sys.argv[1])
assert db.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
campaigns = db.execute("SELECT id, status FROM campaigns").fetchall()
assert len(campaigns) == 1 and campaigns[0][1] == "completed", campaigns
per_index = db.execute("SELECT trial_index, COUNT(*), SUM(status = 'finished') FROM trials "
                       "WHERE derived_from_trial_id IS NULL GROUP BY trial_index ORDER BY trial_index").fetchall()
assert [r[0] for r in per_index] == list(range(48)), per_index
assert all(r[1] == 1 and r[2] == 1 for r in per_index), per_index
# Every finished trial has its whole raw recording and series (written in one transaction).
for (tid,) in db.execute("SELECT id FROM trials WHERE status = 'finished'"):
    n = db.execute("SELECT COALESCE(SUM(sample_count), 0) FROM imu_recordings WHERE trial_id = ?", (tid,)).fetchone()[0]
    s = db.execute("SELECT COUNT(*) FROM trial_series WHERE trial_id = ?", (tid,)).fetchone()[0]
    assert n > 5000 and s == 40, (tid, n, s)
PY
finish cli_run_crash
