"""python-can bridge: the deploy node logic on any python-can bus.

The C++ :class:`ControllerNode` (what ``clutchd`` runs) and :class:`PlantNode` (what
``clutch-plant`` runs), bound through ``clutchctl._core.node``, driven from Python on a
``can.Bus`` (``virtual`` for tests, ``socketcan`` on Linux, or the hardware interface a user
has), and a small TCU stand-in (:class:`ReferenceSender`) that sends the reference frames of a
sequence every 10 ms and reads the status frames. Every frame can be recorded to a python-can
log: any format its writers take, by the file's suffix (``.asc``, ``.blf``, ``.csv``, ``.db``,
candump ``.log``, ``.mf4``, ``.trc``, ``.txt``; the text ones also ``.gz``), rotated by size
if asked (python-can's ``SizedRotatingLogger``). The bus is opened as python-can's own tools
open it: ``-i`` / ``-c`` / ``-b`` / ``--bus-kwargs``, else its configuration (``CAN_INTERFACE``,
``CAN_CHANNEL``, ``CAN_BITRATE``, ``~/.canrc`` and the other files of :func:`can.util.load_config`).

The Python loop (:func:`run`) aims at 1 ms periods with absolute deadlines and ``time.sleep``;
it is **not real time** (the interpreter, the GIL and the OS scheduler add jitter of tens to
hundreds of microseconds and occasional milliseconds). The real-time deploy path is ``clutchd``.
Missed periods are counted; the plant node integrates them so simulated time follows real time.

A bus that hands a sender its own frames back (python-can's ``udp_multicast``) is recognised
(:data:`ECHOING_BUSES`): each frame's echo is dropped on receipt, neither given to the node nor
logged nor counted, as clutchd's socket does not receive its own frames either. A log records
the channel the bridge was started on.

Times given to the nodes are integer nanoseconds, rounded to whole microseconds so that a log
written with microsecond timestamps replays exactly (:mod:`clutchctl.replay`). The loop of
:func:`run` stamps frames with the wall clock (seconds since the epoch, whole microseconds), so
a log says when it was recorded; :func:`step_lockstep` counts from 0.

    clutchctl bridge --node plant -i socketcan -c vcan0
    clutchctl bridge --node controller --interface socketcan --channel vcan0 --config clutch.toml --log run.asc
    clutchctl bridge --node tcu --interface socketcan --channel vcan0 --sequence benchmark --repeats 1
"""
from __future__ import annotations

import argparse
import collections
import os
import threading
import time
from dataclasses import dataclass, field
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple

import numpy as np

from . import _core
from ._extras import require
from .params import controller_list, controller_params, plant_params
from .sim import PERIOD

node = _core.node
canc = _core.can

PERIOD_NS = round(PERIOD * 1e9)
# SocketCAN error-frame class bits (linux/can/error.h), as python-can reports them in
# arbitration_id of an error frame.
CAN_ERR_CRTL, CAN_ERR_BUSOFF, CAN_ERR_RESTARTED = 0x04, 0x40, 0x100
CAN_ERR_CRTL_PASSIVE = 0x10 | 0x20  # RX / TX passive, in data[1]
# python-can bus classes that deliver every frame a bus object sends back to that object.
ECHOING_BUSES = ("UdpMulticastBus",)


def _can():
    return require("can", "the CAN bridge")


def us_ns(t_ns: int) -> int:
    """Nanoseconds rounded to whole microseconds (the resolution of .asc and .log files)."""
    return (int(t_ns) + 500) // 1000 * 1000


def message(can_id: int, data: bytes, t_s: float, is_rx: bool = False, channel: Any = None):
    """A standard-ID classic CAN data frame for python-can."""
    can = _can()
    return can.Message(arbitration_id=int(can_id), data=bytes(data), is_extended_id=False,
                       timestamp=float(t_s), is_rx=is_rx, channel=channel)


def log_suffixes() -> List[str]:
    """The suffixes python-can writes (the text ones also as <suffix>.gz)."""
    return sorted(_can().io.MESSAGE_WRITERS)


def open_log(path: str, max_bytes: int = 0):
    """python-can's writer for the suffix of ``path`` (can.Logger), or with ``max_bytes`` its
    SizedRotatingLogger: at about that size the file is renamed STEM_<time>_#NNN<suffix> and a
    new one begun. ValueError, naming the suffixes, for a format python-can cannot write."""
    can = _can()
    try:
        return can.SizedRotatingLogger(str(path), max_bytes) if max_bytes else can.Logger(str(path))
    except ValueError as e:
        raise ValueError(f"log file {path!r}: {e} (python-can writes {', '.join(log_suffixes())}, "
                         "the text ones also .gz)") from None


def bus_event_of_error_frame(msg) -> Optional[Any]:
    """What an error frame means for the controller node (same rules as clutchd's port)."""
    cls = int(msg.arbitration_id)
    data = bytes(msg.data) + bytes(8)
    if cls & CAN_ERR_BUSOFF:
        return node.BusEvent.BUS_OFF
    if cls & CAN_ERR_CRTL and data[1] & CAN_ERR_CRTL_PASSIVE:
        return node.BusEvent.ERROR_PASSIVE
    if cls & CAN_ERR_RESTARTED:
        return node.BusEvent.RESTARTED
    return None


# ---------------------------------------------------------------------------------------------
# Node adapters: frames in, frames out, one call per period. No clock, no bus.

Frame = Tuple[int, bytes]


class Bridge:
    """A node adapter, as :func:`service` drives it: a subclass names its ``kind`` and defines
    ``receive(msg, now_ns)`` and ``tick(now_ns, periods) -> frames``; these defaults are for a
    node that ignores its transmit results and the loop timing and sends nothing on shutdown."""

    def sent(self, can_id: int, ok: bool) -> None:
        pass

    def timing(self, lateness_ns: int, overruns: int) -> None:
        pass

    def shutdown(self) -> List[Frame]:
        return []


class ControllerBridge(Bridge):
    """The controller node. ``ControllerBridge(config)`` with a ControllerNodeConfig, or keyword
    arguments of :func:`controller_config`."""

    kind = "controller"

    def __init__(self, config: Optional[Any] = None, **kw: Any) -> None:
        self.config = config if config is not None else controller_config(**kw)
        self.node = node.ControllerNode(self.config)
        self.ticks: List[Any] = []       # every ControllerTick, if keep_ticks
        self.keep_ticks = False
        self.last_tick: Any = None

    def receive(self, msg, now_ns: int) -> None:
        if msg.is_error_frame:
            ev = bus_event_of_error_frame(msg)
            if ev is not None:
                self.node.on_bus_event(ev)
            return
        if msg.is_extended_id or msg.is_remote_frame:
            return
        self.node.on_frame(msg.arbitration_id, bytes(msg.data), now_ns)

    def tick(self, now_ns: int, periods: int = 1) -> List[Frame]:
        t = self.node.tick(now_ns)
        self.last_tick = t
        if self.keep_ticks:
            self.ticks.append(t)
        out = [(t.valve_id, t.valve)]
        if t.status is not None:
            out.append((t.status_id, t.status))
        if t.load is not None:
            out.append((t.load_id, t.load))
        if t.supervisor is not None:
            out.append((t.supervisor_id, t.supervisor))
        return out

    def sent(self, can_id: int, ok: bool) -> None:
        if can_id == self.config.ids.valve_cmd:
            self.node.on_bus_event(node.BusEvent.TX_OK if ok else node.BusEvent.TX_FAILED)

    def timing(self, lateness_ns: int, overruns: int) -> None:
        self.node.on_timing(int(lateness_ns), int(overruns))

    def shutdown(self) -> List[Frame]:
        return [self.node.shutdown_frame()]


class PlantBridge(Bridge):
    """The plant simulator node: ``PlantBridge(valveset=1, realistic=False, **plant overrides)``."""

    kind = "plant"

    def __init__(self, config: Optional[Any] = None, *, valveset: int = 1, realistic: bool = False,
                 valve_timeout: float = 5e-3, **overrides: Any) -> None:
        if config is None:
            config = node.PlantNodeConfig()
            config.plant = plant_params(valveset, realistic, **overrides)
            config.valve_timeout = valve_timeout
        self.config = config
        self.node = node.PlantNode(config)
        self.first = True
        self.trace: List[Tuple[int, float, float, float]] = []  # (t_ns, x1, x2, p) per tick
        self.keep_trace = False

    def receive(self, msg, now_ns: int) -> None:
        if msg.is_error_frame or msg.is_extended_id or msg.is_remote_frame:
            return
        self.node.on_frame(msg.arbitration_id, bytes(msg.data), now_ns)

    def tick(self, now_ns: int, periods: int = 1) -> List[Frame]:
        f = self.node.tick(now_ns, 0 if self.first else periods)
        self.first = False
        if self.keep_trace:
            x1, x2, _ = self.node.state
            self.trace.append((now_ns, x1, x2, self.node.pressure))
        return [f]

class ReferenceSender(Bridge):
    """A TCU stand-in: sends ``reference`` (positions [m] at 1 ms) as reference frames every
    ``every`` periods (10 = 10 ms) with enable = 1, then holds the last value; decodes the status
    frames it receives into ``status`` [(t_ns, StatusFrame)]."""

    kind = "tcu"

    def __init__(self, reference: Sequence[float], *, every: int = 10, enable: bool = True,
                 ids: Optional[Any] = None, type_request: Any = None) -> None:
        self.ref = np.asarray(reference, dtype=float)
        if self.ref.ndim != 1 or self.ref.size == 0:
            raise ValueError("reference must be a non-empty 1-D sequence of positions [m]")
        self.every = int(every)
        self.enable = enable
        self.ids = ids if ids is not None else node.CanIds()
        self.type_request = type_request if type_request is not None else canc.TypeCode.UNSPECIFIED
        self.k = 0
        self.block = -1     # the last 10 ms block a frame went out in
        self.counter = 0
        self.status: List[Tuple[int, Any]] = []
        self.bad_status = 0

    @property
    def done(self) -> bool:
        return self.k >= self.ref.size

    def receive(self, msg, now_ns: int) -> None:
        if msg.is_error_frame or msg.is_extended_id or msg.arbitration_id != self.ids.status:
            return
        st, f = canc.decode_status(bytes(msg.data))
        if st == canc.DecodeStatus.OK:
            self.status.append((now_ns, f))
        else:
            self.bad_status += 1

    def tick(self, now_ns: int, periods: int = 1) -> List[Frame]:
        k = min(self.k, self.ref.size - 1)
        out: List[Frame] = []
        if self.k // self.every != self.block:  # also after missed periods
            self.block = self.k // self.every
            f = canc.ReferenceFrame(float(self.ref[k]), bool(self.enable), self.type_request, self.counter)
            self.counter = canc.next_counter(self.counter)
            out.append((self.ids.reference, canc.encode(f)))
        self.k += max(1, periods)
        return out

def controller_config(valveset: int = 1, controller: Any = "III", *, config_file: Optional[str] = None,
                      sensor_timeout: Optional[float] = None, reference_timeout: Optional[float] = None,
                      **overrides: Any) -> Any:
    """A ControllerNodeConfig: from clutchd's TOML ``config_file`` (same parser, same errors), or
    the valveset preset with controller overrides (SI), then the given timeouts [s].

    Without a file the configuration is for this module's loop, which is not real time: it
    misses periods often (each one a closed gap tick, as in clutchd), so overruns escalate to a
    trip only when every one of the last 1000 ticks overran (clutchd's default, 200 of 1000, is
    for a real-time loop; docs/SAFETY.md, "Escalation"). A file's settings are taken as given."""
    if config_file is not None:
        if overrides or valveset != 1 or controller != "III":
            raise TypeError("give either config_file or valveset/controller/overrides, not both")
        cfg = node.load_config(str(config_file))
    else:
        cfg = node.ControllerNodeConfig()
        cfg.controller = controller_params(valveset, controller, **overrides)
        cfg.escalation.overrun_window = cfg.escalation.overrun_limit = 1000
    if sensor_timeout is not None:
        cfg.sensor_timeout = float(sensor_timeout)
    if reference_timeout is not None:
        cfg.reference_timeout = float(reference_timeout)
    msg = cfg.validate()
    if msg:
        raise ValueError(f"invalid controller node configuration: {msg}")
    return cfg


# ---------------------------------------------------------------------------------------------
# Running nodes on buses

@dataclass
class Endpoint:
    """One node on one bus object; ``log`` records what it receives and sends, under
    ``channel``. echoes: the bus hands back what this endpoint sends (None: by the bus class,
    :data:`ECHOING_BUSES`); those echoes are dropped on receipt."""
    node: Any
    bus: Any
    log: Any = None
    channel: Any = None
    echoes: Optional[bool] = None
    echoes_skipped: int = 0
    # (id, data) of sent frames whose echo has not come back yet.
    _pending: Dict[Tuple[int, bytes], int] = field(default_factory=collections.Counter, repr=False)

    def __post_init__(self) -> None:
        if self.echoes is None:
            self.echoes = type(self.bus).__name__ in ECHOING_BUSES


@dataclass
class RunStats:
    periods: int = 0
    overruns: int = 0                 # whole periods missed by the Python loop
    lateness_ns: List[int] = field(default_factory=list)
    rx: int = 0
    tx: int = 0
    tx_failed: int = 0

    def lateness_us(self) -> Dict[str, float]:
        if not self.lateness_ns:
            return {}
        a = np.asarray(self.lateness_ns, float) * 1e-3
        return {"p50": float(np.percentile(a, 50)), "p99": float(np.percentile(a, 99)),
                "p999": float(np.percentile(a, 99.9)), "max": float(a.max())}


def _t_s(now_ns: int, start_ns: int) -> float:
    return (now_ns - start_ns) * 1e-9


def service(ep: Endpoint, now_ns: int, start_ns: int, stats: RunStats, periods: int = 1,
            lateness_ns: int = 0, overruns: int = 0) -> None:
    """One period of one endpoint: read every pending frame, tick, send."""
    ep.node.timing(lateness_ns, overruns)
    t = _t_s(now_ns, start_ns)
    _drain(ep, now_ns, t, stats)
    for can_id, data in ep.node.tick(now_ns, periods):
        _send(ep, can_id, data, t, stats)


def _drain(ep: Endpoint, now_ns: int, t: float, stats: RunStats) -> None:
    while True:
        msg = ep.bus.recv(timeout=0)
        if msg is None:
            break
        if ep.echoes and not msg.is_error_frame:
            key = (msg.arbitration_id, bytes(msg.data))
            if ep._pending[key] > 0:
                ep._pending[key] -= 1
                ep.echoes_skipped += 1
                continue
        stats.rx += 1
        ep.node.receive(msg, now_ns)
        if ep.log is not None:
            # Logged with the time the node was given, so that a replay is exact.
            ep.log(msg if msg.is_error_frame else message(msg.arbitration_id, msg.data, t, True, ep.channel))


def _send(ep: Endpoint, can_id: int, data: bytes, t: float, stats: RunStats) -> None:
    can = _can()
    msg = message(can_id, data, t, False, ep.channel)
    try:
        ep.bus.send(msg, timeout=0)
        ok = True
    except can.CanError:
        ok = False
        stats.tx_failed += 1
    stats.tx += ok
    if ok and ep.echoes:
        ep._pending[(int(can_id), bytes(data))] += 1
    ep.node.sent(can_id, ok)
    if ep.log is not None and ok:
        ep.log(msg)


def step_lockstep(endpoints: Sequence[Endpoint], now_ns: int, start_ns: int = 0,
                  stats: Optional[RunStats] = None, delay: int = 0) -> None:
    """All endpoints one period at ``now_ns``, with no clock, for deterministic tests on the
    virtual bus. delay=0: each endpoint reads, ticks and sends in the given order, so a frame
    from an earlier endpoint is used in the same period (plant then controller: the loop of
    :func:`clutchctl.simulate`, bit for bit). delay=1: every endpoint reads first, then every
    one ticks, so every frame is used one period after it was sent (the worst case of two
    unsynchronised 1 ms loops: the sample arrives just after the controller's tick)."""
    stats = stats if stats is not None else RunStats()
    if delay == 0:
        for ep in endpoints:
            service(ep, now_ns, start_ns, stats)
    elif delay == 1:
        for ep in endpoints:
            _drain(ep, now_ns, _t_s(now_ns, start_ns), stats)
        for ep in endpoints:
            ep.node.timing(0, 0)
            for can_id, data in ep.node.tick(now_ns, 1):
                _send(ep, can_id, data, _t_s(now_ns, start_ns), stats)
    else:
        raise ValueError(f"delay must be 0 or 1 period, got {delay!r}")
    stats.periods += 1


def run(endpoints: Sequence[Endpoint], duration_s: Optional[float] = None, *,
        until: Optional[Callable[[], bool]] = None, stop: Optional[threading.Event] = None,
        period_ns: int = PERIOD_NS, clock: Callable[[], int] = time.monotonic_ns) -> RunStats:
    """The 1 ms-ish loop (not real time): sleep to the next absolute deadline, service every
    endpoint, repeat until ``duration_s`` passed, ``until()`` is true or ``stop`` is set. On the
    way out every node's shutdown frames are sent (the controller's both-closed command)."""
    stats = RunStats()
    start = us_ns(clock())
    # Frames are stamped (now - origin): the wall clock's time of day at the start, whole us.
    origin = start - us_ns(time.time_ns())
    deadline = start
    end = None if duration_s is None else start + int(round(duration_s * 1e9))
    while True:
        now = clock()
        if now < deadline:
            time.sleep((deadline - now) * 1e-9)
            now = clock()
        late = max(0, now - deadline)
        missed = late // period_ns
        stats.overruns += missed
        deadline += (missed + 1) * period_ns
        now_us = us_ns(now)
        if (end is not None and now_us >= end) or (stop is not None and stop.is_set()) or (until and until()):
            break
        stats.lateness_ns.append(late)
        for ep in endpoints:
            service(ep, now_us, origin, stats, periods=1 + missed, lateness_ns=late, overruns=stats.overruns)
        stats.periods += 1
    t = _t_s(us_ns(clock()), origin)
    for ep in endpoints:
        for can_id, data in ep.node.shutdown():
            _send(ep, can_id, data, t, stats)
    return stats


def bus_config(interface: Optional[str] = None, channel: Any = None, **kw: Any) -> Dict[str, Any]:
    """The bus configuration python-can's tools would use: the given values (None: not given),
    then python-can's configuration (can.rc, CAN_INTERFACE, CAN_CHANNEL, CAN_BITRATE, CAN_CONFIG,
    ~/.canrc and its other files). ValueError when no interface is named or it is unknown."""
    can = _can()
    given = {k: v for k, v in {"interface": interface, "channel": channel, **kw}.items() if v is not None}
    try:
        cfg = dict(can.util.load_config(config=given))
    except can.CanInterfaceNotImplementedError as e:
        raise ValueError(f"{e}: give -i/--interface (or CAN_INTERFACE, or python-can's configuration file)"
                         if "None" in str(e) else f"cannot open CAN bus interface={interface!r}: {e}") from None
    return cfg


def open_bus(interface: Optional[str] = None, channel: Any = None, **kw: Any):
    """``can.Bus`` on :func:`bus_config`; a clear ValueError when it cannot be opened."""
    can = _can()
    cfg = bus_config(interface, channel, **kw)
    try:
        return can.Bus(**cfg)
    except (can.CanError, OSError, ValueError, ImportError, NotImplementedError, TypeError) as e:
        raise ValueError(f"cannot open CAN bus interface={cfg['interface']!r} channel={cfg.get('channel')!r}: "
                         f"{e}") from None


def bus_kwargs(items: Optional[List[str]]) -> Dict[str, Any]:
    """--bus-kwargs KEY=VALUE ...: values as python-can's tools read them (cast_from_string)."""
    out: Dict[str, Any] = {}
    for item in items or []:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise ValueError(f"--bus-kwargs {item!r}: expected KEY=VALUE, e.g. --bus-kwargs receive_own_messages=True")
        out[key.strip()] = _can().util.cast_from_string(value)
    return out


# ---------------------------------------------------------------------------------------------
# Command line: clutchctl bridge

def _cmd_bridge(args: argparse.Namespace) -> int:
    from .cli_common import UserError
    from . import sequences
    _can()  # a missing python-can: one line, before any other work
    try:
        if args.node == "controller":
            n = ControllerBridge(controller_config(config_file=args.config) if args.config
                                 else controller_config(args.valveset, args.controller))
        elif args.node == "plant":
            n = PlantBridge(valveset=args.valveset, realistic=args.realistic)
        else:
            seq = sequences.builtin(args.sequence, args.repeats) if args.sequence in sequences.BUILTIN \
                else sequences.load(args.sequence)
            n = ReferenceSender(seq.ref)
        if args.file_size and not args.log:
            raise ValueError("--file-size rotates the --log FILE: give --log too")
        cfg = bus_config(args.interface, args.channel, bitrate=args.bitrate, **bus_kwargs(args.bus_kwargs))
        bus = open_bus(**cfg)
    except (ValueError, TypeError, OSError) as e:
        raise UserError(str(e)) from None
    try:
        log = open_log(args.log, args.file_size or 0) if args.log else None
    except (ValueError, OSError) as e:
        bus.shutdown()
        raise UserError(str(e)) from None
    where = f"{cfg['interface']}:{cfg.get('channel')}"
    ep = Endpoint(n, bus, log, channel=cfg.get("channel"))
    try:
        until = (lambda: n.done) if isinstance(n, ReferenceSender) and args.duration is None else None
        stats = run([ep], args.duration, until=until)
    except KeyboardInterrupt:
        stats = None
    finally:
        bus.shutdown()
        if log is not None:
            log.stop()
    if stats is not None:
        lat = stats.lateness_us()
        print(f"bridge {args.node} on {where}: {stats.periods} periods, "
              f"{stats.overruns} missed, rx {stats.rx}, tx {stats.tx} (failed {stats.tx_failed}); "
              f"lateness p50 {lat.get('p50', float('nan')):.0f} us, max {lat.get('max', float('nan')):.0f} us "
              "(Python loop, not real time)")
    if isinstance(n, ReferenceSender):
        faults = 0
        for _, f in n.status:
            faults |= f.faults
        names = [k for k, b in node.FAULT_BITS.items() if faults & b]
        print(f"status frames: {len(n.status)} (bad {n.bad_status}); faults seen: {', '.join(names) or 'none'}")
    if args.log:
        rotated = f" (and {log.rollover_count} rotated files)" if getattr(log, "rollover_count", 0) else ""
        print(f"log written to {args.log}{rotated}")
    return 0


def add_bus_arguments(p: argparse.ArgumentParser) -> None:
    """-i/--interface, -c/--channel, -b/--bitrate, --bus-kwargs, as python-can's tools take them
    (give them to :func:`bus_config` with :func:`bus_kwargs` of --bus-kwargs)."""
    from .cli_common import positive_int as _positive_int
    bus = p.add_argument_group("bus, as python-can's tools take it (unset: CAN_INTERFACE, CAN_CHANNEL, "
                               "CAN_BITRATE or python-can's configuration file, ~/.canrc)")
    bus.add_argument("-i", "--interface", default=None, help="python-can interface (socketcan, virtual, ...)")
    bus.add_argument("-c", "--channel", default=None, help="python-can channel (vcan0, can0, ...)")
    bus.add_argument("-b", "--bitrate", type=_positive_int, default=None, help="bit rate [bit/s]")
    bus.add_argument("--bus-kwargs", nargs="+", metavar="KEY=VALUE",
                     help="keyword arguments of the bus class, e.g. --bus-kwargs receive_own_messages=True")


def register_cli(subparsers: Any) -> None:
    from .cli_common import positive_int as _positive_int, positive_seconds
    p = subparsers.add_parser(
        "bridge", help="run the controller, plant or TCU node on a python-can bus (not real time)",
        description="Runs the C++ node logic of clutchd (controller) or clutch-plant (plant), or a TCU "
                    "stand-in that sends a reference sequence every 10 ms and reads the status, on a "
                    "python-can bus at about 1 ms (a Python loop: not real time).")
    p.add_argument("--node", choices=("controller", "plant", "tcu"), required=True)
    add_bus_arguments(p)
    p.add_argument("--config", help="controller: clutchd's TOML configuration (docs/DEPLOY.md)")
    p.add_argument("--valveset", type=int, choices=(1, 2), default=1)
    p.add_argument("--controller", default="III", help=f"controller: {controller_list('III')} (without --config)")
    p.add_argument("--realistic", action="store_true", help="plant: valve delays, orifice flow")
    p.add_argument("--sequence", default="benchmark", help="tcu: built-in sequence or a .csv / .toml file")
    p.add_argument("--repeats", type=_positive_int, default=1, help="tcu: times the sequence is played (default 1)")
    p.add_argument("--duration", type=positive_seconds, default=None, metavar="S",
                   help="stop after S seconds (default: the sequence for tcu, else until Ctrl-C)")
    p.add_argument("--log", metavar="FILE", help="record every frame in any format python-can writes, by the "
                                                "suffix: .asc .blf .csv .db .log (candump) .mf4 .trc .txt, the "
                                                "text ones also .gz; time stamps: the wall clock")
    p.add_argument("-s", "--file-size", type=_positive_int, default=None, metavar="BYTES",
                   help="rotate --log at about BYTES (python-can's SizedRotatingLogger: .asc .blf .csv .log "
                        ".txt): the full file becomes FILE-STEM_<time>_#NNN.SUFFIX")
    p.set_defaults(fn=_cmd_bridge)
