#!/usr/bin/env python3
"""Issue 23's cause, measured: how often a frame of another id reaches pyxcp's CAN transport
during CONNECT, on the bus pyxcp opens itself and on xcp_scenario.xcp_bus, with the XCP
scenario's traffic on the interface (clutch-plant, clutchd --xcp, the in-process python-can TCU
thread). pyxcp's no-op policy stands in for the DAQ policy, so such a frame is counted instead of
crashing the process (with a DAQ policy before its setup, a first byte below 0xFC is a SIGSEGV).

    tools/vm/vmrun -- .venv/bin/python tests/vm/xcp_bus_probe.py --bin-dir build/cpp/cpp/runtime [-n 60]
"""
import argparse
import logging
import os
import sys
import threading
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import socketcan_scenarios as sc  # noqa: E402
import xcp_scenario as xs  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--bin-dir", required=True)
    ap.add_argument("--config", default=os.path.join(HERE, "clutch-vm.toml"))
    ap.add_argument("--iface", default="vcan0")
    ap.add_argument("-n", type=int, default=60, help="CONNECTs per bus kind (default 60)")
    ap.add_argument("--time-scale", type=int, default=32,
                    help="the nodes' time scale (default 32, as the scenario's in the guest)")
    args = ap.parse_args()
    import can
    import numpy as np
    from clutchctl import canbridge, xcp
    from pyxcp.config import create_application_from_config
    from pyxcp.master import Master
    from pyxcp.transport import can as pyxcp_can

    seen = []  # (id, first byte) of the frames of other ids pyxcp's transport read
    read = pyxcp_can.PythonCanWrapper.read

    def counting_read(self):
        f = read(self)
        if f is not None and f.id.raw_id != xcp.DTO_ID:
            seen.append((f.id.raw_id, bytes(f.data)[0]))
        return f

    pyxcp_can.PythonCanWrapper.read = counting_read
    scale = str(args.time_scale)
    plant = sc.start([os.path.join(args.bin_dir, "clutch-plant"), "--can", args.iface, "--quiet",
                      "--time-scale", scale])
    ctrl = sc.start([os.path.join(args.bin_dir, "clutchd"), "--can", args.iface, "--config", args.config, "--xcp",
                     "--quiet", "--time-scale", scale])
    sc.wait_for(args.iface, 0x101, 60.0)
    done = threading.Event()
    ref = np.repeat(np.tile([2e-3, 12e-3, 6e-3, 18e-3], 100), 30)
    tcu_bus = can.Bus(interface="socketcan", channel=args.iface,
                      can_filters=[{"can_id": 0x180, "can_mask": 0x7FF, "extended": False}])
    tcu = threading.Thread(target=canbridge.run, daemon=True,
                           args=([canbridge.Endpoint(canbridge.ReferenceSender(ref, every=1), tcu_bus)], None),
                           kwargs={"stop": done, "period_ns": int(0.01 * args.time_scale * 1e9)})
    tcu.start()
    app = create_application_from_config({"Transport": {"CAN": {
        "interface": "socketcan", "channel": args.iface, "can_id_master": xcp.CRO_ID, "can_id_slave": xcp.DTO_ID}}})
    app.transport.layer = "CAN"
    app.transport.timeout = 5.0
    app.general.diagnostics_on_failure = False
    logging.getLogger("pyxcp").setLevel(logging.WARNING)
    try:
        for kind in ("pyxcp's own bus", "xcp_bus"):
            hit, frames, emptied, t0 = 0, [], 0, time.time()
            for _ in range(args.n):
                del seen[:]
                bus = None
                if kind == "xcp_bus":
                    bus, n = xs.xcp_bus("socketcan", args.iface)
                    emptied += n
                m = Master("can", config=app, transport_layer_interface=bus)
                with m:
                    m.connect()
                    m.disconnect()
                m.transport.listener.join(10.0)
                if bus is not None:
                    bus.shutdown()
                hit += bool(seen)
                frames += seen
            daq = sum(b < 0xFC for _, b in frames)
            res = sum(b >= 0xFE for _, b in frames)
            print(f"{kind}: {args.n} CONNECTs, {hit} with a frame of another id read by pyxcp's transport "
                  f"({len(frames)} frames, ids {sorted({hex(i) for i, _ in frames})}: {daq} with a first byte "
                  f"below 0xFC, DAQ to pyxcp; {res} at 0xFE or above, a response to it); frames of other ids "
                  f"emptied by xcp_bus: {emptied}; {time.time() - t0:.0f} s", flush=True)
    finally:
        done.set()
        tcu.join(30)
        tcu_bus.shutdown()
        sc.stop(ctrl)
        sc.stop(plant)


if __name__ == "__main__":
    main()
