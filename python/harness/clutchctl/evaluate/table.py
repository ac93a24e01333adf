"""Reductions of the matrix's table: the columns of the report, per group of cells, as dicts and
as markdown."""
from __future__ import annotations

import math
from typing import Any, Dict, List, Sequence

import numpy as np

# ---------------------------------------------------------------------------------------------
# Aggregation

# (column, heading, reduction, format): reductions over the cells of a group.
COLUMNS = (
    ("pass", "pass rate", "pass", "{:.1%}"),
    ("end_error_max_mm", "worst end err [mm]", "max", "{:.3f}"),
    ("end_error_median_mm", "median end err [mm]", "median", "{:.3f}"),
    ("t02_max_s", "worst t<0.2mm - ramp [s]", "max", "{:.3f}"),
    ("overshoot_max_mm", "max overshoot [mm]", "max", "{:.2f}"),
    ("limit_cycle_engage_mm", "max limit cycle, engage [mm]", "max", "{:.3f}"),
    ("limit_cycle_max_mm", "max limit cycle, all [mm]", "max", "{:.3f}"),
    ("openings_per_4s5", "openings / 4.5 s (mean / max)", "meanmax", "{:.1f}"),
    ("air_per_4s5_g", "air / 4.5 s [g] (mean)", "mean", "{:.2f}"),
)


def worst_of(values: np.ndarray) -> float:
    """The largest; inf if some are nan (never reached); nan if there are none."""
    if values.size == 0:
        return math.nan
    return math.inf if np.isnan(values).any() else float(values.max())


def reduce_column(rows: np.ndarray, col: str, how: str) -> Any:
    if how == "pass":
        n = int(rows["engage_steps"].sum())
        return float(rows["engage_met"].sum()) / n if n else math.nan
    v = np.asarray(rows[col], dtype=float)
    if how == "max":  # over the cells that have such steps; inf: some step never got there
        return worst_of(v[rows["engage_steps"] > 0] if col in _ENGAGE_COLUMNS else v)
    v = v[~np.isnan(v)]
    if v.size == 0:
        return math.nan
    if how == "median":
        return float(np.median(v))
    if how == "mean":
        return float(v.mean())
    return (float(v.mean()), float(v.max()))


_ENGAGE_COLUMNS = {"end_error_max_mm", "t02_max_s", "limit_cycle_engage_mm"}


def format_value(value: Any, fmt: str) -> str:
    if isinstance(value, tuple):
        return " / ".join(format_value(v, fmt) for v in value)
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "-"
    if isinstance(value, float) and math.isinf(value):
        return "never"
    return fmt.format(value)


def summary(table: np.ndarray, by: Sequence[str] = ("controller",)) -> List[Dict[str, Any]]:
    """One dict per group of ``by`` (in the table's order): the group's keys, 'cells' and every
    column of :data:`COLUMNS` reduced over its cells (a tuple for mean / max)."""
    groups: Dict[tuple, List[int]] = {}
    for i, row in enumerate(table):
        groups.setdefault(tuple(row[k].item() for k in by), []).append(i)
    out = []
    for key, idx in groups.items():
        rows = table[idx]
        entry: Dict[str, Any] = dict(zip(by, key))
        entry["cells"] = len(idx)
        for col, _, how, _ in COLUMNS:
            entry[col] = reduce_column(rows, col, how)
        out.append(entry)
    return out


def markdown_table(entries: List[Dict[str, Any]], by: Sequence[str]) -> str:
    head = list(by) + ["cells"] + [h for _, h, _, _ in COLUMNS]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for e in entries:
        cells = [str(e[k]) for k in by] + [str(e["cells"])] + [format_value(e[c], f) for c, _, _, f in COLUMNS]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)
