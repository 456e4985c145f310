#!/usr/bin/env bash
# Regenerates results/gtm/: the GTM damage-case runs (metrics, one figure per run), the delay
# margins and the Gamma_Omega2 scale sweep (gamma_sweep/). Needs a build (scripts/build.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
build/dfmrac batch studies/gtm/gtm.toml --out results/gtm
build/dfmrac margin studies/gtm/margins.toml --out results/gtm
build/dfmrac batch studies/gtm/gamma_sweep.toml --out results/gtm/gamma_sweep
echo "gtm: results in $(pwd)/results/gtm"
