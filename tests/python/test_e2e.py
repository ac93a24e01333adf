"""E2E supervision and escalation seen from Python and from clutchd: the forger of issue 10
trips, the supervisor frame and the stats report it, the profile 1 CRC option is byte
compatible, the keys reach clutchd's configuration (the C++ tests cover the logic)."""
import json
import os
import pathlib
import subprocess

import cantools
import pytest

from clutchctl import _core

node, canc = _core.node, _core.can
ROOT = pathlib.Path(__file__).resolve().parents[2]
MS = 1_000_000
DB = cantools.database.load_file(str(ROOT / "can" / "clutchctl.dbc"))


def _cfg():
    c = node.ControllerNodeConfig()
    c.controller = _core.valveset_controller(1)
    return c


def _plant():
    pc = node.PlantNodeConfig()
    pc.plant = _core.valveset_plant(1)
    return node.PlantNode(pc)


def _period(n, plant, k, forge=False):
    """One closed-loop period against the plant node (the rationality monitors, on by default,
    refuse a fixed reading while the valves move air); forge: a second sender follows each
    genuine frame with counter + 1 and a reading 0.05 mm off (plausible, so only the two-sender
    monitor can tell)."""
    fid, data = plant.tick(k * MS, 1 if k else 0)
    r = n.on_frame(fid, data, k * MS)
    if forge:
        st, g = canc.decode_sensor(data)
        assert st == canc.DecodeStatus.OK
        n.on_frame(0x100, canc.encode(canc.SensorFrame(g.x1_m + 5e-5, g.p_pa, (g.counter + 1) % 15)), k * MS)
    if k % 10 == 0:
        n.on_frame(0x110, canc.encode(canc.ReferenceFrame(10e-3, True, canc.TypeCode.UNSPECIFIED, k // 10)), k * MS)
    t = n.tick(k * MS)
    plant.on_frame(0x101, t.valve, k * MS)
    return r, t


def test_a_genuine_plus_one_forger_trips_and_the_supervisor_frame_says_why():
    n, plant = node.ControllerNode(_cfg()), _plant()
    for k in range(300):  # settled at the 10 mm reference
        _, t = _period(n, plant, k)
    assert not t.safe
    k0 = 300
    tripped = None
    for k in range(k0, k0 + 20):
        r, t = _period(n, plant, k, forge=True)
        assert r in (node.RxResult.ACCEPTED, node.RxResult.BAD_COUNTER)
        if t.safe and tripped is None:
            tripped = k - k0 + 1
        if t.supervisor is not None and tripped is not None:
            st, sup = canc.decode_supervisor(t.supervisor)
            assert st == canc.DecodeStatus.OK and t.supervisor_id == canc.SUPERVISOR_ID
            assert sup.escalation & (1 << canc.escalation_bits()["SensorSenders"])
            # cantools reads the same frame from the DBC.
            m = DB.get_message_by_frame_id(canc.SUPERVISOR_ID)
            assert m.decode(t.supervisor, decode_choices=False)["SUP_Escalation"] == sup.escalation
    assert tripped == 4
    s = n.stats
    assert s["escalation_trips"] == 1 and s["sender_conflicts"] >= 3
    assert s["escalation_ever"] & (1 << canc.escalation_bits()["SensorSenders"])
    assert n.supervisor_state.sensor_e2e_state == 3  # Invalid: every other slot repeated


def test_profile_1_crc_matches_the_published_vectors_and_keeps_the_layout():
    zero = bytes(8)
    assert canc.e2e_crc(0x0123, zero, profile=canc.E2EProfile.AUTOSAR_P1) == 0xCC
    assert canc.e2e_crc(0x0123, bytes([0, 1, 0, 0, 0, 0, 0, 0]), profile=canc.E2EProfile.AUTOSAR_P1) == 0x91
    f = canc.SensorFrame(4e-3, 2e5, 9)
    a, b = canc.encode(f), canc.encode(f, profile=canc.E2EProfile.AUTOSAR_P1)
    assert a[1:] == b[1:] and a[0] != b[0] and b[1] & 0x0F == 9
    assert canc.decode_sensor(b, profile=canc.E2EProfile.AUTOSAR_P1)[0] == canc.DecodeStatus.OK
    assert canc.decode_sensor(b)[0] == canc.DecodeStatus.BAD_CRC
    # The DBC describes both: cantools decodes the profile 1 frame's signals alike.
    m = DB.get_message_by_frame_id(canc.SENSOR_ID)
    da, db = m.decode(a), m.decode(b)
    assert {k: v for k, v in da.items() if k != "SNS_Crc"} == {k: v for k, v in db.items() if k != "SNS_Crc"}
    # A node and a plant on profile 1 close the loop.
    cfg = _cfg()
    cfg.e2e.profile = canc.E2EProfile.AUTOSAR_P1
    pc = node.PlantNodeConfig()
    pc.plant = _core.valveset_plant(1)
    pc.e2e_profile = canc.E2EProfile.AUTOSAR_P1
    n, p = node.ControllerNode(cfg), node.PlantNode(pc)
    sid, data = p.tick(0, 0)
    assert n.on_frame(sid, data, 0) == node.RxResult.ACCEPTED
    assert node.ControllerNode(_cfg()).on_frame(sid, data, 0) == node.RxResult.BAD_CRC


def test_e2e_and_escalation_keys_reach_the_configuration_with_named_errors():
    c = node.parse_config('[safety.e2e]\nprofile = "autosar_p1"\n[safety.e2e.reference]\nwindow_size = 40\n'
                          '[safety.escalation]\noverrun_limit = 50\n', "x.toml")
    assert c.e2e.profile == canc.E2EProfile.AUTOSAR_P1
    assert c.e2e.reference.window_size == 40 and c.escalation.overrun_limit == 50
    for key in ("safety.e2e.profile", "safety.e2e.sensor.window_size", "safety.e2e.reference.loss_limit",
                "safety.escalation.overrun_window", "can.supervisor_id"):
        assert key in node.config_keys(), key
    with pytest.raises(ValueError, match=r"x.toml:2: safety.e2e.sensor.max_error_valid: must be at most window_size"):
        node.parse_config("[safety.e2e.sensor]\nmax_error_valid = 30\n", "x.toml")
    with pytest.raises(ValueError, match=r"x.toml:2: safety.escalation.overrun_limit: must be in \[1, 1000\]"):
        node.parse_config("[safety.escalation]\noverrun_limit = 0\n", "x.toml")
    fields = {f["name"] for f in node.E2EWindowParams.fields()}
    assert {"window_size", "min_ok_init", "max_error_init", "min_ok_valid", "max_error_valid",
            "min_ok_invalid", "max_error_invalid"} <= fields


def _clutchd():
    exe = pathlib.Path(os.environ.get("CLUTCHCTL_BIN_DIR", ROOT / "build" / "cpp" / "cpp" / "runtime")) / "clutchd"
    if not exe.is_file():
        pytest.fail(f"{exe} not found: build the C++ tree first (make cpp) or set CLUTCHCTL_BIN_DIR", pytrace=False)
    return str(exe)


def test_clutchd_reports_the_supervisor_in_its_summary_and_stats(tmp_path):
    out = tmp_path / "s.json"
    r = subprocess.run([_clutchd(), "--can", "sim", "--duration", "0.5", "--stats-json", str(out)],
                       capture_output=True, text=True, timeout=30)
    assert r.returncode == 0, r.stderr
    s = json.loads(out.read_text(encoding="utf-8"))
    assert s["sensor_e2e_state"] == "valid" and s["reference_e2e_state"] in ("init", "valid")
    assert s["escalation_ever"] == [] and s["escalation_trips"] == 0 and s["sender_conflicts"] == 0
    assert "supervisor: E2E sensor valid" in r.stdout
    chk = subprocess.run([_clutchd(), "--check-config"], capture_output=True, text=True, timeout=30)
    assert chk.returncode == 0, chk.stderr
    assert "e2e: profile clutchctl" in chk.stdout and "supervisor 0x182" in chk.stdout
