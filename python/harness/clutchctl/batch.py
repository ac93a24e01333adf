"""Many closed-loop runs at once: parameter sweeps and Monte Carlo studies, fanned out over a
process pool (or any :class:`concurrent.futures.Executor`, e.g. a dask ``Client.get_executor()``)
and gathered into one numpy structured array, one row per run.

    >>> from clutchctl import batch
    >>> table = batch.sweep(base=dict(valveset=1, controller="III", realistic=True),
    ...                     grid={"Kl": [3500.0, 4000.0, 4500.0], "PS": [8e5, 9.5e5]})
    >>> table[["Kl", "PS", "t_02_max", "end_error_mm_max"]]
    >>> mc = batch.monte_carlo(200, {"Kl": ("normal", 4000.0, 200.0),
    ...                              "supply_open_delay": ("uniform", 0.3e-3, 0.7e-3)},
    ...                        base=dict(realistic=True, x1_noise=5e-6), seed=1)

A *case* is a small dict of plain values (this is what travels to the workers, never a Run):

* ``valveset`` (1 or 2, default 1), ``controller`` ('I' / 'II' / 'III' / ..., default 'III'),
  ``plant`` ('paper' default, 'realistic', 'truck') or ``realistic`` (the older flag),
  ``full_state`` (default False);
* the reference: ``reference`` = "benchmark" (default, the Fig. 2 reconstruction, played
  ``repeats`` times, default 2: the 9 s run) or a list of (end time [s], position [m]) steps;
* anything else is a parameter override of :func:`clutchctl.simulate` in SI units (``Kl``,
  ``PS``, ``eps``, ``supply_open_delay``, ``x1_noise``, ``seed``, ...; a key both know, such as
  ``Kl``, goes to both); ``plant.<key>`` overrides the plant's only (``plant.Kl``: a clutch the
  controller was not tuned on). (The paper plant's ideal valves deliver +-Umax whatever the
  pressures, so ``PS`` matters with the realistic plant.)

Each row holds the case's values and the run's metrics (from :func:`clutchctl.metrics.step_metrics`
and :func:`clutchctl.metrics.run_metrics`):

* ``t_02_max``, ``t_04_max`` [s]: the slowest step to within 0.2 / 0.4 mm (nan if a step never
  gets there), ``t_02_mean`` [s] over the steps that do, ``unsettled``: steps that never get
  within 0.2 mm;
* ``end_error_mm_max``, ``end_error_mm_mean`` [mm]: steady-state error over the steps;
* ``engage_steps``, ``engage_met``: steps with a target in the engage area, and those of them
  that meet the paper's requirement (:mod:`clutchctl.metrics`); ``engage_t_02_max`` [s] and
  ``engage_end_error_mm_max`` [mm]: the worst of those steps (nan if one never gets within
  0.2 mm, or there is none); ``max_overshoot_mm`` over all steps;
* ``openings_supply``, ``openings_exhaust``, ``air_supplied_g``, ``air_exhausted_g``: run totals;
* ``wall_s``: the run's own wall time; ``error``: '' or the message of a run that failed (with
  ``on_error="record"``; the default ``"raise"`` stops the batch with that message).

:data:`METRIC_UNITS` gives each metric's unit. A worker runs a case and computes its metrics in
one C++ call (``_core.run_table_metrics``: the loop logs only what the metrics read, and the
metrics are :func:`run_metrics`'s: the same C++ function) and sends back the
metrics, never the run.

On a cluster, the same call takes the cluster's executor: a dask ``Client(...).get_executor()``
of a dask-jobqueue (SLURM, PBS) or dask-kubernetes cluster (docs/PERFORMANCE.md, "Batch runs").
"""
from __future__ import annotations

import functools
import math
import os
import time
import uuid
from concurrent.futures import Executor, ProcessPoolExecutor, as_completed
from typing import Any, Callable, Dict, Iterable, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from . import _core, metrics, sequences
from ._extras import require
from .params import (CONTROLLER_PARTS, check_valveset, fields_of, plant_choice, typed_value, controller_params,
                     controller_type, plant_params, split_overrides)
from .progress import Progress
from .sim import PERIOD, check_period, check_reference

__all__ = ["METRICS", "METRIC_SIGNALS", "METRIC_UNITS", "as_dicts", "draw_cases", "monte_carlo", "run_batch",
           "run_case", "sweep"]

# Metric columns, in table order, and their units ("1": a count).
METRIC_UNITS = {
    "t_02_max": "s", "t_04_max": "s", "t_02_mean": "s", "unsettled": "1", "end_error_mm_max": "mm",
    "end_error_mm_mean": "mm", "engage_steps": "1", "engage_met": "1", "engage_t_02_max": "s",
    "engage_end_error_mm_max": "mm", "max_overshoot_mm": "mm", "openings_supply": "1",
    "openings_exhaust": "1", "air_supplied_g": "g", "air_exhausted_g": "g", "wall_s": "s",
}
METRICS = tuple(METRIC_UNITS)
INT_METRICS = frozenset({"unsettled", "engage_steps", "engage_met", "openings_supply", "openings_exhaust"})
_INT_METRICS = INT_METRICS
# What run_metrics reads of a Run (for simulate's signals=; the C++ path keeps less still).
METRIC_SIGNALS = ("ref", "x1", "w", "supply_cmd", "exhaust_cmd", "law", "air_in", "air_out")

Distribution = Union[Sequence[Any], Callable[[np.random.Generator, int], Sequence[Any]]]


# ---------------------------------------------------------------------------------------------
# The worker side: top-level functions of plain data, so that any executor can pickle them.

@functools.lru_cache(maxsize=8)
def _benchmark(repeats: int) -> np.ndarray:
    ref = sequences.benchmark(repeats)
    ref.setflags(write=False)  # shared by every run of a worker
    return ref


def _reference(spec: Any, repeats: Any) -> np.ndarray:
    if isinstance(spec, str):
        if spec != "benchmark":
            raise ValueError(f"reference must be 'benchmark' or a list of (end time [s], position [m]) "
                             f"steps, got {spec!r}")
        return _benchmark(int(repeats))
    return sequences.from_steps(spec)


@functools.lru_cache(maxsize=8)
def _checked_benchmark(repeats: int, x1_max: float, period: float) -> np.ndarray:
    return check_reference(_benchmark(repeats), x1_max, period)


_CHOICES = {"valveset": 1, "controller": "III", "plant": None, "realistic": None}  # and their defaults


def _params(c: Mapping[str, Any]) -> Tuple[Any, Any]:
    """(ControllerParams, PlantParams) of a case's keys: valveset, controller, plant, realistic,
    ``plant.<key>`` overrides for the plant only, and flat overrides for both. The cases of a
    Monte Carlo share their keys, so where each key goes is worked out once per set of keys
    (:func:`_plan`) and a case only sets its values on fresh presets: 0.08-0.14 -> 0.013-0.015 ms
    per Monte Carlo case. Anything the plan does not cover, and every error, takes the general
    path, so the objects and the messages are the same."""
    try:
        plan = _plan(*(c.get(k, v) for k, v in _CHOICES.items()), tuple(k for k in c if k not in _CHOICES))
        made = plan(c)
        if made is not None:
            return made
    except (ValueError, TypeError, AttributeError):
        pass
    return _params_general(dict(c))


def _params_general(c: Dict[str, Any]) -> Tuple[Any, Any]:
    """_params the long way (c's keys popped): the presets with keyword overrides, validated."""
    valveset, controller = c.pop("valveset", 1), c.pop("controller", "III")
    plant, realistic = c.pop("plant", None), c.pop("realistic", None)
    plant_only = {k[len("plant."):]: c.pop(k) for k in [k for k in c if k.startswith("plant.")]}
    c_over, p_over = split_overrides(c)
    return (controller_params(valveset, controller, **c_over),
            plant_params(valveset, None if realistic is None else bool(realistic), plant=plant,
                         **p_over, **plant_only))


def _part_of(obj: Any, key: str, parts: tuple) -> Optional[str]:
    """Where params._apply sets ``key`` on ``obj``: None (the object itself) or the part's name."""
    for part in (None, *parts):
        target = obj if part is None else getattr(obj, part)
        if not key.startswith("_") and hasattr(target, key) and not callable(getattr(target, key)):
            return part
    raise TypeError(key)


@functools.lru_cache(maxsize=32, typed=True)
def _plan(valveset: Any, controller: Any, plant: Any, realistic: Any, keys: Tuple[str, ...]) -> Callable:
    """case -> (ControllerParams, PlantParams) for cases of these choices and override keys, the
    same objects params.controller_params / plant_params make (the presets, then each override,
    typed as params.typed_value, in the case's order, then validated); None where the general path is
    needed (a validation message to give). Raises for what it does not cover (enum- or
    string-valued keys, unknown keys)."""
    vs, kind = check_valveset(valveset), controller_type(controller)
    preset = plant_choice(plant, None if realistic is None else bool(realistic))
    plant_only = [k for k in keys if k.startswith("plant.")]
    c_keys, p_keys = split_overrides(dict.fromkeys(k for k in keys if not k.startswith("plant.")))
    if set(p_keys) & {k[len("plant."):] for k in plant_only}:
        raise TypeError("a key given flat and with plant.")
    cp0, pp0 = _core.valveset_controller(vs, kind), _core.valveset_plant(vs, preset)

    def sets(obj: Any, parts: tuple, pairs: List[Tuple[str, str]]) -> List[Tuple[str, str, Optional[str], dict]]:
        out = []
        for source, key in pairs:
            part = _part_of(obj, key, parts)
            target = obj if part is None else getattr(obj, part)
            info = fields_of(type(target)).get(key) if hasattr(type(target), "fields") else None
            if key in ("type", "flow") or info is None or info["kind"] not in ("float", "int", "bool"):
                raise TypeError(key)  # converted or checked otherwise: the general path
            out.append((source, key, part, info))
        return out

    c_sets = sets(cp0, CONTROLLER_PARTS, [(k, k) for k in c_keys])
    p_sets = sets(pp0, ("model",), [(k, k) for k in p_keys] + [(k, k[len("plant."):]) for k in plant_only])

    def make(case: Mapping[str, Any]) -> Optional[Tuple[Any, Any]]:
        cp, pp = _core.valveset_controller(vs, kind), _core.valveset_plant(vs, preset)
        for obj, todo in ((cp, c_sets), (pp, p_sets)):
            for source, key, part, info in todo:
                setattr(obj if part is None else getattr(obj, part), key, typed_value(key, info, case[source]))
        if cp.validate() or pp.validate():
            return None
        return cp, pp

    return make


def _bands(period: float) -> Any:
    """The metric definitions for the C++ metrics (_core.table_metrics), from clutchctl.metrics."""
    bands = _core.MetricBands()
    for name, value in (("fine", metrics.BAND_FINE), ("coarse", metrics.BAND_COARSE),
                        ("end_window", metrics.END_WINDOW), ("reach_time", metrics.REQ_REACH_TIME),
                        ("steady_error", metrics.REQ_STEADY_ERROR), ("engage_lo", metrics.ENGAGE_AREA[0]),
                        ("engage_hi", metrics.ENGAGE_AREA[1]), ("period", period)):
        setattr(bands, name, value)
    return bands


_BANDS = _bands(PERIOD)


def run_case(case: Mapping[str, Any]) -> Dict[str, Any]:
    """One run of ``case`` (see the module docstring) -> its metrics as a dict of numbers.
    The run and its metrics are one C++ call (``_core.run_table_metrics``: the loop logs only
    what the metrics read, the metrics are :func:`run_metrics`'s), the
    checks those of :func:`clutchctl.simulate`."""
    c = dict(case)
    t = time.perf_counter()
    spec, repeats = c.pop("reference", "benchmark"), c.pop("repeats", 2)
    full_state = bool(c.pop("full_state", False))
    cp, pp = _params(c)
    check_period(cp, "controller")
    check_period(pp, "plant")
    if isinstance(spec, str) and spec == "benchmark":
        ref = _checked_benchmark(int(repeats), pp.model.x1_max, cp.period)
    else:
        ref = check_reference(_reference(spec, repeats), pp.model.x1_max, cp.period)
    out = _core.run_table_metrics(cp, pp, ref, full_state, _BANDS)
    out["wall_s"] = time.perf_counter() - t
    return out


def run_metrics(run: Any, period: float = PERIOD) -> Dict[str, Any]:
    """The table's metrics of one run (all but ``wall_s``): the numbers
    :func:`clutchctl.metrics.step_metrics` and :func:`clutchctl.metrics.run_metrics` give,
    computed over all the steps at once by the C++ table metrics (``_core.table_metrics``, the
    one implementation run_case uses too). tests/python/metrics_oracle.py keeps a numpy form as
    the oracle that tests/python/test_batch.py checks it against, bit for bit."""
    bands = _BANDS if period == PERIOD else _bands(period)
    return _core.table_metrics(np.asarray(run.ref, float), np.asarray(run.x1, float),
                               np.asarray(run.supply_cmd, np.int8), np.asarray(run.exhaust_cmd, np.int8),
                               np.asarray(run.air_in, float), np.asarray(run.air_out, float), bands)


class _Chunk:
    """A task's cases, opaque to the executor. dask walks a task's arguments (looking for futures
    to depend on) and, on a ``Client.get_executor()`` (pure by default), hashes them into the
    task's key: for chunks of 32 Monte Carlo cases that was ~0.3 ms of client CPU per run, about
    7 % of a run (cProfile: dask.tokenize and _task_spec.parse_input). dask takes an object it
    does not know as one value, and the token below (unique per chunk, so no two tasks share a
    key) replaces the hash."""

    __slots__ = ("cases", "token")

    def __init__(self, cases: List[Dict[str, Any]], token: str) -> None:
        self.cases, self.token = cases, token

    def __dask_tokenize__(self) -> str:
        return self.token


def _run_chunk(cases: Union[_Chunk, List[Dict[str, Any]]], record_errors: bool,
               worker: Callable[[Mapping[str, Any]], Dict[str, Any]] = run_case) -> List[Dict[str, Any]]:
    """Several cases per task: the per-task cost of an executor (~0.1-1 ms) stays small against
    runs of a few ms."""
    if isinstance(cases, _Chunk):
        cases = cases.cases
    out = []
    for case in cases:
        try:
            out.append(worker(case))
        except (ValueError, TypeError) as e:  # bad parameters: the message names them
            if not record_errors:
                raise ValueError(f"case {case!r}: {e}") from None
            out.append({"error": f"{type(e).__name__}: {e}"})
    return out


# ---------------------------------------------------------------------------------------------
# The caller side.

def run_batch(cases: Iterable[Mapping[str, Any]], *, executor: Union[Executor, str, None] = None,
              max_workers: Optional[int] = None, chunksize: Optional[int] = None,
              progress: bool = True, on_error: str = "raise", mp_context: Any = None,
              worker: Callable[[Mapping[str, Any]], Dict[str, Any]] = run_case) -> np.ndarray:
    """Runs every case and returns the table (a structured array, one row per case, in order).

    executor: None or "process" -> a ProcessPoolExecutor(max_workers) made and shut down here;
    "dask" -> a dask.distributed LocalCluster of max_workers single-threaded worker processes
    (extra ``dask``), made and closed here; "serial" -> in this process, one after the other; or
    any concurrent.futures.Executor (left running), e.g. ``Client(cluster).get_executor()``.
    chunksize: cases per task (default: about 4 tasks per worker, at most 32 cases on a process
    pool or another executor, at most 256 on dask; :func:`_default_chunksize`).
    progress: a bar on stderr with runs/s and the time left (clutchctl.progress: it draws on a
    terminal once the batch has taken 1 s; CLUTCHCTL_PROGRESS=1 forces it, e.g. in a notebook).
    on_error: "raise" (a run with bad parameters stops the batch) or "record" (its row gets
    nan metrics and the message in ``error``).
    mp_context: the multiprocessing context of the pool made here (default: the platform's; e.g.
    ``multiprocessing.get_context("forkserver")`` in a process that runs threads).
    worker: case -> dict of numbers (default :func:`run_case`); another one (a module-level
    function, so that it pickles) gives the table its own metric columns, the keys of its dicts.
    """
    cases = [dict(c) for c in cases]
    if on_error not in ("raise", "record"):
        raise ValueError(f"on_error must be 'raise' or 'record', got {on_error!r}")
    if max_workers is not None and (not isinstance(max_workers, int) or max_workers < 1):
        raise ValueError(f"max_workers must be a positive integer, got {max_workers!r}")
    if chunksize is not None and (not isinstance(chunksize, int) or chunksize < 1):
        raise ValueError(f"chunksize must be a positive integer, got {chunksize!r}")
    if isinstance(executor, str) and executor not in ("process", "dask", "serial"):
        raise ValueError(f"executor must be 'process', 'dask', 'serial' or an Executor, got {executor!r}")
    if not (executor is None or isinstance(executor, (str, Executor))):
        raise TypeError(f"executor must be None, 'process', 'dask', 'serial' or a concurrent.futures.Executor, "
                        f"got {type(executor).__name__}")
    keys = {k for c in cases for k in c}
    clash = sorted(keys & ((set(METRICS) if worker is run_case else set()) | {"index", "error"}))
    if clash:
        raise ValueError(f"case keys {clash} clash with the table's columns")
    record = on_error == "record"
    n = len(cases)
    results: List[Optional[Dict[str, Any]]] = [None] * n
    t0 = time.monotonic()

    def note(done: int) -> str:
        rate = done / max(time.monotonic() - t0, 1e-9)
        eta = (n - done) / rate if rate > 0 else float("inf")
        return f"{rate:.1f} runs/s, {eta:.0f} s left"

    with Progress(n, "batch", enabled=None if progress else False) as bar:
        if executor == "serial":
            for i, case in enumerate(cases):
                results[i] = _run_chunk([case], record, worker)[0]
                bar.advance(1, note(i + 1))
        else:
            own = executor in (None, "process", "dask")
            workers = max_workers or (os.cpu_count() or 1)
            size = chunksize or _default_chunksize(n, workers, executor)
            cluster = None
            if executor == "dask":
                cluster, pool = _dask_pool(workers)
            elif own:
                pool = ProcessPoolExecutor(max_workers=workers, mp_context=mp_context)
            else:
                pool = executor
            futures: Dict[Any, int] = {}
            batch_id = uuid.uuid4().hex
            try:
                for i in range(0, n, size):
                    task = _Chunk(cases[i:i + size], f"{batch_id}-{i}")
                    futures[pool.submit(_run_chunk, task, record, worker)] = i
                done = 0
                for fut in as_completed(futures):
                    i = futures[fut]
                    chunk = fut.result()  # re-raises a worker's error here
                    results[i:i + len(chunk)] = chunk
                    done += len(chunk)
                    bar.advance(len(chunk), note(done))
            except BaseException:
                for fut in futures:  # do not leave the rest running on a shared executor
                    fut.cancel()
                raise
            finally:
                if own:
                    pool.shutdown(wait=True, cancel_futures=True)
                if cluster is not None:
                    cluster.close()
    return _table(cases, results, record, None if worker is run_case else worker)


def _default_chunksize(n: int, workers: int, executor: Any) -> int:
    """About 4 tasks per worker (for the balance and the progress bar), at most 32 cases (~0.1 s
    of work) per task on a process pool, whose cost per task is ~0.5 ms, and at most 256 on dask
    (``"dask"`` or a distributed executor), whose scheduler, client and result transfer cost
    ~2-4 ms of CPU per task: 32-case tasks cost it 0.11-0.22 ms of client and scheduler CPU per
    run, 3-6 % of a run, 125-case ones 0.11-0.15 ms at load 4-5 (most of it then the cluster's
    housekeeping over the batch's wall time; docs/PERFORMANCE.md section 3)."""
    dask = executor == "dask" or type(executor).__module__.split(".")[0] == "distributed"
    return max(1, min(256 if dask else 32, math.ceil(n / (4 * workers))))


class _DaskPool(Executor):
    """A dask client's executor that closes its client on shutdown."""

    def __init__(self, client: Any) -> None:
        self.client, self._ex = client, client.get_executor()

    def submit(self, fn: Any, /, *args: Any, **kwargs: Any) -> Any:
        return self._ex.submit(fn, *args, **kwargs)

    def shutdown(self, wait: bool = True, *, cancel_futures: bool = False) -> None:
        self._ex.shutdown(wait=wait)
        self.client.close()


# dask's housekeeping, set for the clusters made here (and the one to set on a real cluster's
# workers): the statistical profiler (every 10 ms), the event-loop health tick (20 ms) and the
# memory and system monitors cost CPU per second of wall time; on 200 runs at load 15, dask's
# CPU over the bare runs was +33 % with dask's defaults and +25 % with these
# (docs/PERFORMANCE.md, "Batch runs").
DASK_CONFIG = {
    "distributed.worker.profile.enabled": False,
    "distributed.admin.tick.interval": "1s",
    "distributed.worker.memory.monitor-interval": "1s",
    "distributed.admin.system-monitor.interval": "5s",
}


def _dask_pool(workers: int) -> Tuple[Any, Executor]:
    """(LocalCluster, executor) of ``workers`` single-threaded worker processes."""
    distributed = require("distributed", "executor 'dask'")
    import dask
    # forkserver: the workers close in ~0.1 s instead of ~1-4 s with spawn's (measured).
    with dask.config.set({**DASK_CONFIG, "distributed.worker.multiprocessing-method": "forkserver"}):
        # (the nannies hand the config to their workers)
        cluster = distributed.LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                           dashboard_address=None)
    try:
        return cluster, _DaskPool(distributed.Client(cluster))
    except BaseException:
        cluster.close()
        raise


def sweep(base: Optional[Mapping[str, Any]] = None, grid: Optional[Mapping[str, Sequence[Any]]] = None,
          **kwargs: Any) -> np.ndarray:
    """Every combination of the ``grid`` values (a full factorial, last key varying fastest) on
    top of the ``base`` case. Keywords as :func:`run_batch`.

    >>> sweep(dict(valveset=2), {"eps": [1e-7, 4.5e-7, 1e-6], "PS": [8e5, 9.5e5]})
    """
    base, grid = dict(base or {}), dict(grid or {})
    for key, values in grid.items():
        if isinstance(values, (str, bytes)) or not hasattr(values, "__len__") or len(values) == 0:
            raise ValueError(f"grid[{key!r}] must be a non-empty list of values, got {values!r}")
    cases = [dict(base)]
    for key, values in grid.items():
        cases = [{**c, key: _plain(v)} for c in cases for v in values]
    return run_batch(cases, **kwargs)


def monte_carlo(n: int, distributions: Mapping[str, Distribution], *,
                base: Optional[Mapping[str, Any]] = None, seed: Optional[int] = 0,
                **kwargs: Any) -> np.ndarray:
    """``n`` runs with parameters drawn independently from ``distributions`` on top of ``base``.
    A distribution is ("uniform", low, high), ("normal", mean, std), ("lognormal", mean, sigma)
    of the underlying normal, ("choice", [values]), ("integers", low, high_exclusive), or a
    callable (rng, n) -> n values. Unless ``seed`` (the noise seed of the plant) is drawn or set
    in ``base``, every run gets its own noise seed. All draws come from
    numpy.random.default_rng(seed) in this process, so the table does not depend on the executor.
    Keywords as :func:`run_batch`.

    >>> monte_carlo(500, {"Kl": ("normal", 4000, 200), "PS": ("uniform", 8.5e5, 10e5)},
    ...             base=dict(realistic=True, x1_noise=5e-6), seed=7)
    """
    return run_batch(draw_cases(n, distributions, base=base, seed=seed), **kwargs)


def draw_cases(n: int, distributions: Mapping[str, Distribution], *,
               base: Optional[Mapping[str, Any]] = None, seed: Optional[int] = 0) -> List[Dict[str, Any]]:
    """The ``n`` cases :func:`monte_carlo` runs (same arguments), without running them."""
    if not isinstance(n, (int, np.integer)) or isinstance(n, bool) or n < 1:
        raise ValueError(f"n must be a positive integer, got {n!r}")
    n = int(n)
    rng = np.random.default_rng(seed)
    base = dict(base or {})
    columns = {key: _draw(key, spec, rng, n) for key, spec in distributions.items()}
    if "seed" not in columns and "seed" not in base:
        columns["seed"] = rng.integers(1, 2**63 - 1, size=n)
    return [{**base, **{k: _plain(v[i]) for k, v in columns.items()}} for i in range(n)]


def as_dicts(table: np.ndarray) -> List[Dict[str, Any]]:
    """The rows of a batch table as plain dicts."""
    return [{k: row[k].item() for k in table.dtype.names} for row in table]


# ---------------------------------------------------------------------------------------------
# Helpers

def _plain(v: Any) -> Any:
    """numpy scalars to Python ones, so that cases pickle small and print plainly."""
    return v.item() if isinstance(v, np.generic) else v


def _draw(key: str, spec: Distribution, rng: np.random.Generator, n: int) -> np.ndarray:
    if callable(spec):
        values = np.asarray(spec(rng, n))
        if values.shape != (n,):
            raise ValueError(f"distribution for {key!r} returned shape {values.shape}, expected ({n},)")
        return values
    if not isinstance(spec, (tuple, list)) or not spec or not isinstance(spec[0], str):
        raise ValueError(f"distribution for {key!r} must be (kind, ...) or a callable, got {spec!r}")
    kind, args = spec[0], tuple(spec[1:])
    shapes = {"uniform": 2, "normal": 2, "lognormal": 2, "integers": 2, "choice": 1}
    if kind not in shapes:
        raise ValueError(f"distribution for {key!r}: unknown kind {kind!r} "
                         f"(one of {', '.join(sorted(shapes))})")
    if len(args) != shapes[kind]:
        raise ValueError(f"distribution for {key!r}: {kind} takes {shapes[kind]} argument(s), got {args!r}")
    if kind == "choice":
        options = list(args[0])
        if not options:
            raise ValueError(f"distribution for {key!r}: choice needs at least one value")
        return np.array([options[i] for i in rng.integers(0, len(options), size=n)], dtype=object)
    return getattr(rng, kind)(*args, size=n)


def _column_dtype(values: List[Any]) -> Any:
    """bool / int64 / float64 / text; a key missing from some cases: float (nan) or text ('')."""
    present = [v for v in values if v is not None]
    complete = len(present) == len(values)
    if complete and all(isinstance(v, (bool, np.bool_)) for v in present):
        return np.bool_
    if complete and all(isinstance(v, (int, np.integer)) and not isinstance(v, bool) for v in present):
        return np.int64
    if present and all(isinstance(v, (int, float, np.integer, np.floating)) for v in present):
        return np.float64
    return f"U{max([len(str(v)) for v in present] + [1])}"


def _table(cases: List[Dict[str, Any]], results: List[Optional[Dict[str, Any]]], record: bool,
           worker: Optional[Callable[..., Any]] = None) -> np.ndarray:
    names, int_names = METRICS, _INT_METRICS
    if worker is not None:  # a custom worker: its own columns, typed by their values
        names = tuple(dict.fromkeys(k for r in results if r for k in r if k != "error"))
        clash = sorted(set(names) & ({"index", "error"} | {k for c in cases for k in c}))
        if clash:
            raise ValueError(f"{getattr(worker, '__name__', 'worker')} results {clash} clash with the case keys")
        int_names = {m for m in names if _column_dtype([r.get(m) for r in results if r and "error" not in r])
                     is np.int64}
    keys: List[str] = []
    for c in cases:
        keys += [k for k in c if k not in keys]
    cols = {k: [c.get(k) for c in cases] for k in keys}
    # A reference given as steps is shown as text; the table holds scalars only.
    for k, v in cols.items():
        if any(isinstance(x, (list, tuple, np.ndarray)) for x in v):
            cols[k] = [str(x) for x in v]
    dtype = [("index", np.int64)] + [(k, _column_dtype(v)) for k, v in cols.items()]
    dtype += [(m, np.int64 if m in int_names else np.float64) for m in names]
    errors = [r.get("error", "") if r else "" for r in results]
    if record:
        dtype.append(("error", f"U{max([len(e) for e in errors] + [1])}"))
    table = np.zeros(len(cases), dtype=dtype)
    table["index"] = np.arange(len(cases))
    for k, v in cols.items():
        kind = table.dtype[k].kind
        table[k] = [(math.nan if kind == "f" else "") if x is None else x for x in v]
    for m in names:
        fill = -1 if m in int_names else math.nan  # a failed run: no metric
        table[m] = [r[m] if r and m in r else fill for r in results]
    if record:
        table["error"] = errors
    return table
