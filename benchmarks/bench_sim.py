"""Simulator speed, side by side in one process: the C++ closed loop (clutchctl.simulate) against
Python implementations of the same loop (benchmarks/pyloop.py), each checked against the C++
trajectory. Run by hand, pinned to one core:

    taskset -c 1 python benchmarks/bench_sim.py            # the table in docs/PERFORMANCE.md

    taskset -c 1 python benchmarks/bench_sim.py --simulate-only --rounds 5   # simulate alone

Speeds are simulated seconds per wall second; "C++ is N x faster" divides speeds, so methods run
on different horizons compare per simulated second.

Agreement checks (fixed before measuring, not tuned to the results):
  * RK4 in Python (also inside python-control's discrete-time loop): the same arithmetic as the
    C++, so the switching sequence must be identical and max |x1 - x1_cpp| <= 1e-9 m over the
    whole horizon.
  * solve_ivp / python-control (adaptive RK45, rtol 1e-10): they integrate the switched ODE to
    ~1e-10, the C++ RK4 with h = 0.25 ms is off by its truncation error, so a decision of the
    switched loop (a dead-band edge, a sign of s) may come out differently. Compare the switching
    sequences, and require max |x1 - x1_cpp| <= 1e-6 m (1/400 of the dead band) up to the first
    differing switch (over the whole horizon when there is none).
"""
from __future__ import annotations

import argparse
import os
import platform
import resource
import statistics
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import clutchctl  # noqa: E402
import pyloop  # noqa: E402

PERIOD = 1e-3


def timed(fn, repeats: int):
    """(median wall [s], median CPU time of this process [s], last result) over ``repeats``
    calls. Everything here runs on one thread, so CPU time is the wall time the run would take
    on an idle core; on a shared machine wall time also counts the time we were descheduled."""
    walls, cpus, out = [], [], None
    for _ in range(repeats):
        c, t = time.process_time(), time.perf_counter()
        out = fn()
        walls.append(time.perf_counter() - t)
        cpus.append(time.process_time() - c)
    return statistics.median(walls), statistics.median(cpus), out


def compare(log: dict, run, n: int) -> dict:
    """First differing valve input and the largest x1 difference up to it (and overall)."""
    w_cpp = run.w[:n]
    diff = np.flatnonzero(log["w"][:n] != w_cpp)
    first = int(diff[0]) if diff.size else n
    dx = np.abs(log["x1"][:n] - run.x1[:n])
    # The states up to and including sample `first` come from identical inputs.
    upto = float(dx[:min(first + 1, n)].max())
    switches_cpp = int(np.count_nonzero(np.diff(w_cpp.astype(int))))
    return {"first_diff": first, "n_diff": int(diff.size), "dx_upto": upto,
            "dx_all": float(dx.max()), "switches": switches_cpp}


def simulate_only(a) -> int:
    """The 9 s benchmark through clutchctl.simulate, --cpp-repeats runs per round: wall and CPU
    time per run (min / median), speed = 9 s / median wall, and the load average of each round."""
    ref = clutchctl.sequences.benchmark(2)
    cp = clutchctl.controller_params(a.valveset, a.controller)
    pp = clutchctl.plant_params(a.valveset)
    sim_s = len(ref) * PERIOD
    clutchctl.simulate(ref, cp, plant=pp)  # warm-up
    print(f"clutchctl.simulate, 9 s benchmark, valveset {a.valveset}, controller {a.controller}, "
          f"paper plant; {a.cpp_repeats} runs per round")
    print(f"{'round':>5s} {'wall min':>9s} {'median':>9s} {'cpu min':>9s} {'median':>9s} "
          f"{'x real time (median wall)':>26s} {'faults/run':>10s} {'load':>6s}")
    for r in range(a.rounds):
        walls, cpus = [], []
        faults = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
        for _ in range(a.cpp_repeats):
            c, t = time.process_time(), time.perf_counter()
            clutchctl.simulate(ref, cp, plant=pp)
            walls.append(time.perf_counter() - t)
            cpus.append(time.process_time() - c)
        faults = (resource.getrusage(resource.RUSAGE_SELF).ru_minflt - faults) / a.cpp_repeats
        mw = statistics.median(walls)
        print(f"{r + 1:5d} {min(walls) * 1e3:7.3f}ms {mw * 1e3:7.3f}ms {min(cpus) * 1e3:7.3f}ms "
              f"{statistics.median(cpus) * 1e3:7.3f}ms {sim_s / mw:26.0f} {faults:10.1f} {os.getloadavg()[0]:6.2f}")
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--valveset", type=int, default=1)
    ap.add_argument("--controller", default="III")
    ap.add_argument("--cpp-repeats", type=int, default=50)
    ap.add_argument("--py-repeats", type=int, default=3, help="repeats of the Python RK4 runs")
    ap.add_argument("--ivp-horizon", type=float, default=9.0, help="[s] for solve_ivp")
    ap.add_argument("--control-horizon", type=float, default=9.0,
                    help="[s] for python-control's per-period continuous simulation")
    ap.add_argument("--skip-control", action="store_true")
    ap.add_argument("--simulate-only", action="store_true",
                    help="time clutchctl.simulate alone: min / median of --cpp-repeats runs, per round")
    ap.add_argument("--rounds", type=int, default=3, help="rounds of --simulate-only")
    ap.add_argument("--no-tune-malloc", action="store_true",
                    help="keep glibc's malloc defaults (the numbers of docs/PERFORMANCE.md are with "
                         "clutchctl.tune_malloc(), as the clutchctl command runs)")
    a = ap.parse_args(argv)
    print(f"clutchctl.tune_malloc(): {'not called' if a.no_tune_malloc else clutchctl.tune_malloc()}")
    if a.simulate_only:
        return simulate_only(a)

    import scipy
    print(f"python {platform.python_version()}, numpy {np.__version__}, scipy {scipy.__version__}",
          end="")
    try:
        import control
        print(f", control {control.__version__}")
    except ImportError:
        control = None
        print(", control: not installed")

    ref = clutchctl.sequences.benchmark(2)  # the 9 s benchmark
    n_all = len(ref)
    cp = clutchctl.controller_params(a.valveset, a.controller)
    pp = clutchctl.plant_params(a.valveset)
    P = pyloop.Params.from_core(cp, pp)
    print(f"valveset {a.valveset}, controller {a.controller}, ideal plant, substeps {pp.substeps}, "
          f"period {cp.period * 1e3:g} ms")

    clutchctl.simulate(ref, cp, plant=pp)  # warm-up (import, first touch)
    wall_cpp, cpu_cpp, run = timed(lambda: clutchctl.simulate(ref, cp, plant=pp), a.cpp_repeats)
    speed_cpp, cspeed_cpp = n_all * PERIOD / wall_cpp, n_all * PERIOD / cpu_cpp

    rows = [("C++ clutchctl.simulate", n_all, wall_cpp, cpu_cpp, None)]
    methods = [("Python RK4, scalar floats", pyloop.run_rk4, n_all, a.py_repeats, 1e-9, True),
               ("Python RK4, numpy arrays", pyloop.run_rk4_numpy, n_all, a.py_repeats, 1e-9, True),
               ("scipy solve_ivp RK45 / period", pyloop.run_solve_ivp,
                int(round(a.ivp_horizon / PERIOD)), 1, 1e-6, False)]
    if control is not None and not a.skip_control:
        methods.append(("python-control nlsys / period", pyloop.run_control,
                        int(round(a.control_horizon / PERIOD)), 1, 1e-6, False))
        methods.append(("python-control discrete loop", pyloop.run_control_discrete, n_all,
                        a.py_repeats, 1e-9, True))
        print("python-control, continuous plant + 1 ms controller in one interconnect: "
              + pyloop.interconnect_error(P))
    ok = True
    for name, fn, n, reps, tol, exact_switching in methods:
        n = min(n, n_all)
        wall, cpu, log = timed(lambda: fn(P, ref[:n]), reps)
        c = compare(log, run, n)
        passed = c["dx_upto"] <= tol and (c["n_diff"] == 0 or not exact_switching)
        ok &= passed
        rows.append((name, n, wall, cpu, (c, tol, passed)))

    print("\nspeed = simulated s per s (of wall time / of CPU time); 'C++ faster' = speed ratio")
    print(f"{'method':31s} {'sim[s]':>6s} {'wall[s]':>8s} {'cpu[s]':>8s} {'speed wall':>10s} "
          f"{'speed cpu':>10s} {'C++ faster':>10s} {'(cpu)':>7s}  agreement with the C++ trajectory")
    for name, n, wall, cpu, chk in rows:
        speed, cspeed = n * PERIOD / wall, n * PERIOD / cpu
        line = (f"{name:31s} {n * PERIOD:6.2f} {wall:8.4f} {cpu:8.4f} {speed:10.1f} {cspeed:10.1f} "
                f"{speed_cpp / speed:9.1f}x {cspeed_cpp / cspeed:6.1f}x  ")
        if chk is None:
            line += f"reference ({a.cpp_repeats} runs, median)"
        else:
            c, tol, passed = chk
            same = ("identical switching" if c["n_diff"] == 0 else
                    f"first differing input at t = {c['first_diff'] * PERIOD:.3f} s "
                    f"({c['n_diff']} of {n} periods differ)")
            line += (f"{same}; max|dx1| {c['dx_upto']:.2e} m up to it (tol {tol:.0e}) "
                     f"{'OK' if passed else 'FAIL'}, {c['dx_all']:.2e} m overall")
        print(line)
    print(f"\nC++ switching changes on the 9 s run: "
          f"{int(np.count_nonzero(np.diff(run.w.astype(int))))}")
    fastest = min((r for r in rows[1:]), key=lambda r: r[3] / r[1])
    print(f"fastest Python alternative: {fastest[0]}; C++ is "
          f"{speed_cpp / (fastest[1] * PERIOD / fastest[2]):.1f}x (wall) / "
          f"{cspeed_cpp / (fastest[1] * PERIOD / fastest[3]):.1f}x (CPU) faster; C++ runs at "
          f"{speed_cpp:.0f}x (wall) / {cspeed_cpp:.0f}x (CPU) real time; "
          f"load average {os.getloadavg()[0]:.2f}")
    if not ok:
        print("AGREEMENT CHECK FAILED", file=sys.stderr)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
