"""IV seeded from a calibration against IV seeded with the truth, on the evaluation matrix's
truck cells (issue: calibrate, target "IV seeded from the calibration"; results in
docs/CALIBRATION.md).

Each truck cell's clutch is the truck preset with the cell's load error (evaluate.LOADS, both
valvesets: 16 clutches). Each is calibrated as a bench would: the plan (120 s) run under IV with
a regulated supply (tank off) and sensor noise 5 um / 200 Pa, recorded as a run file. Then every
truck cell of that clutch (noise seeds 1-3 x the five sequences, the matrix's own plant with its
tank) is run twice: IV believing the calibration (controller_params(belief=Calibration)) and IV
believing the true clutch (belief=the cell's PlantParams). The columns of docs/CONTROL.md are
compared per belief; "noise" is the spread of the truth-seeded column over the three noise seeds.

    python benchmarks/bench_calibrate_matrix.py [--json out.json]
"""
from __future__ import annotations

import argparse
import json
import sys
import time

import numpy as np

import clutchctl as cc
from clutchctl import evaluate as ev
from clutchctl.calibration import calibrate, fit, plan

COLUMNS = ("pass_rate", "end_error_max_mm", "end_error_median_mm", "limit_cycle_max_mm", "openings_per_4s5",
           "air_per_4s5_g")


def summarise(rows):
    met = sum(r["engage_met"] for r in rows)
    steps = sum(r["engage_steps"] for r in rows)
    return {"pass_rate": met / steps if steps else float("nan"),
            "end_error_max_mm": float(np.nanmax([r["end_error_max_mm"] for r in rows])),
            "end_error_median_mm": float(np.nanmedian([r["end_error_median_mm"] for r in rows])),
            "limit_cycle_max_mm": float(np.nanmax([r["limit_cycle_max_mm"] for r in rows])),
            "openings_per_4s5": float(np.mean([r["openings_per_4s5"] for r in rows])),
            "air_per_4s5_g": float(np.mean([r["air_per_4s5_g"] for r in rows]))}


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--json", default=None)
    ap.add_argument("--valvesets", type=int, nargs="+", default=[1, 2])
    args = ap.parse_args()
    rows = {"calibrated": [], "truth": []}
    by_seed = {s: [] for s in ev.SEEDS}
    cal_s = []
    for vs in args.valvesets:
        ref = plan.plan_reference(vs, 120.0)
        for load in ev.LOADS:
            bench = ev.plant_for("truck", vs, load, 7)
            bench.supply_tank.enabled = False
            run = cc.simulate(ref, "IV", vs, plant=bench)
            t = time.perf_counter()
            cal = calibrate(run, vs)
            cal_s.append(time.perf_counter() - t)
            for seed in ev.SEEDS:
                for seq in ev.SEQUENCES:
                    pp = ev.plant_for("truck", vs, load, seed)
                    r_ref = ev.reference(seq)
                    for tag, belief in (("calibrated", cal), ("truth", pp)):
                        cp = cc.controller_params(vs, "IV", belief=belief)
                        m = ev.cell_metrics(cc.simulate(r_ref, cp, plant=pp))
                        rows[tag].append(m)
                        if tag == "truth":
                            by_seed[seed].append(m)
            print(f"valveset {vs}, {load}: calibrated in {cal_s[-1]:.1f} s", flush=True)
    out = {tag: summarise(r) for tag, r in rows.items()}
    spread = {c: float(np.ptp([summarise(by_seed[s])[c] for s in ev.SEEDS])) for c in COLUMNS}
    print(f"{'column':22s} {'calibrated':>12s} {'truth':>12s} {'seed spread':>12s}")
    for c in COLUMNS:
        print(f"{c:22s} {out['calibrated'][c]:12.4f} {out['truth'][c]:12.4f} {spread[c]:12.4f}")
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"summary": out, "seed_spread": spread, "cells": len(rows["truth"]),
                       "calibration_s": cal_s}, f, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
