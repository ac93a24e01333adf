"""``clutchctl monitor``: the bench live in a browser (docs/MONITOR.md).

A python-can bus (or a recorded log, or a simulated loop) is read in a thread of its own, every
frame decoded with the project's codec (``_core.can``: E2E checked, counters tracked per
stream) into :class:`BusState`; a small aiohttp server on 127.0.0.1 serves one page that plots
position against target, pressure and the valve commands with uPlot (the script shipped in the
``uplot-python`` wheel, nothing fetched at run time) and pushes new samples over a websocket
every 50 ms. The page shows the status frame (controller, law, enabled, fault bits by name),
the E2E and SecOC counters, IV's load estimate, the frame rate and the bus load; it has a 10 s
/ 60 s window, pause, a marker, recording to BLF or MF4 (python-can's writers) and a PNG
export.

The bus reader never waits on the server: it only takes a lock to append a decoded row; the
recorder writes from a queue in a thread of its own. A bus that fails is reopened every second
(the page shows the disconnect), a frame that fails E2E is counted by stream and reason.
"""
from __future__ import annotations

import abc
import argparse
import collections
import datetime
import json
import logging
import math
import os
import queue
import threading
import time
from typing import Any, Callable, Deque, Dict, List, Optional, Tuple

from . import _core
from ._extras import require

log = logging.getLogger(__name__)
can_codec = _core.can
OK = can_codec.DecodeStatus.OK

SENSOR, VALVE, SENSOR_AUTH, VALVE_AUTH, REFERENCE, REFERENCE_AUTH, STATUS, LOAD, SUPERVISOR = (
    0x100, 0x101, 0x102, 0x103, 0x110, 0x111, 0x180, 0x181, 0x182)
STREAMS = {SENSOR: "sensor", VALVE: "valve", REFERENCE: "reference", STATUS: "status", LOAD: "load",
           SUPERVISOR: "supervisor"}
AUTH = {SENSOR_AUTH: "sensor", VALVE_AUTH: "valve", REFERENCE_AUTH: "reference"}
DECODE = {SENSOR: can_codec.decode_sensor, VALVE: can_codec.decode_valve_cmd, REFERENCE: can_codec.decode_reference,
          STATUS: can_codec.decode_status, LOAD: can_codec.decode_load_estimate,
          SUPERVISOR: can_codec.decode_supervisor}
FAULTS: Dict[str, int] = dict(can_codec.fault_bits())  # STS_FaultCode bit numbers by name
# STS_ControllerType's codes by the paper's names (I, II, III, IV, PID, SMC).
CONTROLLERS: Dict[int, str] = {int(t): paper for paper, _, t in _core.controller_type_names()}
PUSH_S = 0.05  # the page gets new samples every 50 ms
FAULT_SHOWN_S = 1.0  # a fault bit is shown active for 1 s (bus time) after the last status frame with it
RECORD_SUFFIXES = (".blf", ".mf4")


def frame_bits(dlc: int, extended: bool) -> int:
    """Bits of a classic CAN frame on the wire without stuffing, with the interframe space (as
    can/busload.py counts them)."""
    return (67 if extended else 47) + 8 * dlc


def _finite(v: Any) -> Any:
    """v with every NaN or infinite float as None (JSON has no NaN)."""
    if isinstance(v, float):
        return v if math.isfinite(v) else None
    if isinstance(v, dict):
        return {k: _finite(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_finite(x) for x in v]
    return v


def _name(code: Any) -> str:
    return str(code).rsplit(".", 1)[-1]


class BusState:
    """What the page shows, fed frame by frame (:meth:`feed`, from the reader thread) and read
    by the server (:meth:`since`, :meth:`snapshot`): the sensor rows (t, x1 [mm], target [mm],
    p [bar]) and the valve rows (t, supply, exhaust) of the last ``keep_s``, with sequence
    numbers so that every client gets each row once; the latest status, load estimate and
    supervisor frames; counts of every frame, of the bad ones by stream and reason."""

    def __init__(self, keep_s: float = 60.0, bitrate: int = 1_000_000) -> None:
        self.keep_s, self.bitrate = keep_s, bitrate
        self.lock = threading.Lock()
        self.t0: Optional[float] = None
        self.rows: Deque[Tuple[int, float, float, float, float]] = collections.deque()
        self.valves: Deque[Tuple[int, float, int, int]] = collections.deque()
        self.seq = 0
        self.ref_mm = math.nan
        self.frames = 0
        self.bad: Dict[str, Dict[str, int]] = {}
        self.counters: Dict[str, Any] = {}
        self.auth: Dict[str, int] = {v: 0 for v in AUTH.values()}
        self.other = self.error_frames = 0
        self.status: Dict[str, Any] = {}
        self.load: Dict[str, Any] = {}
        self.supervisor: Dict[str, Any] = {}
        self.faults_seen: Dict[str, float] = {}  # fault name -> time [s] of the last status with it
        self.fault_fed_wall: Dict[str, float] = {}  # fault name -> wall clock when it last became active
        self.recent: Deque[Tuple[float, int]] = collections.deque()  # (wall time, bits) of the last 1 s
        self.source = ""
        self.connected = False
        self.disconnects = 0
        self.last_error = ""
        self.ended = False
        # Called (from the reader's thread, outside the lock) when a fault bit becomes active:
        # the server pushes at once instead of at its next 50 ms.
        self.on_fault: Optional[Callable[[], None]] = None
        self.epoch = 0  # +1 at every clear()

    # -- the reader's side ----------------------------------------------------------------
    def feed(self, msg: Any) -> None:
        now = time.monotonic()
        with self.lock:
            new_fault = self._feed(msg, now)
        if new_fault and self.on_fault is not None:
            self.on_fault()

    def _bad(self, stream: str, reason: str) -> None:
        d = self.bad.setdefault(stream, {})
        d[reason] = d.get(reason, 0) + 1

    def _feed(self, msg: Any, now: float) -> bool:
        """Takes one frame; True when it made a fault bit active."""
        self.frames += 1
        self.recent.append((now, frame_bits(msg.dlc, msg.is_extended_id)))
        while self.recent and self.recent[0][0] < now - 1.0:
            self.recent.popleft()
        if msg.is_error_frame:
            self.error_frames += 1
            return False
        cid = msg.arbitration_id
        if self.t0 is None:
            self.t0 = msg.timestamp
        t = msg.timestamp - self.t0
        if msg.is_extended_id or (cid not in DECODE and cid not in AUTH):
            self.other += 1
            return False
        if cid in AUTH:
            self.auth[AUTH[cid]] += 1
            return False
        stream = STREAMS[cid]
        data = bytes(msg.data)
        if len(data) < 8:
            self._bad(stream, "BAD_DLC")
            return False
        status, f = DECODE[cid](data)
        if status != OK:
            self._bad(stream, _name(status))
            return False
        tracker = self.counters.get(stream)
        if tracker is None:
            tracker = self.counters[stream] = can_codec.CounterTracker()
        cs = tracker.update(f.counter)
        if _name(cs) in ("REPEATED", "WRONG_SEQUENCE", "INVALID"):
            self._bad(stream, "COUNTER_" + _name(cs))
        if cid == SENSOR:
            self.seq += 1
            self.rows.append((self.seq, t, f.x1_m * 1e3, self.ref_mm, f.p_pa * 1e-5))
            while self.rows and self.rows[0][1] < t - self.keep_s:
                self.rows.popleft()
        elif cid == VALVE:
            self.seq += 1
            self.valves.append((self.seq, t, int(f.supply), int(f.exhaust)))
            while self.valves and self.valves[0][1] < t - self.keep_s:
                self.valves.popleft()
        elif cid == REFERENCE:
            self.ref_mm = f.x1_ref_m * 1e3 if f.enable else math.nan
        elif cid == STATUS:
            names = [k for k, b in FAULTS.items() if f.faults & (1 << b)]
            new = False
            for n in names:
                if self.faults_seen.get(n, -math.inf) < t - FAULT_SHOWN_S:  # newly active
                    self.fault_fed_wall[n] = time.time()
                    new = True
                self.faults_seen[n] = t
            self.status = {"t": t, "enabled": bool(f.enabled), "law": _name(f.law),
                           "controller": CONTROLLERS.get(int(f.controller_type), "unknown"), "off_reason": _name(f.off_reason),
                           "timing_limited": bool(f.timing_limited), "faults": names,
                           "overruns": f.overruns, "max_lateness_us": f.max_lateness_s * 1e6,
                           "sensor_rx_errors": f.sensor_rx_errors, "reference_rx_errors": f.reference_rx_errors}
            return new
        elif cid == LOAD:
            self.load = {"t": t, "Kl_N": f.Kl_n, "Ml_N_per_m": f.Ml_n_per_m, "Ll_per_m": f.Ll_per_m,
                         "Fc_N": f.Fc_n, "mode": _name(f.mode)}
        elif cid == SUPERVISOR:
            self.supervisor = {k: getattr(f, k) for k in (
                "sensor_e2e_state", "reference_e2e_state", "sensor_ok", "sensor_errors", "reference_ok",
                "reference_errors", "sensor_lost", "overrun_ticks", "escalation")}
        return False

    def clear(self) -> None:
        """Drops the rows and the counters' history (a log played from elsewhere): the pages
        start over (``epoch``)."""
        with self.lock:
            self.rows.clear()
            self.valves.clear()
            self.counters.clear()
            self.faults_seen.clear()
            self.ref_mm = math.nan
            self.epoch += 1

    def disconnected(self, why: str) -> None:
        with self.lock:
            if self.connected:
                self.disconnects += 1
            self.connected, self.last_error = False, why

    # -- the server's side ----------------------------------------------------------------
    def since(self, seq: int) -> Tuple[int, List[list], List[list]]:
        """The rows and valve rows after sequence number ``seq``, and the newest number."""
        with self.lock:
            rows = [[t, x1, None if math.isnan(ref) else ref, p] for n, t, x1, ref, p in self.rows if n > seq] \
                if self.rows and self.rows[-1][0] > seq else []
            valves = [list(v[1:]) for v in self.valves if v[0] > seq] \
                if self.valves and self.valves[-1][0] > seq else []
            return self.seq, rows, valves

    def snapshot(self) -> Dict[str, Any]:
        """The counters and the newest frames' contents (JSON-ready: NaN as None)."""
        with self.lock:
            return _finite(self._snapshot())

    def _snapshot(self) -> Dict[str, Any]:
        now = time.monotonic()
        recent = [(w, b) for w, b in self.recent if w >= now - 1.0]
        t_last = self.rows[-1][1] if self.rows else 0.0
        return {"source": self.source, "connected": self.connected, "disconnects": self.disconnects,
                "last_error": self.last_error, "ended": self.ended, "frames": self.frames,
                "fps": len(recent), "bus_load": sum(b for _, b in recent) / self.bitrate,
                "bitrate": self.bitrate, "bad": self.bad, "bad_total": sum(sum(d.values()) for d in self.bad.values()),
                "other": self.other, "error_frames": self.error_frames, "secoc": dict(self.auth),
                "status": self.status, "load": self.load, "supervisor": self.supervisor,
                "faults_recent": sorted(n for n, t in self.faults_seen.items() if t >= t_last - FAULT_SHOWN_S),
                "faults_ever": sorted(self.faults_seen),
                "counters_lost": {k: v.lost for k, v in self.counters.items()}}


class Recorder:
    """Every frame the reader passes to :meth:`put` into a log, written by python-can's writer
    (``can.Logger``: .blf, .mf4) in a thread of its own, so that the reader never waits on the
    disk."""

    def __init__(self) -> None:
        self.q: "queue.SimpleQueue[Any]" = queue.SimpleQueue()
        self.path: Optional[str] = None
        self.count = 0
        self.thread: Optional[threading.Thread] = None
        self.writer: Any = None

    @property
    def active(self) -> bool:
        return self.thread is not None

    def put(self, msg: Any) -> None:
        if self.thread is not None:
            self.q.put(msg)

    def start(self, path: str) -> None:
        if self.active:
            raise ValueError(f"already recording to {self.path}")
        self.q = queue.SimpleQueue()  # nothing of an earlier recording
        if not path.lower().endswith(RECORD_SUFFIXES):
            raise ValueError(f"{path}: record to {' or '.join(RECORD_SUFFIXES)}")
        if path.lower().endswith(".mf4"):
            require("asammdf", "recording MF4")
        can = require("can", "clutchctl monitor")
        self.writer = can.Logger(path)
        self.path, self.count = path, 0
        self.thread = threading.Thread(target=self._run, name="monitor-recorder", daemon=True)
        self.thread.start()

    def _run(self) -> None:
        while True:
            msg = self.q.get()
            if msg is None:
                break
            self.writer.on_message_received(msg)
            self.count += 1

    def stop(self) -> Tuple[Optional[str], int]:
        if self.thread is None:
            return None, 0
        self.q.put(None)
        self.thread.join()
        self.writer.stop()
        self.thread = None
        return self.path, self.count


# ---------------------------------------------------------------------------------------------
# Sources: each feeds the state from a thread of its own.

class Source(abc.ABC):
    def __init__(self, state: BusState, recorder: Recorder) -> None:
        self.state, self.recorder = state, recorder
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self._guarded, name=f"monitor-{type(self).__name__}", daemon=True)

    def start(self) -> "Source":
        self.thread.start()
        return self

    def close(self) -> None:
        self.stop.set()
        self.thread.join(5)

    def _guarded(self) -> None:
        try:
            self.run()
        except Exception as e:  # the page shows it; the server goes on
            log.exception("monitor source failed")
            self.state.disconnected(f"{type(e).__name__}: {e}")

    @abc.abstractmethod
    def run(self) -> None:
        """Feeds the state until ``self.stop`` is set (each source its own way)."""

    def _take(self, msg: Any) -> None:
        self.state.feed(msg)
        self.recorder.put(msg)


class BusSource(Source):
    """A python-can bus, opened by ``open_bus()`` and reopened every second after a failure."""

    def __init__(self, state: BusState, recorder: Recorder, open_bus: Callable[[], Any], where: str) -> None:
        super().__init__(state, recorder)
        self.open_bus, state.source = open_bus, where

    def run(self) -> None:
        can = require("can", "clutchctl monitor")
        while not self.stop.is_set():
            try:
                bus = self.open_bus()
            except (can.CanError, OSError, ValueError) as e:
                self.state.disconnected(str(e))
                self.stop.wait(1.0)
                continue
            with self.state.lock:
                self.state.connected = True
            try:
                while not self.stop.is_set():
                    msg = bus.recv(timeout=0.1)
                    if msg is not None:
                        self._take(msg)
            except (can.CanError, OSError, ValueError) as e:
                log.warning("monitor: the bus failed: %s", e)
                self.state.disconnected(str(e))
                self.stop.wait(1.0)
            finally:
                bus.shutdown()


class LogSource(Source):
    """A recorded log (any python-can format, or candump -L) played at ``speed`` times its own
    pace, from any point of it: :meth:`seek` (the page's slider) and :meth:`set_speed`."""

    def __init__(self, state: BusState, recorder: Recorder, path: str, speed: float = 1.0) -> None:
        super().__init__(state, recorder)
        from . import replay
        self.msgs = replay.read_log(path)
        if not self.msgs:
            raise ValueError(f"{path}: no frames in the log")
        self.times = [m.timestamp - self.msgs[0].timestamp for m in self.msgs]
        self.speed, state.source = speed, f"log {os.path.basename(path)}"
        state.t0 = self.msgs[0].timestamp  # times on the page: the log's own, from its start
        self.position = 0.0
        self._seek: Optional[float] = None
        self._changed = threading.Event()

    def seek(self, t_s: float) -> None:
        """Play on from t_s [s after the log's first frame]; what the page holds is dropped."""
        self._seek = min(max(0.0, float(t_s)), self.times[-1])
        self._changed.set()

    def set_speed(self, speed: float) -> None:
        if not speed > 0:
            raise ValueError(f"speed must be above 0, got {speed!r}")
        self.speed = float(speed)
        self._changed.set()

    def info(self) -> Dict[str, Any]:
        return {"duration": self.times[-1], "position": self.position, "speed": self.speed}

    def run(self) -> None:
        import bisect
        with self.state.lock:
            self.state.connected = True
        i, t_from, wall0 = 0, 0.0, time.monotonic()
        while not self.stop.is_set():
            if self._changed.is_set():  # a seek or a new speed: re-anchor the pace here
                self._changed.clear()
                if self._seek is not None:
                    t_from, self._seek = self._seek, None
                    i = bisect.bisect_left(self.times, t_from)
                    self.state.clear()
                else:
                    t_from = self.times[i] if i < len(self.times) else self.times[-1]
                wall0 = time.monotonic()
            if i >= len(self.msgs):
                with self.state.lock:
                    self.state.ended = True
                self._changed.wait(0.2)
                continue
            due = wall0 + (self.times[i] - t_from) / self.speed
            if self._changed.wait(max(0.0, due - time.monotonic())):
                continue
            self.state.ended = False
            self._take(self.msgs[i])
            self.position = self.times[i]
            i += 1


class SimSource(Source):
    """The controller node, the plant twin and a TCU playing ``reference`` (positions [m] at
    1 ms, repeated) on a python-can virtual bus in lock step, paced to about real time, and a
    reader of that bus: the whole path of a bench, without one."""

    def __init__(self, state: BusState, recorder: Recorder, reference: Any, valveset: int = 1,
                 controller: str = "III", channel: Optional[str] = None) -> None:
        super().__init__(state, recorder)
        self.channel = channel or f"clutchctl-monitor-{os.getpid()}-{id(self)}"
        from . import canbridge
        self.reference, self.valveset, self.controller = reference, valveset, controller
        # Built here, so that a bad controller is the command's error, not the thread's.
        self.config = canbridge.controller_config(valveset, controller)
        state.source = f"simulated: controller {controller}, valveset {valveset}"
        self.reader = BusSource(state, recorder, self._bus, state.source)

    def _bus(self) -> Any:
        return require("can", "clutchctl monitor").Bus(interface="virtual", channel=self.channel)

    def start(self) -> "Source":
        self.reader.start()
        return super().start()

    def close(self) -> None:
        super().close()
        self.reader.close()

    def run(self) -> None:
        from . import canbridge as cb

        class Looping(cb.ReferenceSender):
            """The sequence over and over, its counter running on (a restarted sender would
            show as a counter fault); the status frames are not kept."""
            done = False

            def tick(self, now_ns: int, periods: int = 1) -> list:
                if self.k >= self.ref.size:
                    self.k, self.block = 0, -1
                self.status.clear()
                return super().tick(now_ns, periods)

        buses = [self._bus() for _ in range(3)]
        try:
            eps = [cb.Endpoint(Looping(self.reference), buses[0]),
                   cb.Endpoint(cb.PlantBridge(valveset=self.valveset), buses[1]),
                   cb.Endpoint(cb.ControllerBridge(self.config), buses[2])]
            # In lock step (the loop of clutchctl.simulate, every frame used in its period, stamped
            # with the simulated time), paced to the wall clock: periods that fall behind are
            # caught up in bursts of at most 50; when the machine cannot keep up at all,
            # simulated time runs slower than the wall clock instead of the loop missing ticks.
            k, t0 = 0, time.monotonic_ns()
            while not self.stop.is_set():
                due = (time.monotonic_ns() - t0) // cb.PERIOD_NS
                if due <= k:
                    self.stop.wait(((k + 1) * cb.PERIOD_NS - (time.monotonic_ns() - t0)) * 1e-9)
                    continue
                if due - k > 50:
                    t0 += (due - k - 50) * cb.PERIOD_NS
                    due = k + 50
                for _ in range(due - k):
                    cb.step_lockstep(eps, k * cb.PERIOD_NS)
                    k += 1
        finally:
            for b in buses:
                b.shutdown()


# ---------------------------------------------------------------------------------------------
# The server

STATIC = os.path.join(os.path.dirname(os.path.abspath(__file__)), "monitor_page")


def _uplot_files() -> Dict[str, str]:
    """uPlot's script and style sheet, as the uplot-python wheel ships them."""
    uplot = require("uplot", "clutchctl monitor")
    d = os.path.join(os.path.dirname(uplot.__file__), "static")
    return {"uPlot.iife.js": os.path.join(d, "uPlot.iife.js"), "uPlot.min.css": os.path.join(d, "uPlot.min.css")}


class Monitor:
    """The server of one source: ``await start(host, port)`` then ``url``; ``await close()``."""

    def __init__(self, state: BusState, recorder: Recorder, source: Source, record_dir: str = ".") -> None:
        self.state, self.recorder, self.source, self.record_dir = state, recorder, source, record_dir
        self.web = require("aiohttp.web", "clutchctl monitor")
        self.files = {"index.html": os.path.join(STATIC, "index.html"),
                      "monitor.js": os.path.join(STATIC, "monitor.js"), **_uplot_files()}
        self.runner: Any = None
        self.url = ""
        self.clients = 0
        self.wakes: set = set()  # one asyncio.Event per page: push now

    async def start(self, host: str = "127.0.0.1", port: int = 8050) -> str:
        web = self.web
        app = web.Application()
        app.router.add_get("/", self._index)
        app.router.add_get("/static/{name}", self._static)
        app.router.add_get("/ws", self._ws)
        self.runner = web.AppRunner(app, access_log=None)
        await self.runner.setup()
        site = web.TCPSite(self.runner, host, port)
        await site.start()
        self.url = f"http://{host}:{self.runner.addresses[0][1]}/"  # the port the OS chose for port 0
        import asyncio
        loop = asyncio.get_running_loop()
        self.state.on_fault = lambda: loop.call_soon_threadsafe(self._wake_all)
        self.source.start()
        return self.url

    async def close(self) -> None:
        self.state.on_fault = None
        self.source.close()
        path, n = self.recorder.stop()
        if path:
            print(f"recorded {n} frames to {path}")
        if self.runner is not None:
            await self.runner.cleanup()

    def _snapshot(self) -> Dict[str, Any]:
        snap = self.state.snapshot()
        snap["recording"] = self.recorder.path if self.recorder.active else None
        snap["log"] = self.source.info() if isinstance(self.source, LogSource) else None
        return snap

    def _wake_all(self) -> None:
        for ev in self.wakes:
            ev.set()

    async def _index(self, request: Any) -> Any:
        return self.web.FileResponse(self.files["index.html"])

    async def _static(self, request: Any) -> Any:
        path = self.files.get(request.match_info["name"])
        if path is None:
            raise self.web.HTTPNotFound()
        return self.web.FileResponse(path)

    def _command(self, cmd: Dict[str, Any]) -> Dict[str, Any]:
        try:
            if cmd.get("cmd") == "record":
                fmt = str(cmd.get("format", "blf")).lower()
                stamp = datetime.datetime.now().strftime("%Y%m%d-%H%M%S")
                path = os.path.join(self.record_dir, f"monitor-{stamp}.{fmt}")
                self.recorder.start(path)
                return {"type": "recording", "path": path}
            if cmd.get("cmd") == "stop_record":
                path, n = self.recorder.stop()
                return {"type": "recorded", "path": path, "frames": n}
            if cmd.get("cmd") in ("seek", "speed"):
                if not isinstance(self.source, LogSource):
                    raise ValueError("seek and speed are for a log")
                if cmd["cmd"] == "seek":
                    self.source.seek(float(cmd.get("t", 0.0)))
                else:
                    self.source.set_speed(float(cmd.get("x", 1.0)))
                return {"type": "log", **self.source.info()}
            return {"type": "error", "error": f"unknown command {cmd.get('cmd')!r}"}
        except (ValueError, TypeError, OSError, ModuleNotFoundError) as e:
            return {"type": "error", "error": str(e)}

    async def _ws(self, request: Any) -> Any:
        import asyncio
        web = self.web
        ws = web.WebSocketResponse(heartbeat=10.0)
        await ws.prepare(request)
        self.clients += 1
        names = sorted(FAULTS, key=FAULTS.get)

        def hello() -> Tuple[int, int, Dict[str, Any]]:
            """Everything the page should hold now (at the start, and after a seek)."""
            epoch = self.state.epoch
            seq, rows, valves = self.state.since(0)
            return seq, epoch, {"type": "hello", "keep_s": self.state.keep_s, "fault_names": names,
                                "rows": rows, "valves": valves, "snapshot": self._snapshot()}

        seq, epoch, first = hello()
        await ws.send_json(first)

        wake = asyncio.Event()
        self.wakes.add(wake)

        async def push() -> None:
            nonlocal seq, epoch
            try:
                while not ws.closed:
                    try:
                        await asyncio.wait_for(wake.wait(), PUSH_S)
                    except asyncio.TimeoutError:
                        pass
                    wake.clear()
                    if self.state.epoch != epoch:  # a seek: the page starts over
                        seq, epoch, again = hello()
                        await ws.send_json(again)
                        continue
                    seq, rows, valves = self.state.since(seq)
                    await ws.send_json({"type": "data", "rows": rows, "valves": valves, "snapshot": self._snapshot()})
            except (ConnectionResetError, RuntimeError):  # the page went away while we sent
                pass

        pusher = asyncio.ensure_future(push())
        try:
            async for m in ws:
                if m.type == self.web.WSMsgType.TEXT:
                    try:
                        cmd = json.loads(m.data)
                    except ValueError:
                        cmd = {}
                    await ws.send_json(self._command(cmd if isinstance(cmd, dict) else {}))
        except (ConnectionResetError, asyncio.CancelledError):
            pass
        finally:
            pusher.cancel()
            self.wakes.discard(wake)
            self.clients -= 1
        return ws


async def serve(monitor: Monitor, host: str, port: int, ready: Optional[Callable[[str], None]] = None,
                stop: Optional[Any] = None) -> None:
    """Runs the monitor until ``stop`` (an asyncio.Event) is set, or forever."""
    import asyncio
    url = await monitor.start(host, port)
    if ready is not None:
        ready(url)
    try:
        if stop is None:
            await asyncio.Event().wait()
        else:
            await stop.wait()
    finally:
        await monitor.close()


# ---------------------------------------------------------------------------------------------
# Command line: clutchctl monitor

def _cmd_monitor(args: argparse.Namespace) -> int:
    import asyncio
    from .cli_common import UserError
    from . import canbridge, sequences
    require("aiohttp", "clutchctl monitor")
    require("uplot", "clutchctl monitor")
    require("can", "clutchctl monitor")
    given = [n for n, v in (("LOG", args.log), ("--simulate", args.simulate),
                             ("-i/-c", args.interface or args.channel)) if v]
    if len(given) > 1:
        raise UserError(f"give one source: {' or '.join(given)}")
    if args.speed is not None and not args.log:
        raise UserError("--speed plays a LOG: give the log too")
    if args.speed is not None and args.speed <= 0:
        raise UserError("--speed must be above 0")
    if not os.path.isdir(args.record_dir):
        raise UserError(f"--record-dir {args.record_dir}: not a directory")
    state, rec = BusState(keep_s=60.0, bitrate=args.bitrate or 1_000_000), Recorder()
    try:
        if args.log:
            if not os.path.isfile(args.log):
                raise UserError(f"{args.log}: no such file")
            source: Source = LogSource(state, rec, args.log, args.speed or 1.0)
        elif args.simulate:
            seq = sequences.builtin(args.sequence, 1) if args.sequence in sequences.BUILTIN \
                else sequences.load(args.sequence)
            source = SimSource(state, rec, seq.ref, valveset=args.valveset, controller=args.controller)
        else:
            cfg = canbridge.bus_config(args.interface, args.channel, bitrate=args.bitrate,
                                       **canbridge.bus_kwargs(args.bus_kwargs))
            where = f"{cfg['interface']}:{cfg.get('channel')}"
            source = BusSource(state, rec, lambda: canbridge.open_bus(**cfg), where)
    except (ValueError, OSError) as e:
        raise UserError(str(e)) from None
    monitor = Monitor(state, rec, source, record_dir=args.record_dir)

    def ready(url: str) -> None:
        print(f"clutchctl monitor: {state.source} on {url} (Ctrl-C to stop)", flush=True)

    async def main() -> None:
        stop = asyncio.Event()
        if args.duration is not None:
            asyncio.get_running_loop().call_later(args.duration, stop.set)
        await serve(monitor, args.host, args.port, ready, stop)

    try:
        asyncio.run(main())
    except OSError as e:  # the port is taken, the address is not ours
        raise UserError(f"cannot serve on {args.host}:{args.port}: {e.strerror or e}") from None
    except KeyboardInterrupt:
        pass
    return 0


def register_cli(sub: Any) -> None:
    from . import canbridge
    from .cli_common import positive_float, positive_seconds
    from .params import controller_list
    p = sub.add_parser("monitor", help="the bench live in a browser: position, pressure, valves, status, bus load",
                       description="Serves a local page (127.0.0.1) that plots the clutch's position against "
                                   "its target, the pressure and the valve commands live from a CAN bus, a "
                                   "recorded LOG (played at --speed) or a simulated loop (--simulate), with "
                                   "the status and fault bits by name, E2E and SecOC counters, IV's load "
                                   "estimate and the bus load; records BLF/MF4 and exports PNG "
                                   "(docs/MONITOR.md).")
    p.add_argument("log", nargs="?", metavar="LOG", help="a recorded log to play instead of a live bus")
    canbridge.add_bus_arguments(p)
    p.add_argument("--simulate", action="store_true",
                   help="no bench: the controller node, the plant twin and a TCU on a virtual bus")
    p.add_argument("--sequence", default="benchmark", help="--simulate: built-in sequence or a .csv / .toml file")
    p.add_argument("--valveset", type=int, choices=(1, 2), default=1, help="--simulate: the preset (default 1)")
    p.add_argument("--controller", default="III", help=f"--simulate: {controller_list('III')}")
    p.add_argument("--speed", type=positive_float, default=None, metavar="N", help="LOG: play at N x its pace (default 1)")
    p.add_argument("--host", default="127.0.0.1", help="address to serve on (default 127.0.0.1: this machine only)")
    p.add_argument("--port", type=int, default=8050, help="port (default 8050; 0: any free port)")
    p.add_argument("--record-dir", default=".", metavar="DIR", help="where the record button writes (default .)")
    p.add_argument("--duration", type=positive_seconds, default=None, metavar="S", help="stop after S seconds")
    p.set_defaults(fn=_cmd_monitor)
