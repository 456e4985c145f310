# Sourced by the command-line test scripts (trust_outputs.sh, no_false_results.sh), whose arguments
# are DFMRAC SOURCE_DIR: sets bin, src, sc (the VI.A scenario) and py (Debian's python3), works in a
# temporary folder removed on exit, and gives check NAME STATUS, which counts passes and failures.
set -u
bin=$(realpath "$1"); src=$(cd "$2" && pwd)
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
cd "$work" || exit 1
sc=$src/studies/scenarios/vi_a_square.toml
py=/usr/bin/python3
pass=0; fail=0
check() {  # check NAME CONDITION-EXIT-CODE
  if [ "$2" = 0 ]; then pass=$((pass + 1)); else echo "FAIL: $1"; fail=$((fail + 1)); fi
}
