#!/usr/bin/env python3
"""Runs the SocketCAN VM tests N times beside a CPU hog and records pass/fail and durations
(issue 10, item 8: the VM tests must pass with the cores loaded).

    .venv/bin/python tools/vm_stress.py --runs 10 [--hogs 2] [--out runs.jsonl] [-- PYTEST_ARGS]

The hog is `stress-ng --cpu N` when Debian's stress-ng is installed, else N Python busy loops
(one per core by default). Each run is `python -m pytest tests/python/test_socketcan_vm.py`
(or the PYTEST_ARGS given after --); one JSON line per run goes to --out: pass/fail, wall time,
the scenarios' own time (from the test's printout), the load average at the start, and the
failing test's last lines. A summary ends the run. The hog processes are this script's own and
are stopped at the end (or on Ctrl-C).
"""
from __future__ import annotations

import argparse
import json
import os
import pathlib
import re
import shutil
import signal
import subprocess
import sys
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]
DEFAULT_TESTS = ["tests/python/test_socketcan_vm.py"]


def start_hogs(n: int) -> list[subprocess.Popen]:
    if n <= 0:
        return []
    if shutil.which("stress-ng"):
        return [subprocess.Popen(["stress-ng", "--cpu", str(n), "--quiet"], stdout=subprocess.DEVNULL,
                                 stderr=subprocess.DEVNULL, start_new_session=True)]
    return [subprocess.Popen([sys.executable, "-c", "while True: pass"], start_new_session=True)
            for _ in range(n)]


def stop_hogs(hogs: list[subprocess.Popen]) -> None:
    for p in hogs:
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGTERM)  # its own session: stress-ng's workers too
    for p in hogs:
        try:
            p.wait(10)
        except subprocess.TimeoutExpired:
            os.killpg(p.pid, signal.SIGKILL)
            p.wait()


def stop_tree(p: subprocess.Popen) -> None:
    """SIGTERM first: tools/vm/vmrun then stops its QEMU guest (which runs in a session of its
    own), then SIGKILL what is left of the group."""
    if p.poll() is not None:
        return
    os.killpg(p.pid, signal.SIGTERM)
    try:
        p.wait(15)
    except subprocess.TimeoutExpired:
        os.killpg(p.pid, signal.SIGKILL)
        p.wait()


def one_run(k: int, tests: list[str], timeout: float) -> dict:
    load = os.getloadavg()[0]
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True,
                            text=True).stdout.strip()
    t0 = time.monotonic()
    # Its own session, so that stopping this script stops pytest and the guest it started too;
    # its own basetemp: pytest removes all but the newest 3 of /tmp/pytest-of-<user>/pytest-N,
    # so other pytest sessions on a shared machine would delete a running test's artifacts.
    base = ROOT / "build" / "vm_stress" / f"run-{k}"
    base.parent.mkdir(parents=True, exist_ok=True)
    p = subprocess.Popen([sys.executable, "-m", "pytest", "-q", "-s", "-p", "no:cacheprovider",
                          f"--basetemp={base}", *tests],
                         cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                         start_new_session=True)
    try:
        out, _ = p.communicate(timeout=timeout)
        rc = p.returncode
    except subprocess.TimeoutExpired:
        stop_tree(p)
        out, _ = p.communicate()
        rc, out = -1, out + f"\n(timed out after {timeout:.0f} s)"
    finally:
        stop_tree(p)
    wall = time.monotonic() - t0
    m = re.search(r"scenarios ([0-9.]+) s", out)
    sc = re.search(r"time scale (\d+)", out)
    summary = re.findall(r"^(?:=+ )?(\d+ (?:passed|failed).*?)(?: =+)?$", out, re.M)
    failed = re.findall(r"^FAILED (\S+)", out, re.M)
    return {"run": k, "commit": commit, "passed": rc == 0, "rc": rc, "wall_s": round(wall, 1),
            "scenarios_s": float(m.group(1)) if m else None, "time_scale": int(sc.group(1)) if sc else None,
            "load_at_start": round(load, 2), "pytest": summary[-1] if summary else "", "failed": failed,
            "calibration": re.findall(r"^calibration: .*$", out, re.M), "tail": "" if rc == 0 else out[-6000:]}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", type=int, default=10)
    ap.add_argument("--hogs", type=int, default=os.cpu_count() or 2, help="busy processes (default: one per core)")
    ap.add_argument("--out", default=str(ROOT / "build" / "vm_stress.jsonl"))
    ap.add_argument("--timeout", type=float, default=1200.0, help="per run [s]")
    ap.add_argument("pytest_args", nargs="*", help="after --: what pytest runs (default: the VM tests)")
    a = ap.parse_args()
    if a.runs < 1 or a.hogs < 0:
        ap.error("--runs must be >= 1 and --hogs >= 0")
    tests = a.pytest_args or DEFAULT_TESTS
    out = pathlib.Path(a.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    env_note = "stress-ng" if shutil.which("stress-ng") else "python busy loops"
    print(f"{a.runs} runs of {' '.join(tests)} beside {a.hogs} {env_note}; results to {out}", flush=True)
    hogs = start_hogs(a.hogs)
    results = []
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))  # through `finally`: the hogs stop
    try:
        with out.open("a", encoding="utf-8") as f:
            for k in range(1, a.runs + 1):
                r = one_run(k, tests, a.timeout)
                r["hogs"] = a.hogs
                results.append(r)
                f.write(json.dumps(r) + "\n")
                f.flush()
                print(f"run {k}: {'PASS' if r['passed'] else 'FAIL'} in {r['wall_s']} s (time scale "
                      f"{r['time_scale']}, scenarios {r['scenarios_s']} s, load {r['load_at_start']}) "
                      f"{r['pytest']} {' '.join(r['failed'])}", flush=True)
    finally:
        stop_hogs(hogs)
    walls = [r["wall_s"] for r in results]
    passed = sum(r["passed"] for r in results)
    print(f"{passed}/{len(results)} passed; wall time min {min(walls)} s, max {max(walls)} s, "
          f"mean {sum(walls) / len(walls):.1f} s", flush=True)
    return 0 if passed == len(results) else 1


if __name__ == "__main__":
    sys.exit(main())
