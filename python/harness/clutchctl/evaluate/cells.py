"""One cell of the matrix: its controller and plant, its run, its metrics (the batch worker);
running the whole matrix; the plant's own limits (fill time, smallest moves)."""
from __future__ import annotations

import math
import os
import time
from typing import Any, Dict, Mapping, Optional, Sequence, Tuple

import numpy as np

from .. import _core, batch, metrics
from ..params import controller_params, plant_params
from ..sim import simulate
from .matrix import ABLATIONS, FILL_TARGET, FULL, NOISE, PER, AnyMatrix, changes, reference

# ---------------------------------------------------------------------------------------------
# Controller and plant of a cell

def controller_for(name: str, valveset: int, plant: str) -> _core.ControllerParams:
    """The controller of a cell: 'IV-fine' is IV with ``robust.fine`` off; the paper plant's
    ideal valves are what the controller believes in there."""
    base, _, off = name.partition("-")
    cp = controller_params(valveset, base)
    if off:
        if base.upper() != "IV" or off not in ABLATIONS:
            raise ValueError(f"controller {name!r}: an ablation is IV-<switch>, switch one of {', '.join(ABLATIONS)}")
        setattr(cp.robust, off, False)
    if plant == "paper":
        cp.robust.valves = _core.ValveBelief()
    return cp


def load_overrides(load: str, valveset: int, plant: str = "paper") -> Dict[str, float]:
    """The plant's load parameters for a load-error name, against the plant's own load (a
    preset's, or a calibration's: 'Kl x1.2' is 1.2 times the calibrated Kl)."""
    m = plant_params(valveset, plant=plant).model if plant.lower().endswith(".toml") else _core.valveset_model(valveset)
    if load == "nominal":
        return {}
    if load == "other clutch":
        other = _core.valveset_model(3 - valveset)
        return {"Kl": other.Kl, "Ll": other.Ll}
    key, _, factor = load.partition(" x")
    if key not in ("Kl", "Ml", "Ll") or not factor:
        raise ValueError(f"unknown load {load!r}: nominal, other clutch, or Kl/Ml/Ll xFACTOR")
    return {key: getattr(m, key) * float(factor)}


def plant_for(plant: str, valveset: int, load: str, seed: int) -> _core.PlantParams:
    return plant_params(valveset, plant=plant, seed=int(seed), **NOISE, **load_overrides(load, valveset, plant))


def simulate_cell(case: Mapping[str, Any]) -> Any:
    """The Run of one cell (for the figures; the matrix itself keeps only the metrics)."""
    vs, plant, seq = int(case["valveset"]), str(case["plant"]), str(case["sequence"])
    return simulate(reference(seq), controller_for(str(case["controller"]), vs, plant),
                    plant=plant_for(plant, vs, str(case["load"]), int(case["seed"])), changes=changes(seq))


# ---------------------------------------------------------------------------------------------
# The worker: a module-level function of plain data (any executor pickles it)

def _max(values: Sequence[float]) -> float:
    """The largest value; nan (never reached) is the largest of all; nan if there are none."""
    vals = list(values)
    if not vals or any(math.isnan(v) for v in vals):
        return math.nan
    return float(max(vals))


# Refused inputs: the tick's plausibility checks tripped (both valves closed, no command).
TRIP_REASONS = tuple(int(getattr(_core.OffReason, n)) for n in
                     ("BAD_REFERENCE", "BAD_POSITION", "BAD_PRESSURE", "BAD_VELOCITY"))
# A fine end error: the "at most 0.1 mm on >= 99 % of the engage-area steps".
END_FINE_MM = 0.1


def at_bound(run: Any) -> bool:
    """Whether IV's load estimate touched a bound of its range (``load_range``: Kl, Ml, Ll either
    bound, Fc its upper one; Fc's lower bound 0 is the frictionless estimate) in any period;
    False for the other controllers."""
    if "Kl_hat" not in run.keys():
        return False
    lo, hi = _core.load_range(run.controller.model, run.controller.robust)
    for key in ("Kl", "Ml", "Ll", "Fc"):
        v = np.asarray(run[key + "_hat"])
        low, high = getattr(lo, key), getattr(hi, key)
        tol = 1e-9 * max(abs(high), 1.0)
        hit = (v >= high - tol) if key == "Fc" else ((v <= low + tol) | (v >= high - tol))
        if hit.any():
            return True
    return False


def cell_metrics(run: Any) -> Dict[str, Any]:
    """The metrics of one cell's run (see docs/CONTROL.md). Engage-area values are nan when the
    sequence has no engage-area step; t_02 values are nan when a step never gets there."""
    steps = metrics.step_metrics(run)
    totals = metrics.run_metrics(run, steps=steps)
    area = [s for s in steps if s.in_engage_area]
    per = PER / totals["duration_s"]
    fill = [s for s in steps if abs(s.ref_mm - FILL_TARGET * 1e3) < 1e-9 and abs(s.from_mm) < 1e-9]
    return {
        "engage_steps": len(area),
        "engage_met": sum(1 for s in area if s.meets_requirement),
        "engage_end_fine": sum(1 for s in area if s.end_error_mm <= END_FINE_MM),
        "end_error_max_mm": _max([s.end_error_mm for s in area]),
        "end_error_median_mm": float(np.median([s.end_error_mm for s in area])) if area else math.nan,
        "t02_max_s": _max([s.t_02 - s.ramp_s for s in area]),
        "overshoot_max_mm": float(totals["max_overshoot_mm"]),
        "limit_cycle_max_mm": _max([s.limit_cycle_mm for s in steps]),
        "limit_cycle_engage_mm": _max([s.limit_cycle_mm for s in area]),
        "openings_per_4s5": (totals["openings_supply"] + totals["openings_exhaust"]) * per,
        "air_per_4s5_g": totals["air_supplied_g"] * per,
        "t02_16mm_s": fill[0].t_02 if fill else math.nan,   # the first 0 -> 16 mm step
        "t04_16mm_s": fill[0].t_04 if fill else math.nan,
        "unsettled": sum(1 for s in steps if math.isnan(s.t_02)),
        "trips": int(np.isin(np.asarray(run.reason), TRIP_REASONS).sum()),
        "at_bound": int(at_bound(run)),
        "duration_s": float(totals["duration_s"]),
    }


def reach_bound(pp: _core.PlantParams, run: Any, start: int, target: float,
                band: float = metrics.BAND_FINE, t_max: float = 0.5) -> float:
    """The fastest any controller could reach ``target`` [m] from the plant's state at sample
    ``start`` of ``run``: the valve towards the target held open until |x1 - target| < band,
    through the plant's own delays [s] (nan: not within ``t_max``). A step whose bound exceeds
    the requirement's 0.1 s cannot meet it with these valves, whatever the controller. On a
    changing plant (``run.changes``) the plant as it is at that sample, held."""
    p = _core.Plant(pp)
    if getattr(run, "changes", None):
        p.set_changes([(0.0, _core.change_at(run.changes, start * metrics.PERIOD))])
    p.set_state(float(run.x1[start]), float(run.x2[start]), float(run.x3[start]))
    up = target > float(run.x1[start])
    cmd = _core.ValveCommand(up, not up)
    for k in range(int(round(t_max / 1e-3))):
        if abs(p.state[0] - target) < band:
            return k * 1e-3
        p.step(cmd)
    return math.nan


def feasibility(case: Mapping[str, Any], run: Any) -> Dict[str, Any]:
    """Engage-area steps whose reach is physically possible within the requirement's time
    (reach_bound <= ramp + 0.1 s), and how many of those the run met."""
    pp = plant_for(str(case["plant"]), int(case["valveset"]), str(case["load"]), int(case["seed"]))
    feasible = met = 0
    end, late, lag = [], [], []
    for s in metrics.step_metrics(run):
        if not s.in_engage_area:
            continue
        bound = reach_bound(pp, run, int(round(s.t_start / metrics.PERIOD)), s.ref_mm * 1e-3)
        if bound <= s.ramp_s + metrics.REQ_REACH_TIME:
            feasible += 1
            met += bool(s.meets_requirement)
            end.append(s.end_error_mm)
            late.append(s.t_02 - s.ramp_s)
            lag.append(s.t_02 - s.ramp_s - bound)
    # The requirement's two parts as numbers over the reachable steps (the CI gate's margins):
    # a pass count flips on one step's micrometre, these move by it. lag: t_02 - ramp behind the
    # held-open valve's bound (a reachable step whose bound is 99 ms leaves 1 ms to any controller).
    return {"engage_feasible": feasible, "engage_met_feasible": met,
            "end_error_reachable_max_mm": _max(end) if end else 0.0,
            "t02_reachable_max_s": _max(late) if late else 0.0,
            "lag_reachable_max_s": _max(lag) if lag else 0.0}


def run_cell(case: Mapping[str, Any]) -> Dict[str, Any]:
    """One cell -> its metrics (the batch worker; the controller and the plant are built
    separately, so a load error reaches the plant only)."""
    t = time.perf_counter()
    run = simulate_cell(case)
    out = cell_metrics(run)
    out.update(feasibility(case, run))
    out["wall_s"] = time.perf_counter() - t
    return out


# ---------------------------------------------------------------------------------------------
# Running the matrix

def _dask_executor(max_workers: Optional[int]) -> Tuple[Any, Any]:
    try:
        import distributed
    except ModuleNotFoundError:
        raise ValueError("--executor dask needs dask.distributed: pip install 'dask[distributed]'") from None
    cluster = distributed.LocalCluster(n_workers=max_workers or (os.cpu_count() or 1), threads_per_worker=1,
                                       processes=True, dashboard_address=":0")  # any free port: None still binds 8787
    client = distributed.Client(cluster)
    return client, cluster


def run(matrix: AnyMatrix = FULL, *, executor: Any = None, max_workers: Optional[int] = None,
        progress: bool = True) -> np.ndarray:
    """Runs every cell of ``matrix``; one table row per cell (batch.run_batch's table, the cell's
    keys and the :func:`cell_metrics` columns). executor: None (a process pool), 'serial',
    'dask' (a local dask.distributed cluster of ``max_workers`` processes) or any
    concurrent.futures.Executor."""
    cases = matrix.cases()
    if executor == "dask":
        client, cluster = _dask_executor(max_workers)
        try:
            return batch.run_batch(cases, executor=client.get_executor(), progress=progress, worker=run_cell)
        finally:
            client.close()
            cluster.close()
    return batch.run_batch(cases, executor=executor, max_workers=max_workers, progress=progress,
                           worker=run_cell)


def fill_time(valveset: int, plant: str, target: float = FILL_TARGET, t_max: float = 2.0) -> float:
    """The shortest possible 0 -> ``target`` [m] move: supply held open from rest at 0 (nominal
    load, no noise) until x1 reaches ``target`` [s]; nan if not within ``t_max``."""
    p = _core.Plant(plant_params(valveset, plant=plant))
    supply = _core.ValveCommand(True, False)
    for k in range(int(round(t_max / 1e-3))):
        if p.state[0] >= target:
            return k * 1e-3
        p.step(supply)
    return math.nan


def smallest_moves(valveset: int, plant: str, x1: float, load: str = "nominal", gap: float = 0.05,
                   max_pulses: int = 20) -> Dict[str, Any]:
    """The smallest position change a controller of 1 ms on/off pulses can make from rest at
    ``x1`` [m] (no noise): the plant at rest there after a slow move up (static friction at its
    Coulomb value against it, where there is friction), then single 1 ms commands of one valve,
    ``gap`` [s] apart, until the piston moves. Returns the move [m] for 'up' (supply, the same
    direction) and 'down' (exhaust, a reversal), and the number of pulses each took (a stuck
    piston takes several). Where one such move exceeds twice a tolerance, no single pulse can
    bring the piston within that tolerance from a rest beside the target."""
    pp = plant_params(valveset, plant=plant, **load_overrides(load, valveset, plant))
    m = pp.model
    fc = pp.friction.Fc if pp.friction.enabled else 0.0
    closed, wait = _core.ValveCommand(False, False), int(round(gap / pp.period))
    out: Dict[str, Any] = {}
    for name, up in (("up", True), ("down", False)):
        p = _core.Plant(pp)
        p.set_state(x1, 0.0, m.V(x1) / m.A * (m.fl(x1) + fc + m.A * m.P0))
        for _ in range(wait):
            p.step(closed)
        start, n = float(p.state[0]), 0
        while n < max_pulses and abs(float(p.state[0]) - start) < 1e-6:
            n += 1
            p.step(_core.ValveCommand(up, not up))
            for _ in range(wait - 1):
                p.step(closed)
        out[name] = float(p.state[0]) - start
        out[name + "_pulses"] = n
    return out
