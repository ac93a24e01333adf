"""The excitation plan: a reference sequence whose run tells each parameter apart.

``clutchctl calibrate plan --valveset V --out PLAN.csv`` writes it as a points CSV
(``time_s,position_mm``, read by :func:`clutchctl.sequences.load`), to be run by
``clutchctl simulate --sequence PLAN.csv --controller IV`` or fed to clutchd on a bench by the
TCU node (``clutchctl bridge --node tcu --sequence PLAN.csv``). Its parts, in order (what each
excites: docs/CALIBRATION.md):

1. ``staircase``: rests across the stroke, approached from below (up the stairs) and from above
   (down, at positions between the up ones): the load curve fl(x1) and the friction band;
2. ``steps``: steps of 0.3 to 4 mm up and down from rests at three positions: the valve
   latencies (the first pressure change after each command), the capacities (the pressure rise
   rate at a known volume) and the dead volume V0 (the same rise at several volumes);
3. ``strokes``: large fast strokes between 1 mm and the upper end: mass and damping (the
   swing after the valves close), orifice flow at large pressure ratios;
4. ``ramps``: slow ramps up and down at two speeds: sliding friction against viscous damping.

It stays within [0, x1_max] and lets the controller's own valve timing rules apply (it is a
reference, not a valve command). Positions in mm at this edge only.
"""
from __future__ import annotations

from typing import List, Tuple

import numpy as np

from ..sequences import MAX_DURATION_S, X1_MAX

MAX_PLAN_S = 300.0


def plan_points(valveset: int = 2, seconds: float = 120.0) -> List[Tuple[float, float, str]]:
    """(time [s], position [mm], part) points of the plan, ``seconds`` long (30-300 s): every
    dwell and ramp stretched or shortened alike. The same shape serves both valvesets (their
    strokes are the same; the valveset is checked, so that a plan is asked for a real one)."""
    if valveset not in (1, 2):
        raise ValueError(f"valveset must be 1 or 2, got {valveset!r}")
    if not (30.0 <= float(seconds) <= MAX_PLAN_S):
        raise ValueError(f"--seconds must be in [30, {MAX_PLAN_S:g}] s, got {seconds!r}")
    # The shape is fixed; every dwell and ramp scales by k, chosen so that the plan lasts
    # ``seconds`` (its length is linear in k: fixed start and end holds plus k times the rest).
    fixed, per_k = _length(0.0), _length(1.0) - _length(0.0)
    return _points(max((float(seconds) - fixed) / per_k, 0.05))


def _length(k: float) -> float:
    return _points(k)[-1][0] if k > 0 else _points(1e-9)[-1][0]


def _points(k: float) -> List[Tuple[float, float, str]]:
    dwell = 0.9 * k        # a rest of the staircase and the steps [s]
    pts: List[Tuple[float, float, str]] = []
    t = 0.0

    def hold(x: float, d: float, part: str) -> None:
        nonlocal t
        pts.append((t, x, part))
        t += d
        pts.append((t, x, part))

    def ramp(x0: float, x1: float, d: float, part: str) -> None:
        nonlocal t
        pts.append((t, x0, part))
        t += d
        pts.append((t, x1, part))

    hold(0.0, 1.0, "start")
    up = np.arange(1.0, 17.01, 1.25)
    down = np.arange(16.4, 0.9, -1.25)
    for x in up:
        hold(float(x), dwell, "staircase")
    for x in down:
        hold(float(x), dwell, "staircase")
    for base in (4.0, 8.0, 12.0):
        for size in (0.3, 1.0, 2.5, 4.0):
            hold(base, 0.6 * dwell, "steps")
            hold(base + size, 0.6 * dwell, "steps")
            hold(base, 0.6 * dwell, "steps")
            hold(max(0.5, base - size), 0.6 * dwell, "steps")
    top = 0.9 * X1_MAX * 1e3
    for hi, lo in ((top, 1.0), (18.0, 2.0), (top, 6.0), (14.0, 1.0)):
        hold(hi, 1.0 * k, "strokes")
        hold(lo, 1.0 * k, "strokes")
    for x0, x1, d in ((1.5, 17.0, 10.0), (17.0, 1.5, 10.0), (2.0, 10.0, 3.0), (10.0, 2.0, 3.0)):
        hold(x0, 0.8 * k, "ramps")
        ramp(x0, x1, d * k, "ramps")
    hold(0.0, 1.0, "end")
    return pts


def plan_csv(valveset: int = 2, seconds: float = 120.0) -> str:
    """The plan as a points CSV with its parts named in comments."""
    pts = plan_points(valveset, seconds)
    lines = [f"# clutchctl calibration plan, valveset {valveset}, {pts[-1][0]:.1f} s: staircase (load curve, "
             "friction band), steps (latencies, capacities, V0), strokes (mass, damping), ramps (sliding "
             "friction); see docs/CALIBRATION.md",
             "time_s,position_mm"]
    part = None
    for t, x, p in pts:
        if p != part:
            lines.append(f"# {p}")
            part = p
        lines.append(f"{t:.3f},{x:.3f}")
    return "\n".join(lines) + "\n"


def plan_reference(valveset: int = 2, seconds: float = 120.0) -> np.ndarray:
    """The plan as a reference array [m] at 1 ms (what loading the CSV gives)."""
    from ..sequences import from_points
    pts = plan_points(valveset, seconds)
    return from_points([(t, x * 1e-3) for t, x, _ in pts])
