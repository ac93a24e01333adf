#!/usr/bin/env python3
"""pyxcp, the open XCP master, against the real ``clutchd --xcp`` over SocketCAN (docs/XCP.md):
clutch-plant, clutchd with its XCP slave and a python-can TCU on a vcan interface, candump
recording the bus. Produces artifacts only; tests/python/test_xcp_vm.py runs this natively
where vcan0 exists and in the tools/vm/vmrun guest elsewhere, and checks them.

    xcp_scenario.py --bin-dir build/cpp/cpp/runtime --out DIR [--iface vcan0] [--time-scale auto|N]

Writes DIR/clutchd.a2l (``clutchd --a2l`` of the configuration), DIR/xcp.log (candump -L),
DIR/xcp-clutchd.json (clutchd's summary) and DIR/xcp-master.json: what the master read (every
characteristic, SHORT_UPLOADs of the signal block), the DAQ list's samples (tick, x1, p,
supply, exhaust at every tick, pyxcp's own ODT packing), the calibration write of
``gains.alpha2`` (x5) in the middle of the list, two refused writes and their error codes,
and clutchd's stderr (the journal line of the write, the session's counters).

The master works through the slave's own tables (``_core.node.XcpSlave``: the addresses the
A2L is written from; the test checks the A2L gives the same). Timing: the nodes run at
--master-room times the time scale of tests/vm/socketcan_scenarios.py (calibrated in the guest:
N ms of wall clock per 1 ms period; measured: at the calibrated scale alone pyxcp took 14 % of
the samples, 4 DTO frames each then, with the frames it lost spread evenly), so the DAQ list
runs --daq-s [s of node time] at that many times the wall time.
"""
from __future__ import annotations

import argparse
import contextlib
import json
import os
import signal
import struct
import subprocess
import sys
import threading
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import socketcan_scenarios as sc  # noqa: E402  (start, stop, tcu, wait_for, calibrate)

# pyxcp's names of the A2L's data types (docs/XCP.md, "Memory map") and struct's.
STRUCT = {"FLOAT64_IEEE": "d", "FLOAT32_IEEE": "f", "UBYTE": "B", "SBYTE": "b", "UWORD": "H", "SWORD": "h",
          "ULONG": "I", "SLONG": "i", "A_UINT64": "Q", "A_INT64": "q"}
# Three ODTs per sample (7 bytes each after the PID: one 4-byte signal per ODT at most with the
# two 1-byte valve states beside the tick).
DAQ_SIGNALS = (("tick", "U32"), ("x1", "F32"), ("p", "F32"), ("supply", "U8"), ("exhaust", "U8"))


def xcp_bus(interface, channel):
    """The python-can bus the master is given: filtered on the slave's DTO id, and its receive
    queue emptied once that filter is in force. python-can's socketcan bus binds its socket to
    the interface before it sets CAN_RAW_FILTER, and the kernel keeps what arrived in between
    (python-can issues #1708, #1721): on a busy vcan0 a sensor or valve frame now and then.
    pyxcp's own bus would hand such a frame to its transport unfiltered (it trusts the
    kernel's filter: software filter "accept all"), where a first byte below 0xFC makes it DAQ
    data: DaqOnlinePolicy.feed decodes it through a decoder that exists only after the DAQ
    setup, a null pointer before (pyxcp 0.29, recorder/unfolder.hpp): SIGSEGV in the
    listener thread just after the transport came up (issue 23). Returns (bus, the number of
    frames of other ids emptied out)."""
    import can
    from clutchctl import xcp
    bus = can.Bus(interface=interface, channel=channel,
                  can_filters=[{"can_id": xcp.DTO_ID, "can_mask": 0x7FF, "extended": False}])
    # A deep receive queue: with DAQ running, a response lost to a full socket buffer while the
    # listener thread is descheduled is never timed out by pyxcp (every DAQ frame restarts its
    # wait), which is how the scenario hung under load with clutchd's answer on the bus.
    sock = getattr(bus, "socket", None)
    if sock is not None:
        import socket
        try:
            sock.setsockopt(socket.SOL_SOCKET, getattr(socket, "SO_RCVBUFFORCE", 33), 8 << 20)
        except OSError:  # not CAP_NET_ADMIN: as deep as rmem_max allows
            sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 8 << 20)
    foreign = 0
    while (msg := bus.recv(0)) is not None:
        foreign += msg.arbitration_id != xcp.DTO_ID
    return bus, foreign


@contextlib.contextmanager
def pyxcp_master(interface, channel, timeout_s, signals=DAQ_SIGNALS):
    """pyxcp's Master (its CAN transport) on the bus of :func:`xcp_bus` (``interface``,
    ``channel``), its transport open, with a DAQ policy that keeps the decoded samples of one list of
    ``signals`` ((name, pyxcp type)) on the 1 ms event: ``with pyxcp_master(...) as (master,
    policy, foreign)``, foreign the frames of other ids the bus had queued. Given a bus, pyxcp
    also filters in software what it reads. On the way out pyxcp's listener thread has ended
    before the bus is shut down (pyxcp's Can.close does not wait for it). Also
    tests/python/test_xcp.py's, on the virtual bus."""
    import logging
    from clutchctl import xcp
    from pyxcp.config import create_application_from_config
    from pyxcp.daq_stim import DaqList, DaqOnlinePolicy
    from pyxcp.master import Master

    class Samples(DaqOnlinePolicy):
        def __init__(self, daq_lists):
            # A logger of its own: without one pyxcp builds its global application from sys.argv.
            super().__init__(daq_lists, logger=logging.getLogger("xcp_scenario.daq"))
            self.pid_off = False
            self.rows = []

        def initialize(self):
            pass

        def finalize(self):
            pass

        def on_daq_list(self, daq_list, timestamp0, timestamp1, payload):
            self.rows.append(tuple(payload))

    app = create_application_from_config({"Transport": {"CAN": {
        "interface": interface, "channel": channel, "can_id_master": xcp.CRO_ID, "can_id_slave": xcp.DTO_ID}}})
    app.transport.layer = "CAN"
    app.transport.timeout = timeout_s
    # pyxcp appends a table of its recent PDUs to every refused command: thousands of lines at
    # DAQ rates, seconds of the guest's CPU.
    app.general.diagnostics_on_failure = False
    sig = {s["name"]: s for s in xcp.node.XcpSlave.signals}
    daq = DaqList(name="loop", event_num=0, stim=False, enable_timestamps=False, priority=0, prescaler=1,
                  measurements=[(n, sig[n]["address"], 0, t) for n, t in signals])
    policy = Samples([daq])
    bus, foreign = xcp_bus(interface, channel)
    master = None
    try:
        master = Master("can", config=app, policy=policy, transport_layer_interface=bus)
        with master:
            yield master, policy, foreign
    finally:
        listener = getattr(getattr(master, "transport", None), "listener", None)
        if listener is not None and listener.is_alive():
            listener.join(30.0)
        bus.shutdown()


def read_param(master, p):
    """A parameter of the slave's table (``XcpSlave.params``) by SET_MTA and UPLOAD."""
    master.setMta(p["address"])
    raw = bytes(master.upload(p["size"]))[: p["size"]]
    return struct.unpack("<" + STRUCT[p["type"]], raw)[0]


def write_double(master, address, value):
    """SET_MTA, then DOWNLOAD in pieces of at most MAX_CTO - 2 = 6 bytes."""
    b = struct.pack("<d", value)
    master.setMta(address)
    master.download(b[:6])
    master.download(b[6:])


def _refused(fn):
    """The XCP error code of a refused request (pyxcp's error matrix ends such a request with
    its own SystemExit exception), or None when it was accepted."""
    from pyxcp.master.errorhandler import SystemExit as XcpRefused
    try:
        fn()
    except XcpRefused as e:
        return str(e.error_code)
    return None


def session(master, policy, args, params):
    """Connect, read every characteristic, poll, run the DAQ list with the write in its middle,
    the refused writes; returns what the test checks."""
    from clutchctl import xcp
    sig = {s["name"]: s for s in xcp.node.XcpSlave.signals}
    res = master.connect()
    out = {"max_cto": res.maxCto, "max_dto": res.maxDto}
    out["status"] = str(master.getStatus())
    master.getCommModeInfo()
    out["characteristics"] = {p["name"]: read_param(master, p) for p in params.values()}
    out["short_upload"] = [{n: struct.unpack("<" + STRUCT[sig[n]["type"]], bytes(
        master.shortUpload(sig[n]["size"], sig[n]["address"]))[: sig[n]["size"]])[0] for n in ("tick", "x1", "p")}
        for _ in range(3)]

    col = {}

    def last_tick():
        return policy.rows[-1][col["tick"]] if policy.rows else None

    def wait_ticks(n):
        """Until the DAQ'd tick has advanced by n (bounded by the wall clock)."""
        end = time.time() + 3.0 * n * 1e-3 * args.time_scale + 30.0
        while last_tick() is None and time.time() < end:
            time.sleep(0.02)
        start = last_tick()
        while last_tick() is not None and last_tick() < start + n and time.time() < end:
            time.sleep(0.02)

    half = int(args.daq_s * 500)
    policy.setup()
    col.update((h[0], i) for i, h in enumerate(policy.daq_lists[0].headers))  # pyxcp's order
    policy.start()
    wait_ticks(half)
    alpha2 = params["gains.alpha2"]
    before = read_param(master, alpha2)
    t_write = last_tick()
    write_double(master, alpha2["address"], 5 * before)
    wait_ticks(half)
    policy.stop()
    out["odts"] = len(policy.daq_lists[0].measurements_opt)  # as pyxcp packed the list
    out["headers"] = [h[0] for h in policy.daq_lists[0].headers]
    out["write"] = {"name": "gains.alpha2", "before": before, "after": 5 * before, "daq_tick_before": t_write,
                    "read_back": read_param(master, alpha2)}
    out["refused"] = {"negative gain": _refused(lambda: write_double(master, alpha2["address"], -1.0)),
                      "period": _refused(lambda: write_double(master, params["period"]["address"], 2e-3))}
    out["after_refusals"] = read_param(master, alpha2)
    master.disconnect()
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--bin-dir", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--iface", default="vcan0")
    ap.add_argument("--config", default=sc.CONFIG)
    ap.add_argument("--time-scale", default="1", help="N ms of wall clock per 1 ms period, or 'auto'")
    ap.add_argument("--daq-s", type=float, default=2.0, help="the DAQ list's run [s of node time] (default 2)")
    ap.add_argument("--master-room", type=int, default=2,
                    help="with --time-scale auto: the nodes run at this many times the calibrated scale (default "
                         "2): pyxcp decodes each DTO frame in Python, in the guest about 150 frames/s")
    ap.add_argument("--plant-priority", type=int, default=0)  # what sc.calibrate reads
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)
    # Every import before a daemon starts: in the guest they take seconds.
    import can  # noqa: F401
    import numpy as np
    import pyxcp.master  # noqa: F401
    import pyxcp.daq_stim  # noqa: F401
    from clutchctl import _core, canbridge, xcp
    args.time_scale = sc.calibrate(args) * args.master_room if args.time_scale == "auto" else int(args.time_scale)
    print(f"time scale {args.time_scale}", flush=True)
    t_start = time.time()
    clutchd = os.path.join(args.bin_dir, "clutchd")
    a2l = os.path.join(args.out, "clutchd.a2l")
    r = subprocess.run([clutchd, "--a2l", a2l, "--config", args.config], capture_output=True, text=True, timeout=120)
    if r.returncode != 0:
        raise SystemExit(f"clutchd --a2l failed ({r.returncode}): {r.stderr}")
    cfg = canbridge.controller_config(config_file=args.config)
    params = {p["name"]: p for p in _core.node.XcpSlave(_core.node.ControllerNode(cfg)).params}

    log = os.path.join(args.out, "xcp.log")
    dump = sc.start(["candump", "-L", args.iface], log)
    time.sleep(0.3)
    plant = sc.start([os.path.join(args.bin_dir, "clutch-plant"), "--can", args.iface, "--quiet",
                      "--time-scale", str(args.time_scale), "--stats-json", os.path.join(args.out, "xcp-plant.json")])
    ctrl = sc.start([clutchd, "--can", args.iface, "--config", args.config, "--xcp", "--quiet",
                     "--time-scale", str(args.time_scale), "--stats-json", os.path.join(args.out, "xcp-clutchd.json")])
    sc.wait_for_log(log, 60.0)
    sc.wait_for(args.iface, 0x101, 60.0)
    # The TCU: steps every 0.3 s (2, 12, 6, 18 mm), for the whole session, so that the write
    # meets steps to act on; it runs in a thread beside the master.
    ref = np.repeat(np.tile([2e-3, 12e-3, 6e-3, 18e-3], 100), 30)
    done = threading.Event()
    sender = canbridge.ReferenceSender(ref, every=1)
    tcu_bus = can.Bus(interface="socketcan", channel=args.iface,
                      can_filters=[{"can_id": 0x180, "can_mask": 0x7FF, "extended": False}])
    tcu = threading.Thread(target=canbridge.run, daemon=True,
                           args=([canbridge.Endpoint(sender, tcu_bus)], None),
                           kwargs={"stop": done, "period_ns": int(0.01 * args.time_scale * 1e9)})
    tcu.start()
    try:
        timeout_s = max(2.0, 0.05 * args.time_scale)
        with pyxcp_master("socketcan", args.iface, timeout_s=timeout_s) as (m, policy, foreign):
            out = session(m, policy, args, params)
    finally:
        done.set()
        tcu.join(30)
        tcu_bus.shutdown()
    ctrl_rc, ctrl_err = sc.stop(ctrl)
    plant_rc, _ = sc.stop(plant)
    time.sleep(0.2)
    sc.stop(dump, signal.SIGINT)
    out.update(time_scale=args.time_scale, daq_s=args.daq_s, clutchd_rc=ctrl_rc, clutchd_stderr=ctrl_err,
               plant_rc=plant_rc, foreign_frames_emptied=foreign,
               addresses={n: p["address"] for n, p in params.items()},
               signal_addresses={s["name"]: s["address"] for s in xcp.node.XcpSlave.signals},
               daq_signals=[n for n, _ in DAQ_SIGNALS], rows=[list(r) for r in policy.rows])
    with open(os.path.join(args.out, "xcp-master.json"), "w") as f:
        json.dump(out, f)
    print(f"xcp: {len(policy.rows)} DAQ samples, {len(out['characteristics'])} characteristics read, "
          f"refused {out['refused']}, clutchd rc {ctrl_rc}, {foreign} frames of other ids emptied from the master's "
          f"bus, in {time.time() - t_start:.1f} s", flush=True)


if __name__ == "__main__":
    main()
