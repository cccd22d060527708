# Shared by the device-side hostile tests: lib.sh (NFBENCH, scratch directory, failure
# counter) plus a monotonic clock, SQL queries and a one-line check of error output.
. "$(dirname "$0")/lib.sh"
py=/usr/bin/python3
data="${NF_SOURCE_DIR:-$(dirname "$0")/../..}/tests/app/data"
now() { $py -c 'import time; print("%.3f" % time.monotonic())'; }
elapsed() { $py -c "import sys; print('%.3f' % (float(sys.argv[2]) - float(sys.argv[1])))" "$1" "$2"; }
# lt A B: true when A < B (decimals).
lt() { $py -c "import sys; sys.exit(0 if float(sys.argv[1]) < float(sys.argv[2]) else 1)" "$1" "$2"; }
q() { $py -c "import sqlite3,sys; c=sqlite3.connect(sys.argv[1]); r=c.execute(sys.argv[2]).fetchone(); print('' if r is None else r[0])" "$@"; }
# one_line FILE WHAT: FILE holds exactly one line.
one_line() { [ "$(wc -l <"$1")" -eq 1 ] || fail "$2: expected one line of error, got: $(cat "$1")"; }
# wait_for FILE PATTERN SECONDS: until the pattern shows in the file (false on timeout).
wait_for() {
  i=0
  while ! grep -q "$2" "$1" 2>/dev/null; do
    i=$((i + 1))
    [ "$i" -gt $(($3 * 20)) ] && return 1
    sleep 0.05
  done
  return 0
}
# plan FILE JSON-PATCH: the short test campaign with top-level fields replaced (python dict text).
plan() {
  $py - "$data/short-campaign.json" "$1" "$2" <<'PY'
import json, sys
p = json.load(open(sys.argv[1]))
def merge(a, b):
    for k, v in b.items():
        if isinstance(v, dict) and isinstance(a.get(k), dict):
            merge(a[k], v)
        else:
            a[k] = v
merge(p, eval(sys.argv[3]))
json.dump(p, open(sys.argv[2], "w"), indent=1)
PY
}
