#!/usr/bin/env bash
# Regenerates results/gtm/: the GTM damage-case runs (metrics, one figure per run), the delay
# margins and the Gamma_Omega2 scale sweep (gamma_sweep/); and results/margins/, the margin tool on a
# loop with a closed-form margin. Needs a build (scripts/build.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
build/dfmrac batch studies/gtm/gtm.toml --out results/gtm
build/dfmrac margin studies/gtm/margins.toml --out results/gtm
build/dfmrac batch studies/gtm/gamma_sweep.toml --out results/gtm/gamma_sweep
build/dfmrac margin studies/margins/delayed_first_order.toml --out results/margins
echo "gtm: results in $(pwd)/results/gtm"
