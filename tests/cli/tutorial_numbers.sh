#!/usr/bin/env bash
# The numbers docs/tutorial.md prints are what its commands give (issue 31): sections 2 and 7 run
# as written (outputs in a temporary folder), and each number, at the precision the tutorial shows
# it, must appear in the tutorial's text; so must the lines README's Quick start shows from
# scripts/results/main.sh. Usage: tutorial_numbers.sh BIN SOURCE_DIR
set -u
bin=$1; src=$(cd "$2" && pwd)
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
doc=$src/docs/tutorial.md
fail=0
metric() {  # SUMMARY KEY FORMAT: the metric (or the bound) of summary.json, formatted
  /usr/bin/python3 -c "import json, sys; d = json.load(open(sys.argv[1])); k = sys.argv[2]
v = d['bounds'][k] if k in d['bounds'] else d['metrics'][k]
print(format(v, sys.argv[3]))" "$1" "$2" "$3"
}
shows() {  # TEXT: must occur in the tutorial (an empty TEXT, a command that printed nothing, fails)
  [ -n "$1" ] || { echo "FAIL: a command printed no number for docs/tutorial.md"; fail=1; return; }
  grep -qF -- "$1" "$doc" || { echo "FAIL: docs/tutorial.md does not show '$1' (what its command gives)"; fail=1; }
}
cd "$src"
# Section 2
"$bin" simulate examples/pitch.toml --out "$work/pitch" >/dev/null || fail=1
"$bin" simulate examples/pitch.toml --set law.kind=none --out "$work/pitch_none" >/dev/null || fail=1
shows "| DF-MRAC, gamma2 = 500 | $(metric "$work/pitch/summary.json" max_e_tail .3g) | $(metric "$work/pitch/summary.json" rigorous_e_bound .3g) |"
shows "| no adaptation | $(metric "$work/pitch_none/summary.json" max_e_tail .3g) |"
# Section 7
for law in none mrac dfmrac; do
  "$bin" simulate examples/pendulum.toml --set law.kind=$law --step-check --out "$work/pendulum_$law" >/dev/null || fail=1
done
row() { echo "| $(metric "$work/pendulum_$1/summary.json" max_e_tail .3g) | $(metric "$work/pendulum_$1/summary.json" rms_residual_tail .3g) | $(metric "$work/pendulum_$1/summary.json" tv_u .1f) |"; }
shows "| none $(row none)"
shows "| MRAC, Gamma = 50 $(row mrac)"
shows "| DF-MRAC, gamma2 = 20, tau = 10 ms $(row dfmrac)"
# The tuning's six-digit costs are those of the optimised build; the sanitizer build (20-60x slower,
# DFMRAC_SLOW_BUILD=1) leaves them out.
if [ "${DFMRAC_SLOW_BUILD:-0}" != 1 ]; then
  "$bin" tune examples/pendulum_tune.toml --out "$work/pendulum_tune" --no-progress >"$work/tune.log" 2>&1 || fail=1
  shows "$(grep -o 'cost [0-9.]* -> [0-9.]*' "$work/tune.log")"
fi
# README's Quick start: the lines scripts/results/main.sh prints (its commands, into $work).
readme_shows() {  # TEXT: must occur in README.md (an empty TEXT fails)
  [ -n "$1" ] || { echo "FAIL: main.sh's command printed no line for README.md"; fail=1; return; }
  grep -qF -- "$1" "$src/README.md" || { echo "FAIL: README.md does not show '$1' (what main.sh prints)"; fail=1; }
}
if [ "${DFMRAC_SLOW_BUILD:-0}" != 1 ]; then
  "$bin" batch studies/paper/paper.toml --step-check --out "$work/paper" >"$work/paper.log" 2>&1 || fail=1
  readme_shows "$(grep -o 'Section VI reproduction: [0-9]* runs completed, [0-9]* diverged' "$work/paper.log")"
  readme_shows "$(grep -o 'diverged: b_nominal (diverged at t = [0-9.]* s' "$work/paper.log")"
  "$bin" tune studies/tuning/gtm_left_wingtip.toml --out "$work/lw" --no-progress >"$work/lw.log" 2>&1 || fail=1
  readme_shows "$(grep -o 'gtm_left_wingtip: .*cost [0-9.]* -> [0-9.]*' "$work/lw.log")"
fi
[ $fail = 0 ] && echo "tutorial_numbers: sections 2 and 7 and README's Quick start print what their commands give"
exit $fail
