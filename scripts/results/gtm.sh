#!/usr/bin/env bash
# Regenerates results/gtm/: the GTM damage-case runs (metrics, one figure per run), the same runs on
# the full 8-state aircraft (full_plant/: metrics only), the delay
# margins (and beside them the linear ones, loop_margins.md) and the Gamma_Omega2 scale sweep (gamma_sweep/); and results/margins/, the margin tool on a
# loop with a closed-form margin. Needs a build (scripts/dev/build.sh).
set -euo pipefail
cd "$(dirname "$0")/../.."
build/dfmrac batch studies/gtm/gtm.toml --step-check --out results/gtm
build/dfmrac batch studies/gtm/gtm_full_plant.toml --step-check --no-figure --out results/gtm/full_plant
build/dfmrac margin studies/gtm/margins.toml --out results/gtm
/usr/bin/python3 scripts/results/gtm_loop.py  # loop_margins.md: the linear margins beside margins.csv
# Sobol indices of the left-wingtip case (sensitivity/: the rows, OUT.sensitivity.csv, the figure).
mkdir -p results/gtm/sensitivity
build/dfmrac study studies/gtm/sensitivity.toml --no-figure --out results/gtm/sensitivity/sensitivity.csv >/dev/null
gnuplot -e "dir='results/gtm/sensitivity'" studies/gtm/sensitivity.gp
build/dfmrac batch studies/gtm/gamma_sweep.toml --step-check --out results/gtm/gamma_sweep
build/dfmrac margin studies/margins/delayed_first_order.toml --out results/margins
# The chaotic scaled-gain runs as ensembles (studies/gtm/ensembles/: 64 members each), their table
# (ensembles.md: median and 5-95 % range from each OUT.stats.csv, beside the single run of
# metrics.csv) and figure.
ens=results/gtm/ensembles
mkdir -p "$ens"
runs="nominal_dfmrac nominal_alr lw_dfmrac lw_alr lw_rud10ms_dfmrac lw_rud10ms_alr vt_dfmrac vt_alr vt_realloc_dfmrac vt_realloc_alr lw_alr_printed_gains"
for r in $runs; do build/dfmrac study "studies/gtm/ensembles/$r.toml" --no-figure --out "$ens/$r.csv" >/dev/null; done
{
  echo "# GTM ensembles"
  echo
  echo "Each run of results/gtm/metrics.md named here, as 64 members whose initial u and p are perturbed by at most"
  echo "1e-9 ft/s and 1e-12 rad/s (studies/gtm/ensembles/, seeded Monte Carlo): median [5 %, 95 %] over the members"
  echo "(type-7 quantiles, docs/sampling.md), and the single unperturbed run of metrics.md. p, q, r errors in rad/s;"
  echo "TV(u) over the six commands (deg); time on a limit of any channel (s)."
  echo
  echo "| run | completed | max abs e_p | max abs e_q | max abs e_r | TV(u) | time on a limit (s) | single run: e_p, TV(u) |"
  echo "|---|---|---|---|---|---|---|---|"
  for r in $runs; do
    awk -F, -v run="$r" '
      FNR == 1 { file++ }
      file == 1 && FNR > 1 { members++; if ($NF == "completed") done++ }
      file == 2 && FNR > 1 { q[$1] = sprintf("%.3g [%.3g, %.3g]", $8, $7, $9) }
      file == 3 && FNR == 1 { for (i = 1; i <= NF; ++i) c[$i] = i }
      file == 3 && FNR > 1 && $1 == run { single = sprintf("%.3g, %.3g", $c["max_abs_e_4"], $c["tv_u"]) }
      END { printf "| %s | %d of %d | %s | %s | %s | %s | %s | %s |\n", run, done, members, q["max_abs_e_4"], q["max_abs_e_5"],
                   q["max_abs_e_6"], q["tv_u"], q["limit_time_s"], single }' \
      "$ens/$r.csv" "$ens/$r.stats.csv" results/gtm/metrics.csv
  done
} >"$ens/ensembles.md.partial"
mv "$ens/ensembles.md.partial" "$ens/ensembles.md"
gnuplot -e "dir='$ens'" studies/gtm/ensembles/ensembles.gp
echo "gtm: results in $(pwd)/results/gtm"
