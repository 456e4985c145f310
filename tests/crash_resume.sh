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
# Under the sanitizers (DFMRAC_SLOW_BUILD=1, scripts/sanitize.sh) the build is 20 to 60 times slower:
# the same checks run on a smaller sweep (200 points) and a shorter tuning (10 evaluations of 10 s).
study_file=$src/tests/data/study_long.toml tune_file=$src/tests/data/tune_long.toml
if [ "${DFMRAC_SLOW_BUILD:-0}" = 1 ]; then
  sed -e "s|^scenario = \"../../|scenario = \"$src/|" -e 's/^count = 60$/count = 10/' "$study_file" >"$work/study_quick.toml"
  sed -e "s|^file = \"../../|file = \"$src/|" -e 's/^evaluations = 40$/evaluations = 10/' \
      -e '/^file = /a set = ["run.duration_s=10.0"]' "$tune_file" >"$work/tune_quick.toml"
  study_file=$work/study_quick.toml tune_file=$work/tune_quick.toml
fi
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
"$bin" study "$study_file" --out "$work/full.csv" --no-progress >/dev/null
killed_run "$(half_of "$t0" "$(now)")" "$bin" study "$study_file" --out "$work/cut.csv" --no-progress
check '[ ! -e "$work/cut.csv" ]' "the killed sweep left its final CSV"
check '[ -e "$work/cut.csv.partial" ]' "the killed sweep left no .partial to resume from"
"$bin" study "$study_file" --out "$work/cut.csv" --resume --no-progress >/dev/null
check 'cmp -s "$work/full.csv" "$work/cut.csv"' "the resumed sweep differs from the uninterrupted one"
check '[ ! -e "$work/cut.csv.partial" ]' "the resumed sweep left its .partial"

# Tuning
t0=$(now)
"$bin" tune "$tune_file" --out "$work/tfull" --no-progress >/dev/null
killed_run "$(half_of "$t0" "$(now)")" "$bin" tune "$tune_file" --out "$work/tcut" --no-progress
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
