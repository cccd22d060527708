#!/bin/sh
# Regression: messages that named neither file nor field reached the operator. Each now says
# which file (and field, line or option) in operator words, in one line. Where a database is
# involved, a refused command leaves it byte for byte as it was, and a reader never creates one.
set -u
. "$(dirname "$0")/lib.sh"

# "[json.exception.out_of_range.406] number overflow parsing '1e400'"
printf '{\n  "gyro": {"arw_deg_rt_h": 1e400}\n}\n' >"$tmp/overflow.json"
expect_refusal "$tmp/overflow.json:2:" "gyro.arw_deg_rt_h" "1e400" "beyond the range of a double" -- covariance --params "$tmp/overflow.json"
sed 's/"repeats": 1/"repeats": 1e400/' "$NF_SOURCE_DIR/tests/hostile/data/tiny-campaign.json" >"$tmp/plan.json"
expect_refusal "$tmp/plan.json:10:" "repeats" "beyond the range of a double" -- run --campaign "$tmp/plan.json" --db "$tmp/run.db"
sed 's/"unit_id": 1,/"unit_id": -1e999,/' "$NF_SOURCE_DIR/hal/modbus/profiles/default.json" >"$tmp/profile.json"
expect_refusal "$tmp/profile.json:3:" "unit_id" "beyond the range of a double" -- sim-turntable --profile "$tmp/profile.json"
# Invalid JSON names line and column (and the field it was in).
printf '{\n  "gyro": {"arw_deg_rt_h": 0.01,}\n}\n' >"$tmp/broken.json"
expect_refusal "$tmp/broken.json:2:" "invalid JSON" -- budget --params "$tmp/broken.json"
: >"$tmp/empty.json"
expect_refusal "$tmp/empty.json" "empty, not JSON" -- budget --params "$tmp/empty.json"

# Echoed values are cut short: a 1 MB string in a field is not printed back whole.
python3 -c "print('{\"gyro\": {\"arw_deg_rt_h\": \"' + 'x' * 1000000 + '\"}}')" >"$tmp/long.json"
expect_refusal "$tmp/long.json" "gyro.arw_deg_rt_h must be a number" -- budget --params "$tmp/long.json"
python3 -c "print('{\"' + 'k' * 1000000 + '\": 1}')" >"$tmp/longkey.json"
expect_refusal "$tmp/longkey.json" "unknown section" -- budget --params "$tmp/longkey.json"
python3 - "$NF_SOURCE_DIR/tests/hostile/data/tiny-campaign.json" "$tmp/longalg.json" <<'PY'
import json, sys
plan = json.load(open(sys.argv[1]))
plan["algorithms"] = ["a" * 1000000]
json.dump(plan, open(sys.argv[2], "w"))
PY
expect_refusal "$tmp/longalg.json" "campaign.algorithms[0]" -- run --campaign "$tmp/longalg.json" --db "$tmp/run.db"

# "--db ''" -> "cannot switch to WAL mode": the empty name is refused as such, for every command.
expect_refusal "database ''" "file name is empty" -- run --campaign "$NF_SOURCE_DIR/tests/hostile/data/tiny-campaign.json" --db ''
expect_refusal "database ''" "file name is empty" -- report --db ''
expect_refusal "database ''" "file name is empty" -- reprocess --db '' --trial 1 --algorithm fixed

# reprocess (and report) on a 0-byte file initialised it as a new database: refused, left empty.
: >"$tmp/zero.db"
expect_refusal "zero.db" "empty, not an nfbench database" -- reprocess --db "$tmp/zero.db" --trial 1 --algorithm fixed
[ ! -s "$tmp/zero.db" ] || fail "reprocess wrote into an empty file"
[ ! -e "$tmp/zero.db-wal" ] || fail "reprocess created a WAL file next to an empty file"
expect_refusal "zero.db" "empty, not an nfbench database" -- report --db "$tmp/zero.db"
[ ! -s "$tmp/zero.db" ] || fail "report wrote into an empty file"
# An SQLite file with no schema is no nfbench database either, for a reader.
python3 -c "import sqlite3, sys; c = sqlite3.connect(sys.argv[1]); c.execute('CREATE TABLE t (x)'); c.execute('DROP TABLE t'); c.commit(); c.close()" "$tmp/noschema.db"
before=$(digest "$tmp/noschema.db")
expect_refusal "noschema.db" "not an nfbench database" -- reprocess --db "$tmp/noschema.db" --trial 1 --algorithm fixed
[ "$(digest "$tmp/noschema.db")" = "$before" ] || fail "reprocess changed an SQLite file without a schema"

finish messages
