"""False alarms of clutchd's monitors over the whole evaluation matrix (docs/SAFETY.md, "False
alarms over the evaluation matrix"): every cell of `clutchctl evaluate`'s FULL matrix (the
constant cells and issue 21's wear and supply-sag cells) through the controller node and the
plant twin (clutchctl.evaluate.false_alarms.run_cell: one C++ call per cell), counting every trip
per monitor: false (the real piston within 2 mm of its target) or a real loss of tracking.

    nice .venv/bin/python benchmarks/false_alarms.py --json false_alarms.json [--workers 2] [--part changing]
        [--every 10: the changing cells and every 10th constant cell]
        [--controller II ...: those controllers' cells only] [--config clutchd.toml: the monitors'
        settings from clutchd's configuration file instead of its defaults, to measure a trade]
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from functools import partial

from clutchctl import _core
from clutchctl.evaluate import matrix
from clutchctl.evaluate.false_alarms import MONITORS, run_cell

PARTS = {"all": matrix.FULL, "constant": matrix.FULL_CONSTANT, "changing": matrix.CHANGING}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--part", choices=sorted(PARTS), default="all")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--json", help="write every cell's result here")
    ap.add_argument("--limit", type=int, default=0, help="the first N cells only (a quick look)")
    ap.add_argument("--every", type=int, default=1,
                    help="of the constant cells every Nth only (the changing cells all); 1: the whole matrix")
    ap.add_argument("--controller", nargs="+", help="only these controllers' cells (e.g. II IV)")
    ap.add_argument("--config", help="clutchd TOML whose settings the controller node runs (default: clutchd's defaults)")
    a = ap.parse_args()
    config_text = ""
    if a.config:
        try:
            with open(a.config, encoding="utf-8") as f:
                config_text = f.read()
            _core.node.parse_config(config_text, a.config)  # its errors before any cell runs
        except (OSError, ValueError) as e:
            print(f"false_alarms.py: {e}", file=sys.stderr)
            return 2
    cases = PARTS[a.part].cases()
    if a.controller:
        known = sorted({str(c["controller"]) for c in cases})
        if bad := [c for c in a.controller if c not in known]:
            print(f"false_alarms.py: no cells of controller {', '.join(bad)} (the matrix has {', '.join(known)})", file=sys.stderr)
            return 2
        cases = [c for c in cases if str(c["controller"]) in a.controller]
    # The long wear cells first, so that the pool's two workers finish together.
    cases.sort(key=lambda c: not matrix.is_changing(str(c["sequence"])))
    changing = [c for c in cases if matrix.is_changing(str(c["sequence"]))]
    cases = changing + [c for c in cases if not matrix.is_changing(str(c["sequence"]))][:: max(1, a.every)]
    if a.limit:
        cases = cases[: a.limit]
    t0, c0 = time.perf_counter(), os.times()
    with ProcessPoolExecutor(max_workers=a.workers) as ex:
        results = list(ex.map(partial(run_cell, config_text=config_text), cases, chunksize=4))
    wall = time.perf_counter() - t0
    c1 = os.times()
    cpu = (c1.children_user + c1.children_system) - (c0.children_user + c0.children_system)
    false = {m: sum(r[f"false_{m}"] for r in results) for m in MONITORS}
    losses = sum(r["losses"] for r in results)
    ticks = sum(r["ticks"] for r in results)
    summary = {
        "cells": len(results), "every": a.every, "part": a.part, "controllers": a.controller or "all",
        "config": a.config or "clutchd's defaults", "simulated_h": ticks / 3.6e6, "false_trips": false, "real_losses": losses,
        "unlogged_trips": sum(r["unlogged"] for r in results),
        "max_tracking_ratio": max(r["max_tracking_ratio"] for r in results),
        "max_creep_ratio_without_trips": max((r["max_creep_ratio"] for r in results if r["trips"] == 0), default=0.0),
        "max_force_ratio_without_trips": max((r["max_force_ratio"] for r in results if r["trips"] == 0), default=0.0),
        "max_drift_ratio": max(r["max_drift_ratio"] for r in results),
        "wall_s": wall, "worker_cpu_s": cpu, "workers": a.workers, "machine": platform.platform(),
        "cpus": os.cpu_count(), "load_avg_at_end": os.getloadavg(),
    }
    print(json.dumps(summary, indent=1))
    bad = [dict(case, **{k: r[k] for k in ("trips", "losses", "trip_log")} ) for case, r in zip(cases, results)
           if r["trips"]]
    for b in bad:
        for t in b["trip_log"]:
            print(f"  {b['valveset']} {b['plant']} {b['load']} seed {b['seed']} {b['sequence']} {b['controller']}: "
                  f"{t['monitor']}{' (' + t['rule'] + ')' if t['rule'] else ''} at {t['t_s']:.2f} s, piston {t['x1_mm']:.2f} mm for {t['ref_mm']:.2f} mm, "
                  f"faults 0x{t['faults']:04x}{' (real loss)' if t['loss'] else ' FALSE'}")
    if a.json:
        with open(a.json, "w") as f:
            json.dump({"summary": summary, "cells": [dict(case, **r) for case, r in zip(cases, results)]}, f)
    return 0 if sum(false.values()) == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
