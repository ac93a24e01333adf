"""``calibrate(logs)``: records -> rests and segments -> stages A, B, C -> verdicts -> Calibration.

The stages are described in :mod:`clutchctl.calibration.fit`. Every fifth segment is held out of
stages B and C and used only for the validation figures and the fit % (MATLAB ``compare``'s
definition, 100 (1 - |y - y^| / |y - mean y|), over the held-out segments, each simulated open
loop from its measured rest).
"""
from __future__ import annotations

import math
import os
import time
from dataclasses import dataclass
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np

from .. import _core
from ..params import check_valveset, plant_preset
from ..sim import PERIOD
from . import fit as F
from .record import CalibrationInputError, Record, load_record
from .result import Calibration, Estimate, now_iso

MIN_SECONDS = 10.0      # of valid ticks over all records
HOLDOUT_EVERY = 5
# The segment bootstrap's refits: evaluations each, and how far from the solution they start
# (in standard deviations of the Jacobian's covariance); see the bootstrap call below.
BOOT_NFEV, BOOT_START_SIGMAS = 15, 2.0
# Stage C refitted from this many starts around its solution, RESTART_SIGMAS Jacobian sd away;
# the cheapest wins. On tuning clutch 3007 stage C stopped at cost 26 235 in another basin than the
# truth's (22 427 refitted from it; errors up to 86 sd); one of 4 such starts at 10 sd reached it
# (`benchmarks/bench_calibrate_spread.py --seed 3007 --basin 4`). 2, not 4: 4 took the worst
# calibration of the 20 benchmark clutches to 82 s against the 60 s target (docs/CALIBRATION.md).
RESTARTS, RESTART_SIGMAS = 2, 10.0
LOSS = "soft_l1"  # against the odd stick-slip event the model gets wrong
# Quantities held at the preset, and why (reported with the verdict "not identified" / "given").
STRUCTURAL = {
    "dead_time": ("s", "not identified",
                  "only dead time + each valve delay is observable (the latencies above); held at the preset"),
    "friction.Fv": ("N s/m", "not identified", "viscous friction is indistinguishable from model.D (fitted)"),
    "friction.vs": ("m/s", "not identified", "the Stribeck velocity is below what the sensors resolve at 1 kHz; preset"),
    "model.A": ("m^2", "given", "piston area: geometry, with the load scale it is not separable"),
    "model.P0": ("Pa", "given", "ambient pressure"),
}


def _compare_fit(y: np.ndarray, yhat: np.ndarray) -> float:
    """MATLAB compare's fit %: 100 (1 - ||y - yhat|| / ||y - mean(y)||)."""
    ok = np.isfinite(y) & np.isfinite(yhat)
    if ok.sum() < 2:
        return math.nan
    y, yhat = y[ok], yhat[ok]
    den = np.linalg.norm(y - y.mean())
    return float(100.0 * (1.0 - np.linalg.norm(y - yhat) / den)) if den > 0 else math.nan


def _verdict(name: str, value: float, hw: float) -> Tuple[str, str]:
    p = F.PARAMS[name]
    if not math.isfinite(hw) or hw > 1e90:
        return "not identified", "no sample of the data is sensitive to it (singular information)"
    if p.latency:
        if hw <= F.IDENTIFIED_LAT:
            return "identified", ""
        if hw <= F.WEAK_LAT:
            return "weak", f"95 % interval +-{hw * 1e3:.2f} ms"
        return "not identified", f"95 % interval +-{hw * 1e3:.2f} ms (> {F.WEAK_LAT * 1e3:g} ms)"
    rel = hw / abs(value) if value != 0 else math.inf
    if rel <= F.IDENTIFIED_REL:
        return "identified", ""
    if rel <= F.WEAK_REL:
        return "weak", f"95 % interval +-{100 * rel:.0f} %"
    return "not identified", f"95 % interval +-{100 * rel:.0f} % of the value (> {100 * F.WEAK_REL:g} %)"


def _check_valveset_traffic(values: Dict[str, float], valveset: int, base: str) -> None:
    """Another valveset's traffic: the supply opening latency nearer the other preset's."""
    other = 3 - valveset
    mine = F.get_value(_core.valveset_plant(valveset, plant_preset(base)), "latency.supply_open")
    theirs = F.get_value(_core.valveset_plant(other, plant_preset(base)), "latency.supply_open")
    got = values["latency.supply_open"]
    if abs(got - theirs) < abs(got - mine) and abs(got - mine) > 1.5e-3:
        raise CalibrationInputError(
            f"the supply valve opens {got * 1e3:.2f} ms after its command, like valveset {other}'s "
            f"({theirs * 1e3:.2f} ms), not valveset {valveset}'s ({mine * 1e3:.2f} ms): is this valveset "
            f"{other}'s traffic? (give --valveset {other})")


def calibrate(sources: Union[Any, Sequence[Any]], valveset: int = 2, *, base: str = "truck",
              supply_bar: Optional[float] = None, bootstrap: int = 10, workers: int = 2,
              max_iterations: int = 25, progress: bool = False, restarts: int = RESTARTS,
              quantiser: bool = False, design_bootstrap: int = 0, plan: Any = None) -> Calibration:
    """Calibrates the plant model to recorded data (see :mod:`clutchctl.calibration`).

    sources: one or more CAN logs (any python-can format, candump -L), run files
    (``clutchctl simulate --npz/--csv/--parquet``) or :class:`clutchctl.Run` objects; together
    one data set. valveset: the actuator's valveset (1 or 2). base: the preset every quantity
    not calibrated comes from ('truck', 'realistic' or 'paper'). supply_bar: the supply pressure
    [bar, absolute] of the bench, else the preset's. bootstrap: refits on resampled segments
    for the intervals (0: the Jacobian's alone, faster), on ``workers`` processes. restarts:
    stage C refitted from this many starts around its solution, the cheapest kept (0: none,
    faster). quantiser: model the sensors' ADC quantisation where the readings show a coarse one
    (sensor.py; off by default: docs/CALIBRATION.md, "The sensor's quantiser", says what it
    changes). design_bootstrap: this many repeats of the whole experiment on the calibrated
    model (``plan``, the reference the bench ran: a sequence file or positions [m] at 1 ms,
    under IV with its defaults, fresh sensor noise as the log shows it), each calibrated again;
    their spread is the run-to-run part of the intervals, which no resampling of one log shows
    (0: off; about as many calibrations' time again, on ``workers`` processes;
    docs/CALIBRATION.md, "The design bootstrap"). Raises CalibrationInputError (a
    ValueError) with one line for input it cannot use."""
    from .. import __version__
    vs = check_valveset(valveset)
    preset = _core.valveset_plant(vs, plant_preset(base))
    # A bench supplies regulated air: the model's supply is model.PS (a truck's tank state is not
    # in the log, and its droop would be fitted as capacity).
    preset.supply_tank.enabled = False
    if supply_bar is not None:
        ps = float(supply_bar) * 1e5
        if not (math.isfinite(ps) and ps > preset.model.P0):
            raise CalibrationInputError(f"--supply-bar must be an absolute pressure above ambient "
                                        f"({preset.model.P0 * 1e-5:g} bar), got {supply_bar!r}")
        preset.model.PS = ps
    srcs = list(sources) if isinstance(sources, (list, tuple)) else [sources]
    if not srcs:
        raise CalibrationInputError("no logs given")
    from ..progress import Progress
    design_bootstrap = _design_reps(design_bootstrap)
    reference = _design_reference(plan, design_bootstrap, preset.model.x1_max)
    with Progress(7 + design_bootstrap, "clutchctl calibrate", enabled=None if progress else False) as bar:
        return _calibrate(srcs, vs, base, preset, supply_bar, bootstrap, workers, max_iterations, bar, restarts,
                          quantiser, design_bootstrap, reference)


@dataclass
class _Solution:
    """Stages A, B and C on a data set: what the estimator returns before intervals and verdicts."""
    noise: F.Noise
    rests: List[F.Rest]
    A: Any
    fit_segs: List[Any]
    held: List[Any]
    C: Any
    stage_c: Any
    evals: int
    dead_time: float


def _solve(recs: List[Record], vs: int, base: str, preset: Any, max_iterations: int, restarts: int,
           quantiser: bool, workers: int, bar: Any = None) -> _Solution:
    """The estimator itself (stages A, B, C and C's restarts) on loaded records."""
    from ..progress import Progress
    bar = bar if bar is not None else Progress(1, enabled=False)
    noise = F.estimate_noise(recs)
    quiet = int(math.ceil((max(F.get_value(preset, n) for n in F.LATENCY_EDGES) * 1.5 + 2e-3) / recs[0].period))
    rests: List[F.Rest] = []
    for i, r in enumerate(recs):
        rests += F.find_rests(r, i, noise, quiet)
    if quantiser:
        noise, rests = F.model_quantisers(recs, rests, noise)
    x1_max = preset.model.x1_max
    bar.advance(note="rests")
    A = F.fit_rests([r for r in rests if r.end - r.begin >= F.LOAD_REST_TICKS], preset.model, x1_max)
    segs = F.make_segments(recs, rests)
    if len(segs) < 10:
        raise CalibrationInputError(f"only {len(segs)} rest-to-rest segments with every command known: the "
                                    "dynamics need at least 10 (moves from rest to rest; run the plan)")
    fit_segs = [s for i, s in enumerate(segs) if i % HOLDOUT_EVERY != HOLDOUT_EVERY - 1]
    held = [s for i, s in enumerate(segs) if i % HOLDOUT_EVERY == HOLDOUT_EVERY - 1]
    start = {n: F.get_value(preset, n) for n in F.PARAMS}
    start.update({"model.Kl": A.Kl, "model.Ml": A.Ml, "model.Ll": A.Ll})
    dead_time = preset.dead_time
    # Block by block before all at once: the valves on the filling of a stuck piston, the
    # load and friction with those valves, the valves again with that load (a joint fit from
    # the preset can settle in a valley where latency, capacity and V0 trade off).
    evals = 0
    # Mass and damping stay at the preset until the last stage: freed with friction, damping can
    # stand in for Coulomb friction (a valley seen with Fc 11 % low and D 24 % high).
    for block in (F.VALVES, F.LOAD + F.FRICTION, F.VALVES):
        stuck = block is F.VALVES
        prob = F.Problem(recs, fit_segs, F.set_values(preset, start, dead_time), block, noise, dead_time,
                         window=F.EVENT_WINDOW if stuck else None, stuck_only=stuck)
        B = F.fit_stage(prob, start, max_nfev=2 * max_iterations, loss=LOSS)
        start.update(B.values)
        evals += B.evaluations
        bar.advance(note="valves" if stuck else "load, friction")
    _check_valveset_traffic(start, vs, base)
    stage_c = F.Problem(recs, fit_segs, preset, list(F.PARAMS), noise, dead_time)
    C = F.fit_stage(stage_c, start, max_nfev=max_iterations, loss=LOSS)
    C = F.restart_stage(stage_c, C, int(restarts), RESTART_SIGMAS, max_iterations, loss=LOSS, workers=workers)
    bar.advance(note="all together")
    return _Solution(noise, rests, A, fit_segs, held, C, stage_c, evals, dead_time)


def _calibrate(srcs: List[Any], vs: int, base: str, preset: Any, supply_bar: Optional[float], bootstrap: int,
               workers: int, max_iterations: int, bar: Any, restarts: int = RESTARTS,
               quantiser: bool = False, design: int = 0, reference: Optional[np.ndarray] = None) -> Calibration:
    from .. import __version__
    t_start = time.perf_counter()
    recs: List[Record] = [load_record(s) for s in srcs]
    for r in recs:
        if r.kind == "can" and r.frames is not None:
            if r.frames.sensor_ok == 0:
                raise CalibrationInputError(f"{r.name}: no valid sensor frames (ClutchSensor) in it: nothing "
                                            "to calibrate from (dropped: "
                                            f"{r.frames.dropped or 'none'})")
            if r.frames.valve_ok == 0:
                raise CalibrationInputError(f"{r.name}: no valid valve command frames (ClutchValveCmd): "
                                            "calibration needs what the valves were told")
    valid_s = sum(float(np.sum(np.isfinite(r.x1) & r.cmd_known)) for r in recs) * recs[0].period
    if valid_s < MIN_SECONDS:
        raise CalibrationInputError(f"the logs hold {valid_s:.1f} s of usable ticks: at least {MIN_SECONDS:g} s "
                                    "needed (the plan is 120 s: clutchctl calibrate plan)")
    if design > 0:
        _check_design_length(reference, recs)  # before the fit: a wrong plan fails at once
    sol = _solve(recs, vs, base, preset, max_iterations, restarts, quantiser, workers, bar)
    noise, rests, A, fit_segs, held, C, stage_c, evals, dead_time = (
        sol.noise, sol.rests, sol.A, sol.fit_segs, sol.held, sol.C, sol.stage_c, sol.evals, sol.dead_time)
    sd = np.sqrt(np.clip(np.diag(C.cov), 0.0, None))
    from scipy import stats
    tq = float(stats.t.ppf(0.975, C.dof))
    hw_all = np.where(np.isfinite(np.diag(C.cov)), tq * sd, np.inf)
    if bootstrap > 1:
        # The larger of the two spreads: the Jacobian's sees the noise around a smooth optimum,
        # the bootstrap's also what the segments' measured initial states and stick-slip events
        # add (on simulated clutches it was 1.1-2.5x the Jacobian's).
        # Each refit starts at a draw of N(solution, (BOOT_START_SIGMAS)^2 x the Jacobian's
        # covariance) and runs to BOOT_NFEV evaluations: on a smooth cost every refit returns to its
        # resample's optimum whatever the start; on the rough cost of stick-slip, refits started at
        # the solution stayed in its basin and showed too little spread (tuning clutches 3000,
        # 3007, 3008: 35 of 42 covered from the solution, 39 of 42 from these starts).
        boot = F.bootstrap(recs, fit_segs, preset, C.names, noise, dead_time, C.values, reps=bootstrap,
                           workers=workers, max_nfev=BOOT_NFEV, start_cov=C.cov * BOOT_START_SIGMAS ** 2)
        hw_boot = float(stats.t.ppf(0.975, bootstrap - 1)) * boot.std(axis=0, ddof=1)
        hw_all = np.maximum(hw_all, hw_boot)
    bar.advance(note="intervals")
    design_stats: Dict[str, Any] = {}
    if design > 0:
        hw_design, design_stats = _design_halfwidths(recs, rests, noise, C, vs, base, preset, reference, design,
                                                     max_iterations, restarts, quantiser, workers, bar)
        # Both, so that what the repeats add can be read off one calibration (the JSON's fit).
        design_stats["halfwidth_one_log"] = {n: float(h) for n, h in zip(C.names, hw_all)}
        design_stats["halfwidth_design"] = {n: float(h) for n, h in zip(C.names, hw_design)}
        hw_all = np.maximum(hw_all, hw_design)
    estimates: Dict[str, Estimate] = {}
    final: Dict[str, float] = {}
    for i, n in enumerate(C.names):
        v = C.values[n]
        hw = float(hw_all[i])
        verdict, reason = _verdict(n, v, hw)
        lo, hi = F.PARAMS[n].lo, F.PARAMS[n].hi
        if verdict != "not identified" and (v <= lo + 1e-9 * max(abs(lo), 1.0) or v >= hi * (1 - 1e-9)):
            verdict, reason = "not identified", "the fit ran onto the bound of its search range"
        pv = F.get_value(preset, n)
        if verdict == "not identified":
            final[n] = pv
            estimates[n] = Estimate(n, F.PARAMS[n].unit, pv, pv, math.nan, math.nan, verdict,
                                    reason + "; held at the preset")
        else:
            final[n] = v
            estimates[n] = Estimate(n, F.PARAMS[n].unit, pv, v, v - hw, v + hw, verdict, reason)
    unidentified = [n for n in C.names if estimates[n].verdict == "not identified"]
    if unidentified and len(unidentified) < len(C.names):
        # The others had compensated for the fitted values of those now held: fit them again.
        free = [n for n in C.names if n not in unidentified]
        again = F.Problem(recs, fit_segs, F.set_values(preset, final, dead_time), free, noise, dead_time)
        R = F.fit_stage(again, final, max_nfev=max_iterations, loss=LOSS)
        for n in free:
            shift = R.values[n] - final[n]
            final[n] = R.values[n]
            e = estimates[n]
            estimates[n] = Estimate(n, e.unit, e.preset, R.values[n], e.low + shift, e.high + shift, e.verdict,
                                    e.reason)
    ps_given = supply_bar is not None
    estimates["model.PS"] = Estimate("model.PS", "Pa", _core.valveset_plant(vs, plant_preset(base)).model.PS,
                                     preset.model.PS, verdict="given",
                                     reason="from --supply-bar" if ps_given else
                                     "the preset's (not in the log: give --supply-bar)")
    calibrated = F.set_values(preset, final, dead_time)
    for n, (unit, verdict, reason) in STRUCTURAL.items():
        pv = F.get_value(preset, n) if n != "dead_time" else preset.dead_time
        v = F.get_value(calibrated, n) if n != "dead_time" else calibrated.dead_time
        if n == "dead_time" and v != pv:
            reason = ("only dead time + each valve delay is observable (the latencies above); the preset's, "
                      "lowered to the shortest latency, which bounds it")
        estimates[n] = Estimate(n, unit, pv, v, verdict=verdict, reason=reason)
    # The held-out segments with the calibrated model.
    val = F.Problem(recs, held, calibrated, [], noise, dead_time) if held else None
    fitstats: Dict[str, Any] = {"segments_fit": len(fit_segs), "segments_held_out": len(held),
                                "rests": len(rests), "rests_load": A.used,
                                "noise_x1_m": noise.x1, "noise_p_pa": noise.p,
                                "stage_a_friction_n": A.F, "stage_a_rms_n": A.residual_n,
                                "stage_b_evaluations": evals, "stage_c_evaluations": C.evaluations,
                                "stage_c_cost": C.cost,
                                # ~0.5 when the model explains the data down to the noise; far
                                # above it: a model that does not fit, or a fit that did not converge.
                                "cost_per_residual": C.cost / max(stage_c.n_residuals, 1),
                                **design_stats}
    # The ADC quantisers modelled (calibrate(quantiser=True); only the channels whose bias matters).
    for ch, q, unit in (("x1", noise.x1_q, "m"), ("p", noise.p_q, "pa")):
        if q is not None:
            fitstats[f"quantiser_{ch}_step_{unit}"] = q.step
            fitstats[f"quantiser_{ch}_sigma_{unit}"] = q.sigma
    validation = None
    if val is not None:
        xs, ps = val.simulate(calibrated)
        m = val.mask
        fitstats["position_fit_percent"] = _compare_fit(val.x1[m], xs[m])
        fitstats["pressure_fit_percent"] = _compare_fit(val.p[m], ps[m])
        fitstats["position_rms_m"] = float(np.sqrt(np.nanmean((val.x1[m] - xs[m]) ** 2)))
        fitstats["pressure_rms_pa"] = float(np.sqrt(np.nanmean((val.p[m] - ps[m]) ** 2)))
        validation = {"x1": val.x1, "p": val.p, "x1_sim": xs, "p_sim": ps, "begin": val.begin, "end": val.end,
                      "cmd": val.cmd}
    fitstats["seconds"] = time.perf_counter() - t_start
    corr = C.cov / np.outer(np.where(sd > 0, sd, 1.0), np.where(sd > 0, sd, 1.0))
    rest_arr = np.array([(r.x1, preset.model.A * (r.p - preset.model.P0), r.direction) for r in rests], float)
    fields = {n: F.get_value(calibrated, n) for n in F.PARAMS if n not in F.LATENCY_EDGES}
    fields["friction.Fs"] = calibrated.friction.Fs
    for attr in ("dead_time", *F.LATENCY_EDGES.values()):
        fields[attr] = float(getattr(calibrated, attr))
    fields["model.PS"] = calibrated.model.PS
    fields["supply_tank.enabled"] = False
    logs = [{"name": r.name, "sha256": r.sha256, "kind": r.kind, "seconds": r.duration_s,
             "frames": r.frames.as_dict() if r.frames else None} for r in recs]
    return Calibration(valveset=vs, base=plant_preset(base).name.lower(), plant_params=calibrated,
                       estimates=estimates, correlation_names=list(C.names), correlation=corr, fit=fitstats,
                       logs=logs, version=__version__, date=now_iso(), rests=rest_arr, validation=validation,
                       plant_fields=fields)


# ------------------------------------------------------------------ the design bootstrap
# The replicates' plant noise seeds: DESIGN_SEED + 1000 i + j (replicate i, log j).
DESIGN_SEED = 7100
DESIGN_CONTROLLER = "IV"   # the plan is run under IV (clutchctl calibrate plan says so)
DESIGN_MIN_OK = 3          # replicates, at least, for a spread
DESIGN_MAX_FAILED = 0.2    # of the replicates that may fail to calibrate (more: refused, not ignored)
_DESIGN: Dict[str, Any] = {}


def _design_reps(value: Any) -> int:
    import operator
    try:
        if isinstance(value, bool):
            raise TypeError
        reps = operator.index(value)
    except TypeError:
        raise CalibrationInputError(f"design_bootstrap must be a whole number of repeats (0: off), got {value!r}") from None
    if reps < 0 or 0 < reps < DESIGN_MIN_OK:
        raise CalibrationInputError(f"design_bootstrap (--design-bootstrap) {reps}: 0 (off) or at least "
                                    f"{DESIGN_MIN_OK} repeats for a spread")
    return reps


def _design_reference(plan: Any, reps: int, x1_max: float) -> Optional[np.ndarray]:
    """The plan the bench ran, as positions [m] at 1 ms (None when the design bootstrap is off)."""
    if reps == 0:
        return None
    if plan is None:
        raise CalibrationInputError("the design bootstrap (--design-bootstrap) needs the plan the bench ran "
                                    "(--plan PLAN, calibrate(..., plan=...)): clutchctl calibrate plan --out PLAN")
    if isinstance(plan, (str, os.PathLike)):
        from ..sequences import load
        try:
            plan = load(plan)
        except (OSError, ValueError) as e:
            raise CalibrationInputError(f"the plan (--plan): {e}") from None
    ref = getattr(plan, "ref", plan)  # a sequences.Sequence, or positions
    try:
        ref = np.asarray(ref, float)
    except (TypeError, ValueError):
        raise CalibrationInputError("the plan: positions [m] at 1 ms (a 1-D array) or a sequence file") from None
    if ref.ndim != 1 or ref.size == 0 or not np.all(np.isfinite(ref)) or ref.min() < 0 or ref.max() > x1_max:
        raise CalibrationInputError(f"the plan: positions [m] at 1 ms, a 1-D array of finite values in "
                                    f"[0, {x1_max:g}] m (shape {ref.shape})")
    return ref


def _check_design_length(reference: np.ndarray, recs: List[Record]) -> None:
    """The plan must be the experiment each log holds (a data set of several logs: the plan run
    once per log): each log's length within 20 % of the plan's."""
    planned = reference.size * PERIOD
    for r in recs:
        if not (0.8 * r.duration_s <= planned <= 1.2 * r.duration_s):
            raise CalibrationInputError(f"the plan (--plan) is {planned:.1f} s, the log {r.name} {r.duration_s:.1f} s: "
                                        "give the plan the bench ran (the design bootstrap repeats it once per log)")


def _sensors_seen(recs: List[Record], rests: List[F.Rest], noise: F.Noise) -> Dict[str, float]:
    """The replicates' sensors as the log shows them: where a channel has an ADC quantiser whose
    bias matters (the quantiser's own test, F.find_quantisers), that step and the noise before
    it; else no step and the noise measured."""
    qs = F.find_quantisers(recs, rests)
    out: Dict[str, float] = {}
    for ch, measured in (("x1", noise.x1), ("p", noise.p)):
        q = qs[ch]
        out[f"{ch}_noise"], out[f"{ch}_quant"] = (float(q.sigma), float(q.step)) if q else (float(measured), 0.0)
    return out


def _design_one(i: int) -> Tuple[Optional[List[float]], str]:
    """Replicate i: the plan once per log on the calibrated model, calibrated by the estimator;
    (its estimates, "") or (None, why it failed)."""
    from ..sim import simulate
    d = _DESIGN
    try:
        runs = []
        for j in range(d["logs"]):
            truth = F.clone(d["truth"])
            truth.seed = DESIGN_SEED + 1000 * i + j
            runs.append(load_record(simulate(d["reference"], DESIGN_CONTROLLER, d["vs"], plant=truth)))
        # Only the estimator: no intervals, and serial (this runs on a pool's worker).
        sol = _solve(runs, d["vs"], d["base"], d["preset"], d["max_iterations"], d["restarts"], d["quantiser"], 1)
        return [float(sol.C.values[n]) for n in d["names"]], ""
    except Exception as e:  # a replicate that cannot be calibrated is counted, and refused in number
        return None, f"{type(e).__name__}: {e}".splitlines()[0]


def _design_halfwidths(recs: List[Record], rests: List[F.Rest], noise: F.Noise, C: Any, vs: int, base: str,
                       preset: Any, reference: np.ndarray, reps: int, max_iterations: int, restarts: int,
                       quantiser: bool, workers: int, bar: Any) -> Tuple[np.ndarray, Dict[str, Any]]:
    """95 % half-widths from ``reps`` repeats of the experiment on the calibrated model (stage
    C's solution, the replicates' truth), each calibrated again by the same estimator: what
    another run of the plan would give, where the closed loop rests at other positions
    (docs/CALIBRATION.md, "The design bootstrap"). The spread is taken about that truth, not
    about the replicates' mean, so that the design's bias is in the half-width too."""
    import multiprocessing as mp
    from scipy import stats
    truth = F.set_values(preset, C.values, preset.dead_time)
    sensors = _sensors_seen(recs, rests, noise)
    for k, v in sensors.items():
        setattr(truth, k, v)
    _DESIGN.update(truth=truth, reference=reference, vs=vs, base=base, preset=preset, names=list(C.names),
                   max_iterations=max_iterations, restarts=restarts, quantiser=quantiser, logs=len(recs))
    rows: List[Tuple[Optional[List[float]], str]] = []
    try:
        if workers > 1 and "fork" in mp.get_all_start_methods():
            with mp.get_context("fork").Pool(min(workers, reps)) as pool:
                for r in pool.imap(_design_one, range(reps)):  # in order: the result does not depend on workers
                    rows.append(r)
                    bar.advance(note="design bootstrap")
        else:
            for i in range(reps):
                rows.append(_design_one(i))
                bar.advance(note="design bootstrap")
    finally:
        _DESIGN.clear()
    ok = np.array([v for v, _ in rows if v is not None], float).reshape(-1, len(C.names))
    why = [w for v, w in rows if v is None]
    failed = reps - len(ok)
    if len(ok) < DESIGN_MIN_OK or failed > DESIGN_MAX_FAILED * reps:
        raise CalibrationInputError(f"the design bootstrap: {failed} of {reps} repeats of the plan on the calibrated "
                                    f"model could not be calibrated (first: {why[0]}); is --plan the plan the bench ran?")
    sol = np.array([C.values[n] for n in C.names])
    # Root mean square about the known truth, n degrees of freedom: bias and spread together.
    rms = np.sqrt(np.mean((ok - sol) ** 2, axis=0))
    hw = float(stats.t.ppf(0.975, len(ok))) * rms
    sd = ok.std(axis=0, ddof=1)
    shift = np.abs(ok.mean(axis=0) - sol) / np.where(sd > 0, sd, np.inf)
    stats_out: Dict[str, Any] = {
        "design_replicates": int(len(ok)), "design_failed": int(failed),
        # How far the repeats' mean lies from their truth, in their standard deviations (at most).
        "design_max_mean_shift_sd": float(np.max(shift)),
        **{f"design_sensor_{k}": v for k, v in sensors.items()},
        "design_estimates": {n: ok[:, i].tolist() for i, n in enumerate(C.names)}}
    return hw, stats_out
