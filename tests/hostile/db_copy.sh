#!/bin/sh
# Regression: after a run, the .db file alone is the whole database. With a read-only reader
# open during the run (the desktop app's results panel, a report), the runner's close was not the
# last one, SQLite did not checkpoint, and the reader (which cannot) closed last: every campaign of
# the run stayed in the -wal file, and a copy of the .db alone lost it. Now the writer checkpoints
# (TRUNCATE) at every clean close. Each kind of exit of `nfbench run` (clean end, SIGINT, SIGTERM
# mid-run) is followed by a copy of the .db ONLY, whose every campaign must read back exactly as
# the original does. `nfbench db backup`, taken mid-run, is a consistent self-contained copy and
# never overwrites a file.
set -u
. "$(dirname "$0")/lib_devices.sh"
db="$tmp/bench.db"
plan "$tmp/short.json" '{}'

# The reader: opened read-only before the run, one read (fully stepped, so no read transaction
# stays open), held until released, closed after the runner has exited.
cat >"$tmp/holder.py" <<'PY'
import os, sqlite3, sys, time
db = sys.argv[1]
c = sqlite3.connect("file:%s?mode=ro" % db, uri=True)
c.execute("select count(*) from sqlite_master").fetchall()
open(db + ".holding", "w").close()
while not os.path.exists(db + ".release"):
    time.sleep(0.05)
c.close()
PY

# every_campaign_reads_back COPY WHAT: each campaign of the original, read from COPY, gives the
# same per-trial report as from the original.
every_campaign_reads_back() {
  n=$(q "$db" "select count(*) from campaigns")
  [ "$n" -ge 1 ] || fail "$2: the original has no campaign"
  id=1
  while [ "$id" -le "$n" ]; do
    "$NFBENCH" report --db "$db" --campaign "$id" --format csv --trials >"$tmp/orig.csv" 2>"$tmp/err" ||
      fail "$2: report of campaign $id from the original: $(cat "$tmp/err")"
    if "$NFBENCH" report --db "$1" --campaign "$id" --format csv --trials >"$tmp/copy.csv" 2>"$tmp/err"; then
      cmp -s "$tmp/orig.csv" "$tmp/copy.csv" || fail "$2: campaign $id reads differently from the .db alone"
    else
      fail "$2: campaign $id is not in the .db alone: $(cat "$tmp/err")"
    fi
    id=$((id + 1))
  done
  echo "$2: $n campaign(s) read back from the .db alone"
}

# exit_case NAME SIGNAL EXPECTED_RC: a run with the reader held open, stopped by SIGNAL once a trial
# has finished and the next is running (none: it runs to its end), then the .db copied alone.
exit_case() {
  name=$1 sig=$2 want=$3
  rm -f "$db.holding" "$db.release"
  $py "$tmp/holder.py" "$db" &
  holder=$!
  wait_for_file() { i=0; while [ ! -e "$1" ] && [ "$i" -lt 400 ]; do i=$((i + 1)); sleep 0.05; done; }
  wait_for_file "$db.holding"
  [ -e "$db.holding" ] || fail "$name: the reader did not open"
  before=$(q "$db" "select count(*) from campaigns")
  if [ "$sig" = none ]; then
    "$NFBENCH" run --campaign "$tmp/short.json" --db "$db" --quiet >/dev/null 2>"$tmp/$name.err"
    rc=$?
  else
    "$NFBENCH" run --campaign "$tmp/short.json" --db "$db" --quiet --speed 20 >/dev/null 2>"$tmp/$name.err" &
    pid=$!
    i=0
    until [ "$(q "$db" "select count(*) from campaigns")" -gt "$before" ] 2>/dev/null &&
      [ "$(q "$db" "select count(*) from trials t join campaigns c on c.id = t.campaign_id
            where c.id = (select max(id) from campaigns) and t.status = 'finished'")" -ge 1 ] 2>/dev/null &&
      [ "$(q "$db" "select count(*) from trials where status = 'running'")" = 1 ] 2>/dev/null; do
      i=$((i + 1))
      if [ "$i" -gt 1200 ]; then
        fail "$name: never had a finished and a running trial: $(cat "$tmp/$name.err")"
        break
      fi
      sleep 0.05
    done
    if [ "$name" = sigint ]; then
      # A copy taken while the campaign runs: consistent, self-contained, never over a file.
      "$NFBENCH" db backup --db "$db" --out "$tmp/live.db" >"$tmp/backup.out" 2>"$tmp/backup.err" ||
        fail "db backup mid-run: $(cat "$tmp/backup.err")"
      [ ! -e "$tmp/live.db-wal" ] || fail "db backup left a -wal beside the copy"
      [ "$(od -An -tu1 -j18 -N2 "$tmp/live.db" | tr -s ' ')" = " 1 1" ] ||
        fail "the backup's header is not in rollback-journal mode: $(od -An -tu1 -j18 -N2 "$tmp/live.db")"
      mkdir "$tmp/alone" && cp "$tmp/live.db" "$tmp/alone/live.db"
      "$NFBENCH" report --db "$tmp/alone/live.db" --format csv --trials >"$tmp/live.csv" 2>"$tmp/err" ||
        fail "the mid-run backup does not read on its own: $(cat "$tmp/err")"
      grep -q ',completed,' "$tmp/live.csv" || fail "the mid-run backup has no finished trial: $(head -3 "$tmp/live.csv")"
      before_backup=$(digest "$tmp/live.db")
      expect_refusal "$tmp/live.db" "exists" "never overwrites" -- db backup --db "$db" --out "$tmp/live.db"
      [ "$(digest "$tmp/live.db")" = "$before_backup" ] || fail "a refused backup changed the existing file"
    fi
    kill "-$sig" "$pid"
    wait "$pid"
    rc=$?
  fi
  [ "$rc" = "$want" ] || fail "$name: exit $rc, expected $want: $(cat "$tmp/$name.err")"
  touch "$db.release"
  wait "$holder"
  mkdir -p "$tmp/$name"
  cp "$db" "$tmp/$name/copy.db"  # the .db ONLY: no -wal, no -shm
  every_campaign_reads_back "$tmp/$name/copy.db" "$name"
}

"$NFBENCH" run --campaign "$tmp/short.json" --db "$db" --quiet >/dev/null 2>"$tmp/err" || fail "first run: $(cat "$tmp/err")"
exit_case clean none 0
exit_case sigint INT 4
exit_case sigterm TERM 4
[ "$(q "$db" "select count(*) from campaigns")" = 4 ] || fail "expected 4 campaigns, got $(q "$db" "select count(*) from campaigns")"

finish db_copy
