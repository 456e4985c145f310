#!/usr/bin/env bash
# Regenerates results/gtm/: the GTM damage-case runs (metrics, one figure per run) and the delay
# margins. Needs a build (scripts/build.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
build/dfmrac batch studies/gtm/gtm.toml --out results/gtm
build/dfmrac margin studies/gtm/margins.toml --out results/gtm
echo "gtm: results in $(pwd)/results/gtm"
