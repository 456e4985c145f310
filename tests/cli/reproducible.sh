#!/usr/bin/env bash
# Reproducibility through the command line (issue 6): the same inputs give byte-identical output
# files across repeated runs and across 1 and 2 threads, for simulate, batch, study and tune; the
# outputs record the program version, the git commit and the seeds. Usage: reproducible.sh DFMRAC SOURCE_DIR
set -u
bin=$1; src=$(cd "$2" && pwd)
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
fail=0
same() {  # DIR_A DIR_B FILE...: each file identical in both
  local a=$1 b=$2; shift 2
  for f in "$@"; do
    if ! cmp -s "$a/$f" "$b/$f"; then echo "FAIL: $f differs between $a and $b"; fail=1; fi
  done
}
noise=$src/studies/scenarios/vi_a_noise.toml
# Under the sanitizers (DFMRAC_SLOW_BUILD=1) the GTM tuning runs 10 evaluations of 10 s, not 40 of 30 s.
tune_file=$src/tests/data/tune_long.toml
if [ "${DFMRAC_SLOW_BUILD:-0}" = 1 ]; then
  sed -e "s|^file = \"../../|file = \"$src/|" -e 's/^evaluations = 40$/evaluations = 10/' \
      -e '/^file = /a set = ["run.duration_s=10.0"]' "$tune_file" >"$work/tune_quick.toml"
  tune_file=$work/tune_quick.toml
fi
for k in 1 2; do
  "$bin" simulate "$noise" --set run.duration_s=5.0 --out "$work/sim$k" >/dev/null || fail=1
  "$bin" batch "$src/tests/data/batch_small.toml" --threads "$k" --out "$work/batch$k" >/dev/null || fail=1
  "$bin" study "$src/tests/data/study_sim.toml" --threads "$k" --out "$work/study$k/s.csv" --no-progress >/dev/null || fail=1
  "$bin" study "$src/tests/data/study_own_plant.toml" --threads "$k" --out "$work/study$k/own.csv" --no-progress >/dev/null || fail=1
  "$bin" tune "$tune_file" --threads "$k" --out "$work/tune$k" --no-progress >/dev/null || fail=1
done
same "$work/sim1" "$work/sim2" trajectory.csv summary.json
same "$work/batch1" "$work/batch2" metrics.csv metrics.md noise_dfmrac/trajectory.csv noise_mrac/summary.json chirp_dfmrac/summary.json
same "$work/study1" "$work/study2" s.csv s.csv.json own.csv
same "$work/tune1" "$work/tune2" history.csv best.toml report.md metadata.json
# Provenance: version, commit and seeds are recorded.
for f in "$work/sim1/summary.json" "$work/study1/s.csv.json" "$work/tune1/metadata.json"; do
  for key in '"version"' '"git_commit"'; do
    grep -q "$key" "$f" || { echo "FAIL: $f lacks $key"; fail=1; }
  done
done
grep -q '"seeds": \[' "$work/sim1/summary.json" && grep -A1 '"seeds": \[' "$work/sim1/summary.json" | grep -q '[0-9]' ||
  { echo "FAIL: summary.json does not record the noise seed"; fail=1; }
grep -q '"seed"' "$work/tune1/metadata.json" || { echo "FAIL: metadata.json lacks the seed"; fail=1; }
[ $fail = 0 ] && echo "reproducible: simulate, batch, study and tune gave identical bytes on repeats and on 1 and 2 threads"
exit $fail
