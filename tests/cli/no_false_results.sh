#!/usr/bin/env bash
# Nothing lost, nothing false (issue 30), through the command line: an output never replaces an
# input, no folder is written through a symlink, a study that computed nothing is not a success, a
# window the run never reached and a state that never settled have no number, a signal while the
# last items run still means "nothing written". Usage: no_false_results.sh DFMRAC SOURCE_DIR
source "$(dirname "$0")/cli_checks.sh"
# refused NAME WANT_CODE FILE -- ARGS: the command exits WANT_CODE with one line naming FILE twice
# (as the output and as the input), and FILE keeps its bytes.
refused() {
  local name=$1 want=$2 file=$3; shift 4
  cp "$file" "$work/before"
  "$bin" "$@" >/dev/null 2>"$work/err"; local code=$?
  check "$name: exit $code (want $want): $(cat "$work/err")" $([ $code = "$want" ] && [ "$(wc -l <"$work/err")" = 1 ]; echo $?)
  check "$name: the input is unchanged" $(cmp -s "$file" "$work/before"; echo $?)
  check "$name: the message names the input" $(grep -q "is the input" "$work/err"; echo $?)
}

# 1. Outputs that are, or would replace, a file the run reads.
cp "$sc" s.toml
printf '[study]\nname = "b"\nkind = "bounds"\nscenario = "s.toml"\n[[axis]]\nname = "gamma2"\nvalues = [100.0, 200.0]\n' >st.toml
refused "study over its own file" 3 st.toml -- study st.toml --out st.toml
refused "study over its scenario" 3 s.toml -- study st.toml --out s.toml
refused "study over its scenario, by another path" 3 s.toml -- study st.toml --out ./sub/../s.toml
mkdir -p sub run
ln s.toml run/summary.json  # the same file under another name (a hard link)
refused "simulate over its scenario (hard link)" 3 s.toml -- simulate run/summary.json --out run
cp "$sc" run2.toml; mkdir -p r2; printf 'row,c1\nr1,-1.0\n' >r2/trajectory.csv
refused "simulate over a data file it names" 3 r2/trajectory.csv -- simulate run2.toml --set "plant.A={file=\"$work/r2/trajectory.csv\"}" --out r2
mkdir -p tdir
printf '[tune]\nevaluations = 2\n[[variable]]\nkey = "law.dfmrac.gamma2"\nlower = 100.0\nupper = 300.0\n[[scenario]]\nfile = "%s"\nset = ["run.duration_s=1.0"]\n' "$sc" >tdir/best.toml
refused "tune over its own file" 3 tdir/best.toml -- tune tdir/best.toml --out tdir --no-progress
check "tune over its own file: no history stream left" $([ ! -e tdir/history.csv.partial ]; echo $?)
printf '[[run]]\nname = "a"\nscenario = "s.toml"\n' >bat.toml
mkdir -p bout/a; cp s.toml bout/a/summary.json
printf '[[run]]\nname = "a"\nscenario = "bout/a/summary.json"\n' >bat2.toml
refused "batch run folder over its scenario" 3 bout/a/summary.json -- batch bat2.toml --out bout
check "batch over its scenario: no tables written" $([ ! -e bout/metrics.csv ]; echo $?)

# 2. Folders the program creates inside --out are never followed through a symlink.
mkdir -p victim bsym; ln -s "$work/victim" bsym/a
"$bin" batch bat.toml --out bsym >/dev/null 2>err; code=$?
check "batch: a run folder that is a symlink is refused (exit $code: $(cat err))" $([ $code = 3 ] && grep -q "is a symlink" err; echo $?)
check "batch: nothing written through it" $([ -z "$(ls -A victim)" ] && [ ! -e bsym/metrics.csv ]; echo $?)
printf 'set terminal dumb\nset output "p.txt"\nplot x\n' >p.gp
sed 's/^evaluations = 2$/evaluations = 2\nplot = "p.gp"/' tdir/best.toml >tplot.toml
mkdir -p tsym; ln -s "$work/victim" tsym/best
"$bin" tune tplot.toml --out tsym --no-progress >/dev/null 2>err; code=$?
check "tune: a best/ that is a symlink is refused before any work (exit $code: $(cat err))" \
  $([ $code = 3 ] && grep -q "best' exists and is a symlink" err && [ ! -e tsym/history.csv.partial ]; echo $?)
check "tune: nothing written through it" $([ -z "$(ls -A victim)" ]; echo $?)

# 3. --out naming a folder: refused before any work, nothing created.
"$bin" study st.toml --out newdir/ >/dev/null 2>err; code=$?
check "study --out DIR/ refused before any work (exit $code)" $([ $code = 3 ] && grep -q "names a folder" err && [ ! -e newdir ]; echo $?)

# 4. A tuning file error found before the first file: no history stream, no folder.
sed 's/^set = \["run.duration_s=1.0"\]$/set = ["run.duration_s=1.0"]\n[[constraint]]\nkind = "delay_margin"\nchannel = 3\nmin_s = 0.01\ntolerance = 0.1/' \
  tdir/best.toml >tchan.toml
"$bin" tune tchan.toml --out tchan --no-progress >/dev/null 2>err; code=$?
check "tune: a channel the plant lacks exits 2 ($(cat err))" $([ $code = 2 ] && grep -q "constraint\[1\].channel = 3" err; echo $?)
check "tune: and leaves nothing behind" $([ ! -e tchan ]; echo $?)

# 5. A study in which every point failed is not a success (its CSV says why, row by row).
printf '[study]\nname = "w"\nkind = "bounds"\nscenario = "s.toml"\n[[axis]]\nname = "w_star"\nvalues = [-1.0, -2.0]\n' >w.toml
"$bin" study w.toml --out w.csv --no-progress >/dev/null 2>err; code=$?
check "a bounds study with w* < 0 everywhere exits 2 ($(cat err))" $([ $code = 2 ] && grep -q "every one of its 2 points failed" err; echo $?)
check "each row names the domain it left" $([ "$(grep -c 'need a finite w\* >= 0' w.csv)" = 2 ]; echo $?)
printf '[study]\nname = "w2"\nkind = "bounds"\nscenario = "s.toml"\n[[axis]]\nname = "w_star"\nvalues = [-1.0, 1.0]\n' >w2.toml
"$bin" study w2.toml --out w2.csv --no-progress >/dev/null 2>&1
check "one valid point makes it a study (exit 0)" $?

# 6. A resume stream with a row beyond the study's points (correctly checksummed) is refused.
"$bin" study st.toml --out full.csv --no-progress >/dev/null 2>&1
# stream_from CSV PARTIAL N [EXTRA]: the stream an interrupted run of CSV's study leaves after its
# first N rows (its fingerprint from CSV.json, the header, each row with its FNV-1a checksum), plus
# EXTRA as one more checked row.
stream_from() {
  $py - "$1.json" "$1" "$2" "$3" "${4:-}" <<'PY'
import json, sys
meta = json.load(open(sys.argv[1]))
rows = open(sys.argv[2]).read().splitlines()
def fnv(b):
    h = 0xcbf29ce484222325
    for c in b:
        h = ((h ^ c) * 0x100000001b3) & 0xFFFFFFFFFFFFFFFF
    return "%016x" % h
body = rows[1:1 + int(sys.argv[4])] + ([sys.argv[5]] if sys.argv[5] else [])
with open(sys.argv[3], "w") as out:
    out.write("#dfmrac-fingerprint " + json.dumps(meta["fingerprint"], separators=(",", ":")) + "\n" + rows[0] + "\n")
    for r in body:
        out.write(r + ",#" + fnv(r.encode()) + "\n")
PY
}
stream_from full.csv long.csv.partial 2 "$(tail -1 full.csv | sed 's/^1,/2,/')"  # a third row of a two-point study
"$bin" study st.toml --out long.csv --resume --no-progress >/dev/null 2>err; code=$?
check "a resume with a row beyond the points is refused ($(cat err))" $([ $code = 2 ] && grep -q "beyond the study's 2 points" err && [ ! -e long.csv ]; echo $?)

# 7. No number for what the run did not reach: a state that never settled.
"$bin" simulate "$sc" --set law.kind=none --set 'nominal.K2=3.0' --set 'nominal.K1=-1.0' --set run.settle_band=0.1 \
  --set 'uncertainty.weights=[[0.0]]' --out never >/dev/null 2>&1
$py - never/summary.json <<'PY'
import json, sys
m = json.load(open(sys.argv[1]))["metrics"]
assert m["settle_time_s_by_state"] == [None], m["settle_time_s_by_state"]
PY
check "a state outside its band at the end has settle time null" $?

# 8. A signal while every margin item is already running (two items on two threads, each ~1.5 s): exit 130 and nothing written.
gtm=$src/studies/gtm/gtm_left_wingtip.toml
printf '[margin]\ntolerance = 0.3\nmax_delay_s = 0.5\nchannels = [1, 2]\nstates = [1]\n[[run]]\nname = "a"\nscenario = "%s"\n' "$gtm" >m.toml
"$bin" margin m.toml --out mout --threads 2 >/dev/null 2>merr & pid=$!
for _ in $(seq 500); do [ -d mout ] && break; sleep 0.01; done  # the output folder exists once the item runs
sleep 0.2
kill -INT $pid; wait $pid; code=$?
check "margin interrupted while its only item runs: exit 130 ($(cat merr))" $([ $code = 130 ]; echo $?)
check "and nothing written" $([ ! -e mout/margins.csv ] && [ ! -e mout/margins.md ]; echo $?)

# 9. A resume continues the same work or refuses (issue 37: the fingerprint covers every input):
# a {file = ...} matrix edited since, and a tuning seed changed since, are refused; unchanged, the
# same stream resumes.
printf 'row,c1\nr1,-1.0\n' >A.csv
sed 's|^A = \[\[-1.0\]\]$|A = { file = "A.csv" }|' "$sc" >sa.toml
printf '[study]\nname = "f"\nkind = "bounds"\nscenario = "sa.toml"\n[[axis]]\nname = "gamma2"\nvalues = [100.0, 200.0]\n' >sf.toml
"$bin" study sf.toml --out f.csv --no-progress >/dev/null 2>&1
stream_from f.csv g.csv.partial 1
"$bin" study sf.toml --out g.csv --resume --no-progress >/dev/null 2>err
check "an unchanged stream resumes to the same bytes ($(cat err))" $(cmp -s f.csv g.csv; echo $?)
stream_from f.csv h.csv.partial 1
printf 'row,c1\nr1,-1.5\n' >A.csv
"$bin" study sf.toml --out h.csv --resume --no-progress >/dev/null 2>err; code=$?
check "a data file edited since is refused (exit $code: $(cat err))" $([ $code = 2 ] && grep -q "data file 'A.csv'" err && [ ! -e h.csv ]; echo $?)
printf '[tune]\nevaluations = 3\nseed = 1\n[[variable]]\nkey = "law.dfmrac.gamma2"\nlower = 100.0\nupper = 300.0\n[[scenario]]\nfile = "%s"\nset = ["run.duration_s=1.0"]\n' "$sc" >ts.toml
"$bin" tune ts.toml --out ts --no-progress >/dev/null 2>&1
sed -i 's/^seed = 1$/seed = 2/' ts.toml
"$bin" tune ts.toml --out ts --no-progress --resume >/dev/null 2>err; code=$?
check "a tuning seed changed since is refused (exit $code: $(cat err))" $([ $code = 2 ] && grep -q "the tuning file" err; echo $?)

# 10. The inputs of a bound against closed forms (issue 37): the Omega1 axis of a bounds study gives
# lambda_max(Omega1' Omega1) = omega^2 and delta* = w* (1 + |omega|), the same constants as `bounds`
# on the scenario with that Omega1; w* of a piecewise W(t) is the amplitude times the largest |value|.
"$bin" bounds "$sc" --set law.dfmrac.omega1=0.6 --gamma1 0.5 --alpha 1.4142135623730951 --json >b06.json 2>/dev/null
printf '[study]\nname = "o"\nkind = "bounds"\nscenario = "%s"\noutputs = ["psi1", "r", "delta_star"]\n[[axis]]\nname = "gamma1"\nvalues = [0.5]\n[[axis]]\nname = "alpha"\nvalues = [1.4142135623730951]\n[[axis]]\nname = "omega1"\nvalues = [0.6]\n' "$sc" >o.toml
"$bin" study o.toml --out o.csv --no-progress >/dev/null 2>&1
$py - b06.json o.csv <<'PY'
import csv, json, math, sys
b = json.load(open(sys.argv[1]))
row = list(csv.DictReader(open(sys.argv[2])))[0]
assert b["lambda_max_omega1"] == 0.36 and math.isclose(b["delta_star"], 1.6, rel_tol=1e-15), b
for k in ("psi1", "r", "delta_star"):
    assert math.isclose(float(row[k]), b[k], rel_tol=1e-12), (k, row[k], b[k])
PY
check "the omega1 axis gives the bounds of the scenario with that Omega1" $?
"$bin" bounds "$sc" --set 'uncertainty.signal={kind="piecewise", amplitude=1.5, hold_s=5.0, values=[0.5, -2.0]}' --json >bp.json 2>/dev/null
$py -c "import json, sys; b = json.load(open('bp.json')); assert b['w_star'] == 3.0 and abs(b['delta_star'] - 4.5) < 1e-12, b"
check "w* of a piecewise W(t) is 1.5 x 2 = 3, delta* = 3 x 1.5" $?

# A tuning whose every point diverges has no cost to print: "none", not "nan".
mkdir -p tdiv
printf '[tune]\nalgorithm = "LN_BOBYQA"\nevaluations = 2\n[[variable]]\nkey = "reference.signals.amplitude"\nlower = 0.5\nupper = 1.5\n[[scenario]]\nfile = "%s"\nset = ["law.kind=none", "uncertainty.weights=[[100.0]]", "run.duration_s=1.0"]\n' "$sc" >tdiv/t.toml
"$bin" tune tdiv/t.toml --out tdiv/out --no-progress >tdiv/log 2>&1
check "a tuning of diverged points prints no number for their cost: $(cat tdiv/log)" \
  $(grep -q 'cost none (a scenario diverged) -> none (a scenario diverged)' tdiv/log && ! grep -qi 'nan' tdiv/log; echo $?)

# simulate's bound line: the bound and the comparison where Theorem 1 covers the run (the numbers of
# summary.json), none with the reason where it does not, no comparison for a run that diverged.
"$bin" simulate "$sc" --out sb1 >sb1.log 2>&1
$py - sb1 <<'PY'
import json, re, sys
d = sys.argv[1]
line = [l for l in open(d + ".log") if l.startswith("bound: ")][0]
b = json.load(open(d + "/summary.json"))["bounds"]
m = re.match(r"bound: max\|e\| last half = (\S+) is within the rigorous bound (\S+) \(Theorem 1", line)
assert m and b["max_e_last_half_within_rigorous"] is True, line
assert abs(float(m.group(2)) / b["rigorous_e_bound"] - 1) < 1e-3, (line, b)
PY
check "simulate prints the bound that applies and the comparison" $?
"$bin" simulate "$src/studies/scenarios/vi_b.toml" --set 'law.kind="mrac"' --out sb2 >sb2.log 2>&1
check "simulate prints no bound where no theorem covers the run: $(grep bound: sb2.log)" \
  $(grep -q '^bound: none (Theorem 1, rigorous form (docs/theory.md, section 3): ' sb2.log; echo $?)
"$bin" simulate "$sc" --set law.dfmrac.gamma2=1e5 --set law.dfmrac.tau_s=0.05 --out sb3 >sb3.log 2>&1
check "simulate compares nothing for a run that diverged: $(grep bound: sb3.log)" \
  $(grep -q '^bound: the rigorous bound .*; not compared: the run did not complete$' sb3.log; echo $?)

echo "$pass passed, $fail failed"
[ $fail = 0 ]
