"""The evaluation matrix's cells through clutchd's node logic: the false-alarm run of the tracking,
slow-drift and rationality monitors (docs/SAFETY.md, "False alarms over the evaluation matrix").

Each cell's controller and plant (:func:`controller_for`, :func:`plant_for`, the cell's change
schedule) run as the controller node with its default configuration (what clutchd runs:
rationality, tracking and drift monitors on, their default pipelines) against the plant twin,
frames encoded and decoded as on the bus (``_core.node.run_node_loop``, one C++ call per cell).
A trip with the real piston more than 2 mm (the issue's bound) off its target is a real loss of
tracking; every other trip is a false alarm, counted per monitor."""
from __future__ import annotations

from typing import Any, Dict, Mapping

from .. import _core
from ..sim import change_knots
from .cells import controller_for, plant_for
from .matrix import changes, reference

LOSS_M = 2e-3  # [m] a trip with the real piston farther than this from its target is a real loss
MONITORS = ("tracking", "drift", "rationality", "other")


def node_config(case: Mapping[str, Any], config_text: str = "", config_name: str = "<config>") -> Any:
    """The controller node's configuration of a cell: clutchd's defaults, or the clutchd TOML
    ``config_text`` (its monitors' settings: to measure what a setting trades), and the cell's
    controller in either case."""
    c = _core.node.parse_config(config_text, config_name) if config_text else _core.node.ControllerNodeConfig()
    c.controller = controller_for(str(case["controller"]), int(case["valveset"]), str(case["plant"]))
    return c


def monitor_of(trip: Mapping[str, Any]) -> str:
    """Which monitor a trip of run_node_loop's log belongs to."""
    if trip["tracking"]:
        return "tracking"
    if trip["drift"]:
        return "drift"
    if trip["faults"] & _core.node.RATIONALITY_FAULTS:
        return "rationality"
    return "other"


def run_cell(case: Mapping[str, Any], config_text: str = "") -> Dict[str, Any]:
    """One cell through the nodes -> its trips: false ones per monitor, real losses, margins.
    config_text: clutchd TOML for the controller node (:func:`node_config`); "" the defaults."""
    vs, plant, seq = int(case["valveset"]), str(case["plant"]), str(case["sequence"])
    pc = _core.node.PlantNodeConfig()
    pc.plant = plant_for(plant, vs, str(case["load"]), int(case["seed"]))
    r = _core.node.run_node_loop(node_config(case, config_text), pc, reference(seq), change_knots(changes(seq)))
    out: Dict[str, Any] = {f"false_{m}": 0 for m in MONITORS}
    out["losses"] = 0
    trips = []
    for t in r["trip_log"]:
        off = abs(t["x1"] - t["x1_ref"])
        kind = monitor_of(t)
        if off > LOSS_M:
            out["losses"] += 1
        else:
            out[f"false_{kind}"] += 1
        trips.append({"t_s": t["tick"] * 1e-3, "monitor": kind, "rule": str(t["tracking_rule"]), "x1_mm": t["x1"] * 1e3,
                      "ref_mm": t["x1_ref"] * 1e3, "faults": int(t["faults"]), "loss": off > LOSS_M})
    out["trips"] = int(r["trips"])
    out["unlogged"] = int(r["trips"]) - len(r["trip_log"])  # beyond the log's 64 (counted as trips only)
    out["ticks"] = int(r["ticks"])
    for k in ("max_tracking_ratio", "max_creep_ratio", "max_force_ratio", "max_drift_ratio"):
        out[k] = float(r[k])
    out["trip_log"] = trips
    return out
