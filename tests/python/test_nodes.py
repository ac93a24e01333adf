"""_core.node: the deploy node logic through the bindings (the C++ tests cover the logic)."""
import pathlib

import pytest

from clutchctl import _core

node, canc = _core.node, _core.can
ROOT = pathlib.Path(__file__).resolve().parents[2]
MS = 1_000_000


def _cfg():
    c = node.ControllerNodeConfig()
    c.controller = _core.valveset_controller(1)
    return c


def test_controller_node_acts_after_warm_up_and_fails_safe():
    # Closed loop with the plant node: the rationality monitors (on by default) refuse a fixed
    # reading while the valves move air, so the sensor frames come from the simulated actuator.
    n = node.ControllerNode(_cfg())
    pc = node.PlantNodeConfig()
    pc.plant = _core.valveset_plant(1)
    plant = node.PlantNode(pc)
    for k in range(30):
        n.on_frame(*plant.tick(k * MS, 1 if k else 0), k * MS)
        if k % 10 == 0:
            n.on_frame(0x110, canc.encode(canc.ReferenceFrame(10e-3, True, canc.TypeCode.UNSPECIFIED, k // 10)), k * MS)
        t = n.tick(k * MS)
        plant.on_frame(0x101, t.valve, k * MS)
    assert not t.safe and t.cmd.supply and t.active == 0
    st, f = canc.decode_valve_cmd(t.valve)
    assert st == canc.DecodeStatus.OK and f.supply
    # Silence: safe within the 5 ms timeout + 1 period.
    for k in range(30, 37):
        t = n.tick(k * MS)
    assert t.safe and not t.cmd.supply and not t.cmd.exhaust
    assert t.active & node.FAULT_BITS["SensorTimeout"]
    assert n.stats["trips"] == 1
    # The C++ counters reach Python: 7 silent ticks, the first held (stale_hold_ticks = 1),
    # the next four closed, then the safe state; the newest sample is then 7 ms old.
    s = n.stats
    assert n.config.stale_hold_ticks == 1
    assert (s["stale_ticks"], s["stale_held"], s["stale_closed"], s["gap_ticks"]) == (7, 1, 4, 0), s
    assert s["max_sensor_age_ns"] == 7 * MS


def test_on_frame_results_and_bad_input():
    n = node.ControllerNode(_cfg())
    assert n.on_frame(0x100, bytes(8), 0) == node.RxResult.BAD_CRC
    assert n.on_frame(0x555, bytes(8), 0) == node.RxResult.IGNORED
    assert n.on_frame(0x100, bytes(7), 0) == node.RxResult.BAD_DLC
    with pytest.raises(ValueError, match="at most 8"):
        n.on_frame(0x100, bytes(9), 0)
    bad = _cfg()
    bad.sensor_timeout = 0.0
    with pytest.raises(ValueError, match="sensor_timeout"):
        node.ControllerNode(bad)


def test_plant_node_drops_stale_commands():
    c = node.PlantNodeConfig()
    c.plant = _core.valveset_plant(1)
    p = node.PlantNode(c)
    p.tick(0, 0)
    p.on_frame(0x101, canc.encode(canc.ValveCmdFrame(True, False, 0)), 0)
    for k in range(1, 20):
        p.tick(k * MS)
    assert p.stats["stale_periods"] == 14  # ticks 6..19: the command is older than 5 ms
    assert p.stats["skipped_periods"] == 0
    assert not p.supply_open


def test_config_errors_name_key_and_line(tmp_path):
    with pytest.raises(ValueError, match=r"c.toml:3: controller.gains.k: must be in \(0, 1e\+06\] 1/s"):
        node.parse_config("[controller.gains]\n\nk = -1\n", "c.toml")
    cfg = node.load_config(str(ROOT / "deploy" / "clutch.toml"))
    assert cfg.safe_state == node.SafeState.HOLD and cfg.ids.sensor == 0x100


def test_every_config_key_and_fault_bit_is_in_the_deploy_docs():
    doc = (ROOT / "docs" / "DEPLOY.md").read_text(encoding="utf-8")
    # The node's safety keys are in the generated table of docs/PARAMETERS.md (from the same
    # descriptions as the keys: cpp/node/node_config.hpp); the others in DEPLOY.md by hand.
    params = (ROOT / "docs" / "PARAMETERS.md").read_text(encoding="utf-8")
    missing = [k for k in node.config_keys() if f"`{k}`" not in doc and f"`{k}`" not in params]
    assert not missing
    for name in node.FAULT_BITS:
        assert name in doc


def test_a_node_configuration_cannot_change_after_construction():
    n = node.ControllerNode(_cfg())
    n.config.sensor_timeout = 100.0          # changes a copy only
    n.config.controller.x1_meas_max = 1.0
    assert n.config.sensor_timeout == 5e-3 and n.config.controller.x1_meas_max == 26e-3
    with pytest.raises(AttributeError):
        n.config = _cfg()
    # Silence still trips after the validated 5 ms.
    for k in range(10):
        n.on_frame(0x100, canc.encode(canc.SensorFrame(5e-3, 1.5e5, k % 15)), k * MS)
        if k % 10 == 0:
            n.on_frame(0x110, canc.encode(canc.ReferenceFrame(10e-3, True, canc.TypeCode.UNSPECIFIED, 0)), k * MS)
        n.tick(k * MS)
    for k in range(10, 16):
        t = n.tick(k * MS)
    assert t.active & node.FAULT_BITS["SensorTimeout"]
    c = node.PlantNodeConfig()
    c.plant = _core.valveset_plant(1)
    p = node.PlantNode(c)
    p.config.valve_timeout = 1.0
    assert p.config.valve_timeout == 5e-3
