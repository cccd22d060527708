#!/bin/sh
# nfbench covariance: CSV contract of docs/architecture.md and docs/theory.md §13.1's 600 s figures
# through the real binary (5 % as in the unit suite). Needs NFBENCH (set by CTest).
set -u
. "$(dirname "$0")/lib.sh"

# cell ALGORITHM TIME COLUMN -> value
cell() { awk -F, -v a="$1" -v t="$2" -v c="$3" '$1 == a && $2 == t { print $c }' "$tmp/out.csv"; }
within() { awk -v v="$1" -v e="$2" 'BEGIN { d = v - e; if (d < 0) d = -d; exit !(v != "" && d <= 0.05 * e) }'; }

"$NFBENCH" covariance >"$tmp/out.csv" 2>"$tmp/err" || fail "exit non-zero: $(cat "$tmp/err")"
case $(sed -n 1p "$tmp/out.csv") in
  algorithm,time_s,heading_sigma_deg,true_sigma_deg*) ;;
  *) fail "header: $(sed -n 1p "$tmp/out.csv")" ;;
esac
rows=$(($(wc -l <"$tmp/out.csv") - 1))
[ "$rows" -eq 16 ] || fail "expected 4 algorithms x 4 times = 16 rows, got $rows"
for t in 60 120 300 600; do
  [ -n "$(cell continuous "$t" 3)" ] || fail "no continuous row at $t s"
done
# algorithm filter_sigma true_sigma at 600 s (docs/theory.md §13.1)
while read -r alg f t; do
  within "$(cell "$alg" 600 3)" "$f" || fail "$alg heading_sigma_deg at 600 s = $(cell "$alg" 600 3), expected $f"
  within "$(cell "$alg" 600 4)" "$t" || fail "$alg true_sigma_deg at 600 s = $(cell "$alg" 600 4), expected $t"
done <<'TABLE'
fixed 0.087 0.948
two-position 0.293 0.293
continuous 0.092 0.092
continuous-ext 0.090 0.090
TABLE

# The appended columns: each filter's heading prior (its 60-s coarse alignment's predicted sigma,
# docs/theory.md §8.1: 0.72 deg at rest for the reference gyro, not an assumed 1 deg) and whether
# the result finds north. The 5-state fixed filter's true 0.95 deg is worse than that prior: it
# adds nothing, and says so on stderr.
case $(sed -n 1p "$tmp/out.csv") in
  *,prior_heading_sigma_deg,north_findable) ;;
  *) fail "header lacks the prior and verdict columns: $(sed -n 1p "$tmp/out.csv")" ;;
esac
awk -F, -v p="$(cell fixed 600 9)" 'BEGIN { exit !(p > 0.6 && p < 0.85) }' || fail "fixed prior $(cell fixed 600 9)"
[ "$(cell fixed 600 10)" = no ] || fail "fixed at 600 s should find no north beyond its prior"
[ "$(cell continuous-ext 600 10)" = yes ] || fail "continuous-ext at 600 s should find north"
grep -q "fixed: north cannot be found with this gyro in <= 600 s by fine alignment" "$tmp/err" ||
  fail "no verdict on stderr: $(cat "$tmp/err")"

# One algorithm, short duration: default report times stop at the duration.
"$NFBENCH" covariance --algorithm continuous --duration 100 >"$tmp/short.csv" 2>/dev/null || fail "short run failed"
[ "$(cut -d, -f2 "$tmp/short.csv" | tail -n +2 | tr '\n' ' ')" = "60 100 " ] || fail "short run times: $(cut -d, -f2 "$tmp/short.csv" | tr '\n' ' ')"

# JSON parses and carries the same numbers.
"$NFBENCH" covariance --algorithm fixed --format json >"$tmp/out.json" 2>/dev/null || fail "json run failed"
/usr/bin/python3 -c 'import json,sys; d=json.load(open(sys.argv[1])); assert d[-1]["algorithm"]=="fixed" and abs(d[-1]["true_sigma_deg"]-0.948)<0.05; assert d[-1]["north_findable"] is False and "north cannot be found" in d[-1]["reason"]; assert d[0]["north_findable"] is True and "reason" not in d[0]' "$tmp/out.json" \
  || fail "json output"

# Bad options: non-zero exit, one line naming the option.
for bad in "--algorithm nope" "--duration 0" "--format xml" "--times 900" "--coarse 0"; do
  # shellcheck disable=SC2086
  if "$NFBENCH" covariance $bad >/dev/null 2>"$tmp/err"; then fail "'$bad' exited 0"; fi
  [ "$(wc -l <"$tmp/err")" -eq 1 ] || fail "'$bad': expected one line on stderr, got: $(cat "$tmp/err")"
  opt=${bad%% *}
  grep -q -- "$opt" "$tmp/err" || fail "'$bad': error does not name $opt: $(cat "$tmp/err")"
done

finish cli_covariance
