#!/usr/bin/env bash
# The command line on bad input: the documented exit code, one line on stderr naming the
# problem, and no output files left behind. Usage: cli_bad_inputs.sh DFMRAC SOURCE_DIR
set -u
bin=$1; src=$2
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
sc=$src/studies/scenarios/vi_a_square.toml
fail=0; n=0
check() {  # expected_code needle args...
  local want=$1 needle=$2; shift 2
  local out="$work/out$n"; n=$((n + 1))
  "$bin" "$@" --out "$out" >"$work/stdout" 2>"$work/stderr"; local code=$?
  local lines; lines=$(wc -l <"$work/stderr")
  if [ "$code" != "$want" ]; then echo "FAIL ($*): exit $code, want $want"; fail=1; fi
  if [ "$lines" != 1 ]; then echo "FAIL ($*): $lines lines on stderr"; cat "$work/stderr"; fail=1; fi
  if ! grep -qF -- "$needle" "$work/stderr"; then echo "FAIL ($*): stderr lacks '$needle':"; cat "$work/stderr"; fail=1; fi
  if [ "$want" != 4 ] && [ -e "$out" ] && [ -n "$(ls -A "$out")" ]; then echo "FAIL ($*): left files in $out"; fail=1; fi
}
check 2 "law.dfmrac.gama2" simulate "$sc" --set law.dfmrac.gama2=300
check 2 "law.dfmrac.omega1" simulate "$sc" --set law.dfmrac.omega1=1.5
check 2 "law.dfmrac.tau_s" simulate "$sc" --set law.dfmrac.tau_s=0.0105
check 2 "law.dfmrac.gamma2" simulate "$sc" --set law.dfmrac.gamma2=-1
check 2 "plant.A" simulate "$sc" --set 'plant.A=[[nan]]'
check 2 "not Hurwitz" simulate "$src/studies/scenarios/vi_b_printed.toml"
check 2 "cannot read" simulate "$work/missing.toml"
check 2 "--set" simulate "$sc" --set gamma2
printf 'x' >"$work/plainfile"
check_io() {  # an unwritable --out: exit 3, one line naming the folder
  "$bin" simulate "$sc" --out "$work/plainfile/sub" >"$work/stdout" 2>"$work/stderr"; local code=$?
  n=$((n + 1))
  if [ "$code" != 3 ] || [ "$(wc -l <"$work/stderr")" != 1 ] || ! grep -qF "plainfile/sub" "$work/stderr"; then
    echo "FAIL (unwritable --out): exit $code"; cat "$work/stderr"; fail=1; fi
}
check_io
check 4 "diverged" simulate "$sc" --set law.kind=none --set 'uncertainty.weights=[[30.0]]' --set run.divergence_limit=100.0
if [ $fail = 0 ]; then echo "cli_bad_inputs: $n cases passed"; fi
exit $fail
