#!/usr/bin/env bash
# Configures and builds (Release) into build/. Idempotent. With TARGET names, builds only those
# (scripts/results/main.sh builds only the program: the tests and benchmarks are the test
# command's). DFMRAC_WERROR=ON (as .ci/run sets it) makes every warning of the project an error;
# unset, the build keeps the setting it has. DFMRAC_BUILD_TESTS=OFF (as the main job sets it) leaves
# the tests and benchmarks out of the configuration, so that their packages need not be installed.
# Usage: bash scripts/dev/build.sh [TARGET...]
set -euo pipefail
cd "$(dirname "$0")/../.."
tests=${DFMRAC_BUILD_TESTS:-ON}
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DDFMRAC_BUILD_TESTS="$tests" -DDFMRAC_BUILD_BENCH="$tests" \
      ${DFMRAC_WERROR:+-DDFMRAC_WERROR="$DFMRAC_WERROR"} >/dev/null
targets=()
for t in "$@"; do targets+=(--target "$t"); done
cmake --build build -j"$(nproc)" "${targets[@]}"
