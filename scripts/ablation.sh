#!/usr/bin/env bash
# Regenerates results/ablation/: VI.A with Omega1 swept over [0, 1) at the paper's gamma2 and tau,
# and MRAC at the matched gain Gamma = gamma2 / tau, for the square, chirp and noise weights
# (studies/ablation/). Needs a build (scripts/build.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
out=results/ablation
mkdir -p "$out"
for w in square chirp noise; do
  build/dfmrac study "studies/ablation/omega1_$w.toml" --out "$out/omega1_$w.csv"
  build/dfmrac study "studies/ablation/mrac_$w.toml" --out "$out/mrac_$w.csv"
done
echo "ablation: results in $(pwd)/$out"
