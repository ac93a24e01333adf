#!/usr/bin/env python3
"""Loop timing of clutchd against cyclictest, in one run (docs/PERFORMANCE.md, part 4).

Both programs wake every 1 ms on absolute CLOCK_MONOTONIC deadlines at the same SCHED_FIFO
priority with memory locked, pinned to the same CPU, and record the wake-up lateness (now -
deadline) in 1 us bins (whole microseconds, truncated: cyclictest's binning and rt::LatencyStats'
alike). They run in alternating segments, ABBA order (round 1 cyclictest first, round 2 clutchd
first, ...), so that both see the same machine load; the percentiles of each segment and of
the pooled histograms are computed here by one rule (upper edge of the bin holding the
quantile, as LatencyStats does), and clutchd's own percentiles are checked against it.

    sudo benchmarks/loop_timing.py --clutchd build/cpp/cpp/runtime/clutchd      # 4 x 45 s each

clutchd runs with `--can sim` (the plant and the transmission controller in-process: a full
decode, tick and encode every period) or `--can null` (no input: the safe-state tick). Needs
root (or CAP_SYS_NICE + CAP_IPC_LOCK) and cyclictest (Debian: apt-get install rt-tests). Only
the Python standard library.
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import struct
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HIST_US = 10000  # bins 0..9999 us; 10000 = 10 ms or more (both programs' overflow bin)
PERIOD_US = 1000
PROGRAMS = ["cyclictest", "cyclictest-control", "clutchd", "clutchd-nowarm"]
QUANTILES = (("p50", 0.5), ("p99", 0.99), ("p999", 0.999))


class BenchError(Exception):
    """One-line failure shown without a traceback."""


# ---- histograms ----------------------------------------------------------------------------

def quantile_us(hist: dict[int, int], q: float) -> float:
    """Upper edge [us] of the 1 us bin holding quantile q (rt::LatencyStats::quantile_us)."""
    n = sum(hist.values())
    if n == 0:
        return float("nan")
    acc = 0
    for b in sorted(hist):
        acc += hist[b]
        if acc >= q * n:
            return float(b + 1)
    return float(HIST_US + 1)


def late_samples(hist: dict[int, int]) -> int:
    """Wake-ups one period or more late (each skipped at least one deadline)."""
    return sum(c for b, c in hist.items() if b >= PERIOD_US)


def missed_deadlines(hist: dict[int, int]) -> int:
    """Deadlines skipped, as rt::Deadline counts overruns: floor(lateness / period) per sample.
    Samples of 10 ms or more count 10 (a lower bound)."""
    return sum(c * (min(b, HIST_US) // PERIOD_US) for b, c in hist.items())


def add_hist(a: dict[int, int], b: dict[int, int]) -> dict[int, int]:
    out = dict(a)
    for k, v in b.items():
        out[k] = out.get(k, 0) + v
    return out


def summary(hist: dict[int, int], max_us: float) -> dict:
    s = {name: quantile_us(hist, q) for name, q in QUANTILES}
    s.update(samples=sum(hist.values()), max=max_us, late_1ms=late_samples(hist),
             missed=missed_deadlines(hist), overflow_10ms=hist.get(HIST_US, 0))
    return s


# ---- machine state -------------------------------------------------------------------------

def loadavg() -> str:
    return " ".join(Path("/proc/loadavg").read_text().split()[:3])


def cpu_times() -> dict[str, list[int]]:
    out = {}
    for line in Path("/proc/stat").read_text().splitlines():
        f = line.split()
        if f and f[0].startswith("cpu") and f[0] != "cpu":
            out[f[0]] = [int(x) for x in f[1:9]]  # user nice system idle iowait irq softirq steal
    return out


def cpu_use(t0: dict, t1: dict) -> dict[str, dict[str, float]]:
    """Busy and steal fraction of each CPU between two /proc/stat samples."""
    out = {}
    for cpu in t0:
        d = [b - a for a, b in zip(t0[cpu], t1[cpu])]
        total = sum(d) or 1
        out[cpu] = {"busy": (total - d[3] - d[4]) / total, "steal": d[7] / total}
    return out


def machine() -> dict:
    def read(p: str) -> str:
        try:
            return Path(p).read_text().strip()
        except OSError:
            return "n/a"

    model = "n/a"
    for line in read("/proc/cpuinfo").splitlines():
        if line.startswith("model name"):
            model = line.split(":", 1)[1].strip()
            break
    ct = subprocess.run(["cyclictest", "--help"], capture_output=True, text=True)
    version = (ct.stdout + ct.stderr).splitlines()[0] if (ct.stdout + ct.stderr) else "n/a"
    return {
        "cpu_model": model, "cpus": os.cpu_count(), "kernel": platform.release(),
        "kernel_version": platform.version(),
        "preempt_rt": read("/sys/kernel/realtime") == "1",
        "cpuidle": read("/sys/devices/system/cpu/cpuidle/current_driver"),
        "clocksource": read("/sys/devices/system/clocksource/clocksource0/current_clocksource"),
        "cyclictest": version,
    }


# ---- the two programs ----------------------------------------------------------------------

def check_sched(tid: int, prio: int, cpu: int) -> str:
    """'' if thread tid runs SCHED_FIFO at prio pinned to cpu, else what differs."""
    try:
        pol = os.sched_getscheduler(tid)
        pr = os.sched_getparam(tid).sched_priority
        aff = os.sched_getaffinity(tid)
    except OSError as e:
        return f"cannot read the scheduling of thread {tid}: {e}"
    if pol != os.SCHED_FIFO or pr != prio or aff != {cpu}:
        return f"thread {tid}: policy {pol}, priority {pr}, CPUs {sorted(aff)} (wanted SCHED_FIFO {prio} on CPU {cpu})"
    return ""


def fifo_threads(pid: int) -> list[int]:
    try:
        tids = [int(t) for t in os.listdir(f"/proc/{pid}/task")]
    except OSError:
        return []
    return [t for t in tids if _policy(t) == os.SCHED_FIFO]


def _policy(tid: int) -> int:
    try:
        return os.sched_getscheduler(tid)
    except OSError:
        return -1


def watch(proc: subprocess.Popen, prio: int, cpu: int, name: str) -> str:
    """Waits until the process has its SCHED_FIFO thread, checks it; '' if as asked."""
    for _ in range(50):
        if proc.poll() is not None:
            return ""  # ended early: its exit code tells
        tids = fifo_threads(proc.pid)
        if tids:
            return check_sched(tids[0], prio, cpu)
        time.sleep(0.1)
    return f"{name} has no SCHED_FIFO thread after 5 s"


def run_checked(a, cmd: list, name: str) -> None:
    """Runs one segment's program to its end; BenchError when it failed or did not run as
    SCHED_FIFO a.priority on CPU a.cpu (watch)."""
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    problem = watch(proc, a.priority, a.cpu, name)
    out, err = proc.communicate()
    if proc.returncode != 0:
        raise BenchError(f"{name} failed ({proc.returncode}): {err.strip() or out.strip()}")
    if problem:
        raise BenchError(f"{name}: {problem}")


def run_cyclictest(a, seconds: int, work: Path, tag: str) -> dict:
    js = work / f"cyclictest-{tag}.json"
    cmd = ["cyclictest", "-m", "-p", str(a.priority), "-i", str(PERIOD_US), "-t", "1", "-a", str(a.cpu),
           "-D", str(seconds), "-q", "-h", str(HIST_US), f"--histfile={work / f'cyclictest-{tag}.hist'}",
           f"--json={js}"]
    if a.pm_qos == "off":
        cmd.append("--default-system")  # leaves /dev/cpu_dma_latency alone
    run_checked(a, cmd, "cyclictest")
    d = json.loads(js.read_text())
    t = d["thread"]["0"]
    hist = {int(k): int(v) for k, v in t["histogram"].items()}
    over = int(t["cycles"]) - sum(hist.values())
    if over:
        hist[HIST_US] = hist.get(HIST_US, 0) + over
    return {"cmd": cmd, "hist": hist, "max_us": float(t["max"]), "cycles": int(t["cycles"])}


def run_clutchd(a, seconds: int, work: Path, tag: str, config: Path) -> dict:
    js = work / f"clutchd-{tag}.json"
    cmd = ["taskset", "-c", str(a.cpu), str(a.clutchd), "--can", a.port, "--config", str(config),
           "--duration", str(seconds), "--stats-json", str(js), "--stats-histogram", "--quiet"]
    run_checked(a, cmd, "clutchd")
    d = json.loads(js.read_text())
    if d["rt_warnings"]:
        raise BenchError(f"clutchd was refused real-time settings: {d['rt_warnings']}")
    hist = {int(k): int(v) for k, v in d["lateness_histogram_us"].items()}
    # Its own percentiles (same histogram, same rule) must agree with the recomputed ones.
    for name, q in QUANTILES:
        if quantile_us(hist, q) != float(d["lateness_us"][name]):
            raise BenchError(f"clutchd {name} {d['lateness_us'][name]} != {quantile_us(hist, q)} from its histogram")
    # A trip (say, a sensor timeout after a long stall) is the fail-safe at work and is reported;
    # a loop that never closed is a broken benchmark.
    if a.port == "sim" and d["sensor_accepted"] < 0.9 * d["ticks"]:
        raise BenchError(f"clutchd --can sim did not run the loop closed: sensor frames accepted "
                         f"{d['sensor_accepted']} of {d['ticks']} ticks")
    return {"cmd": cmd, "hist": hist, "max_us": float(d["lateness_us"]["max"]), "overruns": int(d["overruns"]),
            "ticks": int(d["ticks"]), "max_tick_us": float(d["max_tick_us"]), "safe_ticks": int(d["safe_ticks"]),
            "sensor_accepted": int(d["sensor_accepted"]), "trips": int(d["trips"]), "gap_ticks": int(d.get("gap_ticks", 0)),
            "faults_ever": d["faults_ever"], "sim": d.get("sim")}


# ---- report --------------------------------------------------------------------------------

def fmt(v: float) -> str:
    return f"{v:.0f}" if v == int(v) else f"{v:.1f}"


def table(rows: list[dict], cpu: int) -> str:
    head = ("| round | program | samples | p50 | p99 | p99.9 | max | >= 1 ms | missed | load before / after | "
            f"CPU {cpu} busy (other) | steal |")
    lines = [head, "|" + "---|" * (head.count("|") - 1)]
    for r in rows:
        s = r["stats"]
        missed = f"{r['overruns']}" if "overruns" in r else f"{s['missed']}"
        u = r["cpu_use"]
        me, other = u.get(f"cpu{cpu}", {}), [v for k, v in u.items() if k != f"cpu{cpu}"]
        ob = sum(v["busy"] for v in other) / len(other) if other else float("nan")
        lines.append(f"| {r['round']} | {r['program']} | {s['samples']} | {fmt(s['p50'])} | {fmt(s['p99'])} | "
                     f"{fmt(s['p999'])} | {s['max']:.0f} | {s['late_1ms']} | {missed} | {r['load_before']} / "
                     f"{r['load_after']} | {100 * me.get('busy', float('nan')):.1f} % ({100 * ob:.0f} %) | "
                     f"{100 * me.get('steal', float('nan')):.1f} % |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--clutchd", type=Path, default=Path("build/cpp/cpp/runtime/clutchd"),
                   help="the clutchd binary (default: %(default)s)")
    p.add_argument("--port", choices=("sim", "null"), default="sim", help="clutchd --can (default: sim)")
    p.add_argument("--rounds", type=int, default=4, help="rounds of one segment each (default: 4)")
    p.add_argument("--seconds", type=int, default=45, help="seconds per segment (default: 45)")
    p.add_argument("--cpu", type=int, default=1, help="CPU both are pinned to (default: 1)")
    p.add_argument("--priority", type=int, default=80, help="SCHED_FIFO priority of both (default: 80)")
    p.add_argument("--valveset", type=int, choices=(1, 2), default=1, help="clutchd's controller (default: 1)")
    p.add_argument("--pm-qos", choices=("hold", "off", "cyclictest"), default="hold",
                   help="the CPU idle-state latency request (/dev/cpu_dma_latency). hold: 0 for the whole "
                        "run, so both programs see the same idle states; off: nobody sets it (cyclictest "
                        "--default-system, clutchd rt.cpu_dma_latency_us = -1); cyclictest: each program as "
                        "shipped, i.e. each sets 0 during its own segments (clutchd since rt.cpu_dma_latency_us; "
                        "before that it set nothing) (default: hold)")
    p.add_argument("--programs", nargs="+", default=PROGRAMS, choices=PROGRAMS, metavar="PROG",
                   help="what runs in each round, each against cyclictest: cyclictest-control (cyclictest "
                        "again: the noise floor of the comparison), clutchd (as shipped: rt.warm_us default), "
                        "clutchd-nowarm (rt.warm_us = 0) (default: all)")
    p.add_argument("--out", type=Path, help="directory for the raw outputs (default: a new one in /tmp)")
    p.add_argument("--json", type=Path, help="write every number (and the histograms) here")
    a = p.parse_args(argv)

    if shutil.which("cyclictest") is None:
        raise BenchError("cyclictest not found (Debian: apt-get install rt-tests)")
    if shutil.which("taskset") is None:
        raise BenchError("taskset not found (util-linux)")
    if not (a.clutchd.is_file() and os.access(a.clutchd, os.X_OK)):
        raise BenchError(f"no clutchd binary at {a.clutchd} (build it, or pass --clutchd PATH)")
    if "cyclictest" not in a.programs:
        a.programs = ["cyclictest"] + a.programs
    a.programs = list(dict.fromkeys(a.programs))
    if len(a.programs) < 2:
        raise BenchError("--programs needs something to compare with cyclictest")
    if a.rounds < 1 or a.seconds < 1:
        raise BenchError("--rounds and --seconds must be at least 1")
    if not 1 <= a.priority <= 99:
        raise BenchError("--priority must be in 1..99")
    if a.cpu not in os.sched_getaffinity(0):
        raise BenchError(f"CPU {a.cpu} is not available here (CPUs {sorted(os.sched_getaffinity(0))})")

    work = a.out or Path(tempfile.mkdtemp(prefix="loop_timing-"))
    work.mkdir(parents=True, exist_ok=True)
    # --pm-qos off: clutchd must not hold the request either (its default holds 0).
    qos_line = "cpu_dma_latency_us = -1\n" if a.pm_qos == "off" else ""
    configs = {}
    for prog, warm in (("clutchd", None), ("clutchd-nowarm", 0)):
        configs[prog] = work / f"{prog}.toml"
        configs[prog].write_text(f"# loop_timing.py: the defaults, with the benchmark's priority explicit\n"
                                 f"[controller]\nvalveset = {a.valveset}\n\n[rt]\npriority = {a.priority}\n"
                                 f"lock_memory = true\n" + qos_line + ("" if warm is None else f"warm_us = {warm}\n"))

    qos = None
    if a.pm_qos == "hold":
        try:
            qos = open("/dev/cpu_dma_latency", "wb", buffering=0)
            qos.write(struct.pack("i", 0))  # held while the file is open
        except OSError as e:
            raise BenchError(f"cannot hold /dev/cpu_dma_latency at 0 ({e}); use --pm-qos off") from None

    m = machine()
    print(f"# {m['cpu_model']}, {m['cpus']} CPUs, kernel {m['kernel']} ({m['kernel_version']}), "
          f"PREEMPT_RT {'yes' if m['preempt_rt'] else 'no'}, cpuidle {m['cpuidle']}, clocksource {m['clocksource']}")
    print(f"# {m['cyclictest']}; clutchd --can {a.port}; SCHED_FIFO {a.priority}, CPU {a.cpu}, period 1 ms, "
          f"PM QoS {a.pm_qos}; {a.rounds} rounds x {len(a.programs)} x {a.seconds} s = "
          f"{len(a.programs) * a.rounds * a.seconds / 60:.1f} min; "
          f"raw outputs in {work}", flush=True)

    rows: list[dict] = []
    t_start = time.time()
    progs = a.programs
    for r in range(1, a.rounds + 1):
        # Each program moves one slot per round (and the order reverses every other round), so
        # that none always follows the same one.
        k = (r - 1) % len(progs)
        order = progs[k:] + progs[:k]
        if r % 2 == 0:
            order = order[::-1]
        for prog in order:
            la0, c0 = loadavg(), cpu_times()
            if prog.startswith("cyclictest"):
                res = run_cyclictest(a, a.seconds, work, f"{prog}-r{r}")
            else:
                res = run_clutchd(a, a.seconds, work, f"{prog}-r{r}", configs[prog])
            la1, c1 = loadavg(), cpu_times()
            row = {"round": r, "program": prog, "stats": summary(res["hist"], res["max_us"]),
                   "load_before": la0, "load_after": la1, "cpu_use": cpu_use(c0, c1), **res}
            rows.append(row)
            s = row["stats"]
            print(f"round {r} {prog:18s}: p50 {fmt(s['p50'])}  p99 {fmt(s['p99'])}  p99.9 {fmt(s['p999'])}  "
                  f"max {s['max']:.0f} us, {s['samples']} samples, load {la0} -> {la1}", flush=True)
    if qos:
        qos.close()

    # ---- per round, pooled, verdict: every program against cyclictest
    others = [x for x in progs if x != "cyclictest"]
    keys = ("p50", "p99", "p999", "max")
    print()
    print(table(rows, a.cpu))
    print()
    print("| round | program | p50 ratio | p99 ratio | p99.9 ratio | max ratio |")
    print("|---|---|---|---|---|---|")
    ratios: dict[str, list[dict]] = {x: [] for x in others}
    for r in range(1, a.rounds + 1):
        c = next(x["stats"] for x in rows if x["round"] == r and x["program"] == "cyclictest")
        for prog in others:
            d = next(x["stats"] for x in rows if x["round"] == r and x["program"] == prog)
            rr = {k: d[k] / c[k] for k in keys}
            ratios[prog].append(rr)
            print(f"| {r} | {prog} | {rr['p50']:.2f} | {rr['p99']:.2f} | {rr['p999']:.2f} | {rr['max']:.2f} |")
    pooled = {}
    for prog in progs:
        h: dict[int, int] = {}
        for x in rows:
            if x["program"] == prog:
                h = add_hist(h, x["hist"])
        pooled[prog] = summary(h, max(x["max_us"] for x in rows if x["program"] == prog))
        if not prog.startswith("cyclictest"):
            pooled[prog]["missed"] = sum(x["overruns"] for x in rows if x["program"] == prog)
    c = pooled["cyclictest"]
    pr = {prog: {k: pooled[prog][k] / c[k] for k in keys} for prog in others}
    for prog in others:
        q = pr[prog]
        print(f"| pooled | {prog} | {q['p50']:.2f} | {q['p99']:.2f} | {q['p999']:.2f} | {q['max']:.2f} |")
    print()
    print("| pooled | samples | p50 | p99 | p99.9 | max | >= 1 ms | missed deadlines |")
    print("|---|---|---|---|---|---|---|---|")
    for prog in progs:
        s = pooled[prog]
        print(f"| {prog} | {s['samples']} | {fmt(s['p50'])} | {fmt(s['p99'])} | {fmt(s['p999'])} | {s['max']:.0f} | "
              f"{s['late_1ms']} | {s['missed']} |")
    print()
    met = {}
    for prog in others:
        per_round = ", ".join(f"{x['p99']:.2f}" for x in ratios[prog])
        within = sum(x["p99"] <= 1.2 for x in ratios[prog])
        met[prog] = pr[prog]["p99"] <= 1.2
        print(f"{prog} p99 / cyclictest p99: pooled {pooled[prog]['p99']:.0f} / {c['p99']:.0f} us = "
              f"{pr[prog]['p99']:.2f} ({'within' if met[prog] else 'above'} 1.2); per round {per_round} "
              f"({within}/{len(ratios[prog])} rounds within 1.2)")
    print(f"wall {time.time() - t_start:.0f} s")
    for prog in others:
        if prog.startswith("cyclictest"):
            continue
        ds = [x for x in rows if x["program"] == prog]
        if a.port == "sim":
            errs = ", ".join(f"{x['sim']['mean_abs_err_mm']:.2f}" for x in ds)
            safe = ", ".join(str(x["safe_ticks"]) for x in ds)
            trips = ", ".join(str(x["trips"]) for x in ds)
            gaps = ", ".join(str(x["gap_ticks"]) for x in ds)
            print(f"{prog} --can sim closed the loop: |x1 - ref| mean {errs} mm per segment; ticks in the safe "
                  f"state {safe} (9 = startup only); trips {trips}; closed gap ticks after overruns {gaps}; "
                  f"longest loop body {max(x['max_tick_us'] for x in ds):.1f} us")

    if a.json:
        a.json.write_text(json.dumps({"machine": m, "args": {k: str(v) for k, v in vars(a).items()},
                                      "rows": rows, "ratios": ratios, "pooled": pooled, "pooled_ratios": pr,
                                      "p99_within_1.2": met}, indent=1, default=str))
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except BenchError as e:
        print(f"loop_timing.py: error: {e}", file=sys.stderr)
        sys.exit(2)
    except KeyboardInterrupt:
        sys.exit(130)
