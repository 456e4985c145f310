#!/usr/bin/env bash
# Regenerates results/wing_rock/ (studies/wing_rock/, issue 33): the bases batch (exact and RBF
# bases, DF-MRAC and MRAC, two coefficient sets), the tau / gamma2 study, the tuning and the
# figure. Needs a build (scripts/dev/build.sh) and gnuplot.
set -euo pipefail
cd "$(dirname "$0")/../.."
out=results/wing_rock
mkdir -p "$out"
build/dfmrac batch studies/wing_rock/bases.toml --step-check --no-figure --out "$out/bases"
build/dfmrac study studies/wing_rock/tau_gamma2.toml --no-figure --out "$out/tau_gamma2.csv"
rm -rf "$out/tune"
build/dfmrac tune studies/wing_rock/tune.toml --out "$out/tune"
gnuplot -e "dir='$out'" studies/wing_rock/wing_rock.gp
echo "wing_rock: results in $(pwd)/$out"
