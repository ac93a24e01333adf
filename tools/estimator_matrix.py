"""IV's rest estimators against each other (issue 21, section 2): the evaluation matrix's metrics
and targets for IV with RobustParams overrides, plus the cells whose load estimate touched a bound
of load_range at any period.

    .venv/bin/python tools/estimator_matrix.py --set tuning  --variant rls --variant s32
    .venv/bin/python tools/estimator_matrix.py --set eval    --variant rls --variant s32
    .venv/bin/python tools/estimator_matrix.py --set tuning-changing --variant rls --variant s32

Sets: tuning (random 1001-1005 x noise seeds 101/102, the earlier rounds' tuning matrix), eval
(the evaluation matrix's sequences and seeds, evaluate.FULL's constant part), tuning-changing
(the tuning matrix's changing plant: wear 1001, sag 1001 x seeds 101/102, nominal load). A variant
is a name of VARIANTS.
"""
import argparse
import math
import sys

import numpy as np

import clutchctl as cc
from clutchctl import _core, batch, evaluate

# name -> RobustParams overrides
VARIANTS = {
    "rls": {},
    "cl8": {"rest_stack": 8, "prior_weight": 1.0},
    "cl8w01": {"rest_stack": 8, "prior_weight": 0.1},
    "cl8w001": {"rest_stack": 8, "prior_weight": 0.01},
    "cl6": {"rest_stack": 6, "prior_weight": 1.0},
    "cl12": {"rest_stack": 12, "prior_weight": 1.0},
    "cl16": {"rest_stack": 16, "prior_weight": 1.0},
    "cl12w03": {"rest_stack": 12, "prior_weight": 0.3},
    "cl16w03": {"rest_stack": 16, "prior_weight": 0.3},
    # Round 8 (eq (IV.10) as it is now): the stack of 32, aged by `forgetting`.
    "s32": {"rest_stack": 32, "prior_weight": 1.0},
}

SETS = {
    "tuning": dict(seeds=(101, 102), sequences=tuple(f"random {s}" for s in range(1001, 1006))),
    "eval": dict(seeds=evaluate.SEEDS, sequences=evaluate.SEQUENCES),
    "tuning-changing": dict(loads=("nominal",), seeds=evaluate.TUNING_SEEDS,
                            sequences=evaluate.TUNING_CHANGING_SEQUENCES),
}


def worker(case):
    vs, plant, name = int(case["valveset"]), str(case["plant"]), str(case["controller"])
    cp = evaluate.controller_for("II" if name == "II" else "IV", vs, plant)
    if name != "II":
        for k, v in VARIANTS[name.partition(":")[2]].items():
            setattr(cp.robust, k, v)
    pp = evaluate.plant_for(plant, vs, str(case["load"]), int(case["seed"]))
    seq = str(case["sequence"])
    run = cc.simulate(evaluate.reference(seq), cp, plant=pp, changes=evaluate.changes(seq))
    out = evaluate.cell_metrics(run)
    out.update(evaluate.feasibility(case, run))
    at_bound = 0.0
    if name != "II":
        lo, hi = _core.load_range(cp.model, cp.robust)
        for key in ("Kl", "Ml", "Ll", "Fc"):
            v = np.asarray(getattr(run, key + "_hat"))
            l, h = getattr(lo, key), getattr(hi, key)
            tol = 1e-9 * max(abs(h), 1.0)
            # Fc's lower bound 0 is the frictionless estimate, not a divergence.
            hit = (v >= h - tol) if key == "Fc" else ((v <= l + tol) | (v >= h - tol))
            at_bound = max(at_bound, float(hit.any()))
    out["at_bound"] = at_bound
    return out


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--set", choices=SETS, default="tuning")
    ap.add_argument("--variant", action="append", choices=VARIANTS, required=True)
    ap.add_argument("--plants", nargs="*", default=list(evaluate.PLANTS))
    ap.add_argument("--workers", type=int, default=2)
    a = ap.parse_args(argv)
    names = ("II",) + tuple(f"IV:{v}" for v in a.variant)
    m = evaluate.Matrix(plants=tuple(a.plants), controllers=names, **SETS[a.set])
    table = batch.run_batch(m.cases(), max_workers=a.workers, progress=False, worker=worker)
    for name in names[1:]:
        rows = table[table["controller"] == name]
        print(f"== {name} ({a.set}, {len(rows)} cells)")
        for plant in a.plants:
            r = rows[rows["plant"] == plant]
            eng = r["engage_steps"] > 0
            print(f"  {plant:9s} pass {int(r['engage_met'].sum())}/{int(r['engage_steps'].sum())}"
                  f" worst end {np.nanmax(r['end_error_max_mm'][eng]):.3f} mm"
                  f" cells>0.1mm {int((r['end_error_max_mm'][eng] > 0.1).sum())}"
                  f" lc {np.nanmax(r['limit_cycle_engage_mm'][eng]):.3f} mm"
                  f" open {np.mean(r['openings_per_4s5']):.1f} at_bound {int(r['at_bound'].sum())}")
        for t in evaluate.check_targets(table, controller=name, baseline="II"):
            print(f"  {t.name}: {t.measured} ({'yes' if t.met else 'NO'})")
        print(f"  cells with the estimate on a bound: {int(rows['at_bound'].sum())}/{len(rows)}")
        bad = rows[rows["at_bound"] > 0]
        for r in bad[:8]:
            print("    ", evaluate.cell_label(r))
    return 0


if __name__ == "__main__":
    sys.exit(main())
