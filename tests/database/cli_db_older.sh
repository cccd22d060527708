#!/bin/sh
# An older database from the command line, for every older schema version the migrations know:
# `nfbench report` (a reader) reads it through a private migrated copy, says so once on stderr and
# leaves the file byte for byte as it was; `publish` refuses a copy; `db migrate` upgrades the file
# in place after a backup of it as it was, and then has nothing more to do.
. "$(dirname "$0")/../app/lib.sh"
: "${NF_OLDER_SCHEMA_TOOL:?NF_OLDER_SCHEMA_TOOL must point to older_schema_tool}"
: "${NF_DEMO_PLAN:?NF_DEMO_PLAN must point to examples/demo-campaign.json}"
current=$("$NF_OLDER_SCHEMA_TOOL" --current) || exit 1
digest() { cat "$1" "$1-wal" 2>/dev/null | sha256sum; }
k=1
while [ "$k" -lt "$current" ]; do
  db="$tmp/v$k.db"
  "$NF_OLDER_SCHEMA_TOOL" "$db" "$k" "$NF_DEMO_PLAN" wal || fail "v$k: cannot write the file"
  before=$(digest "$db")
  "$NFBENCH" report --db "$db" --trials >"$tmp/out" 2>"$tmp/err" || fail "v$k: report exit $?: $(cat "$tmp/err")"
  [ "$(grep -c "read through a private copy migrated to $current" "$tmp/err")" -eq 1 ] ||
    fail "v$k: the copy is not said once: $(cat "$tmp/err")"
  grep -q "^nfbench report: note: database '$db' has schema version $k: " "$tmp/err" ||
    fail "v$k: the note does not name the file and its version: $(cat "$tmp/err")"
  grep -q "fixed" "$tmp/out" || fail "v$k: the report has no trial: $(cat "$tmp/out")"
  [ "$(digest "$db")" = "$before" ] || fail "v$k: report changed the file"
  # The lab store takes the file's own rows: a migrated copy would make up global ids (before v5).
  "$NFBENCH" publish --db "$db" --to postgresql://127.0.0.1:9/lab >/dev/null 2>"$tmp/err" &&
    fail "v$k: publish read a migrated copy"
  grep -q "publishing takes the file itself at version $current, not a migrated copy" "$tmp/err" ||
    fail "v$k: publish refusal: $(cat "$tmp/err")"
  [ "$(digest "$db")" = "$before" ] || fail "v$k: publish changed the file"

  "$NFBENCH" db migrate --db "$db" >"$tmp/out" 2>"$tmp/err" || fail "v$k: db migrate exit $?: $(cat "$tmp/err")"
  [ "$(cat "$tmp/out")" = "migrated $db from schema version $k to $current; the file as it was is $db.schema-$k.bak" ] ||
    fail "v$k: db migrate said: $(cat "$tmp/out")"
  "$NFBENCH" report --db "$db" --trials >"$tmp/after" 2>"$tmp/err" || fail "v$k: report after migrate: $(cat "$tmp/err")"
  [ -s "$tmp/err" ] && fail "v$k: a migrated file still said something: $(cat "$tmp/err")"
  "$NFBENCH" report --db "$db.schema-$k.bak" --trials >"$tmp/backup" 2>"$tmp/err" ||
    fail "v$k: report of the backup: $(cat "$tmp/err")"
  grep -q "has schema version $k: read through a private copy" "$tmp/err" || fail "v$k: the backup is not at v$k"
  cmp -s "$tmp/after" "$tmp/backup" || fail "v$k: the migrated file and its backup report differently"
  "$NFBENCH" db migrate --db "$db" >"$tmp/out" 2>&1 || fail "v$k: a second db migrate failed: $(cat "$tmp/out")"
  [ "$(cat "$tmp/out")" = "$db: schema version $current already, nothing to do" ] || fail "v$k: again: $(cat "$tmp/out")"
  [ "$(find "$tmp" -name "v$k.db.schema-*" | wc -l)" -eq 1 ] || fail "v$k: a second backup was made"
  k=$((k + 1))
done
# A backup name that exists is never overwritten, and the file is then left as it was.
"$NF_OLDER_SCHEMA_TOOL" "$tmp/keep.db" 1 "$NF_DEMO_PLAN" || fail "cannot write keep.db"
echo keep >"$tmp/keep.bak"
before=$(digest "$tmp/keep.db")
"$NFBENCH" db migrate --db "$tmp/keep.db" --backup "$tmp/keep.bak" >/dev/null 2>"$tmp/err" &&
  fail "migrated over an existing backup"
grep -q "'$tmp/keep.bak' exists; a backup never overwrites a file" "$tmp/err" || fail "backup refusal: $(cat "$tmp/err")"
[ "$(cat "$tmp/keep.bak")" = keep ] || fail "the existing backup was overwritten"
[ "$(digest "$tmp/keep.db")" = "$before" ] || fail "keep.db changed"
finish cli_db_older
