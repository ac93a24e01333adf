"""Regression against reference ("golden") trajectories.

A fixed matrix of eight runs of the 9 s benchmark (valveset 1/2 x controller II/III x the paper
plant / the realistic-valve plant) is stored in ``tests/data/golden``, every logged signal of
every run, losslessly. The test suite re-runs the matrix and compares every signal; a change of
the controller, the plant or the sequence shows up as a readable account of what moved::

    vs1-II-paper: 24 signals differ (in order of first difference; the first is nearest the cause)
      x3_err: first differs at t=0.500 s, max |diff| 2.1 J at t=6.519 s (7000 of 9000 samples; ...)
      x1: first differs at t=0.501 s, max |diff| 0.411 mm at t=6.020 s (8499 of 9000 samples; ...)
      w: 14 samples differ, first at t=2.503 s (golden 0, now +1)

Check by hand after a change (exit status 1 if anything moved)::

    python -m clutchctl.regression --check [GOLDEN_DIR]

Regenerate ON PURPOSE (prints what changed against the previous goldens, then overwrites; the
report belongs in the commit message and the diff must be reviewed)::

    python -m clutchctl.regression --write tests/data/golden

The tests never write. Tolerances and the storage format: docs/REGRESSION.md.
"""
from __future__ import annotations

import argparse
import datetime
import hashlib
import io
import json
import math
import os
import platform
import subprocess
import sys
import tempfile
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Dict, Iterable, List, Mapping, Optional, Sequence, Tuple

import numpy as np

from . import sequences
from .sim import LAW_NAMES, PERIOD, REASON_NAMES, simulate

# --- the matrix ---------------------------------------------------------------------------------

REPEATS = 2          # sequences.benchmark(2): the 9 s run of Figs. 5-7
SEED = 2011          # the plant's noise generator (xoshiro256**, fixed by cpp/plant/rng.hpp)
# Sensor model of the realistic cases: small noise plus ADC-like quantisation, both far inside
# the 0.4 mm dead band. It pins the generator's sequence and how often the loop draws from it
# (an extra measure() per period would shift every later sample), and the dead-band edge under
# noise. The paper-plant cases stay noise-free, as in the paper.
SENSOR = {"x1_noise": 5e-6, "x1_quant": 10e-6, "p_noise": 200.0, "p_quant": 250.0}  # m, m, Pa, Pa


@dataclass(frozen=True)
class Case:
    """One golden run: the benchmark on ``valveset`` with ``controller`` on the paper plant
    (``realistic=False``) or the realistic-valve plant."""

    valveset: int
    controller: str
    realistic: bool
    plant: str = ""   # a named plant preset ('truck'); '' = paper or realistic by ``realistic``
    # The truck piston's viscous friction, friction.Fv [N s/m] (0: the preset's, which adds
    # nothing to model.D). Only the truck plant has friction on.
    friction_Fv: float = 0.0

    def __post_init__(self) -> None:
        if self.friction_Fv and self.plant != "truck":
            raise ValueError(f"{self.name}: friction_Fv needs the truck plant (friction is off elsewhere)")

    @property
    def plant_name(self) -> str:
        return self.plant or ("realistic" if self.realistic else "paper")

    @property
    def name(self) -> str:
        fv = f"-Fv{self.friction_Fv:g}" if self.friction_Fv else ""
        return f"vs{self.valveset}-{self.controller}-{self.plant_name}{fv}"

    @property
    def overrides(self) -> Dict[str, Any]:
        if self.plant == "truck":  # the truck's own ECU quantisation, the same noise
            return {"x1_noise": SENSOR["x1_noise"], "p_noise": SENSOR["p_noise"], "seed": SEED}
        return {**SENSOR, "seed": SEED} if self.realistic else {"seed": SEED}

    def describe(self) -> Dict[str, Any]:
        d = {"valveset": self.valveset, "controller": self.controller,
             "realistic": self.realistic, "sequence": f"clutchctl.sequences.benchmark({REPEATS})",
             "overrides": self.overrides}
        if self.plant:
            d["plant"] = self.plant
        if self.friction_Fv:
            d["friction_Fv"] = self.friction_Fv
        return d

    def simulate(self):
        if self.controller == "IV":
            # IV believes in the plant family's valve datasheet (docs/CONTROL.md).
            from .evaluate import controller_for
            from .params import plant_params
            pp = plant_params(self.valveset, plant=self.plant_name, **self.overrides)
            if self.friction_Fv:
                pp.friction.Fv = self.friction_Fv
            return simulate(sequences.benchmark(REPEATS), controller_for("IV", self.valveset, self.plant_name),
                            plant=pp)
        return simulate(sequences.benchmark(REPEATS), self.controller, self.valveset,
                        realistic=self.realistic, **self.overrides)


CASES: Tuple[Case, ...] = tuple(Case(vs, c, real) for vs in (1, 2) for c in ("II", "III")
                                for real in (False, True)) + tuple(
    Case(vs, "IV", plant != "paper", "" if plant != "truck" else "truck")
    for vs in (1, 2) for plant in ("paper", "realistic", "truck")) + (
    # Viscous piston friction on top of model.D (Fv = D: the seal friction doubled): without it
    # no golden runs a plant with Fv != 0.
    Case(2, "IV", True, "truck", friction_Fv=2000.0),)
CASE_NAMES = tuple(c.name for c in CASES)

# --- tolerances ---------------------------------------------------------------------------------

# Integer signals (w, valve states, law, reason, ...) must match exactly. A float sample matches
# if |run - golden| <= RTOL |golden| + ATOL_FRACTION max|golden over the run|. On one machine and
# build the runs are bit-identical (seeded generator, no threads, no clock); the tolerance only
# absorbs another compiler's, libm's or CPU's last-bit differences (an ulp off in pow/exp/log/
# sin/cos, FMA contraction, reassociation) as the loop amplifies them. Measured: an FMA build
# and 1-ulp parameter changes move no signal by more than 1.2e-14 of its scale, while a 1e-9
# relative change of the load stiffness already fails; 1e-9 of the 25 mm stroke is 25 pm. The
# absolute floor scales with the signal, so samples near zero (x2 at rest, z1 on target) are
# judged on the signal's own scale. Numbers and reasoning: docs/REGRESSION.md.
RTOL = 1e-9
ATOL_FRACTION = 1e-9

# How signals are shown in reports: (unit, factor from SI). Others are shown as plain numbers.
_DISPLAY: Dict[str, Tuple[str, float]] = {
    "t": ("s", 1.0), "ref": ("mm", 1e3), "x1": ("mm", 1e3), "x1_meas": ("mm", 1e3),
    "z1": ("mm", 1e3), "x2": ("mm/s", 1e3), "x2_hat": ("mm/s", 1e3), "z2": ("mm/s", 1e3),
    "p": ("bar", 1e-5), "p_meas": ("bar", 1e-5), "x3": ("J", 1.0), "x3_hat": ("J", 1.0),
    "x3_err": ("J", 1.0), "z3": ("J", 1.0), "air_in": ("mg", 1e6), "air_out": ("mg", 1e6),
}
_NAMES = {"law": LAW_NAMES, "reason": REASON_NAMES}


# --- comparison ---------------------------------------------------------------------------------

@dataclass
class Difference:
    """One signal that does not match its golden.

    problem: 'values' (samples out of tolerance), 'missing' (in the golden, not in the run),
    'unexpected' (in the run, not in the golden), 'length', 'dtype'. For 'values': ``count``
    samples differ, the first at index ``first`` (time ``t_first`` [s]), the largest absolute
    difference ``max_abs`` (SI units) at index ``worst`` (``t_worst``), where the golden held
    ``golden_value`` and the run ``run_value``; for integer signals the values are those at
    ``first``. ``scaled`` is the largest |diff| / (|golden| + max|golden|) of a float signal, a
    unitless size comparable to RTOL.
    """

    signal: str
    problem: str = "values"
    integer: bool = False
    count: int = 0
    samples: int = 0
    first: int = -1
    t_first: float = math.nan
    worst: int = -1
    t_worst: float = math.nan
    max_abs: float = math.nan
    golden_value: float = math.nan
    run_value: float = math.nan
    scaled: float = math.nan   # floats: max |diff| / (|golden| + peak |golden|), comparable to RTOL
    detail: str = ""

    def describe(self) -> str:
        """One line, in display units (mm, bar, ...)."""
        if self.problem != "values":
            return f"{self.signal}: {self.detail}"
        if self.integer:
            return (f"{self.signal}: {self.count} sample{'s' if self.count != 1 else ''} differ, "
                    f"first at t={self.t_first:.3f} s (golden {_label(self.signal, self.golden_value)}, "
                    f"now {_label(self.signal, self.run_value)})")
        size = (f"max |diff| {_quantity(self.signal, self.max_abs)}" if math.isfinite(self.max_abs)
                else "non-finite")
        return (f"{self.signal}: first differs at t={self.t_first:.3f} s, {size} at t={self.t_worst:.3f} s "
                f"({self.count} of {self.samples} samples; there golden "
                f"{_quantity(self.signal, self.golden_value)}, now {_quantity(self.signal, self.run_value)})")


def _label(signal: str, v: float) -> str:
    if not math.isfinite(v):
        return str(v)
    i = int(v)
    names = _NAMES.get(signal)
    if names is not None and 0 <= i < len(names):
        return f"{i} {names[i]}"
    return f"{i:+d}" if signal == "w" else str(i)


def _quantity(signal: str, v_si: float) -> str:
    if not math.isfinite(v_si):
        return str(v_si)
    unit, scale = _DISPLAY.get(signal, ("", 1.0))
    text = f"{v_si * scale:.3g}"
    return f"{text} {unit}" if unit else text


def _signals(x: Any) -> Mapping[str, np.ndarray]:
    """A Run, or a mapping of name -> array."""
    sig = getattr(x, "signals", x)
    if not isinstance(sig, Mapping):
        raise TypeError(f"expected a Run or a mapping of signal name -> array, got {type(x).__name__}")
    return sig


def _times(golden: Mapping[str, np.ndarray], n: int) -> np.ndarray:
    t = golden.get("t")
    if t is not None and np.asarray(t).dtype.kind == "f" and len(t) >= n:
        return np.asarray(t, dtype=float)
    return np.arange(n) * PERIOD


def compare(run: Any, golden: Any, *, rtol: float = RTOL,
            atol_fraction: float = ATOL_FRACTION) -> List[Difference]:
    """Every signal of ``run`` against ``golden`` (each a Run or a dict of arrays). Returns the
    signals that do not match, ordered by their first differing sample (the first one listed
    is nearest the cause); an empty list means a match. Integer signals must be equal; floats
    within ``rtol`` relative plus ``atol_fraction`` of the golden signal's peak |value|. NaN
    matches NaN. rtol = atol_fraction = 0 asks for bit-identical values."""
    r_sig, g_sig = _signals(run), _signals(golden)
    out: List[Difference] = []
    lengths = {len(np.asarray(v)) for v in g_sig.values()}
    t_all = _times(g_sig, max(lengths) if lengths else 0)
    order = {name: i for i, name in enumerate(g_sig)}
    for name in g_sig:
        if name not in r_sig:
            out.append(Difference(name, "missing", detail="in the golden, missing from the run"))
            continue
        g, r = np.asarray(g_sig[name]), np.asarray(r_sig[name])
        if g.ndim != 1 or r.ndim != 1:
            raise ValueError(f"signal {name!r}: expected 1-D arrays, got shapes {g.shape} and {r.shape}")
        g_int, r_int = g.dtype.kind in "iub", r.dtype.kind in "iub"
        if g_int != r_int:
            out.append(Difference(name, "dtype", detail=f"golden is {g.dtype}, the run {r.dtype}"))
            continue
        n = min(len(g), len(r))
        if len(g) != len(r):
            out.append(Difference(name, "length", first=n, t_first=float(n * PERIOD),
                                  detail=f"{len(r)} samples, golden {len(g)} (compared the first {n})"))
        d = _compare_values(name, g[:n], r[:n], g_int, rtol, atol_fraction, t_all)
        if d is not None:
            out.append(d)
    for name in r_sig:
        if name not in g_sig:
            out.append(Difference(name, "unexpected",
                                  detail="in the run, not in the golden (regenerate to pin it)"))
    # Earliest divergence first; problems without a sample index (missing, dtype) lead.
    out.sort(key=lambda d: (d.first if d.first >= 0 else -1, order.get(d.signal, len(order))))
    return out


def _compare_values(name: str, g: np.ndarray, r: np.ndarray, integer: bool, rtol: float,
                    atol_fraction: float, t: np.ndarray) -> Optional[Difference]:
    n = len(g)
    if integer:
        bad = g != r
        if not bad.any():
            return None
        k = int(np.argmax(bad))
        diff = np.abs(g.astype(np.int64) - r.astype(np.int64))
        w = int(np.argmax(diff))
        return Difference(name, integer=True, count=int(bad.sum()), samples=n, first=k,
                          t_first=float(t[k]), worst=w, t_worst=float(t[w]), max_abs=float(diff[w]),
                          golden_value=float(g[k]), run_value=float(r[k]))
    g64, r64 = g.astype(np.float64), r.astype(np.float64)
    same = (g64 == r64) | (np.isnan(g64) & np.isnan(r64))
    if same.all():
        return None
    finite = np.isfinite(g64)
    peak = float(np.max(np.abs(g64[finite]))) if finite.any() else 0.0
    with np.errstate(invalid="ignore", over="ignore"):
        diff = np.abs(r64 - g64)
        diff[same] = 0.0
        diff[np.isnan(diff)] = np.inf   # NaN against a number, or inf against -inf
        tol = np.where(finite, rtol * np.abs(g64), 0.0) + atol_fraction * peak
        bad = diff > tol
        scale = np.abs(g64) + peak
        ok_scale = finite & (scale > 0)
        q = np.divide(diff, scale, out=np.zeros(n), where=ok_scale)
        q[~ok_scale & (diff > 0)] = np.inf
        scaled = float(q.max())
    if not bad.any():
        return None
    k = int(np.argmax(bad))
    w = int(np.argmax(diff))
    return Difference(name, count=int(bad.sum()), samples=n, first=k, t_first=float(t[k]),
                      worst=w, t_worst=float(t[w]), max_abs=float(diff[w]),
                      golden_value=float(g64[w]), run_value=float(r64[w]), scaled=scaled)


def format_report(diffs: Sequence[Difference], title: str = "", max_lines: int = 8) -> str:
    """A few readable lines: per signal, where it first differs and by how much at most."""
    head = f"{title}: " if title else ""
    if not diffs:
        return f"{head}matches the golden"
    n = len(diffs)
    lines = [f"{head}{n} signal{'s' if n != 1 else ''} differ (in order of first difference; "
             f"the first is nearest the cause)"]
    lines += [f"  {d.describe()}" for d in diffs[:max_lines]]
    if n > max_lines:
        rest = ", ".join(d.signal for d in diffs[max_lines:])
        lines.append(f"  ... and {n - max_lines} more: {rest}")
    return "\n".join(lines)


# --- storage ------------------------------------------------------------------------------------
# One .npz per case: a zip (LZMA members, fixed timestamps, so the same run gives the same
# bytes) of .npy members, one per signal, plus __codec__ (JSON). Floats are stored losslessly
# but transformed so that LZMA finds the redundancy: the IEEE bit patterns as uint64, differenced
# 0, 1 or 2 times modulo 2^64 (whichever packs best; smooth signals share their high bits), then
# byte-shuffled (all first bytes, then all second bytes, ...). A signal bit-identical to an
# earlier one (x1_meas = x1 without noise) is stored as a reference to it. Decode with
# load_golden(); a SHA-256 of every decoded signal is checked on load.

FORMAT = "clutchctl-golden/1"
METADATA = "metadata.json"
COMMAND = "python -m clutchctl.regression --write tests/data/golden"
_CODEC = "__codec__"
_ZIP_DATE = (1980, 1, 1, 0, 0, 0)


def _residual(bits: np.ndarray, order: int) -> np.ndarray:
    u = bits.copy()
    for _ in range(order):
        u[1:] = u[1:] - u[:-1]      # uint64 arrays wrap modulo 2^64: invertible by cumsum
    return u


def _shuffle(u: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(u.view(np.uint8).reshape(-1, 8).T).reshape(-1)


def encode_float(a: np.ndarray) -> Tuple[np.ndarray, int]:
    """(bytes as a uint8 array, difference order): a lossless, LZMA-friendly form of a float64
    array. The order is the one whose output deflates smallest (a fast stand-in for LZMA)."""
    import zlib
    bits = np.ascontiguousarray(a, dtype=np.float64).view(np.uint64)
    best: Optional[Tuple[int, int, np.ndarray]] = None
    for order in (0, 1, 2):
        enc = _shuffle(_residual(bits, order))
        size = len(zlib.compress(enc.tobytes(), 1))
        if best is None or size < best[0]:
            best = (size, order, enc)
    assert best is not None
    return best[2], best[1]


def decode_float(enc: np.ndarray, order: int) -> np.ndarray:
    u = np.ascontiguousarray(np.asarray(enc, dtype=np.uint8).reshape(8, -1).T).view(np.uint64).reshape(-1)
    for _ in range(order):
        u = np.cumsum(u, dtype=np.uint64)
    return u.view(np.float64)


def _sha(a: np.ndarray) -> str:
    return hashlib.sha256(np.ascontiguousarray(a).tobytes()).hexdigest()


def _npy(a: np.ndarray) -> bytes:
    buf = io.BytesIO()
    np.lib.format.write_array(buf, np.asarray(a), allow_pickle=False)
    return buf.getvalue()


def golden_bytes(signals: Mapping[str, np.ndarray]) -> bytes:
    """The .npz file content for one case; deterministic for the same signals."""
    codec: Dict[str, Dict[str, Any]] = {}
    members: List[Tuple[str, bytes]] = []
    seen: Dict[Tuple[str, bytes], str] = {}
    for name, a in signals.items():
        a = np.ascontiguousarray(a)
        if a.ndim != 1 or a.dtype.kind not in "iubf":
            raise ValueError(f"signal {name!r}: expected a 1-D numeric array, got {a.dtype} {a.shape}")
        entry: Dict[str, Any] = {"dtype": a.dtype.str, "samples": int(a.size), "sha256": _sha(a)}
        key = (a.dtype.str, a.tobytes())
        if key in seen:
            entry["same_as"] = seen[key]
        else:
            seen[key] = name
            if a.dtype == np.float64:
                data, entry["order"] = encode_float(a)
            else:
                data = a
            members.append((name, _npy(data)))
        codec[name] = entry
    members.append((_CODEC, _npy(np.array(json.dumps({"format": FORMAT, "signals": codec})))))
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as zf:
        for name, data in members:
            info = zipfile.ZipInfo(f"{name}.npy", date_time=_ZIP_DATE)
            info.compress_type = zipfile.ZIP_LZMA
            info.external_attr = 0o644 << 16
            zf.writestr(info, data)
    return buf.getvalue()


def save_golden(path: Any, signals: Mapping[str, np.ndarray]) -> str:
    """Writes one case's signals to ``path`` (atomically); returns the file's SHA-256."""
    data = golden_bytes(_signals(signals))
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        os.chmod(tmp, 0o644)   # mkstemp makes it private; a data file in a checkout is not
        os.replace(tmp, path)
    except BaseException:
        os.unlink(tmp)
        raise
    return hashlib.sha256(data).hexdigest()


def load_golden(path: Any) -> Dict[str, np.ndarray]:
    """The signals of one golden file, decoded, in their logged order. Raises ValueError if the
    file is not a golden file or a signal does not decode to its recorded checksum."""
    path = Path(path)
    if not zipfile.is_zipfile(path):
        raise ValueError(f"{path}: cannot read golden file: not a zip (.npz) archive")
    try:
        with np.load(path, allow_pickle=False) as z:
            if _CODEC not in z.files:
                raise ValueError(f"{path}: not a clutchctl golden file (no {_CODEC})")
            meta = json.loads(str(z[_CODEC][()]))
            if meta.get("format") != FORMAT:
                raise ValueError(f"{path}: format {meta.get('format')!r}, expected {FORMAT!r}")
            out: Dict[str, np.ndarray] = {}
            for name, entry in meta["signals"].items():
                if "same_as" in entry:
                    a = out[entry["same_as"]].copy()
                elif "order" in entry:
                    a = decode_float(z[name], int(entry["order"]))
                else:
                    a = z[name]
                a = a.astype(np.dtype(entry["dtype"]), copy=False)
                if a.size != entry["samples"] or _sha(a) != entry["sha256"]:
                    raise ValueError(f"{path}: signal {name!r} does not decode to its checksum")
                out[name] = a
            return out
    except (OSError, zipfile.BadZipFile, KeyError, json.JSONDecodeError) as e:
        raise ValueError(f"{path}: cannot read golden file: {e}") from None


# --- metadata -----------------------------------------------------------------------------------

def _flatten(obj: Any, prefix: str = "") -> Dict[str, Any]:
    """Every parameter of a pybind11 parameter object (recursing into model/gains/timing), as
    JSON-friendly values: floats exact (repr), enums by name, non-finite floats as strings."""
    out: Dict[str, Any] = {}
    for key in sorted(dir(obj)):
        if key.startswith("_"):
            continue
        v = getattr(obj, key)
        if hasattr(type(v), "__members__"):          # pybind11 enum
            out[prefix + key] = v.name
        elif isinstance(v, bool) or isinstance(v, int):
            out[prefix + key] = v if isinstance(v, bool) else int(v)
        elif isinstance(v, float):
            out[prefix + key] = v if math.isfinite(v) else repr(v)
        elif callable(v):
            continue
        elif type(v).__module__.endswith("_core"):
            out.update(_flatten(v, f"{prefix}{key}."))
    return out


def _git(cwd: Path, *args: str) -> Optional[str]:
    try:
        r = subprocess.run(["git", *args], cwd=cwd, capture_output=True, text=True, timeout=10)
    except (OSError, subprocess.SubprocessError):
        return None
    return r.stdout.strip() if r.returncode == 0 else None


def _case_metadata(case: Case, sim: Any, file_sha: str,
                   generated: Optional[Dict[str, Any]] = None) -> Dict[str, Any]:
    return {**case.describe(), "file": f"{case.name}.npz", "sha256": file_sha,
            "samples": len(sim), "signals": list(sim.signals), "generated": generated,
            "controller_params": _flatten(sim.controller), "plant_params": _flatten(sim.plant)}


def _provenance(directory: Path) -> Dict[str, Any]:
    from . import __version__   # here, so that the package may import this module early
    commit = _git(directory, "rev-parse", "HEAD")
    dirty = _git(directory, "status", "--porcelain", "--untracked-files=no")
    return {
        "command": COMMAND,
        "date_utc": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"),
        "clutchctl_version": __version__,
        "git_commit": commit,
        "git_dirty": None if dirty is None else bool(dirty),
        "numpy_version": np.__version__,
        "python_version": platform.python_version(),
        "platform": f"{platform.system()} {platform.machine()}",
    }


def read_metadata(directory: Any) -> Dict[str, Any]:
    path = Path(directory) / METADATA
    try:
        return json.loads(path.read_text())
    except FileNotFoundError:
        return {}
    except (OSError, json.JSONDecodeError) as e:
        raise ValueError(f"{path}: cannot read: {e}") from None


def parameter_changes(old: Mapping[str, Any], new: Mapping[str, Any]) -> List[str]:
    """'plant.umax_supply: 0.0168 -> 0.017' lines between two case metadata entries."""
    lines = []
    for part in ("controller_params", "plant_params"):
        a, b = old.get(part, {}), new.get(part, {})
        for key in sorted(set(a) | set(b)):
            if a.get(key) != b.get(key):
                lines.append(f"{part.split('_')[0]}.{key}: {a.get(key, '(absent)')} -> {b.get(key, '(absent)')}")
    for key in ("overrides", "sequence"):
        if old.get(key) != new.get(key):
            lines.append(f"{key}: {old.get(key)} -> {new.get(key)}")
    return lines


# --- check and write ----------------------------------------------------------------------------

@dataclass
class CaseResult:
    case: Case
    diffs: List[Difference] = field(default_factory=list)   # out of tolerance
    inexact: List[Difference] = field(default_factory=list)  # not bit-identical (may be within)
    params: List[str] = field(default_factory=list)
    missing: str = ""                                        # why there is no golden to compare

    @property
    def ok(self) -> bool:
        return not self.missing and not self.diffs

    def report(self) -> str:
        name = self.case.name
        if self.missing:
            text = f"{name}: {self.missing}"
        elif self.diffs:
            text = format_report(self.diffs, name)
        elif self.inexact:
            big = max(self.inexact, key=lambda d: d.scaled if math.isfinite(d.scaled) else 0.0)
            text = (f"{name}: matches within tolerance ({len(self.inexact)} signals not "
                    f"bit-identical; largest deviation {big.signal}, {big.scaled:.1e} of its "
                    f"scale, tolerance {RTOL:.0e})")
        else:
            text = f"{name}: matches the golden (bit-identical)"
        if self.params:
            text += "\n  parameters changed since the golden:\n" + "\n".join(f"    {p}" for p in self.params)
        return text


def check_case(case: Case, directory: Any, sim: Any = None,
               metadata: Optional[Mapping[str, Any]] = None) -> CaseResult:
    """Runs ``case`` (or takes its finished ``sim``) and compares it with its golden file."""
    directory = Path(directory)
    sim = case.simulate() if sim is None else sim
    res = CaseResult(case)
    path = directory / f"{case.name}.npz"
    if not path.exists():
        res.missing = f"no golden file {path}"
        return res
    golden = load_golden(path)
    res.diffs = compare(sim, golden)
    res.inexact = compare(sim, golden, rtol=0.0, atol_fraction=0.0)
    meta = (read_metadata(directory) if metadata is None else metadata).get("cases", {}).get(case.name)
    if meta:
        res.params = parameter_changes(meta, _case_metadata(case, sim, ""))
    return res


def check(directory: Any, cases: Iterable[Case] = CASES, out: Any = None) -> bool:
    """Prints the report of every case; True if all match."""
    directory, out = Path(directory), out or sys.stdout
    meta = read_metadata(directory)
    ok = True
    for case in cases:
        res = check_case(case, directory, metadata=meta)
        ok &= res.ok
        print(res.report(), file=out)
    return ok


def write(directory: Any, cases: Sequence[Case] = CASES, out: Any = None) -> int:
    """Regenerates the golden files in ``directory``: prints, per case, what changed against the
    previous golden, rewrites only the cases that changed, and the metadata if anything did.
    Returns the number of cases written."""
    directory, out = Path(directory), out or sys.stdout
    directory.mkdir(parents=True, exist_ok=True)
    old_meta = read_metadata(directory)
    old_cases = old_meta.get("cases", {})
    new_cases: Dict[str, Any] = {}
    generated = _provenance(directory)
    written = 0
    for case in cases:
        sim = case.simulate()
        path = directory / f"{case.name}.npz"
        res = check_case(case, directory, sim=sim, metadata=old_meta) if path.exists() else None
        unchanged = (res is not None and not res.inexact and not res.params
                     and case.name in old_cases)
        if unchanged:
            new_cases[case.name] = old_cases[case.name]
            print(f"{case.name}: unchanged (bit-identical), kept", file=out)
            continue
        print(f"{case.name}: new" if res is None else res.report(), file=out)
        sha = save_golden(path, sim.signals)
        new_cases[case.name] = _case_metadata(case, sim, sha, generated)
        written += 1
    # Cases not regenerated now (a --case subset) keep their entries; cases that left the matrix
    # lose their files.
    keep = [n for n in CASE_NAMES if n not in new_cases and n in old_cases]
    stale = [n for n in old_cases if n not in CASE_NAMES and n not in new_cases]
    for name in stale:
        f = directory / old_cases[name].get("file", f"{name}.npz")
        if f.exists():
            f.unlink()
        print(f"{name}: no longer in the matrix, removed {f.name}", file=out)
    if written or stale or not old_meta:
        entries = {**{n: old_cases[n] for n in keep}, **new_cases}
        order = [n for n in CASE_NAMES if n in entries] + [n for n in entries if n not in CASE_NAMES]
        meta = {"format": FORMAT,
                "about": "Golden trajectories of the benchmark; see docs/REGRESSION.md. "
                         "Generated, never edit by hand.",
                "tolerance": {"rtol": RTOL, "atol_fraction_of_peak": ATOL_FRACTION,
                              "integer_signals": "exact"},
                "command": COMMAND,
                "cases": {n: entries[n] for n in order}}
        (directory / METADATA).write_text(json.dumps(meta, indent=1) + "\n")
    total = sum(f.stat().st_size for f in directory.glob("*.npz"))
    print(f"wrote {written} of {len(cases)} cases to {directory} ({total / 1e6:.2f} MB of .npz); "
          f"review the changes above and `git diff --stat {directory}` before committing", file=out)
    return written


# --- command line -------------------------------------------------------------------------------

def default_golden_dir() -> Optional[Path]:
    """tests/data/golden under the current directory or above this file (a source checkout)."""
    for base in (Path.cwd(), *Path(__file__).resolve().parents):
        d = base / "tests" / "data" / "golden"
        if d.is_dir():
            return d
    return None


def main(argv: Optional[List[str]] = None) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m clutchctl.regression",
        description="Compare the benchmark runs with the golden trajectories (--check), or "
                    "regenerate them on purpose (--write).")
    mode = ap.add_mutually_exclusive_group(required=True)
    mode.add_argument("--check", action="store_true", help="print the report for all cases")
    mode.add_argument("--write", action="store_true",
                      help="regenerate: print what changed, then overwrite the golden files")
    ap.add_argument("directory", nargs="?", help="golden directory (default: tests/data/golden "
                    "of the source checkout)")
    ap.add_argument("--case", action="append", choices=CASE_NAMES, metavar="NAME",
                    help=f"only this case (repeatable): {', '.join(CASE_NAMES)}")
    args = ap.parse_args(argv)
    directory = Path(args.directory) if args.directory else default_golden_dir()
    if directory is None:
        print("clutchctl.regression: error: no tests/data/golden found here or above the package; "
              "give the golden directory", file=sys.stderr)
        return 2
    cases = [c for c in CASES if not args.case or c.name in args.case]
    try:
        if args.write:
            write(directory, cases)
            return 0
        if not directory.is_dir():
            print(f"clutchctl.regression: error: {directory} is not a directory", file=sys.stderr)
            return 2
        return 0 if check(directory, cases) else 1
    except ValueError as e:
        print(f"clutchctl.regression: error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
