"""The evaluation matrix: its dimensions (valvesets, plants, loads, seeds, sequences,
controllers with IV's ablations), the FULL and REDUCED matrices, and the references of its
sequences."""
from __future__ import annotations

import functools
import math
from dataclasses import dataclass, fields
from typing import Any, Dict, List, Tuple

import numpy as np

from .. import _core, metrics, sequences

VALVESETS = (1, 2)
PLANTS = ("paper", "realistic", "truck")
LOADS = ("nominal", "Kl x0.8", "Kl x1.2", "Ml x0.8", "Ml x1.2", "Ll x0.8", "Ll x1.2", "other clutch")
SEEDS = (1, 2, 3)
# Evaluation seeds of the random sequences; baselines are tuned on seeds 1001 and up.
RANDOM_SEEDS = (1, 2, 3)
SEQUENCES = ("benchmark",) + tuple(f"random {s}" for s in RANDOM_SEEDS) + ("smooth",)
# IV's ablation switches: the RobustParams fields the C++ registry flags so (robust/params.hpp).
ABLATIONS = tuple(f["name"] for f in _core.RobustParams.fields() if f["ablation"])
# More controllers are more names here (any name controller_params knows, e.g. "PID").
CONTROLLERS = ("II", "III", "IV") + tuple(f"IV-{a}" for a in ABLATIONS) + ("PID", "SMC")
NOISE = {"x1_noise": 5e-6, "p_noise": 200.0}   # [m], [Pa] std
TARGET_CONTROLLER, REFERENCE_CONTROLLER = "IV", "II"

SEQUENCE_S = 9.0                      # [s] length of the random sequences
RANDOM_DWELL = (0.3, 1.0)             # [s]
RANDOM_STROKE = (0.0, 20e-3)          # [m] targets over the stroke ...
RANDOM_ENGAGE_SHARE = 0.6             # ... and this share of them in the engage area
RANDOM_MIN_STEP = 0.5e-3              # [m] successive targets at least this far apart
FILL_TARGET = 16e-3                   # [m] the fill time runs to here (the benchmark's 16 mm step)
PER = 4.5                             # [s] openings and air are given per 4.5 s (one benchmark pass)


@dataclass(frozen=True)
class Matrix:
    """The cells to run: every combination of these (last varying fastest: controller)."""
    valvesets: Tuple[int, ...] = VALVESETS
    plants: Tuple[str, ...] = PLANTS
    loads: Tuple[str, ...] = LOADS
    seeds: Tuple[int, ...] = SEEDS
    sequences: Tuple[str, ...] = SEQUENCES
    controllers: Tuple[str, ...] = CONTROLLERS

    def cases(self) -> List[Dict[str, Any]]:
        return [{"valveset": v, "plant": p, "load": lo, "seed": s, "sequence": q, "controller": c}
                for v in self.valvesets for p in self.plants for lo in self.loads for s in self.seeds
                for q in self.sequences for c in self.controllers]

    def __len__(self) -> int:
        return math.prod(len(getattr(self, f.name)) for f in fields(self))


FULL = Matrix()
# The CI matrix (tests/python/test_evaluate.py): a few cells per plant.
REDUCED = Matrix(loads=("nominal", "Kl x0.8"), seeds=(1,), sequences=("benchmark", "random 1"),
                 controllers=("II", "IV"))


# ---------------------------------------------------------------------------------------------
# References

def random_steps(seed: int, duration: float = SEQUENCE_S) -> List[Tuple[float, float]]:
    """A seeded random clutch sequence as (end time [s], position [m]) steps: 0.5 s at 0, then
    dwells of 0.3-1 s at targets drawn from the engage area (60 %) or the stroke [0, 20] mm, to
    ``duration``."""
    rng = np.random.default_rng(seed)
    lo, hi = metrics.ENGAGE_AREA
    steps, t, x = [(0.5, 0.0)], 0.5, 0.0
    while True:
        while True:
            area = rng.random() < RANDOM_ENGAGE_SHARE
            target = round(float(rng.uniform(lo, hi) if area else rng.uniform(*RANDOM_STROKE)), 4)
            if abs(target - x) >= RANDOM_MIN_STEP:
                break
        dwell = round(float(rng.uniform(*RANDOM_DWELL)), 3)
        last = t + dwell > duration - RANDOM_DWELL[0]
        t = duration if last else round(t + dwell, 3)
        steps.append((t, target))
        x = target
        if last:
            return steps


# One 4.5 s pass of the smooth engagement: (time [s], position [m]).
SMOOTH_POINTS = ((0.0, 0.0), (0.5, 0.0), (0.8, 16e-3), (1.5, 16e-3), (2.0, 7e-3), (2.4, 7e-3),
                 (2.8, 5e-3), (3.3, 5e-3), (3.6, 4e-3), (4.0, 4e-3), (4.2, 0.0), (4.5, 0.0))


@functools.lru_cache(maxsize=None)
def reference(name: str) -> np.ndarray:
    """The reference [m] at 1 ms of a matrix sequence name (cached per process; read-only)."""
    if name == "benchmark":
        ref = sequences.benchmark(2)
    elif name == "smooth":
        ref = np.tile(sequences.from_points(SMOOTH_POINTS), 2)
    elif name.startswith("random "):
        ref = sequences.from_steps(random_steps(int(name.split()[1])))
    else:
        raise ValueError(f"unknown sequence {name!r}: benchmark, smooth or 'random N'")
    ref.setflags(write=False)
    return ref
