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


def test_a_cell_runs_the_monitors_of_a_given_clutchd_config():
    # benchmarks/false_alarms.py --config: the monitors' settings from clutchd's TOML, the
    # controller always the cell's; a bad value is clutchd's own one-line error.
    case = cell(2, "truck", "nominal", "benchmark", "II")
    c = false_alarms.node_config(case, "[safety.rationality]\nflow_min_factor = 0.7\n")
    assert c.rationality.flow_min_factor == 0.7
    assert false_alarms.node_config(case).rationality.flow_min_factor == 0.8
    assert c.controller.type == _core.ControllerType.GLOBAL != _core.node.ControllerNodeConfig().controller.type
    with pytest.raises(ValueError, match=r"^x\.toml:2: safety\.rationality\.flow_min_factor"):
        false_alarms.node_config(case, "[safety.rationality]\nflow_min_factor = 7\n", "x.toml")
    # The setting reaches the run: with the tracking monitor off, a short stroke that the
    # defaults hold without a trip still runs, and the monitor's margin stays at 0.
    off = false_alarms.run_cell(cell(1, "paper", "nominal", "benchmark", "III"), "[safety.tracking]\nenabled = false\n")
    on = false_alarms.run_cell(cell(1, "paper", "nominal", "benchmark", "III"))
    assert off["max_tracking_ratio"] == 0.0 < on["max_tracking_ratio"]
