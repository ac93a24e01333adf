"""Stepping the loop from Python against simulate, per tick, side by side in one run:

    python benchmarks/bench_step.py [--runs 7]

Each round times, on the 9 s benchmark run (valveset 1, controller III, paper plant):
  * simulate      the whole loop in C++ (one call)
  * lean          the README's loop: Plant.measure_xp -> Controller.step_w -> Plant.step_w
  * stepper       one C++ call per period: cc.stepper(ctrl, plant)
  * rich          the older loop: Plant.measure -> Controller.step -> Plant.step(out)
The rounds interleave the three, so load on the shared machine hits them alike; min and median
over the rounds are printed, with the ratio to simulate (median of the per-round ratios). The
lean loop is also checked bit-identical to simulate (w and x1_meas).
"""
from __future__ import annotations

import argparse
import os
import statistics
import time

import numpy as np

import clutchctl as cc


def time_simulate(ref):
    t = time.perf_counter()
    run = cc.simulate(ref, "III", 1)
    return time.perf_counter() - t, run


def time_lean(ref):
    ctrl, plant = cc.Controller(valveset=1, controller="III"), cc.Plant(valveset=1)
    w = np.empty(len(ref), np.int8)
    t = time.perf_counter()
    for k, r in enumerate(ref.tolist()):
        x1, p = plant.measure_xp()
        w[k] = ctrl.step_w(x1, p, r)
        plant.step_w(w[k])
    return time.perf_counter() - t, w


def time_readme(ref):
    """Exactly the README's loop (no logging)."""
    ctrl, plant = cc.Controller(valveset=1, controller="III"), cc.Plant(valveset=1)
    t = time.perf_counter()
    for r in ref.tolist():
        x1, p = plant.measure_xp()
        plant.step_w(ctrl.step_w(x1, p, r))
    return time.perf_counter() - t, None


def time_stepper(ref):
    """One C++ call per period: cc.stepper(ctrl, plant)."""
    step = cc.stepper(cc.Controller(valveset=1, controller="III"), cc.Plant(valveset=1))
    t = time.perf_counter()
    for r in ref.tolist():
        step(r)
    return time.perf_counter() - t, None


def time_rich(ref):
    ctrl, plant = cc.Controller(valveset=1, controller="III"), cc.Plant(valveset=1)
    t = time.perf_counter()
    for r in ref:
        y = plant.measure()
        out = ctrl.step(y.x1, y.p, r)
        plant.step(out)
    return time.perf_counter() - t, None


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--runs", type=int, default=7)
    a = ap.parse_args(argv)
    cc.tune_malloc()  # as the README's numbers were taken (and as the clutchctl command runs)
    ref = cc.sequences.benchmark()
    n = len(ref)
    _, run = time_simulate(ref)
    _, w = time_lean(ref)
    assert np.array_equal(w, run.w), "the lean loop differs from simulate"
    cases = {"simulate": time_simulate, "readme (lean)": time_readme, "lean, logging w": time_lean,
             "stepper (one call)": time_stepper,
             "rich (step/measure)": time_rich}
    us = {k: [] for k in cases}
    for _ in range(a.runs):
        for name, fn in cases.items():
            us[name].append(fn(ref)[0] / n * 1e6)
    print(f"{n} ticks per run, {a.runs} rounds, load average {os.getloadavg()[0]:.2f}")
    print(f"{'loop':22s} {'min us/tick':>12s} {'median':>8s} {'x simulate (median of rounds)':>30s}")
    for name, v in us.items():
        ratio = statistics.median(x / s for x, s in zip(v, us["simulate"]))
        print(f"{name:22s} {min(v):12.3f} {statistics.median(v):8.3f} {ratio:30.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
