#!/usr/bin/env python3
"""Mutation testing of the Python result modules with mutmut 3: docs/TESTING.md, "Mutation
testing".

mutmut 3 copies the sources it mutates into ``mutants/`` beside a ``src/`` (or ``.``) layout
and puts that copy first on ``sys.path``; the package here lives in python/harness/ and its
extension ``_core`` is compiled, so the run happens in a staged tree (build/mutation/py):
``src/clutchctl`` is the package's sources with the built extension, the FMU library and the
DBC copied from the installed package (the venv's ``pip install .``, so the sources and the
extension are the same commit's: run ``make install`` first), ``tests/`` the tests the modules
are judged by, and a ``pyproject.toml`` with mutmut's configuration. Tests that run clutchctl
in a subprocess import the installed, unmutated package: they cannot kill a mutant.

mutmut mutates inside functions only: module constants (``BAND_FINE``) are pinned by tests of
their own (tests/python/test_metrics.py), not by this campaign.

--every K runs the mutants whose number ends in a multiple of K (mutmut's names end in
``__mutmut_N``; K in 2, 5, 10): a deterministic sample, about 1 in K.

--sample N runs N mutants of each room drawn by a hash of --seed and the mutant's name (the
seed defaults to the commit, ``git rev-parse HEAD``): the same mutants for the same commit, other
ones for the next. --fixed FILE adds a reviewed list of mutants (``[[python]] name = ...``) that
must all be detected: one survivor among them fails the run, whatever the score (`make
mutation-ci`, docs/TESTING.md, "The CI sample").

An entry of equivalent.toml counts a survivor as equivalent only while the mutant of its name
still makes the change the entry stores, and a fixed name must still make its stored change
(mutmut renumbers an edited function's mutants): tools/mutation/equivalents.py.
"""
from __future__ import annotations

import argparse
import hashlib
import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

try:
    import tomllib
except ModuleNotFoundError:  # Python < 3.11
    import tomli as tomllib  # type: ignore

ROOT = Path(__file__).resolve().parents[2]
HERE = Path(__file__).resolve().parent
# The modules that define results, and the tests that judge them.
MODULES = {
    "metrics": ["src/clutchctl/metrics.py"],
    "sequences": ["src/clutchctl/sequences.py"],
    "batch": ["src/clutchctl/batch.py"],
    "evaluate.targets": ["src/clutchctl/evaluate/targets.py"],
    "calibration": ["src/clutchctl/calibration/fit.py", "src/clutchctl/calibration/pipeline.py",
                    "src/clutchctl/calibration/plan.py", "src/clutchctl/calibration/record.py",
                    "src/clutchctl/calibration/result.py", "src/clutchctl/calibration/sensor.py"],
}
TESTS = {"metrics": ["tests/python/test_metrics.py"], "sequences": ["tests/python/test_sequences.py"],
         "batch": ["tests/python/test_batch.py"], "evaluate.targets": ["tests/python/test_evaluate.py"],
         "calibration": ["tests/python/test_calibration.py", "tests/python/test_calibration_bootstrap_mutants.py",
                         "tests/python/test_calibration_parts.py", "tests/python/test_calibration_restarts.py",
                         "tests/python/test_calibration_sensor.py"]}
DESELECT = "not dask and not linear_time and not runs_quickly"
STATUS = {1: "killed", 3: "killed", 0: "survived", 5: "no tests", 33: "no tests", 34: "skipped",
          36: "timeout", 24: "timeout", -24: "timeout", 152: "timeout", 255: "timeout", -11: "killed",
          -9: "killed", None: "not checked"}


def installed_package() -> Path:
    out = subprocess.run([sys.executable, "-c", "import clutchctl, os; print(os.path.dirname(clutchctl.__file__))"],
                         check=True, capture_output=True, text=True, cwd="/").stdout.strip()
    return Path(out)


def stage(dest: Path, rooms: list, only: list | None = None, tests: list | None = None) -> None:
    """The staged tree in ``dest`` for the rooms' modules and tests (``only``: mutate only these
    of their files, as ``src/clutchctl/...`` paths; ``tests``: judge by only these of the test
    files, as ``tests/python/...`` paths)."""
    if dest.exists():
        shutil.rmtree(dest)
    pkg = dest / "src" / "clutchctl"
    shutil.copytree(ROOT / "python/harness/clutchctl", pkg,
                    ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
    inst = installed_package()
    for f in inst.iterdir():  # what the build adds: _core*.so, clutchctl_fmu.so, clutchctl.dbc
        if f.is_file() and not (pkg / f.name).exists():
            shutil.copy2(f, pkg / f.name)
    if not list(pkg.glob("_core*.so")):
        sys.exit(f"py mutation: no compiled _core in {inst}; run `make install` first")
    shutil.copytree(ROOT / "tests/python", dest / "tests/python", ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copytree(ROOT / "tests/data", dest / "tests/data")
    (dest / "benchmarks").mkdir()
    shutil.copy2(ROOT / "benchmarks/bench_calibrate.py", dest / "benchmarks")
    pytest_opts = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["pytest"]["ini_options"]
    only = only if only is not None else [p for room in rooms for p in MODULES[room]]
    tests = tests if tests else [t for room in rooms for t in TESTS[room]]
    (dest / "pyproject.toml").write_text(
        "[tool.mutmut]\n"
        'source_paths = ["src/"]\n'
        f"only_mutate = {json.dumps(only)}\n"
        f"pytest_add_cli_args_test_selection = {json.dumps(tests)}\n"
        # The dask tests start a cluster whose dashboard takes port 8787, which another run on
        # the machine may hold (main binds any free port since 887c785): they judge only the
        # dask executor, and fail mutmut's first run when the port is taken.
        # The tests that assert wall time (a load time, the reduced matrix's minute) judge speed,
        # not results: under mutmut's tracing on a loaded machine they fail with no mutant.
        f'pytest_add_cli_args = ["-p", "no:cacheprovider", "-x", "-q", "-k", "{DESELECT}"]\n'
        'also_copy = ["benchmarks/"]\n'
        "\n[tool.pytest.ini_options]\n"
        'testpaths = ["tests/python"]\n'
        f"xfail_strict = {json.dumps(pytest_opts.get('xfail_strict', True))}\n"
        f"filterwarnings = {json.dumps(pytest_opts.get('filterwarnings', []))}\n")


def generate(dest: Path) -> list:
    """Every mutant name of the staged tree: mutmut's generation alone (``mutmut run`` reuses
    it: it regenerates only files newer than their mutants)."""
    code = ("import os, mutmut.__main__ as m\n"
            "os.makedirs('mutants', exist_ok=True)\n"
            "m.set_mutant_under_test('mutant_generation')\n"
            "m.copy_src_dir(); m.copy_also_copy_files(); m.setup_source_paths(); m.create_mutants(2)\n")
    subprocess.run([sys.executable, "-c", code], cwd=dest, check=True, stdout=subprocess.DEVNULL)
    return [r["name"] for r in read_results(dest)]


def draw(names: list, per_room: int, seed: str) -> list:
    """``per_room`` names of each room: the smallest hashes of seed and name (deterministic
    for a seed, unmoved by mutants added elsewhere)."""
    by_room: dict = {}
    for n in names:
        by_room.setdefault(module_of(n), []).append(n)
    key = lambda n: hashlib.sha1(f"{seed}:{n}".encode()).hexdigest()  # noqa: E731
    return sorted(n for ns in by_room.values() for n in sorted(ns, key=key)[:per_room])


def commit_seed() -> str:
    r = subprocess.run(["git", "rev-parse", "HEAD"], cwd=ROOT, capture_output=True, text=True)
    return r.stdout.strip() if r.returncode == 0 and r.stdout.strip() else "no-commit"


def load_fixed(path: Path) -> list:
    return [e["name"] for e in tomllib.loads(path.read_text()).get("python", [])]


def module_of(name: str) -> str:
    for room, paths in MODULES.items():
        for p in paths:
            mod = p[len("src/"):-len(".py")].replace("/", ".")
            if name.startswith(mod + "."):
                return room
    return "?"


def read_results(dest: Path) -> list:
    out = []
    for meta in sorted((dest / "mutants").rglob("*.py.meta")):
        data = json.loads(meta.read_text())
        for name, code in data["exit_code_by_key"].items():
            out.append({"room": module_of(name), "name": name, "status": STATUS.get(code, "suspicious"),
                        "exit_code": code})
    return out


def load_equivalent() -> dict:
    path = HERE / "equivalent.toml"
    if not path.exists():
        return {}
    return {e["name"]: e for e in tomllib.loads(path.read_text()).get("python", [])}


def checked_equivalents(dest: Path, entries: dict, names: list, generated: list) -> tuple:
    """Of the equivalent.toml entries for ``names`` (survivors), the reasons of those whose
    mutant still makes the stored change (equivalents.py: name -> reason), and the others
    (name -> why not), which count as survived."""
    if str(HERE) not in sys.path:
        sys.path.insert(0, str(HERE))
    import equivalents
    asked = [entries[n] for n in names if n in entries]
    good, stale = {}, {}
    for e, status, message, _ in equivalents.check_python(asked, dest, generated):
        if status in equivalents.COUNTED:
            good[e["name"]] = e["reason"]
        else:
            stale[e["name"]] = f"{status}: {message}"
    return good, stale


def tally(results: list) -> dict:
    rooms: dict = {}
    for r in results:
        t = rooms.setdefault(r["room"], {s: 0 for s in ("killed", "timeout", "survived", "equivalent", "no tests")})
        if r["status"] in t:
            t[r["status"]] += 1
    return rooms


def score(t: dict) -> float:
    detected = t["killed"] + t["timeout"]
    return detected / max(detected + t["survived"] + t["no tests"], 1)


def summary(results: list) -> str:
    lines = ["| room | mutants | killed | timeout | survived | no tests | equivalent | score |",
             "|---|---|---|---|---|---|---|---|"]
    for room, t in tally(results).items():
        lines.append(f"| {room} | {sum(t.values())} | {t['killed']} | {t['timeout']} | {t['survived']} | "
                     f"{t['no tests']} | {t['equivalent']} | {score(t):.1%} |")
    for r in results:
        if r["status"] in ("survived", "no tests"):
            lines.append(f"{r['status']}: {r['name']}")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--stage", type=Path, default=ROOT / "build/mutation/py")
    ap.add_argument("--every", type=int, choices=(1, 2, 5, 10), default=1)
    ap.add_argument("--rooms", nargs="+", choices=list(MODULES), default=list(MODULES))
    ap.add_argument("--max-children", type=int, default=2)
    ap.add_argument("--names", nargs="+", help="only these mutants (mutmut's names or fnmatch patterns)")
    ap.add_argument("--sample", type=int, metavar="N", help="N mutants per room, drawn by --seed")
    ap.add_argument("--seed", help="the seed of --sample (default and 'commit': the commit, git rev-parse HEAD)")
    ap.add_argument("--fixed", type=Path, help="reviewed mutants ([[python]] name = ...) that must all be detected")
    ap.add_argument("--resume", action="store_true", help="keep build/mutation/py/mutants (mutmut's results)")
    ap.add_argument("--tests", nargs="+", metavar="FILE",
                    help="judge by only these test files (tests/python/...; a subset of the rooms' "
                         "tests gives a lower bound on their score, in a fraction of the time)")
    ap.add_argument("--out", type=Path, default=ROOT / "build/mutation/py.json")
    ap.add_argument("--min-score", type=float,
                    help="exit 1 unless detected/(detected+survived) >= this in every room (with --pooled: over all)")
    ap.add_argument("--pooled", action="store_true", help="--min-score over the rooms together (a small sample)")
    args = ap.parse_args(argv)
    known = {t for room in args.rooms for t in TESTS[room]}
    unknown = [t for t in (args.tests or []) if t not in known]
    if unknown:
        ap.error(f"--tests: not a test file of the rooms: {', '.join(unknown)} (one of: {', '.join(sorted(known))})")
    if args.tests and args.resume:  # the stage's test selection is made once, when it is staged
        ap.error("--tests needs a fresh stage: without --resume, or with another --stage")
    import importlib.util
    if importlib.util.find_spec("mutmut") is None:
        sys.exit(f"py mutation: mutmut is not installed for {sys.executable} (`make .venv/.mutation-tools` "
                 "installs mutmut==3.8.1)")

    t0 = time.time()
    if not (args.resume and (args.stage / "mutants").exists()):
        stage(args.stage, args.rooms, tests=args.tests)
    patterns = []
    for room in args.rooms:
        for p in MODULES[room]:
            mod = p[len("src/"):-len(".py")].replace("/", ".")
            if args.every == 1:
                patterns.append(f"{mod}.*")
            else:
                digits = "".join(str(d) for d in range(0, 10, args.every))
                patterns.append(f"{mod}.*__mutmut_*[{digits}]" if args.every != 10 else f"{mod}.*__mutmut_*0")
    # The tests that start the deploy binaries look for them beside the staged tree otherwise.
    if args.names:
        patterns = list(args.names)
    fixed = load_fixed(args.fixed) if args.fixed else []
    if args.sample or fixed:
        names = generate(args.stage)
        seed = commit_seed() if args.seed in (None, "commit") else args.seed
        chosen = draw([n for n in names if module_of(n) in args.rooms], args.sample, seed) if args.sample else []
        stale = [n for n in fixed if n not in names]
        if stale:
            print("py mutation: the fixed sample names mutants that no longer exist (review it): "
                  + ", ".join(stale), file=sys.stderr)
            return 2
        # A fixed name must still make the change it was reviewed for (mutmut renumbers an edited
        # function's mutants): equivalents.py, as for equivalent.toml.
        if str(HERE) not in sys.path:
            sys.path.insert(0, str(HERE))
        import equivalents
        entries = tomllib.loads(args.fixed.read_text()).get("python", []) if args.fixed else []
        moved = [(e["name"], status, message) for e, status, message, _ in
                 equivalents.check_python(entries, args.stage, names) if status not in equivalents.COUNTED]
        for n, status, message in moved:
            print(f"py mutation: the fixed sample's {n} is {status} ({message}): review it "
                  "(tools/mutation/equivalents.py)", file=sys.stderr)
        if moved:
            return 2
        patterns = sorted(set(chosen) | set(fixed))
        print(f"py mutation: {len(chosen)} drawn (seed {seed[:12]}), {len(fixed)} fixed, of {len(names)}",
              flush=True)
    env = dict(os.environ, PYTHONDONTWRITEBYTECODE="1")
    env.setdefault("CLUTCHCTL_BIN_DIR", str(ROOT / "build/cpp/cpp/runtime"))
    mutmut = Path(sys.executable).with_name("mutmut")
    r = subprocess.run([str(mutmut), "run", "--max-children", str(args.max_children), *patterns],
                       cwd=args.stage, env=env)
    if r.returncode != 0:
        print(f"py mutation: mutmut exited {r.returncode}", file=sys.stderr)
        return r.returncode
    import fnmatch
    generated = read_results(args.stage)
    results = [x for x in generated if x["room"] in args.rooms
               and any(fnmatch.fnmatch(x["name"], p) for p in patterns)]
    # An entry of equivalent.toml counts only while its mutant makes the change it argues
    # (mutmut renumbers an edited function's mutants): equivalents.py.
    equivalent, stale = checked_equivalents(args.stage, load_equivalent(),
                                            [x["name"] for x in results if x["status"] == "survived"],
                                            [x["name"] for x in generated])
    for x in results:
        if x["status"] == "survived" and x["name"] in equivalent:
            x["status"], x["reason"] = "equivalent", equivalent[x["name"]]
        elif x["name"] in stale:
            x["stale_equivalent"] = stale[x["name"]]
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(results, indent=1))
    print(summary(results))
    for name, why in sorted(stale.items()):
        print(f"py mutation: STALE equivalent.toml entry {name} ({why}): counted as survived; "
              "review it (tools/mutation/equivalents.py)", file=sys.stderr)
    print(f"py mutation: {len(results)} mutants in {time.time() - t0:.0f} s")
    missed = [x["name"] for x in results if x["name"] in fixed and x["status"] not in ("killed", "timeout")]
    for n in missed:
        print(f"py mutation: {n} of the fixed sample is not detected")
    if missed:
        return 1
    if args.min_score is not None:
        rooms = tally(results)
        if args.pooled and rooms:
            rooms = {"+".join(rooms): {k: sum(t[k] for t in rooms.values()) for k in next(iter(rooms.values()))}}
        bad = {room: score(t) for room, t in rooms.items() if score(t) < args.min_score}
        for room, s in bad.items():
            print(f"py mutation: {room} scores {s:.1%}, below {args.min_score:.0%}")
        return 1 if bad else 0
    return 0


if __name__ == "__main__":
    sys.exit(main())
