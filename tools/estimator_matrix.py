"""IV's rest estimators against each other (issue 21, section 2): the evaluation matrix's metrics
and targets for IV with RobustParams overrides, plus the cells whose load estimate touched a bound
of load_range at any period.

    .venv/bin/python tools/estimator_matrix.py --set tuning  --variant rls --variant s32
    .venv/bin/python tools/estimator_matrix.py --set eval    --variant rls --variant s32
    .venv/bin/python tools/estimator_matrix.py --set tuning-changing --variant rls --variant s32
    .venv/bin/python tools/estimator_matrix.py --set tuning --variant rls --cycles

--cycles: instead of the table, every engage-area step whose limit cycle (peak-to-peak of x1 over
the last 200 ms, or the last half of a shorter dwell: clutchctl.metrics) exceeds 0.2 mm, sorted
into what moved the piston inside that window (docs/CONTROL.md, round 9). --first-pulse: per band,
the engage-area steps whose first fine pulse started from within it, and how their end error and
limit cycle came out (what a rule "no fine pulse from within the band" could gain at most).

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
from clutchctl import _core, batch, evaluate, metrics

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
    # Round 9: Hold re-plans only once its rest moved (hold_wake), after a grace (hold_grace).
    "hw20": {"hold_wake": 20e-6},
    "hw20g100": {"hold_wake": 20e-6, "hold_grace": 0.1},
    "hw20g200": {"hold_wake": 20e-6, "hold_grace": 0.2},
    "hw20g300": {"hold_wake": 20e-6, "hold_grace": 0.3},
    "hw20g050": {"hold_wake": 20e-6, "hold_grace": 0.05},
    "hw20g150": {"hold_wake": 20e-6, "hold_grace": 0.15},
    "hw10g100": {"hold_wake": 10e-6, "hold_grace": 0.1},
    "hw40g100": {"hold_wake": 40e-6, "hold_grace": 0.1},
    "s32hw20g100": {"rest_stack": 32, "prior_weight": 1.0, "hold_wake": 20e-6, "hold_grace": 0.1},
    # Round 9: existing parameters against the limit cycle (each costs end error).
    "pr04": {"pair_reach": 0.4e-3},
    "pr06": {"pair_reach": 0.6e-3},
    "mf4": {"max_fine_pulses": 4},
    "rw8": {"rest_window": 8},
    "rw6": {"rest_window": 6},
}

SETS = {
    "tuning": dict(seeds=(101, 102), sequences=tuple(f"random {s}" for s in range(1001, 1006))),
    "eval": dict(seeds=evaluate.SEEDS, sequences=evaluate.SEQUENCES),
    "tuning-changing": dict(loads=("nominal",), seeds=evaluate.TUNING_SEEDS,
                            sequences=evaluate.TUNING_CHANGING_SEQUENCES),
}


def simulate(case):
    """(controller params, run) of one cell: II, or IV with the cell's variant ("IV:<variant>")."""
    vs, plant, name = int(case["valveset"]), str(case["plant"]), str(case["controller"])
    cp = evaluate.controller_for("II" if name == "II" else "IV", vs, plant)
    if name != "II":
        for k, v in VARIANTS[name.partition(":")[2]].items():
            setattr(cp.robust, k, v)
    pp = evaluate.plant_for(plant, vs, str(case["load"]), int(case["seed"]))
    seq = str(case["sequence"])
    return cp, cc.simulate(evaluate.reference(seq), cp, plant=pp, changes=evaluate.changes(seq))


def worker(case):
    name = str(case["controller"])
    cp, run = simulate(case)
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


CYCLE_MM = 0.2  # issue 21's limit-cycle target
END_FINE_MM = 0.1  # issue 21's "within 0.1 mm on 99 % of the steps"


def cycle_steps(case):
    """IV's engage-area steps of one cell whose limit cycle exceeds CYCLE_MM, each with what
    happened inside its measurement window."""
    plant = str(case["plant"])
    _, run = simulate(case)
    x1, w = np.asarray(run.x1), np.asarray(run.w)
    n_win = int(round(metrics.CYCLE_WINDOW / metrics.PERIOD))
    out = []
    for s in metrics.step_metrics(run):
        if not s.in_engage_area or not s.limit_cycle_mm > CYCLE_MM:
            continue
        a, b = int(round(s.t_start / metrics.PERIOD)), int(round(s.t_end / metrics.PERIOD))
        w0 = max(a + (b - a) // 2, b - n_win)  # the metric's window (a jump: no ramp)
        e0 = (x1[w0] - s.ref_mm * 1e-3) * 1e3
        acts = np.flatnonzero(w[a:b] != 0)
        if abs(e0) > 0.2:
            kind = "approach unfinished (|e| > 0.2 mm as the window opens)"
        elif np.any(w[w0:b] != 0):
            kind = "a correction started inside the window from within 0.2 mm"
        else:
            kind = "no valve action in the window (creep, stick-slip)"
        out.append(dict(label=evaluate.cell_label(case), step=f"{s.from_mm:.2f} -> {s.ref_mm:.2f} mm",
                        dwell=(b - a) * metrics.PERIOD, window=(w0 - a) * metrics.PERIOD, e0=e0,
                        last=(acts[-1] * metrics.PERIOD) if acts.size else math.nan,
                        lc=s.limit_cycle_mm, end=s.end_error_mm, kind=kind, plant=plant))
    return out


FIRST_BANDS_MM = (0.1, 0.12, 0.15, 0.2)


def first_pulses(case):
    """(error at the first fine pulse [mm] or nan, end error [mm], limit cycle [mm]) of each
    engage-area step of one constant-plant cell."""
    _, run = simulate(case)  # a constant-plant cell: no changes
    x1, w, mode = np.asarray(run.x1), np.asarray(run.w), np.asarray(run.iv_mode)
    pulse = int(_core.RobustMode.PULSE)
    out = []
    for s in metrics.step_metrics(run):
        if not s.in_engage_area:
            continue
        a, b = int(round(s.t_start / metrics.PERIOD)), int(round(s.t_end / metrics.PERIOD))
        k = np.flatnonzero((mode[a:b] == pulse) & (w[a:b] != 0))
        e1 = abs(x1[a + k[0]] - s.ref_mm * 1e-3) * 1e3 if k.size else math.nan
        out.append((e1, s.end_error_mm, s.limit_cycle_mm))
    return out


def print_first_pulses(cases, workers):
    from concurrent.futures import ProcessPoolExecutor
    with ProcessPoolExecutor(workers) as ex:
        steps = [s for part in ex.map(first_pulses, cases, chunksize=8) for s in part]
    print(f"engage-area steps: {len(steps)}")
    for band in FIRST_BANDS_MM:
        hit = [s for s in steps if s[0] <= band]
        print(f"  first fine pulse from within {band} mm: {len(hit)} steps; of them ending within "
              f"{END_FINE_MM} mm though it started outside {sum(1 for e, end, _ in hit if end <= END_FINE_MM < e)}, "
              f"ending outside though it started within {sum(1 for e, end, _ in hit if e <= END_FINE_MM < end)}, "
              f"limit cycle above {CYCLE_MM} mm {sum(1 for _, _, lc in hit if lc > CYCLE_MM)}")


def print_cycles(cases, workers):
    from concurrent.futures import ProcessPoolExecutor
    with ProcessPoolExecutor(workers) as ex:
        steps = [s for part in ex.map(cycle_steps, cases, chunksize=8) for s in part]
    print(f"engage-area steps with a limit cycle above {CYCLE_MM} mm: {len(steps)}")
    for kind in sorted({s["kind"] for s in steps}):
        k = [s for s in steps if s["kind"] == kind]
        plants = {p: sum(1 for s in k if s["plant"] == p) for p in evaluate.PLANTS}
        print(f"  {kind}: {len(k)} (above 0.5 mm {sum(s['lc'] > 0.5 for s in k)}, in dwells of 0.5 s or more "
              f"{sum(s['dwell'] >= 0.5 for s in k)}), worst "
              f"{max(s['lc'] for s in k):.3f} mm, dwell median {np.median([s['dwell'] for s in k]):.3f} s, {plants}")
    for s in sorted(steps, key=lambda s: -s["lc"])[:12]:
        print(f"    {s['lc']:.3f} mm  {s['label']}, {s['step']}: dwell {s['dwell']:.3f} s, window from "
              f"{s['window']:.3f} s at e {s['e0']:+.3f} mm, last valve command {s['last']:.3f} s, end {s['end']:.3f} mm")


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--set", choices=SETS, default="tuning")
    ap.add_argument("--variant", action="append", choices=VARIANTS, required=True)
    ap.add_argument("--plants", nargs="*", default=list(evaluate.PLANTS))
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--cycles", action="store_true", help="the limit cycles above 0.2 mm, sorted by cause")
    ap.add_argument("--first-pulse", action="store_true", help="the steps by the error their first fine pulse started from")
    a = ap.parse_args(argv)
    names = ("II",) + tuple(f"IV:{v}" for v in a.variant)
    m = evaluate.Matrix(plants=tuple(a.plants), controllers=names, **SETS[a.set])
    if a.first_pulse:
        if a.set == "tuning-changing":
            ap.error("--first-pulse: the constant-plant sets only")
        for name in names[1:]:
            print(f"== {name} ({a.set}, plants {', '.join(a.plants)})")
            print_first_pulses([c for c in m.cases() if c["controller"] == name], a.workers)
        return 0
    if a.cycles:
        for name in names[1:]:
            print(f"== {name} ({a.set})")
            print_cycles([c for c in m.cases() if c["controller"] == name], a.workers)
        return 0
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
