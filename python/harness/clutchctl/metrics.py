"""Benchmark metrics of a run, per step and per run. SI inside; the tables and the dicts give
positions in mm and air in g, as their names say.

A *step* is a piece of the reference from the instant it starts to change (a jump, or the start
of a smooth ramp) to the next such instant; its *target* is the reference at its end. Per step:

* ``t_02`` / ``t_04``: time from the step start until |x1 - target| first drops below 0.2 /
  0.4 mm [s] (nan if never). ``ramp_s``: how long the reference itself takes to reach the target
  (0 for a jump; the length of a smooth ramp).
* ``overshoot_mm``: the largest excursion of x1 beyond the target in the direction of travel
  (from the previous target; for the first step, from the initial position), 0 if none.
* ``end_error_mm``: mean |x1 - ref| over the last 50 ms of the step: the steady-state error.
* ``limit_cycle_mm``: peak-to-peak of x1 over the last 200 ms of the step (over the last half of
  its constant part if that is shorter): the residual oscillation once settled. It also catches a
  slow drift, which is what a settled run should show neither of.
* valve openings (commanded, per valve), input changes, air supplied / exhausted [g], time
  under the local / global law and off [s].
* The paper's requirement (Sec. IV): "reach the reference point within 0.1 s, and a steady state
  position error of less than 0.2 mm in the area where the clutch engage/disengage around 5 mm".
  Here: for steps whose target lies in the engage area [3, 7] mm (the benchmark's 7, 5 and 4 mm
  dwells), ``meets_requirement`` = t_02 - ramp_s <= 0.1 s and end_error_mm < 0.2 mm. "Reach" is
  taken as entering the 0.2 mm band, the same tolerance as the steady-state requirement, counted
  from the moment the reference gets there (for a jump: from the jump). Steps outside
  the area give None ("relaxed elsewhere" is not quantified by the paper).

Works on a :class:`clutchctl.Run` or on anything with the same arrays (ref, x1, w, supply_cmd,
exhaust_cmd, law, air_in, air_out at 1 ms).
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any, Dict, List, Optional, Sequence, Tuple

import numpy as np

from . import _core
from .sim import DEAD_BAND, PERIOD

BAND_FINE = 0.2e-3             # [m] requirement band (and the t_02 band)
BAND_COARSE = DEAD_BAND        # [m] the t_04 band: the default controller's dead band (0.4 mm)
END_WINDOW = 0.050             # [s] window of the steady-state (end-of-dwell) error
CYCLE_WINDOW = 0.200           # [s] window of the limit-cycle amplitude
REQ_REACH_TIME = 0.1           # [s] paper: reach the reference within 0.1 s
REQ_STEADY_ERROR = BAND_FINE   # [m] paper: steady-state error below 0.2 mm
ENGAGE_AREA = (3e-3, 7e-3)     # [m] the engage/disengage area "around 5 mm", inclusive
LAW_LOCAL, LAW_GLOBAL, LAW_OFF = int(_core.Law.LOCAL), int(_core.Law.GLOBAL), int(_core.Law.OFF)


@dataclass
class StepMetrics:
    t_start: float            # step start [s]
    ref_mm: float             # target of the step [mm]
    t_02: float               # time to within 0.2 mm [s], nan if never
    t_04: float               # time to within 0.4 mm [s], nan if never
    end_error_mm: float       # mean |e| over the last 50 ms [mm]
    openings_supply: int      # commanded openings of the supply valve
    openings_exhaust: int     # commanded openings of the exhaust valve
    t_end: float = math.nan   # step end [s]
    from_mm: float = math.nan  # target of the previous step (the first: initial x1) [mm]
    overshoot_mm: float = 0.0  # beyond the target in the direction of travel [mm]
    limit_cycle_mm: float = math.nan  # peak-to-peak of x1 over the final window [mm]
    input_changes: int = 0     # changes of w (supply / closed / exhaust)
    air_supplied_g: float = 0.0
    air_exhausted_g: float = 0.0
    time_local_s: float = 0.0
    time_global_s: float = 0.0
    time_off_s: float = 0.0
    ramp_s: float = 0.0        # time the reference takes to reach the target [s]
    in_engage_area: bool = False
    meets_requirement: Optional[bool] = None  # None outside the engage area

    def as_dict(self) -> dict:
        """JSON-ready: nan becomes None."""
        return {k: (None if isinstance(v, float) and math.isnan(v) else v) for k, v in asdict(self).items()}


def _time_within(err: np.ndarray, band: float, period: float = PERIOD) -> float:
    idx = np.flatnonzero(np.abs(err) < band)
    return float(idx[0] * period) if idx.size else float("nan")


def _openings(cmd: np.ndarray, prev: int) -> int:
    c = np.concatenate(([prev], np.asarray(cmd).astype(np.int8)))
    return int(np.count_nonzero((c[1:] == 1) & (c[:-1] == 0)))


def dwells(ref: np.ndarray) -> List[tuple]:
    """(start, stop) sample indices of the constant-reference pieces."""
    edges = np.flatnonzero(np.diff(ref) != 0) + 1
    bounds = np.concatenate(([0], edges, [len(ref)]))
    return list(zip(bounds[:-1], bounds[1:]))


def steps_of(ref: np.ndarray) -> List[Tuple[int, int]]:
    """(start, stop) sample indices of the steps: a new step starts where the reference begins
    to change after a constant stretch, so a smooth ramp and its dwell are one step. For a
    piecewise-constant reference these are the dwells."""
    ref = np.asarray(ref)
    d = np.diff(ref) != 0                       # d[k-1]: sample k differs from k-1
    prev_const = np.concatenate(([True], ~d[:-1]))  # sample k-1 equals k-2 (or k-1 is the first)
    starts = np.flatnonzero(d & prev_const) + 1
    bounds = np.concatenate(([0], starts, [len(ref)])).astype(int)
    return [(int(a), int(b)) for a, b in zip(bounds[:-1], bounds[1:]) if b > a]


def _in_area(x: float) -> bool:
    lo, hi = ENGAGE_AREA
    return lo - 1e-12 <= x <= hi + 1e-12


def _air_between(cum: np.ndarray, a: int, b: int) -> float:
    before = cum[a - 1] if a > 0 else 0.0
    return float(cum[b - 1] - before)


def step_metrics(run: Any, period: float = PERIOD) -> List[StepMetrics]:
    """Metrics of every step of ``run`` (see the module docstring for the definitions)."""
    ref, x1 = np.asarray(run.ref, float), np.asarray(run.x1, float)
    w = np.asarray(run.w).astype(int)
    law = np.asarray(run.law).astype(int)
    sup, exh = np.asarray(run.supply_cmd), np.asarray(run.exhaust_cmd)
    air_in, air_out = np.asarray(run.air_in, float), np.asarray(run.air_out, float)
    n_end, n_cycle = int(round(END_WINDOW / period)), int(round(CYCLE_WINDOW / period))
    out: List[StepMetrics] = []
    prev_target = float(x1[0])  # the first step starts from where the plant starts
    for a, b in steps_of(ref):
        target = float(ref[b - 1])
        err = x1[a:b] - ref[a:b]
        direction = float(np.sign(target - prev_target))
        overshoot = max(0.0, float(np.max(direction * (x1[a:b] - target)))) if direction else 0.0
        # The constant tail of the step: where the reference has reached its target.
        moving = np.flatnonzero(ref[a:b] != target)
        const_start = a + (int(moving[-1]) + 1 if moving.size else 0)
        cyc = x1[max(const_start + (b - const_start) // 2, b - n_cycle):b]
        in_area = _in_area(target) and direction != 0
        to_target = x1[a:b] - target
        t02, end_err = _time_within(to_target, BAND_FINE, period), float(np.mean(np.abs(err[-n_end:])))
        ramp = (const_start - a) * period
        meets = None
        if in_area:  # nan t02 (never reached) compares False
            meets = bool(t02 - ramp <= REQ_REACH_TIME + 1e-9 and end_err < REQ_STEADY_ERROR)
        out.append(StepMetrics(
            t_start=a * period, ref_mm=target * 1e3, t_02=t02,
            t_04=_time_within(to_target, BAND_COARSE, period), end_error_mm=end_err * 1e3,
            openings_supply=_openings(sup[a:b], sup[a - 1] if a else 0),
            openings_exhaust=_openings(exh[a:b], exh[a - 1] if a else 0),
            t_end=b * period, from_mm=prev_target * 1e3, overshoot_mm=overshoot * 1e3,
            limit_cycle_mm=float(np.ptp(cyc) * 1e3) if cyc.size else math.nan,
            input_changes=int(np.count_nonzero(np.diff(w[max(a - 1, 0):b]))),
            air_supplied_g=_air_between(air_in, a, b) * 1e3,
            air_exhausted_g=_air_between(air_out, a, b) * 1e3,
            time_local_s=float(np.count_nonzero(law[a:b] == LAW_LOCAL) * period),
            time_global_s=float(np.count_nonzero(law[a:b] == LAW_GLOBAL) * period),
            time_off_s=float(np.count_nonzero(law[a:b] == LAW_OFF) * period),
            ramp_s=ramp, in_engage_area=in_area, meets_requirement=meets))
        prev_target = target
    return out


def run_metrics(run: Any, period: float = PERIOD, steps: Optional[List[StepMetrics]] = None) -> dict:
    """Totals over the run: openings, input changes, air [g], time per law [s], and the
    requirement summary over the engage-area steps (``requirement_met`` None if there are none)."""
    if steps is None:
        steps = step_metrics(run, period)
    w = np.asarray(run.w).astype(int)
    law = np.asarray(run.law).astype(int)
    area = [s for s in steps if s.in_engage_area]

    def worst(values: Sequence[float]) -> Optional[float]:
        # nan (never reached) is the worst of all
        vals = list(values)
        if not vals:
            return None
        return None if any(math.isnan(v) for v in vals) else float(max(vals))

    return {
        "duration_s": float(len(w) * period),
        "steps": len(steps),
        "openings_supply": _openings(run.supply_cmd, 0),
        "openings_exhaust": _openings(run.exhaust_cmd, 0),
        "input_changes": int(np.count_nonzero(np.diff(w))),
        # in double whatever the run's dtype (float32 x 1e3 would stay float32)
        "air_supplied_g": float(np.asarray(run.air_in, float)[-1] * 1e3),
        "air_exhausted_g": float(np.asarray(run.air_out, float)[-1] * 1e3),
        "time_local_s": float(np.count_nonzero(law == LAW_LOCAL) * period),
        "time_global_s": float(np.count_nonzero(law == LAW_GLOBAL) * period),
        "time_off_s": float(np.count_nonzero(law == LAW_OFF) * period),
        "max_overshoot_mm": float(max((s.overshoot_mm for s in steps), default=0.0)),
        "engage_steps": len(area),
        "engage_steps_met": sum(1 for s in area if s.meets_requirement),
        "requirement_met": (all(s.meets_requirement for s in area) if area else None),
        "engage_worst_t_02": worst([s.t_02 for s in area]),       # [s], None if any never reached
        "engage_worst_end_error_mm": worst([s.end_error_mm for s in area]),
        "engage_worst_limit_cycle_mm": worst([s.limit_cycle_mm for s in area]),
    }


def _f(v: Optional[float], width: int, prec: int) -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "never".rjust(width)
    return f"{v:{width}.{prec}f}"


def format_table(steps: List[StepMetrics], totals: dict) -> str:
    """A readable table: one row per step, then the totals."""
    lines = ["  start[s]  ref[mm]  t<0.2mm[s]  t<0.4mm[s]  overshoot[mm]  end|e|[mm]  cycle p-p[mm]"
             "  open S/E   changes  requirement"]
    for s in steps:
        req = "" if s.meets_requirement is None else ("met" if s.meets_requirement else "MISSED")
        lines.append(f"  {s.t_start:8.3f}  {s.ref_mm:7.2f}  {_f(s.t_02, 10, 3)}  {_f(s.t_04, 10, 3)}"
                     f"  {s.overshoot_mm:13.3f}  {s.end_error_mm:10.3f}  {_f(s.limit_cycle_mm, 13, 3)}"
                     f"  {s.openings_supply:4d}/{s.openings_exhaust:<4d}  {s.input_changes:7d}  {req}")
    t = totals
    lines.append(f"  openings S/E {t['openings_supply']}/{t['openings_exhaust']}, input changes "
                 f"{t['input_changes']}, air supplied {t['air_supplied_g']:.3f} g, exhausted "
                 f"{t['air_exhausted_g']:.3f} g, time local/global/off {t['time_local_s']:.3f}/"
                 f"{t['time_global_s']:.3f}/{t['time_off_s']:.3f} s")
    if "requirement_met" in t:
        lines.append("  " + requirement_line(t))
    return "\n".join(lines)


def requirement_line(totals: dict) -> str:
    """One line on the paper's requirement over the engage-area steps."""
    lo, hi = (v * 1e3 for v in ENGAGE_AREA)
    if totals.get("requirement_met") is None:
        return f"requirement (t<0.2mm <= 0.1 s, end |e| < 0.2 mm, targets in [{lo:g}, {hi:g}] mm): no such step"
    verdict = "MET" if totals["requirement_met"] else "NOT MET"
    return (f"requirement (t<0.2mm <= 0.1 s, end |e| < 0.2 mm, targets in [{lo:g}, {hi:g}] mm): "
            f"{totals['engage_steps_met']} of {totals['engage_steps']} steps pass: {verdict}")


def format_comparison(rows: List[Tuple[str, dict]]) -> str:
    """One row per configuration: (label, run_metrics dict)."""
    width = max([len("configuration")] + [len(label) for label, _ in rows])
    head = (f"  {'configuration':<{width}}  req met  worst t<0.2mm[s]  worst end|e|[mm]  max overshoot[mm]"
            f"  open S/E   changes  air in/out[g]  local/global/off[s]")
    lines = [head]
    for label, t in rows:
        req = "-" if t["requirement_met"] is None else f"{t['engage_steps_met']}/{t['engage_steps']}"
        lines.append(f"  {label:<{width}}  {req:>7}  {_f(t['engage_worst_t_02'], 16, 3)}"
                     f"  {_f(t['engage_worst_end_error_mm'], 16, 3)}  {t['max_overshoot_mm']:17.3f}"
                     f"  {t['openings_supply']:4d}/{t['openings_exhaust']:<4d}  {t['input_changes']:7d}"
                     f"  {t['air_supplied_g']:6.2f}/{t['air_exhausted_g']:<6.2f}"
                     f"  {t['time_local_s']:.2f}/{t['time_global_s']:.2f}/{t['time_off_s']:.2f}")
    return "\n".join(lines)


def to_jsonable(obj: Any) -> Any:
    """nan/inf -> None, numpy scalars -> Python, recursively (json.dumps would write NaN)."""
    if isinstance(obj, dict):
        return {k: to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, StepMetrics):
        return obj.as_dict()
    if isinstance(obj, np.generic):
        obj = obj.item()
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def summary(run: Any, period: float = PERIOD) -> Dict[str, Any]:
    """{"steps": [...], "run": {...}}, JSON-ready."""
    steps = step_metrics(run, period)
    return to_jsonable({"steps": [s.as_dict() for s in steps], "run": run_metrics(run, period, steps)})
