#!/usr/bin/env bash
# Regenerates results/robustness/: the sampled studies of studies/robustness/ (rows, statistics,
# probabilities with Wilson intervals) and their figures. Needs a build (scripts/dev/build.sh); the
# tuned-gain GTM study reads results/tuning/gtm_left_wingtip/best.toml (scripts/results/main.sh).
set -euo pipefail
cd "$(dirname "$0")/../.."
out=results/robustness
mkdir -p "$out"
for s in vi_a_designs vi_a_lambda gtm_left_wingtip_nominal gtm_left_wingtip_paper gtm_left_wingtip_tuned; do
  build/dfmrac study "studies/robustness/$s.toml" --no-figure --out "$out/$s.csv"
done
gnuplot -e "dir='$out'" studies/robustness/robustness.gp
echo "robustness: results in $(pwd)/$out"
