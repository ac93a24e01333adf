"""Calibration against its targets (issue: calibrate; results in docs/CALIBRATION.md).

20 truck clutches drawn off the preset (seeds 2000-2019, never used while the method was
written: it was developed on hand-picked clutches and seed 7): Kl and Ml x0.75-1.25, Ll
x0.8-1.2, Fc x0.6-1.4, Fs/Fc 1.1-1.5, each valve delay and the dead time x0.7-1.3, capacities
x0.85-1.15, V0 x0.9-1.1; sensor noise 5 um and 200 Pa on the truck's ECU quantisation, a
bench's regulated supply (tank off). On each the plan (clutchctl calibrate plan, 120 s) is run
under IV, written as CAN frames through the DBC codec (the log a bench records, E2E and all),
and calibrated. Then, per clutch: the load curve error over 1-16 mm relative to fl(16 mm), the
Fc error, each latency's error (dead time + delay: the split is not observable), the capacity
errors, whether each 95 % interval holds the truth, the fidelity (IV on the calibrated model
against IV on the true clutch on a held-out sequence, MATLAB compare's fit %), an ordinary log's
load curve (30 s of benchmark and random steps under IV, no plan) and the time.

    python benchmarks/bench_calibrate.py [--clutches 20] [--json out.json] [--restarts N] [--quantiser]
        [--design-bootstrap N]
"""
from __future__ import annotations

import argparse
import json
import os
import resource
import sys
import tempfile
import time

import numpy as np

import clutchctl as cc
from clutchctl.calibration import calibrate, fit, plan
from clutchctl.calibration.pipeline import _compare_fit


def draw_clutch(seed: int, valveset: int = 2):
    rng = np.random.default_rng(seed)
    u = rng.uniform
    p = cc.plant_params(valveset, plant="truck", x1_noise=5e-6, p_noise=200.0, seed=seed)
    p.supply_tank.enabled = False
    m = p.model
    m.Kl *= u(0.75, 1.25)
    m.Ml *= u(0.75, 1.25)
    m.Ll *= u(0.8, 1.2)
    m.V0 *= u(0.9, 1.1)
    p.friction.Fc *= u(0.6, 1.4)
    p.friction.Fs = p.friction.Fc * u(1.1, 1.5)
    for a in ("supply_open_delay", "supply_close_delay", "exhaust_open_delay", "exhaust_close_delay", "dead_time"):
        setattr(p, a, getattr(p, a) * u(0.7, 1.3))
    p.umax_supply *= u(0.85, 1.15)
    p.umax_exhaust *= u(0.85, 1.15)
    return p


def can_log(run, path: str) -> None:
    """The run's sensor and valve-command frames as a bench records them (candump -L)."""
    canc, node = cc._core.can, cc._core.node
    ids = node.CanIds()
    lines = []
    ctr_s = ctr_v = 0
    t0 = 1.7e9
    for k in range(len(run.t)):
        t = t0 + k * 1e-3
        s = canc.encode(canc.SensorFrame(float(run.x1_meas[k]), float(run.p_meas[k]), ctr_s))
        v = canc.encode(canc.ValveCmdFrame(bool(run.supply_cmd[k]), bool(run.exhaust_cmd[k]), ctr_v))
        ctr_s, ctr_v = (ctr_s + 1) % 15, (ctr_v + 1) % 15
        lines.append(f"({t:.6f}) vcan0 {ids.sensor:03X}#{s.hex().upper()}")
        lines.append(f"({t + 2e-4:.6f}) vcan0 {ids.valve_cmd:03X}#{v.hex().upper()}")
    with open(path, "w") as f:
        f.write("\n".join(lines) + "\n")


def fl_error(pp, truth) -> float:
    x = np.linspace(1e-3, 16e-3, 151)
    a = fit.fl(x, pp.model.Kl, pp.model.Ml, pp.model.Ll)
    b = fit.fl(x, truth.model.Kl, truth.model.Ml, truth.model.Ll)
    return float(np.max(np.abs(a - b)) / fit.fl(16e-3, truth.model.Kl, truth.model.Ml, truth.model.Ll))


def random_ref(seed: int, seconds: float) -> np.ndarray:
    from clutchctl import sequences
    from clutchctl.evaluate import random_steps
    return sequences.from_steps(random_steps(seed, seconds))


def held_out_reference(seed: int) -> np.ndarray:
    from clutchctl import sequences
    return np.concatenate([sequences.benchmark(), random_ref(seed + 5000, 10.0)])


def one(seed: int, valveset: int, tmp: str, restarts=None, quantiser: bool = False, design: int = 0) -> dict:
    truth = fit.clone(draw_clutch(seed, valveset))
    ref = plan.plan_reference(valveset, 120.0)
    run = cc.simulate(ref, "IV", valveset, plant=truth)
    log = os.path.join(tmp, f"clutch{seed}.log")
    can_log(run, log)
    t = time.perf_counter()
    own0, kids0 = (resource.getrusage(w) for w in (resource.RUSAGE_SELF, resource.RUSAGE_CHILDREN))
    kw = {} if restarts is None else {"restarts": restarts}
    if design:
        kw.update(design_bootstrap=design, plan=ref)
    cal = calibrate(log, valveset, quantiser=quantiser, **kw)
    seconds = time.perf_counter() - t
    own1, kids1 = (resource.getrusage(w) for w in (resource.RUSAGE_SELF, resource.RUSAGE_CHILDREN))
    # CPU seconds (user + system) of this process and of the bootstrap's workers: on a loaded
    # machine the wall time says little; these do not depend on what else runs.
    cpu_own = (own1.ru_utime + own1.ru_stime) - (own0.ru_utime + own0.ru_stime)
    cpu_workers = (kids1.ru_utime + kids1.ru_stime) - (kids0.ru_utime + kids0.ru_stime)
    pp = cal.plant_params
    out = {"seed": seed, "seconds": seconds, "cpu_own_s": cpu_own, "cpu_workers_s": cpu_workers, "fl_error": fl_error(pp, truth),
           "Fc_error_n": pp.friction.Fc - truth.friction.Fc, "Fc_true": truth.friction.Fc,
           "cap_error": {k: getattr(pp, k) / getattr(truth, k) - 1 for k in ("umax_supply", "umax_exhaust")},
           "lat_error_s": {k: fit.get_value(pp, k) - fit.get_value(truth, k) for k in fit.LATENCY_EDGES},
           "covered": {}, "verdicts": {}}
    for n, e in cal.estimates.items():
        if n in fit.PARAMS and e.verdict in ("identified", "weak"):
            tv = fit.get_value(truth, n)
            out["covered"][n] = bool(e.low <= tv <= e.high)
            one_log = cal.fit.get("halfwidth_one_log")
            if one_log is not None:  # the same estimate with the one log's interval (no repeats)
                out.setdefault("covered_one_log", {})[n] = bool(abs(e.value - tv) <= one_log[n])
                out.setdefault("halfwidth_ratio", {})[n] = cal.fit["halfwidth_design"][n] / max(one_log[n], 1e-300)
        out["verdicts"][n] = e.verdict
    # Fidelity: IV on the calibrated model against IV on the true clutch, held-out sequence.
    href = held_out_reference(seed)
    a = cc.simulate(href, "IV", valveset, plant=truth)
    pc = fit.clone(pp)
    pc.x1_noise, pc.p_noise, pc.seed = truth.x1_noise, truth.p_noise, truth.seed
    b = cc.simulate(href, "IV", valveset, plant=pc)
    out["position_fit"] = _compare_fit(a.x1, b.x1)
    out["pressure_fit"] = _compare_fit(a.p, b.p)
    # The same held-out valve commands (IV's on the true clutch) replayed open loop on the
    # calibrated model from the same initial state: the model's fidelity without the closed
    # loop's sensitivity to pulse decisions (informative; the target is the closed-loop one).
    cmd = (np.asarray(a.supply_cmd, np.uint8) | (np.asarray(a.exhaust_cmd, np.uint8) << 1))
    n = len(cmd)
    xo, po = cc._core.run_open_loop(pp, cmd, np.array([0]), np.array([n]), np.array([a.x1[0]]), np.array([a.p[0]]))
    out["openloop_position_fit"] = _compare_fit(a.x1[1:], xo[1:])
    out["openloop_pressure_fit"] = _compare_fit(a.p[1:], po[1:])
    # The comparison's own floor: the true clutch against itself with another noise draw.
    q = fit.clone(truth)
    q.seed = truth.seed + 1
    c = cc.simulate(href, "IV", valveset, plant=q)
    out["floor_position_fit"] = _compare_fit(a.x1, c.x1)
    out["floor_pressure_fit"] = _compare_fit(a.p, c.p)
    # IV's first move on this clutch, believing the calibration against believing the preset.
    first = np.concatenate([np.zeros(300), np.full(1200, 0.005)])
    # calibrated_fc0: the calibration's belief with IV's friction estimate starting at 0, as before
    # the belief carried Fc (robust.friction_init).
    fc0 = cc.controller_params(valveset, "IV", belief=cal)
    fc0.robust.friction_init = 0.0
    for tag, ctl in (("calibrated", cc.controller_params(valveset, "IV", belief=cal)), ("calibrated_fc0", fc0),
                     ("preset", cc.controller_params(valveset, "IV"))):
        r = cc.simulate(first, ctl, plant=truth)
        out[f"first_move_error_{tag}_m"] = float(abs(r.x1[1499] - 0.005))
        k = 300 + int(np.argmax(r.w[300:] != 0))
        stop = k + int(np.argmax(r.w[k:] == 0))
        out[f"first_pulse_error_{tag}_m"] = float(abs(r.x1[stop + 150] - 0.005))
    # An ordinary bench log: 30 s of the benchmark and random steps under IV, no plan.
    from clutchctl import sequences
    oref = np.concatenate([sequences.benchmark(), sequences.benchmark(),
                           random_ref(seed + 6000, 21.0)])
    orun = cc.simulate(oref, "IV", valveset, plant=truth)
    try:
        ocal = calibrate(orun, valveset, bootstrap=0, quantiser=quantiser)  # only its load curve is scored
        out["ordinary_fl_error"] = fl_error(ocal.plant_params, truth)
    except ValueError as e:
        out["ordinary_fl_error"] = None
        out["ordinary_error"] = str(e)
    return out


def summary(rows) -> dict:
    cov = [c for r in rows for c in r["covered"].values()]
    ordinary = [r["ordinary_fl_error"] for r in rows]
    return {
        "clutches": len(rows),
        "fl_error_max": max(r["fl_error"] for r in rows),
        "Fc_within": sum(abs(r["Fc_error_n"]) <= max(15.0, 0.1 * r["Fc_true"]) for r in rows),
        "latency_error_max_s": max(abs(v) for r in rows for v in r["lat_error_s"].values()),
        "capacity_error_max": max(abs(v) for r in rows for v in r["cap_error"].values()),
        "position_fit_min": min(r["position_fit"] for r in rows),
        "pressure_fit_min": min(r["pressure_fit"] for r in rows),
        "pressure_fit_below_95": sum(r["pressure_fit"] < 95.0 for r in rows),
        "openloop_position_fit_min": min((r["openloop_position_fit"] for r in rows if "openloop_position_fit" in r), default=None),
        "openloop_pressure_fit_min": min((r["openloop_pressure_fit"] for r in rows if "openloop_pressure_fit" in r), default=None),
        "floor_position_fit_min": min(r["floor_position_fit"] for r in rows),
        "floor_pressure_fit_min": min(r["floor_pressure_fit"] for r in rows),
        "coverage": sum(cov) / len(cov),
        "covered": f"{sum(cov)} of {len(cov)}",
        **({"covered_one_log": f"{sum(c1)} of {len(c1)}"} if (c1 := [c for r in rows for c in r.get("covered_one_log", {}).values()]) else {}),
        **({"design_halfwidth_ratio_median": float(np.median(hr)), "design_halfwidth_ratio_max": float(np.max(hr))}
           if (hr := [v for r in rows for v in r.get("halfwidth_ratio", {}).values()]) else {}),
        # A failed ordinary calibration counts as a miss of the 3 % target.
        "ordinary_fl_error_max": max((v for v in ordinary if v is not None), default=None),
        "ordinary_failed": sum(v is None for v in ordinary),
        # IV's first move on the clutch (0 -> 5 mm): median and worst for each belief.
        **{f"first_{w}_error_{t}_{agg}_m": float(fn([r.get(f"first_{w}_error_{t}_m", np.nan) for r in rows]))
           for w in ("pulse", "move") for t in ("calibrated", "calibrated_fc0", "preset")
           for agg, fn in (("median", np.median), ("max", np.max))},
        "seconds_max": max(r["seconds"] for r in rows),
        "seconds_median": float(np.median([r["seconds"] for r in rows])),
        # The wall time on 2 idle cores, estimated: the main process's CPU, plus the workers'
        # CPU shared over 2 cores (the bootstrap is the parallel part).
        "cpu_estimate_2cores_max": max(r.get("cpu_own_s", np.nan) + r.get("cpu_workers_s", np.nan) / 2 for r in rows),
        "cpu_estimate_2cores_median": float(np.median([r.get("cpu_own_s", np.nan) + r.get("cpu_workers_s", np.nan) / 2
                                                       for r in rows])),
    }


def _pct(v) -> str:
    return "-" if v is None else f"{100 * v:.2f} %"


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--clutches", type=int, default=20)
    ap.add_argument("--first-seed", type=int, default=2000)
    ap.add_argument("--valveset", type=int, default=2)
    ap.add_argument("--json", default=None)
    ap.add_argument("--restarts", type=int, default=None, help="stage C's restarts (default: calibrate's)")
    ap.add_argument("--quantiser", action="store_true",
                    help="calibrate with the sensors' ADC quantiser modelled (calibrate(quantiser=True))")
    ap.add_argument("--design-bootstrap", type=int, default=0, metavar="N",
                    help="calibrate with N repeats of the plan on the calibrated model (calibrate(design_bootstrap=N))")
    ap.add_argument("--summarise", metavar="JSON", help="only the summary of a run's JSON (also of a stopped run)")
    args = ap.parse_args()
    if args.summarise:
        with open(args.summarise) as f:
            print(json.dumps(summary(json.load(f)["rows"]), indent=2))
        return 0
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for s in range(args.first_seed, args.first_seed + args.clutches):
            r = one(s, args.valveset, tmp, args.restarts, args.quantiser, args.design_bootstrap)
            rows.append(r)
            if args.json:  # after every clutch, so that a stopped run keeps what it measured
                with open(args.json, "w") as f:
                    json.dump({"rows": rows}, f, indent=2)
            print(f"seed {s}: fl {100 * r['fl_error']:.2f} %, Fc {r['Fc_error_n']:+.1f} N, "
                  f"lat max {1e3 * max(abs(v) for v in r['lat_error_s'].values()):.3f} ms, "
                  f"cap max {100 * max(abs(v) for v in r['cap_error'].values()):.2f} %, "
                  f"fit x1 {r['position_fit']:.1f} % p {r['pressure_fit']:.1f} %, "
                  f"covered {sum(r['covered'].values())}/{len(r['covered'])}, "
                  f"ordinary fl {_pct(r['ordinary_fl_error'])}, "
                  f"{r['seconds']:.1f} s", flush=True)
    out = summary(rows)
    print(json.dumps(out, indent=2))
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"summary": out, "rows": rows}, f, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
