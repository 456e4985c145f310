"""results/tuning/head_to_head/: issue 34's head-to-head, on VI.A, wing rock and the GTM damage case.

1. Each law's file of studies/tuning/head_to_head/ is tuned (build/dfmrac tune) with the plant's one
   cost, algorithm and budget; its best point is run again with the step check (simulate --step-check).
2. An ensemble: the four best points face the same sampled plants (a Latin hypercube over the true
   uncertainty, each member's cost computed at h and at h/2), so every comparison is paired,
   member by member. A verdict "A below B" needs A's cost below B's on at least 90 % of the members
   that converged for both; otherwise the two are within the spread.
3. The stability delay margin of each best point (dfmrac margin, bisection over whole steps), at h and
   at h/2: where the two differ by more than one step h (and 1 %), the margin is "not converged".

head_to_head.md, head_to_head.csv, ensemble.csv and head_to_head.png are written. Run by
scripts/results/tuning.sh. With --skip-tuning [vi_a,wing_rock,gtm], step 1's tunings of those plants
(all without a list) are not run again (their folders must exist); everything after them is.
"""
import argparse
import csv
import json
import os
import subprocess
import sys
import tempfile
import textwrap
import tomllib

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
PROGRAM = os.path.join(ROOT, "build", "dfmrac")
STUDIES = os.path.join(ROOT, "studies", "tuning", "head_to_head")
OUT = os.path.join(ROOT, "results", "tuning", "head_to_head")
LAWS = [("dfmrac", "DF-MRAC (19)"), ("mrac", "MRAC (7)"), ("cl_mrac", "concurrent-learning MRAC"),
        ("l1", "L1 adaptive control")]
WINS = 0.9  # the share of paired members a verdict needs


def uniform_about(key, nominal, rel):
    lo, hi = sorted((nominal * (1 - rel), nominal * (1 + rel)))
    return (key, lo, hi)


PLANTS = [
    {"prefix": "", "key": "vi_a", "title": "VI.A (studies/scenarios/vi_a_square.toml)", "channel": 1,
     "protocol": "BOBYQA, 120 evaluations against int e^2 dt + 1e-4 TV(u), at h = 0.2 ms",
     "sample": "the true weight's square wave: amplitude in [0.5, 1.5], period in [2.5, 7.5] s",
     "count": 64,
     "variables": [("uncertainty.signal.amplitude", 0.5, 1.5), ("uncertainty.signal.period_s", 2.5, 7.5)]},
    {"prefix": "wing_rock_", "key": "wing_rock",
     "title": "wing rock, 3 x 3 + 1 Gaussian RBF estimator (studies/scenarios/wing_rock_rbf.toml)", "channel": 1,
     "protocol": "BOBYQA, 60 evaluations against int |e|^2 dt + 1e-3 TV(u), at h = 62.5 us",
     "sample": "the truth's coefficients: w0 within 25 %, w1, w2 and w3 within 30 % of the scenario's",
     "count": 32,
     "variables": [uniform_about("parameters.w0", 0.8, 0.25), uniform_about("parameters.w1", 0.2314, 0.3),
                   uniform_about("parameters.w2", 0.6918, 0.3), uniform_about("parameters.w3", -0.6245, 0.3)]},
    {"prefix": "gtm_", "key": "gtm", "title": "GTM T2, left wingtip off at t = 2 s (studies/gtm/gtm_left_wingtip.toml)",
     "channel": 3,
     "protocol": "DIRECT-L, 200 evaluations against the roll, pitch and yaw rates' int e^2 dt + 1e-6 TV(u), at "
                 "h = 1 ms; DF-MRAC with the scenario's ALR row and input-uncertainty law, the others without an "
                 "input law; L1 on the six surfaces through the allocation",
     "sample": "the damage's severity in [0.5, 1.5] and the aileron servo's bandwidth in [20, 45] rad/s (the "
               "scenario's is 31.4)",
     "count": 32,
     "variables": [("damage.severity", 0.5, 1.5), ("actuators.channels[2].bandwidth_rad_s", 20.0, 45.0)]},
]


def run(*args):
    return subprocess.run([PROGRAM, *args], check=True, capture_output=True, text=True).stdout


def fmt(v):
    return "" if v is None else f"{v:.4g}"


def report_rows(report, first_cell):
    """The rows (dicts by header) of the first table of report.md whose header starts with first_cell."""
    header, rows = None, []
    for line in report.splitlines():
        if not line.startswith("|"):
            if header:
                break
            continue
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if header is None:
            header = cells if cells[0] == first_cell else None
        elif not set(line.strip()) <= set("|-"):
            rows.append(dict(zip(header, cells)))
    return rows


def best_row(report):
    """From report.md: the tuned variables' best values, those on a bound, and the scenario's best
    cost and tracking term (the tuner's own numbers)."""
    gains, bound = [], []
    for r in report_rows(report, "variable"):
        gains.append(f"{r['variable'][4:]} = {float(r['best']):.4g}")
        if r["best on a bound"]:
            bound.append(f"{r['variable'][4:]} ({r['best on a bound']})")
    scenarios = report_rows(report, "scenario")
    if len(scenarios) != 1:
        raise SystemExit(f"head_to_head: need one scenario row in report.md, found {len(scenarios)}")
    return "; ".join(gains), ", ".join(bound), float(scenarios[0]["cost best"]), float(scenarios[0]["track best"])


def tune_and_check(prefix, law, skip_tuning):
    out = os.path.join(OUT, prefix + law)
    if not skip_tuning:
        run("tune", os.path.join(STUDIES, prefix + law + ".toml"), "--out", out, "--no-progress", "--no-figure")
    elif not os.path.isfile(os.path.join(out, "best.toml")):
        raise SystemExit(f"head_to_head: --skip-tuning needs {out}/best.toml (run without it first)")
    with open(os.path.join(out, "report.md")) as f:
        gains, bound, cost, track = best_row(f.read())
    sim = os.path.join(out, "best_run")
    run("simulate", os.path.join(out, "best.toml"), "--step-check", "--out", sim)
    with open(os.path.join(sim, "summary.json")) as f:
        s = json.load(f)
    return {"gains": gains, "bound": bound, "cost": cost, "track": track, "metrics": s["metrics"],
            "check": s["step_check"], "h": s["step_s"]}


def ensemble(plant, law, best_toml, weights, h, tmp):
    """The law's best point over the plant's sample: per member, the tuning cost at h, or None where
    the run diverged or its cost moves by more than 1 % at h/2 (the same sample, run again)."""
    rows = {}
    for tag, step in (("h", h), ("h2", h / 2)):
        name = f"{plant['key']}_{law}_{tag}"
        outputs = ["ise", "tv_u", "max_e_tail"] + [f"ise_{i}" for i in weights["states"]]
        lines = ["[study]", f'name = "{name}"', 'kind = "simulation"', f"scenario = {json.dumps(best_toml)}",
                 f'set = ["run.step_check=false", "run.step_s={step!r}"]', f"outputs = {json.dumps(outputs)}", "",
                 "[sampling]", 'method = "latin_hypercube"', f"count = {plant['count']}", "seed = 34", ""]
        for var in plant["variables"]:
            lines += ["[[variable]]", f'name = "{var[0]}"']
            if var[1] == "discrete":
                lines += ['distribution = "discrete"', f"values = {json.dumps(var[2])}", ""]
            else:
                lines += ['distribution = "uniform"', f"low = {var[1]!r}", f"high = {var[2]!r}", ""]
        path = os.path.join(tmp, name + ".toml")
        with open(path, "w") as f:
            f.write("\n".join(lines))
        out = os.path.join(tmp, name + ".csv")
        run("study", path, "--out", out, "--no-progress", "--no-figure")
        with open(out) as f:
            rows[tag] = list(csv.DictReader(f))
    members = []
    for a, b in zip(rows["h"], rows["h2"]):
        ca, cb = member_cost(a, weights), member_cost(b, weights)
        converged = ca is not None and cb is not None and abs(cb - ca) <= 0.01 * max(abs(ca), abs(cb))
        if converged:
            verdict = "converged"
        elif ca is None and cb is None:
            verdict = "diverged"  # at h and at h/2
        else:  # the two runs ended differently, or their costs differ: not a result at h
            verdict = "not converged at h/2" + (" (diverged at h)" if ca is None else
                                                " (diverged at h/2)" if cb is None else "")
        members.append(dict(a, cost=ca if converged else None, cost_h2=cb, verdict=verdict))
    return members


def member_track(row, weights):
    """A member's tracking term (int e^2 dt over the cost's states), or None."""
    cells = [row[f"ise_{i}"] for i in weights["states"]] if weights["states"] else [row["ise"]]
    return None if "" in cells else sum(float(c) for c in cells)


def member_cost(row, weights):
    """A run's tuning cost, or None where it did not complete."""
    track = member_track(row, weights)
    if row["status"] != "completed" or track is None or row["tv_u"] == "":
        return None
    return weights["track_weight"] * track + weights["tv_weight"] * float(row["tv_u"])


def margins(best_toml, h, channel, tmp, tag):
    """The stability delay margin of one input channel at h and at h/2 (dfmrac margin)."""
    lines = ["[margin]", f'name = "{tag}"', "max_delay_s = 0.5", "tolerance = 1e3", f"channels = [{channel}]", ""]
    for run_name, step in (("h", h), ("h2", h / 2)):
        lines += ["[[run]]", f'name = "{run_name}"', f"scenario = {json.dumps(best_toml)}",
                  f'set = ["run.step_check=false", "run.step_s={step!r}"]', ""]
    path = os.path.join(tmp, tag + "_margin.toml")
    with open(path, "w") as f:
        f.write("\n".join(lines))
    out = os.path.join(tmp, tag + "_margin")
    run("margin", path, "--out", out)
    with open(os.path.join(out, "margins.csv")) as f:
        rows = {r["run"]: r for r in csv.DictReader(f)}
    at = {k: float(rows[k]["stability_margin_s"]) if rows[k]["stability_bracketed"] == "true" else None
          for k in ("h", "h2")}
    converged = (at["h"] is not None and at["h2"] is not None
                 and abs(at["h2"] - at["h"]) <= max(h, 0.01 * at["h"]) + 1e-12)
    notes = {k: rows[k]["stability_note"] for k in ("h", "h2")}
    return at["h"], at["h2"], converged, notes


def quantile(values, q):
    v = sorted(values)
    pos = q * (len(v) - 1)
    i = int(pos)
    return v[i] if i + 1 >= len(v) else v[i] + (pos - i) * (v[i + 1] - v[i])


def verdicts(costs):
    """Paired verdicts between the laws: 'A below B on k of n members' where k / n >= WINS."""
    out = []
    names = [law for law, _ in LAWS]
    for i, a in enumerate(names):
        for b in names[i + 1:]:
            pairs = [(x, y) for x, y in zip(costs[a], costs[b]) if x is not None and y is not None]
            if not pairs:
                out.append((a, b, None, 0, 0))
                continue
            wins = sum(x < y for x, y in pairs)
            lead = a if wins >= len(pairs) - wins else b
            k = wins if lead == a else len(pairs) - wins
            out.append((lead, b if lead == a else a, k / len(pairs) >= WINS, k, len(pairs)))
    return out


def figure(plants, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    colours = {"dfmrac": "tab:blue", "mrac": "tab:orange", "cl_mrac": "tab:green", "l1": "tab:red"}
    fig, axes = plt.subplots(len(plants), 2, figsize=(11, 4.2 * len(plants)), squeeze=False)
    for row, p in zip(axes, plants):
        for law, name in LAWS:
            best, ens, mg = p["best"][law], p["ensemble"][law], p["margin"][law]
            members = [(float(r["tv_u"]), member_track(r, p["weights"])) for r in ens if r["cost"] is not None]
            c = colours[law]
            if members:
                row[0].scatter(*zip(*members), s=8, alpha=0.35, color=c)
            row[0].scatter([best["metrics"]["tv_u"]], [best["track"]], s=70, color=c, edgecolor="k", label=name)
            costs = [x for x in p["costs"][law] if x is not None]
            if mg[1] is not None and mg[2] and costs:
                lo, mid, hi = quantile(costs, 0.05), quantile(costs, 0.5), quantile(costs, 0.95)
                row[1].errorbar([mg[1]], [mid], yerr=[[mid - lo], [hi - mid]], fmt="o", color=c, capsize=4,
                                markeredgecolor="k", label=name)
        row[0].set_xlabel("TV(u)")
        row[0].set_ylabel("tracking term, int e^2 dt over the cost's states")
        row[0].set_yscale("log")
        row[0].set_title(f"{p['short']}: tracking against control activity\n(large: tuned plant; small: ensemble)",
                         fontsize=10)
        row[0].legend(fontsize=8)
        row[1].set_xlabel(f"stability delay margin of channel {p['channel']} (s), at h/2")
        row[1].set_ylabel("tuning cost (median, 5-95 % of the ensemble)")
        row[1].set_yscale("log")
        missing = [name for law, name in LAWS if not p["margin"][law][2]]
        row[1].set_title(f"{p['short']}: cost against delay margin" +
                         ("\n" + textwrap.fill(f"(no converged margin: {', '.join(missing)})", 60) if missing else ""),
                         fontsize=10)
        row[1].legend(fontsize=8)
    fig.tight_layout()
    tmp = path + ".tmp.png"
    fig.savefig(tmp, dpi=110)
    os.replace(tmp, path)


def plant_section(p):
    md = ["", f"## {p['title']}", "", f"{p['protocol']}.", "",
          "| law | tuned gains (best) | on a bound | cost | tracking term | TV(u) | max e tail | rms e | step check at h/2 |",
          "|---|---|---|---|---|---|---|---|---|"]
    for law, name in LAWS:
        b = p["best"][law]
        m, c = b["metrics"], b["check"]
        check = f"{'converged' if c['converged'] else 'NOT converged'} ({100 * c['max_relative_change']:.2g} %)"
        md.append(f"| {name} | {b['gains']} | {b['bound']} | {fmt(b['cost'])} | {fmt(b['track'])} | "
                  f"{fmt(m['tv_u'])} | {fmt(m['max_e_tail'])} | {fmt(m['rms_e'])} | {check} |")
    md += ["", f"Ensemble: {p['count']} plants (Latin hypercube, seed 34) over {p['sample']}; the same plants "
           "for every law, each run at h and again at h/2: a member that diverges at both, or whose cost moves by "
           "more than 1 % at h/2 or that diverges at only one of them (moved at h/2), is left out (ensemble.csv "
           "gives every member).",
           f"Delay margin: the largest added delay on channel {p['channel']} at which the run completes and its error envelope "
           "does not grow (bisection over whole steps up to 0.5 s), at h and h/2.", "",
           "| law | members converged | diverged | moved at h/2 | cost: median | 5 % | 95 % | delay margin at h (s) | "
           "at h/2 (s) | margin |",
           "|---|---|---|---|---|---|---|---|---|---|"]
    for law, name in LAWS:
        costs = [x for x in p["costs"][law] if x is not None]
        mh, mh2, conv, notes = p["margin"][law]
        q = [quantile(costs, t) for t in (0.5, 0.05, 0.95)] if costs else [None] * 3
        cells = [fmt(v) if v is not None else f"none ({notes[k]})" for v, k in ((mh, "h"), (mh2, "h2"))]
        verdict = "converged" if conv else ("not converged" if mh is not None and mh2 is not None else "no margin")
        count = {v: sum(r["verdict"].startswith(v) for r in p["ensemble"][law]) for v in ("diverged", "not converged")}
        md.append(f"| {name} | {len(costs)} of {p['count']} | {count['diverged']} | {count['not converged']} | "
                  f"{fmt(q[0])} | {fmt(q[1])} | {fmt(q[2])} | {cells[0]} | {cells[1]} | {verdict} |")
    md += ["", "Paired verdicts (cost, member by member, over the members converged for both):", ""]
    names = dict(LAWS)
    for lead, other, decided, k, n in verdicts(p["costs"]):
        if decided is None:
            md.append(f"- {names[lead]} and {names[other]}: no member converged for both.")
        elif decided:
            md.append(f"- {names[lead]} below {names[other]} on {k} of {n} members.")
        else:
            md.append(f"- {names[lead]} and {names[other]}: within the spread ({names[lead]} lower on {k} of {n}).")
    return md


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--skip-tuning", nargs="?", const=",".join(p["key"] for p in PLANTS), default="",
                    help="reuse the tunings' folders of these plants (comma-separated keys; all without a list)")
    args = ap.parse_args()
    os.makedirs(OUT, exist_ok=True)
    md = ["# Head-to-head: four laws, one cost and one budget per plant",
          "",
          "Regenerate with `bash scripts/results/tuning.sh` (this table and head_to_head.png: "
          "`/usr/bin/python3 scripts/results/head_to_head.py`).",
          "Each law is tuned by the plant's one algorithm from the start its file declares, every evaluation",
          "step-checked at h/2 (a point that moves by more than 1 % is infeasible); studies/tuning/head_to_head/ holds",
          "the files. The best point is then run again with the step check. cost and tracking term are the tuner's;",
          "max e tail is max |e| over the tail window; TV(u) the total variation of u."]
    csv_rows = ["plant,law,cost,track,tv_u,max_e_tail,rms_e,step_max_change,step_converged,ensemble_members,"
                "ensemble_cost_median,ensemble_cost_p05,ensemble_cost_p95,delay_margin_h_s,delay_margin_h2_s,"
                "delay_margin_converged"]
    ens_rows = ["plant,law,member,verdict,track,tv_u,max_e_tail,cost,cost_at_h2"]
    plants = []
    with tempfile.TemporaryDirectory(prefix="dfmrac_h2h_") as tmp:
        for plant in PLANTS:
            p = dict(plant, best={}, ensemble={}, costs={}, margin={}, short=plant["title"].split(" (")[0].split(",")[0])
            with open(os.path.join(STUDIES, plant["prefix"] + "dfmrac.toml"), "rb") as f:
                cost = tomllib.load(f)["cost"]
            p["weights"] = {"track_weight": cost.get("track_weight", 1.0), "tv_weight": cost.get("tv_weight", 0.0),
                            "states": cost.get("states", [])}
            for law, _ in LAWS:
                best = tune_and_check(plant["prefix"], law, plant["key"] in args.skip_tuning.split(","))
                best_toml = os.path.join(OUT, plant["prefix"] + law, "best.toml")
                p["best"][law] = best
                p["ensemble"][law] = ensemble(plant, law, best_toml, p["weights"], best["h"], tmp)
                p["costs"][law] = [r["cost"] for r in p["ensemble"][law]]
                p["margin"][law] = margins(best_toml, best["h"], plant["channel"], tmp, f"{plant['key']}_{law}")
            plants.append(p)
            md += plant_section(p)
            for law, _ in LAWS:
                b, m, c = p["best"][law], p["best"][law]["metrics"], p["best"][law]["check"]
                costs = [x for x in p["costs"][law] if x is not None]
                q = [quantile(costs, t) for t in (0.5, 0.05, 0.95)] if costs else [None] * 3
                mh, mh2, conv, _ = p["margin"][law]
                csv_rows.append(",".join([plant["key"], law, fmt(b["cost"]), fmt(b["track"]), fmt(m["tv_u"]),
                                          fmt(m["max_e_tail"]), fmt(m["rms_e"]), repr(c["max_relative_change"]),
                                          str(c["converged"]).lower(), str(len(costs)), *map(fmt, q), fmt(mh),
                                          fmt(mh2), str(conv).lower()]))
                for i, r in enumerate(p["ensemble"][law]):
                    done = r["status"] == "completed"  # a run that never reached T has no whole-run metrics
                    ens_rows.append(",".join([plant["key"], law, str(i + 1), r["verdict"],
                                              fmt(member_track(r, p["weights"])), r["tv_u"] if done else "",
                                              r["max_e_tail"] if done else "", fmt(member_cost(r, p["weights"])),
                                              fmt(r["cost_h2"])]))
    for name, lines in (("head_to_head.md", md), ("head_to_head.csv", csv_rows), ("ensemble.csv", ens_rows)):
        tmp = os.path.join(OUT, name + ".tmp")
        with open(tmp, "w") as f:
            f.write("\n".join(lines) + "\n")
        os.replace(tmp, os.path.join(OUT, name))
    figure(plants, os.path.join(OUT, "head_to_head.png"))


if __name__ == "__main__":
    sys.exit(main())
