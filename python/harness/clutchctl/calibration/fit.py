"""The staged grey-box fit of calibration: rests, then valve events, then the full dynamics.

Every stage fits the project's own plant model (model (1) with the truck plant's friction,
orifice valves and latencies) to the records; nothing here is a black box.

* Stage A, rests: at rest the force balance A (p - P0) = fl(x1) + s F holds, with s the sign of
  the last motion (+1 after a move up, -1 after a move down) and F the friction the piston stuck
  with (between Fc and Fs). Moved rests across the stroke from both sides give the load curve
  (Kl, Ml, Ll) and F by least squares; rests after a pulse that did not move the piston lie
  anywhere in the band and are left out.
* Stage B, valve events: the first 30 ms after each command burst from rest, simulated from the
  measured rest (the C++ plant, :func:`clutchctl._core.run_open_loop`), fit the valve latencies,
  the capacities and the dead volume V0 with the load of stage A.
* Stage C, the dynamics: every rest-to-rest segment simulated from its measured rest (multiple
  shooting: one stick-slip event the model gets wrong spoils one segment, not the fit) fits all
  parameters together, from the values of A and B.

Readings: with ``calibrate(quantiser=True)``, where a channel is quantised coarsely against its
noise (the truck's pressure), each simulated reading is compared with its expectation under the
quantiser and each rest's value is taken under it (sensor.py, :func:`model_quantisers`).

Uncertainty: 95 % intervals from the Jacobian at the solution with a cluster-robust
(segment-wise sandwich) covariance, so that errors correlated within a segment are not counted
as independent samples, t quantiles on (segments - 1) degrees of freedom; and from a bootstrap
over segments (refits on segments drawn with replacement, each started at a random point near
the solution); the wider of the two is reported. A parameter whose
interval is wider than half its value (latencies: 1 ms) is *not identified*: it is reported
with the reason and held at the preset.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple

import numpy as np

from .. import _core
from ..fitting import fl  # the load characteristic of eq (1), written once
from .record import CalibrationInputError, Record
from .sensor import MAX_RATIO, Quantiser, detect_step, estimate_sigma, expected_reading, rest_value

# Thresholds of the verdicts: the 95 % half-width relative to the value (latencies: absolute).
IDENTIFIED_REL, WEAK_REL = 0.10, 0.50
IDENTIFIED_LAT, WEAK_LAT = 0.3e-3, 1.0e-3
# A rest: valves closed and the piston still for this long [ticks]; stage A wants the longer.
REST_MIN_TICKS, LOAD_REST_TICKS = 15, 40
# Ticks of a rest kept at the end of a segment (the settling and the rest it reached).
SEGMENT_TAIL = 40
# Stage B: ticks after a burst's first command.
EVENT_WINDOW = 30
# Rests closer than this to a dead stop are not load points (the stop carries the load) [m].
STOP_MARGIN = 0.3e-3


@dataclass
class Rest:
    record: int
    begin: int
    end: int          # ticks [begin, end) at rest, valves closed
    x1: float         # median position [m]
    p: float          # mean pressure [Pa]
    direction: int    # +1 after a move up, -1 after a move down, 0 no move since the last rest


@dataclass
class Segment:
    record: int
    begin: int
    end: int
    x1: float
    p: float
    first_cmd: int    # tick of the segment's first non-closed command


@dataclass
class Noise:
    x1: float  # [m] std of one position sample
    p: float   # [Pa]
    # The ADC's quantiser of each channel, where it biases the readings (sensor.py), else None.
    x1_q: Optional[Quantiser] = None
    p_q: Optional[Quantiser] = None


def _quiet_diffs(records: Sequence[Record], channel: str) -> np.ndarray:
    """The finite first differences of one channel ("x1" or "p") between consecutive quiet
    ticks (valves closed, the command known), over all records."""
    out = []
    for r in records:
        quiet = (r.cmd == 0) & r.cmd_known
        d = np.diff(getattr(r, channel))[quiet[1:] & quiet[:-1]]
        out.append(d[np.isfinite(d)])
    return np.concatenate(out) if out else np.zeros(0)


def estimate_noise(records: Sequence[Record]) -> Noise:
    """Measurement noise from the data: the median absolute first difference of quiet ticks
    (valves closed) / (0.6745 sqrt 2), floored at a quarter of the quantisation seen."""
    dx_all, dp_all = _quiet_diffs(records, "x1"), _quiet_diffs(records, "p")

    def sigma(d: np.ndarray, floor: float) -> float:
        if d.size < 10:
            return floor
        mad = np.median(np.abs(d - np.median(d))) / 0.6745 / math.sqrt(2.0)
        # Quantised data can show a zero median difference: fall back to the step seen.
        nz = np.abs(d[d != 0])
        step = float(nz.min()) if nz.size else 0.0
        return max(float(mad), step / math.sqrt(12.0), floor)

    return Noise(x1=sigma(dx_all, 0.5e-6), p=sigma(dp_all, 1.0))


def find_quantisers(records: Sequence[Record], rests: Sequence[Rest]) -> Dict[str, Optional[Quantiser]]:
    """Each channel's ("x1", "p") ADC quantiser where the readings show one whose bias matters:
    its step from the quiet readings' differences, the noise before it from the rests
    (sensor.py); None where there is no step, or the noise is too large against it (a log's own
    resolution, such as the DBC's 1 Pa, is no ADC)."""
    qs: Dict[str, Optional[Quantiser]] = {}
    for ch in ("x1", "p"):
        step = detect_step(_quiet_diffs(records, ch))
        qs[ch] = None
        if step is not None:
            sigma = estimate_sigma([getattr(records[r.record], ch)[r.begin:r.end] for r in rests], step)
            quant = Quantiser(step, sigma)
            qs[ch] = quant if quant.ratio < MAX_RATIO else None
    return qs


def model_quantisers(records: Sequence[Record], rests: Sequence[Rest], noise: Noise) -> Tuple[Noise, List[Rest]]:
    """The quantiser of each channel, where the readings show one whose bias matters (its step
    from the quiet readings' differences, the noise before it from the rests; sensor.py), and
    the rests' values taken under it. Channels without one are left as they are."""
    qs = find_quantisers(records, rests)
    out = []
    for r in rests:
        rec = records[r.record]
        x1 = rest_value(rec.x1[r.begin:r.end], qs["x1"]) if qs["x1"] else r.x1
        p = rest_value(rec.p[r.begin:r.end], qs["p"]) if qs["p"] else r.p
        out.append(Rest(r.record, r.begin, r.end, x1, p, r.direction))
    return Noise(noise.x1, noise.p, qs["x1"], qs["p"]), out


def find_rests(rec: Record, index: int, noise: Noise, quiet_ticks: int, min_ticks: int = REST_MIN_TICKS) -> List[Rest]:
    """Rests of one record: runs of closed, known commands, from ``quiet_ticks`` after the last
    valve command on (the valves may still pass air until their latency is over), whose tail
    stays within 4 sigma (and 3 quantisation steps) of its own median in position and pressure
    for at least ``min_ticks``."""
    band_x = max(4.0 * noise.x1, 10e-6)
    band_p = max(4.0 * noise.p, 1500.0)
    closed = (rec.cmd == 0) & rec.cmd_known & np.isfinite(rec.x1) & np.isfinite(rec.p)
    rests: List[Rest] = []
    n = len(rec)
    k = 0
    prev_end = 0
    while k < n:
        if not closed[k]:
            k += 1
            continue
        a = k
        while k < n and closed[k]:
            k += 1
        b = k  # closed over [a, b)
        lo = a + quiet_ticks
        if b - lo < min_ticks:
            continue
        tail = slice(max(lo, b - 20), b)
        xm, pm = float(np.median(rec.x1[tail])), float(np.median(rec.p[tail]))
        bad = (np.abs(rec.x1[lo:b] - xm) > band_x) | (np.abs(rec.p[lo:b] - pm) > band_p)
        idx = np.flatnonzero(bad)
        s = lo + (int(idx[-1]) + 1 if idx.size else 0)
        if b - s < min_ticks:
            continue
        x_rest = float(np.median(rec.x1[s:b]))
        p_rest = float(np.mean(rec.p[s:b]))
        # The direction of the last motion: the last tick since the previous rest that was
        # clearly elsewhere.
        thr = max(3.0 * band_x, 30e-6)
        seg = rec.x1[prev_end:s]
        far = np.flatnonzero(np.isfinite(seg) & (np.abs(seg - x_rest) > thr))
        direction = 0 if far.size == 0 else int(np.sign(x_rest - seg[far[-1]]))
        rests.append(Rest(index, s, b, x_rest, p_rest, direction))
        prev_end = b
    return rests


def make_segments(recs: Sequence[Record], rests: Sequence[Rest], max_ticks: int = 3000) -> List[Segment]:
    """Rest-to-rest segments: from 5 ticks before the end of one rest (its measured state, valves
    closed) to SEGMENT_TAIL ticks into the next, with every command known and at most
    ``max_ticks`` long (a longer one is left out: its open-loop error would be the air's drift)."""
    out = []
    for r0, r1 in zip(rests[:-1], rests[1:]):
        if r0.record != r1.record:
            continue
        rec = recs[r0.record]
        begin = max(r0.begin, r0.end - 5)
        end = min(r1.begin + SEGMENT_TAIL, r1.end)
        if end - begin > max_ticks or end - begin < 10:
            continue
        if not rec.cmd_known[begin:end - 1].all():
            continue
        out.append(Segment(r0.record, begin, end, r0.x1, r0.p, r0.end))
    return out


# ----------------------------------------------------------------------------------- stage A


@dataclass
class LoadFitA:
    Kl: float
    Ml: float
    Ll: float
    F: float          # friction the rests stuck with [N]
    used: int         # rests used
    residual_n: float  # rms residual [N]


def fit_rests(rests: Sequence[Rest], model: Any, x1_max: float) -> LoadFitA:
    """Stage A (see the module text). CalibrationInputError when the rests cannot determine the
    curve (too few, or too narrow a span of positions)."""
    from scipy.optimize import least_squares
    use = [r for r in rests if r.direction != 0 and STOP_MARGIN < r.x1 < x1_max - STOP_MARGIN]
    if len(use) < 6:
        raise CalibrationInputError(f"only {len(use)} rests after a move, off the stops: the load curve needs "
                                    "at least 6, across the stroke (run the calibration plan: clutchctl "
                                    "calibrate plan)")
    x = np.array([r.x1 for r in use])
    if x.max() - x.min() < 3e-3:
        raise CalibrationInputError(f"the rests span only {1e3 * (x.max() - x.min()):.2f} mm of stroke: the "
                                    "load curve needs rests across it (run the calibration plan)")
    s = np.array([r.direction for r in use], float)
    F = model.A * (np.array([r.p for r in use]) - model.P0)
    scale = np.array([1e3, 1e4, 1e2, 1e2])

    def res(th: np.ndarray) -> np.ndarray:
        Kl, Ml, Ll, Ff = th * scale
        return F - fl(x, Kl, Ml, Ll) - s * Ff

    th0 = np.array([model.Kl, model.Ml, model.Ll, 100.0]) / scale
    sol = least_squares(res, th0, bounds=([1e-3, 0.0, 1e-2, 0.0], [100.0, 100.0, 100.0, 20.0]),
                        loss="soft_l1", f_scale=30.0, x_scale="jac")
    # Stage A only starts stage B; its spread is not reported (stage C's intervals are).
    r = res(sol.x)
    s2 = float(r @ r) / max(1, r.size - 4)
    Kl, Ml, Ll, Ff = sol.x * scale
    return LoadFitA(float(Kl), float(Ml), float(Ll), float(Ff), len(use), math.sqrt(s2))


# -------------------------------------------------------------------------- stages B and C
@dataclass(frozen=True)
class Param:
    """One fitted quantity: how it sits in PlantParams, its scale and bounds (SI)."""
    name: str          # the registry's dotted name, or a latency "latency.<valve>_<edge>"
    unit: str
    scale: float
    lo: float
    hi: float
    latency: bool = False


PARAMS: Dict[str, Param] = {p.name: p for p in (
    Param("model.Kl", "N", 1e3, 1.0, 1e5),
    Param("model.Ml", "N/m", 1e4, 0.0, 1e6),
    Param("model.Ll", "1/m", 1e2, 1.0, 1e4),
    Param("friction.Fc", "N", 1e2, 0.0, 2e3),
    Param("friction.Fs", "N", 1e2, 0.0, 3e3),   # fitted as Fs - Fc >= 0, reported as Fs
    Param("model.M", "kg", 10.0, 0.1, 200.0),
    Param("model.D", "N s/m", 1e3, 0.0, 5e4),
    Param("model.V0", "m^3", 1e-4, 1e-6, 2e-3),
    Param("umax_supply", "kg/s", 1e-2, 1e-4, 0.2),
    Param("umax_exhaust", "kg/s", 1e-2, 1e-4, 0.2),
    Param("latency.supply_open", "s", 1e-3, 0.0, 25e-3, True),
    Param("latency.supply_close", "s", 1e-3, 0.0, 25e-3, True),
    Param("latency.exhaust_open", "s", 1e-3, 0.0, 25e-3, True),
    Param("latency.exhaust_close", "s", 1e-3, 0.0, 25e-3, True),
)}
LOAD = ("model.Kl", "model.Ml", "model.Ll")
FRICTION = ("friction.Fc", "friction.Fs")
VALVES = ("umax_supply", "umax_exhaust", "latency.supply_open", "latency.supply_close",
          "latency.exhaust_open", "latency.exhaust_close", "model.V0")
DYNAMICS = ("model.M", "model.D")
LATENCY_EDGES = {"latency.supply_open": "supply_open_delay", "latency.supply_close": "supply_close_delay",
                 "latency.exhaust_open": "exhaust_open_delay", "latency.exhaust_close": "exhaust_close_delay"}


def get_value(pp: Any, name: str) -> float:
    """A fitted quantity's value in PlantParams ``pp`` (a latency: dead time + the delay)."""
    if name in LATENCY_EDGES:
        return float(pp.dead_time + getattr(pp, LATENCY_EDGES[name]))
    obj = pp
    *parts, last = name.split(".")
    for part in parts:
        obj = getattr(obj, part)
    return float(getattr(obj, last))


def clone(obj: Any) -> Any:
    """A deep copy of a parameter struct, field by field from its registry description."""
    out = type(obj)()
    for f in type(obj).fields():
        v = getattr(obj, f["name"])
        setattr(out, f["name"], clone(v) if f["kind"] == "struct" else v)
    return out


def set_values(pp: Any, values: Dict[str, float], dead_time: float) -> Any:
    """A copy of ``pp`` with the fitted quantities set: each latency is ``dead_time`` plus the
    valve's delay, so the dead time given (the preset's: the split is not observable) is kept
    unless a latency is shorter, which then bounds it."""
    q = clone(pp)
    lats = {k: v for k, v in values.items() if k in LATENCY_EDGES}
    if lats:
        full = {k: values.get(k, get_value(pp, k)) for k in LATENCY_EDGES}
        dt = min(dead_time, min(full.values()))
        q.dead_time = dt
        for k, attr in LATENCY_EDGES.items():
            setattr(q, attr, max(0.0, full[k] - dt))
    for name, v in values.items():
        if name in LATENCY_EDGES:
            continue
        obj = q
        *parts, last = name.split(".")
        for part in parts:
            obj = getattr(obj, part)
        setattr(obj, last, float(v))
    if q.friction.Fs < q.friction.Fc:
        q.friction.Fs = q.friction.Fc
    return q


class Problem:
    """The simulation error of a set of segments for a chosen subset of parameters."""

    def __init__(self, recs: Sequence[Record], segments: Sequence[Segment], base: Any, names: Sequence[str],
                 noise: Noise, dead_time: float, window: Optional[int] = None, stuck_only: bool = False) -> None:
        # stuck_only (stage B): pressure only, from each segment's start until the measured
        # position first leaves its rest (4 sigma): air filling a fixed volume, which only the
        # valves' latencies and capacities and the volume decide (neither load nor friction).
        self.base, self.names, self.noise, self.dead_time = base, list(names), noise, dead_time
        # One concatenated record of the segments (each padded to its own range) so that one C++
        # call simulates all of them.
        xs, ps, cs, begin, end, x0, p0, groups = [], [], [], [], [], [], [], []
        off = 0
        for g, s in enumerate(segments):
            rec = recs[s.record]
            e = s.end if window is None else min(s.end, s.first_cmd + window)
            n = e - s.begin
            xs.append(rec.x1[s.begin:e])
            ps.append(rec.p[s.begin:e])
            cs.append(rec.cmd[s.begin:e])
            begin.append(off)
            end.append(off + n)
            x0.append(s.x1)
            p0.append(s.p)
            groups.append(np.full(n, g))
            off += n
        self.x1 = np.concatenate(xs)
        self.p = np.concatenate(ps)
        self.cmd = np.ascontiguousarray(np.concatenate(cs), dtype=np.uint8)
        self.begin = np.asarray(begin, np.int64)
        self.end = np.asarray(end, np.int64)
        self.x0 = np.asarray(x0, float)
        self.p0 = np.asarray(p0, float)
        self.group = np.concatenate(groups)
        self.mask = np.isfinite(self.x1) & np.isfinite(self.p)
        self.mask[self.begin] = False  # the initial state is given, not predicted
        self.use_x1 = not stuck_only
        if stuck_only:
            keep = np.zeros_like(self.mask)
            for b, e, x0 in zip(self.begin, self.end, self.x0):
                moved = np.flatnonzero(np.abs(self.x1[b:e] - x0) > 4.0 * noise.x1)
                keep[b:b + (int(moved[0]) if moved.size else e - b)] = True
            self.mask &= keep
        self.n_segments = len(segments)
        self.evaluations = 0

    # θ: the free parameters in units of their scales; Fs as Fs - Fc.
    def theta0(self, values: Dict[str, float]) -> np.ndarray:
        th = []
        for n in self.names:
            v = values[n]
            if n == "friction.Fs":
                v = v - values["friction.Fc"] if "friction.Fc" in self.names else v - get_value(self.base, "friction.Fc")
            th.append(v / PARAMS[n].scale)
        return np.asarray(th, float)

    def values(self, th: np.ndarray) -> Dict[str, float]:
        v = {n: float(t) * PARAMS[n].scale for n, t in zip(self.names, th)}
        if "friction.Fs" in v:
            fc = v.get("friction.Fc", get_value(self.base, "friction.Fc"))
            v["friction.Fs"] = fc + v["friction.Fs"]
        return v

    def bounds(self) -> Tuple[np.ndarray, np.ndarray]:
        lo = np.array([0.0 if n == "friction.Fs" else PARAMS[n].lo / PARAMS[n].scale for n in self.names])
        hi = np.array([PARAMS[n].hi / PARAMS[n].scale for n in self.names])
        return lo, hi

    def params(self, th: np.ndarray) -> Any:
        return set_values(self.base, self.values(th), self.dead_time)

    def simulate(self, pp: Any) -> Tuple[np.ndarray, np.ndarray]:
        self.evaluations += 1
        return _core.run_open_loop(pp, self.cmd, self.begin, self.end, self.x0, self.p0)

    def residuals(self, th: np.ndarray) -> np.ndarray:
        try:
            pp = self.params(th)
            msg = pp.validate()
            if msg:
                return np.full(self.n_residuals, 1e3)
            xs, ps = self.simulate(pp)
        except (ValueError, RuntimeError):
            return np.full(self.n_residuals, 1e3)
        m = self.mask
        # Each reading against its expectation under the channel's quantiser (sensor.py).
        rp = (expected_reading(ps[m], self.noise.p_q) - self.p[m]) / self.noise.p
        if self.use_x1:
            r = np.concatenate([(expected_reading(xs[m], self.noise.x1_q) - self.x1[m]) / self.noise.x1, rp])
        else:
            r = rp
        return np.where(np.isfinite(r), r, 1e3)

    @property
    def n_residuals(self) -> int:
        return int(self.mask.sum()) * (2 if self.use_x1 else 1)

    def groups(self) -> np.ndarray:
        g = self.group[self.mask]
        return np.concatenate([g, g]) if self.use_x1 else g


@dataclass
class StageResult:
    names: List[str]
    values: Dict[str, float]
    cov: np.ndarray            # of the values (SI), cluster-robust
    dof: int                   # segments - 1
    cost: float
    evaluations: int
    residuals: np.ndarray = field(repr=False, default_factory=lambda: np.zeros(0))


def _sandwich(J: np.ndarray, r: np.ndarray, groups: np.ndarray, n_groups: int) -> np.ndarray:
    """Cluster-robust covariance (CR1) of least squares with Jacobian J and residuals r. A
    direction the data do not see (an eigenvalue of J'J below 1e-12 of the largest) gets a huge
    variance rather than the zero a pseudo-inverse gives it: not identified, never confident."""
    lam, V = np.linalg.eigh(J.T @ J)
    floor = max(float(lam.max()), 1e-300) * 1e-12
    bread = (V / np.maximum(lam, floor)) @ V.T
    score = np.zeros((n_groups, J.shape[1]))
    np.add.at(score, groups, J * r[:, None])
    meat = score.T @ score
    G = max(n_groups, 2)
    c = G / (G - 1) * (r.size - 1) / max(r.size - J.shape[1], 1)
    cov = c * bread @ meat @ bread
    # The sandwich's meat is zero where J is (a direction no sample sees), so it would report
    # zero variance there: give such directions a huge one instead (finite, so that the
    # reparametrisation's products stay numbers).
    null = lam < floor
    if null.any():
        loading = np.sum(V[:, null] ** 2, axis=1)
        cov[np.diag_indices_from(cov)] = np.where(loading > 1e-6, 1e200, np.diag(cov))
    return cov


def fit_stage(problem: Problem, start: Dict[str, float], max_nfev: int = 60, f_scale: float = 3.0, loss: str = "soft_l1") -> StageResult:
    """Least squares of the problem's simulation error from ``start`` (soft L1 loss against the
    odd stick-slip event), then the cluster-robust covariance at the solution."""
    from scipy.optimize import least_squares
    th0 = problem.theta0(start)
    lo, hi = problem.bounds()
    th0 = np.clip(th0, lo + 1e-9, hi - 1e-9)
    sol = least_squares(problem.residuals, th0, bounds=(lo, hi), loss=loss, f_scale=f_scale,
                        x_scale="jac", diff_step=2e-3, max_nfev=max_nfev, method="trf")
    r = sol.fun
    # The robust fit as a weighted one for the covariance: for soft_l1, scipy's jac is
    # sqrt(rho' + 2 z rho'') J = (1 + z)^-3/4 J, and the score psi(r) J = rho'(z) r J is
    # (1 + z)^1/4 r times it.
    wt = (1.0 + (r / f_scale) ** 2) ** 0.25 if loss == "soft_l1" else np.ones_like(r)
    cov_th = _sandwich(sol.jac, r * wt, problem.groups(), problem.n_segments)
    names = problem.names
    scales = np.array([PARAMS[n].scale for n in names])
    cov = cov_th * np.outer(scales, scales)
    # Fs was fitted as Fs - Fc: Var(Fs) = Var(d) + Var(Fc) + 2 Cov(d, Fc).
    if "friction.Fs" in names and "friction.Fc" in names:
        i, j = names.index("friction.Fs"), names.index("friction.Fc")
        T = np.eye(len(names))
        T[i, j] = 1.0
        cov = T @ cov @ T.T
    return StageResult(names, problem.values(sol.x), cov, max(problem.n_segments - 1, 1), float(sol.cost),
                       problem.evaluations, r)


_RESTART: Dict[str, Any] = {}


def _restart_one(start: Dict[str, float]) -> StageResult:
    r = _RESTART
    return fit_stage(r["problem"], start, max_nfev=r["max_nfev"], loss=r["loss"])


def restart_stage(problem: Problem, best: StageResult, restarts: int, sigmas: float, max_nfev: int,
                  loss: str = "soft_l1", seed: int = 0, workers: int = 2) -> StageResult:
    """The cheapest of ``best`` and ``restarts`` refits of the same problem, each from a draw of
    N(best, (sigmas x the Jacobian's sd)^2) clipped to the search range. The stick-slip cost is
    rough: a fit can stop in a basin other than the lowest (docs/CALIBRATION.md, "Interval
    coverage"), which no interval around it shows. Deterministic for a seed (the starts are
    drawn here, the refits run on ``workers`` forked processes where fork exists)."""
    import multiprocessing as mp
    if restarts <= 0:
        return best
    rng = np.random.default_rng(seed)
    var = np.diag(best.cov)
    sd = np.where(np.isfinite(var) & (var > 0), np.sqrt(np.abs(var)), 0.0)
    starts = []
    for _ in range(restarts):
        z = rng.standard_normal(len(best.names))
        starts.append({n: float(np.clip(best.values[n] + sigmas * sd[i] * z[i], PARAMS[n].lo, PARAMS[n].hi))
                       for i, n in enumerate(best.names)})
    _RESTART.update(problem=problem, max_nfev=max_nfev, loss=loss)
    try:
        if workers > 1 and "fork" in mp.get_all_start_methods():
            with mp.get_context("fork").Pool(min(workers, restarts)) as pool:
                found = pool.map(_restart_one, starts)
        else:
            found = [_restart_one(st) for st in starts]
    finally:
        _RESTART.clear()
    out = best
    for r in found:  # in the starts' order: ties keep the earlier, so the result does not depend on workers
        if r.cost < out.cost:
            out = r
    return out


# --------------------------------------------------------------------- segment bootstrap
_BOOT: Dict[str, Any] = {}


def _boot_one(args: Tuple[int, int]) -> Dict[str, float]:
    seed, max_nfev = args
    b = _BOOT
    rng = np.random.default_rng(seed)
    pick = rng.integers(0, len(b["segments"]), len(b["segments"]))
    prob = Problem(b["recs"], [b["segments"][i] for i in pick], b["base"], b["names"], b["noise"], b["dead_time"])
    start = dict(b["start"])
    if b.get("spread") is not None:
        # Start away from the solution (a draw of its Jacobian covariance): a refit that starts
        # at the solution stays in its basin, so on the rough cost of stick-slip it would show
        # less spread than the estimator has.
        z = rng.standard_normal(len(b["names"])) @ b["spread"].T
        for n, dz in zip(b["names"], z):
            p = PARAMS[n]
            start[n] = float(np.clip(start[n] + dz, p.lo, p.hi))
    return fit_stage(prob, start, max_nfev=max_nfev).values


def _spread(cov: Optional[np.ndarray]) -> Optional[np.ndarray]:
    """A square root of a covariance (SI), its unbounded directions left out."""
    if cov is None:
        return None
    c = np.where(np.abs(cov) < 1e100, cov, 0.0)
    lam, V = np.linalg.eigh(0.5 * (c + c.T))
    return V * np.sqrt(np.clip(lam, 0.0, None))


def bootstrap(recs: Sequence[Record], segments: Sequence[Segment], base: Any, names: Sequence[str], noise: Noise,
              dead_time: float, start: Dict[str, float], reps: int = 10, max_nfev: int = 6, seed: int = 1,
              workers: int = 2, start_cov: Optional[np.ndarray] = None) -> np.ndarray:
    """Estimates refitted on segments drawn with replacement, each from ``start`` (the full
    fit's solution), or with ``start_cov`` (SI) from a draw of N(start, start_cov) clipped to the
    search range: the spread of the estimator over what else the bench could have logged,
    including the segments' measured initial states and their stick-slip events. Returns a
    (reps, len(names)) array (SI). Runs on ``workers`` forked processes where fork exists."""
    import multiprocessing as mp
    _BOOT.update(recs=recs, segments=list(segments), base=base, names=list(names), noise=noise,
                 dead_time=dead_time, start=dict(start), spread=_spread(start_cov))
    jobs = [(seed * 1000 + i, max_nfev) for i in range(reps)]
    try:
        if workers > 1 and "fork" in mp.get_all_start_methods():
            with mp.get_context("fork").Pool(workers) as pool:
                out = pool.map(_boot_one, jobs)
        else:
            out = [_boot_one(j) for j in jobs]
    finally:
        _BOOT.clear()
    return np.array([[v[n] for n in names] for v in out])
