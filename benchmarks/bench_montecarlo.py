"""The Monte Carlo batch against the bare simulation of the same runs: CPU and wall per run, the
overhead ratio, runs per second per core, on a process pool and on a dask LocalCluster. Run by
hand:

    python benchmarks/bench_montecarlo.py --runs 1000 --rounds 3 --workers 2

Each round measures, side by side in this process (in an order rotated per round, below):

* ``bare``: ``clutchctl.simulate`` of the same cases (the Monte Carlo draw), with
  their parameters built beforehand (so it is the simulation alone, all signals logged, as a
  user calls it), in this process: the reference cost of a run;
* ``bare xN``: the same bare loop split over ``--workers`` forked processes running at once,
  each timing only its own loop: the cost of a run when every core is busy (on a VM's vCPUs,
  which may share a physical core and its caches, a run costs more CPU when its neighbour is
  busy; that is not the batch's doing, so the pooled batches are also compared with this);
* ``lean``: the batch's own run call (``_core.run_table_metrics``: the loop logging only what
  the metrics read, and the metrics) over the same pre-built cases, in this process: the work a
  batch run does without the batch (the stricter reference, since it logs less than ``bare``);
  ``lean xN`` the same on ``--workers`` forked processes at once (as ``bare xN``);
* ``serial``: the batch in this process (``executor="serial"``: the parameters, then the run
  and its metrics in one C++ call, logging only what the metrics read);
* ``process``: the batch on a process pool of ``--workers`` processes (started and stopped
  inside the measurement, so the pool's start-up is in it);
* ``dask``: the batch on a dask.distributed LocalCluster of ``--workers`` single-threaded worker
  processes with ``batch.DASK_CONFIG`` (``--dask-defaults``: dask's own settings), started
  before the measurement (a cluster is long-lived; its start-up is printed apart).

``--parts`` prints instead what a batch run is made of, each part timed alone (best of
``--rounds`` passes over the first 200 cases, ``time.process_time``, in this process): the
parameters of a case (the general path and the per-key-set plan ``batch._params`` uses), the
bare run, the run logging the old metric signals, the C++ run with its metrics
(``_core.run_table_metrics``), the metrics alone in Python (``batch.run_metrics``, the
reference) and in C++ (``_core.table_metrics``), and ``batch.run_case`` whole.

CPU is user + system time: this process and, for the pool, its reaped workers (``os.times``);
for dask, each worker process's own ``os.times`` read through ``client.run`` before and after,
plus this process (client and scheduler). The overhead of a batch is its CPU per run over the
bare CPU per run, minus 1 (and, for the pooled batches, over ``bare xN``'s). The phases of a
round run in an order rotated from round to round, so a drift of the machine's speed does not
always favour the same phase. The machine is shared: the load average is printed with each round.
"""
from __future__ import annotations

import argparse
import os
import statistics
import sys
import time

import numpy as np

import clutchctl
from clutchctl import batch, montecarlo, sequences


def _cpu_self() -> float:
    t = os.times()
    return t.user + t.system


def _cpu_all() -> float:
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


def _worker_cpu() -> float:
    t = os.times()
    return t.user + t.system


def _warm_up() -> None:
    """A worker's first import of clutchctl (when this function arrives) and one run, outside
    the measurement: the cluster is long-lived, as the pool's forked workers have clutchctl
    imported already."""
    batch.run_case(dict(montecarlo.DEFAULT_BASE, repeats=1))


def same(a: np.ndarray, b: np.ndarray) -> bool:
    """Equal tables but for the runs' own wall times (nan equal to nan)."""
    return all(np.array_equal(a[n], b[n], equal_nan=a.dtype[n].kind == "f")
               for n in a.dtype.names if n != "wall_s")


def _build(cs) -> list:
    built = []
    for case in cs:
        c = dict(case)
        ref = batch._reference(c.pop("reference"), c.pop("repeats"))
        c.pop("full_state", None)
        built.append((ref, *batch._params(c)))
    return built


def bare(built) -> tuple:
    """(CPU, wall) per run of simulate alone, parameters built beforehand."""
    c0, t0 = _cpu_self(), time.perf_counter()
    for ref, cp, pp in built:
        clutchctl.simulate(ref, cp, plant=pp)
    return (_cpu_self() - c0) / len(built), (time.perf_counter() - t0) / len(built)


def lean(built) -> tuple:
    """(CPU, wall) per run of the batch's own run call alone (``_core.run_table_metrics``: the
    loop logging only what the metrics read, and the metrics), parameters built beforehand: the
    same work a batch run does, without the batch."""
    from clutchctl import _core
    c0, t0 = _cpu_self(), time.perf_counter()
    for ref, cp, pp in built:
        _core.run_table_metrics(cp, pp, ref, False, batch._BANDS)
    return (_cpu_self() - c0) / len(built), (time.perf_counter() - t0) / len(built)


_BUILT: list = []


def _bare_slice(k: int, n: int, lean_run: bool = False) -> float:
    """A forked worker's bare (or lean) loop over every n-th case from k; its own CPU seconds."""
    from clutchctl import _core
    c0 = _cpu_self()
    for ref, cp, pp in _BUILT[k::n]:
        if lean_run:
            _core.run_table_metrics(cp, pp, ref, False, batch._BANDS)
        else:
            clutchctl.simulate(ref, cp, plant=pp)
    return _cpu_self() - c0


def bare_parallel(built, workers: int, lean_run: bool = False) -> tuple:
    """(CPU, wall) per run of the bare (or lean) loop on ``workers`` forked processes at once (the
    cases inherited through fork, so nothing is sent; the pool's start-up is outside the CPU
    count)."""
    import multiprocessing
    global _BUILT
    _BUILT = built
    with multiprocessing.get_context("fork").Pool(workers) as pool:
        t0 = time.perf_counter()
        cpu = sum(pool.starmap(_bare_slice, [(k, workers, lean_run) for k in range(workers)]))
        wall = time.perf_counter() - t0
    return cpu / len(built), wall / len(built)


def parts(cs, rounds: int) -> None:
    """Each part of a batch run alone, ms per run, best of ``rounds`` passes (see the docstring)."""
    from clutchctl import _core
    cs = cs[:200]
    plain = []
    for case in cs:
        c = dict(case)
        c.pop("reference"), c.pop("repeats"), c.pop("full_state", None)
        plain.append(c)
    built = _build(cs)
    runs = [clutchctl.simulate(ref, cp, plant=pp, signals=batch.METRIC_SIGNALS) for ref, cp, pp in built]
    what = {
        "parameters, general path (params.controller_params / plant_params)":
            lambda: [batch._params_general(dict(c)) for c in plain],
        "parameters, batch._params (plan per key set)": lambda: [batch._params(c) for c in plain],
        "bare simulate (every signal)": lambda: [clutchctl.simulate(r, cp, plant=pp) for r, cp, pp in built],
        "simulate, batch.METRIC_SIGNALS (the run before)":
            lambda: [clutchctl.simulate(r, cp, plant=pp, signals=batch.METRIC_SIGNALS) for r, cp, pp in built],
        "_core.run_table_metrics (the run and its metrics)":
            lambda: [_core.run_table_metrics(cp, pp, r, False, batch._BANDS) for r, cp, pp in built],
        "metrics, batch.run_metrics (numpy, the reference)": lambda: [batch.run_metrics(r) for r in runs],
        "metrics, _core.table_metrics (C++)": lambda: [_core.table_metrics(
            r.ref, r.x1, r.supply_cmd, r.exhaust_cmd, r.air_in, r.air_out, batch._BANDS) for r in runs],
        "batch.run_case (all of a serial batch run)": lambda: [batch.run_case(c) for c in cs],
    }
    print(f"each part alone, ms per run, best of {rounds} passes over {len(cs)} cases "
          f"(load {os.getloadavg()[0]:.1f}):")
    for name, fn in what.items():
        best = float("inf")
        for _ in range(rounds):
            c0 = time.process_time()
            fn()
            best = min(best, time.process_time() - c0)
        print(f"  {best / len(cs) * 1e3:7.4f}  {name}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", type=int, default=1000)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--no-dask", action="store_true")
    ap.add_argument("--dask-defaults", action="store_true", help="dask's own config, not batch.DASK_CONFIG")
    ap.add_argument("--parts", action="store_true", help="each part of a batch run timed alone, nothing else")
    a = ap.parse_args(argv)
    if a.parts:
        parts(montecarlo.cases(a.runs, seed=a.seed), a.rounds)
        return 0
    import distributed

    cs = montecarlo.cases(a.runs, seed=a.seed)
    print(f"{a.runs} runs of the 9 s benchmark ({sequences.benchmark(2).size} periods), Monte Carlo "
          f"seed {a.seed}, {a.workers} workers, cores {os.cpu_count()}")
    t = time.perf_counter()
    cluster = client = None
    if not a.no_dask:
        import dask
        with dask.config.set(batch.DASK_CONFIG if not a.dask_defaults else {}):
            cluster = distributed.LocalCluster(n_workers=a.workers, threads_per_worker=1, processes=True,
                                               dashboard_address=None)
            client = distributed.Client(cluster)
    if client is not None:
        client.run(_warm_up)
        print(f"dask LocalCluster start-up and worker warm-up: {time.perf_counter() - t:.2f} s")
    built = _build(cs)
    bare_n = f"bare x{a.workers}"
    lean_n = f"lean x{a.workers}"
    rows = {k: [] for k in ("bare", bare_n, "lean", lean_n, "serial", "process", "dask")}
    tables = {}

    def run_serial():
        c0, t0 = _cpu_self(), time.perf_counter()
        tables["serial"] = batch.run_batch(cs, executor="serial", progress=False)
        return (_cpu_self() - c0) / a.runs, (time.perf_counter() - t0) / a.runs

    def run_process():
        c0, t0 = _cpu_all(), time.perf_counter()
        tables["process"] = batch.run_batch(cs, max_workers=a.workers, progress=False)
        return (_cpu_all() - c0) / a.runs, (time.perf_counter() - t0) / a.runs

    def run_dask():
        w0, c0, t0 = sum(client.run(_worker_cpu).values()), _cpu_self(), time.perf_counter()
        tables["dask"] = batch.run_batch(cs, executor=client.get_executor(), max_workers=a.workers,
                                         progress=False)
        wall = time.perf_counter() - t0
        workers_cpu, here = sum(client.run(_worker_cpu).values()) - w0, _cpu_self() - c0
        print(f"  dask CPU per run: workers {workers_cpu / a.runs * 1e3:.3f} ms, this process "
              f"(client, scheduler) {here / a.runs * 1e3:.3f} ms")
        return (workers_cpu + here) / a.runs, wall / a.runs

    phases = [("bare", lambda: bare(built)), (bare_n, lambda: bare_parallel(built, a.workers)),
              ("lean", lambda: lean(built)), (lean_n, lambda: bare_parallel(built, a.workers, True)),
              ("serial", run_serial), ("process", run_process)]
    if client is not None:
        phases.append(("dask", run_dask))
    try:
        for r in range(a.rounds):
            load = os.getloadavg()[0]
            k = r % len(phases)
            order = phases[k:] + phases[:k]
            for name, run in order:
                rows[name].append(run())
            for name in ("process", "dask"):
                if name in tables:
                    assert same(tables["serial"], tables[name]), name
            print(f"  order: {', '.join(n for n, _ in order)}")
            line = "  ".join(f"{k} {v[-1][0] * 1e3:6.3f}/{v[-1][1] * 1e3:6.3f}" for k, v in rows.items() if v)
            print(f"round {r + 1} (load {load:.1f} before, {os.getloadavg()[0]:.1f} after), ms per run "
                  f"CPU/wall: {line}")
    finally:
        if client is not None:
            client.close()
            cluster.close()

    ref_cpu = [c for c, _ in rows["bare"]]
    par_cpu = [c for c, _ in rows[bare_n]]
    lean_cpu = [c for c, _ in rows["lean"]]
    lean_par = [c for c, _ in rows[lean_n]]
    print("\nper run [ms], min / median over the rounds; overhead = CPU per run / bare CPU per run - 1 "
          f"(same round); 'over {bare_n}' the same against the bare loop on {a.workers} processes; "
          f"'over lean' against the batch's run call alone in this process, 'over {lean_n}' on {a.workers}")
    for k, v in rows.items():
        if not v:
            continue
        cpu, wall = [c for c, _ in v], [w for _, w in v]
        over = [c / b - 1 for c, b in zip(cpu, ref_cpu)]
        workers = 1 if k in ("bare", "lean", "serial") else a.workers
        extra = ""
        if k in ("process", "dask"):
            op = [c / b - 1 for c, b in zip(cpu, par_cpu)]
            extra = f"   over {bare_n} {100 * min(op):+5.1f} / {100 * statistics.median(op):+5.1f} %"
        if k in ("serial", "process", "dask"):
            ol = [c / b - 1 for c, b in zip(cpu, lean_cpu)]
            extra += f"   over lean {100 * min(ol):+5.1f} / {100 * statistics.median(ol):+5.1f} %"
        if k in ("process", "dask"):
            olp = [c / b - 1 for c, b in zip(cpu, lean_par)]
            extra += f"   over {lean_n} {100 * min(olp):+5.1f} / {100 * statistics.median(olp):+5.1f} %"
        print(f"  {k:8s} CPU {min(cpu) * 1e3:6.3f} / {statistics.median(cpu) * 1e3:6.3f}   wall "
              f"{min(wall) * 1e3:6.3f} / {statistics.median(wall) * 1e3:6.3f}   overhead "
              f"{100 * min(over):+5.1f} / {100 * statistics.median(over):+5.1f} %{extra}   runs/s per core: "
              f"{1 / statistics.median(cpu):6.1f} (CPU), {1 / (statistics.median(wall) * workers):6.1f} (wall)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
