#!/usr/bin/env bash
# Issue 36's million-member Monte Carlo (bench/monte_carlo_1m.toml) on this machine's cores: the whole
# study on the lane kernel, timed; the first 20,000 members on the scalar kernel (DFMRAC_LANES=scalar),
# timed and scaled to a million; and the check that both give the same bytes for those members (a
# Monte Carlo point depends on its index alone, so the 20,000-member study is the big one's head).
# Usage: scripts/bench/monte_carlo_1m.sh [BUILD_DIR]   (default build; writes only to a temporary folder)
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
bin=${1:-$root/build}/dfmrac
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
sed "s|\"../studies/|\"$root/studies/|" "$root/bench/monte_carlo_1m.toml" >"$work/mc.toml"
sed 's/^count = 1000000$/count = 20000/' "$work/mc.toml" >"$work/mc20k.toml"
ms() { local t0; t0=$(date +%s%N); "$@" >/dev/null; echo $((($(date +%s%N) - t0) / 1000000)); }
lanes=$(ms "$bin" study "$work/mc.toml" --out "$work/mc.csv" --no-progress)
scalar=$(DFMRAC_LANES=scalar ms "$bin" study "$work/mc20k.toml" --out "$work/mc20k.csv" --no-progress)
head -n 20001 "$work/mc.csv" | cmp -s - "$work/mc20k.csv" && same=yes || same=NO
echo "lane kernel, $(nproc) cores: 1,000,000 members in $((lanes / 1000)).$((lanes % 1000 / 100)) s"
echo "scalar kernel, $(nproc) cores: 20,000 members in $((scalar / 1000)).$((scalar % 1000 / 10)) s, so" \
  "1,000,000 in about $((scalar * 50 / 1000)) s"
echo "the first 20,000 rows identical on both kernels: $same"
[ "$same" = yes ]
