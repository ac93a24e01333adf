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


def record_from_messages(messages: Sequence[Any], name: str = "log", ids: Any = None,
                         profile: Any = None) -> Record:
    """A :class:`Record` from python-can messages in log order (see the module text)."""
    from ..replay import skip_echoes
    canc, node = _core.can, _core.node
    ids = ids if ids is not None else node.CanIds()
    profile = profile if profile is not None else canc.E2EProfile.CLUTCHCTL
    counts = FrameCounts()
    ok = canc.DecodeStatus.OK
    xs: List[float] = []
    ps: List[float] = []
    cmds: List[int] = []
    known: List[bool] = []
    # The tick grid: tick k of the latest sensor frame and its time; a frame's tick is counted
    # from it in whole periods (jitter below half a period is the next tick).
    last_k, last_ts = -1, 0.0
    last_ctr: Dict[str, Optional[int]] = {"sensor": None, "valve": None}

    def grow(k: int) -> None:  # ticks up to k exist; new ones unknown (never interpolated)
        while len(xs) <= k:
            xs.append(math.nan)
            ps.append(math.nan)
            cmds.append(0)
            known.append(False)

    for m in skip_echoes(messages):
        if m.is_error_frame:
            counts.error_frames += 1
            continue
        if m.is_extended_id or m.arbitration_id not in (ids.sensor, ids.valve_cmd):
            counts.other += 1
            continue
        data = bytes(m.data)
        ts = float(m.timestamp)
        if m.arbitration_id == ids.sensor:
            st, f = canc.decode_sensor(data, None, profile)
            if st != ok:
                counts.drop(f"sensor {st.name.lower()}")
                continue
            if not (math.isfinite(f.x1_m) and math.isfinite(f.p_pa)):
                counts.drop("sensor not finite")
                continue
            lost = _counter_step(last_ctr["sensor"], int(f.counter))
            if lost == 14:  # the same counter again: a repeated frame, not a new sample
                counts.drop("sensor repeated")
                continue
            if lost:
                counts.lost["sensor"] = counts.lost.get("sensor", 0) + lost
            last_ctr["sensor"] = int(f.counter)
            k = 0 if last_k < 0 else last_k + max(1, int(round((ts - last_ts) / PERIOD)))
            grow(k)
            xs[k], ps[k] = f.x1_m, f.p_pa
            last_k, last_ts = k, ts
            counts.sensor_ok += 1
        else:
            st, f = canc.decode_valve_cmd(data, None, profile)
            if st != ok:
                counts.drop(f"valve {st.name.lower()}")
                continue
            lost = _counter_step(last_ctr["valve"], int(f.counter))
            if lost and lost != 14:
                counts.lost["valve"] = counts.lost.get("valve", 0) + lost
            last_ctr["valve"] = int(f.counter)
            counts.valve_ok += 1
            if last_k < 0:  # a command before the first sensor frame has no tick
                continue
            # The period it was sent in: the latest sensor frame's, or a later one whose sensor
            # frame was lost (the command then holds over that tick, not the one before it).
            k = last_k + max(0, int(math.floor((ts - last_ts) / PERIOD + 0.02)))
            grow(k)
            cmds[k], known[k] = int(bool(f.supply)) | int(bool(f.exhaust)) << 1, True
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
