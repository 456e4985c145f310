#!/usr/bin/env bash
# Regenerates results/tuning/: (a) VI.A DF-MRAC and MRAC tuned against the same cost, (b) the GTM
# damage-case auto-tuning (left wingtip; then robust over both damage cases with and without the
# paper's delays), (d) VI.A tuned under a certified bound (Theorem 1's rigorous bound on limsup |e|
# at most 0.05) and without it, (e) the left-wingtip tuning with delay margins of at least 20 ms on the
# aileron and rudder and the margins of both tunings, (c) a Pareto front of tracking cost against control activity (total variation
# of u), by sweeping the TV weight of the VI.A tuning, (f) the head-to-head of four laws on VI.A.
# Needs a build (scripts/dev/build.sh).
set -euo pipefail
cd "$(dirname "$0")/../.."
out=results/tuning
mkdir -p "$out"
for t in via_dfmrac via_mrac via_constrained via_certified gtm_left_wingtip gtm_left_wingtip_margin gtm_robust; do
  build/dfmrac tune "studies/tuning/$t.toml" --out "$out/$t" --no-progress
done
# (b) The robust tuning with the worst scenario's cost instead of the mean.
build/dfmrac tune studies/tuning/gtm_robust.toml --set 'tune.combine="max"' --set 'tune.name="gtm_robust_max"' --out "$out/gtm_robust_max" --no-progress
# (e) The delay margins of the left-wingtip tunings, from their best.toml files.
build/dfmrac margin studies/tuning/gtm_margins.toml --out "$out/gtm_margins"
# (d) The certified tuning's file with its bound constraint relaxed: the unconstrained optimum, whose
# report still gives its rigorous bound.
build/dfmrac tune studies/tuning/via_certified.toml --set 'constraint[1].max=1e6' --set 'tune.name="via_uncertified"' --out "$out/via_uncertified" --no-progress
# (c) Pareto front: one tuning per TV weight; the best point's (track, TV) from each history.
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
front="$out/pareto.csv.partial"
echo "tv_weight,track,tv,gamma2,omega1,tau_s" >"$front"
for w in 0 1e-6 1e-5 1e-4 1e-3 1e-2 1e-1; do
  sed -e "s/^tv_weight = .*/tv_weight = $w/" -e 's/^plot = .*//' -e "s|\"../scenarios/|\"$(pwd)/studies/scenarios/|" \
      studies/tuning/via_dfmrac.toml >"$tmp/w.toml"
  build/dfmrac tune "$tmp/w.toml" --no-figure --out "$tmp/w$w" --no-progress >/dev/null
  # The best row of the history (columns found by name in its header).
  awk -F, -v w="$w" 'NR == 1 { for (i = 1; i <= NF; ++i) c[$i] = i; next }
                     best == "" || $c["objective"] < best { best = $c["objective"];
                       row = w "," $c["track_1"] "," $c["tv_1"] "," $c["law.dfmrac.gamma2"] "," $c["law.dfmrac.omega1"] "," $c["law.dfmrac.tau_s"] }
                     END { print row }' "$tmp/w$w/history.csv" >>"$front"
done
mv "$front" "$out/pareto.csv"
gnuplot -e "dir='$out'" studies/tuning/pareto.gp
# (f) Issue 34's head-to-head: DF-MRAC, MRAC, concurrent-learning MRAC and L1 tuned on VI.A, wing rock
# and the GTM left-wingtip case with one cost and one budget per plant, then each best point over an
# ensemble of sampled plants and its delay margin (head_to_head/head_to_head.md, head_to_head.png).
/usr/bin/python3 scripts/results/head_to_head.py
echo "tuning: results in $(pwd)/$out"
