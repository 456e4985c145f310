#!/usr/bin/env bash
# The lint gate (issue 32), first in .ci/run; seconds. Fails on:
#   - a C++ file that clang-format (.clang-format: Google style, 120 columns) would change;
#   - an include against the layers (scripts/dev/check_layers.py, docs/architecture.md);
#   - a pyflakes finding in the Python files;
#   - a planted bug of tests/mutants/mutants.toml whose text no longer occurs exactly once in its
#     file (the code moved on and the mutant would plant nothing: scripts/dev/mutate.py --check).
# With --tidy [REV], it also runs clang-tidy (.clang-tidy) on the library and program sources that
# changed since REV (all of them without REV; about 25 s per file), which needs build/ configured
# (compile_commands.json), and fails on any warning.
# Fix the formatting with: git ls-files '*.cpp' '*.hpp' | xargs clang-format -i
set -euo pipefail
cd "$(dirname "$0")/../.."
status=0
mapfile -t cxx < <(git ls-files '*.cpp' '*.hpp')
bad=()
for f in "${cxx[@]}"; do
  clang-format --dry-run -Werror "$f" >/dev/null 2>&1 || bad+=("$f")
done
if [ ${#bad[@]} -gt 0 ]; then
  echo "lint: clang-format would change ${#bad[@]} file(s): ${bad[*]}"
  status=1
fi
/usr/bin/python3 scripts/dev/check_layers.py || status=1
mapfile -t py < <(git ls-files '*.py')
pyflakes3 "${py[@]}" || status=1
/usr/bin/python3 scripts/dev/mutate.py --check >/dev/null || status=1
if [ "${1:-}" = "--tidy" ]; then
  [ -f build/compile_commands.json ] || { echo "lint: --tidy needs a configured build/ (bash scripts/dev/build.sh)"; exit 2; }
  if [ -n "${2:-}" ]; then
    mapfile -t tidy < <(git diff --name-only "$2" -- 'src/*.cpp' 'apps/*.cpp')
  else
    mapfile -t tidy < <(git ls-files 'src/*.cpp' 'apps/*.cpp')
  fi
  if [ ${#tidy[@]} -gt 0 ]; then
    printf '%s\n' "${tidy[@]}" | xargs -P "$(nproc)" -n 1 clang-tidy-14 -p build --quiet --warnings-as-errors='*' \
      2>/dev/null || status=1
  fi
fi
[ $status -eq 0 ] && echo "lint: clean (${#cxx[@]} C++ files formatted, layers, ${#py[@]} Python files, the mutants' texts)"
exit $status
