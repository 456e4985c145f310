#!/usr/bin/env bash
# The program under MPI (issue 12, docs/cluster.md), with 2 ranks of 1 thread on this machine:
#  - study (grid and Monte Carlo), batch and margin outputs are the bytes of a one-process run;
#  - a worker rank killed mid-study leaves a .partial that resumes to the same bytes;
#  - SIGTERM to mpirun stops the study with a resumable stream;
#  - bad input is reported once, by rank 0; a rank that read other files, or could not read its
#    own, is named by rank 0; ranks other than 0 print nothing.
# Usage: mpi.sh DFMRAC SOURCE_DIR MPIEXEC
set -u
bin=$(realpath "$1"); src=$(cd "$2" && pwd); mpiexec=$3
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
cd "$work" || exit 1
fail=0
check() { if ! eval "$1"; then echo "FAIL: $2"; fail=1; fi; }
# Open MPI's plugins leak at MPI_Finalize (LeakSanitizer reports them from unloaded modules), so
# under the sanitizers leak checking is off for the MPI runs; the one-process runs keep it.
mpi_env=${ASAN_OPTIONS:+$ASAN_OPTIONS:}detect_leaks=0
mpi() { ASAN_OPTIONS=$mpi_env "$mpiexec" --oversubscribe --allow-run-as-root "$@"; }
# Waits until the stream $1 holds more than $2 lines (the job is under way), for up to 60 s.
wait_rows() { for _ in $(seq 600); do [ "$(cat "$1" 2>/dev/null | wc -l)" -gt "$2" ] && return; sleep 0.1; done; }

# Under the sanitizers (DFMRAC_SLOW_BUILD=1) the same checks run on smaller inputs.
grid_count=60
[ "${DFMRAC_SLOW_BUILD:-0}" = 1 ] && grid_count=8
sed -e "s|^scenario = \"../../|scenario = \"$src/|" -e "s/^count = 60$/count = $grid_count/" \
  "$src/tests/data/study_long.toml" >study.toml
cat >mc.toml <<EOF
[study]
name = "mc"
kind = "simulation"
scenario = "$src/studies/scenarios/vi_a_square.toml"
set = ["run.duration_s=5.0", "run.tail_start_s=2.5", "run.record_every_s=0.0"]
outputs = ["max_e", "max_e_tail", "rigorous_e_bound"]
[sampling]
method = "monte_carlo"
count = 64
seed = 7
at_most = { max_e_tail = 0.02 }
[[variable]]
name = "gamma2"
distribution = "lognormal"
log_mean = 5.0
log_sd = 0.5
EOF
sed -e "s|\"../../|\"$src/|" "$src/tests/data/batch_small.toml" >batch.toml
cat >margin.toml <<EOF
[margin]
name = "vi_a"
max_delay_s = 0.2
tolerance = 0.1
states = [1]
channels = [1]
[[run]]
name = "dfmrac"
scenario = "$src/studies/scenarios/vi_a_square.toml"
set = ["run.duration_s=5.0"]
[[run]]
name = "mrac"
scenario = "$src/studies/scenarios/vi_a_square.toml"
set = ["run.duration_s=5.0", "law.kind=mrac"]
EOF

# 1. The same bytes as one process.
"$bin" study study.toml --out one.csv --threads 1 --no-progress >/dev/null
mpi -n 2 "$bin" study study.toml --out two.csv --threads 1 --no-progress >two.out 2>two.err
check '[ $? = 0 ] && cmp -s one.csv two.csv && cmp -s one.csv.json two.csv.json' "study: 2 ranks differ from one process"
check '[ ! -s two.err ] && [ "$(wc -l <two.out)" = 1 ]' "study: ranks other than 0 printed, or rank 0 printed more than its line"
mkdir mc1 mc2
"$bin" study mc.toml --out mc1/mc.csv --threads 2 --no-progress >/dev/null
mpi -n 2 "$bin" study mc.toml --out mc2/mc.csv --threads 1 --no-progress >/dev/null 2>&1
check 'diff -r mc1 mc2 >/dev/null' "Monte Carlo study: its CSV, statistics or provenance differ under 2 ranks"
"$bin" batch batch.toml --out b1 --threads 1 >/dev/null
mpi -n 2 "$bin" batch batch.toml --out b2 --threads 1 >/dev/null 2>&1
check 'diff -r -x metadata.json b1 b2 >/dev/null' "batch: 2 ranks differ from one process"
"$bin" margin margin.toml --out m1 --threads 1 >/dev/null
mpi -n 2 "$bin" margin margin.toml --out m2 --threads 1 >/dev/null 2>&1
check 'diff -r m1 m2 >/dev/null' "margin: 2 ranks differ from one process"

# 2. A worker rank killed half-way: the job ends, the stream resumes (here on 2 ranks again).
mpi -n 2 "$bin" study study.toml --out cut.csv --threads 1 --no-progress >/dev/null 2>&1 &
job=$!
wait_rows cut.csv.partial 20
worker=""
for d in /proc/[0-9]*; do  # rank 1: our program on cut.csv with OMPI_COMM_WORLD_RANK=1 (no procps needed)
  tr '\0' ' ' <"$d/cmdline" 2>/dev/null | grep -q -- "study study.toml --out cut.csv" &&
    grep -qz '^OMPI_COMM_WORLD_RANK=1$' "$d/environ" 2>/dev/null && worker=${d#/proc/}
done
check '[ -n "$worker" ]' "could not find rank 1 to kill"
[ -n "$worker" ] && kill -9 "$worker"
wait "$job"; rc=$?
check '[ $rc != 0 ]' "the job whose rank 1 was killed exited 0"
check '[ ! -e cut.csv ] && [ -e cut.csv.partial ]' "the killed job left its final CSV, or no .partial"
mpi -n 2 "$bin" study study.toml --out cut.csv --threads 1 --resume --no-progress >/dev/null 2>&1
check 'cmp -s one.csv cut.csv && [ ! -e cut.csv.partial ]' "the resumed study differs from the uninterrupted one"

# 3. SIGTERM to mpirun (what a batch scheduler sends at the time limit; a background job of a
# script ignores SIGINT): exit non-zero, a resumable stream, no final file.
ASAN_OPTIONS=$mpi_env "$mpiexec" --oversubscribe --allow-run-as-root -n 2 "$bin" study study.toml --out int.csv --threads 1 --no-progress \
  >/dev/null 2>int.err &
job=$!
wait_rows int.csv.partial 20
kill -TERM "$job"
wait "$job"; rc=$?
check '[ $rc != 0 ] && [ ! -e int.csv ] && [ -e int.csv.partial ]' "a job ended by SIGTERM: exit $rc, or a final CSV, or no .partial"
"$bin" study study.toml --out int.csv --threads 2 --resume --no-progress >/dev/null
check 'cmp -s one.csv int.csv' "the study resumed after SIGTERM differs"

# 4. Errors: once, from rank 0, naming the rank when it is not rank 0.
printf '[study]\nname = "x"\nkind = "simulation"\nscenario = "missing.toml"\n' >bad.toml
mpi -n 2 "$bin" study bad.toml --out bad.csv >/dev/null 2>bad.err; rc=$?
check '[ $rc = 2 ] && [ "$(grep -c "^dfmrac: " bad.err)" = 1 ] && grep -q "missing.toml" bad.err' \
  "bad input under 2 ranks: exit $rc, or not one line (bad.err: $(head -c 300 bad.err))"
check '[ ! -e bad.csv ] && [ ! -e bad.csv.partial ]' "bad input left files"
sed 's/^count = 20$/count = 2/' study.toml >other.toml
mpi -n 1 "$bin" study study.toml --out mix.csv --threads 1 --no-progress : -n 1 "$bin" study other.toml --out mix.csv \
  --threads 1 --no-progress >/dev/null 2>mix.err; rc=$?
check '[ $rc = 2 ] && grep -q "^dfmrac: rank 1 read other inputs than rank 0" mix.err && [ ! -e mix.csv ]' \
  "ranks with other inputs: exit $rc, or not named (mix.err: $(head -c 300 mix.err))"
printf '[[run]]\nname = "a"\nscenario = "missing.toml"\n' >bad_batch.toml
mpi -n 1 "$bin" batch batch.toml --out bb --threads 1 : -n 1 "$bin" batch bad_batch.toml --out bb --threads 1 >/dev/null 2>bb.err; rc=$?
check '[ $rc = 2 ] && grep -q "^dfmrac: rank 1: .*missing.toml" bb.err && [ ! -e bb/metrics.csv ]' \
  "a rank that cannot read its input: exit $rc, or not named (bb.err: $(head -c 300 bb.err))"

[ $fail = 0 ] && echo "mpi: study, sampled study, batch and margin equal one process on 2 ranks; a killed rank, SIGTERM and errors behave"
exit $fail
