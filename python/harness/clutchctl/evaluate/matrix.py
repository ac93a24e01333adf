"""The evaluation matrix: its dimensions (valvesets, plants, loads, seeds, sequences,
controllers with IV's ablations), the FULL and REDUCED matrices, the references of its
sequences, and the sequences on a plant that changes while they run (issue 21, part 3)."""
from __future__ import annotations

import functools
import math
from dataclasses import dataclass, fields, replace
from typing import Any, Dict, Iterator, List, Tuple, Union

import numpy as np

from .. import _core, metrics, sequences

VALVESETS = (1, 2)
PLANTS = ("paper", "realistic", "truck")
LOADS = ("nominal", "Kl x0.75", "Kl x1.25", "Ml x0.75", "Ml x1.25", "Ll x0.75", "Ll x1.25", "other clutch")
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


@dataclass(frozen=True)
class Matrices:
    """Several matrices run as one (their cells one after the other): the full evaluation is the
    constant-plant matrix and the changing-plant one."""
    parts: Tuple[Matrix, ...]

    def cases(self) -> List[Dict[str, Any]]:
        return [c for m in self.parts for c in m.cases()]

    def __len__(self) -> int:
        return sum(len(m) for m in self.parts)

    def __iter__(self) -> Iterator[Matrix]:
        return iter(self.parts)


AnyMatrix = Union[Matrix, Matrices]


def with_axes(matrix: AnyMatrix, **axes: Any) -> AnyMatrix:
    """The matrix with some axes replaced (in every part of a Matrices)."""
    if isinstance(matrix, Matrices):
        return Matrices(tuple(replace(m, **axes) for m in matrix.parts))
    return replace(matrix, **axes)


def parts_of(matrix: AnyMatrix) -> Tuple[Matrix, ...]:
    return matrix.parts if isinstance(matrix, Matrices) else (matrix,)


# ---------------------------------------------------------------------------------------------
# A clutch that changes during a run (issue 21, part 3): one controller object on a plant whose
# parameters follow a schedule (Plant.set_changes, applied in C++ between periods). The
# sequence's name gives both its reference and its schedule; N is its random sequence's seed.
#
# "wear N": 20 minutes of work (a random clutch sequence of 1200 s, as 'random N' but longer)
#   while Kl falls by 25 %, Ll rises by 15 %, both valves lose 20 % of their capacity and both
#   closing delays grow by 40 %, linearly from the first period to the last (wear, dirt,
#   temperature);
# "sag N": a random sequence of 120 s while the supply line sags from 9.5 to 7 bar (abs) and
#   recovers: 9.5 bar to 20 s, down to 7 bar at 50 s, held to 70 s, back to 9.5 bar at 100 s
#   (the ceiling 9.5 bar throughout: model.PS on the paper and realistic plants, just below the
#   truck governor's 9.6 bar cut-out).
WEAR_S = 1200.0
WEAR_END = {"Kl": 0.75, "Ll": 1.15, "supply_capacity": 0.8, "exhaust_capacity": 0.8, "close_delay": 1.4}
SAG_S = 120.0
SAG_POINTS = ((0.0, 9.5e5), (20.0, 9.5e5), (50.0, 7.0e5), (70.0, 7.0e5), (100.0, 9.5e5))  # (t [s], [Pa])
CHANGE_KINDS = ("wear", "sag")
# Evaluation and tuning sequences of the changing plant (the seeds of the constant matrix's
# random sequences are its evaluation ones; tuning uses 1001 and up, as every round did).
CHANGING_SEQUENCES = tuple(f"{k} {s}" for k in CHANGE_KINDS for s in RANDOM_SEEDS[:1])
TUNING_CHANGING_SEQUENCES = tuple(f"{k} 1001" for k in CHANGE_KINDS)
# The controllers of the changing cells: IV, and II for the air (20 minutes per cell: the
# ablations and the baselines are left to the constant matrix).
CHANGING_CONTROLLERS = ("II", "IV")


def _changing(name: str) -> Tuple[str, int]:
    kind, _, seed = name.partition(" ")
    if kind not in CHANGE_KINDS or not seed.isdigit():
        raise ValueError(f"unknown sequence {name!r}: benchmark, smooth, 'random N', 'wear N' or 'sag N'")
    return kind, int(seed)


def is_changing(name: str) -> bool:
    """Whether a sequence name runs on a changing plant ('wear N', 'sag N')."""
    return name.partition(" ")[0] in CHANGE_KINDS


def changes(name: str) -> List[Tuple[float, Dict[str, float]]]:
    """The plant change schedule of a sequence name: [(t [s], PlantChange fields)], [] for the
    constant sequences."""
    if not is_changing(name):
        return []
    kind, _ = _changing(name)
    if kind == "wear":
        return [(0.0, {}), (WEAR_S, dict(WEAR_END))]
    return [(t, {"supply_max": p}) for t, p in SAG_POINTS]


FULL_CONSTANT = Matrix()
CHANGING = Matrix(loads=("nominal",), sequences=CHANGING_SEQUENCES, controllers=CHANGING_CONTROLLERS)
FULL = Matrices((FULL_CONSTANT, CHANGING))
# The tuning matrix every round of IV was tuned on (never the evaluation's sequences or seeds):
# random 1001-1005 x noise seeds 101, 102, and the changing plant's 'wear 1001', 'sag 1001'.
TUNING_SEEDS = (101, 102)
TUNING = Matrices((Matrix(seeds=TUNING_SEEDS, sequences=tuple(f"random {s}" for s in range(1001, 1006))),
                   replace(CHANGING, seeds=TUNING_SEEDS, sequences=TUNING_CHANGING_SEQUENCES)))
# The CI matrix (tests/python/test_evaluate.py): a few cells per plant, and the supply sag on
# each plant (120 s each).
REDUCED = Matrices((Matrix(loads=("nominal", "Kl x0.75"), seeds=(1,), sequences=("benchmark", "random 1"),
                           controllers=("II", "IV")),
                    Matrix(loads=("nominal",), seeds=(1,), sequences=("sag 1",), controllers=("II", "IV"))))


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
    elif is_changing(name):
        kind, seed = _changing(name)
        ref = sequences.from_steps(random_steps(seed, WEAR_S if kind == "wear" else SAG_S), limit=False)
    else:
        raise ValueError(f"unknown sequence {name!r}: benchmark, smooth, 'random N', 'wear N' or 'sag N'")
    ref.setflags(write=False)
    return ref
