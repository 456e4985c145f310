#!/usr/bin/env bash
# The MPI scaling benchmark (issue 12, docs/cluster.md): the 4,096-point study of
# bench/scaling_study.toml as 1 rank x 1 thread, 1 x 2 (OpenMP) and 2 x 1 (mpirun), five times
# each, interleaved (this machine's cores drift in speed by tens of percent from run to run);
# medians of the study's own elapsed time (its last progress line: from the first point to the
# last row, without process start-up), points per second and the efficiency T(1x1) / (2 T).
# Every run's CSV must be the same bytes. Then the per-point costs and the cluster model.
# Usage: scripts/bench/bench_mpi.sh [BUILD_DIR]   (about 2 minutes)
set -euo pipefail
src=$(cd "$(dirname "$0")/../.." && pwd)
build=$(realpath "${1:-$src/build}")
bin=$build/dfmrac study=$src/bench/scaling_study.toml
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
elapsed() { sed -n 's/.*(100%), \([0-9.]*\) s$/\1/p' "$1" | tail -1; }
declare -A times
for rep in 1 2 3 4 5; do
  "$bin" study "$study" --out "$work/a.csv" --threads 1 2>"$work/p" >/dev/null; times[1x1]+="$(elapsed "$work/p") "
  "$bin" study "$study" --out "$work/b.csv" --threads 2 2>"$work/p" >/dev/null; times[1x2]+="$(elapsed "$work/p") "
  mpirun --oversubscribe --allow-run-as-root -n 2 "$bin" study "$study" --out "$work/c.csv" --threads 1 \
    2>"$work/p" >/dev/null
  times[2x1]+="$(elapsed "$work/p") "
  cmp -s "$work/a.csv" "$work/b.csv" && cmp -s "$work/a.csv" "$work/c.csv" || { echo "bench_mpi: outputs differ"; exit 1; }
done
median() { tr ' ' '\n' <<<"$1" | grep . | sort -g | awk '{ v[NR] = $1 } END { print v[int((NR + 1) / 2)] }'; }
t11=$(median "${times[1x1]}")
echo "| ranks x threads | median time (s) | points/s | efficiency | the five times (s) |"
echo "|---|---|---|---|---|"
for c in 1x1 1x2 2x1; do
  t=$(median "${times[$c]}")
  awk -v c="$c" -v t="$t" -v t1="$t11" -v all="${times[$c]}" \
    'BEGIN { p = (c == "1x1") ? 1 : 2; printf "| %s | %.3f | %.0f | %.2f | %s |\n", c, t, 4096 / t, t1 / (p * t), all }'
done
echo
"$build/bench/point_costs" "$study" "$work/costs.csv"
/usr/bin/python3 "$src/scripts/bench/cluster_model.py" "$work/costs.csv"
