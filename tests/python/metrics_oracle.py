"""The batch table's metrics in numpy: the test oracle of the one implementation, the C++
``_core.table_metrics`` (cpp/sim/table_metrics.cpp) that clutchctl.batch calls. Kept so that a
change to either shows as a mismatch in tests/python/test_batch.py, itself checked against
clutchctl.metrics.step_metrics step by step."""
import numpy as np

from clutchctl import metrics
from clutchctl.sim import PERIOD


def table_metrics(run, period=PERIOD):
    """batch.run_metrics's numbers in numpy, vectorised over the steps (np.mean's pairwise sums)."""
    ref, x1 = np.asarray(run.ref, float), np.asarray(run.x1, float)
    bounds = metrics.steps_of(ref)
    a = np.array([s for s, _ in bounds], dtype=np.int64)
    b = np.array([e for _, e in bounds], dtype=np.int64)
    n = b - a
    targets = ref[b - 1]
    prev = np.concatenate(([x1[0]], targets[:-1]))  # the first step starts from the initial x1
    direction = np.sign(targets - prev)
    step_of = np.repeat(np.arange(len(a)), n)
    to_target = x1 - targets[step_of]

    def first_within(band: float):
        """Per step: time from its start to the first sample within ``band`` of its target."""
        idx = np.flatnonzero(np.abs(to_target) < band)
        if not idx.size:
            return np.full(len(a), np.nan)
        pos = np.searchsorted(idx, a)
        hit = idx[np.minimum(pos, idx.size - 1)]
        return np.where((pos < idx.size) & (hit < b), (hit - a) * period, np.nan)

    t02, t04 = first_within(metrics.BAND_FINE), first_within(metrics.BAND_COARSE)
    # Steady-state error: mean |x1 - ref| over each step's last END_WINDOW (the whole of a
    # shorter step), a row-wise mean of the windows (the same sums as np.mean of each slice).
    abs_err = np.abs(x1 - ref)
    n_end = int(round(metrics.END_WINDOW / period))
    end_err = np.empty(len(a))
    full = n >= n_end
    if full.any():
        end_err[full] = abs_err[(b[full] - n_end)[:, None] + np.arange(n_end)].mean(axis=1)
    for k in np.flatnonzero(~full):
        end_err[k] = np.mean(abs_err[a[k]:b[k]])
    # The ramp of a smooth step: from its start to the last sample off the target.
    off = np.flatnonzero(ref != targets[step_of])
    const_start = a
    if off.size:
        last = np.searchsorted(off, b) - 1
        at = off[np.maximum(last, 0)]
        const_start = np.where((last >= 0) & (at >= a), at + 1, a)
    ramp = (const_start - a) * period
    over = np.maximum.reduceat(direction[step_of] * to_target, a)
    overshoot = np.where(direction != 0, np.maximum(over, 0.0), 0.0)
    lo, hi = metrics.ENGAGE_AREA
    area = (targets >= lo - 1e-12) & (targets <= hi + 1e-12) & (direction != 0)
    with np.errstate(invalid="ignore"):  # nan t02 (never reached) compares False
        meets = area & (t02 - ramp <= metrics.REQ_REACH_TIME + 1e-9) & (end_err < metrics.REQ_STEADY_ERROR)
    reached = t02[~np.isnan(t02)]
    err_mm = end_err * 1e3

    def worst(v):  # nan (never reached, or no step) is the worst
        return float("nan") if v.size == 0 or np.isnan(v).any() else float(v.max())

    sup, exh = np.asarray(run.supply_cmd), np.asarray(run.exhaust_cmd)
    return {
        "t_02_max": worst(t02), "t_04_max": worst(t04),
        "t_02_mean": float(np.mean(reached)) if reached.size else float("nan"),
        "unsettled": int(t02.size - reached.size),
        "end_error_mm_max": float(err_mm.max()), "end_error_mm_mean": float(np.mean(err_mm)),
        "engage_steps": int(area.sum()), "engage_met": int(meets.sum()),
        "engage_t_02_max": worst(t02[area]), "engage_end_error_mm_max": worst(err_mm[area]),
        "max_overshoot_mm": float(max(float((overshoot * 1e3).max()), 0.0)),
        "openings_supply": _openings(sup), "openings_exhaust": _openings(exh),
        "air_supplied_g": float(np.asarray(run.air_in)[-1] * 1e3),
        "air_exhausted_g": float(np.asarray(run.air_out)[-1] * 1e3),
    }


def _openings(cmd):
    c = np.asarray(cmd).astype(np.int8)
    return int(c[0] == 1) + int(np.count_nonzero((c[1:] == 1) & (c[:-1] == 0)))
