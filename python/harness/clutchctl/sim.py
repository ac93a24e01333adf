"""Closed-loop simulation: the whole run executes in C++ (one call per run)."""
from __future__ import annotations

import os
from pathlib import Path
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union, get_args

import numpy as np

from . import _core
from .params import (ControllerKind, ControllerName, PlantKind, Valveset, _validated, controller_params,
                     controller_type, plant_params, split_overrides)

# The vocabulary of a run, from the C++ core (never a Python copy): the tick period [s] and the
# dead band [m] of the default ControllerParams, for where no params are at hand, and the names
# of the law and reason codes (index = the code in run.law / run.reason).
PERIOD = _core.ControllerParams().period
DEAD_BAND = _core.ControllerParams().dead_band
LAW_NAMES = tuple(_core.to_string(v) for v in sorted(_core.Law.__members__.values(), key=int))
REASON_NAMES = tuple(_core.to_string(v) for v in sorted(_core.OffReason.__members__.values(), key=int))
_CONTROLLER_NAMES = {controller_type(n): n for n in get_args(ControllerName)}


class Signals:
    """Named signals of equal length as numpy arrays: attributes (``r.x1``) and items
    (``r["x1"]``); ``r.signals`` is the dict."""

    def __init__(self, signals: Dict[str, np.ndarray]) -> None:
        self.signals = signals

    def __getattr__(self, name: str) -> np.ndarray:
        try:
            return self.__dict__["signals"][name]
        except KeyError:
            raise AttributeError(name) from None

    def __getitem__(self, name: str) -> np.ndarray:
        return self.signals[name]

    def __len__(self) -> int:
        return len(next(iter(self.signals.values()), ()))  # any column: a subset may lack t

    def keys(self):
        return self.signals.keys()

    def _summary(self) -> str:
        n = len(next(iter(self.signals.values()), ()))
        t = self.signals.get("t")
        span = f", t = {t[0]:g} to {t[-1]:g} s" if t is not None and n else ""
        return f"{n} samples{span}; signals: " + " ".join(self.signals)

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self._summary()})"


class Run(Signals):
    """Every logged signal of a run, one sample per 1 ms period, as numpy arrays (SI units):

    t [s], ref [m], x1 [m], x2 [m/s] (true), x2_hat [m/s] (the controller's estimate),
    x3 [J] (true p V), x3_hat [J] (p_meas V(x1_meas)), x3_err [J], p [Pa] (true),
    x1_meas [m], p_meas [Pa], w (+1 supply / 0 closed / -1 exhaust), supply_cmd, exhaust_cmd,
    supply_open, exhaust_open (physical valve states), law (0 off / 1 local / 2 global),
    reason (see REASON_NAMES), timing_limited, V1, V2, s, z1, z2, z3, air_in [kg], air_out [kg];
    with the truck plant's supply tank on, also ps [Pa] (the tank's absolute pressure; the
    other plants have no such column: test ``"ps" in run.keys()``); with controller IV, also
    its load estimate Kl_hat [N], Ml_hat [N/m], Ll_hat [1/m], Fc_hat [N], its confidence
    p_eq_std [Pa] (std of the equilibrium pressure at the reference) and iv_mode (0 settle,
    1 move, 2 pulse, 3 hold, 4 release).

    Signals are attributes (``run.x1``) and items (``run["x1"]``); ``run.signals`` is the dict;
    ``run.controller`` and ``run.plant`` are the parameters it ran with.
    """

    def __init__(self, signals: Dict[str, np.ndarray], controller: Any, plant: Any) -> None:
        super().__init__(signals)
        self.controller = controller
        self.plant = plant
        self.changes: List[Tuple[float, Any]] = []  # the plant change schedule it ran with (simulate)

    # Other formats: clutchctl.interop (pandas, python-control, MDF4 and parquet are extras).
    @property
    def units(self) -> Dict[str, str]:
        """signal -> SI unit ("1": dimensionless; "mixed": V1, V2, s)."""
        from . import interop
        return interop.units(self)

    def to_pandas(self) -> Any:
        """A DataFrame indexed by t [s], units in ``df.attrs["units"]`` (extra ``parquet``)."""
        from . import interop
        return interop.to_pandas(self)

    def to_timeresponse(self) -> Any:
        """python-control's ``TimeResponseData`` (extra ``control``)."""
        from . import interop
        return interop.to_timeresponse(self)

    def __repr__(self) -> str:
        kind = getattr(self.controller, "type", None)
        name = _CONTROLLER_NAMES.get(kind, str(kind)) if kind is not None else "?"
        return f"Run(controller {name}, {self._summary()})"


def check_reference(reference: Any, x1_max: float = 0.025, period: float = PERIOD) -> np.ndarray:
    """A 1-D float array in [0, x1_max] m, or ValueError naming the first bad sample (and its
    time, at ``period`` [s] per sample)."""
    ref = np.asarray(reference, dtype=float)
    if ref.ndim != 1 or ref.size == 0:
        raise ValueError(f"reference must be a non-empty 1-D sequence of positions [m], got shape {ref.shape}")
    bad = ~np.isfinite(ref) | (ref < 0) | (ref > x1_max)
    if bad.any():
        k = int(np.argmax(bad))
        raise ValueError(f"reference sample {k} (t = {k * period:.3f} s) is {ref[k]!r} m: "
                         f"must be finite and in [0, {x1_max}] m (positions are in metres)")
    return np.ascontiguousarray(ref)


def check_period(params: Any, which: str) -> None:
    """The run's tick is the reference's sample period (PERIOD, 1 ms): the reference, every
    metric and every time axis count samples at 1 ms, so another period would silently
    stretch the run (period=0.002: a 9 s sequence run for 18 s, reported as 9 s)."""
    if params.period != PERIOD:
        raise ValueError(f"period must be {PERIOD:g} s, the sample period of the reference, the metrics "
                         f"and the time axes (got {params.period:g} s for the {which}); other periods "
                         "are not supported")


def _resolve(reference: Any, controller: Union[ControllerKind, _core.ControllerParams], valveset: Valveset,
             realistic: Optional[bool], plant: Union[_core.PlantParams, PlantKind, None],
             overrides: Dict[str, Any]) -> Tuple[Any, Any, np.ndarray]:
    """(ControllerParams, PlantParams, reference array) from simulate's arguments, validated."""
    c_over, p_over = split_overrides(overrides)
    if isinstance(controller, _core.ControllerParams):
        if c_over:
            raise TypeError(f"controller overrides {sorted(c_over)} given with ready ControllerParams")
        cp = _validated(controller)
    else:
        cp = controller_params(valveset, controller, **c_over)
    if plant is not None and not isinstance(plant, (str, os.PathLike)):
        if p_over:
            raise TypeError(f"plant overrides {sorted(p_over)} given with ready PlantParams")
        pp = _validated(plant)
    else:
        pp = plant_params(valveset, realistic, plant=plant, **p_over)
    check_period(cp, "controller")
    check_period(pp, "plant")
    return cp, pp, check_reference(reference, pp.model.x1_max, cp.period)


def _log_options(signals: Optional[Sequence[str]], every: int) -> Tuple[Optional[List[str]], int]:
    if isinstance(signals, str):
        raise TypeError(f"signals must be a sequence of names, e.g. ({signals!r},), not a string")
    if int(every) != every or every < 1:
        raise ValueError(f"every must be a whole number of periods >= 1, got {every!r}")
    return (None if signals is None else list(signals)), int(every)


def simulate(reference: Any, controller: Union[ControllerKind, _core.ControllerParams] = "III",
             valveset: Valveset = 1, *, realistic: Optional[bool] = None,
             plant: Union[_core.PlantParams, PlantKind, None] = None, full_state: bool = False,
             signals: Optional[Sequence[str]] = None, every: int = 1,
             changes: Optional[Sequence[Tuple[float, Any]]] = None, **overrides: Any) -> Run:
    """Runs the closed loop on ``reference`` (positions [m] at 1 ms) and returns a :class:`Run`.

    controller: 'I' (local), 'II' (global), 'III' (dual mode), 'IV' (robust), 'PID' or 'SMC'
    (the baselines), or a ready ControllerParams.
    valveset: 1 or 2 (Appendix A presets). plant: the preset by name, 'paper' (default),
    'realistic' (Table II/IV valve delays, orifice flow) or 'truck' (realistic with friction, a
    supply tank, off-datasheet valve capacities, sensor quantisation), a calibration file
    ('clutch.toml' of ``clutchctl calibrate``: this clutch's model), or a ready PlantParams.
    realistic: the older spelling of plant='realistic'. full_state: give the controller the true
    velocity instead of the filtered estimate. Other keywords override parameters of the presets
    (SI units; a key both know, such as Kl, goes to both), e.g. ``eps=1e-5``, ``Kl=4500``,
    ``x1_noise=5e-6``, ``seed=2``.
    signals: log only these columns, e.g. ``("t", "x1", "p")`` (default all); every: log every
    N-th period only (samples at t = 0, N, 2N, ... ms; the loop itself still runs every 1 ms, so
    the kept samples equal those of the full run). The metrics expect full, undecimated runs.
    changes: a plant that changes while the run goes on (the controller is not told):
    ``[(t, change), ...]`` in increasing time [s], each change a ``_core.PlantChange`` or a dict of
    its fields (factors on Kl, Ml, Ll, supply_capacity, exhaust_capacity, close_delay; a supply
    ceiling supply_max [Pa abs]), linear between knots, applied in C++ at the start of every
    period (``Plant.set_changes``); ``run.changes`` keeps them.
    """
    cp, pp, ref = _resolve(reference, controller, valveset, realistic, plant, overrides)
    names, every = _log_options(signals, every)
    knots = change_knots(changes)
    run = Run(_core.run_closed_loop(cp, pp, ref, full_state, names, every, knots), cp, pp)
    run.changes = knots
    return run


def change_knots(changes: Optional[Sequence[Tuple[float, Any]]]) -> List[Tuple[float, Any]]:
    """[(t [s], PlantChange), ...] from (t, PlantChange or dict of its fields) pairs; [] for None."""
    out = []
    for t, c in changes or ():
        out.append((float(t), c if isinstance(c, _core.PlantChange) else _core.PlantChange(**dict(c))))
    return out


def simulate_to_file(reference: Any, path: Union[str, Path], controller: Union[ControllerKind, _core.ControllerParams] = "III",
                     valveset: Valveset = 1, *, chunk_s: float = 60.0, realistic: Optional[bool] = None,
                     plant: Union[_core.PlantParams, PlantKind, None] = None, full_state: bool = False,
                     signals: Optional[Sequence[str]] = None, every: int = 1, **overrides: Any) -> Path:
    """:func:`simulate` for long runs: the loop runs in C++ in chunks of ``chunk_s`` seconds
    (controller and plant kept alive between chunks, so the result is bit-identical to one
    run), and each chunk is appended to ``path``, a directory with one ``<signal>.npy`` per
    signal. Memory stays at one chunk's log whatever the length (besides the reference).
    Read it back with :func:`open_run` (memory-mapped). Returns ``path``."""
    cp, pp, ref = _resolve(reference, controller, valveset, realistic, plant, overrides)
    names, every = _log_options(signals, every)
    chunk = int(round(chunk_s / cp.period))
    if chunk < 1:
        raise ValueError(f"chunk_s must be at least one period ({cp.period:g} s), got {chunk_s!r}")
    loop = _core.ClosedLoop(cp, pp, full_state, names, every)
    out = Path(path)
    out.mkdir(parents=True, exist_ok=True)
    total = -(-len(ref) // every)  # samples logged over the whole run: known before it starts
    files: Dict[str, Any] = {}
    try:
        for k in range(0, len(ref), chunk):
            for name, col in loop.run(ref[k:k + chunk]).items():
                if name not in files:
                    files[name] = open(out / f"{name}.npy", "wb")
                    header = {"descr": np.lib.format.dtype_to_descr(col.dtype), "fortran_order": False,
                              "shape": (total,)}
                    np.lib.format.write_array_header_1_0(files[name], header)
                files[name].write(col.tobytes())
    finally:
        for f in files.values():
            f.close()
    return out


def open_run(path: Union[str, Path], mmap: bool = True) -> Signals:
    """The signals :func:`simulate_to_file` wrote to ``path``, memory-mapped (``mmap=True``) so
    that an hour-long run opens without being read into memory."""
    files = sorted(Path(path).glob("*.npy"))
    if not files:
        raise FileNotFoundError(f"{path}: no <signal>.npy files (written by simulate_to_file)")
    return Signals({f.stem: np.load(f, mmap_mode="r" if mmap else None) for f in files})
