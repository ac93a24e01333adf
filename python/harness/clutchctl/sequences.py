"""Reference sequences at the 1 ms controller period, in metres.

Built in: the benchmark clutch sequence, a reconstruction of Fig. 2 of the paper (the figure did
not survive the text extraction; see docs/EQUATIONS.md), 4.5 s, played twice for the
9 s runs of Figs. 5-7.

User sequences come from Python lists (:func:`from_steps`, :func:`from_points`, metres) or from
files (:func:`load`, millimetres, since that is how people write positions). Two kinds:

* steps: a piecewise-constant reference, each row holding its position until its end time;
* points: a piecewise-linear profile through (time, position) points; a repeated time makes a
  jump; the first position is held from t = 0 to the first point; the run ends at the last point.

CSV (header row required, units in the column names, ``#`` comments and blank lines skipped)::

    t_end_s,ref_mm          time_s,position_mm
    0.5,0                   0,0
    1.5,16                  0.5,0
    2.0,10                  0.8,16

Time columns: ``t_end_s`` / ``t_end_ms`` / ``until_s`` / ``until_ms`` (steps) or ``time_s`` /
``time_ms`` / ``t_s`` / ``t_ms`` (points). Position columns: ``ref_mm`` / ``position_mm`` /
``x1_mm`` (or ``..._m`` in metres). TOML::

    name = "my sequence"        # optional label
    [[step]]                    # or [[point]] with time_s / position_mm
    until_s = 0.5
    ref_mm = 0

A bad file raises :class:`SequenceError` (a ValueError) naming the file and the line. Files are
at most :data:`MAX_FILE_BYTES` (16 MiB) and a sequence, from a file, a list or repeated, lasts at
most :data:`MAX_DURATION_S` (600 s, 600 000 samples at 1 ms; a run logs some 30 signals per
sample).

:func:`smooth` turns the steps of a reference into smooth clutch-release ramps (raised cosine or
quintic, of a given duration or stretched to a rate / acceleration limit); the paper remarks that
the step reference "should in practice be a smoother curve".
"""
from __future__ import annotations

import csv
import math
import os
import re
from dataclasses import dataclass
from typing import Callable, Dict, Iterable, List, Optional, Sequence as Seq, Tuple, Union

import numpy as np

from .sim import PERIOD

X1_MAX = 0.025   # [m] stroke; the reference must stay within [0, X1_MAX]
# Bounds on what a sequence may cost: a longer one is a typo (t_end_s = 1e12) or not a clutch
# sequence, and would exhaust memory before it ran.
MAX_DURATION_S = 600.0
MAX_FILE_BYTES = 16 * 1024 * 1024
MAX_SAMPLES = int(round(MAX_DURATION_S / PERIOD))

# The benchmark clutch sequence: a reconstruction of Fig. 2 (the figure did not survive the
# text extraction; see docs/EQUATIONS.md). (end time [s], reference [m]).
FIG2_RECONSTRUCTION: Tuple[Tuple[float, float], ...] = (
    (0.5, 0.0), (1.5, 16e-3), (2.0, 10e-3), (2.5, 7e-3), (3.5, 5e-3), (4.0, 4e-3), (4.5, 0.0),
)
FIG2_LABEL = "benchmark clutch sequence (reconstruction of Fig. 2)"

PathLike = Union[str, "os.PathLike[str]"]


class SequenceError(ValueError):
    """A bad sequence file or list; the message names the file and the line."""

    def __init__(self, message: str, path: Optional[PathLike] = None, line: Optional[int] = None) -> None:
        where = ""
        if path is not None:
            where = f"{os.fspath(path)}:{line}: " if line is not None else f"{os.fspath(path)}: "
        super().__init__(where + message)
        self.path = None if path is None else os.fspath(path)
        self.line = line


@dataclass
class Sequence:
    """A reference ready to run: ``ref`` [m] at ``period``, a ``label`` for tables and plots, and
    the (end time [s], position [m]) ``steps`` it came from, when it is a step sequence."""
    ref: np.ndarray
    label: str
    steps: Optional[Tuple[Tuple[float, float], ...]] = None
    period: float = PERIOD

    @property
    def duration(self) -> float:
        return len(self.ref) * self.period

    def __len__(self) -> int:
        return len(self.ref)


# ---------------------------------------------------------------------------------------------
# From Python lists (SI units)

def _check_positions(values: np.ndarray, what: str) -> None:
    bad = ~np.isfinite(values) | (values < 0) | (values > X1_MAX)
    if bad.any():
        i = int(np.argmax(bad))
        raise SequenceError(f"{what} {i}: position {float(values[i])!r} m is outside [0, {X1_MAX}] m "
                            "(positions are in metres)")


def _check_duration(seconds: float, period: float = PERIOD, what: str = "the sequence",
                    path: Optional[PathLike] = None, line: Optional[int] = None) -> None:
    if seconds > MAX_DURATION_S or seconds > MAX_SAMPLES * period:
        samples = seconds / period if period > 0 else math.inf
        raise SequenceError(f"{what} lasts {seconds:g} s ({samples:.6g} samples): at most "
                            f"{MAX_DURATION_S:g} s and {MAX_SAMPLES} samples are supported", path, line)


def from_steps(steps: Iterable[Seq[float]], period: float = PERIOD, *, limit: bool = True) -> np.ndarray:
    """Piecewise-constant reference from (end time [s], position [m]) pairs, sampled every
    ``period``; sample k holds the value of the dwell that contains t = k * period. limit=False
    lifts the 600 s limit on user sequences (a program's own long reference: the evaluation
    matrix's 20-minute wear cells)."""
    steps = [(float(t), float(r)) for t, r in steps]
    if not steps:
        raise SequenceError("a sequence needs at least one step")
    ends = np.array([t for t, _ in steps])
    _check_positions(np.array([r for _, r in steps]), "step")
    if not np.all(np.isfinite(ends)):
        raise SequenceError("step end times must be finite")
    if limit:
        _check_duration(float(ends.max()), period)
    k_end = np.round(ends / period).astype(int)
    if k_end[0] <= 0 or np.any(np.diff(k_end) <= 0):
        raise SequenceError(f"step end times must be increasing, at least one period ({period} s) apart, "
                            "and the first one positive")
    out = np.empty(int(k_end[-1]))
    start = 0
    for k, (_, r) in zip(k_end, steps):
        out[start:k] = r
        start = k
    return out


def from_points(points: Iterable[Seq[float]], period: float = PERIOD) -> np.ndarray:
    """Piecewise-linear reference through (time [s], position [m]) points, sampled every
    ``period``. Times must not decrease; a repeated time is a jump (the later point wins from that
    instant on). The first position holds from t = 0; the run ends at the last time."""
    pts = [(float(t), float(x)) for t, x in points]
    if len(pts) < 1:
        raise SequenceError("a profile needs at least one point")
    times = np.array([t for t, _ in pts])
    pos = np.array([x for _, x in pts])
    _check_positions(pos, "point")
    if not np.all(np.isfinite(times)) or times[0] < 0 or np.any(np.diff(times) < 0):
        raise SequenceError("point times must be finite, non-negative and not decreasing")
    _check_duration(float(times[-1]), period, "the profile")
    n = int(round(times[-1] / period))
    if n <= 0:
        raise SequenceError(f"a profile must last at least one period ({period} s)")
    t = np.arange(n) * period
    # Last point at or before t (side='right' picks the later of two points at the same time).
    i = np.clip(np.searchsorted(times, t, side="right") - 1, 0, len(times) - 1)
    j = np.minimum(i + 1, len(times) - 1)
    span = times[j] - times[i]
    frac = np.where(span > 0, (t - times[i]) / np.where(span > 0, span, 1.0), 0.0)
    frac = np.where(t < times[0], 0.0, np.clip(frac, 0.0, 1.0))
    return pos[i] + frac * (pos[j] - pos[i])


def to_steps(reference: Seq[float], period: float = PERIOD) -> Tuple[Tuple[float, float], ...]:
    """The (end time [s], position [m]) steps of a piecewise-constant reference (inverse of
    :func:`from_steps`)."""
    ref = np.asarray(reference, dtype=float)
    if ref.ndim != 1 or ref.size == 0:
        raise SequenceError("reference must be a non-empty 1-D array")
    ends = np.concatenate((np.flatnonzero(np.diff(ref) != 0) + 1, [ref.size]))
    return tuple((round(float(k * period), 9), float(ref[k - 1])) for k in ends)


def benchmark(repeats: int = 2) -> np.ndarray:
    """The benchmark clutch sequence (a reconstruction of Fig. 2), played ``repeats`` times:
    repeats=1 is the 4.5 s sequence, repeats=2 (default) the 9 s run of Figs. 5-7."""
    if int(repeats) < 1:
        raise SequenceError(f"repeats must be at least 1, got {repeats!r}")
    _check_duration(FIG2_RECONSTRUCTION[-1][0] * int(repeats), what=f"the benchmark x{int(repeats)}")
    one = from_steps(FIG2_RECONSTRUCTION)
    return np.tile(one, int(repeats))


def repeat(seq: Sequence, repeats: int) -> Sequence:
    """``seq`` played ``repeats`` times in a row."""
    if int(repeats) < 1:
        raise SequenceError(f"repeats must be at least 1, got {repeats!r}")
    if int(repeats) == 1:
        return seq
    _check_duration(seq.duration * int(repeats), seq.period, f"{seq.label} x{int(repeats)}")
    steps = None
    if seq.steps is not None:
        d = seq.duration
        steps = tuple((round(t + i * d, 9), r) for i in range(int(repeats)) for t, r in seq.steps)
    return Sequence(np.tile(seq.ref, int(repeats)), f"{seq.label} x{int(repeats)}", steps, seq.period)


# Built-in sequences by name: factory(repeats) -> Sequence. Default repeats in DEFAULT_REPEATS.
def _bench(repeats: int) -> Sequence:
    one = Sequence(from_steps(FIG2_RECONSTRUCTION), FIG2_LABEL, FIG2_RECONSTRUCTION)
    return repeat(one, repeats)


BUILTIN: Dict[str, Callable[[int], Sequence]] = {"benchmark": _bench}
DEFAULT_REPEATS = {"benchmark": 2}


def builtin(name: str, repeats: Optional[int] = None) -> Sequence:
    """A built-in sequence by name ('benchmark': the reconstruction of Fig. 2, played twice by
    default as in Figs. 5-7)."""
    if name not in BUILTIN:
        raise SequenceError(f"unknown sequence {name!r}: built-in sequences are {', '.join(sorted(BUILTIN))}, "
                            "or give a .csv or .toml file")
    return BUILTIN[name](DEFAULT_REPEATS.get(name, 1) if repeats is None else int(repeats))


# ---------------------------------------------------------------------------------------------
# Files (millimetres at this edge)

# Unit conversions divide (by 1000 for mm and ms): the nearest double to what the user wrote,
# so '5' mm is exactly 5e-3.
_TIME_COLS = {  # name -> (kind, divisor to s)
    "t_end_s": ("steps", 1.0), "t_end_ms": ("steps", 1e3),
    "until_s": ("steps", 1.0), "until_ms": ("steps", 1e3),
    "time_s": ("points", 1.0), "time_ms": ("points", 1e3),
    "t_s": ("points", 1.0), "t_ms": ("points", 1e3),
}
_POS_COLS = {"ref_mm": 1e3, "position_mm": 1e3, "x1_mm": 1e3,  # name -> divisor to m
             "ref_m": 1.0, "position_m": 1.0, "x1_m": 1.0}


def _columns_help() -> str:
    return (f"time column one of {', '.join(_TIME_COLS)}; position column one of {', '.join(_POS_COLS)}")


def _rows_to_sequence(rows: List[Tuple[int, float, float]], kind: str, path: PathLike,
                      label: str, period: float) -> Sequence:
    """rows: (line, time [s], position [m]). Checks each row so the error names its line."""
    if not rows:
        raise SequenceError(f"no {'steps' if kind == 'steps' else 'points'} in the file", path)
    prev_t, prev_k = None, 0
    for line, t, x in rows:
        # No tolerance: from_steps/from_points refuse anything above X1_MAX (25 mm / 1e3 is exactly
        # X1_MAX), and the file's own message, with its line, must be the one the user sees.
        if not math.isfinite(x) or x < 0 or x > X1_MAX:
            raise SequenceError(f"position {x * 1e3:.12g} mm is outside [0, {X1_MAX * 1e3:g}] mm", path, line)
        if not math.isfinite(t) or t < 0:
            raise SequenceError(f"time {t:g} s must be finite and not negative", path, line)
        _check_duration(t, period, "the sequence", path, line)
        if kind == "steps":
            k = int(round(t / period))
            if k <= prev_k:
                raise SequenceError(f"end time {t:g} s must be at least one period ({period * 1e3:g} ms) "
                                    f"after the previous one ({0 if prev_t is None else prev_t:g} s)",
                                    path, line)
            prev_k = k
        elif prev_t is not None and t < prev_t:
            raise SequenceError(f"time {t:g} s is before the previous point ({prev_t:g} s)", path, line)
        prev_t = t
    pairs = [(t, x) for _, t, x in rows]
    if kind == "steps":
        return Sequence(from_steps(pairs, period), label, tuple(pairs), period)
    if int(round(rows[-1][1] / period)) <= 0:
        raise SequenceError(f"the profile must last at least one period ({period} s)", path, rows[-1][0])
    return Sequence(from_points(pairs, period), label, None, period)


# A plain ASCII decimal (3, -0.5, .5, 1e-3): float() alone also takes other scripts' digits
# ("\u0665", "\uff15"), '_' separators ("1_0") and nan / inf, none of which a sequence file means.
_DECIMAL = re.compile(r"[+-]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")


def _number(text: str, path: PathLike, line: int, col: str) -> float:
    plain = text.strip(" \t\r")
    if not _DECIMAL.fullmatch(plain):
        raise SequenceError(f"{col}: {text.strip()!r} is not a number (plain ASCII decimals only)",
                            path, line)
    return float(plain)


def _read_text(path: PathLike) -> str:
    """The file as UTF-8 text, at most MAX_FILE_BYTES (read so, /dev/zero included)."""
    with open(path, "rb") as f:
        raw = f.read(MAX_FILE_BYTES + 1)
    if len(raw) > MAX_FILE_BYTES:
        raise SequenceError(f"larger than {MAX_FILE_BYTES} bytes: not a sequence file (at most "
                            f"{MAX_DURATION_S:g} s of steps or points)", path)
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as e:
        line = raw[:e.start].count(b"\n") + 1
        raise SequenceError(f"not UTF-8 text (byte 0x{raw[e.start]:02x})", path, line) from None


def load_csv(path: PathLike, period: float = PERIOD) -> Sequence:
    """A step or point sequence from a CSV file (see the module docstring for the format)."""
    text = _read_text(path)
    header = None
    kind = tcol = pcol = None
    tfac = pfac = 1.0
    rows: List[Tuple[int, float, float]] = []
    for line_no, line in enumerate(text.splitlines(), start=1):
        stripped = line.strip()
        if not stripped or stripped.startswith("#"):
            continue
        try:
            fields = [c.strip() for c in next(csv.reader([line]))]
        except csv.Error as e:  # a field above csv's size limit, ...
            raise SequenceError(f"not valid CSV: {e}", path, line_no) from None
        if header is None:
            header = [c.lower() for c in fields]
            times = [c for c in header if c in _TIME_COLS]
            poss = [c for c in header if c in _POS_COLS]
            if len(times) != 1 or len(poss) != 1:
                if all(re.fullmatch(r"[-+0-9.eE]+", c) for c in fields):
                    raise SequenceError("the first row must be a header with units, e.g. "
                                        "'t_end_s,ref_mm' or 'time_s,position_mm'", path, line_no)
                raise SequenceError(f"header {','.join(fields)!r} needs exactly one time and one position "
                                    f"column ({_columns_help()})", path, line_no)
            tcol, pcol = header.index(times[0]), header.index(poss[0])
            kind, tfac = _TIME_COLS[times[0]]
            pfac = _POS_COLS[poss[0]]
            continue
        if len(fields) != len(header):
            raise SequenceError(f"{len(fields)} fields, the header has {len(header)}", path, line_no)
        t = _number(fields[tcol], path, line_no, header[tcol]) / tfac
        x = _number(fields[pcol], path, line_no, header[pcol]) / pfac
        rows.append((line_no, t, x))
    if header is None:
        raise SequenceError("empty file: expected a header such as 't_end_s,ref_mm' and rows", path)
    return _rows_to_sequence(rows, kind, path, _label_of(path), period)


def _toml_module():
    try:
        import tomllib  # Python >= 3.11
        return tomllib
    except ModuleNotFoundError:
        try:
            import tomli  # the same parser, for Python 3.9 / 3.10
            return tomli
        except ModuleNotFoundError:
            return None


class _TomlLines:
    """The lines of each ``[[table]]`` header and of the keys under it, found in one pass over
    the text (tomllib gives no positions for values). Looking them up again per table was
    quadratic: 4000 steps took 85 s."""

    _KEY = re.compile(r"\s*([A-Za-z0-9_-]+)\s*=")

    def __init__(self, text: str, table: str) -> None:
        header = re.compile(rf"\s*\[\[\s*{re.escape(table)}\s*\]\]")
        self.tables: List[Tuple[int, Dict[str, int]]] = []  # (header line, {key: line})
        keys: Optional[Dict[str, int]] = None
        for i, l in enumerate(text.splitlines(), start=1):
            if header.match(l):
                keys = {}
                self.tables.append((i, keys))
            elif l.lstrip().startswith("["):
                keys = None  # another table: its keys are not ours
            elif keys is not None:
                m = self._KEY.match(l)
                if m and m.group(1) not in keys:
                    keys[m.group(1)] = i

    def line(self, index: int, key: Optional[str] = None) -> Optional[int]:
        """The line of ``key`` in the index-th table (of its header when key is None or absent)."""
        if index >= len(self.tables):
            return None
        start, keys = self.tables[index]
        return start if key is None else keys.get(key, start)


def load_toml(path: PathLike, period: float = PERIOD) -> Sequence:
    """A step or point sequence from a TOML file: ``[[step]]`` tables with ``until_s`` (or
    ``t_end_s`` / ``..._ms``) and ``ref_mm`` (or ``position_mm`` / ``..._m``), or ``[[point]]``
    tables with ``time_s`` and ``position_mm``; optional top-level ``name``."""
    toml = _toml_module()
    if toml is None:
        raise SequenceError("reading TOML needs Python 3.11 or the 'tomli' package", path)
    text = _read_text(path)
    try:
        doc = toml.loads(text)
    except toml.TOMLDecodeError as e:
        m = re.search(r"at line (\d+)", str(e))
        msg = re.sub(r"\s*\(at line \d+, column \d+\)", "", str(e))
        raise SequenceError(f"not valid TOML: {msg}", path, int(m.group(1)) if m else None) from None
    except RecursionError:  # tomllib recurses once per level of nested arrays / inline tables
        raise SequenceError("not valid TOML for a sequence: arrays or tables nested too deeply", path) from None
    tables = [k for k in ("step", "point") if k in doc]
    unknown = sorted(set(doc) - {"step", "point", "name"})
    if unknown:
        raise SequenceError(f"unknown key {unknown[0]!r}: expected [[step]] or [[point]] tables and "
                            "an optional name", path)
    if len(tables) != 1:
        raise SequenceError("expected either [[step]] tables (until_s, ref_mm) or [[point]] tables "
                            "(time_s, position_mm)" + (", not both" if len(tables) == 2 else ""), path)
    table = tables[0]
    kind = "steps" if table == "step" else "points"
    items = doc[table]
    if not isinstance(items, list):
        raise SequenceError(f"{table} must be an array of tables: write [[{table}]]", path)
    lines = _TomlLines(text, table)
    rows: List[Tuple[int, float, float]] = []
    for i, item in enumerate(items):
        line = lines.line(i)
        if not isinstance(item, dict):
            raise SequenceError(f"{table} {i + 1} must be a table", path, line)
        times = [k for k in item if k in _TIME_COLS and _TIME_COLS[k][0] == kind]
        poss = [k for k in item if k in _POS_COLS]
        extra = [k for k in item if k not in times and k not in poss]
        if extra:
            raise SequenceError(f"unknown key {extra[0]!r} in [[{table}]] ({_columns_help()})", path,
                                lines.line(i, extra[0]))
        if len(times) != 1 or len(poss) != 1:
            want = "until_s and ref_mm" if kind == "steps" else "time_s and position_mm"
            raise SequenceError(f"[[{table}]] needs exactly one time and one position, e.g. {want}", path, line)
        vals = []
        for key, fac in ((times[0], _TIME_COLS[times[0]][1]), (poss[0], _POS_COLS[poss[0]])):
            v = item[key]
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                raise SequenceError(f"{key}: {v!r} is not a number", path, lines.line(i, key))
            vals.append(float(v) / fac)
        rows.append((lines.line(i, poss[0]) if not (0 <= vals[1] <= X1_MAX)
                     else lines.line(i, times[0]), vals[0], vals[1]))
    name = doc.get("name")
    if name is not None and not isinstance(name, str):
        raise SequenceError("name must be a string", path)
    return _rows_to_sequence(rows, kind, path, name or _label_of(path), period)


def _label_of(path: PathLike) -> str:
    return f"sequence {os.path.basename(os.fspath(path))}"


def load(path: PathLike, period: float = PERIOD) -> Sequence:
    """A sequence from a .csv or .toml file (see the module docstring)."""
    suffix = os.path.splitext(os.fspath(path))[1].lower()
    if suffix == ".csv":
        return load_csv(path, period)
    if suffix == ".toml":
        return load_toml(path, period)
    raise SequenceError("sequence files must end in .csv or .toml", path)


def save(path: PathLike, steps: Iterable[Seq[float]], name: Optional[str] = None) -> None:
    """Writes (end time [s], position [m]) steps as a .csv (t_end_s,ref_mm) or .toml
    ([[step]] until_s, ref_mm) file that :func:`load` reads back."""
    steps = [(float(t), float(r)) for t, r in steps]
    from_steps(steps)  # same checks as loading
    suffix = os.path.splitext(os.fspath(path))[1].lower()
    # repr keeps every digit, so a round trip is exact.
    if suffix == ".csv":
        body = "".join(f"{t!r},{r * 1e3!r}\n" for t, r in steps)
        text = (f"# {name}\n" if name else "") + "t_end_s,ref_mm\n" + body
    elif suffix == ".toml":
        head = f'name = "{name}"\n\n' if name else ""
        text = head + "\n".join(f"[[step]]\nuntil_s = {t!r}\nref_mm = {r * 1e3!r}\n" for t, r in steps)
    else:
        raise SequenceError("sequence files must end in .csv or .toml", path)
    with open(path, "w", encoding="utf-8") as f:
        f.write(text)


# ---------------------------------------------------------------------------------------------
# Smooth clutch-release profiles

# Ramp shapes g(s), s in [0, 1], g(0) = 0, g(1) = 1, g' >= 0, with their peak slope and peak
# curvature (for a unit step in unit time), used to stretch a ramp to a rate / accel limit.
_SHAPES: Dict[str, Tuple[Callable[[np.ndarray], np.ndarray], float, float]] = {
    # raised cosine: zero velocity at both ends
    "cosine": (lambda s: 0.5 * (1.0 - np.cos(np.pi * s)), np.pi / 2, np.pi ** 2 / 2),
    # quintic: zero velocity and acceleration at both ends (jerk-limited feel)
    "quintic": (lambda s: s ** 3 * (10.0 - 15.0 * s + 6.0 * s * s), 1.875, 10.0 / math.sqrt(3.0)),
}
SHAPES = tuple(_SHAPES)


def smooth(reference: Seq[float], duration: float = 0.0, shape: str = "cosine", *,
           max_rate: Optional[float] = None, max_accel: Optional[float] = None,
           period: float = PERIOD) -> np.ndarray:
    """Replaces each step of a piecewise-constant reference [m] by a smooth monotone ramp that
    starts at the step instant and reaches the new value ``duration`` [s] later.

    shape: 'cosine' (raised cosine, zero velocity at the ends) or 'quintic' (10s^3-15s^4+6s^5,
    zero velocity and acceleration at the ends). max_rate [m/s] / max_accel [m/s^2] stretch the
    ramp of a step as much as needed to respect them. Each ramp lies between the old and the new
    value, so the result stays within the range of the input (and so within [0, 25] mm). A ramp
    that does not fit before the next step raises ValueError.
    """
    if shape not in _SHAPES:
        raise ValueError(f"smoothing shape must be one of {', '.join(SHAPES)}, got {shape!r}")
    g, peak_v, peak_a = _SHAPES[shape]
    for name, v in (("duration", duration), ("max_rate", max_rate), ("max_accel", max_accel)):
        if v is not None and (not math.isfinite(v) or v < 0 or (name != "duration" and v == 0)):
            raise ValueError(f"{name} must be {'>= 0' if name == 'duration' else '> 0'}, got {v!r}")
    ref = np.asarray(reference, dtype=float)
    if ref.ndim != 1 or ref.size == 0:
        raise ValueError("reference must be a non-empty 1-D array")
    out = ref.copy()
    edges = np.flatnonzero(np.diff(ref) != 0) + 1
    for i, k in enumerate(edges):
        a, b = ref[k - 1], ref[k]
        T = float(duration)
        if max_rate is not None:
            T = max(T, peak_v * abs(b - a) / max_rate)
        if max_accel is not None:
            T = max(T, math.sqrt(peak_a * abs(b - a) / max_accel))
        n = int(math.ceil(T / period - 1e-9))
        if n <= 1:
            continue
        stop = edges[i + 1] if i + 1 < len(edges) else ref.size
        if k + n > stop:
            raise ValueError(f"a {n * period:.3f} s ramp from {a * 1e3:g} to {b * 1e3:g} mm at "
                             f"t = {k * period:.3f} s does not fit in its {(stop - k) * period:.3f} s dwell; "
                             "use a shorter ramp or looser limits")
        # Sample j of the ramp is g((j+1)/n): the last sample is the new value exactly.
        out[k:k + n] = a + (b - a) * g(np.arange(1, n + 1) / n)
    return out
