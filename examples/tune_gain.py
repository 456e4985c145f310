"""Tune DF-MRAC's gamma2 and Omega1 on VI.A against the simulated tracking cost (NLopt BOBYQA).

    PYTHONPATH=build/python /usr/bin/python3 examples/tune_gain.py OUT_DIR

Writes a tuning file, runs it into OUT_DIR/tune (best.toml, history.csv, report.md), plots the
cost of each evaluation to OUT_DIR/tune_gain.png, and simulates the best file it wrote."""
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

import dfmrac

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SCENARIO = os.path.join(ROOT, "studies", "scenarios", "vi_a_square.toml")

TUNING = f"""[tune]
algorithm = "LN_BOBYQA"
evaluations = 40

[[variable]]
key = "law.dfmrac.gamma2"
lower = 5.0
upper = 5000.0
scale = "log"
start = 20.0

[[variable]]
key = "law.dfmrac.omega1"
lower = 0.0
upper = 0.9
start = 0.5

[[scenario]]
file = "{SCENARIO}"
"""


def main(out_dir):
    os.makedirs(out_dir, exist_ok=True)
    spec = os.path.join(out_dir, "tune_gain.toml")
    with open(spec, "w") as fh:
        fh.write(TUNING)
    t = dfmrac.tune(spec, os.path.join(out_dir, "tune"))
    print(f"{t['evaluations']} evaluations, stopped on {t['stop_reason']}: cost {t['start_cost']:.6g} -> {t['best_cost']:.6g}")
    print("best:", t["best"])
    assert t["best_cost"] < t["start_cost"]
    # The best file is a scenario: its run costs what the search recorded for the best point.
    best = dfmrac.simulate(t["best_toml"])
    assert best["status"] == "completed"

    h = t["history"]
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.semilogy(h["evaluation"], h["cost"], "o", ms=3, label="evaluation")
    ax.semilogy(h["evaluation"], h["cost"].cummin(), label="best so far")
    ax.set_xlabel("evaluation")
    ax.set_ylabel("cost")
    ax.grid(True)
    ax.legend()
    ax.set_title("Tuning gamma2 and Omega1 on VI.A (BOBYQA)")
    fig.tight_layout()
    fig.savefig(os.path.join(out_dir, "tune_gain.png"), dpi=100)


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "out/examples")
