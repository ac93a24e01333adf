"""The controller evaluation matrix (docs/CONTROL.md): every controller on every plant, load
error, noise seed and sequence, summarised into markdown tables, a pass-rate heat map and the
trajectories of the worst cells.

    >>> from clutchctl import evaluate
    >>> table = evaluate.run(evaluate.REDUCED)          # a numpy structured array, one row per cell
    >>> print(evaluate.report(table))                    # markdown
    >>> [(t.name, t.measured, t.met) for t in evaluate.check_targets(table)]   # IV's targets

A *cell* is (valveset, plant, load, seed, sequence, controller):

* plant: the preset by name ('paper', 'realistic', 'truck'; :func:`clutchctl.plant_params`), with
  measurement noise (x1 5 um, p 200 Pa std; the truck's ECU quantisation comes on top) and the
  noise ``seed``;
* load: the plant's clutch against the controller's preset ('nominal', 'Kl x0.8' ... 'Ll x1.2':
  one parameter scaled, 'other clutch': Kl and Ll of the other valveset's preset); the controller
  always keeps its preset's model;
* sequence: 'benchmark' (9 s), 'random N' (seeded random clutch sequences, ~9 s: targets in the
  engage area and over the stroke, dwells of 0.3-1 s; the evaluation seeds are not the ones
  baselines are tuned on) or 'smooth' (an engagement ramp 0 -> 16 mm, then slow ramps down
  through the engage area with dwells, played twice);
* controller: a name :func:`clutchctl.controller_params` knows ('II', 'III', 'IV', ...) or an
  ablation of IV, 'IV-<switch>' with that switch of ``ControllerParams.robust`` off.

The paper plant has ideal valves without delays, so a controller there believes in ideal valves
(``robust.valves = ValveBelief()``); on the realistic and truck plants it keeps the datasheet's
(Table II). The valve capacity spread of the truck is not in any belief: it is what IV's
rated-flow adaptation is for.
"""
from __future__ import annotations

import argparse
import functools
import json
import logging
import math
import os
import time
from dataclasses import dataclass, field, fields, replace
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple

import numpy as np

from . import _core, batch, metrics, sequences
from .calibration.result import read_clutch_toml
from .params import controller_list, controller_params, plant_argument, plant_params
from .sim import simulate

log = logging.getLogger(__name__)

__all__ = ["ABLATIONS", "CONTROLLERS", "FULL", "LOADS", "Matrix", "REDUCED", "SEQUENCES", "Target",
           "check_targets", "fill_time", "reference", "report", "run", "run_cell", "summary"]

VALVESETS = (1, 2)
PLANTS = ("paper", "realistic", "truck")
LOADS = ("nominal", "Kl x0.8", "Kl x1.2", "Ml x0.8", "Ml x1.2", "Ll x0.8", "Ll x1.2", "other clutch")
SEEDS = (1, 2, 3)
# Evaluation seeds of the random sequences; baselines are tuned on seeds 1001 and up.
RANDOM_SEEDS = (1, 2, 3)
SEQUENCES = ("benchmark",) + tuple(f"random {s}" for s in RANDOM_SEEDS) + ("smooth",)
# IV's ablation switches: the RobustParams fields the C++ registry flags so (robust/params.hpp).
ABLATIONS = tuple(f["name"] for f in _core.RobustParams.fields() if f["ablation"])
# More controllers are more names here (any name controller_params knows, e.g. "PID").
CONTROLLERS = ("II", "III", "IV") + tuple(f"IV-{a}" for a in ABLATIONS) + ("PID", "SMC")
NOISE = {"x1_noise": 5e-6, "p_noise": 200.0}   # [m], [Pa] std
TARGET_CONTROLLER, REFERENCE_CONTROLLER = "IV", "II"

SEQUENCE_S = 9.0                      # [s] length of the random sequences
RANDOM_DWELL = (0.3, 1.0)             # [s]
RANDOM_STROKE = (0.0, 20e-3)          # [m] targets over the stroke ...
RANDOM_ENGAGE_SHARE = 0.6             # ... and this share of them in the engage area
RANDOM_MIN_STEP = 0.5e-3              # [m] successive targets at least this far apart
FILL_TARGET = 16e-3                   # [m] the fill time runs to here (the benchmark's 16 mm step)
PER = 4.5                             # [s] openings and air are given per 4.5 s (one benchmark pass)


@dataclass(frozen=True)
class Matrix:
    """The cells to run: every combination of these (last varying fastest: controller)."""
    valvesets: Tuple[int, ...] = VALVESETS
    plants: Tuple[str, ...] = PLANTS
    loads: Tuple[str, ...] = LOADS
    seeds: Tuple[int, ...] = SEEDS
    sequences: Tuple[str, ...] = SEQUENCES
    controllers: Tuple[str, ...] = CONTROLLERS

    def cases(self) -> List[Dict[str, Any]]:
        return [{"valveset": v, "plant": p, "load": lo, "seed": s, "sequence": q, "controller": c}
                for v in self.valvesets for p in self.plants for lo in self.loads for s in self.seeds
                for q in self.sequences for c in self.controllers]

    def __len__(self) -> int:
        return math.prod(len(getattr(self, f.name)) for f in fields(self))


FULL = Matrix()
# The CI matrix (tests/python/test_evaluate.py): a few cells per plant.
REDUCED = Matrix(loads=("nominal", "Kl x0.8"), seeds=(1,), sequences=("benchmark", "random 1"),
                 controllers=("II", "IV"))


# ---------------------------------------------------------------------------------------------
# References

def random_steps(seed: int, duration: float = SEQUENCE_S) -> List[Tuple[float, float]]:
    """A seeded random clutch sequence as (end time [s], position [m]) steps: 0.5 s at 0, then
    dwells of 0.3-1 s at targets drawn from the engage area (60 %) or the stroke [0, 20] mm, to
    ``duration``."""
    rng = np.random.default_rng(seed)
    lo, hi = metrics.ENGAGE_AREA
    steps, t, x = [(0.5, 0.0)], 0.5, 0.0
    while True:
        while True:
            area = rng.random() < RANDOM_ENGAGE_SHARE
            target = round(float(rng.uniform(lo, hi) if area else rng.uniform(*RANDOM_STROKE)), 4)
            if abs(target - x) >= RANDOM_MIN_STEP:
                break
        dwell = round(float(rng.uniform(*RANDOM_DWELL)), 3)
        last = t + dwell > duration - RANDOM_DWELL[0]
        t = duration if last else round(t + dwell, 3)
        steps.append((t, target))
        x = target
        if last:
            return steps


# One 4.5 s pass of the smooth engagement: (time [s], position [m]).
SMOOTH_POINTS = ((0.0, 0.0), (0.5, 0.0), (0.8, 16e-3), (1.5, 16e-3), (2.0, 7e-3), (2.4, 7e-3),
                 (2.8, 5e-3), (3.3, 5e-3), (3.6, 4e-3), (4.0, 4e-3), (4.2, 0.0), (4.5, 0.0))


@functools.lru_cache(maxsize=None)
def reference(name: str) -> np.ndarray:
    """The reference [m] at 1 ms of a matrix sequence name (cached per process; read-only)."""
    if name == "benchmark":
        ref = sequences.benchmark(2)
    elif name == "smooth":
        ref = np.tile(sequences.from_points(SMOOTH_POINTS), 2)
    elif name.startswith("random "):
        ref = sequences.from_steps(random_steps(int(name.split()[1])))
    else:
        raise ValueError(f"unknown sequence {name!r}: benchmark, smooth or 'random N'")
    ref.setflags(write=False)
    return ref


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


def load_overrides(load: str, valveset: int) -> Dict[str, float]:
    """The plant's load parameters for a load-error name, against the valveset's preset."""
    m = _core.valveset_model(valveset)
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
    return plant_params(valveset, plant=plant, seed=int(seed), **NOISE, **load_overrides(load, valveset))


def simulate_cell(case: Mapping[str, Any]) -> Any:
    """The Run of one cell (for the figures; the matrix itself keeps only the metrics)."""
    vs, plant = int(case["valveset"]), str(case["plant"])
    return simulate(reference(str(case["sequence"])), controller_for(str(case["controller"]), vs, plant),
                    plant=plant_for(plant, vs, str(case["load"]), int(case["seed"])))


# ---------------------------------------------------------------------------------------------
# The worker: a module-level function of plain data (any executor pickles it)

def _max(values: Sequence[float]) -> float:
    """The largest value; nan (never reached) is the largest of all; nan if there are none."""
    vals = list(values)
    if not vals or any(math.isnan(v) for v in vals):
        return math.nan
    return float(max(vals))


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
    }


def reach_bound(pp: _core.PlantParams, run: Any, start: int, target: float,
                band: float = metrics.BAND_FINE, t_max: float = 0.5) -> float:
    """The fastest any controller could reach ``target`` [m] from the plant's state at sample
    ``start`` of ``run``: the valve towards the target held open until |x1 - target| < band,
    through the plant's own delays [s] (nan: not within ``t_max``). A step whose bound exceeds
    the requirement's 0.1 s cannot meet it with these valves, whatever the controller."""
    p = _core.Plant(pp)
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
    for s in metrics.step_metrics(run):
        if not s.in_engage_area:
            continue
        bound = reach_bound(pp, run, int(round(s.t_start / metrics.PERIOD)), s.ref_mm * 1e-3)
        if bound <= s.ramp_s + metrics.REQ_REACH_TIME:
            feasible += 1
            met += bool(s.meets_requirement)
    return {"engage_feasible": feasible, "engage_met_feasible": met}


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
                                       processes=True, dashboard_address=None)
    client = distributed.Client(cluster)
    return client, cluster


def run(matrix: Matrix = FULL, *, executor: Any = None, max_workers: Optional[int] = None,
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
    pp = plant_params(valveset, plant=plant, **load_overrides(load, valveset))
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


# ---------------------------------------------------------------------------------------------
# Aggregation

# (column, heading, reduction, format): reductions over the cells of a group.
COLUMNS = (
    ("pass", "pass rate", "pass", "{:.1%}"),
    ("end_error_max_mm", "worst end err [mm]", "max", "{:.3f}"),
    ("end_error_median_mm", "median end err [mm]", "median", "{:.3f}"),
    ("t02_max_s", "worst t<0.2mm - ramp [s]", "max", "{:.3f}"),
    ("overshoot_max_mm", "max overshoot [mm]", "max", "{:.2f}"),
    ("limit_cycle_engage_mm", "max limit cycle, engage [mm]", "max", "{:.3f}"),
    ("limit_cycle_max_mm", "max limit cycle, all [mm]", "max", "{:.3f}"),
    ("openings_per_4s5", "openings / 4.5 s (mean / max)", "meanmax", "{:.1f}"),
    ("air_per_4s5_g", "air / 4.5 s [g] (mean)", "mean", "{:.2f}"),
)


def _worst(values: np.ndarray) -> float:
    """The largest; inf if some are nan (never reached); nan if there are none."""
    if values.size == 0:
        return math.nan
    return math.inf if np.isnan(values).any() else float(values.max())


def _reduce(rows: np.ndarray, col: str, how: str) -> Any:
    if how == "pass":
        n = int(rows["engage_steps"].sum())
        return float(rows["engage_met"].sum()) / n if n else math.nan
    v = np.asarray(rows[col], dtype=float)
    if how == "max":  # over the cells that have such steps; inf: some step never got there
        return _worst(v[rows["engage_steps"] > 0] if col in _ENGAGE_COLUMNS else v)
    v = v[~np.isnan(v)]
    if v.size == 0:
        return math.nan
    if how == "median":
        return float(np.median(v))
    if how == "mean":
        return float(v.mean())
    return (float(v.mean()), float(v.max()))


_ENGAGE_COLUMNS = {"end_error_max_mm", "t02_max_s", "limit_cycle_engage_mm"}


def _fmt(value: Any, fmt: str) -> str:
    if isinstance(value, tuple):
        return " / ".join(_fmt(v, fmt) for v in value)
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "-"
    if isinstance(value, float) and math.isinf(value):
        return "never"
    return fmt.format(value)


def summary(table: np.ndarray, by: Sequence[str] = ("controller",)) -> List[Dict[str, Any]]:
    """One dict per group of ``by`` (in the table's order): the group's keys, 'cells' and every
    column of :data:`COLUMNS` reduced over its cells (a tuple for mean / max)."""
    groups: Dict[tuple, List[int]] = {}
    for i, row in enumerate(table):
        groups.setdefault(tuple(row[k].item() for k in by), []).append(i)
    out = []
    for key, idx in groups.items():
        rows = table[idx]
        entry: Dict[str, Any] = dict(zip(by, key))
        entry["cells"] = len(idx)
        for col, _, how, _ in COLUMNS:
            entry[col] = _reduce(rows, col, how)
        out.append(entry)
    return out


def markdown_table(entries: List[Dict[str, Any]], by: Sequence[str]) -> str:
    head = list(by) + ["cells"] + [h for _, h, _, _ in COLUMNS]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for e in entries:
        cells = [str(e[k]) for k in by] + [str(e["cells"])] + [_fmt(e[c], f) for c, _, _, f in COLUMNS]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


@dataclass
class Target:
    """One target of :func:`check_targets` and how the table measures against it."""
    name: str
    target: str
    measured: str
    met: bool
    cells: List[str] = field(default_factory=list)   # the cells that miss it (at most 10)


def _cell_label(row: Any) -> str:
    return (f"VS{row['valveset']} {row['plant']}, {row['load']}, seed {row['seed']}, "
            f"{row['sequence']}, {row['controller']}")


def _misses(rows: np.ndarray, bad: np.ndarray) -> List[str]:
    return [_cell_label(r) for r in rows[bad][:10]]


def check_targets(table: np.ndarray, controller: str = TARGET_CONTROLLER,
                  baseline: str = REFERENCE_CONTROLLER) -> List[Target]:
    """``controller``'s targets over the whole table: 100 % engage-area pass rate, worst
    engage-area end error <= 0.1 mm, no limit cycle above 0.1 mm on engage-area steps, openings
    per 4.5 s on the benchmark <= 30, air no more than ``baseline``'s on the same cell."""
    rows = table[table["controller"] == controller]
    if rows.size == 0:
        raise ValueError(f"no {controller} cells in the table")
    eng = rows["engage_steps"] > 0
    out = []
    n, met = int(rows["engage_steps"].sum()), int(rows["engage_met"].sum())
    out.append(Target("pass rate", "100 %", f"{met}/{n} ({met / max(n, 1):.1%})", met == n,
                      _misses(rows, rows["engage_met"] < rows["engage_steps"])))
    if "engage_feasible" in rows.dtype.names:
        nf, mf = int(rows["engage_feasible"].sum()), int(rows["engage_met_feasible"].sum())
        out.append(Target("pass rate, reachable steps", "100 %",
                          f"{mf}/{nf} ({mf / max(nf, 1):.1%}); {n - nf} steps cannot be reached in 0.1 s "
                          "with the valve held open", mf == nf,
                          _misses(rows, rows["engage_met_feasible"] < rows["engage_feasible"])))
    err = rows["end_error_max_mm"][eng]
    worst = float(np.max(err)) if err.size else 0.0
    out.append(Target("worst end error (engage)", "<= 0.1 mm", f"{worst:.3f} mm", worst <= 0.1,
                      _misses(rows, eng & ~(rows["end_error_max_mm"] <= 0.1))))
    lc = rows["limit_cycle_engage_mm"][eng]
    worst = float(np.max(lc)) if lc.size else 0.0
    out.append(Target("limit cycle (engage steps)", "<= 0.1 mm", f"{worst:.3f} mm", worst <= 0.1,
                      _misses(rows, eng & ~(rows["limit_cycle_engage_mm"] <= 0.1))))
    bench = rows["sequence"] == "benchmark"
    op = rows["openings_per_4s5"][bench]
    worst = float(np.max(op)) if op.size else 0.0
    out.append(Target("openings / 4.5 s (benchmark)", "<= 30", f"{worst:.1f}", worst <= 30,
                      _misses(rows, bench & (rows["openings_per_4s5"] > 30))))
    base = {tuple(r[k].item() for k in _CELL_KEYS): float(r["air_per_4s5_g"])
            for r in table[table["controller"] == baseline]}
    if base:
        ratio = np.array([float(r["air_per_4s5_g"]) / base[tuple(r[k].item() for k in _CELL_KEYS)]
                          for r in rows])
        bad = ratio > 1.0 + 1e-9
        out.append(Target(f"air vs {baseline} (same cell)", f"<= {baseline}'s",
                          f"worst {ratio.max():.2f}x {baseline}'s; above in {int(bad.sum())}/{rows.size} cells",
                          not bad.any(), _misses(rows, bad)))
    nominal = {c: table[(table["controller"] == c) & (table["plant"] == "paper") & (table["load"] == "nominal")]
               for c in (controller, baseline)}
    if nominal[controller].size and nominal[baseline].size:
        out.append(_no_worse(nominal[controller], nominal[baseline], baseline))
    return out


def _no_worse(rows: np.ndarray, base: np.ndarray, baseline: str) -> Target:
    """'On the nominal paper plant no worse than the baseline in any metric': every column of
    the tables, reduced over the group the same way for both (the openings by their mean)."""
    worse = []
    for col, heading, how, fmt in COLUMNS:
        how = "mean" if how == "meanmax" else how
        a, b = _reduce(rows, col, how), _reduce(base, col, how)
        if (a < b) if how == "pass" else (a > b):
            name = heading.replace(" (mean / max)", "").replace(" (mean)", "")
            worse.append(f"{name} {_fmt(a, fmt)} vs {_fmt(b, fmt)}")
    return Target(f"nominal paper plant vs {baseline}", f"no metric worse than {baseline}'s",
                  "worse in: " + "; ".join(worse) if worse else f"none of {len(COLUMNS)} worse", not worse)


_CELL_KEYS = ("valveset", "plant", "load", "seed", "sequence")


def fill_times(table: np.ndarray, controller: str = TARGET_CONTROLLER) -> List[Dict[str, Any]]:
    """Per (valveset, plant): the fill time and ``controller``'s first 0 -> 16 mm benchmark step
    (t_02 and t_04, worst over the nominal-load cells and over all loads; inf: some cell never
    gets within the band) against 1.2x the fill time."""
    out = []
    bench = table[(table["controller"] == controller) & (table["sequence"] == "benchmark")]
    for vs in dict.fromkeys(table["valveset"].tolist()):
        for plant in dict.fromkeys(table["plant"].tolist()):
            rows = bench[(bench["valveset"] == vs) & (bench["plant"] == plant)]
            if rows.size == 0:
                continue
            tf = fill_time(int(vs), str(plant))
            nominal = rows[rows["load"] == "nominal"]
            out.append({"valveset": int(vs), "plant": str(plant), "fill_s": tf,
                        "t02_nominal_s": _worst(nominal["t02_16mm_s"]),
                        "t02_all_s": _worst(rows["t02_16mm_s"]),
                        "t04_all_s": _worst(rows["t04_16mm_s"])})
    return out


# ---------------------------------------------------------------------------------------------
# Figures

def _heat_columns(table: np.ndarray) -> List[tuple]:
    return list(dict.fromkeys((r["valveset"].item(), r["plant"].item(), r["load"].item()) for r in table))


def plot_heatmap(table: np.ndarray, path: str) -> str:
    """Pass rate per controller (rows) and (valveset, plant, load) (columns), over seeds and
    sequences."""
    from . import plots
    ctrls = list(dict.fromkeys(table["controller"].tolist()))
    cols = _heat_columns(table)
    grid = np.full((len(ctrls), len(cols)), np.nan)
    for e in summary(table, ("controller", "valveset", "plant", "load")):
        grid[ctrls.index(e["controller"]), cols.index((e["valveset"], e["plant"], e["load"]))] = e["pass"]
    # Room for the rotated column labels below the rows.
    fig = plots._figure(max(6.0, 0.32 * len(cols) + 2.5), 2.6 + 0.42 * len(ctrls))
    ax = fig.add_subplot(1, 1, 1)
    im = ax.imshow(grid * 100, cmap="RdYlGn", vmin=0, vmax=100, aspect="auto")
    ax.set_yticks(range(len(ctrls)), ctrls)
    ax.set_xticks(range(len(cols)), [f"VS{v} {p} {lo}" for v, p, lo in cols], rotation=90, fontsize=7)
    for i in range(len(ctrls)):
        for j in range(len(cols)):
            if not np.isnan(grid[i, j]):
                ax.text(j, i, f"{grid[i, j] * 100:.0f}", ha="center", va="center", fontsize=6)
    fig.colorbar(im, ax=ax, label="engage-area pass rate [%]", shrink=0.8)
    ax.set_title("engage-area requirement pass rate (over seeds and sequences)")
    return plots.save(fig, path)


def _engage_cells(table: np.ndarray, controller: str) -> np.ndarray:
    """The cells of ``controller`` that have engage-area steps."""
    return table[(table["controller"] == controller) & (table["engage_steps"] > 0)]


def worst_cells(table: np.ndarray, controller: str, n: int = 1) -> List[Any]:
    """The ``n`` worst cells of ``controller``: fewest engage-area steps passed, then the largest
    end error, then the largest engage-area limit cycle."""
    rows = _engage_cells(table, controller)

    def key(r: Any) -> tuple:
        def big(v: float) -> float:
            return math.inf if math.isnan(v) else v
        return (r["engage_met"] / r["engage_steps"], -big(float(r["end_error_max_mm"])),
                -big(float(r["limit_cycle_engage_mm"])))
    return sorted(rows, key=key)[:n]


def extreme_cell(table: np.ndarray, controller: str, column: str) -> Optional[Any]:
    """The cell of ``controller`` with the largest ``column`` over its engage-area cells (a nan,
    never reached, counts as the largest); None if it has none."""
    rows = _engage_cells(table, controller)
    if rows.size == 0:
        return None
    v = np.asarray(rows[column], dtype=float)
    return rows[int(np.argmax(np.where(np.isnan(v), np.inf, v)))]


def plot_worst(table: np.ndarray, plot_dir: str, worst_n: int = 3) -> List[Tuple[str, str]]:
    """Trajectories of each controller's worst cell (``worst_n`` for the target controller, and
    its cells of the largest end error and the largest limit cycle: the tables' worst columns are
    single cells), re-simulated (runs are deterministic). Returns (label, path) pairs."""
    from . import plots
    out = []

    def plot(row: Any, name: str, what: str) -> None:
        case = {key: row[key].item() for key in _CELL_KEYS + ("controller",)}
        path = os.path.join(plot_dir, f"{name}.png")
        label = (f"{_cell_label(row)}: {int(row['engage_met'])}/{int(row['engage_steps'])} engage-area "
                 f"steps pass, worst end error {_fmt(float(row['end_error_max_mm']), '{:.3f}')} mm, "
                 f"limit cycle {_fmt(float(row['limit_cycle_engage_mm']), '{:.3f}')} mm")
        plots.plot_run(simulate_cell(case), path, f"{what} of {row['controller']}: {label}")
        out.append((label, path))

    for ctrl in dict.fromkeys(table["controller"].tolist()):
        for k, row in enumerate(worst_cells(table, ctrl, worst_n if ctrl == TARGET_CONTROLLER else 1)):
            plot(row, f"worst_{ctrl}{'' if k == 0 else f'_{k + 1}'}", "worst cell")
        if ctrl == TARGET_CONTROLLER:
            end = extreme_cell(table, ctrl, "end_error_max_mm")
            cycle = extreme_cell(table, ctrl, "limit_cycle_engage_mm")
            if end is not None:
                same = _cell_label(cycle) == _cell_label(end)
                plot(end, f"worst_{ctrl}_end", "cell with the largest end error" + (" and limit cycle" if same else ""))
                if not same:
                    plot(cycle, f"worst_{ctrl}_cycle", "cell with the largest limit cycle")
    return out


# ---------------------------------------------------------------------------------------------
# Report

def report(table: np.ndarray, *, figures: Sequence[Tuple[str, str]] = (), heatmap: Optional[str] = None,
           link_dir: Optional[str] = None, wall_s: Optional[float] = None, workers: Optional[int] = None,
           matrix: Optional[Matrix] = None) -> str:
    """The markdown report: tables per controller (overall, per plant, per sequence), IV's
    targets, the fill times, and links to the figures (relative to ``link_dir``)."""
    def link(path: str) -> str:
        return os.path.relpath(path, link_dir) if link_dir else path

    lines: List[str] = []
    if matrix is not None:
        lines += [f"Matrix: {len(matrix)} cells: valvesets {', '.join(map(str, matrix.valvesets))} x plants "
                  f"{', '.join(matrix.plants)} x loads ({', '.join(matrix.loads)}) x noise seeds "
                  f"{', '.join(map(str, matrix.seeds))} x sequences ({', '.join(matrix.sequences)}) x "
                  f"controllers ({', '.join(matrix.controllers)}).", ""]
    if wall_s is not None:
        lines += [f"Wall time {wall_s:.1f} s on {workers or os.cpu_count()} worker processes "
                  f"({float(np.sum(table['wall_s'])):.1f} s of run time in the workers).", ""]
    lines += ["### Per controller", "", markdown_table(summary(table), ("controller",)), ""]
    lines += ["### Per plant", "", markdown_table(summary(table, ("plant", "controller")), ("plant", "controller")), ""]
    lines += ["### Per valveset and plant", "",
              markdown_table(summary(table, ("valveset", "plant", "controller")),
                             ("valveset", "plant", "controller")), ""]
    lines += ["### Per sequence", "",
              markdown_table(summary(table, ("sequence", "controller")), ("sequence", "controller")), ""]
    ctrls = set(table["controller"].tolist())
    if TARGET_CONTROLLER in ctrls:
        lines += [f"### Targets of {TARGET_CONTROLLER}", "", "| target | required | measured | met |",
                  "|---|---|---|---|"]
        targets = check_targets(table)
        lines += [f"| {t.name} | {t.target} | {t.measured} | {'yes' if t.met else 'NO'} |" for t in targets]
        for t in targets:
            if t.cells:
                lines += ["", f"{t.name} missed in (first {len(t.cells)}): " + "; ".join(t.cells)]
        lines += ["", "### Fill time and the 16 mm step", "",
                  "Fill time: supply held open from rest at 0 (nominal load, no noise) until x1 reaches "
                  f"16 mm. {TARGET_CONTROLLER}'s 16 mm step: t_02 (within 0.2 mm) and t_04 (0.4 mm) of "
                  "the benchmark's first 0 -> 16 mm step, worst over the cells (never: some cell ends "
                  "the step outside the band).", "",
                  "| valveset | plant | fill time [s] | 1.2 x fill [s] | IV t_02, nominal load [s] | "
                  "IV t_02, all loads [s] | IV t_04, all loads [s] | nominal t_02 <= 1.2 x fill |",
                  "|---|---|---|---|---|---|---|---|"]
        for f in fill_times(table):
            ok = f["t02_nominal_s"] <= 1.2 * f["fill_s"]
            lines.append(f"| {f['valveset']} | {f['plant']} | {_fmt(f['fill_s'], '{:.3f}')} | "
                         f"{_fmt(1.2 * f['fill_s'], '{:.3f}')} | {_fmt(f['t02_nominal_s'], '{:.3f}')} | "
                         f"{_fmt(f['t02_all_s'], '{:.3f}')} | {_fmt(f['t04_all_s'], '{:.3f}')} | "
                         f"{'yes' if ok else 'NO'} |")
        lines.append("")
    if heatmap or figures:
        lines += ["### Figures", ""]
        if heatmap:
            lines += [f"![pass-rate heat map]({link(heatmap)})", ""]
        for label, path in figures:
            lines += [f"{label}:", "", f"![{os.path.basename(path)}]({link(path)})", ""]
    return "\n".join(lines)


def to_json(table: np.ndarray) -> Dict[str, Any]:
    """Every cell, the per-controller summary and the targets, JSON-ready."""
    out: Dict[str, Any] = {"cells": batch.as_dicts(table), "per_controller": summary(table)}
    if TARGET_CONTROLLER in set(table["controller"].tolist()):
        out["targets"] = [t.__dict__ for t in check_targets(table)]
        out["fill"] = fill_times(table)
    return metrics.to_jsonable(out)


# ---------------------------------------------------------------------------------------------
# CLI

def _positive_int(text: str) -> int:
    from .cli import _positive_int as check
    return check(text)


def _cmd(args: argparse.Namespace) -> int:
    matrix = REDUCED if args.reduced else FULL
    if args.controller:
        matrix = replace(matrix, controllers=tuple(args.controller))
    if args.plant:
        # A calibration (clutch.toml) is a plant of the matrix on its own valveset.
        files = [p for p in args.plant if p.lower().endswith(".toml")]
        vsets = {read_clutch_toml(f)["valveset"] for f in files}
        if len(vsets) > 1:
            raise ValueError("--plant: the calibration files are of different valvesets")
        matrix = replace(matrix, plants=tuple(args.plant), valvesets=tuple(vsets) or matrix.valvesets)
    for name in matrix.controllers:  # a bad name fails here, not in a worker
        controller_for(name, 1, "paper")
    if args.plot_dir:
        from .cli import _plots
        _plots()
        os.makedirs(args.plot_dir, exist_ok=True)
    t0 = time.monotonic()
    table = run(matrix, executor=None if args.executor == "process" else args.executor,
                max_workers=args.workers)
    wall = time.monotonic() - t0
    heat, figs = None, []
    if args.plot_dir:
        heat = plot_heatmap(table, os.path.join(args.plot_dir, "pass_rate_heatmap.png"))
        figs = plot_worst(table, args.plot_dir)
    link_dir = os.path.dirname(os.path.abspath(args.markdown)) if args.markdown else args.plot_dir
    text = report(table, figures=figs, heatmap=heat, link_dir=link_dir,
                  wall_s=wall, workers=args.workers, matrix=matrix)
    if args.markdown:
        with open(args.markdown, "w") as f:
            f.write(text + "\n")
    else:
        print(text)
    if args.json:
        with open(args.json, "w") as f:
            json.dump(to_json(table), f, indent=1)
    log.info("%d cells in %.1f s", len(matrix), wall)
    return 0


def register_cli(subparsers: Any) -> None:
    """Adds ``clutchctl evaluate``."""
    s = subparsers.add_parser("evaluate", help="the controller evaluation matrix: tables, heat map, worst cells",
                              description="Runs every controller on every valveset, plant, load error, noise "
                                          "seed and sequence (docs/CONTROL.md) and prints markdown tables.")
    s.add_argument("--reduced", action="store_true", help="the small CI matrix (II and IV, a few cells per plant)")
    s.add_argument("--plant", action="append", type=plant_argument, metavar="{paper,realistic,truck,FILE.toml}",
                   help="the matrix's plants (repeatable; default all three presets); a calibration of "
                        "`clutchctl calibrate` (clutch.toml) runs on its own valveset, its loads perturbed as a "
                        "preset's")
    s.add_argument("--controller", nargs="+", metavar="NAME",
                   help=f"controllers instead of the matrix's (default: {' '.join(CONTROLLERS)}): "
                        f"{controller_list()}")
    s.add_argument("--executor", choices=("process", "serial", "dask"), default="process",
                   help="process pool (default), in this process, or a local dask.distributed cluster")
    s.add_argument("--workers", type=_positive_int, default=None, help="worker processes (default: the CPU count)")
    s.add_argument("--plot-dir", metavar="DIR", help="write the heat map and the worst cells' trajectories here")
    s.add_argument("--markdown", metavar="FILE", help="write the report here instead of stdout")
    s.add_argument("--json", metavar="FILE", help="every cell, the summaries and the targets as JSON")
    s.set_defaults(fn=_cmd)
