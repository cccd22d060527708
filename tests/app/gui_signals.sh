#!/bin/sh
# nfbench-gui stopped by SIGTERM, SIGHUP or SIGINT mid-campaign (a logout, a shutdown, a closed
# terminal, Ctrl-C in it) acts as the CLI does: the table stops, the running trial is aborted, the
# stored trail says which signal, the campaign stays resumable and the .db file on its own (no -wal
# beside it) holds everything; the headless --autostart relaunch on the same database and plan
# resumes that campaign instead of starting another, and after that clean exit too the .db alone
# reads back every campaign exactly as the original does. (The window closed mid-run is
# GuiTest.QuittingDuringARunAsksAndWhenConfirmedLeavesTheCampaignResumable; the CLI's exits are
# hostile_db_copy.)
. "$(dirname "$0")/lib.sh"
: "${NFBENCH_GUI:?NFBENCH_GUI must point to the nfbench-gui binary}"
export QT_QPA_PLATFORM=offscreen
export XDG_CONFIG_HOME="$tmp/config" XDG_RUNTIME_DIR="$tmp/runtime"
mkdir -p "$XDG_RUNTIME_DIR" && chmod 700 "$XDG_RUNTIME_DIR"
# The tiny plan at 20x wall time: each trial lasts about two seconds, long enough to be hit.
sed 's/"speed": "max"/"speed": 20/' "$NF_TEST_DATA_DIR/tiny-campaign.json" >"$tmp/paced.json"

# copy_reads_back DB WHAT: the .db alone (as a lab copies it for a backup or mails it) reports every
# campaign of DB trial for trial as DB itself does.
copy_reads_back() {
  [ -e "$1-wal" ] && [ -s "$1-wal" ] && fail "$2: a non-empty -wal file is left beside the database"
  rm -rf "$tmp/alone" && mkdir "$tmp/alone" && cp "$1" "$tmp/alone/copy.db"
  id=1
  while "$NFBENCH" report --db "$1" --campaign "$id" --trials >"$tmp/orig.csv" 2>/dev/null; do
    "$NFBENCH" report --db "$tmp/alone/copy.db" --campaign "$id" --trials >"$tmp/copy.csv" 2>"$tmp/copy-err.txt" ||
      fail "$2: campaign $id is not in the .db alone: $(cat "$tmp/copy-err.txt")"
    cmp -s "$tmp/orig.csv" "$tmp/copy.csv" || fail "$2: campaign $id reads differently from the .db alone"
    id=$((id + 1))
  done
  [ "$id" -gt 1 ] || fail "$2: the database has no campaign"
}

for sig in TERM HUP INT; do
  db="$tmp/$sig.db"
  "$NFBENCH_GUI" --sim --campaign "$tmp/paced.json" --db "$db" --autostart --quit-when-done \
    >"$tmp/$sig.out" 2>&1 &
  pid=$!
  # Mid-run whatever the machine's load: the signal goes once a trial has started.
  i=0
  until "$NFBENCH" report --db "$db" --trials 2>/dev/null | grep -q ',running,\|,completed,'; do
    i=$((i + 1))
    [ $i -lt 600 ] || break
    sleep 0.1
  done
  kill -"$sig" "$pid"
  # The window waits for the worker to stop the table and mark the trial; bounded, never for ever.
  i=0
  while kill -0 "$pid" 2>/dev/null && [ $i -lt 300 ]; do
    sleep 0.1
    i=$((i + 1))
  done
  if kill -0 "$pid" 2>/dev/null; then
    fail "SIG$sig: nfbench-gui still running 30 s after the signal"
    kill -9 "$pid"
  fi
  wait "$pid"
  rc=$?
  [ "$rc" -eq 1 ] || fail "SIG$sig: exit $rc, want 1 (stopped, resumable): $(cat "$tmp/$sig.out")"
  copy_reads_back "$db" "SIG$sig"
  "$NFBENCH" report --db "$tmp/alone/copy.db" --trials >"$tmp/$sig-trials.csv" 2>"$tmp/$sig-err.txt" ||
    fail "SIG$sig: the copied .db does not report: $(cat "$tmp/$sig-err.txt")"
  grep -q aborted "$tmp/$sig-trials.csv" || fail "SIG$sig: no trial marked aborted: $(cat "$tmp/$sig-trials.csv")"
  grep -q running "$tmp/$sig-trials.csv" && fail "SIG$sig: a trial left 'running': $(cat "$tmp/$sig-trials.csv")"
  "$NFBENCH" report --db "$db" --events --campaign 1 >"$tmp/$sig-events.csv" || fail "SIG$sig: events"
  grep -q "abort" "$tmp/$sig-events.csv" || fail "SIG$sig: no abort in the stored events: $(cat "$tmp/$sig-events.csv")"
  grep -q "SIG$sig received" "$tmp/$sig-events.csv" ||
    fail "SIG$sig: the stored trail does not say which signal stopped the run: $(cat "$tmp/$sig-events.csv")"
  grep "SIG$sig received" "$tmp/$sig-events.csv" | grep -q "(by " &&
    fail "SIG$sig: the signal's line is put on an operator: $(grep "SIG$sig received" "$tmp/$sig-events.csv")"
  # The runner's own abort line (the trial's stored cause) names the signal too, not the operator.
  grep -q "aborted by SIG$sig sent to the program" "$tmp/$sig-events.csv" ||
    fail "SIG$sig: the abort's cause does not name the signal: $(cat "$tmp/$sig-events.csv")"

  # The relaunch resumes campaign 1: the same database ends with one campaign, completed.
  "$NFBENCH_GUI" --sim --campaign "$tmp/paced.json" --db "$db" --autostart --quit-when-done \
    >"$tmp/$sig-again.out" 2>&1 || fail "SIG$sig: the relaunch did not complete: $(cat "$tmp/$sig-again.out")"
  "$NFBENCH" report --db "$db" --campaign 2 >/dev/null 2>&1 && fail "SIG$sig: the relaunch started a second campaign"
  "$NFBENCH" report --db "$db" --campaign 1 --trials >"$tmp/$sig-after.csv" || fail "SIG$sig: report after resume"
  n_finished=$(grep -c ",completed," "$tmp/$sig-after.csv")
  [ "$n_finished" -eq 4 ] || fail "SIG$sig: $n_finished of 4 trials finished after the resume: $(cat "$tmp/$sig-after.csv")"
  # The relaunch's clean exit (the run completed, --quit-when-done), with the Results tab's
  # read-only connection open to the end: the .db alone still holds everything.
  copy_reads_back "$db" "SIG$sig, then the completed relaunch"
done
finish gui_signals
