#!/usr/bin/env bash
# The main job on its default case: install dependencies, build, and regenerate the paper's
# Section VI reproduction (results/paper/: figures, metrics table, one folder per run).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/deps.sh
bash scripts/build.sh
build/dfmrac batch studies/paper/paper.toml --out results/paper
echo "main: results in $(pwd)/results/paper (metrics.md, fig*.png)"
