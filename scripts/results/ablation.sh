#!/usr/bin/env bash
# Regenerates results/ablation/ (studies/ablation/): VI.A and VI.B with Omega1 swept at the paper's
# gamma2 and tau beside MRAC at the matched gain Gamma = gamma2 / tau, Remark 7's first transient
# phase gain-matched, Remark 6's persistent excitation, and their figures. Needs a build
# (scripts/dev/build.sh) and gnuplot.
set -euo pipefail
cd "$(dirname "$0")/../.."
out=results/ablation
mkdir -p "$out"
for s in studies/ablation/*.toml; do
  build/dfmrac study "$s" --no-figure --out "$out/$(basename "$s" .toml).csv"
done
gnuplot -e "dir='$out'" studies/ablation/ablation.gp
echo "ablation: results in $(pwd)/$out"
