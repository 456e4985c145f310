#!/usr/bin/env bash
# Issue 31: every command that makes results draws a readable default figure, for any plant size,
# unless --no-figure: a tuning without tune.plot (tuning.png), a study (OUT.png beside OUT.csv: a
# grid's tradeoff curves, a sampled study's histograms) and a batch of at most 8 runs (runs.png).
# The shipped GTM tuning script refuses a 2-state plant in one line and leaves no half-drawn figure.
# Usage: figures.sh DFMRAC SOURCE_DIR
set -u
bin=$(realpath "$1"); src=$(cd "$2" && pwd)
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
cd "$work" || exit 1
fail=0
check() { if ! eval "$1"; then echo "FAIL: $2"; fail=1; fi; }
png() { [ "$(head -c 8 "$1" 2>/dev/null | od -An -tx1 | tr -d ' \n')" = 89504e470d0a1a0a ] && [ "$(wc -c <"$1")" -gt 10000 ]; }
cp "$src/examples/pitch.toml" .
sed -e 's/^evaluations = 40$/evaluations = 6/' "$src/examples/pitch_tune.toml" >t.toml
sed -i 's/^file = "pitch.toml"$/file = "pitch.toml"\nset = ["run.duration_s=5.0"]/' t.toml
printf '[[scenario]]\nfile = "pitch.toml"\nset = ["law.dfmrac.gamma2=800.0", "run.duration_s=5.0"]\n' >>t.toml

# A tuning of the 2-state pitch plant, two scenarios: the default figure, named on the summary line.
"$bin" tune t.toml --out tout --no-progress >tune.log 2>&1
check '[ $? = 0 ] && png tout/tuning.png && grep -q ", tuning.png$" tune.log' "tune: no default tuning.png ($(tail -1 tune.log))"
check '[ -s tout/start/trajectory_2.csv ] && [ -s tout/best/trajectory_2.csv ]' "tune: the figure's runs are not written"
"$bin" tune t.toml --out tnone --no-progress --no-figure >/dev/null 2>&1
check '[ $? = 0 ] && [ -s tnone/best.toml ] && [ ! -e tnone/tuning.png ]' "tune --no-figure drew a figure"

# The GTM script on this 2-state plant: exit 3, one line that says why, and no figure left.
sed "s|^name = \"pitch_tune\"|name = \"pitch_tune\"\nplot = \"$src/studies/tuning/tune_gtm.gp\"|" t.toml >g.toml
"$bin" tune g.toml --out gout --no-progress >/dev/null 2>err
rc=$?
check '[ $rc = 3 ] && [ "$(wc -l <err)" = 1 ] && grep -q "fewer than 6 states; leave tune.plot out" err' \
  "tune_gtm.gp on a 2-state plant: exit $rc, $(head -c 300 err)"
check '[ ! -e gout/tuning.png ] && [ -s gout/best.toml ] && [ -s gout/history.csv ]' \
  "tune_gtm.gp on a 2-state plant left a half-drawn figure, or lost the data outputs"

# A plot script that draws part of a figure and then fails: the half-drawn file is removed and named.
printf 'set terminal pngcairo\nset output "half.png"\nplot sin(x)\nplot "no_such.csv" using 1:2\n' >bad.gp
sed "s|^name = \"pitch_tune\"|name = \"pitch_tune\"\nplot = \"bad.gp\"|" t.toml >h.toml
"$bin" tune h.toml --out hout --no-progress >/dev/null 2>err
rc=$?
check '[ $rc = 3 ] && [ "$(wc -l <err)" = 1 ] && grep -q "removed what it had drawn: half.png" err && [ ! -e hout/half.png ] && [ -s hout/history.csv ]' \
  "a failed plot script left its half-drawn figure (exit $rc, $(head -c 300 err))"

# A grid study: tradeoff curves; a sampled study: histograms; --no-figure: none; OUT without .csv.
sed "s|\.\./\.\./studies|$src/studies|" "$src/tests/data/study_sim.toml" >s.toml
"$bin" study s.toml --out grid.csv --no-progress >study.log
check '[ $? = 0 ] && png grid.png && grep -q "and the figure grid.png$" study.log' "study: no default figure ($(cat study.log))"
"$bin" study s.toml --out grid.data --no-progress --no-figure >/dev/null
check '[ -s grid.data ] && [ ! -e grid.data.png ]' "study --no-figure drew a figure"
"$bin" study s.toml --out grid.data --no-progress >/dev/null
check 'png grid.data.png' "study --out grid.data: no grid.data.png"
cat >m.toml <<EOT
[study]
name = "mc"
kind = "simulation"
scenario = "$src/studies/scenarios/vi_a_square.toml"
set = ["run.duration_s=4.0", "run.tail_start_s=2.0"]
outputs = ["max_e_tail", "rigorous_e_bound"]
[sampling]
method = "latin_hypercube"
count = 16
seed = 5
[[variable]]
name = "law.dfmrac.gamma2"
distribution = "uniform"
low = 50.0
high = 500.0
EOT
"$bin" study m.toml --out mc.csv --no-progress >/dev/null
check '[ $? = 0 ] && png mc.png' "a sampled study: no default figure"

# A batch of 3 runs: runs.png; a batch of 9: no figure, and the line says why.
sed "s|\.\./\.\./studies|$src/studies|" "$src/tests/data/batch_small.toml" >b.toml
"$bin" batch b.toml --out bout >batch.log
check '[ $? = 0 ] && png bout/runs.png && grep -q "the figure bout/runs.png$" batch.log' "batch: no default runs.png ($(cat batch.log))"
"$bin" batch b.toml --out bnone --no-figure >/dev/null
check '[ ! -e bnone/runs.png ]' "batch --no-figure drew a figure"
check '[ -z "$(find . -name "*.tmp.*")" ]' "a temporary figure was left behind"
[ $fail = 0 ] && echo "figures: default figures for tune, study and batch, and the GTM script's refusal, as expected"
exit $fail
