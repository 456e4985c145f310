#!/usr/bin/env bash
# Benchmarks the damage-case tuning (issue 5) and prints the figures results/README.md quotes:
#  1. evaluations per second and the speedup of 2 threads over 1, for the robust GTM tuning
#     (studies/tuning/gtm_robust.toml: one start, the two cores inside each evaluation over its four
#     scenarios) and for the same problem with two starts run at once (bench/tune_robust_starts.toml);
#     the histories of 1 and 2 threads must be identical;
#  2. evaluations needed to come within 1 % of the best cost that long runs find on the left-wingtip
#     problem, for global (DIRECT-L, CRS2) and local (BOBYQA) searches, and for a short DIRECT-L
#     search followed by the Levenberg-Marquardt refinement.
# Needs a Release build (scripts/dev/build.sh). Takes about 8 minutes on 2 cores.
set -euo pipefail
cd "$(dirname "$0")/../.."
bin=build/dfmrac
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
now() { date +%s.%N; }

echo "== threads: evaluations/s and speedup (4 rounds of a 1-thread and a 2-thread run, alternating;"
echo "   medians; the machine's speed drifts by 10-20 % between minutes, so each round's ratio counts)"
for f in studies/tuning/gtm_robust.toml bench/tune_robust_starts.toml; do
  copy="$(dirname "$f")/.bench_$$.toml"
  sed -e '/^plot = /d' "$f" >"$copy"
  t1=(); t2=(); ratios=()
  for round in 1 2 3 4; do
    for t in 1 2; do
      t0=$(now)
      "$bin" tune "$copy" --out "$tmp/t$t" --threads "$t" --no-progress >/dev/null
      el=$(awk -v a="$t0" -v b="$(now)" 'BEGIN { printf "%.3f", b - a }')
      if [ "$t" = 1 ]; then t1+=("$el"); else t2+=("$el"); fi
    done
    ratios+=("$(awk -v a="${t1[-1]}" -v b="${t2[-1]}" 'BEGIN { printf "%.3f", a / b }')")
  done
  rm -f "$copy"
  cmp -s "$tmp/t1/history.csv" "$tmp/t2/history.csv" || { echo "bench_tune: 1 and 2 threads gave different histories for $f"; exit 1; }
  med() { printf '%s\n' "$@" | sort -g | awk '{ v[NR] = $1 } END { print (v[int((NR + 1) / 2)] + v[int(NR / 2) + 1]) / 2 }'; }
  evals=$(($(wc -l <"$tmp/t1/history.csv") - 1))
  awk -v f="$f" -v n="$evals" -v a="$(med "${t1[@]}")" -v b="$(med "${t2[@]}")" -v r="$(med "${ratios[@]}")" \
      -v all="${ratios[*]}" 'BEGIN {
    printf "%s: %d evaluations; 1 thread %.2f s (%.1f/s), 2 threads %.2f s (%.1f/s): speedup %.2fx (rounds: %s; histories identical)\n",
           f, n, a, n / a, b, n / b, r, all }'
done

echo "== evaluations to within 1 % of the best cost of long runs (left wingtip)"
base=studies/tuning/gtm_left_wingtip.toml
variant() {  # name algorithm evaluations [refine]
  sed -e "s/^algorithm = .*/algorithm = \"$2\"/" -e "s/^evaluations = .*/evaluations = $3/" -e '/^plot = /d' -e '/^\[refine\]/,$d' "$base" \
    >"studies/tuning/.bench_$1_$$.toml"
  [ "${4:-}" = refine ] && printf '\n[refine]\niterations = 10\n' >>"studies/tuning/.bench_$1_$$.toml"
  "$bin" tune "studies/tuning/.bench_$1_$$.toml" --out "$tmp/$1" --threads 2 --no-progress >/dev/null
  rm -f "studies/tuning/.bench_$1_$$.toml"
}
variant direct GN_DIRECT_L 300
variant crs GN_CRS2_LM 300
variant bobyqa LN_BOBYQA 300
variant direct_lm GN_DIRECT_L 40 refine
best=$(for r in direct crs bobyqa direct_lm; do
  awk -F, 'NR == 1 { for (i = 1; i <= NF; ++i) c[$i] = i; next } { print $c["cost"] }' "$tmp/$r/history.csv"
done | sort -g | awk 'NR == 1')
for r in direct crs bobyqa direct_lm; do
  awk -F, -v best="$best" -v r="$r" 'NR == 1 { for (i = 1; i <= NF; ++i) c[$i] = i; next }
    !hit && $c["cost"] <= 1.01 * best { hit = $c["evaluation"] }
    END { printf "%s: %s evaluations of %d to within 1 %% of %.6g\n", r, hit ? hit : "not", NR - 1, best }' "$tmp/$r/history.csv"
done
