#!/bin/sh
# Regression: deeply nested JSON crashed every JSON reader (SIGSEGV building a message from
# the value) and 50,000 levels printed a 100 kB message. Each reader now refuses nesting beyond
# 32 levels before going deeper (docs/input-files.md), in one short line naming file and line.
set -u
. "$(dirname "$0")/lib.sh"

# nest N OPEN CLOSE: N nested brackets as the value of "name" (a plan's message echoed it), on
# the second line so the refusal's line number is checked.
nest() { python3 -c "import sys; n=int(sys.argv[1]); print('{\"name\":\n' + sys.argv[2]*n + sys.argv[3]*n + '}')" "$@"; }
nest 100000 '[' ']' >"$tmp/deep-array.json"
nest 50000 '[' ']' >"$tmp/deep-50k.json"
# The same as a parameter's value (the parameter reader echoed it).
python3 -c "print('{\"gyro\": {\"arw_deg_rt_h\":\n' + '['*100000 + ']'*100000 + '}}')" >"$tmp/deep-param.json"
expect_refusal "$tmp/deep-param.json:2:" "nesting deeper than 32 levels" "gyro.arw_deg_rt_h" -- covariance --params "$tmp/deep-param.json"
python3 -c "print('{\"gyro\":\n' + '{\"a\":'*100000 + '1' + '}'*100000 + '}')" >"$tmp/deep-object.json"
python3 -c "print('['*33 + ']'*33)" >"$tmp/depth-33.json"

for f in deep-array deep-50k deep-object depth-33; do
  expect_refusal "$tmp/$f.json" "nesting deeper than 32 levels" -- run --campaign "$tmp/$f.json" --db "$tmp/$f.db"
  [ ! -e "$tmp/$f.db" ] || fail "$f: run created a database for a refused plan"
  expect_refusal "$tmp/$f.json" "nesting deeper than 32 levels" -- covariance --params "$tmp/$f.json"
  expect_refusal "$tmp/$f.json" "nesting deeper than 32 levels" -- turntable --connect tcp://127.0.0.1:9 --profile "$tmp/$f.json" status
  expect_refusal "$tmp/$f.json" "nesting deeper than 32 levels" -- sim-turntable --profile "$tmp/$f.json"
done
# The line of the first bracket too deep: line 2 in the files built by nest().
expect_refusal "$tmp/deep-array.json:2:" -- budget --params "$tmp/deep-array.json"

# A plan nested 32 levels deep inside an unknown field is still read far enough to name the field.
python3 -c "print('{\"name\": \"x\", \"extra\": ' + '['*30 + ']'*30 + '}')" >"$tmp/depth-31.json"
expect_refusal "$tmp/depth-31.json" "campaign.extra" "unknown field" -- run --campaign "$tmp/depth-31.json" --db "$tmp/d31.db"

# A stored plan is JSON from a file too (a damaged or edited database): refused, not crashed on.
"$NFBENCH" run --campaign "$NF_SOURCE_DIR/tests/hostile/data/tiny-campaign.json" --db "$tmp/bench.db" >/dev/null 2>&1 ||
  fail "tiny campaign did not run"
python3 - "$tmp/bench.db" <<'PY'
import sqlite3, sys
db = sqlite3.connect(sys.argv[1])
db.execute("UPDATE campaigns SET plan_json = ?", ("[" * 100000 + "]" * 100000,))
db.commit()
PY
before=$(digest "$tmp/bench.db")
expect_refusal "bench.db" "campaign 1 plan" "nesting deeper than 32 levels" -- report --db "$tmp/bench.db"
[ "$(digest "$tmp/bench.db")" = "$before" ] || fail "report changed the database it refused"

finish json_depth
