#!/bin/sh
# The exported report agrees with the desktop app's screen: trials numbered from 1 with their
# attempts, the campaign's verdict banner, and the event trail an auditor follows (an abort, the
# resume). A campaign interrupted by SIGINT and resumed gives all three.
. "$(dirname "$0")/lib.sh"
py=/usr/bin/python3
plan="$NF_TEST_DATA_DIR/tiny-campaign.json"
db="$tmp/trail.db"
"$NFBENCH" run --campaign "$plan" --sim --speed 20 --db "$db" >"$tmp/run1.out" 2>&1 &
pid=$!
sleep 4
kill -INT "$pid"
wait "$pid"
rc=$?
[ "$rc" -ne 0 ] || fail "the interrupted run exited 0"
"$NFBENCH" run --campaign "$plan" --sim --speed max --db "$db" --resume >"$tmp/run2.out" 2>&1 ||
  fail "resume: $(cat "$tmp/run2.out")"
"$NFBENCH" report --db "$db" --format md >"$tmp/r.md" 2>"$tmp/err" || fail "report md: $(cat "$tmp/err")"
grep -Eq '^\*\*Campaign 1: (PASS|MARGINAL|FAIL) — [0-9]+ pass, [0-9]+ marginal, [0-9]+ fail\*\*$' "$tmp/r.md" ||
  fail "no verdict banner: $(head -5 "$tmp/r.md")"
grep -q '^| \\# | algorithm | azimuth | repeat | status | attempts |' "$tmp/r.md" || fail "trials header: $(grep '^| #' "$tmp/r.md")"
grep -q '^| 1 | ' "$tmp/r.md" || fail "trials are not numbered from 1"
grep -q '^| 0 | ' "$tmp/r.md" && fail "a trial numbered 0"
# The aborted trial ran again: two attempts.
grep -Eq '^\| [0-9]+ \| [a-z-]+ \| [0-9.]+° \| 1 \| completed \| 2 \|' "$tmp/r.md" ||
  fail "no trial with its 2 attempts: $(grep '^| [0-9]' "$tmp/r.md")"
grep -q '^## Event trail' "$tmp/r.md" || fail "no event trail"
grep -Eq '^\| [0-9T:.Z-]+ \| [0-9]+ \| abort \|' "$tmp/r.md" || fail "the abort is not in the trail: $(sed -n '/Event trail/,$p' "$tmp/r.md")"
# Oldest first, from the campaign's start through its resume to its end.
sed -n '/^## Event trail/,$p' "$tmp/r.md" | grep '^| [0-9]' >"$tmp/trail.txt"
head -1 "$tmp/trail.txt" | grep -q '| campaign | campaign started |' || fail "the trail does not open with the start: $(cat "$tmp/trail.txt")"
grep -q '| campaign | campaign resumed |' "$tmp/trail.txt" || fail "the resume is not in the trail: $(cat "$tmp/trail.txt")"
tail -1 "$tmp/trail.txt" | grep -q '| campaign | campaign completed: ' || fail "the trail does not end with the completion: $(cat "$tmp/trail.txt")"
cut -d'|' -f2 "$tmp/trail.txt" | sort -c 2>/dev/null || fail "the trail is not in time order: $(cat "$tmp/trail.txt")"

# The CSV says the same: the per-trial table numbers trials as the Markdown (and the screen) does,
# with the attempts and the database id under its own name; the summary carries the verdict.
"$NFBENCH" report --db "$db" --trials >"$tmp/t.csv" 2>"$tmp/err" || fail "report --trials: $(cat "$tmp/err")"
$py - "$tmp/t.csv" "$tmp/r.md" "$db" >"$tmp/csv-check" 2>&1 <<'PY' || fail "trials csv: $(cat "$tmp/csv-check")"
import csv, re, sqlite3, sys
rows = list(csv.DictReader(open(sys.argv[1])))
assert list(rows[0].keys())[0] == "trial" and list(rows[0].keys())[-1] == "db_trial_id", list(rows[0].keys())
md = [l.split(" | ") for l in open(sys.argv[2]) if re.match(r"^\| [0-9]+ \| [a-z-]+ \| ", l)]
md = {l[0].strip("| "): l for l in md}
db = sqlite3.connect(sys.argv[3])
for r in rows:
    m = md[r["trial"]]
    assert (m[1], m[3], m[5]) == (r["algorithm"], r["repeat"], r["attempts"]), (r, m)
    assert m[-1].strip(" |\n") == r["db_trial_id"], (r, m)
    index, attempts = db.execute("SELECT trial_index, attempts FROM trials WHERE id = ?", (int(r["db_trial_id"]),)).fetchone()
    assert (index + 1, attempts) == (int(r["trial"]), int(r["attempts"])), (r, index, attempts)
assert any(r["attempts"] == "2" for r in rows), rows
assert "0" not in [r["trial"] for r in rows], rows
PY
"$NFBENCH" report --db "$db" >"$tmp/s.csv" 2>"$tmp/err" || fail "report csv: $(cat "$tmp/err")"
word=$(sed -n 's/^\*\*Campaign 1: \([A-Z]*\) .*/\1/p' "$tmp/r.md")
head -1 "$tmp/s.csv" | grep -q ',campaign_verdict$' || fail "no campaign_verdict column: $(head -1 "$tmp/s.csv")"
[ "$(tail -n +2 "$tmp/s.csv" | grep -vc ",$word\$")" -eq 0 ] || fail "a row without the banner's $word: $(cat "$tmp/s.csv")"
"$NFBENCH" report --db "$db" --format html >"$tmp/r.html" 2>"$tmp/err" || fail "report html: $(cat "$tmp/err")"
grep -q '<p class="verdict"><b>Campaign 1: ' "$tmp/r.html" || fail "no verdict banner in the HTML"
grep -q '<h2>Event trail</h2>' "$tmp/r.html" || fail "no event trail in the HTML"
finish cli_report_trail
