"""What calibration reads: a bench's CAN logs or simulator run files, as records on the 1 ms
tick grid.

A :class:`Record` holds, per tick k, the measured position ``x1`` [m] and absolute pressure
``p`` [Pa] (NaN where no valid sensor frame came) and the valve command in force from tick k to
k + 1 (``cmd``: bit 0 supply, bit 1 exhaust; ``cmd_known`` False where no valid command frame
came). The alignment is the closed loop's: the sensor frame of tick k is sampled before the
controller's command of tick k, which the valves hold until tick k + 1 (clutchd and its bench
twin in lock step; an unsynchronised bench adds up to a period, which the fitted valve latencies
absorb, as they should: it is this bench's latency).

From a CAN log (any ``can.LogReader`` format, candump -L): every sensor and valve-command frame
is decoded with its E2E check (CRC, alive counter, codes); a frame that fails is dropped and
counted by reason, a jump of the alive counter counts the frames lost. Ticks follow the sensor
frames: each sensor frame starts the next tick (a gap of n periods in its timestamps skips n - 1
ticks, left unknown rather than interpolated), and the last valid command frame before the next
sensor frame is that tick's command.

From a run file (``clutchctl simulate --npz / --csv / --parquet``): the measured columns
``x1_meas``, ``p_meas`` and the commands ``supply_cmd``, ``exhaust_cmd`` of every tick.
"""
from __future__ import annotations

import hashlib
import math
import os
from dataclasses import dataclass, field
from typing import Any, Dict, List, Optional, Sequence, Union

import numpy as np

from .. import _core
from ..sim import PERIOD

RUN_SUFFIXES = (".npz", ".csv", ".parquet")


class CalibrationInputError(ValueError):
    """Input calibration cannot use: one line for the user (the CLI exits 2 with it)."""


@dataclass
class FrameCounts:
    """Frames of one log by what became of them."""
    sensor_ok: int = 0
    valve_ok: int = 0
    dropped: Dict[str, int] = field(default_factory=dict)  # "sensor bad_crc" -> n, ...
    lost: Dict[str, int] = field(default_factory=dict)     # frames missing by the alive counter
    other: int = 0       # frames of other IDs (reference, status, foreign traffic)
    error_frames: int = 0

    def drop(self, what: str) -> None:
        self.dropped[what] = self.dropped.get(what, 0) + 1

    def as_dict(self) -> Dict[str, Any]:
        return {"sensor_ok": self.sensor_ok, "valve_ok": self.valve_ok, "dropped": dict(self.dropped),
                "lost": dict(self.lost), "other": self.other, "error_frames": self.error_frames}


@dataclass
class Record:
    """One log on the tick grid (SI units); see the module text."""
    name: str
    x1: np.ndarray          # [m], NaN: no valid sensor frame for the tick
    p: np.ndarray           # [Pa] absolute
    cmd: np.ndarray         # uint8, bit 0 supply, bit 1 exhaust
    cmd_known: np.ndarray   # bool
    sha256: str = ""
    kind: str = "can"       # "can" or "run"
    frames: Optional[FrameCounts] = None
    period: float = PERIOD

    def __len__(self) -> int:
        return int(self.x1.size)

    @property
    def duration_s(self) -> float:
        return len(self) * self.period

    @property
    def t(self) -> np.ndarray:
        return np.arange(len(self)) * self.period


def _sha256(path: str) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def _counter_step(prev: Optional[int], now: int) -> int:
    """Frames lost between two alive counters 0..14 (0 when consecutive or the first)."""
    if prev is None:
        return 0
    return (now - prev - 1) % 15


@dataclass
class Frames:
    """A log's frames as columns, in log order (the sender's own echoes left out)."""
    ts: np.ndarray          # [s]
    can_id: np.ndarray      # int64, without the flag bits
    extended: np.ndarray    # bool
    error: np.ndarray       # bool: an error frame
    dlc: np.ndarray         # uint8
    data: np.ndarray        # (n, 8) uint8, zero padded

    def __len__(self) -> int:
        return int(self.ts.size)


def frames_from_messages(messages: Sequence[Any]) -> Frames:
    """python-can messages as :class:`Frames` (echoes of the sender's own frames skipped)."""
    from ..replay import skip_echoes
    msgs = skip_echoes(messages)
    n = len(msgs)
    data = bytearray(8 * n)
    dlc = np.zeros(n, np.uint8)
    for i, m in enumerate(msgs):
        d = bytes(m.data) if m.data is not None else b""
        if len(d) > 8:
            raise ValueError("a classic CAN frame has at most 8 data bytes")
        data[8 * i:8 * i + len(d)] = d
        dlc[i] = len(d)
    return Frames(ts=np.array([float(m.timestamp) for m in msgs], float),
                  can_id=np.array([int(m.arbitration_id) for m in msgs], np.int64),
                  extended=np.array([bool(m.is_extended_id) for m in msgs], bool),
                  error=np.array([bool(m.is_error_frame) for m in msgs], bool),
                  dlc=dlc, data=np.frombuffer(bytes(data), np.uint8).reshape(n, 8))


_CAN_ERR_FLAG, _CAN_ERR_BUSERROR = 0x20000000, 0x00000080


def candump_frames(path: str) -> Optional[Frames]:
    """The frames of a candump -L file of classic data frames without direction flags, read as
    python-can's CanutilsLogReader reads them, 3-4x faster (a bench's 120 s log is 240 000 lines:
    0.45 s CPU here, 1.6-2.1 s in python-can's reader, of a calibration's 8-11 s). None for
    anything else in it (remote or FD frames, direction flags, not candump -L): python-can
    reads that."""
    ts: List[float] = []
    ids: List[int] = []
    lens: List[int] = []
    data = bytearray()
    try:
        with open(path, "r", encoding="ascii") as f:
            for line in f:
                parts = line.split()
                if not parts:
                    continue
                if len(parts) != 3 or parts[0][0] != "(" or parts[0][-1] != ")":
                    return None
                cid, sep, hexdata = parts[2].partition("#")
                if not sep or len(hexdata) > 16 or len(hexdata) % 2 or hexdata[:1] in ("#", "R", "r"):
                    return None
                d = bytes.fromhex(hexdata)
                ts.append(float(parts[0][1:-1]))
                ids.append(int(cid, 16) | (1 << 40 if len(cid) > 3 else 0))  # bit 40: extended
                lens.append(len(d))
                data += d.ljust(8, b"\0")
    except (ValueError, UnicodeDecodeError, IndexError):
        return None
    raw = np.array(ids, np.int64)
    ext = (raw >> 40).astype(bool)
    raw &= (1 << 40) - 1
    err = ((raw & _CAN_ERR_FLAG) != 0) & ((raw & _CAN_ERR_BUSERROR) != 0)
    return Frames(ts=np.array(ts, float), can_id=np.where(err, 0, raw & 0x1FFFFFFF), extended=ext & ~err,
                  error=err, dlc=np.array(lens, np.uint8),
                  data=np.frombuffer(bytes(data), np.uint8).reshape(len(ts), 8))


def record_from_messages(messages: Sequence[Any], name: str = "log", ids: Any = None,
                         profile: Any = None) -> Record:
    """A :class:`Record` from python-can messages in log order (see the module text)."""
    return record_from_frames(frames_from_messages(messages), name, ids, profile)


def record_from_frames(fr: Frames, name: str = "log", ids: Any = None, profile: Any = None) -> Record:
    """A :class:`Record` from a log's :class:`Frames` (see the module text)."""
    canc, node = _core.can, _core.node
    ids = ids if ids is not None else node.CanIds()
    profile = profile if profile is not None else canc.E2EProfile.CLUTCHCTL
    counts = FrameCounts()
    ok = int(canc.DecodeStatus.OK)
    status_name = {int(v): k.lower() for k, v in canc.DecodeStatus.__members__.items()}
    counts.error_frames = int(fr.error.sum())
    is_sensor = ~fr.error & ~fr.extended & (fr.can_id == ids.sensor)
    is_valve = ~fr.error & ~fr.extended & (fr.can_id == ids.valve_cmd)
    counts.other = int(np.sum(~fr.error & ~is_sensor & ~is_valve))
    # Every frame of the two kinds decoded at once in C++ (the same decode() clutchd runs).
    sens = canc.decode_sensor_many(fr.data[is_sensor], fr.dlc[is_sensor], profile)
    valv = canc.decode_valve_cmd_many(fr.data[is_valve], fr.dlc[is_valve], profile)
    kind = np.zeros(len(fr), np.int8)
    kind[is_sensor], kind[is_valve] = 1, 2
    row = np.zeros(len(fr), np.int64)
    row[is_sensor] = np.arange(int(is_sensor.sum()))
    row[is_valve] = np.arange(int(is_valve.sum()))
    s_st, s_x, s_p, s_c = (sens[k].tolist() for k in ("status", "x1_m", "p_pa", "counter"))
    v_st, v_s, v_e, v_c = (valv[k].tolist() for k in ("status", "supply", "exhaust", "counter"))
    xs: List[float] = []
    ps: List[float] = []
    cmds: List[int] = []
    known: List[bool] = []
    # The tick grid: tick k of the latest sensor frame and its time; a frame's tick is counted
    # from it in whole periods (jitter below half a period is the next tick).
    last_k, last_ts = -1, 0.0
    last_ctr: Dict[str, Optional[int]] = {"sensor": None, "valve": None}

    def grow(k: int) -> None:  # ticks up to k exist; new ones unknown (never interpolated)
        if len(xs) <= k:
            add = k + 1 - len(xs)
            xs.extend([math.nan] * add)
            ps.extend([math.nan] * add)
            cmds.extend([0] * add)
            known.extend([False] * add)

    for kd, r, ts in zip(kind.tolist(), row.tolist(), fr.ts.tolist()):
        if kd == 1:
            st = s_st[r]
            if st != ok:
                counts.drop(f"sensor {status_name[st]}")
                continue
            x1, p = s_x[r], s_p[r]
            if not (math.isfinite(x1) and math.isfinite(p)):
                counts.drop("sensor not finite")
                continue
            ctr = int(s_c[r])
            lost = _counter_step(last_ctr["sensor"], ctr)
            if lost == 14:  # the same counter again: a repeated frame, not a new sample
                counts.drop("sensor repeated")
                continue
            if lost:
                counts.lost["sensor"] = counts.lost.get("sensor", 0) + lost
            last_ctr["sensor"] = ctr
            k = 0 if last_k < 0 else last_k + max(1, int(round((ts - last_ts) / PERIOD)))
            grow(k)
            xs[k], ps[k] = x1, p
            last_k, last_ts = k, ts
            counts.sensor_ok += 1
        elif kd == 2:
            st = v_st[r]
            if st != ok:
                counts.drop(f"valve {status_name[st]}")
                continue
            ctr = int(v_c[r])
            lost = _counter_step(last_ctr["valve"], ctr)
            if lost and lost != 14:
                counts.lost["valve"] = counts.lost.get("valve", 0) + lost
            last_ctr["valve"] = ctr
            counts.valve_ok += 1
            if last_k < 0:  # a command before the first sensor frame has no tick
                continue
            # The period it was sent in: the latest sensor frame's, or a later one whose sensor
            # frame was lost (the command then holds over that tick, not the one before it).
            k = last_k + max(0, int(math.floor((ts - last_ts) / PERIOD + 0.02)))
            grow(k)
            cmds[k], known[k] = int(bool(v_s[r])) | int(bool(v_e[r])) << 1, True
    return Record(name=name, x1=np.asarray(xs, float), p=np.asarray(ps, float),
                  cmd=np.asarray(cmds, np.uint8), cmd_known=np.asarray(known, bool), frames=counts)


def _run_columns(path: str) -> Dict[str, np.ndarray]:
    suffix = os.path.splitext(path)[1].lower()
    if suffix == ".npz":
        with np.load(path, allow_pickle=False) as z:
            return {k: np.asarray(z[k]) for k in z.files if k != "meta_json"}
    if suffix == ".csv":
        with open(path, "r", encoding="utf-8") as f:
            header = f.readline().strip().split(",")
        names = [h.split("[", 1)[0].strip() for h in header]
        if "x1_meas" not in names:
            raise CalibrationInputError(f"{path}: not a run file of `clutchctl simulate --csv` (no x1_meas "
                                        "column) nor a python-can CSV log")
        data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
        if data.shape[1] != len(names):
            raise CalibrationInputError(f"{path}: {data.shape[1]} columns but {len(names)} header names")
        return {n: data[:, i] for i, n in enumerate(names)}
    if suffix == ".parquet":
        from .._extras import require
        pd = require("pandas", "reading a parquet run file")
        df = pd.read_parquet(path)
        cols = {c: df[c].to_numpy() for c in df.columns}
        cols["t"] = df.index.to_numpy()
        return cols
    raise CalibrationInputError(f"{path}: not a run file ({', '.join(RUN_SUFFIXES)})")


def record_from_run(columns: Any, name: str = "run") -> Record:
    """A :class:`Record` from a run's columns (a :class:`clutchctl.Run` or a dict): the measured
    ``x1_meas`` [m], ``p_meas`` [Pa] and the commands ``supply_cmd``, ``exhaust_cmd``."""
    need = ("x1_meas", "p_meas", "supply_cmd", "exhaust_cmd")
    keys = set(columns.keys())
    missing = [n for n in need if n not in keys]
    if missing:
        raise CalibrationInputError(f"{name}: a run file needs the columns {', '.join(need)}; "
                                    f"missing {', '.join(missing)}")
    x1 = np.asarray(columns["x1_meas"], float)
    p = np.asarray(columns["p_meas"], float)
    s = np.asarray(columns["supply_cmd"], float)
    e = np.asarray(columns["exhaust_cmd"], float)
    bad_cmd = ~(np.isin(s, (0, 1)) & np.isin(e, (0, 1))) | ((s == 1) & (e == 1))
    cmd = (np.where(bad_cmd, 0, s).astype(np.uint8) | (np.where(bad_cmd, 0, e).astype(np.uint8) << 1))
    finite = np.isfinite(x1) & np.isfinite(p)
    return Record(name=name, x1=np.where(finite, x1, np.nan), p=np.where(finite, p, np.nan),
                  cmd=cmd.astype(np.uint8), cmd_known=~bad_cmd, kind="run")


def load_record(source: Union[str, os.PathLike, Any]) -> Record:
    """A :class:`Record` from a CAN log path, a run file path, or a :class:`clutchctl.Run`.
    :class:`CalibrationInputError` for anything unusable, with one line saying why."""
    if not isinstance(source, (str, os.PathLike)):
        if hasattr(source, "keys"):
            return record_from_run(source, name=getattr(source, "name", "run"))
        raise CalibrationInputError(f"cannot calibrate from {type(source).__name__}: give log or run file "
                                    "paths, or clutchctl.Run objects")
    path = os.fspath(source)
    if not os.path.isfile(path):
        raise CalibrationInputError(f"{path}: no such file")
    name = os.path.basename(path)
    suffix = os.path.splitext(path)[1].lower()
    try:
        if suffix in RUN_SUFFIXES and not _looks_like_can_csv(path):
            rec = record_from_run(_run_columns(path), name=name)
            rec.kind = "run"
        else:
            fast = candump_frames(path) if not path.lower().endswith(".gz") else None
            if fast is not None and len(fast):
                rec = record_from_frames(fast, name=name)
            else:
                from ..replay import read_log
                rec = record_from_messages(read_log(path), name=name)
    except CalibrationInputError:
        raise
    except (ValueError, OSError, KeyError) as e:
        raise CalibrationInputError(f"{path}: {e}") from None
    rec.sha256 = _sha256(path)
    return rec


def _looks_like_can_csv(path: str) -> bool:
    """python-can's CSV log (header 'timestamp,arbitration_id,...') rather than a run file."""
    if not path.lower().endswith(".csv"):
        return False
    with open(path, "r", encoding="utf-8", errors="replace") as f:
        return f.readline().lower().startswith("timestamp,arbitration_id")
