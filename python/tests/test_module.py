"""Tests of the Python module (ctest `python_module`; run by hand with
PYTHONPATH=build/python DFMRAC_PROGRAM=build/dfmrac /usr/bin/python3 -m pytest -q python/tests).

Each test compares the module with something it could get wrong: the program's own summary.json,
the other ways of passing the same scenario, VI.A's closed-form design, the paper's identities."""
import json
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
    return program_run(tmp_path, scenario, *sets)[0]


def test_metrics_and_bounds_equal_the_programs_summary(tmp_path):
    sets = ["law.dfmrac.gamma2=150.5", "run.duration_s=8"]
    want = program_summary(tmp_path, VIA, *sets)
    got = dfmrac.simulate(VIA, set={"law.dfmrac.gamma2": 150.5, "run.duration_s": 8})
    assert got["status"] == "completed"
    assert got["metrics"] == want["metrics"]
    assert got["bounds"] == want["bounds"]
    assert got["metrics"]["max_e"] > 1e-3  # the run is not trivial


def test_simulate_many_gives_what_simulate_gives_member_by_member():
    # Ten VI.A members (one diverging, one with its own signal, one MRAC) and a VI.C one (outside the
    # lanes): simulate_many runs them through simulate_all, in the SIMD lanes where it can.
    members = [{"law.dfmrac.gamma2": 20.0 * 1.7 ** i, "law.dfmrac.tau_s": 0.002 * (1 + i % 3), "run.duration_s": 6}
               for i in range(8)]
    members += [{"law.dfmrac.gamma2": 1e5, "law.dfmrac.tau_s": 0.05, "run.duration_s": 6},
                {"uncertainty.signal.period_s": 1.5, "run.duration_s": 6},
                {"law.kind": "mrac", "run.duration_s": 6}]
    many = dfmrac.simulate_many(VIA, members)
    assert len(many) == len(members)
    assert many[8]["status"] == "diverged"
    for got, m in zip(many, members):
        want = dfmrac.simulate(VIA, set=m)
        assert got["status"] == want["status"] and got["message"] == want["message"]
        assert got["metrics"] == want["metrics"]
        for key in ("t", "x", "xm", "u", "w_hat", "w_true"):
            assert np.array_equal(got[key], want[key]), key
    vic = dfmrac.simulate_many(VIC, [{}, {"run.duration_s": 5}])
    assert vic[0]["metrics"] == dfmrac.simulate(VIC)["metrics"]
    with pytest.raises(ValueError, match="law.dfmrac.gama2"):
        dfmrac.simulate_many(VIA, [{}, {"law.dfmrac.gama2": 5.0}])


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


@pytest.mark.parametrize("scenario, args, kwargs", [
    (VIA, [], {}),
    (VIA, ["--gamma1", "0.5", "--alpha", "1.2", "--r-star", "3"], {"gamma1": 0.5, "alpha": 1.2, "r_star": 3}),
    (VIC, [], {}),
])
def test_bounds_analysis_is_what_the_bounds_command_prints(scenario, args, kwargs):
    printed = subprocess.run([PROGRAM, "bounds", scenario, "--json", *args], check=True, capture_output=True, text=True)
    want = json.loads(printed.stdout)
    got = dfmrac.bounds_analysis(scenario, **kwargs)
    assert got == want and list(got) == list(want)
    assert got["theorem"].startswith("Theorem 4" if scenario == VIC else "Theorem 1")
    # Independent of the program: the query reaches the analysis, and VI.A's constants are its closed
    # forms (w* = 1, delta* = 1.5: docs/theory.md, section 6).
    if "gamma1" in kwargs:
        assert (got["gamma1"], got["alpha"]) == (0.5, 1.2) and got["remark5"]["r_star"] == 3
    if scenario == VIA:
        assert got["w_star"] == 1.0 and got["delta_star"] == pytest.approx(1.5)


def test_bounds_analysis_refuses_what_no_theorem_covers():
    with pytest.raises(ValueError, match="the bounds do not apply"):
        dfmrac.bounds_analysis(VIA, set={"law.kind": "mrac"})
    with pytest.raises(ValueError, match="gamma1 and alpha"):
        dfmrac.bounds_analysis(VIA, gamma1=0.5)


GOLDEN_LOOP = os.path.join(ROOT, "tests", "data", "loop", "allmargin.toml")


def test_loop_analysis_is_what_the_loop_command_prints_and_its_arrays_give_its_response():
    printed = subprocess.run([PROGRAM, "loop", GOLDEN_LOOP, "--json"], check=True, capture_output=True, text=True)
    got = dfmrac.loop_analysis(GOLDEN_LOOP)
    assert got == json.loads(printed.stdout)
    ch = got["channels"][0]
    assert ch["gain_margin"] == pytest.approx(3.6, rel=1e-10)  # MATLAB allmargin's example
    assert ch["delay_margin_s"] == pytest.approx(0.2847, abs=5e-5)
    # The exported arrays are the loop: C (jw I - A)^-1 B + D reproduces the response, independently of
    # the C++ evaluation (numpy's solve), as control.ss(A, B, C, D) would.
    A, B, C, D = (np.array(ch["loop"][k]) for k in "ABCD")
    resp = ch["response"]
    for w, mag, ph in zip(resp["omega_rad_s"], resp["magnitude"], resp["phase_deg"]):
        lw = (C @ np.linalg.solve(1j * w * np.eye(len(A)) - A, B) + D)[0, 0]
        assert abs(lw - mag * np.exp(1j * np.radians(ph))) <= 1e-9 * max(1.0, abs(lw))
    assert abs(25 / ((1j) ** 3 + 10 * (1j) ** 2 + 10j + 10) - (C @ np.linalg.solve(1j * np.eye(3) - A, B))[0, 0]) < 1e-12


def test_loop_analysis_refuses_a_bad_query_and_reports_what_it_does_not_cover():
    with pytest.raises(ValueError, match="weights"):
        dfmrac.loop_analysis(GOLDEN_LOOP, weights="frozen")
    with pytest.raises(ValueError, match="at_s = 0"):
        dfmrac.loop_analysis(GOLDEN_LOOP, at=0)
    l1 = dfmrac.loop_analysis(os.path.join(ROOT, "studies", "scenarios", "cl_step.toml"), set={"law.kind": "l1"})
    assert l1["applicable"] is False and "l1" in l1["reason"] and "channels" not in l1


@pytest.mark.parametrize("scenario, sets, words", [
    (VIA, {"law.dfmrac.gamma2": -1}, ["law.dfmrac.gamma2", "-1"]),
    (VIA, {"law.dfmrac.tau_s": "soon"}, ["law.dfmrac.tau_s"]),
    (VIA, {"no.such.key": 1}, ["unknown key 'no'"]),
    (VIA, {"law.dfmrac": {"omega1": 0.5}}, ["missing key 'law.dfmrac.gamma2'"]),  # a dict replaces the table
    (VIA, {"run.duration_s": None}, ["run.duration_s", "None"]),
    ({"plant": {"A": [[object()]]}}, None, ["plant.A[1][1]"]),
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


# ---- study, tune, margin: the program's commands, the same bytes ----

STUDY_SIM = os.path.join(ROOT, "tests", "data", "study_sim.toml")
STUDY_LONG = os.path.join(ROOT, "tests", "data", "study_long.toml")


def program(*args):
    subprocess.run([PROGRAM, *args], check=True, capture_output=True)


def read(path):
    with open(path, "rb") as fh:
        return fh.read()


def test_study_writes_the_programs_bytes_and_returns_its_rows(tmp_path):
    program("study", STUDY_SIM, "--out", str(tmp_path / "cli.csv"))
    got = dfmrac.study(STUDY_SIM, str(tmp_path / "py.csv"), threads=2)
    assert read(tmp_path / "py.csv") == read(tmp_path / "cli.csv")
    rows = got["rows"]
    assert got["points"] == got["evaluated"] == 6 == len(rows)
    assert list(rows["gamma2"]) == [50.0, 50.0, 200.0, 200.0, 800.0, 800.0]
    assert (rows["max_e_tail"] < rows["rigorous_e_bound"]).all()  # Theorem 1 covers these runs
    assert "stats" not in got  # a grid has no sample statistics


def test_a_sampled_study_returns_its_statistics(tmp_path):
    study = tmp_path / "s.toml"
    study.write_text(
        '[study]\nkind = "simulation"\nscenario = "%s"\nset = ["run.duration_s=4.0"]\n'
        'outputs = ["max_e_tail", "rigorous_e_bound"]\n'
        '[sampling]\nmethod = "latin_hypercube"\ncount = 12\nseed = 4\nat_most = { max_e_tail = 0.05 }\n'
        '[[variable]]\nname = "gamma2"\ndistribution = "uniform"\nlow = 50.0\nhigh = 500.0\n' % VIA)
    got = dfmrac.study(str(study), str(tmp_path / "s.csv"))
    rows, stats, prob = got["rows"], got["stats"], got["probabilities"]
    assert len(rows) == 12
    # Latin hypercube: one sample in each twelfth of [50, 500].
    assert sorted(int((g - 50.0) / 450.0 * 12) for g in rows["gamma2"]) == list(range(12))
    tail = stats.set_index("quantity").loc["max_e_tail"]
    assert tail["mean"] == pytest.approx(rows["max_e_tail"].mean(), rel=1e-12)
    assert tail["q50"] == pytest.approx(float(np.quantile(rows["max_e_tail"], 0.5)), rel=1e-12)
    within = prob.set_index("event").loc["within_rigorous_bound"]
    assert within["trials"] == within["successes"] == 12


def test_a_ctrl_c_keeps_the_stream_and_resume_gives_the_uninterrupted_bytes(tmp_path):
    import signal
    import threading
    import time

    program("study", STUDY_LONG, "--out", str(tmp_path / "cli.csv"))
    out = str(tmp_path / "py.csv")
    timer = threading.Timer(0.3, lambda: os.kill(os.getpid(), signal.SIGINT))
    timer.start()
    start = time.monotonic()
    with pytest.raises(KeyboardInterrupt):
        dfmrac.study(STUDY_LONG, out, threads=1)
    timer.join()
    assert time.monotonic() - start < 30
    assert os.path.exists(out + ".partial") and not os.path.exists(out)
    got = dfmrac.study(STUDY_LONG, out, resume=True)
    assert 0 < got["evaluated"] < got["points"]  # it continued, not restarted
    assert read(out) == read(tmp_path / "cli.csv")


def test_tune_writes_the_programs_history_and_returns_the_best_point(tmp_path):
    spec = tmp_path / "t.toml"
    spec.write_text(
        '[tune]\nalgorithm = "LN_BOBYQA"\nevaluations = 12\n'
        '[[variable]]\nkey = "law.dfmrac.gamma2"\nlower = 20.0\nupper = 2000.0\nscale = "log"\nstart = 200.0\n'
        '[[scenario]]\nfile = "%s"\n' % VIA)
    program("tune", str(spec), "--out", str(tmp_path / "cli"))
    got = dfmrac.tune(str(spec), str(tmp_path / "py"))
    assert read(tmp_path / "py" / "history.csv") == read(tmp_path / "cli" / "history.csv")
    short = dfmrac.tune(str(spec), str(tmp_path / "short"), set={"tune.evaluations": 5})
    assert short["evaluations"] == 5
    assert read(tmp_path / "py" / "best.toml") == read(tmp_path / "cli" / "best.toml")
    assert got["start"] == {"law.dfmrac.gamma2": pytest.approx(200.0, rel=1e-12)}
    assert got["best_cost"] <= got["start_cost"]
    assert got["best_cost"] == pytest.approx(got["history"]["cost"].min(), rel=1e-12)
    assert got["evaluations"] == len(got["history"])


def test_margin_writes_the_programs_table(tmp_path):
    spec = tmp_path / "m.toml"
    spec.write_text(
        '[margin]\nmax_delay_s = 0.2\ntolerance = 0.2\nchannels = [1]\n'
        '[[run]]\nname = "a"\nscenario = "%s"\n'
        '[[run]]\nname = "b"\nscenario = "%s"\nset = ["law.dfmrac.gamma2=800"]\n' % (VIA, VIA))
    program("margin", str(spec), "--out", str(tmp_path / "cli"))
    table = dfmrac.margin(str(spec), str(tmp_path / "py"))
    assert read(tmp_path / "py" / "margins.csv") == read(tmp_path / "cli" / "margins.csv")
    assert len(table) == 2 and (table.iloc[:, -1].notna()).all()


def test_bad_files_raise_value_error_with_the_programs_message(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('[study]\nkind = "simulation"\nscenario = "%s"\n[sampling]\nmethod = "lhs"\ncount = 3\n' % VIA)
    with pytest.raises(ValueError, match='sampling.method = "lhs": unknown method'):
        dfmrac.study(str(bad), str(tmp_path / "x.csv"))
    assert not os.path.exists(tmp_path / "x.csv")


def test_without_pandas_a_study_returns_dicts_of_numpy_arrays(tmp_path):
    # pandas hidden from the import system: the tables come back as {column: array or list of str}.
    code = (
        "import sys; sys.modules['pandas'] = None\n"
        "import numpy as np, dfmrac\n"
        "r = dfmrac.study(sys.argv[1], sys.argv[2])['rows']\n"
        "assert isinstance(r, dict) and isinstance(r['gamma2'], np.ndarray), type(r)\n"
        "assert list(r['gamma2']) == [50.0, 50.0, 200.0, 200.0, 800.0, 800.0]\n"
        "assert r['status'] == ['completed'] * 6, r['status']\n"
        "print('ok')\n")
    env = dict(os.environ, PYTHONDONTWRITEBYTECODE="1")
    out = subprocess.run(["/usr/bin/python3", "-c", code, STUDY_SIM, str(tmp_path / "s.csv")],
                         capture_output=True, text=True, env=env)
    assert out.returncode == 0 and out.stdout.strip() == "ok", out.stderr


GTM_LW = os.path.join(ROOT, "studies", "gtm", "gtm_left_wingtip.toml")


def program_run(tmp_path, scenario, *sets):
    """The program's summary.json and trajectory.csv columns (the CSV keeps 10 significant digits)."""
    out = tmp_path / "prog"
    cmd = [PROGRAM, "simulate", scenario, "--out", str(out)]
    for s in sets:
        cmd += ["--set", s]
    subprocess.run(cmd, check=True, capture_output=True)
    with open(out / "summary.json") as fh:
        summary = json.load(fh)
    with open(out / "trajectory.csv") as fh:
        header = fh.readline().strip().split(",")
        cols = np.array([[float(v) for v in line.split(",")] for line in fh])
    return summary, {name: cols[:, i] for i, name in enumerate(header)}


@pytest.mark.parametrize("scenario,sets", [(VIC, ()), (GTM_LW, ("run.duration_s=6",))])
def test_trajectories_and_metrics_equal_the_programs_for_vic_and_the_gtm(tmp_path, scenario, sets):
    summary, traj = program_run(tmp_path, scenario, *sets)
    got = dfmrac.simulate(scenario, set=list(sets))
    assert got["metrics"] == summary["metrics"]  # exact: both are the same doubles in JSON

    def same(a, b):  # equal to the CSV's 10 significant digits (a relative 5e-10)
        np.testing.assert_allclose(a, b, rtol=6e-10, atol=0)

    same(got["t"], traj["t"])
    for i in range(got["x"].shape[1]):
        same(got["x"][:, i], traj["x_%d" % (i + 1)])
        same(got["e"][:, i], traj["e_%d" % (i + 1)])
    for i in range(got["u"].shape[1]):
        same(got["u"][:, i], traj["u_%d" % (i + 1)])
    if "d_hat" in got:
        for i in range(got["d_hat"].shape[1]):
            same(got["d_hat"][:, i], traj["dhat_%d" % (i + 1)])
    assert np.abs(got["e"]).max() > 1e-4  # not a trivial run


def test_summary_json_carries_the_design(tmp_path):
    summary, _ = program_run(tmp_path, VIA)
    d = summary["design"]
    got = dfmrac.simulate(VIA)["design"]
    for key in ("K1", "K2", "Am", "Bm", "P"):
        assert np.array_equal(np.array(d[key]), got[key]), key
    assert d["K1"] == [[-1.0]] and d["K2"] == [[2.0]] and d["P"] == [[0.5]]  # VI.A's closed forms
    assert d["closed_loop_poles"] == [[-2.0, 0.0]]


# --- Issue 30: nothing lost, nothing false, from Python too -----------------------------------------

def test_an_output_never_replaces_an_input(tmp_path):
    spec = tmp_path / "s.toml"
    spec.write_text('[study]\nname = "b"\nkind = "bounds"\nscenario = "%s"\n'
                    '[[axis]]\nname = "gamma2"\nvalues = [100.0, 200.0]\n' % VIA)
    before = spec.read_bytes()
    with pytest.raises(OSError, match="is the input"):
        dfmrac.study(spec, spec)  # pathlib.Path for both arguments
    assert spec.read_bytes() == before
    assert not os.path.exists(str(spec) + ".partial")


def test_paths_numpy_numbers_and_files_named_with_an_equals_sign(tmp_path):
    odd = tmp_path / "gamma2=300.toml"
    with open(VIA) as fh:
        odd.write_text(fh.read())
    by_str = dfmrac.simulate(str(odd), set={"run.duration_s": np.int64(2), "law.dfmrac.gamma2": np.float32(300.0)})
    by_path = dfmrac.simulate(odd, set={"run.duration_s": 2, "law.dfmrac.gamma2": 300.0})
    assert by_str["metrics"] == by_path["metrics"]
    assert by_str["summary"]["provenance"]["overrides"] == ["run.duration_s=2", "law.dfmrac.gamma2=300.0"]
    as_array = dfmrac.simulate(VIA, set={"plant.A": np.array([[-1.0]]), "run.duration_s": 2})
    assert as_array["design"]["A"].tolist() == [[-1.0]]
    # A Python bool stays a bool (law.input.enabled), an int stays an int.
    vic = dfmrac.simulate(VIC, set={"law.input.enabled": np.bool_(False), "run.duration_s": 2})
    assert "d_hat" not in vic


def test_python_booleans_stay_booleans_in_a_dict_scenario_and_in_set():
    # bool is a subclass of int in Python: True must reach the file as true, not as 1.
    with open(VIC, "rb") as fh:
        table = tomllib.load(fh)
    assert table["law"]["input"]["enabled"] is True
    table["run"]["duration_s"] = 2
    from_dict = dfmrac.simulate(table)
    by_set = dfmrac.simulate(VIC, set={"law.input.enabled": True, "run.duration_s": 2})
    off = dfmrac.simulate(VIC, set={"law.input.enabled": False, "run.duration_s": 2})
    assert "d_hat" in from_dict and "d_hat" in by_set and "d_hat" not in off
    assert np.array_equal(from_dict["x"], by_set["x"])
    assert by_set["summary"]["provenance"]["overrides"] == ["law.input.enabled=true", "run.duration_s=2"]


@pytest.mark.parametrize("call, words", [
    (lambda: dfmrac.simulate(VIA, set={"run.duration_s": 2 ** 70}), "set[run.duration_s] = 1180591620717411303424: need an integer within 64 bits"),
    (lambda: dfmrac.study(VIA, "x.csv", threads=3000), "threads = 3000: need 0 (the default) or 1 to 1024"),
    (lambda: dfmrac.margin(VIA, "x", threads=-1), "threads = -1"),
    (lambda: dfmrac.study(3.5, "x.csv"), "file = 3.5: allowed are a path"),
    (lambda: dfmrac.simulate(1.5), "scenario = 1.5: allowed are a path"),
])
def test_bad_arguments_are_value_errors_naming_them(call, words):
    with pytest.raises(ValueError) as e:
        call()
    assert words in str(e.value)
    assert "\n" not in str(e.value)


def test_deep_nesting_is_refused_not_followed():
    deep = {}
    node = deep
    for _ in range(100000):
        node["a"] = {}
        node = node["a"]
    with pytest.raises(ValueError, match="nested more than 64 levels deep"):
        dfmrac.simulate(deep)
    nested = []
    for _ in range(100000):
        nested = [nested]
    with pytest.raises(ValueError, match="nested more than 64 levels deep"):
        dfmrac.simulate(VIA, set={"plant.A": nested})


def test_ctrl_c_stops_a_long_simulate_inside_the_run():
    import signal
    import threading

    import time

    # 1e9 steps (more than a minute on this machine): a run that polled no interrupt would raise
    # KeyboardInterrupt only once it ended, far beyond the 30 s allowed here.
    timer = threading.Timer(0.5, lambda: os.kill(os.getpid(), signal.SIGINT))
    timer.start()
    start = time.monotonic()
    with pytest.raises(KeyboardInterrupt):
        dfmrac.simulate(VIA, set={"run.duration_s": 1e6, "run.record_every_s": 100.0})
    timer.join()
    assert time.monotonic() - start < 30


@pytest.mark.parametrize("law, key", [("cl_mrac", "concurrent_learning"), ("l1", "l1")])
def test_the_other_laws_report_their_guarantee_as_the_program_does(tmp_path, law, key):
    step = os.path.join(ROOT, "studies", "scenarios", "cl_step.toml")
    sets = ["law.kind=%s" % law, "run.duration_s=5", "run.tail_start_s=2"]
    want = program_summary(tmp_path, step, *sets)
    got = dfmrac.simulate(step, set=sets)
    assert got["summary"][key] == want[key]
    assert (want[key]["convergence"] if law == "cl_mrac" else want[key])["applicable"] is True
    assert "applicable" not in got["summary"]["bounds"] or got["summary"]["bounds"]["applicable"] is False


# Issue 31: results as python-control's users expect them, inputs as data, outputs only where asked.
@pytest.mark.parametrize("scenario,sets", [(VIA, ("run.duration_s=3",)), (VIC, ("run.duration_s=3",))])
def test_to_pandas_has_the_trajectory_csvs_columns_and_values(tmp_path, scenario, sets):
    _, traj = program_run(tmp_path, scenario, *sets)
    got = dfmrac.simulate(scenario, set=list(sets))
    assert isinstance(got, dict)  # still the dict it was
    df = got.to_pandas()
    assert list(df.columns) == list(traj)  # the same names in the same order (what_i_j, w_i_j, dhat_i)
    for name in traj:
        np.testing.assert_allclose(df[name].to_numpy(), traj[name], rtol=6e-10, atol=1e-300)
    assert len(df) == len(got["t"]) and np.abs(df["e_1"]).max() > 1e-4


def files_under(folder):
    return sorted(os.path.relpath(os.path.join(d, f), folder) for d, _, fs in os.walk(folder) for f in fs)


def temporary_folders():
    # The module's own temporary folders (dfmrac_python_*): the program's other temporaries
    # (dfmrac_plot_*, ...) belong to whatever else runs at the same time, a parallel ctest's tests.
    import tempfile
    return {f for f in os.listdir(tempfile.gettempdir()) if f.startswith("dfmrac_python_")}


def test_a_study_as_a_dict_or_text_without_out_returns_the_files_rows_and_leaves_nothing(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    text = ('[study]\nkind = "simulation"\nscenario = "%s"\nset = ["run.duration_s=4.0"]\n'
            'outputs = ["max_e_tail", "rigorous_e_bound"]\n[[axis]]\nname = "gamma2"\nvalues = [50.0, 400.0]\n' % VIA)
    (tmp_path / "s.toml").write_text(text)
    want = dfmrac.study("s.toml", "files.csv", set={"law.dfmrac.omega1": 0.4})["rows"]
    before, folders = files_under(tmp_path), temporary_folders()
    as_dict = {"study": {"kind": "simulation", "scenario": VIA, "set": ["run.duration_s=4.0"],
                         "outputs": ["max_e_tail", "rigorous_e_bound"]},
               "axis": [{"name": "gamma2", "values": [50.0, 400.0]}]}
    for form in (text, as_dict):
        got = dfmrac.study(form, set={"law.dfmrac.omega1": 0.4})
        assert got["rows"].equals(want)
        assert got["rows"]["max_e_tail"][1] < got["rows"]["max_e_tail"][0]  # a larger gamma2, a smaller error
    assert files_under(tmp_path) == before  # nothing written beside the inputs
    assert temporary_folders() == folders  # and the temporary folder is gone
    with pytest.raises(ValueError, match="resume = True: needs out"):
        dfmrac.study(text, resume=True)


def test_a_tuning_and_a_margin_study_as_text_without_out(tmp_path):
    tune = ('[tune]\nname = "t"\nalgorithm = "LN_BOBYQA"\nevaluations = 6\n'
            '[[variable]]\nkey = "law.dfmrac.gamma2"\nlower = 20.0\nupper = 2000.0\nscale = "log"\nstart = 200.0\n'
            '[[scenario]]\nfile = "%s"\nset = ["run.duration_s=3.0"]\n' % VIA)
    (tmp_path / "t.toml").write_text(tune)
    want = dfmrac.tune(str(tmp_path / "t.toml"), str(tmp_path / "t"), set={"tune.evaluations": 5})
    folders = temporary_folders()
    got = dfmrac.tune(tune, set={"tune.evaluations": 5})
    assert got["best_toml"] is None and got["report"] is None  # no file stays
    # The same file but for its first line, which names the tuning's source ("<string>" here).
    assert got["best_toml_text"].split("\n", 1)[1] == read(tmp_path / "t" / "best.toml").decode().split("\n", 1)[1]
    assert got["report_text"] == read(tmp_path / "t" / "report.md").decode() == want["report_text"]
    assert got["history"].equals(want["history"]) and got["evaluations"] == 5
    margin = {"margin": {"max_delay_s": 0.2, "tolerance": 0.2, "channels": [1]},
              "run": [{"name": "a", "scenario": VIA, "set": ["run.duration_s=5.0"]}]}
    table = dfmrac.margin(margin, set={"law.dfmrac.gamma2": 800.0})
    (tmp_path / "m.toml").write_text('[margin]\nmax_delay_s = 0.2\ntolerance = 0.2\nchannels = [1]\n'
                                     '[[run]]\nname = "a"\nscenario = "%s"\nset = ["run.duration_s=5.0"]\n' % VIA)
    assert table.equals(dfmrac.margin(str(tmp_path / "m.toml"), str(tmp_path / "m"), set=["law.dfmrac.gamma2=800"]))
    assert temporary_folders() == folders


def test_set_replaces_a_table_with_a_dict():
    sine = {"kind": "sine", "amplitude": 0.5, "freq_rad_s": 2.0}
    by_dict = dfmrac.simulate(VIA, set={"uncertainty.signal": sine, "run.duration_s": 3})
    by_text = dfmrac.simulate(VIA, set=['uncertainty.signal={kind="sine", amplitude=0.5, freq_rad_s=2.0}',
                                        "run.duration_s=3"])
    assert by_dict["metrics"] == by_text["metrics"]
    np.testing.assert_allclose(by_dict["w_true"][:, 0], 0.5 * np.sin(2.0 * by_dict["t"]), rtol=1e-14, atol=1e-15)


def test_r_as_arrays_is_the_same_run_as_the_signal_it_samples():
    # A constant as a two-point table is the constant signal, to the bit; a sine sampled every 1 ms
    # and interpolated linearly moves the run by the interpolation error only (h^2 / 8 of its
    # curvature: about 5e-7 of r here).
    sets = {"run.duration_s": 4, "reference.signals": {"kind": "constant", "amplitude": 0.7}}
    const = dfmrac.simulate(VIA, set=sets)
    table = dfmrac.simulate(VIA, set={"run.duration_s": 4}, r=([0.0, 100.0], [0.7, 0.7]))
    no_step = lambda m: {k: v for k, v in m.items() if k != "step_response"}  # a table is not a step command
    assert no_step(table["metrics"]) == no_step(const["metrics"])
    np.testing.assert_array_equal(table["x"], const["x"])
    t = np.linspace(0.0, 4.0, 4001)
    sine = dfmrac.simulate(VIA, set={"run.duration_s": 4,
                                     "reference.signals": {"kind": "sine", "amplitude": 1.0, "freq_rad_s": 2.0}})
    sampled = dfmrac.simulate(VIA, set={"run.duration_s": 4}, r=(t, np.sin(2.0 * t)))
    assert np.abs(sampled["x"] - sine["x"]).max() < 1e-5 * np.abs(sine["x"]).max()
    assert np.abs(sampled["x"] - sine["x"]).max() > 0.0  # a table, not the sine itself
    np.testing.assert_allclose(sampled["r"][:, 0], np.interp(sampled["t"], t, np.sin(2.0 * t)), rtol=0, atol=1e-15)


@pytest.mark.parametrize("r, words", [
    (([0.0, 1.0], [1.0, 2.0, 3.0]), ["values has shape", "N = 2"]),
    (([], []), ["non-empty 1-D array"]),
    (([0.0, 0.0], [1.0, 2.0]), ["reference.signals", "times_s[2] = 0"]),
    ("ramp", ["r = 'ramp'", "(t, values)"]),
])
def test_bad_r_arrays_are_value_errors(r, words):
    with pytest.raises(ValueError) as err:
        dfmrac.simulate(VIA, r=r)
    for w in words:
        assert w in str(err.value), (w, str(err.value))
