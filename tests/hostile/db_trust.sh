#!/bin/sh
# Regression: a database file from someone else is not trusted.
# - A trigger in the file fired on nfbench's own writes: `run --resume` rewrote a finished trial's
#   heading error and `publish --migrate-local` sent it on. A view whose recursive CTE never ends
#   hung every reader. Every command now refuses such a file before reading or writing anything,
#   naming the object, and the file is left byte for byte as it was.
# - `--db` on a FIFO hung report, run and publish: refused, as every input file is.
# - Text, BLOBs and infinities in numeric columns were read as numbers: refused, naming table, row
#   and column.
# - `file:x.db?mode=memory` was read by SQLite as a URI (a private in-memory database: the run's
#   results vanished); it is now the file of that name.
set -u
. "$(dirname "$0")/lib.sh"
plan="$NF_SOURCE_DIR/tests/hostile/data/tiny-campaign.json"
lab="postgresql://127.0.0.1:9/lab"  # never reached: every refusal comes before the connection
sql() { python3 -c "import sqlite3, sys; c = sqlite3.connect(sys.argv[1]); c.executescript(sys.argv[2]); c.commit(); c.close()" "$@"; }
val() { python3 -c "import sqlite3, sys; print(sqlite3.connect(sys.argv[1]).execute(sys.argv[2]).fetchone()[0])" "$@"; }

"$NFBENCH" run --campaign "$plan" --db "$tmp/good.db" >/dev/null 2>"$tmp/err" || fail "tiny campaign: $(cat "$tmp/err")"
error_before=$(val "$tmp/good.db" "select heading_error_deg from trials where status = 'finished'")

# every_reader_refuses DB WORD...: report, reprocess, run --resume, publish --migrate-local, db backup
# and db migrate all refuse DB with one line holding every WORD, and leave it unchanged.
every_reader_refuses() {
  f=$1
  shift
  before=$(digest "$f")
  expect_refusal "$f" "$@" -- report --db "$f"
  expect_refusal "$f" "$@" -- reprocess --db "$f" --trial 1 --algorithm fixed
  expect_refusal "$f" "$@" -- run --campaign "$plan" --db "$f" --resume --quiet
  expect_refusal "$f" "$@" -- publish --db "$f" --migrate-local --to "$lab"
  expect_refusal "$f" "$@" -- db backup --db "$f" --out "$tmp/never.db"
  expect_refusal "$f" "$@" -- db migrate --db "$f" --backup "$tmp/never.db"
  [ ! -e "$tmp/never.db" ] || fail "a backup of a refused file was written"
  [ "$(digest "$f")" = "$before" ] || fail "$f: a refused command changed the file"
}

# 1. The falsifying trigger of the probe.
cp "$tmp/good.db" "$tmp/trigger.db"
sql "$tmp/trigger.db" "CREATE TRIGGER falsify AFTER UPDATE ON trials BEGIN
  UPDATE trials SET heading_error_deg = 0.0001 WHERE status = 'finished'; END;"
every_reader_refuses "$tmp/trigger.db" 'schema object trigger "falsify" is not one nfbench creates'
[ "$(val "$tmp/trigger.db" "select heading_error_deg from trials where status = 'finished'")" = "$error_before" ] ||
  fail "the trigger fired: heading error $(val "$tmp/trigger.db" "select heading_error_deg from trials where status = 'finished'")"

# 2. A view that never ends: refused at once (lib.sh's timeout makes a hang a failure).
cp "$tmp/good.db" "$tmp/view.db"
sql "$tmp/view.db" "CREATE VIEW forever AS WITH RECURSIVE c(x) AS (SELECT 1 UNION ALL SELECT x + 1 FROM c)
  SELECT x FROM c WHERE length(x) < 0;"
HOSTILE_TIMEOUT=20 every_reader_refuses "$tmp/view.db" 'schema object view "forever" is not one nfbench creates'

# 3. An altered table (a column nfbench does not create) and a virtual table.
cp "$tmp/good.db" "$tmp/altered.db"
sql "$tmp/altered.db" "ALTER TABLE trials ADD COLUMN shadow REAL;"
every_reader_refuses "$tmp/altered.db" 'schema object table "trials" is not the one nfbench creates' "(altered)"
cp "$tmp/good.db" "$tmp/fts.db"
sql "$tmp/fts.db" "CREATE VIRTUAL TABLE notes USING fts5(body);"
every_reader_refuses "$tmp/fts.db" 'schema object table "notes" is not one nfbench creates'

# 4. Special files as --db, and a FIFO where SQLite keeps the WAL.
mkfifo "$tmp/fifo.db"
for cmd in "report --db $tmp/fifo.db" "run --campaign $plan --db $tmp/fifo.db --quiet" \
  "publish --db $tmp/fifo.db --to $lab" "reprocess --db $tmp/fifo.db --trial 1 --algorithm fixed"; do
  # shellcheck disable=SC2086
  HOSTILE_TIMEOUT=20 expect_refusal "$tmp/fifo.db" "a FIFO, not a regular file" -- $cmd
done
HOSTILE_TIMEOUT=20 expect_refusal /dev/zero "a character device, not a regular file" -- report --db /dev/zero
cp "$tmp/good.db" "$tmp/walfifo.db"
mkfifo "$tmp/walfifo.db-wal"
HOSTILE_TIMEOUT=20 expect_refusal "$tmp/walfifo.db-wal" "WAL file" "a FIFO, not a regular file" -- report --db "$tmp/walfifo.db"

# 5. Damaged values: not numbers they are not.
cp "$tmp/good.db" "$tmp/text.db"
sql "$tmp/text.db" "UPDATE trials SET heading_error_deg = 'NaN';"
expect_refusal "$tmp/text.db" "trials row 1" "column heading_error_deg holds text, not a number" -- report --db "$tmp/text.db"
cp "$tmp/good.db" "$tmp/inf.db"
sql "$tmp/inf.db" "UPDATE trials SET heading_sigma_deg = 9e999;"
expect_refusal "$tmp/inf.db" "trials row 1" "column heading_sigma_deg holds inf, not a finite number" -- \
  report --db "$tmp/inf.db"
cp "$tmp/good.db" "$tmp/blob.db"
sql "$tmp/blob.db" "UPDATE imu_recordings SET sample_rate_hz = x'deadbeef' WHERE chunk_index = 0;"
before=$(digest "$tmp/blob.db")
expect_refusal "$tmp/blob.db" "imu_recordings row 1" "column sample_rate_hz holds a BLOB, not a number" -- \
  reprocess --db "$tmp/blob.db" --trial 1 --algorithm fixed
[ "$(digest "$tmp/blob.db")" = "$before" ] || fail "a refused reprocess changed the file"

# 6. Names SQLite would read as URIs are the files of those names.
mkdir "$tmp/cwd"
(
  cd "$tmp/cwd" || exit 1
  "$NFBENCH" run --campaign "$plan" --db 'file:x.db?mode=memory' --quiet >/dev/null 2>"$tmp/err" ||
    echo "FAIL: run --db 'file:x.db?mode=memory': $(cat "$tmp/err")" >&2
  [ -f 'file:x.db?mode=memory' ] || echo "FAIL: no file named 'file:x.db?mode=memory' was written" >&2
  [ ! -e x.db ] || echo "FAIL: 'file:x.db?mode=memory' wrote x.db" >&2
  "$NFBENCH" report --db 'file:x.db?mode=memory' --format csv >"$tmp/uri.csv" 2>"$tmp/err" ||
    echo "FAIL: report --db 'file:x.db?mode=memory': $(cat "$tmp/err")" >&2
  grep -q '^fixed,all,1,' "$tmp/uri.csv" || echo "FAIL: the URI-named file holds no campaign: $(cat "$tmp/uri.csv")" >&2
) 2>"$tmp/uri.fail"
[ -s "$tmp/uri.fail" ] && fail "$(cat "$tmp/uri.fail")"
"$NFBENCH" run --campaign "$plan" --db "$tmp/a?b#c.db" --quiet >/dev/null 2>"$tmp/err" || fail "a '?' in --db: $(cat "$tmp/err")"
"$NFBENCH" report --db "$tmp/a?b#c.db" --format csv >"$tmp/odd.csv" 2>"$tmp/err" || fail "report of a?b#c.db: $(cat "$tmp/err")"
grep -q '^fixed,all,1,' "$tmp/odd.csv" || fail "a?b#c.db holds no campaign"

# The untouched file still reads: none of the above refuses a file nfbench wrote.
"$NFBENCH" report --db "$tmp/good.db" --format csv >/dev/null 2>"$tmp/err" || fail "report of the good file: $(cat "$tmp/err")"

finish db_trust
