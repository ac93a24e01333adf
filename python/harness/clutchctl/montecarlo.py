"""Monte Carlo of the benchmark: many runs of the 9 s benchmark with the plant's load, sensor
noise and valves drawn from stated distributions, through :mod:`clutchctl.batch`, seeded and
reproducible on any executor; the table to a file with units, and the distribution of the
requirement metrics.

    >>> from clutchctl import montecarlo
    >>> table = montecarlo.run(10_000, seed=1, executor="dask")      # or "process", "serial"
    >>> print(montecarlo.format_summary(montecarlo.summarize(table)))
    >>> montecarlo.write(table, "mc.parquet")                       # .npz, .csv, .parquet

    clutchctl montecarlo --runs 10000 --executor process --out mc.npz --json summary.json

The draws (:func:`distributions`; every one independent, all from ``numpy.random.default_rng(seed)``
in the calling process, so the table does not depend on the executor or the chunking):

* the plant's load ``plant.Kl`` [N], ``plant.Ml`` [N/m], ``plant.Ll`` [1/m]: normal about the
  valveset's preset, standard deviation ``load_spread`` (default 5 %) of it. The controller keeps
  its preset model: the draw is the clutch it was not tuned on.
* sensor noise (standard deviations): position ``x1_noise`` uniform in [0, 10] um, pressure
  ``p_noise`` uniform in [0, 2] kPa; every run its own noise ``seed``.
* the valves: rated flows ``umax_supply``, ``umax_exhaust`` [kg/s] uniform within
  +-``valve_spread`` (default 10 %) of the preset; with valve delays in the preset (the realistic
  plant, the default), each of the four switching delays [s] uniform in [0.5, 1.5] x its preset.

Other keys of ``distributions`` may be any case key of :mod:`clutchctl.batch` (a ``plant.``
prefix: the plant only).
"""
from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from pathlib import Path
from typing import Any, Dict, Mapping, Optional, Union

import numpy as np

from . import batch, metrics
from ._extras import require
from .params import controller_list, plant_argument, plant_params

__all__ = ["COLUMN_UNITS", "DEFAULT_BASE", "SUMMARY_METRICS", "cases", "distributions", "format_summary",
           "run", "summarize", "write"]

DEFAULT_BASE = dict(valveset=1, controller="III", plant="realistic", reference="benchmark", repeats=2)

# Unit of every column a Monte Carlo table can have ("1": a count or a dimensionless number).
COLUMN_UNITS: Dict[str, str] = {
    "index": "1", "valveset": "1", "controller": "", "plant": "", "reference": "", "repeats": "1",
    "plant.Kl": "N", "plant.Ml": "N/m", "plant.Ll": "1/m", "Kl": "N", "Ml": "N/m", "Ll": "1/m",
    "x1_noise": "m", "p_noise": "Pa", "seed": "1", "umax_supply": "kg/s", "umax_exhaust": "kg/s",
    "supply_open_delay": "s", "supply_close_delay": "s", "exhaust_open_delay": "s",
    "exhaust_close_delay": "s", "dead_time": "s", "eps": "J",
    **batch.METRIC_UNITS, "error": "",
}

# The requirement metrics (docs: clutchctl.metrics) whose distribution the summary gives.
SUMMARY_METRICS = ("engage_t_02_max", "engage_end_error_mm_max", "t_04_max", "end_error_mm_max",
                   "max_overshoot_mm", "openings_supply", "air_supplied_g", "wall_s")
QUANTILES = (0.05, 0.5, 0.95)


def distributions(valveset: int = 1, plant: str = "realistic", load_spread: float = 0.05,
                  valve_spread: float = 0.10) -> Dict[str, Any]:
    """The draws of the module docstring for this preset, as :func:`clutchctl.batch.monte_carlo`
    distributions (SI units)."""
    if not (0 <= load_spread < 0.3 and 0 <= valve_spread < 0.5):
        raise ValueError(f"load_spread must be in [0, 0.3) and valve_spread in [0, 0.5), "
                         f"got {load_spread!r}, {valve_spread!r}")
    pp = plant_params(valveset, plant=plant)
    m = pp.model
    out: Dict[str, Any] = {f"plant.{k}": ("normal", getattr(m, k), load_spread * getattr(m, k))
                           for k in ("Kl", "Ml", "Ll")}
    out["x1_noise"] = ("uniform", 0.0, 10e-6)
    out["p_noise"] = ("uniform", 0.0, 2e3)
    for k in ("umax_supply", "umax_exhaust"):
        v = getattr(pp, k)
        out[k] = ("uniform", (1 - valve_spread) * v, (1 + valve_spread) * v)
    for k in ("supply_open_delay", "supply_close_delay", "exhaust_open_delay", "exhaust_close_delay"):
        v = getattr(pp, k)
        if v > 0:
            out[k] = ("uniform", 0.5 * v, 1.5 * v)
    return out


def run(runs: int = 10_000, *, seed: int = 0, base: Optional[Mapping[str, Any]] = None,
        dists: Optional[Mapping[str, Any]] = None, **kwargs: Any) -> np.ndarray:
    """``runs`` runs of ``base`` (default :data:`DEFAULT_BASE`: the 9 s benchmark, valveset 1,
    controller III, realistic plant) with ``dists`` (default :func:`distributions` of the base's
    valveset and plant) drawn from ``seed``. Keywords as :func:`clutchctl.batch.run_batch`
    (executor None / "process", "serial", "dask" or an Executor; max_workers; chunksize;
    progress; on_error)."""
    return batch.run_batch(cases(runs, seed=seed, base=base, dists=dists), **kwargs)


def cases(runs: int, *, seed: int = 0, base: Optional[Mapping[str, Any]] = None,
          dists: Optional[Mapping[str, Any]] = None) -> list:
    """The cases :func:`run` runs (same arguments): plain dicts, one per run."""
    b = dict(DEFAULT_BASE if base is None else base)
    if dists is None:
        dists = distributions(int(b.get("valveset", 1)), str(b.get("plant") or "paper"))
    return batch.draw_cases(runs, dists, base=b, seed=seed)


def _wilson(k: int, n: int, z: float = 1.96) -> tuple:
    """95 % Wilson interval of a pass fraction k / n."""
    if n == 0:
        return (math.nan, math.nan)
    p = k / n
    d = 1 + z * z / n
    c = (p + z * z / (2 * n)) / d
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    return (max(0.0, c - h), min(1.0, c + h))


def summarize(table: np.ndarray) -> Dict[str, Any]:
    """The distribution of the requirement metrics over the runs: per metric of
    :data:`SUMMARY_METRICS` its unit, mean, std, min, the 5 / 50 / 95 % quantiles and max over the
    runs where it is finite, and ``never`` (runs where it is nan: an engage step never got within
    0.2 mm, or the run failed); the requirement (every engage-area step reaches 0.2 mm within
    0.1 s and stays within 0.2 mm): runs that meet it, their fraction and its 95 % Wilson
    interval; the run count and the failed runs. JSON-ready (nan as None)."""
    names = table.dtype.names
    failed = int(np.count_nonzero(table["error"] != "")) if "error" in names else 0
    ok = table["error"] == "" if "error" in names else np.ones(len(table), bool)
    out: Dict[str, Any] = {"runs": int(len(table)), "failed": failed, "metrics": {}}
    for m in SUMMARY_METRICS:
        if m not in names:
            continue
        v = table[m][ok].astype(float)
        if m in batch.INT_METRICS:
            v = np.where(v < 0, np.nan, v)
        fin = v[np.isfinite(v)]
        stats: Dict[str, Any] = {"unit": COLUMN_UNITS.get(m, ""), "never": int(v.size - fin.size)}
        if fin.size:
            q = np.quantile(fin, QUANTILES)
            stats.update(mean=float(fin.mean()), std=float(fin.std(ddof=1)) if fin.size > 1 else 0.0,
                         min=float(fin.min()), p05=float(q[0]), p50=float(q[1]), p95=float(q[2]),
                         max=float(fin.max()))
        out["metrics"][m] = stats
    steps, met = table["engage_steps"][ok], table["engage_met"][ok]
    passed = int(np.count_nonzero((steps > 0) & (met == steps)))
    n = int(np.count_nonzero(steps > 0))
    lo, hi = _wilson(passed, n)
    out["requirement"] = {"runs_with_engage_steps": n, "runs_met": passed,
                          "fraction_met": passed / n if n else None,
                          "fraction_met_95ci": [lo, hi] if n else None,
                          "engage_steps": int(steps.sum()), "engage_steps_met": int(met.sum())}
    return out


def format_summary(s: Mapping[str, Any]) -> str:
    """The summary as a small text table."""
    lines = [f"  {s['runs']} runs, {s['failed']} failed",
             f"  {'metric':26s} {'unit':5s} {'mean':>9s} {'std':>9s} {'min':>9s} {'p5':>9s} "
             f"{'p50':>9s} {'p95':>9s} {'max':>9s}  never"]
    for m, st in s["metrics"].items():
        vals = " ".join(f"{st[k]:9.4g}" if k in st else f"{'-':>9s}"
                        for k in ("mean", "std", "min", "p05", "p50", "p95", "max"))
        lines.append(f"  {m:26s} {st['unit']:5s} {vals}  {st['never']}")
    r = s["requirement"]
    if r["runs_with_engage_steps"]:
        lo, hi = r["fraction_met_95ci"]
        lines.append(f"  requirement met in {r['runs_met']} of {r['runs_with_engage_steps']} runs "
                     f"({100 * r['fraction_met']:.1f} %, 95 % CI {100 * lo:.1f}-{100 * hi:.1f} %); "
                     f"engage steps met {r['engage_steps_met']} of {r['engage_steps']}")
    else:
        lines.append("  requirement: no run has an engage-area step")
    return "\n".join(lines)


def write(table: np.ndarray, path: Union[str, Path], meta: Optional[Mapping[str, Any]] = None) -> Path:
    """The table to ``path`` by its suffix, units with it: ``.npz`` (one array per column, plus
    ``units`` and ``meta`` as JSON strings), ``.csv`` (header 'name[unit]'), ``.parquet``
    (pyarrow, extra ``parquet``; each field's unit in its metadata, b"unit", and ``meta`` in the
    schema metadata)."""
    path = Path(path)
    names = table.dtype.names
    units = {n: COLUMN_UNITS.get(n, "") for n in names}
    meta_json = json.dumps(dict(meta or {}), default=str)
    suffix = path.suffix.lower()
    if suffix == ".npz":
        np.savez(path, **{n: table[n] for n in names}, units=np.array(json.dumps(units)),
                 meta=np.array(meta_json))
    elif suffix == ".csv":
        cols = [table[n] for n in names]
        with open(path, "w", encoding="utf-8") as f:
            f.write(",".join(f"{n}[{units[n]}]" if units[n] else n for n in names) + "\n")
            for i in range(len(table)):
                f.write(",".join(_cell(c[i]) for c in cols) + "\n")
    elif suffix == ".parquet":
        pq = require("pyarrow.parquet", "montecarlo --out FILE.parquet")
        import pyarrow as pa
        fields = [pa.field(n, pa.from_numpy_dtype(table.dtype[n]), metadata={b"unit": units[n].encode()})
                  for n in names]
        arrays = [pa.array(table[n]) for n in names]
        schema = pa.schema(fields, metadata={b"clutchctl": meta_json.encode()})
        pq.write_table(pa.Table.from_arrays(arrays, schema=schema), path)
    else:
        raise ValueError(f"{path}: the results file must end in .npz, .csv or .parquet")
    return path


def _cell(v: Any) -> str:
    if isinstance(v, (np.floating, float)):
        return "" if math.isnan(v) else repr(float(v))
    return str(v.item() if isinstance(v, np.generic) else v)


# ---------------------------------------------------------------------------------------------
# clutchctl montecarlo

def _cmd(args: argparse.Namespace) -> int:
    base = dict(DEFAULT_BASE, valveset=args.valveset, controller=args.controller, plant=args.plant,
                repeats=args.repeats)
    dists = distributions(args.valveset, args.plant, args.load_spread, args.valve_spread)
    executor = None if args.executor == "process" else args.executor
    c0, t0 = os.times(), time.perf_counter()
    table = run(args.runs, seed=args.seed, base=base, dists=dists, executor=executor,
                max_workers=args.workers, chunksize=args.chunksize, on_error="record")
    wall, c1 = time.perf_counter() - t0, os.times()
    s = summarize(table)
    s["wall_s"] = wall
    # This process and the pool's workers (reaped at its shutdown): dask workers not included.
    s["cpu_s"] = sum(getattr(c1, f) - getattr(c0, f) for f in ("user", "system", "children_user", "children_system"))
    s["seed"], s["base"] = args.seed, base
    s["distributions"] = {k: list(v) for k, v in dists.items()}
    if args.out:
        write(table, args.out, meta={k: s[k] for k in ("seed", "base", "distributions")})
    print(f"Monte Carlo of the benchmark: {args.runs} runs, valveset {args.valveset}, controller "
          f"{args.controller}, {args.plant} plant, seed {args.seed}, executor {args.executor}: "
          f"{wall:.1f} s ({args.runs / wall:.1f} runs/s)")
    print(format_summary(s))
    if args.out:
        print(f"  table: {args.out}")
    if args.json:
        text = json.dumps(metrics.to_jsonable(s), indent=2)
        if args.json == "-":
            print(text)
        else:
            Path(args.json).write_text(text + "\n", encoding="utf-8")
    return 1 if s["failed"] else 0


def register_cli(subparsers: Any) -> None:
    """Adds ``clutchctl montecarlo``."""
    from .cli_common import positive_int as _positive_int
    s = subparsers.add_parser(
        "montecarlo", help="the benchmark under drawn load, noise and valves: many runs, the metrics' distribution",
        description="Runs the benchmark many times with the plant's load (Kl, Ml, Ll), sensor noise and "
                    "valve parameters drawn (clutchctl.montecarlo), prints the distribution of the "
                    "requirement metrics and writes the table (one row per run, units with it).")
    s.add_argument("--runs", type=_positive_int, default=1000, help="number of runs (default 1000)")
    s.add_argument("--seed", type=int, default=0, help="seed of every draw (default 0)")
    s.add_argument("--executor", choices=("process", "dask", "serial"), default="process",
                   help="a process pool (default), a local dask.distributed cluster of --workers "
                        "processes (extra 'dask'), or this process")
    s.add_argument("--workers", type=_positive_int, default=None, help="worker processes (default: CPU count)")
    s.add_argument("--chunksize", type=_positive_int, default=None, help="runs per task (default: about "
                   "4 tasks per worker, at most 32 runs on the pool, 256 on dask)")
    s.add_argument("--valveset", type=int, choices=(1, 2), default=1)
    s.add_argument("--controller", default="III", help=controller_list("III"))
    s.add_argument("--plant", type=plant_argument, default="realistic", metavar="{paper,realistic,truck,FILE.toml}",
                   help="the preset the draws scatter (default realistic), or a calibration of `clutchctl "
                        "calibrate` (clutch.toml)")
    s.add_argument("--repeats", type=_positive_int, default=2, help="benchmark plays per run (default 2: 9 s)")
    s.add_argument("--load-spread", type=float, default=0.05, metavar="FRACTION",
                   help="standard deviation of Kl, Ml, Ll as a fraction of the preset (default 0.05)")
    s.add_argument("--valve-spread", type=float, default=0.10, metavar="FRACTION",
                   help="half-width of the uniform rated-flow draws as a fraction (default 0.10)")
    s.add_argument("--out", metavar="FILE", help="the table: .npz, .csv (units in the header) or .parquet")
    s.add_argument("--json", metavar="FILE", help="the summary as JSON into FILE ('-': stdout)")
    s.set_defaults(fn=_cmd)


if __name__ == "__main__":  # python -m clutchctl.montecarlo ...
    from .cli import main
    sys.exit(main(["montecarlo", *sys.argv[1:]]))
