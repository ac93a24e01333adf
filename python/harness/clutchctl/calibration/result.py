"""The result of a calibration: estimates with intervals and verdicts, the calibrated
PlantParams, and the clutch.toml that carries them (with provenance) to every place a plant
preset is accepted.

clutch.toml (SI units, the parameter registry's names)::

    [calibration]            # provenance
    clutchctl = "0.9.0"
    date = "2026-12-24T10:00:00+00:00"
    valveset = 2
    base = "truck"           # the preset every field not below comes from
    logs = [{ name = "bench.blf", sha256 = "..." }]
    [calibration.fit]        # fit statistics (held-out segments)
    position_fit_percent = 97.1
    ...
    [plant]                  # PlantParams fields, as in docs/PARAMETERS.md
    umax_supply = 0.0138
    [plant.model]
    Kl = 5630.6
    [plant.friction]
    Fc = 126.2
    [estimates.model.Kl]     # value, 95 % interval, verdict, reason
    ...

Reading it back (:func:`read_clutch_toml`) applies the ``[plant]`` table to the base preset
through :func:`clutchctl.plant_params` (so every value is validated by the registry's limits);
the other tables are information.
"""
from __future__ import annotations

import datetime as _dt
import json
import math
import os
from dataclasses import dataclass, field
from typing import Any, Dict, List, Optional, Sequence, Tuple

import numpy as np

VERDICTS = ("identified", "weak", "not identified", "given")


@dataclass
class Estimate:
    """One parameter: the preset, the calibrated value, its 95 % interval (NaN where none) and
    the verdict with its reason (SI units)."""
    name: str
    unit: str
    preset: float
    value: float
    low: float = math.nan
    high: float = math.nan
    verdict: str = "identified"
    reason: str = ""

    def as_dict(self) -> Dict[str, Any]:
        return {"name": self.name, "unit": self.unit, "preset": self.preset, "value": self.value,
                "low": self.low, "high": self.high, "verdict": self.verdict, "reason": self.reason}


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        f = float(v)
        if math.isnan(f):
            return "nan"
        if math.isinf(f):
            return "inf" if f > 0 else "-inf"
        return repr(f)
    if isinstance(v, str):
        # A TOML basic string: backslash, quote and control characters escaped, the rest as is
        # (JSON's surrogate pairs for characters beyond the BMP are not TOML).
        out = []
        for ch in v:
            o = ord(ch)
            if ch in '"\\':
                out.append("\\" + ch)
            elif o < 0x20 or o == 0x7F:
                out.append(f"\\u{o:04X}")
            else:
                out.append(ch)
        return '"' + "".join(out) + '"'

    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{_key(k)} = {_toml_value(x)}" for k, x in v.items()) + " }"
    raise TypeError(f"no TOML for {type(v).__name__}")


def _key(k: str) -> str:
    return k if k.replace("_", "").isalnum() else json.dumps(k)


def _table(name: str, items: Dict[str, Any]) -> List[str]:
    return [f"[{name}]"] + [f"{_key(k)} = {_toml_value(v)}" for k, v in items.items()] + [""]


@dataclass
class Calibration:
    """What :func:`clutchctl.calibrate` returns (see the module text)."""
    valveset: int
    base: str
    plant_params: Any                      # the calibrated _core.PlantParams
    estimates: Dict[str, Estimate]
    correlation_names: List[str]
    correlation: np.ndarray
    fit: Dict[str, Any]                    # fit statistics
    logs: List[Dict[str, Any]]             # name, sha256, kind, duration, frame counts
    version: str = ""
    date: str = ""
    # For the report: the rests (x1 [m], force [N], direction) and the held-out comparison.
    rests: Optional[np.ndarray] = None
    validation: Optional[Dict[str, np.ndarray]] = field(default=None, repr=False)
    # The plant fields the calibration sets, by dotted registry name -> value (SI).
    plant_fields: Dict[str, float] = field(default_factory=dict)

    @property
    def intervals(self) -> Dict[str, Tuple[float, float]]:
        """name -> (low, high), the 95 % interval of every fitted estimate."""
        return {n: (e.low, e.high) for n, e in self.estimates.items() if math.isfinite(e.low)}

    def table(self) -> Any:
        """The estimates as a pandas DataFrame indexed by name (extra ``parquet`` brings pandas)."""
        from .._extras import require
        pd = require("pandas", "Calibration.table()")
        df = pd.DataFrame([e.as_dict() for e in self.estimates.values()]).set_index("name")
        return df

    def text(self) -> str:
        """The table as aligned text, for the command line (mm, bar, ms, g/s at this edge)."""
        rows = [("parameter", "unit", "preset", "estimate", "95 % interval", "verdict")]
        for e in self.estimates.values():
            k, u = _display(e.unit)
            fmt = lambda v: "-" if not math.isfinite(v) else f"{v * k:.5g}"
            iv = f"[{fmt(e.low)}, {fmt(e.high)}]" if math.isfinite(e.low) else "-"
            rows.append((e.name, u, fmt(e.preset), fmt(e.value), iv, e.verdict + (f" ({e.reason})" if e.reason else "")))
        w = [max(len(r[i]) for r in rows) for i in range(5)]
        return "\n".join("  ".join(c.ljust(w[i]) if i < 5 else c for i, c in enumerate(r)) for r in rows)

    def as_dict(self) -> Dict[str, Any]:
        return {"valveset": self.valveset, "base": self.base, "clutchctl": self.version, "date": self.date,
                "logs": self.logs, "fit": self.fit,
                "estimates": {n: e.as_dict() for n, e in self.estimates.items()},
                "correlation": {"names": self.correlation_names,
                                "matrix": np.asarray(self.correlation).tolist()},
                "plant": self.plant_fields}

    def to_toml(self, path: Any) -> str:
        """Writes clutch.toml (see the module text); returns the path."""
        lines = ["# clutchctl calibration of one clutch: use it wherever a plant preset goes",
                 "# (--plant clutch.toml, cc.plant_params(v, plant=\"clutch.toml\"), clutch-plant --plant,",
                 "# controller IV's belief). SI units; the names are the parameter registry's",
                 "# (docs/PARAMETERS.md). Written by `clutchctl calibrate`; edit with care.", ""]
        lines += _table("calibration", {"clutchctl": self.version, "date": self.date, "valveset": self.valveset,
                                        "base": self.base,
                                        "logs": [{"name": g["name"], "sha256": g.get("sha256", ""),
                                                  "kind": g.get("kind", "")} for g in self.logs]})
        lines += _table("calibration.fit", {k: v for k, v in self.fit.items()
                                            if isinstance(v, (int, float, str, bool))})
        top = {k: v for k, v in self.plant_fields.items() if "." not in k}
        lines += _table("plant", top)
        for sub in sorted({k.split(".", 1)[0] for k in self.plant_fields if "." in k}):
            lines += _table(f"plant.{sub}", {k.split(".", 1)[1]: v for k, v in self.plant_fields.items()
                                             if k.startswith(sub + ".")})
        for n, e in self.estimates.items():
            d = e.as_dict()
            d.pop("name")
            lines += _table(f"estimates.{n}", d)
        text = "\n".join(lines)
        with open(path, "w", encoding="utf-8") as f:
            f.write(text)
        return os.fspath(path)

    def report(self, directory: Any) -> str:
        """Writes the report page (index.html) with its figures into ``directory``; returns the
        page's path."""
        from .report import write_report
        return write_report(self, directory)


def _display(unit: str) -> Tuple[float, str]:
    """SI unit -> (factor, display unit) for people: mm, bar, ms, g/s, cm^3."""
    return {"m": (1e3, "mm"), "Pa": (1e-5, "bar"), "s": (1e3, "ms"), "kg/s": (1e3, "g/s"),
            "m^3": (1e6, "cm^3")}.get(unit, (1.0, unit or "-"))


def now_iso() -> str:
    return _dt.datetime.now(_dt.timezone.utc).replace(microsecond=0).isoformat()


# ------------------------------------------------------------------------------- reading
class ClutchFileError(ValueError):
    """A clutch.toml that cannot be used, with the file named."""


def read_clutch_toml(path: Any) -> Dict[str, Any]:
    """The parsed clutch.toml: {'valveset', 'base', 'plant' (flat dotted overrides), ...}."""
    from ..sequences import _toml_module
    toml = _toml_module()
    path = os.fspath(path)
    if not os.path.isfile(path):
        raise ClutchFileError(f"{path}: no such file")
    try:
        with open(path, "rb") as f:
            doc = toml.load(f)
    except Exception as e:  # tomllib.TOMLDecodeError and UnicodeDecodeError
        raise ClutchFileError(f"{path}: not a TOML file: {e}") from None
    cal = doc.get("calibration")
    plant = doc.get("plant")
    if not isinstance(cal, dict) or not isinstance(plant, dict):
        raise ClutchFileError(f"{path}: not a clutchctl calibration (no [calibration] and [plant] tables; "
                              "write one with `clutchctl calibrate`)")
    flat: Dict[str, Any] = {}

    def walk(prefix: str, d: Dict[str, Any]) -> None:
        for k, v in d.items():
            if isinstance(v, dict):
                walk(prefix + k + ".", v)
            else:
                flat[prefix + k] = v

    walk("", plant)
    vs = cal.get("valveset")
    if vs not in (1, 2):
        raise ClutchFileError(f"{path}: calibration.valveset must be 1 or 2, got {vs!r}")
    return {"valveset": vs, "base": str(cal.get("base", "truck")), "plant": flat, "calibration": cal,
            "estimates": doc.get("estimates", {})}


def is_clutch_file(plant: Any) -> bool:
    """Whether a --plant / plant= value names a calibration file rather than a preset."""
    return isinstance(plant, (str, os.PathLike)) and os.fspath(plant).lower().endswith(".toml")


def plant_from_file(path: Any, valveset: Optional[int] = None, **overrides: Any) -> Any:
    """The PlantParams of a clutch.toml: its base preset with its [plant] table applied (by the
    one reader, C++'s ``load_calibrated_plant``, which clutch-plant and clutchd use too), then
    ``overrides``; validated. A valveset given must match the file's."""
    from .. import _core
    from ..params import _apply, _validated
    p = os.fspath(path)
    if not os.path.isfile(p):
        raise ClutchFileError(f"{p}: no such file")
    try:
        vs, plant = _core.node.load_calibrated_plant(p)
    except ValueError as e:
        raise ClutchFileError(str(e)) from None
    if valveset is not None and int(valveset) != vs:
        raise ClutchFileError(f"{p}: calibrated for valveset {vs}, not valveset {valveset}")
    try:
        _apply(plant, overrides, ("model",))
        return _validated(plant)
    except (ValueError, TypeError) as e:
        raise ClutchFileError(f"{p}: {e}") from None
