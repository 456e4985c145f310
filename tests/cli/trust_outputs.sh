#!/usr/bin/env bash
# Trustworthy outputs (issue 10), through the command line: no claim for a run that did not
# complete, no shell in the plot step, RFC 4180 CSV, exit 130 on an interrupt with a resumable
# stream, resumes tied to their inputs. Usage: trust_outputs.sh DFMRAC SOURCE_DIR
source "$(dirname "$0")/cli_checks.sh"

# 1. A diverged run: window metrics null, no "within" flag, and the bound named with its reason.
"$bin" simulate "$sc" --set 'actuators.channels=[{name="u", delay_s=0.05}]' --out d1 >/dev/null 2>&1
check "diverged run exits 4" $([ $? = 4 ]; echo $?)
$py - d1/summary.json <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
m, b = j["metrics"], j["bounds"]
assert j["status"] == "diverged", j["status"]
assert m["max_e_last_half"] is None and m["max_e_tail"] is None and m["max_w_tilde_tail"] is None, m
assert b["applicable"] is False and "actuators.channels[1]" in b["reason"], b
assert b["theorem"].startswith("Theorem 1") and b["law_row"] is None, b  # no row where no bound is reported
PY
check "delayed run: null tail metrics, bound not applicable" $?
# A run Theorem 1 covers that ends early (the divergence limit): the bound stays, no comparison.
"$bin" simulate "$sc" --set run.divergence_limit=0.5 --out d2 >/dev/null 2>&1
$py - d2/summary.json <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
b = j["bounds"]
assert j["status"] == "diverged" and b["applicable"] is True, (j["status"], b)
assert b["max_e_last_half_within_rigorous"] is None and "did not complete" in b["comparison"], b
assert j["metrics"]["max_e_last_half"] is None
PY
check "early end under Theorem 1: within flag null" $?
"$bin" simulate "$sc" --out d3 >/dev/null 2>&1
$py - d3/summary.json <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
b = j["bounds"]
assert j["status"] == "completed" and b["applicable"] and b["max_e_last_half_within_rigorous"] is True, b
assert j["metrics"]["max_e_last_half"] <= b["rigorous_e_bound"]
PY
check "completed VI.A run: within flag true and true" $?

# 2. The plot step runs no shell: an output folder and a script name with $(...), quotes and spaces.
plotdir="$work/sub dir"; mkdir -p "$plotdir"
script="$plotdir/p \$(touch PWNED_SCRIPT) 'q'.gp"
printf "set terminal dumb\nset output 'plot.txt'\nset datafile separator ','\nplot dir.'/a/trajectory.csv' using 1:2 with lines\n" >"$script"
printf '[batch]\nplot = "%s"\n[[run]]\nname = "a"\nscenario = "%s"\n' "$(basename "$script")" "$sc" >"$plotdir/b.toml"
out="$work/o \$(touch PWNED_OUT) 'q' \"d\""
"$bin" batch "$plotdir/b.toml" --out "$out" >/dev/null 2>"$work/plot.err"
check "batch with a hostile plot path exits 0 ($(cat "$work/plot.err"))" $?
check "the plot was made in the right folder" $([ -s "$out/plot.txt" ]; echo $?)
check "nothing was executed" $([ -z "$(find "$work" / -maxdepth 1 -name 'PWNED*' 2>/dev/null)" ]; echo $?)
# A failing plot is one line, and the data outputs stay.
printf 'plot "nonexistent.csv"\n' >"$plotdir/bad.gp"
printf '[batch]\nplot = "bad.gp"\n[[run]]\nname = "a"\nscenario = "%s"\n' "$sc" >"$plotdir/bad.toml"
"$bin" batch "$plotdir/bad.toml" --out badplot >/dev/null 2>"$work/bad.err"; code=$?
check "failed plot: exit 3, one line, data kept" $([ $code = 3 ] && [ "$(wc -l <"$work/bad.err")" = 1 ] && [ -s badplot/metrics.csv ]; echo $?)

# 3. RFC 4180: a caption with a quote, a comma and a newline keeps every row's field count.
printf '[[run]]\nname = "a"\ncaption = "x, \\"y\\"\\nz"\nscenario = "%s"\n' "$sc" >cap.toml
"$bin" batch cap.toml --out cap >/dev/null 2>&1
$py - cap/metrics.csv <<'PY'
import csv, sys
rows = list(csv.reader(open(sys.argv[1], newline="")))
assert len(rows) == 2 and len(rows[1]) == len(rows[0]) and rows[1][1] == 'x, "y"\nz', rows
PY
check "metrics.csv is RFC 4180 with a hostile caption" $?

# 4. Ctrl-C: exit 130, the stream stays and resumes to the bytes of an uninterrupted run. The
# interrupt lands once a quarter of the rows are in the stream (part-way whatever the machine's
# load); under the sanitizers (DFMRAC_SLOW_BUILD=1) the sweep has 200 points instead of 1,200.
sed -e "s|^scenario = \"../../|scenario = \"$src/|" "$src/tests/data/study_long.toml" >s.toml
[ "${DFMRAC_SLOW_BUILD:-0}" = 1 ] && sed -i 's/^count = 60$/count = 10/' s.toml
"$bin" study s.toml --out full.csv --no-progress >/dev/null 2>&1
quarter=$(( 2 + ($(wc -l <full.csv) - 1) / 4 ))
"$bin" study s.toml --out part.csv --no-progress >/dev/null 2>"$work/int.err" & pid=$!
for _ in $(seq 15000); do
  [ "$(cat part.csv.partial 2>/dev/null | wc -l)" -gt "$quarter" ] && break
  kill -0 $pid 2>/dev/null || break
  sleep 0.02
done
kill -INT $pid; wait $pid; code=$?
check "interrupted study exits 130 with one line" $([ $code = 130 ] && [ "$(wc -l <"$work/int.err")" = 1 ] && [ -f part.csv.partial ]; echo $?)
"$bin" study s.toml --out part.csv --resume --no-progress >/dev/null 2>&1
check "resumed study equals the uninterrupted one" $(cmp -s full.csv part.csv; echo $?)
check "no temporaries left" $([ -z "$(ls -a | grep -E '\.tmp\.|\.partial$')" ]; echo $?)

# A batch stopped by SIGTERM: exit 130 with one line, the runs it finished written, no tables.
{ for i in $(seq 20); do printf '[[run]]\nname = "r%d"\nscenario = "%s"\n' "$i" "$src/studies/gtm/gtm_left_wingtip.toml"; done; } >long_batch.toml
"$bin" batch long_batch.toml --out lb --threads 1 >/dev/null 2>"$work/lb.err" & pid=$!
# Signal once the batch has started (its output folder exists: the handlers are installed by then);
# a fixed 0.3 s could land before that on a loaded machine and kill it with the default action.
for _ in $(seq 1500); do [ -d lb ] && break; kill -0 $pid 2>/dev/null || break; sleep 0.02; done
sleep 0.1; kill -TERM $pid; wait $pid; code=$?
check "a batch stopped by SIGTERM exits 130 with one line and no tables" \
  $([ $code = 130 ] && [ "$(wc -l <"$work/lb.err")" = 1 ] && [ ! -e lb/metrics.csv ]; echo $?)
rm -rf lb

# 5. A tuning resume: a larger budget continues; a changed cost weight is refused.
printf '[tune]\nevaluations = 6\n[[variable]]\nkey = "law.dfmrac.gamma2"\nlower = 100.0\nupper = 300.0\n[cost]\ntv_weight = 1e-4\n[[scenario]]\nfile = "%s"\nset = ["run.duration_s=2.0"]\n' "$sc" >t.toml
"$bin" tune t.toml --out tu --no-progress >/dev/null 2>&1
sed -i 's/^evaluations = 6/evaluations = 9/' t.toml
"$bin" tune t.toml --out tu --no-progress --resume >tu.out 2>&1
check "a larger budget resumes (6 answered from the history)" $(grep -q "(6 of them a point already evaluated, answered from the history)" tu.out; echo $?)
sed -i 's/^tv_weight = 1e-4/tv_weight = 0.5/' t.toml
"$bin" tune t.toml --out tu --no-progress --resume >/dev/null 2>tu.err; code=$?
check "a changed weight is refused" $([ $code = 2 ] && grep -q "the tuning file (besides" tu.err; echo $?)
"$bin" tune t.toml --out tu2 --no-progress >/dev/null 2>&1
sed -i '$ s/,[^,]*$/,0.5x/' tu2/history.csv 2>/dev/null
"$bin" tune t.toml --out tu2 --no-progress --resume >/dev/null 2>tu2.err; code=$?
check "an edited history is refused" $([ $code = 2 ] && grep -q "differs from the history" tu2.err; echo $?)

# 6. --version and -V at the top level.
check "-V prints the version" $("$bin" -V | grep -q "^dfmrac [0-9]"; echo $?)

echo "$pass passed, $fail failed"
[ $fail = 0 ]
