"""results/tuning/head_to_head/: issue 34's head-to-head, on VI.A and on wing rock. Each law's file
of studies/tuning/head_to_head/ is tuned (build/dfmrac tune) with the plant's one cost, algorithm
and budget, then its best point is run again with the step check (build/dfmrac simulate
--step-check), and head_to_head.md and head_to_head.csv tabulate what each law reaches. Run by
scripts/results/tuning.sh.
"""
import json
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
PROGRAM = os.path.join(ROOT, "build", "dfmrac")
STUDIES = os.path.join(ROOT, "studies", "tuning", "head_to_head")
OUT = os.path.join(ROOT, "results", "tuning", "head_to_head")
LAWS = [("dfmrac", "DF-MRAC (19)"), ("mrac", "MRAC (7)"), ("cl_mrac", "concurrent-learning MRAC"),
        ("l1", "L1 adaptive control")]


def run(*args):
    return subprocess.run([PROGRAM, *args], check=True, capture_output=True, text=True).stdout


def best_row(report):
    """From report.md: the tuned variables' best values, those on a bound, and the scenario's best
    cost and tracking term (the tuner's own numbers)."""
    gains, bound, cost, track = [], [], None, None
    for line in report.splitlines():
        cells = [c.strip() for c in line.strip("|").split("|")]
        if len(cells) == 5 and cells[0].startswith("law."):
            gains.append(f"{cells[0][4:]} = {float(cells[2]):.4g}")
            if cells[4]:
                bound.append(f"{cells[0][4:]} ({cells[4]})")
        if len(cells) == 12 and cells[0].endswith("run.step_check=true"):  # the scenario's row
            cost, track = float(cells[3]), float(cells[5])
    return "; ".join(gains), ", ".join(bound), cost, track


PLANTS = [
    ("", "VI.A (studies/scenarios/vi_a_square.toml)", "120 evaluations against int e^2 dt + 1e-4 TV(u), at h = 0.2 ms"),
    ("wing_rock_", "wing rock, 3 x 3 + 1 Gaussian RBF estimator (studies/scenarios/wing_rock_rbf.toml)",
     "60 evaluations against int |e|^2 dt + 1e-3 TV(u), at h = 62.5 us"),
]


def fmt(v):
    return "" if v is None else f"{v:.4g}"


def main():
    os.makedirs(OUT, exist_ok=True)
    md = ["# Head-to-head: four laws, one cost and one budget per plant",
          "",
          "Regenerate with `bash scripts/results/tuning.sh` (this table: `/usr/bin/python3 scripts/results/head_to_head.py`).",
          "Each law is tuned by BOBYQA from the start its file declares, every evaluation step-checked at h/2 (a point",
          "that moves by more than 1 % is infeasible); studies/tuning/head_to_head/ holds the files. The best point is",
          "then run again with the step check. max e tail is max |e| over the tail window; TV(u) the total variation of u."]
    csv = ["plant,law,cost,track,tv_u,max_e_tail,rms_e,step_max_change,step_converged"]
    for prefix, plant, protocol in PLANTS:
        md += ["", f"## {plant}", "", f"BOBYQA, {protocol}.", "",
               "| law | tuned gains (best) | on a bound | cost | tracking term | TV(u) | max e tail | rms e | step check at h/2 |",
               "|---|---|---|---|---|---|---|---|---|"]
        for law, name in LAWS:
            out = os.path.join(OUT, prefix + law)
            run("tune", os.path.join(STUDIES, prefix + law + ".toml"), "--out", out, "--no-progress", "--no-figure")
            with open(os.path.join(out, "report.md")) as f:
                gains, bound, cost, track = best_row(f.read())
            sim = os.path.join(out, "best_run")
            run("simulate", os.path.join(out, "best.toml"), "--step-check", "--out", sim)
            with open(os.path.join(sim, "summary.json")) as f:
                s = json.load(f)
            m, c = s["metrics"], s["step_check"]
            check = f"{'converged' if c['converged'] else 'NOT converged'} ({100 * c['max_relative_change']:.2g} %)"
            md.append(f"| {name} | {gains} | {bound} | {fmt(cost)} | {fmt(track)} | {fmt(m['tv_u'])} | "
                      f"{fmt(m['max_e_tail'])} | {fmt(m['rms_e'])} | {check} |")
            csv.append(f"{prefix.rstrip('_') or 'vi_a'},{law},{fmt(cost)},{fmt(track)},{fmt(m['tv_u'])},"
                       f"{fmt(m['max_e_tail'])},{fmt(m['rms_e'])},{c['max_relative_change']},"
                       f"{str(c['converged']).lower()}")
    for name, lines in (("head_to_head.md", md), ("head_to_head.csv", csv)):
        tmp = os.path.join(OUT, name + ".tmp")
        with open(tmp, "w") as f:
            f.write("\n".join(lines) + "\n")
        os.replace(tmp, os.path.join(OUT, name))


if __name__ == "__main__":
    sys.exit(main())
