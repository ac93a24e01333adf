"""A hash of every logged column of closed-loop runs, for checking that a speed-up changed no bit:

    python benchmarks/hash_runs.py > before.txt     # on the old build
    python benchmarks/hash_runs.py > after.txt      # on the new one; then diff them

Runs valvesets 1 and 2 x the paper, realistic and truck plants x the six controllers on the
benchmark played twice (18 s), with sensor noise (and the truck's quantisation), plus a few
variants (full state, orifice flow with valve delays on the paper model, other substeps), and
a Python-stepped loop through the lean calls (measure_xp -> step_w -> step_w). One line per run:
its name and the sha256 of all its columns (name, dtype and bytes, in the log's order), then
one line over all of them.
"""
from __future__ import annotations

import hashlib
import sys

import numpy as np

import clutchctl as cc

CONTROLLERS = ("I", "II", "III", "IV", "PID", "SMC")
NOISE = dict(x1_noise=4e-6, p_noise=300.0, seed=5)


def run_hash(run) -> str:
    h = hashlib.sha256()
    for name in run.keys():
        a = np.ascontiguousarray(run[name])
        h.update(name.encode() + str(a.dtype).encode() + a.tobytes())
    return h.hexdigest()


def cases(ref):
    for vs in (1, 2):
        for plant in ("paper", "realistic", "truck"):
            for c in CONTROLLERS:
                yield f"vs{vs} {plant} {c} noise", lambda vs=vs, plant=plant, c=c: cc.simulate(
                    ref, c, vs, plant=plant, **NOISE)
    for vs in (1, 2):
        for c in ("I", "II", "III"):
            yield f"vs{vs} paper {c} full_state", lambda vs=vs, c=c: cc.simulate(ref, c, vs, full_state=True)
            yield f"vs{vs} paper {c} orifice+delays", lambda vs=vs, c=c: cc.simulate(
                ref, c, vs, flow=cc._core.FlowModel.ORIFICE, supply_open_delay=0.004,
                supply_close_delay=0.003, exhaust_open_delay=0.004, exhaust_close_delay=0.003)
            yield f"vs{vs} realistic {c} substeps 7", lambda vs=vs, c=c: cc.simulate(
                ref, c, vs, plant="realistic", substeps=7, **NOISE)


def stepped_hash(ref, vs: int, plant: str, controller: str) -> str:
    ctrl = cc.Controller(valveset=vs, controller=controller)
    pl = cc.Plant(valveset=vs, plant=plant, **NOISE)
    out = np.empty((len(ref), 3))
    for k, r in enumerate(ref.tolist()):
        x1, p = pl.measure_xp()
        w = ctrl.step_w(x1, p, r)
        pl.step_w(w)
        out[k] = (x1, p, w)
    return hashlib.sha256(out.tobytes()).hexdigest()


def main() -> int:
    ref = np.concatenate([cc.sequences.benchmark()] * 2)
    total = hashlib.sha256()
    for name, fn in cases(ref):
        line = f"{name:40s} {run_hash(fn())}"
        total.update(line.encode())
        print(line)
    for vs, plant, c in ((1, "paper", "III"), (2, "realistic", "II"), (1, "truck", "IV")):
        line = f"{'stepped vs%d %s %s' % (vs, plant, c):40s} {stepped_hash(ref[:9000], vs, plant, c)}"
        total.update(line.encode())
        print(line)
    print(f"{'all':40s} {total.hexdigest()}")
    sys.stdout.flush()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
