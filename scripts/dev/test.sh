#!/usr/bin/env bash
# The whole test suite: install dependencies, build, run every test with CTest.
set -euo pipefail
cd "$(dirname "$0")/../.."
bash scripts/dev/deps.sh
bash scripts/dev/build.sh
cd build
ctest --output-on-failure -j"$(nproc)"
