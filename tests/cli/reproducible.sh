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
# The lanes (docs/testing.md, "Lanes"): every instruction set this CPU has gives the scalar kernel's bytes,
# for a grid of 18 points (two whole groups of 8 and a part, one diverging, with step checks) and a sampled
# design whose members have signals and tau of their own (120 of vi_a_designs.toml's samples, 5 s runs).
cat >"$work/lanes_grid.toml" <<TOML
[study]
name = "lanes_grid"
kind = "simulation"
scenario = "$src/studies/scenarios/vi_a_chirp.toml"
set = ["run.duration_s=4.0", "run.tail_start_s=2.0", "run.step_check=true"]
outputs = ["max_e", "max_e_tail", "rigorous_e_bound", "step_change"]
[[axis]]
name = "gamma2"
values = [20.0, 50.0, 100.0, 200.0, 400.0, 800.0, 1600.0, 3200.0, 1e5]
[[axis]]
name = "tau_s"
values = [0.002, 0.05]
TOML
sed -e "s|^scenario = \"../|scenario = \"$src/studies/|" -e 's/^count = 1000$/count = 120/' \
  -e 's/^set = \[/set = ["run.duration_s=5.0", /' "$src/studies/robustness/vi_a_designs.toml" >"$work/lanes_designs.toml"
for isa in scalar avx2 avx512; do
  for f in grid designs; do
    DFMRAC_LANES=$isa "$bin" study "$work/lanes_$f.toml" --out "$work/lanes_$isa/$f.csv" --no-progress \
      >/dev/null 2>>"$work/lanes_$isa.err"
  done
done
# gamma2 = 1e5 diverges (at 0.22 s at tau = 0.05 s), at another time at h / 2: a lane to mask, twice.
grep -q '^17,1e+05,0.05,[0-9.]*,,.*not converged in h = 0.001: t_end_s' "$work/lanes_scalar/grid.csv" ||
  { echo "FAIL: the lanes' grid has no diverged row to mask"; fail=1; }
for isa in avx2 avx512; do
  if grep -q "this CPU (or this build) has at most" "$work/lanes_$isa.err"; then continue; fi  # not on this CPU
  same "$work/lanes_scalar" "$work/lanes_$isa" grid.csv designs.csv designs.stats.csv designs.probabilities.csv
done
DFMRAC_LANES=sse4 "$bin" study "$work/lanes_grid.toml" --out "$work/bad/s.csv" --no-progress >/dev/null \
  2>"$work/bad.err"
rc=$?
[ $rc = 2 ] && grep -q "DFMRAC_LANES = 'sse4' is not one of scalar, avx2, avx512" "$work/bad.err" && [ ! -e "$work/bad" ] ||
  { echo "FAIL: DFMRAC_LANES=sse4 (exit $rc) was not refused before any work"; fail=1; }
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
