#!/usr/bin/env bash
# Regenerates results/tradeoff/: the bounds and simulation sweeps of studies/tradeoff/ and their
# figures. Needs a build (scripts/dev/build.sh).
set -euo pipefail
cd "$(dirname "$0")/../.."
out=results/tradeoff
mkdir -p "$out"
for s in psi_vs_alpha bounds_vs_gamma2 tightest_vs_gamma2 bounds_vs_mu sim_vs_bounds rate_fit; do
  build/dfmrac study "studies/tradeoff/$s.toml" --no-figure --out "$out/$s.csv"
done
gnuplot -e "dir='$out'" studies/tradeoff/tradeoff.gp
echo "tradeoff: results in $(pwd)/$out"
