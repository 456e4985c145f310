#!/usr/bin/python3
"""Mutation testing: plant each bug of tests/mutants/mutants.toml, rebuild, run the suite.

Works on a copy of the source tree (tracked and untracked files, no build folders) in a work
folder, so the tree you run it from is never modified. Per mutant: apply the one replacement
(the text must occur exactly once), then
  1. rebuild the library and the (at most two) test programs that killed the earlier mutants of
     the same file (of any file for the first one), and run their tests;
  2. if those all pass, rebuild everything and run the whole suite: the C++ tests, then the
     command-line tests.
Killed = some test failed or timed out, so step 1 only saves the time of building and running
what a killed mutant never needed; a survivor always faces the whole suite. The file is restored
before the next mutant. Prints one line per mutant and a summary with the kill rate (equivalent
mutants, marked in the list with a reason, are left out of the rate).

The copy builds with Ninja when it is installed (objects compile while the library links) and
at -O1 (the kernel's compile time is template instantiation, so -O3 costs 30-40 % more for the
same verdicts; the suite passes at -O1, as it does in the sanitizer build).

  bash scripts/mutate.sh [--only ID,ID] [--work DIR] [--jobs N] [--report FILE] [--check]

--check only verifies that every mutant's text occurs exactly once (no build).
"""
import argparse
import collections
import json
import os
import re
import shutil
import subprocess
import sys
import time
import tomllib

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SLOW = ("trust_outputs|bad_input_catalogue|crash_resume|reproducible_outputs|mpi_two_ranks|python_examples|"
        "cmake_subproject|install_consumer")


def load(path):
    with open(path, "rb") as fh:
        mutants = tomllib.load(fh)["mutant"]
    seen = set()
    for m in mutants:
        if m.get("origin", "new") not in ("new", "issue"):
            sys.exit("mutate: mutant %r: origin must be \"new\" or \"issue\"" % m.get("id", "?"))
        for key in ("id", "area", "file", "find", "replace"):
            if key not in m:
                sys.exit("mutate: mutant %r: missing %s" % (m.get("id", "?"), key))
        if m["id"] in seen:
            sys.exit("mutate: mutant id %s twice" % m["id"])
        seen.add(m["id"])
    return mutants


def check_texts(mutants, root):
    bad = []
    for m in mutants:
        with open(os.path.join(root, m["file"])) as fh:
            n = fh.read().count(m["find"])
        if n != 1:
            bad.append("%s: the text occurs %d times in %s (need exactly once)" % (m["id"], n, m["file"]))
    return bad


def copy_tree(work):
    src = os.path.join(work, "src")
    if os.path.exists(src):
        shutil.rmtree(src)
    files = subprocess.run(["git", "-C", ROOT, "ls-files", "-co", "--exclude-standard", "-z"], check=True,
                           capture_output=True).stdout.decode().split("\0")
    for f in files:
        if not f or not os.path.isfile(os.path.join(ROOT, f)):
            continue
        dst = os.path.join(src, f)
        os.makedirs(os.path.dirname(dst), exist_ok=True)
        # A fresh modification time: a build folder left by an interrupted run (a mutant applied)
        # must recompile every file that differs, never keep an object built from a mutant.
        shutil.copy(os.path.join(ROOT, f), dst)
    return src


def run(cmd, cwd, timeout, log):
    with open(log, "a") as out:
        out.write("\n$ %s\n" % " ".join(cmd))
        out.flush()
        try:
            return subprocess.run(cmd, cwd=cwd, stdout=out, stderr=subprocess.STDOUT, timeout=timeout).returncode
        except subprocess.TimeoutExpired:
            out.write("timed out after %d s\n" % timeout)
            return -1


def test_programs(build):
    """{test name: the program that runs it} (bash and python3 scripts map to None)."""
    out = subprocess.run(["ctest", "--show-only=json-v1"], cwd=build, check=True, capture_output=True).stdout
    programs = {}
    for t in json.loads(out)["tests"]:
        exe = os.path.basename((t.get("command") or [""])[0])
        programs[t["name"]] = exe if exe.startswith(("test_", "fuzz_")) else None
    return programs


def first_step(build, jobs, log, targets, programs):
    """True when a test of the given programs fails (after building only them and the library)."""
    if run(["cmake", "--build", build, "-j%d" % jobs, "--target", "dfmrac_lib"] + targets, build, 1800, log) != 0:
        return False  # left to the full build, which tells "not built"
    names = [n for n, exe in programs.items() if exe in targets]
    regex = "^(" + "|".join(re.escape(n) for n in names) + ")$"
    return run(["ctest", "-j%d" % jobs, "--stop-on-failure", "--timeout", "120", "-R", regex], build, 900, log) != 0


def suite(build, jobs, log):
    """0 when every test passes; otherwise the first phase that failed."""
    fast = ["ctest", "-j%d" % jobs, "--stop-on-failure", "--timeout", "120", "-E", SLOW]
    if run(fast, build, 900, log) != 0:
        return "C++ tests"
    if run(["ctest", "-j%d" % jobs, "--timeout", "300", "-R", SLOW], build, 1200, log) != 0:
        return "command-line tests"
    return None


def failed_tests(log):
    """The names ctest listed as failed in the last run of the log."""
    with open(log) as fh:
        text = fh.read()
    tail = text[text.rfind("$ ctest"):]
    names = [ln.split(" - ")[1].split(" (")[0] for ln in tail.splitlines() if " - " in ln and ln.strip()[:1].isdigit()]
    return names[:3]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--only", default="")
    ap.add_argument("--work", default=os.path.join(os.environ.get("TMPDIR", "/tmp"), "dfmrac-mutate"))
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--report", default="")
    ap.add_argument("--check", action="store_true")
    ap.add_argument("--list", default=os.path.join(ROOT, "tests", "mutants", "mutants.toml"))
    a = ap.parse_args()
    mutants = load(a.list)
    if a.only:
        want = set(a.only.split(","))
        unknown = want - {m["id"] for m in mutants}
        if unknown:
            sys.exit("mutate: --only: unknown mutant(s) " + ", ".join(sorted(unknown)))
        mutants = [m for m in mutants if m["id"] in want]
    bad = check_texts(mutants, ROOT)
    if bad:
        sys.exit("mutate: " + "\nmutate: ".join(bad))
    if a.check:
        print("mutate: %d mutants, each text found once" % len(mutants))
        return 0

    os.makedirs(a.work, exist_ok=True)
    log = os.path.join(a.work, "mutate.log")
    open(log, "w").close()
    src = copy_tree(a.work)
    build = os.path.join(a.work, "build")
    t0 = time.time()
    print("mutate: building the unmutated copy in %s (log: %s)" % (build, log), flush=True)
    generator = ["-G", "Ninja"] if shutil.which("ninja") else []
    if run(["cmake", "-S", src, "-B", build, "-DCMAKE_BUILD_TYPE=Release", "-DCMAKE_CXX_FLAGS_RELEASE=-O1 -DNDEBUG",
            "-DDFMRAC_BUILD_BENCH=OFF"] + generator, a.work, 600, log) or \
            run(["cmake", "--build", build, "-j%d" % a.jobs], a.work, 3600, log):
        sys.exit("mutate: the unmutated tree does not build (see %s)" % log)
    if suite(build, a.jobs, log):
        sys.exit("mutate: the unmutated tree fails its tests (see %s)" % log)
    print("mutate: baseline built and passing in %.0f s" % (time.time() - t0), flush=True)
    programs = test_programs(build)
    killers = collections.defaultdict(collections.Counter)  # file -> {program: mutants it killed}

    rows = []
    for i, m in enumerate(mutants, 1):
        path = os.path.join(src, m["file"])
        with open(path) as fh:
            original = fh.read()
        t1 = time.time()
        try:
            with open(path, "w") as fh:
                fh.write(original.replace(m["find"], m["replace"], 1))
            seen = killers[m["file"]] or sum(killers.values(), collections.Counter())
            first = [exe for exe, _ in seen.most_common(2)]
            if first and first_step(build, a.jobs, log, first, programs):
                verdict, why = "killed", "first step (%s): %s" % (", ".join(first), ", ".join(failed_tests(log)))
            elif run(["cmake", "--build", build, "-j%d" % a.jobs], a.work, 1800, log) != 0:
                verdict, why = "not built", "the mutant does not compile"
            else:
                phase = suite(build, a.jobs, log)
                verdict = "killed" if phase else "survived"
                why = ("%s: %s" % (phase, ", ".join(failed_tests(log)))) if phase else ""
        finally:
            with open(path, "w") as fh:
                fh.write(original)
        if verdict == "killed":
            for name in failed_tests(log):
                if programs.get(name):
                    killers[m["file"]][programs[name]] += 1
        if "equivalent" in m and verdict == "survived":
            verdict, why = "equivalent", m["equivalent"]
        rows.append((m, verdict, why))
        print("%2d/%d %-10s %-48s %5.0f s  %s" % (i, len(mutants), verdict, m["id"], time.time() - t1, why), flush=True)
    # Leave the copy's build matching its restored sources.
    run(["cmake", "--build", build, "-j%d" % a.jobs], a.work, 3600, log)

    counted = [r for r in rows if r[1] in ("killed", "survived")]
    killed = sum(1 for r in counted if r[1] == "killed")
    rate = 100.0 * killed / len(counted) if counted else 0.0
    new = [r for r in counted if r[0].get("origin", "new") == "new"]
    new_killed = sum(1 for r in new if r[1] == "killed")
    lines = ["# Mutation run", "", "%d mutants: %d killed, %d survived, %d equivalent, %d not built; kill rate %.1f %% "
             "(%d of %d), %.0f min on %d jobs." % (len(rows), killed, len(counted) - killed,
                                                   sum(1 for r in rows if r[1] == "equivalent"),
                                                   sum(1 for r in rows if r[1] == "not built"), rate, killed,
                                                   len(counted), (time.time() - t0) / 60.0, a.jobs),
             "New bug classes (not listed in issue 16): %d of %d killed (%.1f %%)." %
             (new_killed, len(new), 100.0 * new_killed / len(new) if new else 0.0),
             "", "| mutant | area | origin | verdict | first failing tests |", "|---|---|---|---|---|"]
    for m, verdict, why in rows:
        lines.append("| %s | %s | %s | %s | %s |" % (m["id"], m["area"], m.get("origin", "new"), verdict,
                                                    why.replace("|", "/")))
    text = "\n".join(lines) + "\n"
    print(text)
    if a.report:
        with open(a.report, "w") as fh:
            fh.write(text)
    return 0 if all(r[1] != "survived" for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
