#!/usr/bin/env bash
# The whole test suite in a Debug build (-O1 -g1, no NDEBUG: Eigen's assertions and our own are on)
# with AddressSanitizer and UndefinedBehaviorSanitizer (any report fails the run:
# -fno-sanitize-recover=all, halt_on_error). One build serves both gates (issue 6). The Python module
# is off here: an ASan library cannot be loaded into a python3 that was not started with ASan.
# Disk: the library is shared and the debug information is line tables only (-g1: reports still
# name file and line). Static with -g, each of the 34 programs linking it carried its own copy of
# the instrumented library (67-299 MB each), 8.4 GB in all, and a CI machine ran out of disk.
# The build is clang's with the libFuzzer coverage (DFMRAC_FUZZ=ON), so that scripts/dev/fuzz.sh
# fuzzes from this same build instead of compiling the library a third time (issue 32: CI time).
# With --build-only it configures and builds, and runs nothing.
set -euo pipefail
cd "$(dirname "$0")/../.."
bash scripts/dev/deps.sh
cmake -S . -B build-asan -DCMAKE_CXX_COMPILER=clang++-14 -DCMAKE_BUILD_TYPE=Debug "-DCMAKE_CXX_FLAGS_DEBUG=-O1 -g1" \
      -DDFMRAC_FUZZ=ON -DBUILD_SHARED_LIBS=ON -DDFMRAC_BUILD_BENCH=OFF -DDFMRAC_PYTHON=OFF >/dev/null
cmake --build build-asan -j"$(nproc)"
[ "${1:-}" = --build-only ] && exit 0
cd build-asan
export ASAN_OPTIONS=halt_on_error=1:abort_on_error=1 UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1
# The command-line scripts shrink their workloads in this 20 to 60 times slower build (same checks).
export DFMRAC_SLOW_BUILD=1
# 1800 s per test: trust_outputs took over 900 s here once, with the machine shared with a build.
ctest --output-on-failure -j"$(nproc)" --timeout 1800
