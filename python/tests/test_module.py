"""Tests of the Python module (ctest `python_module`; run by hand with
PYTHONPATH=build/python DFMRAC_PROGRAM=build/dfmrac /usr/bin/python3 -m pytest -q python/tests).

Each test compares the module with something it could get wrong: the program's own summary.json,
the other ways of passing the same scenario, VI.A's closed-form design, the paper's identities."""
import json
import math
import os
import subprocess
import tomllib

import numpy as np
import pytest

import dfmrac

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
PROGRAM = os.environ.get("DFMRAC_PROGRAM", os.path.join(ROOT, "build", "dfmrac"))
VIA = os.path.join(ROOT, "studies", "scenarios", "vi_a_square.toml")
VIC = os.path.join(ROOT, "studies", "scenarios", "vi_c.toml")


def program_summary(tmp_path, scenario, *sets):
    out = tmp_path / "run"
    cmd = [PROGRAM, "simulate", scenario, "--out", str(out)]
    for s in sets:
        cmd += ["--set", s]
    subprocess.run(cmd, check=True, capture_output=True)
    with open(out / "summary.json") as fh:
        return json.load(fh)


def test_metrics_and_bounds_equal_the_programs_summary(tmp_path):
    sets = ["law.dfmrac.gamma2=150.5", "run.duration_s=8"]
    want = program_summary(tmp_path, VIA, *sets)
    got = dfmrac.simulate(VIA, set={"law.dfmrac.gamma2": 150.5, "run.duration_s": 8})
    assert got["status"] == "completed"
    assert got["metrics"] == want["metrics"]
    assert got["bounds"] == want["bounds"]
    assert got["metrics"]["max_e"] > 1e-3  # the run is not trivial


def test_path_text_dict_and_set_forms_give_the_same_run():
    by_path = dfmrac.simulate(VIA, set=["law.dfmrac.omega1=0.7"])
    with open(VIA) as fh:
        by_text = dfmrac.simulate(fh.read(), set={"law.dfmrac.omega1": 0.7})
    with open(VIA, "rb") as fh:
        table = tomllib.load(fh)
    table["law"]["dfmrac"]["omega1"] = 0.7
    by_dict = dfmrac.simulate(table)
    for other in (by_text, by_dict):
        for key in ("t", "x", "xm", "u", "w_hat"):
            assert np.array_equal(by_path[key], other[key]), key
    # The override is applied: Omega1 = 0.5 (the file's) gives another run.
    assert not np.array_equal(by_path["w_hat"], dfmrac.simulate(VIA)["w_hat"])


def test_arrays_and_the_design_of_via():
    r = dfmrac.simulate(VIA)
    n_samples = 2001  # 20 s recorded every 0.01 s, both ends
    assert r["t"].shape == (n_samples,) and r["x"].shape == (n_samples, 1)
    assert r["t"][0] == 0.0 and r["t"][-1] == pytest.approx(20.0)
    assert np.array_equal(r["e"], r["x"] - r["xm"])
    assert "d_hat" not in r and "act" not in r
    d = r["design"]
    # Am = -2, Bm = 2, Q = 2 for xdot = -x + u: K1 = -1, K2 = 2, P = Q / (2 * 2) = 0.5.
    assert d["K1"][0, 0] == pytest.approx(-1.0, abs=1e-12)
    assert d["K2"][0, 0] == pytest.approx(2.0, abs=1e-12)
    assert d["P"][0, 0] == pytest.approx(0.5, abs=1e-12)
    assert d["closed_loop_poles"][0] == pytest.approx(-2.0)
    assert abs(r["metrics"]["max_e"] - np.abs(r["e"]).max()) < 1e-3  # samples vs every step


def test_input_law_returns_d_hat():
    r = dfmrac.simulate(VIC)
    assert r["d_hat"].shape == (r["t"].size, 1)
    assert np.abs(r["d_hat"]).max() > 1e-3


def test_a_window_never_reached_is_none_not_zero():
    r = dfmrac.simulate(VIA, set={"run.divergence_limit": 0.5})
    assert r["status"] == "diverged" and r["message"]
    assert r["t"][-1] < 10.0
    assert r["metrics"]["max_e_last_half"] is None
    assert r["metrics"]["max_e"] > 0.0


def test_bounds_where_theorem_1_covers_the_run_and_not_elsewhere():
    b = dfmrac.bounds(VIA)
    assert b["applicable"] and b["theorem"].startswith("Theorem 1")
    # VI.A: w* = 1, delta* = 1.5 (docs/theory.md, section 6).
    assert b["w_star"] == 1.0 and b["delta_star"] == pytest.approx(1.5)
    assert b["rigorous_e_bound"] == dfmrac.simulate(VIA)["bounds"]["rigorous_e_bound"]
    nb = dfmrac.bounds(VIA, set={"law.dfmrac.modification": "alr", "law.dfmrac.kappa": 0.1})
    assert not nb["applicable"] and "rigorous_e_bound" not in nb and nb["reason"]


@pytest.mark.parametrize("scenario, sets, words", [
    (VIA, {"law.dfmrac.gamma2": -1}, ["law.dfmrac.gamma2", "-1"]),
    (VIA, {"law.dfmrac.tau_s": "soon"}, ["law.dfmrac.tau_s"]),
    (VIA, {"no.such.key": 1}, ["unknown key 'no'"]),
    (VIA, {"law.dfmrac": {"omega1": 0.5}}, ["law.dfmrac", "one by one"]),
    (VIA, {"run.duration_s": None}, ["run.duration_s", "None"]),
    ({"plant": {"A": [[object()]]}}, None, ["plant.A[0][0]"]),
    ("no_such_file.toml", None, ["no_such_file.toml"]),
    (42, None, ["scenario", "42"]),
])
def test_bad_input_is_a_value_error_naming_the_key(scenario, sets, words):
    with pytest.raises(ValueError) as err:
        dfmrac.simulate(scenario, set=sets)
    text = str(err.value)
    assert "\n" not in text
    for w in words:
        assert w in text, (w, text)
