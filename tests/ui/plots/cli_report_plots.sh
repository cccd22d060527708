#!/usr/bin/env bash
# nfbench report --plots DIR: a short simulated campaign, then the plots rendered offscreen into DIR
# and the Allan / convergence renderings stored in the database's plots table.
. "$(dirname "$0")/../../app/lib.sh"
: "${DEMO_PLAN:?DEMO_PLAN must point to examples/demo-campaign.json}"
export QT_QPA_PLATFORM=offscreen
db="$tmp/c.db"
"$NFBENCH" run --campaign "$DEMO_PLAN" --db "$db" >"$tmp/run.out" 2>&1 || fail "run: $(tail -1 "$tmp/run.out")"
"$NFBENCH" report --db "$db" --plots "$tmp/plots" >"$tmp/report.csv" 2>"$tmp/report.err" \
  || fail "report --plots exited $?: $(cat "$tmp/report.err")"
# The report itself still goes to stdout.
head -1 "$tmp/report.csv" | grep -q '^algorithm,azimuth_deg,n,rms_deg' || fail "no CSV report on stdout"
for stem in convergence-fixed convergence-two-position convergence-continuous convergence-continuous-ext \
            heading-error-vs-azimuth rms-bars allan-east-gyro; do
  for ext in png svg pdf; do
    f="$tmp/plots/$stem.$ext"
    [ -s "$f" ] || { fail "$f missing or empty"; continue; }
  done
  [ "$(head -c 8 "$tmp/plots/$stem.png" | od -An -tx1 | tr -d ' \n')" = "89504e470d0a1a0a" ] || fail "$stem.png is not a PNG"
  head -c 5 "$tmp/plots/$stem.pdf" | grep -q '%PDF-' || fail "$stem.pdf is not a PDF"
  head -c 300 "$tmp/plots/$stem.svg" | grep -q '<svg' || fail "$stem.svg is not an SVG"
done
# 5 stored kinds (allan + 4 convergence) x 3 formats, counted through the report's own database.
if command -v sqlite3 >/dev/null; then
  n=$(sqlite3 "$db" "select count(*) from plots")
  [ "$n" = 15 ] || fail "plots table has $n rows, expected 15"
fi
# A bad directory is a one-line error naming it.
touch "$tmp/file"
if "$NFBENCH" report --db "$db" --plots "$tmp/file/sub" >/dev/null 2>"$tmp/bad.err"; then
  fail "--plots into a file's subdirectory succeeded"
fi
grep -q "$tmp/file/sub" "$tmp/bad.err" || fail "error does not name the directory: $(cat "$tmp/bad.err")"
finish cli_report_plots
