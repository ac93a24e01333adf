"""False alarms of clutchd's monitors on cells of the evaluation matrix (docs/SAFETY.md, "False
alarms over the evaluation matrix"): a reduced set of `clutchctl evaluate`'s cells through the
controller node and the plant twin (clutchctl.evaluate.false_alarms); the whole matrix is
benchmarks/false_alarms.py."""
from __future__ import annotations

import numpy as np
import pytest

from clutchctl import _core, plant_params
from clutchctl.evaluate import false_alarms, matrix


def cell(valveset, plant, load, sequence, controller, seed=1):
    return {"valveset": valveset, "plant": plant, "load": load, "seed": seed, "sequence": sequence,
            "controller": controller}


# Every plant, both valvesets, the loads at x0.75 / x1.25 and the other clutch, the controllers
# clutchd runs (III, IV) and the paper's II, and issue 21's supply-sag cell (120 s).
REDUCED = [
    cell(1, "paper", "nominal", "benchmark", "III"),
    cell(2, "paper", "Kl x1.25", "random 1", "IV"),
    cell(1, "realistic", "Kl x0.75", "random 2", "IV"),
    cell(2, "realistic", "Ll x1.25", "smooth", "III"),
    cell(1, "truck", "Ml x0.75", "random 3", "IV"),
    cell(2, "truck", "other clutch", "benchmark", "II"),
    cell(1, "truck", "Kl x1.25", "smooth", "IV"),
    cell(1, "truck", "nominal", "sag 1", "IV"),
    cell(2, "realistic", "nominal", "sag 1", "II"),
]


@pytest.mark.parametrize("case", REDUCED, ids=lambda c: " ".join(str(v) for v in c.values()))
def test_no_false_alarm_on_evaluation_cells(case):
    r = false_alarms.run_cell(case)
    assert r["ticks"] == len(matrix.reference(case["sequence"]))
    false = {m: r[f"false_{m}"] for m in false_alarms.MONITORS}
    assert false == {m: 0 for m in false_alarms.MONITORS}, r["trip_log"]
    assert r["max_drift_ratio"] < 1.0


def test_the_node_loop_counts_a_real_fault():
    # The same loop sees a fault: the supply line sags to 1.5 bar 0.2 s into the run, so the
    # 12 mm target cannot be reached; the node trips with the piston far below it (a real loss,
    # not a false alarm).
    c = false_alarms.node_config(cell(1, "paper", "nominal", "benchmark", "III"))
    p = _core.node.PlantNodeConfig()
    p.plant = plant_params(1, plant="paper", seed=1, x1_noise=5e-6, p_noise=200.0)
    ref = np.full(6000, 12e-3)
    ref[:500] = 0.0
    r = _core.node.run_node_loop(c, p, ref, [(0.0, _core.PlantChange(supply_max=9e5)),
                                              (0.2, _core.PlantChange(supply_max=1.5e5))])
    assert r["trips"] >= 1
    assert any(abs(t["x1"] - t["x1_ref"]) > false_alarms.LOSS_M for t in r["trip_log"])
