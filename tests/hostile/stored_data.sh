#!/bin/sh
# Regression: what the database holds is not taken for what it is not. A NULL
# heading error (a damaged or edited file) was reported as 0 with verdict pass; an unknown value
# in a recording's encoding column was not checked. Now the NULL reads as "no heading error"
# (verdict fail, left out of the statistics) and the encoding is refused, naming database, trial
# and chunk, with nothing stored changed or lost.
set -u
. "$(dirname "$0")/lib.sh"
plan="$NF_SOURCE_DIR/tests/hostile/data/tiny-campaign.json"

"$NFBENCH" run --campaign "$plan" --db "$tmp/bench.db" >/dev/null 2>"$tmp/err" || fail "tiny campaign: $(cat "$tmp/err")"
sql() { python3 -c "import sqlite3, sys; c = sqlite3.connect(sys.argv[1]); c.execute(sys.argv[2]); c.commit(); c.close()" "$tmp/bench.db" "$1"; }

cp "$tmp/bench.db" "$tmp/null.db"
python3 -c "import sqlite3, sys; c = sqlite3.connect(sys.argv[1]); c.execute('UPDATE trials SET heading_error_deg = NULL'); c.commit()" "$tmp/null.db"
"$NFBENCH" report --db "$tmp/null.db" --format csv --trials >"$tmp/trials.csv" 2>"$tmp/err" || fail "report --trials: $(cat "$tmp/err")"
row=$(grep ',completed,' "$tmp/trials.csv")
[ "$(echo "$row" | cut -d, -f9)" = "" ] || fail "a NULL heading error is reported as a number: $row"
[ "$(echo "$row" | cut -d, -f13)" = "fail" ] || fail "a NULL heading error does not fail: $row"
"$NFBENCH" report --db "$tmp/null.db" --format csv >"$tmp/report.csv" 2>"$tmp/err" || fail "report: $(cat "$tmp/err")"
# fixed,all: n 0 (no heading error to take statistics of), rms empty, n_fail 1.
all=$(grep '^fixed,all,' "$tmp/report.csv")
[ "$(echo "$all" | cut -d, -f3)" = "0" ] || fail "the trial without a heading error counts in n: $all"
[ "$(echo "$all" | cut -d, -f4)" = "" ] || fail "an RMS from no heading error: $all"
[ "$(echo "$all" | cut -d, -f15)" = "1" ] || fail "n_fail is not 1: $all"
"$NFBENCH" report --db "$tmp/null.db" --format md --trials >"$tmp/report.md" 2>"$tmp/err" || fail "report md: $(cat "$tmp/err")"
# Numbered from 1 as the screen numbers trials; the database's trial id is the last column.
grep -q '^| 1 | fixed | .* | completed | .* | — | .* | fail | 1 |$' "$tmp/report.md" ||
  fail "markdown trial row does not show a missing error that fails: $(grep '^| 1 |' "$tmp/report.md")"

trials_before=$(python3 -c "import sqlite3, sys; print(sqlite3.connect(sys.argv[1]).execute('SELECT count(*) FROM trials').fetchone()[0])" "$tmp/bench.db")
sql "UPDATE imu_recordings SET encoding = 7 WHERE chunk_index = 0"
before=$(digest "$tmp/bench.db")
expect_refusal "database '$tmp/bench.db'" "trial 1 recording chunk 0" "encoding column 7" -- \
  reprocess --db "$tmp/bench.db" --trial 1 --algorithm fixed
[ "$(digest "$tmp/bench.db")" = "$before" ] || fail "a refused reprocess changed the database"
trials_after=$(python3 -c "import sqlite3, sys; print(sqlite3.connect(sys.argv[1]).execute('SELECT count(*) FROM trials').fetchone()[0])" "$tmp/bench.db")
[ "$trials_after" = "$trials_before" ] || fail "trials $trials_before -> $trials_after after refused reprocesses"
# Put right, the same trial reprocesses: the refusal was about the column, not the data.
sql "UPDATE imu_recordings SET encoding = 1"
"$NFBENCH" reprocess --db "$tmp/bench.db" --trial 1 --algorithm fixed >/dev/null 2>"$tmp/err" ||
  fail "reprocess with encoding 1: $(cat "$tmp/err")"

finish stored_data
