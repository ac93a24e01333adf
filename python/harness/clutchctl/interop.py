"""A run in other tools' formats: the units of its signals (one table), a pandas DataFrame, a
python-control ``TimeResponseData``, MDF4 (asammdf), parquet and CSV with units in the header.

Each converter reads a run only through ``run.keys()`` and ``run[name]``, so it takes a
:class:`clutchctl.Run` or anything shaped like one (a :class:`clutchctl.replay.BusRun`). The
optional packages come with extras (a missing one is a :class:`~clutchctl._extras.MissingExtra`,
an ImportError naming the extra): pandas and pyarrow ``parquet``, asammdf ``mdf``, python-control
``control``.
"""
from __future__ import annotations

import json
from typing import Any, Dict, List, Optional

import numpy as np

from ._extras import require

# The SI unit of every logged signal. "1": dimensionless (valve states and commands, flags, the
# law and reason codes). "mixed": V1, V2 and s add m, m/s and J terms through weights the paper
# prints as dimensionless (docs/EQUATIONS.md), so they have no single unit.
UNITS: Dict[str, str] = {
    "t": "s", "ref": "m", "x1": "m", "x2": "m/s", "x2_hat": "m/s", "x3": "J", "x3_hat": "J",
    "x3_err": "J", "p": "Pa", "x1_meas": "m", "p_meas": "Pa", "ps": "Pa",
    "w": "1", "supply_cmd": "1", "exhaust_cmd": "1", "supply_open": "1", "exhaust_open": "1",
    "law": "1", "reason": "1", "timing_limited": "1",
    "V1": "mixed", "V2": "mixed", "s": "mixed", "z1": "m", "z2": "m/s", "z3": "J",
    "air_in": "kg", "air_out": "kg",
    "Kl_hat": "N", "Ml_hat": "N/m", "Ll_hat": "1/m", "Fc_hat": "N", "p_eq_std": "Pa", "iv_mode": "1",
}
# What each signal is, for the channel comments of MDF files.
DESCRIPTIONS: Dict[str, str] = {
    "t": "time", "ref": "position reference", "x1": "piston position (true)",
    "x2": "piston velocity (true)", "x2_hat": "velocity estimate of the controller",
    "x3": "p V (true)", "x3_hat": "p_meas V(x1_meas)", "x3_err": "x3_hat - x3",
    "p": "chamber pressure (true)", "x1_meas": "measured position", "p_meas": "measured pressure",
    "ps": "supply tank pressure (absolute)", "w": "valve input: +1 supply, 0 closed, -1 exhaust",
    "supply_cmd": "supply valve command", "exhaust_cmd": "exhaust valve command",
    "supply_open": "supply valve open (physical)", "exhaust_open": "exhaust valve open (physical)",
    "law": "law: 0 off, 1 local, 2 global", "reason": "reason code of an off law",
    "timing_limited": "the tick was timing limited", "V1": "Lyapunov function V1, eq (4)",
    "V2": "Lyapunov function V2, eq (14)", "s": "switching function s, eq (17)",
    "z1": "backstepping error z1", "z2": "backstepping error z2", "z3": "backstepping error z3",
    "air_in": "air mass in (cumulative)", "air_out": "air mass out (cumulative)",
    "Kl_hat": "controller IV's estimate of Kl", "Ml_hat": "controller IV's estimate of Ml",
    "Ll_hat": "controller IV's estimate of Ll", "Fc_hat": "controller IV's Coulomb friction estimate",
    "p_eq_std": "std of IV's equilibrium pressure at the reference",
    "iv_mode": "IV's mode: 0 settle, 1 move, 2 pulse, 3 hold, 4 release",
}
# Units an MDF channel leaves empty: MDF tools read an empty unit as dimensionless; "1" and
# "mixed" are the CSV header's words for it.
_MDF_NO_UNIT = ("1", "mixed")


def code_names() -> Dict[str, Dict[int, str]]:
    """signal -> {code: name} for the signals that carry codes: w (the valve input, named as the
    replay names commands), law, reason and iv_mode by the core's enums (Law, OffReason with its
    to_string, RobustMode), the names the DBC's value tables give the same codes."""
    from . import _core
    return {"w": {-1: "exhaust", 0: "closed", 1: "supply"},
            "law": {int(v): k.lower() for k, v in _core.Law.__members__.items()},
            "reason": {int(v): _core.to_string(v) for v in _core.OffReason.__members__.values()},
            "iv_mode": {int(v): k.lower() for k, v in _core.RobustMode.__members__.items()}}


# python-control's view: the valve input and the reference are inputs, the rest outputs.
TR_INPUTS = ("w", "ref")
TR_OUTPUTS = ("x1", "x2", "p", "x1_meas", "p_meas", "x2_hat")
TR_STATES = ("x1", "x2", "x3")


def units(run: Any) -> Dict[str, str]:
    """signal -> SI unit for every signal of ``run`` ("" for one not in :data:`UNITS`)."""
    return {n: UNITS.get(n, "") for n in run.keys()}


def header(name: str) -> str:
    """'x1[m]', 'w[1]': a CSV column header with its unit."""
    unit = UNITS.get(name)
    return f"{name}[{unit}]" if unit else name


def _columns(run: Any) -> List[str]:
    return [n for n in run.keys() if n != "t"]


def to_pandas(run: Any) -> Any:
    """A DataFrame of every signal but t, indexed by time (index name "t", seconds), dtypes
    kept; the units in ``df.attrs["units"]`` (signal -> unit, t included; pandas hands a frame's
    attrs to the columns taken from it, so ``df["x1"].attrs["units"]["x1"]`` too)."""
    pd = require("pandas", "Run.to_pandas")
    df = pd.DataFrame({n: np.asarray(run[n]) for n in _columns(run)},
                      index=pd.Index(np.asarray(run["t"], dtype=float), name="t"))
    df.attrs["units"] = units(run)
    return df


def to_timeresponse(run: Any, title: Optional[str] = None) -> Any:
    """``control.TimeResponseData``: time t [s], inputs w and ref, outputs x1, x2, p, x1_meas,
    p_meas, x2_hat and states x1, x2, x3 (those the run has), labelled by signal name (SI
    units: :func:`units`)."""
    ct = require("control", "Run.to_timeresponse")
    keys = set(run.keys())
    ins = [n for n in TR_INPUTS if n in keys]
    outs = [n for n in TR_OUTPUTS if n in keys]
    sts = [n for n in TR_STATES if n in keys]

    def stack(names: List[str]) -> Optional[np.ndarray]:
        return np.vstack([np.asarray(run[n], dtype=float) for n in names]) if names else None

    return ct.TimeResponseData(np.asarray(run["t"], dtype=float), stack(outs), states=stack(sts),
                               inputs=stack(ins), output_labels=outs, state_labels=sts or None,
                               input_labels=ins or None, title=title or "clutchctl run",
                               sysname="clutchctl")


def write_csv(run: Any, path: str) -> None:
    """Every logged signal, one row per sample, header 'name[unit]' for every column (12
    significant digits; integer columns as integers)."""
    names = list(run.keys())
    cols = [np.asarray(run[n]) for n in names]
    fmts = ["%d" if np.issubdtype(c.dtype, np.integer) or c.dtype == bool else "%.12g" for c in cols]
    data = np.column_stack([c.astype(float) for c in cols])
    np.savetxt(path, data, fmt=fmts, delimiter=",", header=",".join(header(n) for n in names), comments="")


def write_mdf(run: Any, path: str, meta: Optional[Dict[str, Any]] = None) -> None:
    """MDF 4.10 (asammdf): one channel group whose master is t [s], one channel per signal with
    its unit (none for a dimensionless one) and description, the code channels (w, law, reason,
    iv_mode) with a value-to-text conversion (:func:`code_names`; ``mdf.get(name, raw=True)``
    gives the codes); ``meta`` (the configuration) in the file comment as JSON."""
    asammdf = require("asammdf", "--mdf / write_mdf")
    from asammdf.blocks.v4_constants import SYNC_TYPE_TIME
    t = np.asarray(run["t"], dtype=float)
    codes = code_names()

    def conversion(name: str) -> Optional[Dict[str, Any]]:
        table = codes.get(name)
        if table is None:
            return None
        pairs = [(f"val_{i}", v) for i, v in enumerate(table)] + [(f"text_{i}", s) for i, s in enumerate(table.values())]
        return dict(pairs)

    # The master takes the signals' own name for time, t (asammdf's default is "time").
    sigs = [asammdf.Signal(np.asarray(run[n]), t, name=n, comment=DESCRIPTIONS.get(n, ""),
                           unit="" if UNITS.get(n, "") in _MDF_NO_UNIT else UNITS.get(n, ""),
                           conversion=conversion(n), master_metadata=("t", SYNC_TYPE_TIME)) for n in _columns(run)]
    mdf = asammdf.MDF(version="4.10")
    try:
        mdf.append(sigs, comment="clutchctl run")
        if meta:
            mdf.header.comment = json.dumps(meta, default=str)
        mdf.save(path, overwrite=True)
    finally:
        mdf.close()


def write_parquet(run: Any, path: str, meta: Optional[Dict[str, Any]] = None) -> None:
    """Parquet (pyarrow) of :func:`to_pandas`: ``pandas.read_parquet`` gives the frame back with
    its units in ``attrs``; each field carries its unit in its arrow metadata too (b"unit"), and
    ``meta`` goes to ``attrs["meta"]``."""
    pq = require("pyarrow.parquet", "--parquet / write_parquet")
    import pyarrow as pa
    df = to_pandas(run)
    if meta:
        df.attrs["meta"] = json.loads(json.dumps(meta, default=str))
    table = pa.Table.from_pandas(df)
    fields = [f.with_metadata({b"unit": UNITS.get(f.name, "").encode()}) for f in table.schema]
    schema = pa.schema(fields, metadata=table.schema.metadata)
    md = dict(schema.metadata or {})
    # pandas restores attrs from this key (what DataFrame.to_parquet writes).
    md[b"PANDAS_ATTRS"] = json.dumps(df.attrs).encode()
    pq.write_table(pa.Table.from_arrays(table.columns, schema=schema.with_metadata(md)), path)
