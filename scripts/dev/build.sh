#!/usr/bin/env bash
# Configures and builds (Release) into build/. Idempotent. DFMRAC_WERROR=ON (as .ci/run sets it)
# makes every warning of the project an error.
set -euo pipefail
cd "$(dirname "$0")/../.."
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DDFMRAC_WERROR="${DFMRAC_WERROR:-OFF}" >/dev/null
cmake --build build -j"$(nproc)"
