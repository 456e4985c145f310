"""results/gtm/loop_margins.md: the linear delay margins of the GTM loops (dfmrac loop, docs/theory.md
section 13) beside the simulated ones of results/gtm/margins.csv, for every run of
studies/gtm/margins.toml. Run by scripts/results/gtm.sh after `dfmrac margin` (needs build/dfmrac).

The frozen-weight loop depends on the run through W_hat(30 s) and D_hat(30 s): it is computed at the
scenario's step and at half of it, and a delay margin that moves by more than 1 % between the two
is printed as "not converged", not as a number.
"""
import csv
import json
import os
import subprocess
import sys
import tomllib

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
PROGRAM = os.path.join(ROOT, "build", "dfmrac")
STUDY = os.path.join(ROOT, "studies", "gtm", "margins.toml")
OUT = os.path.join(ROOT, "results", "gtm", "loop_margins.md")


def loop(scenario, sets, weights):
    args = [PROGRAM, "loop", scenario, "--json", "--weights", weights, "--points", "2"]
    for s in sets:
        args += ["--set", s]
    return json.loads(subprocess.run(args, check=True, capture_output=True, text=True).stdout)


def fmt(v):
    return "none in the range" if v is None else f"{v:.4g}"


def delay(result, channel):
    if not result["applicable"]:
        for word, what in (("unstable", "closed loop unstable"), ("diverged", "run diverged before 30 s")):
            if word in result["reason"]:
                return None, what
        return None, "not covered"
    return result["channels"][channel - 1]["delay_margin_s"], ""


def frozen_cell(scenario, sets, step, channel, cache):
    key = (scenario, tuple(sets))
    if key not in cache:
        cache[key] = (loop(scenario, sets, "adaptive"), loop(scenario, sets + [f"run.step_s={step / 2!r}"], "adaptive"))
    at_h, at_half = (delay(r, channel) for r in cache[key])
    if at_h[1] or at_half[1]:
        if at_h[1] == at_half[1]:
            return at_h[1]
        return "not converged (a stable loop at one step only)"
    a, b = at_h[0], at_half[0]
    if a is None or b is None:
        return fmt(a) if a == b else "not converged"
    if abs(a - b) > 0.01 * max(abs(a), abs(b)):
        return f"not converged ({a:.4g} at h, {b:.4g} at h/2)"
    return fmt(a)


def cap(v, bracketed, note):
    """A simulated margin as margins.md states it: the search's cap, a failure with no delay, or the value."""
    if note.startswith("no failure"):
        return f">= {v}"
    return "fails at 0" if note.startswith("fails") else v


def main():
    with open(STUDY, "rb") as f:
        study = tomllib.load(f)
    simulated = {}
    with open(os.path.join(ROOT, "results", "gtm", "margins.csv"), newline="") as f:
        for row in csv.DictReader(f):
            simulated[(row["run"], int(row["channel"]))] = row
    lines = [
        "# GTM: linear (frozen-weight) delay margins beside the simulated ones",
        "",
        "Regenerate with `bash scripts/results/gtm.sh` (this table: `/usr/bin/python3 scripts/results/gtm_loop.py`).",
        "Per run of studies/gtm/margins.toml and channel (2 aileron, 3 rudder): the simulated margins of",
        "results/gtm/margins.md (tolerance: max|e_p,q,r| <= 0.3 rad/s over 30 s; stability: the error envelope does not",
        "grow; whole steps of 1 ms up to 0.5 s, so '>= 0.5' is the search's cap), and the delay margin of the linear",
        "loop broken at that channel's command (`dfmrac loop`, docs/theory.md section 13): with the weights at zero",
        "(the nominal controller on the aircraft of that case at t = 30 s) and with W_hat and D_hat frozen at t = 30 s.",
        "The frozen column is computed at h = 1 ms and at h/2; it is printed only where the two agree to 1 %.",
        "Linear loops leave out the actuator limits (the one-sided spoilers act both ways in them).",
        "",
        "| run | channel | simulated, tolerance (s) | simulated, stability (s) | linear, weights zero (s) | linear, weights frozen at 30 s (s) |",
        "|---|---|---|---|---|---|",
    ]
    cache = {}
    base = os.path.dirname(STUDY)
    for run in study["run"]:
        scenario = os.path.join(base, run["scenario"])
        sets = list(run.get("set", []))
        zero = loop(scenario, sets, "zero")
        with open(scenario, "rb") as f:
            step = tomllib.load(f)["run"]["step_s"]
        for channel in [c for c in study["margin"]["channels"]]:
            sim = simulated[(run["name"], channel)]
            z, why = delay(zero, channel)
            lines.append(
                f"| {run['name']} | {channel} | {cap(sim['margin_s'], sim['bracketed'], sim['note'])} | "
                f"{cap(sim['stability_margin_s'], sim['stability_bracketed'], sim['stability_note'])} | "
                f"{why or fmt(z)} | {frozen_cell(scenario, sets, step, channel, cache)} |")
    tmp = OUT + ".tmp"
    with open(tmp, "w") as f:
        f.write("\n".join(lines) + "\n")
    os.replace(tmp, OUT)


if __name__ == "__main__":
    sys.exit(main())
