#!/bin/sh
# The simulated paper campaign (6 azimuths x 5 repeats x 4 algorithms, 600 s each) through the
# whole stack (Modbus TCP turntable, CAN IMU, SQLite), checked against docs/theory.md §13:
#  - the ordering fixed > two-position > continuous of the overall RMS;
#  - continuous-ext consistent with continuous's prediction: its RMS inside the 99 % acceptance
#    region of an RMS of n errors with the continuous algorithm's predicted sigma (the two
#    algorithms are predicted 0.092 and 0.090 deg; the extended observation must not make it
#    significantly worse or better than the plain rotation predicts);
#  - each algorithm's predicted true-error sigma inside the 99 % chi-square band of its RMS
#    (99 % per algorithm so that the four checks together hold with ~96 % for a correct model).
#  - determinism: a second run of the same plan gives the identical report (every RMS, band and
#    prediction to the last printed digit; docs/bench.md "Determinism").
# Label: slow.
set -u
. "$(dirname "$0")/lib.sh"
plan="$(dirname "$0")/../../examples/paper-campaign.json"
"$NFBENCH" run --campaign "$plan" --sim --db "$tmp/paper.db" --quiet >"$tmp/out" 2>"$tmp/err" ||
  fail "run exited $?: $(cat "$tmp/err")"
cat "$tmp/out"
"$NFBENCH" report --db "$tmp/paper.db" --format csv >"$tmp/report.csv" || fail "report exited $?"
/usr/bin/python3 - "$tmp/report.csv" <<'PY' || fail "statistics"
import csv, math, sys
rows = {r["algorithm"]: r for r in csv.DictReader(open(sys.argv[1])) if r["azimuth_deg"] == "all"}
def chi2_quantile(p, k):
    # Wilson-Hilferty; relative error < 1e-3 for k >= 10, far below the band widths.
    z = {0.005: -2.5758293, 0.995: 2.5758293}[p]
    return k * (1 - 2 / (9 * k) + z * math.sqrt(2 / (9 * k))) ** 3
ok = True
for name, r in rows.items():
    n, rms, pred = int(r["n"]), float(r["rms_deg"]), float(r["predicted_sigma_deg"])
    lo, hi = rms * math.sqrt(n / chi2_quantile(0.995, n)), rms * math.sqrt(n / chi2_quantile(0.005, n))
    inside = lo <= pred <= hi
    ok &= inside and n == 30
    print(f"{name:15s} n={n} rms={rms:.4f} 99% band [{lo:.4f}, {hi:.4f}] predicted {pred:.4f} {'ok' if inside else 'OUTSIDE'}")
f, t, c, e = (float(rows[a]["rms_deg"]) for a in ("fixed", "two-position", "continuous", "continuous-ext"))
order = f > t > c
n_e = int(rows["continuous-ext"]["n"])
sigma_c = float(rows["continuous"]["predicted_sigma_deg"])
lo = sigma_c * math.sqrt(chi2_quantile(0.005, n_e) / n_e)
hi = sigma_c * math.sqrt(chi2_quantile(0.995, n_e) / n_e)
band = lo <= e <= hi
print(f"ordering fixed > two-position > continuous: {order}")
print(f"continuous-ext rms {e:.4f} in the 99% region [{lo:.4f}, {hi:.4f}] of continuous's predicted sigma: {band}")
sys.exit(0 if ok and order and band else 1)
PY
"$NFBENCH" run --campaign "$plan" --sim --db "$tmp/paper2.db" --quiet --no-raw >"$tmp/out2" 2>"$tmp/err2" ||
  fail "second run exited $?: $(cat "$tmp/err2")"
"$NFBENCH" report --db "$tmp/paper2.db" --format csv >"$tmp/report2.csv" || fail "second report exited $?"
cmp -s "$tmp/report.csv" "$tmp/report2.csv" ||
  fail "the same plan gave another report: $(diff "$tmp/report.csv" "$tmp/report2.csv" | head -4)"
finish cli_paper_campaign_slow
