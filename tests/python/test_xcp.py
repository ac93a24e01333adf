"""XCP on CAN (docs/XCP.md): pyxcp as the master against the controller node in-process over
python-can's virtual bus, stepped in lock step by a driver thread; the A2L read by pya2l."""
import os
import pathlib
import struct
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

import can

from clutchctl import canbridge as cb, cli, xcp

# pyxcp and pya2l are test dependencies (pyproject.toml): missing, these tests fail, not skip.
import pyxcp.master  # noqa: E402,F401
from pyxcp.master.errorhandler import SystemExit as XcpRefused  # noqa: E402

# The master as the VM scenario builds it (tests/vm/xcp_scenario.py), on the virtual bus here.
sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2] / "tests" / "vm"))
import xcp_scenario as xs  # noqa: E402

_channel = iter(range(10**6))

# Steps every 0.3 s, so that a gain written during a run meets a step to act on.
REF = np.repeat(np.tile([2e-3, 12e-3, 6e-3, 18e-3], 100), 300)


class Driver(threading.Thread):
    """TCU, plant and the XCP controller node on one virtual channel, stepped in lock step (no
    clock: one period after the other, as fast as Python goes), and a twin loop without XCP on a
    channel of its own, whose valve commands per tick show what the loop does without a write."""

    def __init__(self, channel: str):
        super().__init__(daemon=True)
        self.buses = [can.Bus(interface="virtual", channel=channel) for _ in range(3)]
        self.twin_buses = [can.Bus(interface="virtual", channel=channel + "-twin") for _ in range(3)]
        self.ctrl = xcp.XcpControllerBridge(valveset=1)
        self.twin = cb.ControllerBridge(valveset=1)
        self.eps = [cb.Endpoint(cb.ReferenceSender(REF), self.buses[0]),
                    cb.Endpoint(cb.PlantBridge(valveset=1), self.buses[1]),
                    cb.Endpoint(self.ctrl, self.buses[2])]
        self.twin_eps = [cb.Endpoint(cb.ReferenceSender(REF), self.twin_buses[0]),
                         cb.Endpoint(cb.PlantBridge(valveset=1), self.twin_buses[1]),
                         cb.Endpoint(self.twin, self.twin_buses[2])]
        self.k = 0
        self.twin_valves = {}  # node tick -> (supply, exhaust) of the twin
        self.stop = threading.Event()
        self.error = None

    def run(self):
        try:
            while not self.stop.is_set() and self.k < len(REF):
                cb.step_lockstep(self.eps, self.k * cb.PERIOD_NS)
                cb.step_lockstep(self.twin_eps, self.k * cb.PERIOD_NS)
                self.k += 1
                t = self.twin.last_tick
                self.twin_valves[self.k] = (int(t.cmd.supply), int(t.cmd.exhaust))
                time.sleep(0)  # let the master's threads run
        except Exception as e:  # pragma: no cover - reported by the test
            self.error = e

    def wait_ticks(self, n, timeout=120.0):
        end = self.k + n
        t0 = time.monotonic()
        while self.k < end:
            assert self.error is None and self.is_alive(), self.error
            assert time.monotonic() - t0 < timeout, "the driver is too slow"
            time.sleep(0.005)

    def close(self):
        self.stop.set()
        self.join(10)
        for b in self.buses + self.twin_buses:
            b.shutdown()


@pytest.fixture
def session():
    ch = f"xcp-{next(_channel)}"
    drv = Driver(ch)
    drv.start()
    try:
        signals = (("tick", "U32"), ("x1", "F32"), ("p", "F32"), ("supply", "U8"), ("exhaust", "U8"))
        with xs.pyxcp_master("virtual", ch, 2.0, signals=signals) as (master, policy, _):
            yield drv, master, policy
    finally:
        drv.close()


_read, _write_double = xs.read_param, xs.write_double


def test_pyxcp_reads_every_characteristic_runs_daq_calibrates_and_is_refused(session):
    drv, master, policy = session
    res = master.connect()
    assert res.maxCto == 8 and res.maxDto == 8
    assert master.getStatus() is not None
    master.getCommModeInfo()

    # Every characteristic, as the node runs it.
    params = {p["name"]: p for p in drv.ctrl.xcp.params}
    cfg = drv.ctrl.node.config.controller
    for p in params.values():
        obj = cfg
        for part in p["name"].split("."):
            obj = getattr(obj, part)
        v = _read(master, p)
        want = float(obj) if not hasattr(obj, "value") else obj.value
        assert v == pytest.approx(want, rel=0, abs=0) or (np.isnan(v) and np.isnan(want)), p["name"]

    # Polling: SHORT_UPLOAD of the signal block.
    sig = {s["name"]: s for s in xcp.node.XcpSlave.signals}
    drv.wait_ticks(50)
    (tick,) = struct.unpack("<I", bytes(master.shortUpload(4, sig["tick"]["address"]))[:4])
    assert tick >= 50

    # DAQ at 1 ms for 10 s of simulated time, a gain written two seconds in.
    policy.setup()
    policy.start()
    drv.wait_ticks(2000)
    alpha2 = params["gains.alpha2"]
    before = _read(master, alpha2)
    _write_double(master, alpha2["address"], 5 * before)
    drv.wait_ticks(8000)
    policy.stop()
    odts = len(policy.daq_lists[0].measurements_opt)  # as pyxcp packed the list
    sent = drv.ctrl.xcp.stats["daq_frames"] // odts
    t0 = time.monotonic()
    while len(policy.rows) < sent and time.monotonic() - t0 < 10:  # samples still being decoded
        time.sleep(0.05)
    rows = policy.rows
    ticks = [r[0] for r in rows]  # "tick" comes first in pyxcp's order (checked below)
    print(f"DAQ: {len(rows)} samples received of {sent} sent ({100 * len(rows) / sent:.3f} %), "
          f"{len(set(ticks))} distinct ticks")
    assert policy.daq_lists[0].headers[0][0] == "tick"
    assert sent >= 10000
    assert len(set(ticks)) >= 0.999 * sent
    assert np.all(np.diff(ticks) >= 1)

    # The write: logged once, applied between two ticks, the node runs it, and it changes the
    # loop: the DAQ'd valves equal the twin's up to the write's tick and differ after it.
    (w,) = drv.ctrl.writes
    assert w["name"] == "gains.alpha2" and w["before"] == before and w["after"] == 5 * before
    assert drv.ctrl.node.config.controller.gains.alpha2 == 5 * before
    assert _read(master, alpha2) == 5 * before
    col = {h[0]: i for i, h in enumerate(policy.daq_lists[0].headers)}  # pyxcp's order
    valves = {r[col["tick"]]: (r[col["supply"]], r[col["exhaust"]]) for r in rows}
    same_before = [v == drv.twin_valves[k] for k, v in valves.items() if k <= w["tick"]]
    same_after = [v == drv.twin_valves[k] for k, v in valves.items() if k > w["tick"]]
    assert same_before and all(same_before)
    assert not all(same_after)

    # Out of range (alpha2 must be positive): refused, nothing changes, nothing logged. pyxcp's
    # error matrix has no retry for these codes and ends the request with its own SystemExit.
    with pytest.raises(XcpRefused) as e:
        _write_double(master, alpha2["address"], -1.0)
    assert str(e.value.error_code) == "ERR_OUT_OF_RANGE"
    # Not safe live: the tick period is write protected (refused at its first bytes).
    with pytest.raises(XcpRefused) as e:
        _write_double(master, params["period"]["address"], 2e-3)
    assert str(e.value.error_code) == "ERR_WRITE_PROTECTED"
    assert drv.ctrl.node.config.controller.gains.alpha2 == 5 * before
    assert len(drv.ctrl.writes) == 1
    master.disconnect()


def _if_data_ids(if_data):
    """CAN_ID_MASTER / CAN_ID_SLAVE of XCP_ON_CAN, as pya2l parsed the IF_DATA blob."""
    out, pending = {}, None
    for blob in if_data.Blob:
        if blob.Generic.Name.Value == "XCP_ON_CAN":
            for e in blob.Generic.Element:
                if e.HasField("Identifier"):
                    pending = e.Identifier.Value
                elif e.HasField("Long") and pending:
                    out[pending], pending = e.Long.Value, None
    return out


def test_a2l_is_read_by_pya2l(tmp_path, capsys):
    out = tmp_path / "clutchd.a2l"
    assert cli.main(["a2l", str(out)]) == 0
    assert "characteristics" in capsys.readouterr().out
    from pya2l.parser import A2lParser
    with A2lParser() as parser:
        tree = parser.tree_from_a2l(out.read_bytes())
        # pya2l reads IF_DATA without an A2ML as a generic blob and warns about the blocks'
        # names there; nothing else may draw a warning.
        assert all(any(k in w for k in ("PROTOCOL_LAYER", "DAQ", "EVENT", "XCP_ON_CAN")) for w in parser.warnings), \
            parser.warnings
    module = tree.PROJECT.MODULE[0]
    chars = {c.Name.Value: c for c in module.CHARACTERISTIC}
    meas = {m.Name.Value: m for m in module.MEASUREMENT}
    slave = xcp.node.XcpSlave(xcp.node.ControllerNode(cb.controller_config()))
    assert set(chars) == {p["name"] for p in slave.params}
    assert set(meas) == {s["name"] for s in xcp.node.XcpSlave.signals}
    compu = {c.Name.Value: c for c in module.COMPU_METHOD}
    for p in slave.params:
        c = chars[p["name"]]
        assert compu[c.Conversion.Value].Unit.Value == p["unit"], p["name"]
        assert c.Address.Value == p["address"]
        if np.isfinite(p["min"]):
            assert c.LowerLimit.Value == pytest.approx(p["min"])
        if np.isfinite(p["max"]):
            assert c.UpperLimit.Value == pytest.approx(p["max"])
        assert c.HasField("READ_ONLY") == (not p["live"]), p["name"]
    for s in xcp.node.XcpSlave.signals:
        assert meas[s["name"]].ECU_ADDRESS.Address.Value == s["address"]
    (if_data,) = [d for d in module.IF_DATA if d.Name.Value == "XCP"]
    assert _if_data_ids(if_data) == {"CAN_ID_MASTER": xcp.CRO_ID, "CAN_ID_SLAVE": xcp.DTO_ID, "BAUDRATE": 1000000}


def test_xcp_ids_are_free_and_documented_in_the_dbc():
    import cantools
    from clutchctl import dbc_path
    db = cantools.database.load_file(dbc_path())
    used = {m.frame_id for m in db.messages}
    assert xcp.CRO_ID not in used and xcp.DTO_ID not in used
    assert all(xcp.CRO_ID > i and xcp.DTO_ID > i for i in used)  # below every frame of the loop
    with open(dbc_path(), encoding="utf-8") as f:
        text = f.read()
    assert f"0x{xcp.CRO_ID:X}" in text and f"0x{xcp.DTO_ID:X}" in text


ROOT = pathlib.Path(__file__).resolve().parents[2]
BIN = pathlib.Path(os.environ.get("CLUTCHCTL_BIN_DIR", ROOT / "build" / "cpp" / "cpp" / "runtime"))


def _clutchd(*args):
    exe = BIN / "clutchd"
    if not exe.is_file():
        pytest.fail(f"{exe} not found: build the C++ tree first (make cpp) or set CLUTCHCTL_BIN_DIR", pytrace=False)
    return subprocess.run([str(exe), *map(str, args)], capture_output=True, text=True, timeout=60)


def test_clutchd_a2l_is_clutchctl_a2l(tmp_path):
    # The shipped configuration without its SecOC key (a systemd credential, not on this machine).
    text = (ROOT / "deploy" / "clutch.toml").read_text(encoding="utf-8")
    assert "\nkey_file = " in text
    cfg = tmp_path / "clutch.toml"
    cfg.write_text("\n".join('key_file = ""' if line.startswith("key_file = ") else line
                             for line in text.splitlines()) + "\n", encoding="utf-8")
    r = _clutchd("--a2l", tmp_path / "d.a2l", "--config", cfg)
    assert r.returncode == 0, r.stderr
    assert cli.main(["a2l", str(tmp_path / "p.a2l"), "--config", str(cfg)]) == 0
    assert (tmp_path / "d.a2l").read_text() == (tmp_path / "p.a2l").read_text()


def test_clutchd_xcp_runs_and_reports_its_session():
    r = _clutchd("--can", "sim", "--xcp", "--duration", "0.2", "--quiet")
    assert r.returncode == 0, r.stderr
    assert "clutchd: xcp: 0 commands (0 errors), 0 writes accepted, 0 refused, 0 DAQ frames" in r.stderr
