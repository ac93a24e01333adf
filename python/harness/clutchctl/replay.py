"""Offline replay of a recorded CAN log through the controller node, and bus logs as runs.

``clutchctl replay LOG`` reads a CAN log (every format ``can.LogReader`` reads: .asc, .blf,
.csv, .db, .log, .mf4, .trc, the text ones also gzip-compressed as .asc.gz etc.; and candump -L
lines under any name), feeds the recorded
sensor and reference frames to a fresh :class:`~clutchctl._core.node.ControllerNode` (the code
of ``clutchd``) at their timestamps, ticks it at every recorded valve command (or every 1 ms
when the log has none) and reports where its commands differ from the recorded ones: how many,
the first time, a few examples. Exit code 0 when they agree, 1 when they differ (as ``diff``),
3 (:data:`EXIT_NO_TRAFFIC`) when the log holds no clutchctl traffic at all.

A frame on one of clutchctl's IDs whose bytes fail the E2E check (DLC, CRC, counter) is not
ours: another tool's frame on the same ID (a log of another system, python-can's own test
logs). It is counted as such and never compared as a valve command; a sensor or reference frame
still reaches the node, as it reached the live one, which rejects it the same way. A log with no
frame on our IDs that passes E2E holds no clutchctl traffic: nothing is replayed.

A log written by the bridge (:mod:`clutchctl.canbridge`) holds the frames with the very times
the node was given, so its replay agrees exactly. A log taken from the bus by a third party
(``candump -L``) carries the kernel's receive times; a sensor frame that reached the bus
between the daemon's read and its send is then replayed one tick early, so a few differences
around such races are expected there (each shows in the report with its time). Times in the
report count from the first frame of the log.

A bus that hands a node its own frames back (python-can's ``udp_multicast``: every frame sent
is received by the sender too) gave older bridge logs each sent frame twice, as sent (Tx) and as
received (Rx). :func:`skip_echoes` drops such echoes (an Rx frame equal to a Tx frame of the same
log still waiting for its echo), so that each valve command counts once.

The last valve command of a run is the shutdown frame (both closed, sent on SIGTERM or at the
end, not by a tick); the replay recognises it and does not count it as a difference.

:func:`bus_run` turns a log into the arrays :mod:`clutchctl.metrics` reads (positions from the
sensor frames, references from the reference frames, valve commands), so that a loop closed
over a real bus can be scored like a simulation.
"""
from __future__ import annotations

import argparse
import collections
import functools
import json
import logging
import math
import os
import re
from dataclasses import dataclass, field
from typing import Any, Dict, Iterable, List, Optional

import numpy as np

from . import _core
from ._extras import require
from .params import controller_list
from .sim import PERIOD, Signals

node = _core.node
canc = _core.can
log = logging.getLogger(__name__)


# `clutchctl replay`: the log holds no clutchctl traffic (0, 1 and 2 as every command).
EXIT_NO_TRAFFIC = 3


def _can():
    return require("can", "replay")


def ours_decoders(ids: Any, profile: Any = None) -> Dict[int, Any]:
    """CAN ID -> the decoder of clutchctl's frame on it (data -> (DecodeStatus, frame)) for the
    IDs of ``ids`` (a CanIds) and the E2E ``profile`` (default: the codec's)."""
    kw = {} if profile is None else {"profile": profile}
    table = {ids.sensor: canc.decode_sensor, ids.reference: canc.decode_reference,
             ids.valve_cmd: canc.decode_valve_cmd, ids.status: canc.decode_status,
             ids.supervisor: canc.decode_supervisor, ids.load_estimate: canc.decode_load_estimate}
    return {cid: functools.partial(fn, **kw) for cid, fn in table.items()}


# What fails E2E; an OUT_OF_RANGE value passed the check, so its frame is ours (a fault).
_NOT_E2E = ("BAD_DLC", "BAD_CRC", "BAD_COUNTER")


def t_ns(timestamp_s: float) -> int:
    """Log timestamps [s] to the nodes' integer nanoseconds, at whole microseconds (the
    resolution of .asc and .log files)."""
    return int(round(float(timestamp_s) * 1e6)) * 1000


# A candump -L line: "(1765000000.123456) vcan0 123#DEADBEEF", maybe with " R" / " T".
_CANDUMP_LINE = re.compile(r"^\(\d+(\.\d+)?\)\s+\S+\s+[0-9A-Fa-f]+#")


def log_formats() -> List[str]:
    """The suffixes python-can reads (each text format also as <suffix>.gz)."""
    return sorted(_can().io.MESSAGE_READERS)


def _is_candump(path: str) -> bool:
    try:
        with open(path, "r", errors="replace") as f:
            for line in f:
                if line.strip():
                    return bool(_CANDUMP_LINE.match(line.strip()))
    except OSError:
        return False
    return False


def read_log(path: str) -> List[Any]:
    """Every message of a CAN log, in file order: any format ``can.LogReader`` reads (by the
    suffix, .gz included where python-can supports it), or candump -L lines under any name.
    ValueError for a missing, unreadable or empty file."""
    can = _can()
    path = os.fspath(path)
    if not os.path.isfile(path):
        raise ValueError(f"log {path!r}: no such file")
    try:
        reader = can.LogReader(path)
    except ValueError:
        if not _is_candump(path):
            raise ValueError(f"log {path!r}: not a log python-can reads ({', '.join(log_formats())}, "
                             "the text ones also as .gz) nor candump -L lines") from None
        reader = can.CanutilsLogReader(path)
    except Exception as e:  # e.g. .mf4 without asammdf
        raise ValueError(f"log {path!r}: cannot open it: {e}") from None
    try:
        msgs = [m for m in reader]
    except Exception as e:  # python-can raises a variety of parse errors
        raise ValueError(f"log {path!r}: cannot read it: {e}") from None
    finally:
        reader.stop()
    # Nothing to replay is no agreement: an empty log (a recording that never started, the
    # wrong file) must not pass as "all agree".
    if not msgs:
        raise ValueError(f"log {path!r}: no CAN frames in it")
    return msgs


def skip_echoes(messages: Iterable[Any]) -> List[Any]:
    """The messages without the sender's own echoes: an Rx frame (``is_rx``) with the ID and
    data of a Tx frame before it whose echo has not come yet is the bus handing the sender its
    own frame back (udp_multicast), not a second frame. A log with no Tx frames (candump -L
    without direction, a receive-only recording) is returned as it is."""
    msgs = list(messages)
    if all(getattr(m, "is_rx", True) for m in msgs):
        return msgs
    pending: Dict[Any, int] = collections.Counter()
    out = []
    for m in msgs:
        key = (m.arbitration_id, bool(m.is_extended_id), bool(m.is_error_frame), bytes(m.data))
        if not getattr(m, "is_rx", True):
            pending[key] += 1
        elif pending[key] > 0:
            pending[key] -= 1
            continue
        out.append(m)
    return out


@dataclass
class Difference:
    t_s: float            # time of the valve command [s] (log clock)
    recorded: str         # "supply" / "exhaust" / "closed" / "invalid (...)"
    replayed: str

    def as_dict(self) -> Dict[str, Any]:
        return {"t_s": self.t_s, "recorded": self.recorded, "replayed": self.replayed}


@dataclass
class ReplayReport:
    commands: int = 0              # valve commands compared
    differences: int = 0
    first_s: Optional[float] = None
    examples: List[Difference] = field(default_factory=list)
    sensor_frames: int = 0
    reference_frames: int = 0
    echoes_skipped: int = 0        # the sender's own frames handed back by the bus (skip_echoes)
    shutdown_frame: bool = False   # the last recorded command was the both-closed shutdown
    ticked_every_ms: bool = False  # the log had no valve commands: ticked every 1 ms
    replayed: List[Any] = field(default_factory=list)  # the replay's ValveCommands, per tick
    frames: int = 0                # frames in the log (echoes skipped)
    clutchctl_frames: int = 0      # on clutchctl's IDs, passing E2E
    not_ours: int = 0              # on clutchctl's IDs, failing E2E: another tool's

    @property
    def no_traffic(self) -> bool:
        """Not one frame of the log is clutchctl's: nothing to replay (EXIT_NO_TRAFFIC)."""
        return self.clutchctl_frames == 0

    def as_dict(self) -> Dict[str, Any]:
        return {"commands": self.commands, "differences": self.differences, "first_s": self.first_s,
                "examples": [e.as_dict() for e in self.examples], "sensor_frames": self.sensor_frames,
                "reference_frames": self.reference_frames, "echoes_skipped": self.echoes_skipped,
                "shutdown_frame": self.shutdown_frame,
                "ticked_every_ms": self.ticked_every_ms, "frames": self.frames,
                "clutchctl_frames": self.clutchctl_frames, "not_ours": self.not_ours}

    def text(self) -> str:
        if self.no_traffic:
            on_ours = (f"{self.not_ours} frames on clutchctl's IDs fail E2E: not ours" if self.not_ours
                       else "none on clutchctl's IDs")
            return f"no clutchctl traffic in the log ({self.frames} frames, {on_ours}): nothing replayed"
        if self.ticked_every_ms:
            head = (f"no valve commands in the log: ticked every 1 ms, {len(self.replayed)} commands "
                    "(nothing to compare)")
        elif self.differences == 0:
            head = f"{self.commands} valve commands replayed: all agree"
        else:
            head = (f"{self.commands} valve commands replayed: {self.differences} differ, the first at "
                    f"t = {self.first_s:.6f} s")
        lines = [head, f"  input frames: {self.sensor_frames} sensor, {self.reference_frames} reference"
                 + (f"; {self.echoes_skipped} echoed frames skipped" if self.echoes_skipped else "")
                 + (f"; {self.not_ours} frames not ours (on clutchctl's IDs, failing E2E)" if self.not_ours else "")
                 + ("; last command = the both-closed shutdown frame" if self.shutdown_frame else "")]
        for e in self.examples:
            lines.append(f"  t = {e.t_s:.6f} s: recorded {e.recorded}, replayed {e.replayed}")
        return "\n".join(lines)


def _cmd_name(supply: bool, exhaust: bool) -> str:
    return "supply" if supply else "exhaust" if exhaust else "closed"


def replay(messages: Iterable[Any], config: Any = None, *, max_examples: int = 5) -> ReplayReport:
    """Re-runs the controller node on recorded ``messages`` (python-can Messages in log order)
    and compares its valve commands with the recorded ones. ``config``: a ControllerNodeConfig
    (default: valveset 1, controller III, as clutchd without a config file). Echoes are skipped
    (:func:`skip_echoes`); times count from the log's first frame."""
    if config is None:
        config = node.ControllerNodeConfig()
        config.controller = _core.valveset_controller(1)
    ids = config.ids
    n = node.ControllerNode(config)
    rep = ReplayReport()
    msgs = [m for m in messages if not getattr(m, "is_fd", False)]
    kept = skip_echoes(msgs)
    rep.echoes_skipped = len(msgs) - len(kept)
    msgs = kept
    rep.frames = len(msgs)
    # Each frame: ours (on our IDs, passing E2E), not ours (on our IDs, failing it) or None.
    decoders = ours_decoders(ids, config.e2e.profile)
    ours: List[Optional[bool]] = []
    for m in msgs:
        decode = None if m.is_error_frame or m.is_extended_id or m.is_remote_frame else \
            decoders.get(m.arbitration_id)
        ours.append(None if decode is None else decode(bytes(m.data))[0].name not in _NOT_E2E)
    rep.clutchctl_frames = ours.count(True)
    rep.not_ours = ours.count(False)
    log.debug("%d frames: %d clutchctl's, %d on its IDs failing E2E (not ours), %d on other IDs",
              rep.frames, rep.clutchctl_frames, rep.not_ours, ours.count(None))
    if rep.no_traffic:
        return rep
    start = t_ns(msgs[0].timestamp) if msgs else 0
    valve_idx = [i for i, m in enumerate(msgs) if ours[i] and m.arbitration_id == ids.valve_cmd]
    last_valve = valve_idx[-1] if valve_idx else -1
    if not valve_idx:
        rep.ticked_every_ms = True
    next_tick = None
    for i, m in enumerate(msgs):
        now = t_ns(m.timestamp) - start
        t_s = now * 1e-9
        if rep.ticked_every_ms:
            if next_tick is None:
                next_tick = now
            while next_tick <= now:
                rep.replayed.append(n.tick(next_tick).cmd)
                next_tick += 1_000_000
        if m.is_error_frame:
            from .canbridge import bus_event_of_error_frame
            ev = bus_event_of_error_frame(m)
            if ev is not None:
                n.on_bus_event(ev)
            continue
        if m.is_extended_id or m.is_remote_frame:
            continue
        cid, data = m.arbitration_id, bytes(m.data)
        if cid == ids.sensor:
            rep.sensor_frames += 1
            n.on_frame(cid, data, now)
        elif cid == ids.reference:
            rep.reference_frames += 1
            n.on_frame(cid, data, now)
        elif cid == ids.valve_cmd and ours[i] and not rep.ticked_every_ms:
            st, rec = canc.decode_valve_cmd(data)
            recorded = _cmd_name(rec.supply, rec.exhaust) if st == canc.DecodeStatus.OK else f"invalid ({st.name.lower()})"
            if i == last_valve and st == canc.DecodeStatus.OK and not rec.supply and not rec.exhaust:
                # The shutdown frame: compare it with the node's own shutdown frame.
                sid, sdata = n.shutdown_frame()
                rep.shutdown_frame = True
                _, mine = canc.decode_valve_cmd(sdata)
                replayed = _cmd_name(mine.supply, mine.exhaust)
            else:
                t = n.tick(now)
                n.on_bus_event(node.BusEvent.TX_OK)  # it is in the log, so it was sent
                rep.replayed.append(t.cmd)
                replayed = _cmd_name(t.cmd.supply, t.cmd.exhaust)
            rep.commands += 1
            if replayed != recorded:
                rep.differences += 1
                if rep.first_s is None:
                    rep.first_s = t_s
                if len(rep.examples) < max_examples:
                    rep.examples.append(Difference(t_s, recorded, replayed))
    return rep


class BusRun(Signals):
    """A loop closed over a bus, as arrays on the grid of the sensor frames (one per plant
    period), for :mod:`clutchctl.metrics`: t [s], ref [m] (the latest reference frame), x1 [m]
    and p [Pa] (the sensor frames, 0.5 um / 1 Pa resolution), supply_cmd, exhaust_cmd, w (the
    latest valve command), law (the latest status frame, 0 before the first), air_in and air_out
    (zero: not on the bus). Attribute and item access like :class:`clutchctl.Run`."""



def bus_run(messages: Iterable[Any], ids: Any = None, grid_s: Optional[float] = PERIOD,
            t0: Optional[float] = None, t_end: Optional[float] = None) -> BusRun:
    """Resamples a bus log (see :class:`BusRun`). grid_s: a uniform grid [s] from t0 (default:
    the first sensor frame) to t_end (default: the last), each sample holding the latest value
    of every signal (zero-order hold), so that times stay right when a node missed periods;
    None: one sample per sensor frame."""
    ids = ids if ids is not None else node.CanIds()
    ev: Dict[str, List[Any]] = {k: [] for k in ("sensor", "ref", "valve", "law")}
    for m in skip_echoes(messages):
        if m.is_error_frame or m.is_extended_id:
            continue
        cid, data, ts = m.arbitration_id, bytes(m.data), float(m.timestamp)
        if cid == ids.reference:
            st, f = canc.decode_reference(data)
            if st == canc.DecodeStatus.OK:
                ev["ref"].append((ts, f.x1_ref_m))
        elif cid == ids.valve_cmd:
            st, f = canc.decode_valve_cmd(data)
            if st == canc.DecodeStatus.OK:
                ev["valve"].append((ts, int(f.supply), int(f.exhaust)))
        elif cid == ids.status:
            st, f = canc.decode_status(data)
            if st == canc.DecodeStatus.OK:
                ev["law"].append((ts, int(f.law)))
        elif cid == ids.sensor:
            st, f = canc.decode_sensor(data)
            if st == canc.DecodeStatus.OK:
                ev["sensor"].append((ts, f.x1_m, f.p_pa))
    if not ev["sensor"]:
        raise ValueError("the log has no valid sensor frames")
    sens = np.asarray(ev["sensor"], float)
    if grid_s is None:
        t = sens[:, 0]
    else:
        a = sens[0, 0] if t0 is None else float(t0)
        b = sens[-1, 0] if t_end is None else float(t_end)
        t = a + np.arange(int(np.floor((b - a) / grid_s + 1e-9)) + 1) * grid_s

    def hold(rows: List[Any], col: int, default: float) -> np.ndarray:
        if not rows:
            return np.full(t.size, default)
        r = np.asarray(rows, float)
        i = np.searchsorted(r[:, 0], t, side="right") - 1
        return np.where(i >= 0, r[np.maximum(i, 0), col], default)

    sig = {"t": t, "x1": hold(ev["sensor"], 1, math.nan), "p": hold(ev["sensor"], 2, math.nan),
           "ref": hold(ev["ref"], 1, math.nan)}
    sig["supply_cmd"] = hold(ev["valve"], 1, 0).astype(np.int8)
    sig["exhaust_cmd"] = hold(ev["valve"], 2, 0).astype(np.int8)
    sig["law"] = hold(ev["law"], 1, 0).astype(np.int8)
    sig["w"] = (sig["supply_cmd"] - sig["exhaust_cmd"]).astype(np.int8)
    sig["air_in"] = np.zeros(t.size)
    sig["air_out"] = np.zeros(t.size)
    return BusRun(sig)


# ---------------------------------------------------------------------------------------------
# Command line: clutchctl replay LOG

def _cmd_replay(args: argparse.Namespace) -> int:
    from .cli_common import UserError
    from .canbridge import controller_config
    try:
        msgs = read_log(args.log)
        cfg = controller_config(config_file=args.config) if args.config else \
            controller_config(args.valveset, args.controller)
    except (ValueError, TypeError) as e:
        raise UserError(str(e)) from None
    rep = replay(msgs, cfg, max_examples=args.examples)
    if args.json:
        print(json.dumps(rep.as_dict(), indent=2))
    else:
        print(f"{args.log}: {rep.text()}")
    return EXIT_NO_TRAFFIC if rep.no_traffic else 1 if rep.differences else 0


def register_cli(subparsers: Any) -> None:
    p = subparsers.add_parser(
        "replay", help="re-run the controller node on a recorded CAN log and report differing commands",
        description="Feeds the recorded sensor and reference frames of LOG (any python-can log: .asc, .blf, "
                    ".csv, .db, .log, .mf4, .trc, the text ones also .gz; or candump -L lines) to "
                    "the controller node of clutchd at their timestamps, ticks it at every recorded valve "
                    "command and reports where its commands differ. Frames on clutchctl's IDs that fail E2E are "
                    "another tool's: counted as not ours, never compared. Exit 0: all agree (or, in a log "
                    "without valve commands, nothing to compare); 1: they differ; 2: the log or the configuration "
                    f"cannot be used (missing, unreadable, empty); {EXIT_NO_TRAFFIC}: the log holds no clutchctl "
                    "traffic (no frame on its IDs passes E2E).")
    p.add_argument("log", metavar="LOG")
    p.add_argument("--config", help="clutchd's TOML configuration used for the recording")
    p.add_argument("--valveset", type=int, choices=(1, 2), default=1)
    p.add_argument("--controller", default="III", help=f"{controller_list('III')} (without --config)")
    p.add_argument("--examples", type=int, default=5, help="differences to show (default 5)")
    p.add_argument("--json", action="store_true", help="the report as JSON")
    p.set_defaults(fn=_cmd_replay)
