#!/bin/sh
# The exported report agrees with the desktop app's screen: trials numbered from 1 with their
# attempts, the campaign's verdict banner, and the event trail an auditor follows (an abort, the
# resume). A campaign interrupted by SIGINT and resumed gives all three.
. "$(dirname "$0")/lib.sh"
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
"$NFBENCH" report --db "$db" --format html >"$tmp/r.html" 2>"$tmp/err" || fail "report html: $(cat "$tmp/err")"
grep -q '<p class="verdict"><b>Campaign 1: ' "$tmp/r.html" || fail "no verdict banner in the HTML"
grep -q '<h2>Event trail</h2>' "$tmp/r.html" || fail "no event trail in the HTML"
finish cli_report_trail
