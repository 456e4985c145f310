#!/usr/bin/env bash
# The main job on its default case: install dependencies, build, regenerate the paper's
# Section VI reproduction (results/paper/: figures, metrics table, one folder per run) and run a
# short damage-case auto-tuning (results/tuning/).
set -euo pipefail
cd "$(dirname "$0")/../.."
bash scripts/dev/deps.sh main      # the program's packages only; the test command installs the rest
DFMRAC_BUILD_TESTS=OFF bash scripts/dev/build.sh dfmrac  # the program only; the tests are the test command's
build/dfmrac batch studies/paper/paper.toml --step-check --out results/paper
# A short version of the damage-case auto-tuning (about 20 s): DF-MRAC + ALR gains for the left
# wingtip case, then robustly over both damage cases with and without the paper's delays.
build/dfmrac tune studies/tuning/gtm_left_wingtip.toml --out results/tuning/gtm_left_wingtip --no-progress
build/dfmrac tune studies/tuning/gtm_robust.toml --out results/tuning/gtm_robust --no-progress
echo "main: results in $(pwd)/results/paper (metrics.md, fig*.png) and $(pwd)/results/tuning (report.md, best.toml)"
