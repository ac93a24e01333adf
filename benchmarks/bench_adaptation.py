"""Issue 21's estimator target, measured: from a clutch +-25 % off the preset in Kl, Ml or Ll
(one at a time, and all three together), after how many engage-area dwells the equilibrium
pressure of IV's load estimate is within 2 % of the clutch's over 3-7 mm, and whether it stays
there.

    .venv/bin/python benchmarks/bench_adaptation.py [--dwells 15] [--seeds 1 2 3] [--json FILE]

The reference: 0.5 s dwells at 7, 5, 4, 3, 6 mm, repeated (`tests/cpp/test_robust.cpp`'s
engage_dwells); the plants: realistic and truck, valvesets 1 and 2, with the evaluation
matrix's sensor noise (x1 5 um, p 200 Pa; the truck quantises on top). The error after dwell k
is max over x1 = 3, 4, 5, 6, 7 mm of |p_eq(estimate) - p_eq(clutch)| / p_eq(clutch), p_eq =
P0 + fl(x1) / A, read at the dwell's last period. "Dwells" is the first dwell from which the
error stays within 2 % to the end of the run (- if it never settles there); "worst after 5" is
the largest error over dwells 5 to the end. Each estimator: the stack of eq (IV.10)
(`robust.rest_stack` = 32), and IV's default, the RLS (`rest_stack` = 0), beside it.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
from concurrent.futures import ProcessPoolExecutor

import numpy as np

import clutchctl as cc
from clutchctl import evaluate

TARGETS = (7e-3, 5e-3, 4e-3, 3e-3, 6e-3)
DWELL = 500  # periods of 1 ms
SCALES = ((0.75, 1, 1), (1.25, 1, 1), (1, 0.75, 1), (1, 1.25, 1), (1, 1, 0.75), (1, 1, 1.25),
          (0.75, 1.25, 0.75), (1.25, 0.75, 1.25))
ESTIMATORS = {"stack": {"rest_stack": 32}, "rls": {"rest_stack": 0}}
LIMIT = 0.02
BY = 5  # the target: within 2 % after at most 5 dwells, and staying there


def reference(n_dwells: int) -> np.ndarray:
    return np.concatenate([np.full(DWELL, TARGETS[d % len(TARGETS)]) for d in range(n_dwells)])


def p_eq(m, Kl, Ml, Ll, x1):
    return m.P0 + (Kl * (1.0 - math.exp(-Ll * x1)) - Ml * x1) / m.A


def errors(case) -> list:
    """The worst relative error of p_eq over 3-7 mm at the end of each dwell."""
    vs, plant, seed, scale, est, n = case
    cp = evaluate.controller_for("IV", vs, plant)
    for k, v in ESTIMATORS[est].items():
        setattr(cp.robust, k, v)
    m0 = cp.model  # the preset: what IV starts from
    pp = evaluate.plant_for(plant, vs, "nominal", seed)
    pp.model.Kl, pp.model.Ml, pp.model.Ll = m0.Kl * scale[0], m0.Ml * scale[1], m0.Ll * scale[2]
    run = cc.simulate(reference(n), cp, plant=pp, signals=("t", "Kl_hat", "Ml_hat", "Ll_hat"))
    m = pp.model
    out = []
    for d in range(n):
        k = (d + 1) * DWELL - 1
        Kl, Ml, Ll = float(run.Kl_hat[k]), float(run.Ml_hat[k]), float(run.Ll_hat[k])
        out.append(max(abs(p_eq(m, Kl, Ml, Ll, x) - p_eq(m, m.Kl, m.Ml, m.Ll, x)) / p_eq(m, m.Kl, m.Ml, m.Ll, x)
                       for x in (3e-3, 4e-3, 5e-3, 6e-3, 7e-3)))
    return out


def dwells_to(errs: list, limit: float = LIMIT) -> int:
    """The first dwell (1-based) from which every error is within limit; 0: never."""
    first = 0
    for d, e in enumerate(errs):
        if e > limit:
            first = 0
        elif first == 0:
            first = d + 1
    return first


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--dwells", type=int, default=15)
    ap.add_argument("--seeds", type=int, nargs="*", default=[1, 2, 3])
    ap.add_argument("--plants", nargs="*", default=["realistic", "truck"])
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--json", help="every case's errors per dwell, to this file")
    a = ap.parse_args(argv)
    cases = [(vs, plant, seed, s, est, a.dwells) for plant in a.plants for vs in (1, 2) for s in SCALES
             for seed in a.seeds for est in ESTIMATORS]
    with ProcessPoolExecutor(a.workers) as ex:
        errs = list(ex.map(errors, cases, chunksize=4))
    rows = []
    for c, e in zip(cases, errs):
        rows.append(dict(valveset=c[0], plant=c[1], seed=c[2], Kl=c[3][0], Ml=c[3][1], Ll=c[3][2], estimator=c[4],
                         errors=e, dwells=dwells_to(e), worst_after_5=max(e[BY - 1:])))
    print(f"{'plant':9s} {'vs':2s} {'Kl':>4s} {'Ml':>4s} {'Ll':>4s} | " +
          " | ".join(f"{est}: dwells per seed, worst after {BY}" for est in ESTIMATORS))
    for plant in a.plants:
        for vs in (1, 2):
            for s in SCALES:
                cells = []
                for est in ESTIMATORS:
                    r = [x for x in rows if x["plant"] == plant and x["valveset"] == vs and x["estimator"] == est
                         and (x["Kl"], x["Ml"], x["Ll"]) == s]
                    cells.append(" ".join(str(x["dwells"] or "-") for x in r) +
                                 f", {100 * max(x['worst_after_5'] for x in r):.2f} %")
                print(f"{plant:9s} {vs:2d} {s[0]:4.2f} {s[1]:4.2f} {s[2]:4.2f} | " + " | ".join(f"{c:30s}" for c in cells))
    print()
    for est in ESTIMATORS:
        for plant in a.plants:
            r = [x for x in rows if x["estimator"] == est and x["plant"] == plant]
            met = sum(1 <= x["dwells"] <= BY for x in r)
            print(f"{est:8s} {plant:9s}: within 2 % after <= {BY} dwells and staying there in {met}/{len(r)} cases;"
                  f" worst error after dwell {BY} {100 * max(x['worst_after_5'] for x in r):.2f} %,"
                  f" median {100 * float(np.median([x['worst_after_5'] for x in r])):.2f} %")
    if a.json:
        with open(a.json, "w") as f:
            json.dump(rows, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
