"""DF-MRAC on Section VI.A over gamma2 and tau, compared in one figure (matplotlib).

    PYTHONPATH=build/python /usr/bin/python3 examples/compare_gains.py OUT_DIR

Writes OUT_DIR/compare_gains.png and prints each run's tail error beside its rigorous bound
(docs/theory.md section 3). Every run here is inside Theorem 1, so the script checks the bound."""
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

import dfmrac

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SCENARIO = os.path.join(ROOT, "studies", "scenarios", "vi_a_square.toml")


def main(out_dir):
    os.makedirs(out_dir, exist_ok=True)
    runs = {}
    for gamma2 in (50.0, 200.0, 1000.0):
        for tau in (0.002, 0.01, 0.05):
            runs[gamma2, tau] = dfmrac.simulate(SCENARIO, set={"law.dfmrac.gamma2": gamma2, "law.dfmrac.tau_s": tau})

    print(f"{'gamma2':>8} {'tau (s)':>8} {'max|e|, t>=10 s':>16} {'rigorous bound':>15}")
    for (gamma2, tau), r in runs.items():
        tail, bound = r["metrics"]["max_e_tail"], r["bounds"]["rigorous_e_bound"]
        print(f"{gamma2:8g} {tau:8g} {tail:16.5f} {bound:15.5f}")
        assert r["status"] == "completed" and tail <= bound, (gamma2, tau)

    fig, axes = plt.subplots(1, 2, figsize=(11, 4), sharey=True)
    for gamma2 in (50.0, 200.0, 1000.0):
        r = runs[gamma2, 0.01]
        axes[0].plot(r["t"], r["e"][:, 0], label=f"gamma2 = {gamma2:g}")
    for tau in (0.002, 0.01, 0.05):
        r = runs[200.0, tau]
        axes[1].plot(r["t"], r["e"][:, 0], label=f"tau = {tau:g} s")
    axes[0].set_title("tau = 0.01 s")
    axes[1].set_title("gamma2 = 200")
    for ax in axes:
        ax.set_xlabel("t (s)")
        ax.grid(True)
        ax.legend()
    axes[0].set_ylabel("e = x - x_m")
    fig.suptitle("VI.A, square-wave weight: tracking error of DF-MRAC")
    fig.tight_layout()
    fig.savefig(os.path.join(out_dir, "compare_gains.png"), dpi=100)


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "out/examples")
