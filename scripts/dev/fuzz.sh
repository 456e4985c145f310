#!/usr/bin/env bash
# Fuzzes each libFuzzer target for a bounded time, two at a time (the machine has 2 cores):
# bash scripts/dev/fuzz.sh [SECONDS, default 60]. The targets come from the sanitizer build
# (scripts/dev/sanitize.sh --build-only: clang, ASan + UBSan, Eigen assertions on, libFuzzer coverage),
# built there if it is not already.
# Seeds: tests/fuzz/corpus/<target> (not modified: new inputs go to a scratch folder). A crash, a
# leak, a hang (> 10 s) or runaway memory fails the run and leaves the input in
# build-asan/fuzz/artifacts/; copy it to tests/fuzz/regressions/<target>/ once fixed. Prints the
# executions of each target.
set -euo pipefail
cd "$(dirname "$0")/../.."
seconds=${1:-60}
bash scripts/dev/sanitize.sh --build-only
mkdir -p build-asan/fuzz/artifacts build-asan/fuzz/logs
export ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1
run_target() {
  local t=$1 scratch rc=0
  scratch=$(mktemp -d)
  build-asan/tests/fuzz/fuzz_"$t" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -malloc_limit_mb=1024 \
    -max_len=16384 -dict=tests/fuzz/toml.dict -print_final_stats=1 -artifact_prefix=build-asan/fuzz/artifacts/"$t"- \
    "$scratch" tests/fuzz/corpus/"$t" >build-asan/fuzz/logs/"$t".log 2>&1 || rc=$?
  rm -rf "$scratch"
  return $rc
}
targets=(scenario set study tune matrix_csv resume expressions)
status=0
for ((i = 0; i < ${#targets[@]}; i += 2)); do
  pids=()
  for t in "${targets[@]:i:2}"; do
    run_target "$t" &
    pids+=("$!:$t")
  done
  for p in "${pids[@]}"; do
    if ! wait "${p%%:*}"; then
      echo "fuzz: ${p#*:} FAILED (log: build-asan/fuzz/logs/${p#*:}.log)"
      grep -E "ERROR|SUMMARY|Test unit written|fuzz:" build-asan/fuzz/logs/"${p#*:}".log | head -8 || true
      status=1
    fi
  done
done
for t in "${targets[@]}"; do
  stat() { grep -o "stat::$1: *[0-9]*" build-asan/fuzz/logs/"$t".log | grep -o "[0-9]*$" || echo "?"; }
  echo "fuzz: $t: $(stat number_of_executed_units) executions in ${seconds} s, $(stat new_units_added) new inputs," \
       "peak RSS $(stat peak_rss_mb) MB"
done
exit $status
