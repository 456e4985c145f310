#!/usr/bin/env bash
# dfmrac plot (issue 11): figures of run folders in PNG, SVG and PDF; the legend names the
# overrides that differ; a diverged run is marked; bad input is one line (exit 2) and leaves no file;
# a folder name with quotes stays data. Usage: plot.sh DFMRAC SOURCE_DIR
set -u
bin=$(realpath "$1"); src=$(cd "$2" && pwd)
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
cd "$work" || exit 1
fail=0
check() { if ! eval "$1"; then echo "FAIL: $2"; fail=1; fi; }
sc=$src/studies/scenarios
"$bin" simulate "$sc/vi_a_square.toml" --set run.duration_s=5.0 --set law.dfmrac.gamma2=100 --out g100 >/dev/null
"$bin" simulate "$sc/vi_a_square.toml" --set run.duration_s=5.0 --set law.dfmrac.gamma2=300 --out "it's g300" >/dev/null
"$bin" simulate "$sc/vi_b.toml" --set law.kind=none --out vib_none >/dev/null 2>&1  # diverges (exit 4)
"$bin" simulate "$sc/vi_b.toml" --set run.duration_s=5.0 --out vib >/dev/null

"$bin" plot g100 "it's g300" --out two.svg >/dev/null
check '[ $? = 0 ] && grep -q "law.dfmrac.gamma2=100" two.svg && grep -q "law.dfmrac.gamma2=300" two.svg' \
  "the SVG legend does not name the differing overrides"
check '! grep -q "run.duration_s=5" two.svg' "the legend names an override every run shares"
"$bin" plot vib_none vib --out vib.png >/dev/null
check '[ "$(head -c 8 vib.png | od -An -tx1 | tr -d " \n")" = 89504e470d0a1a0a ]' "vib.png is not a PNG"
"$bin" plot vib_none vib --out vib.svg >/dev/null
check 'grep -q "diverged at t = 11.218 s" vib.svg' "the diverged run is not marked with its time"
"$bin" plot vib --out vib.pdf >/dev/null
check '[ "$(head -c 5 vib.pdf)" = "%PDF-" ]' "vib.pdf is not a PDF"
"$bin" plot g100 >/dev/null
check '[ -s g100/plot.png ]' "one run without --out: no RUN/plot.png"
# Named states and inputs (plant.state_names, state_units, input_names) title the panels.
"$bin" simulate "$src/examples/pitch.toml" --set run.duration_s=4.0 --out pitch >/dev/null
"$bin" plot pitch --out pitch.svg >/dev/null
check 'grep -q "x_1: alpha (rad)" pitch.svg && grep -q "e_2 = x_2 - x_m,2: q (rad/s)" pitch.svg && grep -q "every input: elevator" pitch.svg' \
  "the panels do not carry the state and input names"
check 'grep -q "\"name\": \"alpha\"" pitch/summary.json && grep -q "\"unit\": \"rad/s\"" pitch/summary.json' \
  "summary.json does not carry the state names and units"

# Issue 31: a diverged run does not flatten the others (the ranges are the completed runs': no tick
# at 1e5 or more), and the note says so above the panels; the true W beside W_hat.
check '! grep -q "e+0[5-9]" vib.svg && grep -q "the ranges are the completed runs" vib.svg' \
  "a diverged run's blow-up sets the panels' ranges"
check 'grep -q "W_hat (solid) and the true W (dash-dot)" vib.svg' "the true W is not drawn beside W_hat"
# States, a time window and a log scale for |e|: only the states asked for have panels.
"$bin" plot vib_none vib --states 2 --from 5 --to 15 --log-error --out part.svg >/dev/null
check 'grep -q "x_2 (solid)" part.svg && ! grep -q "x_1 (solid)" part.svg && grep -q "|e_2| (log scale)" part.svg' \
  "--states 2 --log-error: not the panels of state 2 alone, on a log scale"
# A batch's folder stands for its runs, labelled by their captions; a long label is cut to fit the legend.
sed "s|\.\./\.\./studies|$src/studies|" "$src/tests/data/batch_small.toml" |
  sed 's/^name = "noise_mrac"$/name = "noise_mrac"\ncaption = "MRAC on the noise weight, a caption long enough to overflow any legend box"/' >b.toml
"$bin" batch b.toml --out bout >/dev/null
"$bin" plot bout --out batch.svg >batch.log
check '[ $? = 0 ] && grep -q "MRAC on the noise weight, a caption long enough to overfl\.\.\." batch.svg && grep -q "vi_a_chirp.toml" batch.svg && grep -q "^wrote batch.svg (3 runs)" batch.log' \
  "a batch folder: not its runs with their captions (cut to 60 characters)"

expect2() {  # message, args...: exit 2 with one line, no figure
  local what=$1; shift
  "$bin" plot "$@" >/dev/null 2>err; local rc=$?
  check "[ $rc = 2 ] && [ \"\$(wc -l <err)\" = 1 ] && grep -q '$what' err" "plot $*: exit $rc, or not one line naming '$what' ($(head -c 200 err))"
}
expect2 "is not a run folder" nowhere --out x.png
expect2 "need a .png, .svg or .pdf" g100 --out x.jpg
expect2 "only runs of one size" g100 vib --out x.png
expect2 "name the figure with --out" g100 vib
expect2 "at most 8" g100 g100 g100 g100 g100 g100 g100 g100 g100 --out x.png
expect2 "at most 8 in one figure (name a batch" bout bout bout --out x.png
expect2 "states 3: the runs have states 1..2" vib --states 3 --out x.png
expect2 "need 0 <= from < to" vib --from 30 --out x.png
check '[ ! -e x.png ] && [ ! -e x.jpg ] && [ -z "$(find . -name "*.tmp.*")" ]' "a refused plot left a file"
[ $fail = 0 ] && echo "plot: PNG, SVG and PDF figures, legends, divergence marks and refusals as expected"
exit $fail
