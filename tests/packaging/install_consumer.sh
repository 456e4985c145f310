#!/usr/bin/env bash
# The installed CMake package works for an outside project (issue 11): `cmake --install` into a
# temporary prefix puts the library (static, or shared with -DBUILD_SHARED_LIBS=ON), the public headers under include/dfmrac/ (and none of the
# internal ones), the program and dfmracConfig.cmake there; tests/packaging/consumer builds against that
# prefix with find_package(dfmrac) and dfmrac::dfmrac, and its max|e| on VI.A equals, to the bit,
# the installed program's. Everything is written under a temporary folder.
# Usage: install_consumer.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
build=$1 src=$2
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
fail() { echo "install_consumer: $*"; exit 1; }
cmake --install "$build" --prefix "$tmp/prefix" > "$tmp/install.log" 2>&1 || { cat "$tmp/install.log"; fail "cmake --install failed"; }
p=$tmp/prefix
for f in include/dfmrac/scenario.hpp include/dfmrac/simulator.hpp include/dfmrac/version.hpp bin/dfmrac \
         lib/cmake/dfmrac/dfmracConfig.cmake lib/cmake/dfmrac/dfmracConfigVersion.cmake; do
  [ -e "$p/$f" ] || fail "not installed: $f"
done
compgen -G "$p/lib*/libdfmrac.a" > /dev/null || compgen -G "$p/lib*/libdfmrac.so" > /dev/null ||
  fail "not installed: libdfmrac.a or libdfmrac.so"
for f in kernel kernel_sizes recorder history integrator laws toml_reader tune_detail; do
  [ ! -e "$p/include/dfmrac/$f.hpp" ] || fail "an internal header is installed: $f.hpp"
done
extra=()  # a sanitized library needs its compiler's sanitizer runtime in the consumer's link
if grep -Eq '^DFMRAC_(SANITIZE|FUZZ):BOOL=ON' "$build/CMakeCache.txt"; then
  cxx=$(sed -n 's/^CMAKE_CXX_COMPILER:[A-Z]*=//p' "$build/CMakeCache.txt")
  extra=(-DCMAKE_CXX_COMPILER="$cxx" -DCMAKE_CXX_FLAGS=-fsanitize=address,undefined
         -DCMAKE_EXE_LINKER_FLAGS=-fsanitize=address,undefined)
fi
cmake -S "$src/tests/packaging/consumer" -B "$tmp/consumer" -DCMAKE_PREFIX_PATH="$p" -DCMAKE_BUILD_TYPE=Release "${extra[@]}" \
  > "$tmp/configure.log" 2>&1 || { cat "$tmp/configure.log"; fail "the consumer does not configure"; }
cmake --build "$tmp/consumer" > "$tmp/build.log" 2>&1 || { cat "$tmp/build.log"; fail "the consumer does not build"; }
scenario=$src/studies/scenarios/vi_a_square.toml
line=$("$tmp/consumer/consumer" "$scenario") || fail "the consumer's run failed: $line"
"$p/bin/dfmrac" simulate "$scenario" --out "$tmp/run" > /dev/null
/usr/bin/python3 - "$line" "$tmp/run/summary.json" <<'PY'
import json, sys
line, summary = sys.argv[1], json.load(open(sys.argv[2]))
got = float(line.split("max_e ")[1])
want = summary["metrics"]["max_e"]
if "completed" not in line or got != want or not (0.0 < got < 0.1):
    sys.exit("install_consumer: the consumer printed %r; the program's max_e is %r" % (line, want))
PY
# The Python module, when this build has one: imported from the prefix, the program's numbers.
pyline=""
if ls "$build"/python/dfmrac*.so > /dev/null 2>&1; then
  pydir=$(ls -d "$p"/lib/python3*/dist-packages 2>/dev/null | head -1)
  [ -n "$pydir" ] && ls "$pydir"/dfmrac*.so > /dev/null 2>&1 || fail "the Python module is not installed under lib/python3.X/dist-packages"
  (cd "$tmp" && PYTHONPATH=$pydir PYTHONDONTWRITEBYTECODE=1 /usr/bin/python3 - "$scenario" "$tmp/run/summary.json" "$pydir" <<'PY'
import json, os, sys
import dfmrac
assert os.path.dirname(os.path.abspath(dfmrac.__file__)) == os.path.abspath(sys.argv[3]), dfmrac.__file__
got = dfmrac.simulate(sys.argv[1])["metrics"]["max_e"]
want = json.load(open(sys.argv[2]))["metrics"]["max_e"]
if got != want:
    sys.exit("install_consumer: the installed Python module gives max_e %r, the program %r" % (got, want))
PY
  ) || fail "the installed Python module failed"
  pyline="; the installed Python module gives the same"
fi
echo "install_consumer: $line (equal to the installed program's$pyline)"
