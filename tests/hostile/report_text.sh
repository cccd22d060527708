#!/bin/sh
# Regression: text from the plan and the database that the escaping missed. CSV cells
# starting = + - @ were written for a spreadsheet to run as formulas; `![x](http://...)` images and
# `javascript:` links passed into the Markdown report; a plan's name carried ESC and BEL to the
# terminal. The CSV is read back with Python's csv module and the Markdown rendered with
# cmark-gfm (GitHub's dialect, autolinks on): programs written by others decide what a cell or a
# link is.
set -u
. "$(dirname "$0")/lib.sh"
: "${NF_SOURCE_DIR:?NF_SOURCE_DIR must point to the source tree}"
command -v cmark-gfm >/dev/null 2>&1 || { echo "cmark-gfm not installed (scripts/install-deps.sh)"; exit 77; }
plan="$NF_SOURCE_DIR/tests/hostile/data/tiny-campaign.json"

# A plan whose free text is all payload: accepted (it is printable), and must come out inert.
python3 - "$plan" "$tmp/payload.json" <<'PY'
import json, sys
doc = json.load(open(sys.argv[1]))
doc["name"] = "[click](javascript:alert(1)) ![x](http://e.example/x.png) <img src=x onerror=alert(1)>"
doc["description"] = "=HYPERLINK(\"http://e.example\",\"x\")"
doc["unit_under_test"] = {"model": "=1+2", "serial": "@SUM(1)"}
doc["operator"] = "ops@lab.example"
json.dump(doc, open(sys.argv[2], "w"))
PY
"$NFBENCH" run --campaign "$tmp/payload.json" --db "$tmp/p.db" >"$tmp/run.out" 2>"$tmp/err" || fail "payload campaign: $(cat "$tmp/err")"

"$NFBENCH" report --db "$tmp/p.db" --format csv --out "$tmp/r.csv" 2>"$tmp/err" || fail "report csv: $(cat "$tmp/err")"
python3 - "$tmp/r.csv" >"$tmp/check" 2>&1 <<'PY' || fail "csv cells: $(cat "$tmp/check")"
import csv, sys
rows = list(csv.reader(open(sys.argv[1], newline="")))
assert len(rows) >= 2, rows
cells = [c for r in rows[1:] for c in r]
for payload in ("=1+2", "@SUM(1)"):
    assert "'" + payload in cells, (payload, rows[1])
    assert payload not in cells, (payload, rows[1])
for c in cells:
    if c and c[0] in "=+@\t\r":
        raise AssertionError("a cell a spreadsheet evaluates: %r" % c)
    if c.startswith("-"):
        float(c)  # only numbers may start with '-'
PY

"$NFBENCH" report --db "$tmp/p.db" --format md --out "$tmp/r.md" 2>"$tmp/err" || fail "report md: $(cat "$tmp/err")"
cmark-gfm -e autolink -e table "$tmp/r.md" >"$tmp/r.html" || fail "cmark-gfm could not render the report"
python3 - "$tmp/r.html" >"$tmp/check" 2>&1 <<'PY' || fail "rendered markdown: $(cat "$tmp/check")"
import re, sys
html = open(sys.argv[1]).read()
assert "<img" not in html, re.findall(r"<img[^>]*>", html)
for href in re.findall(r'href="([^"]*)"', html):
    assert href.startswith(("http://", "https://")), "a link of scheme %r" % href
assert "click" in html and "ops@" in html, "the payload text itself should still be shown"
PY

# The plan reader refuses control characters, naming the field.
python3 - "$plan" "$tmp/esc.json" <<'PY'
import json, sys
doc = json.load(open(sys.argv[1]))
doc["name"] = "tiny\u001b[2J\u0007"
json.dump(doc, open(sys.argv[2], "w"))
PY
expect_refusal "$tmp/esc.json" "campaign.name" "control character at position 4" -- \
  run --campaign "$tmp/esc.json" --db "$tmp/esc.db"
[ ! -e "$tmp/esc.db" ] || fail "run created a database for a plan with ESC in its name"

# An older database whose stored plan carries ESC and BEL: read, and printed without them.
cp "$tmp/p.db" "$tmp/old.db"
python3 - "$tmp/old.db" <<'PY'
import json, sqlite3, sys
c = sqlite3.connect(sys.argv[1])
(plan,) = c.execute("SELECT plan_json FROM campaigns").fetchone()
doc = json.loads(plan)
doc["name"] = "old\u001b]0;owned\u0007\u009b31m"
doc["operator"] = "op\u001b[5m"
c.execute("UPDATE campaigns SET plan_json = ?, name = ?", (json.dumps(doc), doc["name"]))
c.commit()
PY
for format in csv md html; do
  "$NFBENCH" report --db "$tmp/old.db" --format "$format" --out "$tmp/old.$format" 2>"$tmp/err" ||
    fail "report $format of an older database: $(cat "$tmp/err")"
  python3 -c "import sys; t = open(sys.argv[1], 'rb').read().decode(); bad = [c for c in t if (ord(c) < 32 and c not in '\n\r\t') or 127 <= ord(c) < 160]; sys.exit('control characters %r' % bad if bad else 0)" \
    "$tmp/old.$format" 2>"$tmp/check" || fail "report $format of an older database: $(cat "$tmp/check")"
done
grep -qF 'old?\]0;owned??31m' "$tmp/old.md" || fail "the stored name is not shown with its controls replaced: $(head -1 "$tmp/old.md")"

finish report_text
