#!/usr/bin/env bash
# Runs the kernel benchmarks (issue 15) and prints the tables docs/testing.md quotes:
#  1. VI.A DF-MRAC (20,000 RK4 steps): the fixed-size kernels (lean and full rows) and the
#     dynamic-size one against the hand loop;
#  2. the step cost against tau/h (1 to 1e4) and its spread;
#  3. the step cost against the number of states (1 to 32), fixed and dynamic, per Table 1 row.
# Medians of 5 repetitions, run in random order (the machine's speed drifts by 10-20 % between
# minutes: interleaved, the drift falls on every benchmark alike instead of on the ones measured
# last). Needs a Release build with the benchmarks (scripts/dev/build.sh). Takes about 8 minutes (one
# core used).
set -euo pipefail
cd "$(dirname "$0")/../.."
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
reps=(--benchmark_repetitions=5 --benchmark_enable_random_interleaving=true --benchmark_report_aggregates_only=true
      --benchmark_format=json)
build/bench/bench_kernel --benchmark_filter='Via|StepCostVsDelay' "${reps[@]}" > "$tmp/kernel.json"
build/bench/bench_step_cost "${reps[@]}" > "$tmp/cost.json"
/usr/bin/python3 - "$tmp/kernel.json" "$tmp/cost.json" <<'PY'
import json, sys

def medians(path):
    out = {}
    for b in json.load(open(path))["benchmarks"]:
        if b.get("aggregate_name") == "median":
            scale = {"ms": 1e-3, "us": 1e-6, "ns": 1e-9}[b["time_unit"]]
            out[b["run_name"]] = b["real_time"] * scale
    return out

k = medians(sys.argv[1])
fixed, dyn, hand = k["BM_ViaKernelFixed"], k["BM_ViaKernelDynamic"], k["BM_ViaHandLoop"]
print("| VI.A DF-MRAC, 20,000 steps | time | per step | / hand loop |")
print("|---|---|---|---|")
for name, t in (("hand-written loop", hand), ("fixed-size kernel (the lean row simulate() uses)", fixed),
                ("fixed-size kernel, every part compiled in", k["BM_ViaKernelFixedAllParts"]),
                ("dynamic-size kernel", dyn),
                ("simulate() with recording and metrics", k["BM_ViaSimulateWithRecording"])):
    print("| %s | %.2f ms | %.0f ns | %.2fx |" % (name, t * 1e3, t / 20000 * 1e9, t / hand))
delay = [(int(n.split("/")[1]), t) for n, t in k.items() if n.startswith("BM_StepCostVsDelay/")]
delay.sort()
lo, hi = min(t for _, t in delay), max(t for _, t in delay)
print()
print("Step cost against tau/h (fixed-size kernel, VI.A): " +
      ", ".join("%d: %.2f ms" % (n, t * 1e3) for n, t in delay) + "; spread %.1f %%." % (100 * (hi / lo - 1)))
c = medians(sys.argv[2])
rows = ["original", "sigma", "e", "alr", "optimal", "q", "k"]
ns = sorted({int(n.split("/")[2][2:]) for n in c})
print()
print("Step cost in ns, fixed / dynamic (ratio), n states, m = min(n, 2), s = n + 1:")
print()
print("| row | " + " | ".join("n = %d" % n for n in ns) + " |")
print("|---|" + "---|" * len(ns))
worst = 0.0
for r in rows:
    cells = []
    for n in ns:
        f = c["BM_StepCostVsStates/%s/n=%d/fixed" % (r, n)] / 2000 * 1e9
        d = c["BM_StepCostVsStates/%s/n=%d/dynamic" % (r, n)] / 2000 * 1e9
        if n in (2, 4, 8, 12):
            worst = max(worst, d / f)
        cells.append("%.0f / %.0f (%.1fx)" % (f, d, d / f))
    print("| %s | %s |" % (r, " | ".join(cells)))
print()
print("Worst dynamic / fixed ratio for n = 2, 4, 8, 12: %.2fx." % worst)
PY
