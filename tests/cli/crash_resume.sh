#!/usr/bin/env bash
# Crash safety and resume (issue 6): a long sweep and a long tuning run are killed with SIGKILL
# part-way; no final result file may exist then; the resumed run must end with files byte-identical
# to those of an uninterrupted run. Usage: crash_resume.sh DFMRAC SOURCE_DIR
# The kill lands once a quarter of the rows are in the stream (Release, sanitizers or Debug alike,
# and whatever else the machine runs), so the runs can be short: a couple of seconds each in Release.
set -u
bin=$1; src=$(cd "$2" && pwd)
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
fail=0
# Under the sanitizers (DFMRAC_SLOW_BUILD=1, scripts/dev/sanitize.sh) the build is 20 to 60 times slower:
# the same checks run on a smaller sweep (200 points) and a shorter tuning (10 evaluations of 10 s).
study_file=$src/tests/data/study_long.toml tune_file=$src/tests/data/tune_long.toml
if [ "${DFMRAC_SLOW_BUILD:-0}" = 1 ]; then
  sed -e "s|^scenario = \"../../|scenario = \"$src/|" -e 's/^count = 60$/count = 10/' "$study_file" >"$work/study_quick.toml"
  sed -e "s|^file = \"../../|file = \"$src/|" -e 's/^evaluations = 40$/evaluations = 10/' \
      -e '/^file = /a set = ["run.duration_s=10.0"]' "$tune_file" >"$work/tune_quick.toml"
  study_file=$work/study_quick.toml tune_file=$work/tune_quick.toml
fi
check() { if ! eval "$1"; then echo "FAIL: $2"; fail=1; fi; }
# stream, lines, command...: start it, SIGKILL it once its stream holds more than `lines` lines (a
# quarter of its rows: part-way whatever the machine's load), or after 300 s.
killed_run() {
  local stream=$1 lines=$2; shift 2
  "$@" >/dev/null 2>&1 &
  local pid=$!
  for _ in $(seq 15000); do
    [ "$(cat "$stream" 2>/dev/null | wc -l)" -gt "$lines" ] && break
    kill -0 "$pid" 2>/dev/null || break
    sleep 0.02
  done
  kill -9 "$pid" 2>/dev/null
  wait "$pid" 2>/dev/null
}

# Sweep
"$bin" study "$study_file" --out "$work/full.csv" --no-progress >/dev/null
rows=$(($(wc -l <"$work/full.csv") - 1))
killed_run "$work/cut.csv.partial" $((2 + rows / 4)) "$bin" study "$study_file" --out "$work/cut.csv" --no-progress
check '[ ! -e "$work/cut.csv" ]' "the killed sweep left its final CSV"
check '[ -e "$work/cut.csv.partial" ]' "the killed sweep left no .partial to resume from"
"$bin" study "$study_file" --out "$work/cut.csv" --resume --no-progress >/dev/null
check 'cmp -s "$work/full.csv" "$work/cut.csv"' "the resumed sweep differs from the uninterrupted one"
check '[ ! -e "$work/cut.csv.partial" ]' "the resumed sweep left its .partial"

# Tuning
"$bin" tune "$tune_file" --out "$work/tfull" --no-progress >/dev/null
evals=$(($(wc -l <"$work/tfull/history.csv") - 1))
killed_run "$work/tcut/history.csv.partial" $((2 + evals / 4)) "$bin" tune "$tune_file" --out "$work/tcut" --no-progress
for f in best.toml history.csv report.md metadata.json; do
  check '[ ! -e "$work/tcut/$f" ]' "the killed tuning left $f"
done
check '[ -e "$work/tcut/history.csv.partial" ]' "the killed tuning left no history.csv.partial"
"$bin" tune "$tune_file" --out "$work/tcut" --resume --no-progress >/dev/null
for f in best.toml history.csv report.md; do
  if [ "$f" = report.md ]; then  # the report counts the replayed evaluations: compare the rest
    check 'diff <(grep -v "answered from the history" "$work/tfull/$f") <(grep -v "answered from the history" "$work/tcut/$f") >/dev/null' "resumed $f differs"
  else
    check 'cmp -s "$work/tfull/$f" "$work/tcut/$f"' "resumed $f differs from the uninterrupted run"
  fi
done
[ $fail = 0 ] && echo "crash_resume: sweep and tuning resumed to identical files"
exit $fail
