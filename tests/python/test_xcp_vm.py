"""pyxcp against the real ``clutchd --xcp`` over SocketCAN (docs/XCP.md, issue 23): the
scenario tests/vm/xcp_scenario.py runs clutch-plant, clutchd with its XCP slave, a python-can
TCU and pyxcp on vcan0 (natively where vcan0 exists, else in the tools/vm/vmrun guest, as
test_socketcan_vm.py does: never skipped silently), and this file checks its artifacts against
the configuration, the A2L clutchd wrote (read by pya2l) and the bus as candump recorded it.

In the guest the nodes run at the calibrated time scale (8 or more ms of wall clock per 1 ms
period), so the DAQ list runs 2 s of node time there (the 10 s at 1 ms of the issue run
in-process in test_xcp.py); the received share is checked against what clutchd counted as
sent, as there.
"""
import json
import math
import re
import sys

import numpy as np
import pytest

import can  # noqa: F401

from clutchctl import _core, canbridge, replay
from test_socketcan_vm import ROOT, VM_CONFIG, _bin_dir, skip_unless_vcan_or_vm, time_scale_arg, vcan_run

# Alone, after the parallel tests (make py-test): the guest's timing checks are not for sharing
# the cores with other tests (tests/python/conftest.py).
pytestmark = pytest.mark.serial

SCENARIO = ROOT / "tests" / "vm" / "xcp_scenario.py"
DAQ_S = 2.0  # [s of node time]


@pytest.fixture(scope="module")
def art(tmp_path_factory):
    skip_unless_vcan_or_vm()
    bins = _bin_dir()
    out = tmp_path_factory.mktemp("xcpvm")
    # -X faulthandler: should the scenario ever die of a signal, the failure shows every
    # thread's Python stack (issue 23's SIGSEGV was pyxcp's listener thread fed a foreign frame
    # before the DAQ setup: xcp_scenario.xcp_bus). A crash fails the test; nothing is run again.
    argv = [sys.executable, "-X", "faulthandler", str(SCENARIO), "--bin-dir", str(bins), "--out", str(out),
            "--config", str(VM_CONFIG), "--time-scale", time_scale_arg(), "--daq-s", str(DAQ_S)]
    r, native, elapsed = vcan_run(argv, "the XCP scenario", out, bins, vm_timeout=900)
    print(f"\n{r.stdout.strip()} ({'native' if native else 'VM'}, {elapsed:.1f} s with the boot)")
    js = json.loads((out / "xcp-master.json").read_text(encoding="utf-8"))
    js["dir"] = out
    return js


def _node_config():
    return canbridge.controller_config(config_file=str(VM_CONFIG))


def test_pyxcp_reads_every_characteristic_of_clutchd(art):
    assert art["max_cto"] == 8 and art["max_dto"] == 8
    cfg = _node_config().controller
    read = art["characteristics"]
    params = _core.node.XcpSlave(_core.node.ControllerNode(_node_config())).params
    assert set(read) == {p["name"] for p in params}
    for name, v in read.items():
        obj = cfg
        for part in name.split("."):
            obj = getattr(obj, part)
        want = obj.value if hasattr(obj, "value") else float(obj)
        assert v == want or (math.isnan(v) and math.isnan(want)), name
    # Polling: the tick moves between SHORT_UPLOADs, x1 and p are the plant's.
    ticks = [s["tick"] for s in art["short_upload"]]
    assert ticks == sorted(ticks) and ticks[-1] > ticks[0] > 0, ticks


def test_the_a2l_clutchd_wrote_describes_what_the_master_read(art):
    from pya2l.parser import A2lParser
    with A2lParser() as parser:
        tree = parser.tree_from_a2l((art["dir"] / "clutchd.a2l").read_bytes())
    module = tree.PROJECT.MODULE[0]
    chars = {c.Name.Value: c.Address.Value for c in module.CHARACTERISTIC}
    meas = {m.Name.Value: m.ECU_ADDRESS.Address.Value for m in module.MEASUREMENT}
    assert chars == art["addresses"]
    assert {n: meas[n] for n in art["daq_signals"]} == {n: art["signal_addresses"][n] for n in art["daq_signals"]}


def _bus(art):
    """Per frame id, the decoded values on the bus as candump saw them."""
    msgs = replay.read_log(str(art["dir"] / "xcp.log"))
    sensors, refs, valves, dto = [], [], [], 0
    for m in msgs:
        d = bytes(m.data)
        if m.arbitration_id == 0x100:
            st, f = _core.can.decode_sensor(d)
            if st == _core.can.DecodeStatus.OK:
                sensors.append((f.x1_m, f.p_pa))
        elif m.arbitration_id == 0x110:
            st, f = _core.can.decode_reference(d)
            if st == _core.can.DecodeStatus.OK:
                refs.append(f.x1_ref_m)
        elif m.arbitration_id == 0x101:
            st, f = _core.can.decode_valve_cmd(d)
            assert st == _core.can.DecodeStatus.OK
            valves.append((int(f.supply), int(f.exhaust)))
        elif m.arbitration_id == 0x7F1:
            dto += 1
    return sensors, refs, valves, dto


def test_daq_list_of_clutchd_arrives_every_tick_with_the_bus_values(art):
    rows = art["rows"]
    col = {n: i for i, n in enumerate(art["headers"])}
    ticks = np.array([r[col["tick"]] for r in rows])
    m = re.search(r"clutchd: xcp: (\d+) commands \((\d+) errors\), (\d+) writes accepted, (\d+) refused, "
                  r"(\d+) DAQ frames", art["clutchd_stderr"])
    assert m, art["clutchd_stderr"]
    sent = int(m.group(5)) // art["odts"]
    print(f"\nclutchd (VM): {len(rows)} DAQ samples received of {sent} sent "
          f"({100 * len(rows) / max(1, sent):.2f} %), ticks {ticks[0]}..{ticks[-1]}, time scale {art['time_scale']}")
    assert sent >= DAQ_S * 1000 * 0.9
    assert len(rows) >= 0.999 * sent
    assert np.all(np.diff(ticks) >= 1)                        # one sample per tick, in order
    assert len(set(ticks.tolist())) == len(rows)
    sensors, _, valves, dto = _bus(art)
    assert dto >= int(m.group(5))                              # every DAQ frame is on the bus too
    # The values are the tick's own: x1 and p as float32 of a sensor frame, and the valve states
    # in the order of the command frames clutchd sent.
    f32 = lambda v: float(np.float32(v))  # noqa: E731
    x1s, ps = {f32(x) for x, _ in sensors}, {f32(p) for _, p in sensors}
    assert all(r[col["x1"]] in x1s for r in rows)
    assert all(r[col["p"]] in ps for r in rows)
    x1 = np.array([r[col["x1"]] for r in rows])
    assert x1.max() - x1.min() > 5e-3                          # the clutch moved during the list
    daq_valves = [(r[col["supply"]], r[col["exhaust"]]) for r in rows]
    assert any(s for s, _ in daq_valves) and any(e for _, e in daq_valves)
    text = "".join("%d%d," % v for v in valves)
    assert "".join("%d%d," % v for v in daq_valves) in text    # a contiguous run of the bus's commands


def test_calibration_write_to_clutchd_is_applied_logged_and_refused_when_unsafe(art):
    w = art["write"]
    assert w["after"] == 5 * w["before"] and w["read_back"] == w["after"] == art["after_refusals"]
    # clutchd's journal: one line per accepted write, applied between two ticks of the list.
    lines = re.findall(r"clutchd: xcp: gains\.alpha2 (\S+) -> (\S+) \(applied before tick (\d+)\)",
                       art["clutchd_stderr"])
    assert len(lines) == 1, art["clutchd_stderr"]
    before, after, tick = float(lines[0][0]), float(lines[0][1]), int(lines[0][2])
    assert (before, after) == (w["before"], w["after"])
    ticks = [r[art["headers"].index("tick")] for r in art["rows"]]
    assert w["daq_tick_before"] < tick <= ticks[-1]
    assert art["refused"] == {"negative gain": "ERR_OUT_OF_RANGE", "period": "ERR_WRITE_PROTECTED"}
    m = re.search(r"(\d+) writes accepted, (\d+) refused", art["clutchd_stderr"])
    assert m.groups() == ("1", "2")
    assert art["clutchd_rc"] == 0
