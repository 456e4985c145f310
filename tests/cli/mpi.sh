#!/usr/bin/env bash
# The program under MPI (issue 12, docs/cluster.md), with 2 ranks of 1 thread on this machine:
#  - study (grid and Monte Carlo), batch, margin and tune (one start with the refinement, three
#    starts) outputs are the bytes of a one-process run;
#  - a worker rank killed mid-study or mid-tune leaves a .partial that resumes to the same bytes;
#  - SIGTERM to mpirun stops the study or the tuning run, and the resume gives the same bytes;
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
# Two tuning outputs are the same but for the report's count of evaluations answered from the
# history (a resumed run's own count).
same_tuning() {
  for f in history.csv best.toml metadata.json; do cmp -s "$1/$f" "$2/$f" || return 1; done
  diff <(grep -v "answered from the history" "$1/report.md") <(grep -v "answered from the history" "$2/report.md") >/dev/null
}
# Waits until the stream $1 holds more than $2 lines (the job is under way), for up to 60 s. The
# kills and signals below come after the first few rows, so that most of the job is still ahead
# (clang's sanitizer build finished a 160-point study before a kill sent after 18 rows arrived).
wait_rows() { for _ in $(seq 600); do [ "$(cat "$1" 2>/dev/null | wc -l)" -gt "$2" ] && return; sleep 0.1; done; }

# Under the sanitizers (DFMRAC_SLOW_BUILD=1) the same checks run on smaller inputs.
grid_count=60
[ "${DFMRAC_SLOW_BUILD:-0}" = 1 ] && grid_count=16
sed -e "s|^scenario = \"../../|scenario = \"$src/|" -e "s/^count = 60$/count = $grid_count/" \
  "$src/tests/data/study_long.toml" >study.toml
# For SIGTERM to mpirun, three times as long: mpirun takes about a second to pass the signal on, and
# the 1,200-point study can end before it arrives.
sed -e "s|^scenario = \"../../|scenario = \"$src/|" -e "s/^count = 60$/count = $((3 * grid_count))/" \
  "$src/tests/data/study_long.toml" >study_term.toml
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

# A tuning run over four VI.A scenarios with the refinement: each evaluation's scenarios and the
# Jacobian's points spread over the ranks (one start), or its starts do (three starts).
scen="$src/studies/scenarios/vi_a_square.toml"
tune_file() {  # NAME ALGORITHM EVALUATIONS DURATION_S REFINE_ITERATIONS
  printf '[tune]\nname = "%s"\nalgorithm = "%s"\nevaluations = %s\nseed = 3\n' "$1" "$2" "$3"
  printf '[[variable]]\nkey = "law.dfmrac.gamma2"\nlower = 5.0\nupper = 5000.0\nscale = "log"\nstart = 20.0\n'
  printf '[[variable]]\nkey = "law.dfmrac.omega1"\nlower = -0.9\nupper = 0.95\nstart = 0.2\n'
  for k in 0 1 2 3; do  # durations DURATION_S + k, weights k + 1
    printf '[[scenario]]\nfile = "%s"\nset = ["run.duration_s=%s.0", "run.tail_start_s=1.0"]\nweight = %s\n' \
      "$scen" $(($4 + k)) $((k + 1))
  done
  printf '[cost]\ntv_weight = 1e-4\n'
  [ "$5" -gt 0 ] && printf '[refine]\niterations = %s\n' "$5"
  return 0
}
tune_file mpi_tune LN_BOBYQA 14 2 2 >tune.toml
# Under the sanitizers, 120 evaluations of 5 to 8 s runs instead of 400 of 20 to 23 s: still long enough
# to kill a rank or send SIGTERM after 5 rows (wait_rows), and three times faster than 20 s runs.
tune_evals=400 tune_s=20
[ "${DFMRAC_SLOW_BUILD:-0}" = 1 ] && tune_evals=120 tune_s=5
tune_file mpi_tune_long GN_DIRECT_L "$tune_evals" "$tune_s" 0 >tune_long.toml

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

"$bin" tune tune.toml --out t1 --threads 1 --no-progress >/dev/null
mpi -n 2 "$bin" tune tune.toml --out t2 --threads 1 --no-progress >t2.out 2>t2.err
check '[ $? = 0 ] && diff -r t1 t2 >/dev/null' "tune (one start, refinement): 2 ranks differ from one process"
check '[ ! -s t2.err ] && [ "$(wc -l <t2.out)" = 1 ]' "tune: ranks other than 0 printed, or rank 0 printed more than its line"
check 'grep -q "^[0-9]*,-1," t1/history.csv' "tune: the refinement made no evaluation (the test would not cover it)"
"$bin" tune tune.toml --set tune.starts=3 --out s1 --threads 2 --no-progress >/dev/null
mpi -n 2 "$bin" tune tune.toml --set tune.starts=3 --out s2 --threads 1 --no-progress >/dev/null 2>&1
check '[ $? = 0 ] && diff -r s1 s2 >/dev/null' "tune (three starts): 2 ranks differ from one process"
check '[ "$(cut -d, -f2 s1/history.csv | sort -u | tr "\n" " ")" = "-1 0 1 2 start " ]' \
  "tune: the three-start history lacks a start or the refinement"
"$bin" tune tune_long.toml --out long1 --threads 1 --no-progress >/dev/null

# 2. A worker rank killed half-way: the job ends, the stream resumes (here on 2 ranks again).
# Kills rank 1 of the job whose command line holds $1 (found through /proc: no procps needed).
kill_rank1() {
  local worker="" d
  for d in /proc/[0-9]*; do
    tr '\0' ' ' 2>/dev/null <"$d/cmdline" | grep -q -- "$1" &&
      grep -qz '^OMPI_COMM_WORLD_RANK=1$' "$d/environ" 2>/dev/null && worker=${d#/proc/}
  done
  check '[ -n "$worker" ]' "could not find rank 1 of '$1' to kill"
  [ -n "$worker" ] && kill -9 "$worker"
}
mpi -n 2 "$bin" study study.toml --out cut.csv --threads 1 --no-progress >/dev/null 2>&1 &
job=$!
wait_rows cut.csv.partial 4
kill_rank1 "study study.toml --out cut.csv"
wait "$job"; rc=$?
check '[ $rc != 0 ]' "the job whose rank 1 was killed exited 0"
check '[ ! -e cut.csv ] && [ -e cut.csv.partial ]' "the killed job left its final CSV, or no .partial"
mpi -n 2 "$bin" study study.toml --out cut.csv --threads 1 --resume --no-progress >/dev/null 2>&1
check 'cmp -s one.csv cut.csv && [ ! -e cut.csv.partial ]' "the resumed study differs from the uninterrupted one"

# The same for a tuning run: rank 1 killed, the history resumes to the uninterrupted bytes.
mpi -n 2 "$bin" tune tune_long.toml --out tcut --threads 1 --no-progress >/dev/null 2>&1 &
job=$!
wait_rows tcut/history.csv.partial 6
kill_rank1 "tune tune_long.toml --out tcut"
wait "$job"; rc=$?
check '[ $rc != 0 ] && [ ! -e tcut/history.csv ] && [ -e tcut/history.csv.partial ]' \
  "the tuning run whose rank 1 was killed: exit $rc, or a final history, or no .partial"
mpi -n 2 "$bin" tune tune_long.toml --out tcut --threads 1 --resume --no-progress >/dev/null 2>&1
check 'same_tuning long1 tcut' "the resumed tuning run differs from the uninterrupted one"

# 3. SIGTERM to mpirun (what a batch scheduler sends at the time limit; a background job of a
# script ignores SIGINT): exit non-zero, a resumable stream, no final file.
ASAN_OPTIONS=$mpi_env "$mpiexec" --oversubscribe --allow-run-as-root -n 2 "$bin" study study_term.toml --out int.csv --threads 1 --no-progress \
  >/dev/null 2>int.err &
job=$!
wait_rows int.csv.partial 4
kill -TERM "$job"
wait "$job"; rc=$?
check '[ $rc != 0 ] && [ ! -e int.csv ] && [ -e int.csv.partial ]' "a job ended by SIGTERM: exit $rc, or a final CSV, or no .partial"
"$bin" study study_term.toml --out int.csv --threads 2 --resume --no-progress >/dev/null
"$bin" study study_term.toml --out term_one.csv --threads 2 --no-progress >/dev/null
check 'cmp -s term_one.csv int.csv' "the study resumed after SIGTERM differs"

ASAN_OPTIONS=$mpi_env "$mpiexec" --oversubscribe --allow-run-as-root -n 2 "$bin" tune tune_long.toml --out tint --threads 1 \
  --no-progress >/dev/null 2>tint.err &
job=$!
wait_rows tint/history.csv.partial 6
kill -TERM "$job"
wait "$job"; rc=$?
check '[ $rc != 0 ]' "a tuning run ended by SIGTERM exited 0"
"$bin" tune tune_long.toml --out tint --threads 2 --resume --no-progress >/dev/null
check 'same_tuning long1 tint' "the tuning run resumed after SIGTERM differs"

# 4. Errors: once, from rank 0, naming the rank when it is not rank 0.
# A rank whose command line does not parse, or that runs another command: every rank ends within
# the timeout (no rank waits for one that left), with rank 0's one line naming the rank.
ASAN_OPTIONS=$mpi_env timeout 60 "$mpiexec" --oversubscribe --allow-run-as-root -n 1 "$bin" study study.toml --out p.csv --no-progress \
  : -n 1 "$bin" study study.toml --out p.csv --bogus >/dev/null 2>parse.err; rc=$?
check '[ $rc != 0 ] && [ $rc != 124 ] && grep -q "^dfmrac: rank 1: The following argument was not expected: --bogus" parse.err && [ ! -e p.csv.partial ]' \
  "a rank that cannot parse its command line: exit $rc (124 is a hang), or not named (parse.err: $(head -c 300 parse.err))"
ASAN_OPTIONS=$mpi_env timeout 60 "$mpiexec" --oversubscribe --allow-run-as-root -n 1 "$bin" study study.toml --out p.csv --no-progress \
  : -n 1 "$bin" margin margin.toml --out pm >/dev/null 2>other.err; rc=$?
check '[ $rc != 0 ] && [ $rc != 124 ] && grep -q "^dfmrac: rank 1 runs another command than rank 0" other.err' \
  "a rank that runs another command: exit $rc (124 is a hang), or not named (other.err: $(head -c 300 other.err))"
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

sed "s|^file = .*|file = \"missing.toml\"|" tune.toml >bad_tune.toml
mpi -n 2 "$bin" tune bad_tune.toml --out bt >/dev/null 2>bt.err; rc=$?
check '[ $rc = 2 ] && [ "$(grep -c "^dfmrac: " bt.err)" = 1 ] && grep -q "missing.toml" bt.err && [ ! -e bt ]' \
  "a bad tuning file under 2 ranks: exit $rc, or not one line, or files left (bt.err: $(head -c 300 bt.err))"

[ $fail = 0 ] && echo "mpi: study, sampled study, batch, margin and tune equal one process on 2 ranks; a killed rank, SIGTERM and errors behave"
exit $fail
