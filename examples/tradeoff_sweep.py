"""The Theorem 1 bounds Psi1, Psi2, Psi3 against alpha (a bounds study from Python).

    PYTHONPATH=build/python /usr/bin/python3 examples/tradeoff_sweep.py OUT_DIR

Runs studies/tradeoff/psi_vs_alpha.toml into OUT_DIR, plots OUT_DIR/tradeoff_sweep.png and checks
a closed form of docs/theory.md section 2: Psi2 is smallest at alpha = 1/sqrt(gamma1)."""
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

import dfmrac

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
STUDY = os.path.join(ROOT, "studies", "tradeoff", "psi_vs_alpha.toml")


def main(out_dir):
    os.makedirs(out_dir, exist_ok=True)
    rows = dfmrac.study(STUDY, os.path.join(out_dir, "psi_vs_alpha.csv"))["rows"]
    rows = rows[(rows["status"] == "ok") & (rows["gamma2"] == 200.0)]
    fig, axes = plt.subplots(1, 3, figsize=(13, 4))
    for gamma1, group in rows.groupby("gamma1"):
        for ax, psi in zip(axes, ("psi1", "psi2", "psi3")):
            ax.semilogy(group["alpha"], group[psi], label=f"gamma1 = {gamma1:g}")
        best = group.loc[group["psi2"].idxmin(), "alpha"]
        step = group["alpha"].diff().abs().max()
        print(f"gamma1 = {gamma1:g}: argmin Psi2 = {best:.5f}, 1/sqrt(gamma1) = {1 / math.sqrt(gamma1):.5f}")
        assert abs(best - 1 / math.sqrt(gamma1)) <= step, gamma1
    for ax, psi in zip(axes, ("Psi1", "Psi2", "Psi3")):
        ax.set_xlabel("alpha")
        ax.set_title(psi)
        ax.grid(True)
        ax.legend()
    fig.suptitle("Theorem 1 bounds over alpha in (1, 1/gamma1), VI.A design, gamma2 = 200")
    fig.tight_layout()
    fig.savefig(os.path.join(out_dir, "tradeoff_sweep.png"), dpi=100)


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "out/examples")
