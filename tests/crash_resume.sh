#!/usr/bin/env bash
# Crash safety and resume (issue 6): a long sweep and a long tuning run are killed with SIGKILL
# part-way; no final result file may exist then; the resumed run must end with files byte-identical
# to those of an uninterrupted run. Usage: crash_resume.sh DFMRAC SOURCE_DIR
# The kill lands at half the time the uninterrupted run took on this build (Release, sanitizers or
# Debug alike), so the runs can be short: a couple of seconds each in Release.
set -u
bin=$1; src=$(cd "$2" && pwd)
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
fail=0
check() { if ! eval "$1"; then echo "FAIL: $2"; fail=1; fi; }
now() { date +%s.%N; }
half_of() { awk -v a="$1" -v b="$2" 'BEGIN { d = (b - a) / 2; if (d < 0.2) d = 0.2; printf "%.3f", d }'; }
killed_run() {  # seconds, command...: start it, SIGKILL it after the delay
  local delay=$1; shift
  "$@" >/dev/null 2>&1 &
  local pid=$!
  sleep "$delay"
  kill -9 "$pid" 2>/dev/null
  wait "$pid" 2>/dev/null
}

# Sweep
t0=$(now)
"$bin" study "$src/tests/data/study_long.toml" --out "$work/full.csv" --no-progress >/dev/null
killed_run "$(half_of "$t0" "$(now)")" "$bin" study "$src/tests/data/study_long.toml" --out "$work/cut.csv" --no-progress
check '[ ! -e "$work/cut.csv" ]' "the killed sweep left its final CSV"
check '[ -e "$work/cut.csv.partial" ]' "the killed sweep left no .partial to resume from"
"$bin" study "$src/tests/data/study_long.toml" --out "$work/cut.csv" --resume --no-progress >/dev/null
check 'cmp -s "$work/full.csv" "$work/cut.csv"' "the resumed sweep differs from the uninterrupted one"
check '[ ! -e "$work/cut.csv.partial" ]' "the resumed sweep left its .partial"

# Tuning
t0=$(now)
"$bin" tune "$src/tests/data/tune_long.toml" --out "$work/tfull" --no-progress >/dev/null
killed_run "$(half_of "$t0" "$(now)")" "$bin" tune "$src/tests/data/tune_long.toml" --out "$work/tcut" --no-progress
for f in best.toml history.csv report.md metadata.json; do
  check '[ ! -e "$work/tcut/$f" ]' "the killed tuning left $f"
done
check '[ -e "$work/tcut/history.csv.partial" ]' "the killed tuning left no history.csv.partial"
"$bin" tune "$src/tests/data/tune_long.toml" --out "$work/tcut" --resume --no-progress >/dev/null
for f in best.toml history.csv report.md; do
  if [ "$f" = report.md ]; then  # the report counts the replayed evaluations: compare the rest
    check 'diff <(grep -v "answered from the history" "$work/tfull/$f") <(grep -v "answered from the history" "$work/tcut/$f") >/dev/null' "resumed $f differs"
  else
    check 'cmp -s "$work/tfull/$f" "$work/tcut/$f"' "resumed $f differs from the uninterrupted run"
  fi
done
[ $fail = 0 ] && echo "crash_resume: sweep and tuning resumed to identical files"
exit $fail
