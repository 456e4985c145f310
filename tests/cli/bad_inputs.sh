#!/usr/bin/env bash
# The bad-input catalogue (issue 6): every case must exit with its documented code (docs/cli.md, "Exit
# codes"), print exactly one line on stderr that names the problem, and leave no output behind.
# Usage: bad_inputs.sh DFMRAC SOURCE_DIR
set -u
bin=$1; src=$(cd "$2" && pwd)
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
sc=$src/studies/scenarios/vi_a_square.toml
vic=$src/studies/scenarios/vi_c.toml
fail=0; n=0

# expect CODE NEEDLE OUTPUT_PATH -- ARGS...   (OUTPUT_PATH must not exist afterwards, unless code 4)
expect() {
  local want=$1 needle=$2 out=$3; shift 4
  n=$((n + 1))
  "$bin" "$@" >"$work/stdout" 2>"$work/stderr"; local code=$?
  local lines; lines=$(wc -l <"$work/stderr")
  local msg; msg=$(cat "$work/stderr")
  if [ "$code" != "$want" ]; then echo "FAIL #$n ($*): exit $code, want $want: $msg"; fail=1; return; fi
  if [ "$lines" != 1 ]; then echo "FAIL #$n ($*): $lines lines on stderr: $msg"; fail=1; return; fi
  if ! grep -qF -- "$needle" "$work/stderr"; then echo "FAIL #$n ($*): stderr lacks '$needle': $msg"; fail=1; return; fi
  if [ "$want" != 4 ] && [ -n "$out" ] && [ -e "$out" ] && [ -n "$(ls -A "$out" 2>/dev/null || echo file)" ]; then
    echo "FAIL #$n ($*): left $out behind"; fail=1; fi
}
o() { echo "$work/out$n"; }  # a fresh output path for the next case

# --- scenario files and --set (simulate) ---------------------------------------------------------
expect 2 "law.dfmrac.gama2" "$(o)" -- simulate "$sc" --set law.dfmrac.gama2=300 --out "$(o)"
expect 2 "law.dfmrac.omega1" "$(o)" -- simulate "$sc" --set law.dfmrac.omega1=1.5 --out "$(o)"
expect 2 "need < 1" "$(o)" -- simulate "$sc" --set law.dfmrac.omega1=-1.0 --out "$(o)"
expect 2 "law.dfmrac.tau_s = 0.0105" "$(o)" -- simulate "$sc" --set law.dfmrac.tau_s=0.0105 --out "$(o)"
expect 2 "law.dfmrac.gamma2[1] = -1" "$(o)" -- simulate "$sc" --set law.dfmrac.gamma2=-1 --out "$(o)"
expect 2 "plant.A[1][1] = nan" "$(o)" -- simulate "$sc" --set 'plant.A=[[nan]]' --out "$(o)"
expect 2 "plant.A is 1 x 2" "$(o)" -- simulate "$sc" --set 'plant.A=[[1.0, 2.0]]' --out "$(o)"
expect 2 "run.tail_start_s = nan: need a finite value >= 0" "$(o)" -- simulate "$sc" --set run.tail_start_s=nan --out "$(o)"
expect 2 "run.tail_start_s = -1e-09: need a finite value >= 0" "$(o)" -- simulate "$sc" --set run.tail_start_s=-1e-9 --out "$(o)"
expect 2 "not Hurwitz" "$(o)" -- simulate "$src/studies/scenarios/vi_b_printed.toml" --out "$(o)"
expect 2 "cannot read" "$(o)" -- simulate "$work/missing.toml" --out "$(o)"
expect 2 "need key=value" "$(o)" -- simulate "$sc" --set gamma2 --out "$(o)"
expect 2 "law.kind: need a string" "$(o)" -- simulate "$sc" --set law.kind=3 --out "$(o)"
expect 2 "law.Q" "$(o)" -- simulate "$sc" --set 'law.Q=[[-2.0]]' --out "$(o)"
expect 2 "uncertainty.signal.kind" "$(o)" -- simulate "$sc" --set 'uncertainty.signal.kind="sawtooth"' --out "$(o)"
expect 2 "uncertainty.signal.period_s = 0" "$(o)" -- simulate "$sc" --set uncertainty.signal.period_s=0.0 --out "$(o)"
expect 2 "reference.signals[1].times_s[3] = 0.5: need finite times, each > the one before" "$(o)" -- simulate "$sc" --set 'reference.signals={kind="table", times_s=[0.0, 1.0, 0.5], values=[0.0, 1.0, 2.0]}' --out "$(o)"
expect 2 "reference.signals[1].values has 2 entries: need one per time (3" "$(o)" -- simulate "$sc" --set 'reference.signals={kind="table", times_s=[0.0, 1.0, 2.0], values=[0.0, 1.0]}' --out "$(o)"
expect 2 "run.step_s = 0" "$(o)" -- simulate "$sc" --set run.step_s=0.0 --out "$(o)"
expect 2 "run.duration_s" "$(o)" -- simulate "$sc" --set run.duration_s=20.0004 --out "$(o)"
expect 2 "unknown key 'plnt'" "$(o)" -- simulate "$sc" --set plnt.A=1.0 --out "$(o)"
expect 2 "give both K1 and K2" "$(o)" -- simulate "$sc" --set 'nominal.K1=[[-1.0]]' --out "$(o)"
expect 2 "law.input.phi[1] = 1.5" "$(o)" -- simulate "$vic" --set law.input.phi=1.5 --out "$(o)"
expect 2 "uncertainty.states" "$(o)" -- simulate "$sc" --set 'uncertainty.states=[4]' --out "$(o)"
expect 2 "law.mrac.gamma" "$(o)" -- simulate "$sc" --set law.kind=mrac --set law.mrac.gamma=0.0 --out "$(o)"
expect 2 "actuators.channels[1].delay_s" "$(o)" -- simulate "$sc" --set 'actuators={channels=[{delay_s=0.0005}]}' --out "$(o)"
expect 2 "min < max" "$(o)" -- simulate "$sc" --set 'actuators={channels=[{min=1.0, max=-1.0}]}' --out "$(o)"
expect 2 "need 0 < tau_s <= run.duration_s" "$(o)" -- simulate "$sc" --set law.dfmrac.tau_s=1e7 --out "$(o)"
expect 2 "need at most 1e9" "$(o)" -- simulate "$sc" --set run.duration_s=1e12 --out "$(o)"
expect 2 "1 GB" "$(o)" -- simulate "$sc" --set run.duration_s=1e5 --set run.record_every_s=0.0 --out "$(o)"
expect 2 "need 0 or at least run.step_s" "$(o)" -- simulate "$sc" --set run.record_every_s=1e-13 --out "$(o)"
expect 2 "run.settle_band[1] = -1" "$(o)" -- simulate "$sc" --set run.settle_band=-1.0 --out "$(o)"
# Found by fuzzing: an allocation G with too few rows reached the LQR design (B G) unchecked.
expect 2 "allocation.G is 2 x 3" "$(o)" -- simulate "$src/studies/gtm/gtm_left_wingtip.toml" --set 'allocation.G=[[1.0,0.0,0.0],[0.0,1.0,0.0]]' --out "$(o)"
printf '[plant]\nA = [[1.0]\n' >"$work/syntax.toml"
expect 2 "syntax.toml:2" "$(o)" -- simulate "$work/syntax.toml" --out "$(o)"
printf 'x' >"$work/plainfile"
expect 3 "plainfile/sub" "" -- simulate "$sc" --out "$work/plainfile/sub"
expect 4 "diverged at t =" "" -- simulate "$sc" --set law.kind=none --set 'uncertainty.weights=[[30.0]]' --set run.divergence_limit=100.0 --out "$work/div"

# --- study files -----------------------------------------------------------------------------------
# study_of KIND BODY: a study file of that kind on the VI.A scenario, with BODY after [study]'s keys.
study_of() { printf '[study]\nkind = "%s"\nscenario = "%s"\n%s\n' "$1" "$sc" "$2" >"$work/study$n.toml"; echo "$work/study$n.toml"; }
study() { study_of bounds "$1"; }
expect 2 "gama2" "$(o).csv" -- study "$(study '[[axis]]
name = "gama2"
values = [1.0]')" --out "$(o).csv"
expect 2 "log scale" "$(o).csv" -- study "$(study '[[axis]]
name = "gamma2"
from = -1.0
to = 10.0
count = 3
scale = "log"')" --out "$(o).csv"
expect 2 "count = 0" "$(o).csv" -- study "$(study '[[axis]]
name = "gamma2"
from = 1.0
to = 10.0
count = 0')" --out "$(o).csv"
expect 2 "psi9" "$(o).csv" -- study "$(study 'outputs = ["psi9"]
[[axis]]
name = "gamma2"
values = [1.0]')" --out "$(o).csv"
expect 2 "cannot read" "$(o).csv" -- study "$work/nostudy.toml" --out "$(o).csv"

# --- tuning files -----------------------------------------------------------------------------------
tune() { printf '[tune]\n%s\n[[scenario]]\nfile = "%s"\n' "$1" "$sc" >"$work/tune$n.toml"; echo "$work/tune$n.toml"; }
var='[[variable]]
key = "law.dfmrac.gamma2"'
expect 2 "LN_NEWUOA2" "$(o)" -- tune "$(tune "algorithm = \"LN_NEWUOA2\"
$var
lower = 1.0
upper = 2.0")" --out "$(o)"
expect 2 "lower = 3, upper = 2" "$(o)" -- tune "$(tune "$var
lower = 3.0
upper = 2.0")" --out "$(o)"
expect 2 "lower = 2, upper = 2" "$(o)" -- tune "$(tune "$var
lower = 2.0
upper = 2.0")" --out "$(o)"
expect 2 "log scale needs lower > 0" "$(o)" -- tune "$(tune "$var
lower = 0.0
upper = 2.0
scale = \"log\"")" --out "$(o)"
expect 2 "tune.evalutions" "$(o)" -- tune "$(tune "evalutions = 5
$var
lower = 1.0
upper = 2.0")" --out "$(o)"
expect 2 "sum of squares" "$(o)" -- tune "$(tune "combine = \"max\"
$var
lower = 1.0
upper = 2.0
[refine]")" --out "$(o)"
expect 2 "constraint[1].kind = \"overshot\"" "$(o)" -- tune "$(tune "$var
lower = 1.0
upper = 2.0
[[constraint]]
kind = \"overshot\"
max = 0.1")" --out "$(o)"

# --- batch and margin files, command-line arguments ---------------------------------------------------
printf '[[run]]\nname = "a/b"\nscenario = "%s"\n' "$sc" >"$work/batch.toml"
expect 2 "letters, digits" "$(o)" -- batch "$work/batch.toml" --out "$(o)"
printf '[margin]\ntolerance = 0.0\nchannels = [1]\n[[run]]\nname = "a"\nscenario = "%s"\n' "$sc" >"$work/margin.toml"
expect 2 "margin.tolerance = 0: need a finite value > 0" "$(o)" -- margin "$work/margin.toml" --out "$(o)"
printf '[margin]\ntolerance = inf\nchannels = [1]\n[[run]]\nname = "a"\nscenario = "%s"\n' "$sc" >"$work/margin_inf.toml"
expect 2 "margin.tolerance = inf: need a finite value > 0" "$(o)" -- margin "$work/margin_inf.toml" --out "$(o)"
expect 2 "simulat" "" -- simulat "$sc"
expect 2 "--threads" "" -- study "$work/x.toml" --threads abc
expect 2 "--gamma1 and --alpha" "" -- bounds "$sc" --gamma1 0.5

# --- issue 10: bound arguments, threads, hostile files, narrowing, indices, grids ---------------------
expect 2 "--gamma1, --alpha: (gamma1, alpha) = (-0.5, -1.2)" "" -- bounds "$sc" --gamma1 -0.5 --alpha -1.2
expect 2 "--gamma1 = nan" "" -- bounds "$sc" --gamma1 nan --alpha 1.2
expect 2 "--r-star = inf" "" -- bounds "$sc" --r-star inf
expect 2 "--r-star = -1" "" -- bounds "$sc" --r-star -1
expect 2 "--r-star = 0" "" -- bounds "$sc" --r-star 0
expect 2 '--weights = "frozen"' "" -- loop "$sc" --weights frozen
expect 2 "--at = nan" "" -- loop "$sc" --at nan
expect 2 "at_s = 0" "" -- loop "$sc" --at 0
expect 2 "at_s = 25: need a time in (0, run.duration_s = 20]" "" -- loop "$sc" --at 25
expect 2 "omega = [10, 1]" "" -- loop "$sc" --omega 10 1
expect 2 "points = 1" "" -- loop "$sc" --points 1
expect 2 "--threads: Value 100000 not in range 1 to 1024" "" -- study "$work/x.toml" --threads 100000
expect 2 "--threads: Value 0 not in range" "" -- batch "$work/x.toml" --threads 0
expect 2 "--threads: Value 33000 not in range" "" -- tune "$work/x.toml" --threads 33000
expect 2 "--threads" "" -- margin "$work/x.toml" --threads -1
expect 2 "--threads: Value 1025" "" -- study "$work/x.toml" --threads 1025
expect 2 "not a regular file" "$(o)" -- simulate /dev/zero --out "$(o)"
mkdir -p "$work/adir"
expect 2 "is a directory" "$(o)" -- simulate "$work/adir" --out "$(o)"
mkfifo "$work/fifo.toml"
expect 2 "not a regular file" "$(o)" -- simulate "$work/fifo.toml" --out "$(o)"
expect 2 "plant.A.file = \"/dev/urandom\": cannot read it: not a regular file" "$(o)" -- simulate "$sc" --set 'plant.A={file="/dev/urandom"}' --out "$(o)"
expect 2 "is a directory" "$(o).csv" -- study "$work/adir" --out "$(o).csv"
expect 2 "not a regular file" "$(o)" -- tune /dev/zero --out "$(o)"
expect 2 "uncertainty.states[1] = 4294967297" "$(o)" -- simulate "$sc" --set 'uncertainty.states=[4294967297]' --out "$(o)"
gtm=$src/studies/gtm/gtm_left_wingtip.toml
expect 2 "plant.integrators[2] = 1: listed twice" "$(o)" -- simulate "$gtm" --set 'plant.integrators=[1, 1]' --out "$(o)"
expect 2 "listed twice" "$(o)" -- simulate "$gtm" --set 'plant.keep_states=[1, 2, 2]' --out "$(o)"
expect 2 "nominal.lqr.states[1] = 0" "$(o)" -- simulate "$gtm" --set 'nominal.lqr.states=[0]' --out "$(o)"
expect 2 "index '-1'" "$(o)" -- simulate "$sc" --set 'plant.A[-1]=[1.0]' --out "$(o)"
expect 2 "index '+0'" "$(o)" -- simulate "$sc" --set 'reference.signals[+0].period_s=1.0' --out "$(o)"
expect 2 "hold_s = 1e-300" "$(o)" -- simulate "$sc" --set 'uncertainty.signal={kind="noise", amplitude=1.0, hold_s=1e-300}' --out "$(o)"
expect 2 "damage.time_s = 100" "$(o)" -- simulate "$gtm" --set damage.time_s=100.0 --out "$(o)"
expect 2 "law.mrac.w_hat0 is 1 x 8" "$(o)" -- simulate "$src/studies/scenarios/vi_b.toml" --set law.kind=mrac --set 'law.mrac={gamma=1.0, w_hat0=[[1.0,1.0,1.0,1.0,1.0,1.0,1.0,1.0]]}' --out "$(o)"
expect 2 "more than 1000000000 points" "$(o).csv" -- study "$(study '[[axis]]
name = "gamma2"
from = 1.0
to = 10.0
count = 3
[[axis]]
name = "tau_s"
from = 0.001
to = 0.01
count = 100000000
[[axis]]
name = "omega1"
from = 0.1
to = 0.2
count = 100000000')" --out "$(o).csv"
expect 2 "study.name = \"../../x\"" "$(o).csv" -- study "$(study 'name = "../../x"
[[axis]]
name = "gamma2"
values = [1.0]')" --out "$(o).csv"
simstudy() { study_of simulation "$1"; }
expect 2 "unknown key 'law.dfmrac.gama2'" "$(o).csv" -- study "$(simstudy '[[axis]]
name = "law.dfmrac.gama2"
values = [1.0]')" --out "$(o).csv"
expect 2 "worst_case.evaluations = 4294967306" "$(o).csv" -- study "$(simstudy '[[axis]]
name = "gamma2"
values = [100.0]
[worst_case]
evaluations = 4294967306')" --out "$(o).csv"
expect 2 "worst_case.gradient_segments = 1000001" "$(o).csv" -- study "$(simstudy '[[axis]]
name = "gamma2"
values = [100.0]
[worst_case]
gradient_segments = 1000001')" --out "$(o).csv"
expect 2 "worst_case.gradient_evaluations = 9" "$(o).csv" -- study "$(simstudy '[[axis]]
name = "gamma2"
values = [100.0]
[worst_case]
gradient_segments = 10
gradient_evaluations = 9')" --out "$(o).csv"
expect 2 "worst_case.gradient_segments: the gradient search runs on the scalar row only" "$(o).csv" -- study "$(simstudy 'set = ["law.dfmrac.modification=\"sigma\"", "law.dfmrac.kappa=0.1"]
[[axis]]
name = "gamma2"
values = [100.0]
[worst_case]
gradient_segments = 10')" --out "$(o).csv"
expect 2 "worst_case.gradient_segments: the run has 6000000 steps" "$(o).csv" -- study "$(simstudy 'set = ["run.duration_s=6000"]
[[axis]]
name = "gamma2"
values = [100.0]
[worst_case]
gradient_segments = 10')" --out "$(o).csv"
# check: the command's own errors, before anything runs.
expect 2 "law.dfmrac.tau_s = 0.0105" "" -- check "$sc" --set law.dfmrac.tau_s=0.0105
expect 2 "law.dfmrac.gamma2[1] = -1: need > 0" "" -- check "$src/studies/tradeoff/psi_vs_alpha.toml" --set law.dfmrac.gamma2=-1
expect 2 "unknown key" "" -- study "$src/studies/robustness/vi_a_designs.toml" --set law.dfmrac.gama2=5 --out "$(o).csv"
expect 2 "run.step_s" "" -- margin "$src/studies/margins/delayed_first_order.toml" --set run.step_s=-1 --out "$(o)"
expect 2 "schema: unknown file kind 'scenarios' (allowed: scenario, study, tune or tuning, batch, margin)" "" -- schema scenarios
# Sampled studies: the method, the count, a distribution's parameters, a variable key the scenario
# does not have, a threshold on an output the study does not write.
# sampled SAMPLING VARIABLE: a simulation study with those [sampling] and [[variable]] bodies.
sampled() { simstudy "$(printf 'outputs = ["max_e_tail"]\n[sampling]\n%s\n[[variable]]\n%s' "$1" "$2")"; }
uniform_gamma2='name = "gamma2"
distribution = "uniform"
low = 100.0
high = 200.0'
expect 2 "sampling.method = \"lhs\": unknown method" "$(o).csv" -- study "$(sampled 'method = "lhs"
count = 10' "$uniform_gamma2")" --out "$(o).csv"
expect 2 "sampling.count = 10000001" "$(o).csv" -- study "$(sampled 'method = "monte_carlo"
count = 10000001' "$uniform_gamma2")" --out "$(o).csv"
expect 2 "variable[1].sd = -1: need sd > 0" "$(o).csv" -- study "$(sampled 'method = "sobol"
count = 4' 'name = "gamma2"
distribution = "normal"
mean = 100.0
sd = -1.0')" --out "$(o).csv"
expect 2 "unknown key 'variable[1].low' (allowed here: name, distribution, mean, sd)" "$(o).csv" -- study "$(sampled 'method = "sobol"
count = 4' 'name = "gamma2"
distribution = "normal"
mean = 100.0
sd = 1.0
low = 0.0')" --out "$(o).csv"
expect 2 "unknown key 'plant.Lp'" "$(o).csv" -- study "$(sampled 'method = "latin_hypercube"
count = 4' 'name = "plant.Lp"
distribution = "uniform"
low = -2.0
high = -1.0')" --out "$(o).csv"
expect 2 "sampling.at_most.rms_e: 'rms_e' is not an output" "$(o).csv" -- study "$(sampled 'method = "latin_hypercube"
count = 4
at_most = { rms_e = 0.1 }' "$uniform_gamma2")" --out "$(o).csv"
printf '[tune]\nevaluations = 3\n[[variable]]\nkey = "law.dfmrac.gamma2"\nlower = 100.0\nupper = 300.0\n[[scenario]]\nfile = "%s"\nweight = inf\n' "$sc" >"$work/tune_inf.toml"
expect 2 "scenario[1].weight = inf" "$(o)" -- tune "$work/tune_inf.toml" --out "$(o)"
printf '[batch]\nstates = [5]\n[[run]]\nname = "a"\nscenario = "%s"\n' "$sc" >"$work/batch_states.toml"
expect 2 "batch.states: state 5 is beyond run 'a'" "$(o)" -- batch "$work/batch_states.toml" --out "$(o)"
printf '[batch]\nplot = "missing.gp"\n[[run]]\nname = "a"\nscenario = "%s"\n' "$sc" >"$work/batch_plot.toml"
expect 3 "missing.gp': not a readable file" "$(o)" -- batch "$work/batch_plot.toml" --out "$(o)"
printf '[[run]]\nname = "a"\nscenario = "%s"\n' "$sc" >"$work/batch_ok.toml"
expect 2 "batch.states[1] = 4294967297" "$(o)" -- batch "$(printf '[batch]\nstates = [4294967297]\n[[run]]\nname = "a"\nscenario = "%s"\n' "$sc" >"$work/b64.toml"; echo "$work/b64.toml")" --out "$(o)"

expect 2 "(checked with law.kind = \"mrac\", although law.kind = \"dfmrac\")" "$(o)" -- simulate "$src/studies/scenarios/vi_b.toml" --set 'law.mrac={gamma=1.0, w_hat0=[[1.0,1.0,1.0,1.0,1.0,1.0,1.0,1.0]]}' --out "$(o)"
printf '[tune]\nevaluations = 3\n[[variable]]\nkey = "law.dfmrac.tau_s"\nlower = 0.5\nupper = 2.0\nmode = "scale"\nround = "steps"\n[[scenario]]\nfile = "%s"\n' "$sc" >"$work/tune_round_scale.toml"
expect 2 "variable[1].round = \"steps\": needs mode = \"set\"" "$(o)" -- tune "$work/tune_round_scale.toml" --out "$(o)"

# --- issue 10: outputs that cannot be turned against the user; resumes tied to their inputs ---------
okstudy=$(study '[[axis]]
name = "gamma2"
values = [1.0, 2.0]')
ln -s "$work/victim" "$work/sym.csv.partial"
expect 3 "is a symlink" "" -- study "$okstudy" --out "$work/sym.csv"
[ -e "$work/victim" ] && { echo "FAIL: the symlink's target was created"; fail=1; }
mkdir -p "$work/tsym"; ln -s "$work/victim2" "$work/tsym/history.csv.partial"
sed 's/^weight = inf$//' "$work/tune_inf.toml" >"$work/tune_ok.toml"
expect 3 "is a symlink" "" -- tune "$work/tune_ok.toml" --out "$work/tsym"
expect 3 "exists and is not a regular file" "" -- study "$okstudy" --out /dev/null
mkdir -p "$work/isdir.csv"
expect 3 "exists and is a folder" "" -- study "$okstudy" --out "$work/isdir.csv"
printf '#dfmrac-fingerprint {"the study file":"0000000000000000"}\nindex\n' >"$work/stale.csv.partial"
expect 2 "the study file changed since it was started" "$work/stale.csv" -- study "$okstudy" --out "$work/stale.csv" --resume
printf 'index,gamma2\n0,1\n' >"$work/old.csv.partial"
expect 2 "its first line is not a dfmrac fingerprint" "$work/old.csv" -- study "$okstudy" --out "$work/old.csv" --resume
mkdir -p "$work/locked"
flock "$work/locked" sleep 20 & lockpid=$!
sleep 0.3
expect 3 "in use by another dfmrac run" "" -- simulate "$sc" --out "$work/locked"
kill $lockpid 2>/dev/null; wait $lockpid 2>/dev/null

# --- issue 30: no number that the run does not support; every file error before the first file -------
expect 2 "run.duration_s = 1e-12: need at least one step" "$(o)" -- simulate "$sc" --set run.duration_s=1e-12 --out "$(o)"
printf '[margin]\ntolerance = 0.5\nmax_delay_s = 15.0\nchannels = [1]\n[[run]]\nname = "a"\nscenario = "%s"\n' "$sc" >"$work/margin_long.toml"
expect 2 "margin.max_delay_s = 15: need at most half of run.duration_s = 20" "$(o)" -- margin "$work/margin_long.toml" --out "$(o)"
printf '[margin]\ntolerance = 0.5\nmax_delay_s = 1.0\nchannels = [2]\n[[run]]\nname = "a"\nscenario = "%s"\n' "$sc" >"$work/margin_ch.toml"
expect 2 "margin.channels lists channel 2, beyond its 1 input channel" "$(o)" -- margin "$work/margin_ch.toml" --out "$(o)"
expect 2 "study.weights[1].kind" "$(o).csv" -- study "$(simstudy 'weights = [{kind = "sawtooth"}]
[[axis]]
name = "gamma2"
values = [100.0]')" --out "$(o).csv"
printf 'row,c1\nr1,-1.0\0005\n' >"$work/nul.csv"
expect 2 "line 2 holds a NUL byte" "$(o)" -- simulate "$sc" --set "plant.A={file=\"$work/nul.csv\"}" --out "$(o)"
expect 2 "constraint[1].channel = 2: " "$(o)" -- tune "$(tune "$var
lower = 100.0
upper = 300.0
[[constraint]]
kind = \"delay_margin\"
channel = 2
min_s = 0.01
tolerance = 0.1")" --out "$(o)"
expect 2 "constraint[1].max = 30: need < run.duration_s = 20" "$(o)" -- tune "$(tune "$var
lower = 100.0
upper = 300.0
[[constraint]]
kind = \"settling_time\"
band = 0.1
max = 30.0")" --out "$(o)"
# Nesting 50,000 levels deep (dotted keys, table headers, inline tables, arrays): one line, no crash.
/usr/bin/python3 -c "print('a' + '.a' * 50000 + ' = 1')" >"$work/deep_key.toml"
/usr/bin/python3 -c "print('[' + '.'.join(['a'] * 50000) + ']')" >"$work/deep_header.toml"
/usr/bin/python3 -c "print('x = ' + '{a = ' * 50000 + '1' + '}' * 50000)" >"$work/deep_inline.toml"
expect 2 "deep_key.toml:1: tables or arrays nested more than 64 levels deep" "" -- check "$work/deep_key.toml"
expect 2 "deep_header.toml:1: tables or arrays nested more than 64 levels deep" "$(o)" -- simulate "$work/deep_header.toml" --out "$(o)"
expect 2 "nested more than 64 levels deep" "$(o).csv" -- study "$work/deep_inline.toml" --out "$(o).csv"
expect 2 "a key more than 64 levels deep" "$(o)" -- simulate "$sc" --set "$(/usr/bin/python3 -c "print('.'.join(['a'] * 50000))")=1" --out "$(o)"

# Own plants (issue 33): the expression keys, the parameters and the bases; one line naming the key.
wr=$src/studies/scenarios/wing_rock_rbf.toml
expect 2 'uncertainty.delta[1] = "x1 +* 2"' "$(o)" -- simulate "$wr" --set 'uncertainty.delta=["x1 +* 2"]' --out "$(o)"
expect 2 "allowed names: x1 .. x2, t" "$(o)" -- simulate "$wr" --set 'uncertainty.delta=["q * x1"]' --out "$(o)"
expect 2 "uncertainty.delta: 2 expressions: need 1" "$(o)" -- simulate "$wr" --set 'uncertainty.delta=["x1", "x2"]' --out "$(o)"
expect 2 "plant.drift: 1 expressions: need 2" "$(o)" -- simulate "$wr" --set 'plant.drift=["x2"]' --out "$(o)"
expect 2 "one expression per entry" "$(o)" -- simulate "$wr" --set 'plant.drift=["x2", "x1, x2"]' --out "$(o)"
expect 2 "parameters.x1" "$(o)" -- simulate "$wr" --set parameters.x1=1.0 --out "$(o)"
expect 2 "parameters.w0 = inf" "$(o)" -- simulate "$wr" --set parameters.w0=inf --out "$(o)"
expect 2 "parameters.w0: need a number" "$(o)" -- simulate "$wr" --set 'parameters.w0="a"' --out "$(o)"
expect 2 "uncertainty.rbf.width = 0" "$(o)" -- simulate "$wr" --set uncertainty.rbf.width=0.0 --out "$(o)"
expect 2 "at most 1024" "$(o)" -- simulate "$wr" --set 'uncertainty.rbf.grid_points=[40, 40]' --out "$(o)"
expect 2 "uncertainty.rbf.grid_points" "$(o)" -- simulate "$wr" --set 'uncertainty.rbf.grid_points=[2.5, 3]' --out "$(o)"
expect 2 "uncertainty.polynomial.degree = 99" "$(o)" -- simulate "$src/studies/scenarios/vi_b.toml" --set 'uncertainty.basis="polynomial"' --set 'uncertainty.polynomial={degree = 99}' --out "$(o)"
expect 2 'the ALR row needs a basis whose' "$(o)" -- simulate "$wr" --set law.dfmrac.modification=alr --out "$(o)"
expect 2 "plant.drift with plant.keep_states" "$(o)" -- simulate "$wr" --set 'plant.drift=["x2", "0"]' --set 'plant.keep_states=[1, 2]' --out "$(o)"
expect 2 "uncertainty.functions: needs uncertainty.basis" "$(o)" -- simulate "$wr" --set 'uncertainty.functions=["x1"]' --out "$(o)"

if [ $fail = 0 ]; then echo "bad_inputs: $n cases passed"; fi
exit $fail
