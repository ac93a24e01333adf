"""IV's targets over the matrix's table (pass rate, end error, limit cycle, openings, air, the
nominal plant against the baseline) and the fill times."""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Dict, List

import numpy as np

from .cells import fill_time
from .matrix import REFERENCE_CONTROLLER, TARGET_CONTROLLER
from .table import COLUMNS, format_value, reduce_column, worst_of


@dataclass
class Target:
    """One target of :func:`check_targets` and how the table measures against it."""
    name: str
    target: str
    measured: str
    met: bool
    cells: List[str] = field(default_factory=list)   # the cells that miss it (at most 10)


def cell_label(row: Any) -> str:
    return (f"VS{row['valveset']} {row['plant']}, {row['load']}, seed {row['seed']}, "
            f"{row['sequence']}, {row['controller']}")


def _misses(rows: np.ndarray, bad: np.ndarray) -> List[str]:
    return [cell_label(r) for r in rows[bad][:10]]


def check_targets(table: np.ndarray, controller: str = TARGET_CONTROLLER,
                  baseline: str = REFERENCE_CONTROLLER) -> List[Target]:
    """``controller``'s targets over the whole table: 100 % engage-area pass rate, worst
    engage-area end error <= 0.1 mm, no limit cycle above 0.1 mm on engage-area steps, openings
    per 4.5 s on the benchmark <= 30, air no more than ``baseline``'s on the same cell."""
    rows = table[table["controller"] == controller]
    if rows.size == 0:
        raise ValueError(f"no {controller} cells in the table")
    eng = rows["engage_steps"] > 0
    out = []
    n, met = int(rows["engage_steps"].sum()), int(rows["engage_met"].sum())
    out.append(Target("pass rate", "100 %", f"{met}/{n} ({met / max(n, 1):.1%})", met == n,
                      _misses(rows, rows["engage_met"] < rows["engage_steps"])))
    if "engage_feasible" in rows.dtype.names:
        nf, mf = int(rows["engage_feasible"].sum()), int(rows["engage_met_feasible"].sum())
        out.append(Target("pass rate, reachable steps", "100 %",
                          f"{mf}/{nf} ({mf / max(nf, 1):.1%}); {n - nf} steps cannot be reached in 0.1 s "
                          "with the valve held open", mf == nf,
                          _misses(rows, rows["engage_met_feasible"] < rows["engage_feasible"])))
    err = rows["end_error_max_mm"][eng]
    worst = float(np.max(err)) if err.size else 0.0
    out.append(Target("worst end error (engage)", "<= 0.1 mm", f"{worst:.3f} mm", worst <= 0.1,
                      _misses(rows, eng & ~(rows["end_error_max_mm"] <= 0.1))))
    lc = rows["limit_cycle_engage_mm"][eng]
    worst = float(np.max(lc)) if lc.size else 0.0
    out.append(Target("limit cycle (engage steps)", "<= 0.1 mm", f"{worst:.3f} mm", worst <= 0.1,
                      _misses(rows, eng & ~(rows["limit_cycle_engage_mm"] <= 0.1))))
    bench = rows["sequence"] == "benchmark"
    op = rows["openings_per_4s5"][bench]
    worst = float(np.max(op)) if op.size else 0.0
    out.append(Target("openings / 4.5 s (benchmark)", "<= 30", f"{worst:.1f}", worst <= 30,
                      _misses(rows, bench & (rows["openings_per_4s5"] > 30))))
    base = {tuple(r[k].item() for k in CELL_KEYS): float(r["air_per_4s5_g"])
            for r in table[table["controller"] == baseline]}
    if base:
        ratio = np.array([float(r["air_per_4s5_g"]) / base[tuple(r[k].item() for k in CELL_KEYS)]
                          for r in rows])
        bad = ratio > 1.0 + 1e-9
        out.append(Target(f"air vs {baseline} (same cell)", f"<= {baseline}'s",
                          f"worst {ratio.max():.2f}x {baseline}'s; above in {int(bad.sum())}/{rows.size} cells",
                          not bad.any(), _misses(rows, bad)))
    nominal = {c: table[(table["controller"] == c) & (table["plant"] == "paper") & (table["load"] == "nominal")]
               for c in (controller, baseline)}
    if nominal[controller].size and nominal[baseline].size:
        out.append(_no_worse(nominal[controller], nominal[baseline], baseline))
    return out


def _no_worse(rows: np.ndarray, base: np.ndarray, baseline: str) -> Target:
    """'On the nominal paper plant no worse than the baseline in any metric': every column of
    the tables, reduced over the group the same way for both (the openings by their mean)."""
    worse = []
    for col, heading, how, fmt in COLUMNS:
        how = "mean" if how == "meanmax" else how
        a, b = reduce_column(rows, col, how), reduce_column(base, col, how)
        if (a < b) if how == "pass" else (a > b):
            name = heading.replace(" (mean / max)", "").replace(" (mean)", "")
            worse.append(f"{name} {format_value(a, fmt)} vs {format_value(b, fmt)}")
    return Target(f"nominal paper plant vs {baseline}", f"no metric worse than {baseline}'s",
                  "worse in: " + "; ".join(worse) if worse else f"none of {len(COLUMNS)} worse", not worse)


CELL_KEYS = ("valveset", "plant", "load", "seed", "sequence")


def fill_times(table: np.ndarray, controller: str = TARGET_CONTROLLER) -> List[Dict[str, Any]]:
    """Per (valveset, plant): the fill time and ``controller``'s first 0 -> 16 mm benchmark step
    (t_02 and t_04, worst over the nominal-load cells and over all loads; inf: some cell never
    gets within the band) against 1.2x the fill time."""
    out = []
    bench = table[(table["controller"] == controller) & (table["sequence"] == "benchmark")]
    for vs in dict.fromkeys(table["valveset"].tolist()):
        for plant in dict.fromkeys(table["plant"].tolist()):
            rows = bench[(bench["valveset"] == vs) & (bench["plant"] == plant)]
            if rows.size == 0:
                continue
            tf = fill_time(int(vs), str(plant))
            nominal = rows[rows["load"] == "nominal"]
            out.append({"valveset": int(vs), "plant": str(plant), "fill_s": tf,
                        "t02_nominal_s": worst_of(nominal["t02_16mm_s"]),
                        "t02_all_s": worst_of(rows["t02_16mm_s"]),
                        "t04_all_s": worst_of(rows["t04_16mm_s"])})
    return out
