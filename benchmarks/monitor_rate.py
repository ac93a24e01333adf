#!/usr/bin/env python3
"""What ``clutchctl monitor`` sustains (docs/MONITOR.md, "How it keeps up"): the loop's frames
(sensor and valve command every 1 ms, reference and status every 10 ms: 2.2 kHz) sent on a
python-can virtual bus at RATE times that pace for S seconds by a sender thread, the monitor
reading that bus and serving, one websocket client taking every push. Reports the frames the
monitor decoded against those sent, and the CPU time of the monitor's own threads (the bus
reader and the server's event loop, ``time.thread_time``) per second of wall clock; then the
decoding alone (``BusState.feed``) in frames per CPU second.

    .venv/bin/python benchmarks/monitor_rate.py [--seconds 10] [--rate 1 4 10]
"""
from __future__ import annotations

import argparse
import asyncio
import threading
import time

import can

from clutchctl import _core, monitor

C = _core.can


def loop_frames(seconds: float):
    """Per 1 ms tick, the (id, data) of the loop's frames in bus order, for `seconds`."""
    out, ref, st = [], C.ReferenceFrame(), C.StatusFrame()
    ref.x1_ref_m, ref.enable = 6e-3, True
    for k in range(int(seconds * 1000)):
        s = C.SensorFrame()
        s.x1_m, s.p_pa, s.counter = 5e-3 + 1e-6 * (k % 100), 3e5, k % 15
        v = C.ValveCmdFrame()
        v.supply, v.counter = k % 7 == 0, k % 15
        tick = [(0x100, C.encode(s)), (0x101, C.encode(v))]
        if k % 10 == 0:
            ref.counter = st.counter = (k // 10) % 15
            tick += [(0x110, C.encode(ref)), (0x180, C.encode(st))]
        out.append(tick)
    return out


class TimedSource(monitor.BusSource):
    def run(self):
        super().run()
        self.cpu = time.thread_time()


def run(rate: float, seconds: float) -> dict:
    ticks = loop_frames(seconds)
    ch = f"monitor-bench-{rate}"
    state, rec = monitor.BusState(), monitor.Recorder()
    src = TimedSource(state, rec, lambda: can.Bus(interface="virtual", channel=ch), "bench")
    mon = monitor.Monitor(state, rec, src)
    result = {}

    async def main():
        import aiohttp
        await mon.start("127.0.0.1", 0)
        cpu0 = time.thread_time()
        pushes = [0]

        async def client():
            async with aiohttp.ClientSession() as s, s.ws_connect(mon.url + "ws") as ws:
                async for m in ws:
                    pushes[0] += 1

        task = asyncio.ensure_future(client())
        await asyncio.sleep(0.5)
        sender_bus = can.Bus(interface="virtual", channel=ch)
        period = 1e-3 / rate  # one tick of frames per period

        def send():
            t0 = time.monotonic()
            for k, tick in enumerate(ticks, 1):
                for cid, data in tick:
                    sender_bus.send(can.Message(timestamp=time.time(), arbitration_id=cid, data=data,
                                                is_extended_id=False))
                delay = t0 + k * period - time.monotonic()
                if delay > 0:
                    time.sleep(delay)

        t_start = time.monotonic()
        th = threading.Thread(target=send)
        th.start()
        while th.is_alive():
            await asyncio.sleep(0.05)
        send_s = time.monotonic() - t_start
        await asyncio.sleep(1.0)  # the reader catches up
        wall = time.monotonic() - t_start
        loop_cpu = time.thread_time() - cpu0
        task.cancel()
        await mon.close()
        sender_bus.shutdown()
        result.update(sent=sum(len(t) for t in ticks), decoded=state.frames, wall_s=wall, send_s=send_s,
                      pushes=pushes[0],
                      cpu_server_s=loop_cpu, cpu_reader_s=getattr(src, "cpu", float("nan")))

    asyncio.run(main())
    return result


def decode_only(seconds: float = 10.0) -> float:
    msgs = [can.Message(timestamp=1e-3 * i, arbitration_id=c, data=d, is_extended_id=False)
            for i, (c, d) in enumerate(f for tick in loop_frames(seconds) for f in tick)]
    s = monitor.BusState()
    t0 = time.process_time()
    for m in msgs:
        s.feed(m)
    return len(msgs) / (time.process_time() - t0)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seconds", type=float, default=10.0)
    ap.add_argument("--rate", type=float, nargs="+", default=[1.0, 4.0, 10.0])
    args = ap.parse_args()
    for rate in args.rate:
        r = run(rate, args.seconds)
        cpu = r["cpu_reader_s"] + r["cpu_server_s"]
        print(f"x{rate:g}: {r['sent'] / r['send_s']:.0f} frames/s sent for {r['send_s']:.1f} s, decoded "
              f"{r['decoded']} of {r['sent']} ({100 * r['decoded'] / r['sent']:.2f} %); the monitor's threads: "
              f"{1e6 * cpu / r['decoded']:.1f} us CPU per frame (reader {r['cpu_reader_s']:.2f} s, server "
              f"{r['cpu_server_s']:.2f} s), {100 * cpu / r['send_s']:.1f} % of one core while sending; "
              f"{r['pushes']} pushes")
    print(f"decoding alone (BusState.feed): {decode_only():.0f} frames per CPU second")


if __name__ == "__main__":
    main()
