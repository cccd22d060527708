#!/bin/sh
# Regression: a password in a connection string, in any form libpq accepts, never reaches a
# terminal, a stored plan or an event; keyword/value connection strings are taken where the docs
# say so. No PostgreSQL server is needed: nothing listens on the port the strings name.
set -u
. "$(dirname "$0")/lib_devices.sh"
secret=Zq7hunter2
closed=$($py -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')

# no_secret WHAT FILE...: none of the files holds any part of the secret.
no_secret() {
  what=$1
  shift
  for f in "$@"; do
    if grep -q "Zq7\|hunter2" "$f"; then fail "$what: the secret reached $(basename "$f"): $(head -c 300 "$f")"; fi
  done
}

# 1. A password in every form, given to report --db and publish --to: one line, refused, not shown.
for conn in \
  "postgresql://u:$secret@127.0.0.1:$closed/db" \
  "postgres://u:p%40$secret@127.0.0.1:$closed/db" \
  "postgresql://127.0.0.1:$closed/db?password=$secret" \
  "postgresql://127.0.0.1:$closed/db?sslmode=disable&pass%77ord=$secret" \
  "host=127.0.0.1 port=$closed dbname=db password=$secret" \
  "host=127.0.0.1 port=$closed password='pa $secret' dbname=db" \
  "host=127.0.0.1 password=pa\\ $secret" \
  "postgresql://u:pa/$secret@127.0.0.1/db"; do
  expect_refusal "holds a password" -- report --db "$conn"
  no_secret "report --db '$conn'" "$tmp/out" "$tmp/err"
  expect_refusal "--to" "holds a password" -- publish --to "$conn" --schema-only
  no_secret "publish --to '$conn'" "$tmp/out" "$tmp/err"
done
for conn in "postgresql://127.0.0.1:$closed/db?sslpassword=$secret" "host=127.0.0.1 sslpassword='$secret'"; do
  expect_refusal "sslpassword" -- report --db "$conn"
  no_secret "report --db '$conn'" "$tmp/out" "$tmp/err"
  expect_refusal "--to" "sslpassword" -- publish --to "$conn" --schema-only
  no_secret "publish --to '$conn'" "$tmp/out" "$tmp/err"
done
# libpq refuses it, and its reason would quote the password's second half.
expect_refusal "it holds a password, not shown" -- report --db "host=127.0.0.1 password=pa $secret"
no_secret "an unparsable string" "$tmp/out" "$tmp/err"
# A mistyped scheme is no SQLite file: refused, the password hidden.
expect_refusal "--db 'postgresq://u:***@127.0.0.1/db'" -- report --db "postgresq://u:$secret@127.0.0.1/db"
no_secret "a mistyped scheme" "$tmp/out" "$tmp/err"

# 2. Keyword/value strings are connection strings: what fails is the connection, and a passfile
#    (accepted: libpq reads the password from it) is hidden in the message.
expect_refusal "lab store 'host=127.0.0.1" "cannot connect" -- report --db "host=127.0.0.1 port=$closed dbname=lab"
expect_refusal "cannot connect" -- publish --to "host=127.0.0.1 port=$closed dbname=lab" --schema-only
expect_refusal "cannot connect" "passfile=***" -- report --db "host=127.0.0.1 port=$closed passfile=/tmp/$secret"
no_secret "a passfile" "$tmp/out" "$tmp/err"

# 3. The plan's publish_to: a password refused without echo; a passfile run with the lab down
#    completes, and neither its output, nor the stored plan, nor the events hold the path.
mkplan() {
  $py - "$NF_SOURCE_DIR/tests/hostile/data/tiny-campaign.json" "$1" "$2" <<'PY'
import json, sys
p = json.load(open(sys.argv[1]))
p["publish_to"] = sys.argv[3]
json.dump(p, open(sys.argv[2], "w"), indent=1)
PY
}
mkplan "$tmp/pw.json" "host=127.0.0.1 port=$closed sslpassword=$secret"
expect_refusal "publish_to" "sslpassword" -- run --campaign "$tmp/pw.json" --db "$tmp/pw.db"
no_secret "publish_to with sslpassword" "$tmp/out" "$tmp/err"
[ -e "$tmp/pw.db" ] && [ "$(q "$tmp/pw.db" "select count(*) from campaigns")" != 0 ] && fail "the refused plan was stored"
mkplan "$tmp/pf.json" "host=127.0.0.1 port=$closed dbname=lab passfile=/tmp/$secret connect_timeout=2"
timeout -s KILL 120 "$NFBENCH" run --campaign "$tmp/pf.json" --db "$tmp/pf.db" >"$tmp/pf.out" 2>"$tmp/pf.err" ||
  fail "run with the lab down exited $?: $(cat "$tmp/pf.err")"
grep -q "not all published: lab store 'host=127.0.0.1 port=$closed dbname=lab passfile=\*\*\* connect_timeout=2'" \
  "$tmp/pf.err" || fail "the run's publish line: $(cat "$tmp/pf.err")"
q "$tmp/pf.db" "select plan_json from campaigns" >"$tmp/plan_json"
grep -q '"publish_to": "host=127.0.0.1 port=[0-9]* dbname=lab passfile=\*\*\* connect_timeout=2"' "$tmp/plan_json" ||
  fail "stored plan: $(cat "$tmp/plan_json")"
$py -c "import sqlite3, sys; print('\n'.join(r[0] for r in sqlite3.connect(sys.argv[1]).execute('select message from events')))" \
  "$tmp/pf.db" >"$tmp/events"
grep -q "^publish failed: lab store '.*passfile=\*\*\*" "$tmp/events" || fail "no publish event: $(cat "$tmp/events")"
no_secret "publish_to with a passfile" "$tmp/pf.out" "$tmp/pf.err" "$tmp/plan_json" "$tmp/events"
# The stored plan, redacted, still resumes as the same campaign, and reads back as a plan.
"$NFBENCH" report --db "$tmp/pf.db" >"$tmp/report.out" 2>"$tmp/report.err" || fail "report: $(cat "$tmp/report.err")"

finish hostile_secrets
