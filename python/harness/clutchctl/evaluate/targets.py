"""IV's targets over the matrix's table (pass rate, end error, limit cycle, openings, air, the
nominal plant against the baseline) and the fill times."""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Dict, List, Sequence

import numpy as np

from .cells import fill_time
from .matrix import REFERENCE_CONTROLLER, TARGET_CONTROLLER, is_changing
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


# Issue 21's targets (docs/CONTROL.md): the paper's 0.2 mm everywhere, 0.1 mm on >= 99 % of the
# engage-area steps, limit cycle <= 0.2 mm.
END_ERROR_MAX_MM = 0.2
END_FINE_SHARE = 0.99
LIMIT_CYCLE_MAX_MM = 0.2
OPENINGS_MAX = 30.0
# On the nominal paper plant the fine pair's first pulse goes past the target by design (up to
# robust.pair_reach): the overshoot column is reported there, not counted.
BY_DESIGN = ("overshoot_max_mm",)


def _worst_at_most(rows: np.ndarray, where: np.ndarray, col: str, name: str, lim: float) -> Target:
    """The worst ``col`` [mm] over the rows ``where`` against ``lim``, with the cells above it
    (a NaN counts as above)."""
    vals = rows[col][where]
    worst = float(np.max(vals)) if vals.size else 0.0
    return Target(name, f"<= {lim} mm", f"{worst:.3f} mm", worst <= lim, _misses(rows, where & ~(rows[col] <= lim)))


def _air_ratio(air: float, baseline_air: float) -> float:
    """``air`` over the baseline's in the same cell; a cell where the baseline used no air (a
    sequence that never moves) is 1 if this one used none either, else infinitely more."""
    if baseline_air > 0.0:
        return air / baseline_air
    return 1.0 if air <= 0.0 else math.inf


def check_targets(table: np.ndarray, controller: str = TARGET_CONTROLLER,
                  baseline: str = REFERENCE_CONTROLLER) -> List[Target]:
    """``controller``'s targets over the whole table (issue 21): every engage-area step passes
    (and every reachable one), worst engage-area end error <= 0.2 mm and <= 0.1 mm on >= 99 % of
    those steps, no limit cycle above 0.2 mm on engage-area steps, openings per 4.5 s on the
    benchmark <= 30, air no more than ``baseline``'s on the same cell, on the nominal paper plant
    no column worse than ``baseline``'s but the fine pair's overshoot, the load estimate never at
    a bound of its range, no refused input (trip)."""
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
    out.append(_worst_at_most(rows, eng, "end_error_max_mm", "worst end error (engage)", END_ERROR_MAX_MM))
    if "engage_end_fine" in rows.dtype.names:
        fine = int(rows["engage_end_fine"].sum())
        out.append(Target("end error <= 0.1 mm (engage steps)", f">= {END_FINE_SHARE:.0%} of the steps",
                          f"{fine}/{n} ({fine / max(n, 1):.2%})", fine >= END_FINE_SHARE * n,
                          _misses(rows, rows["engage_end_fine"] < rows["engage_steps"])))
    out.append(_worst_at_most(rows, eng, "limit_cycle_engage_mm", "limit cycle (engage steps)", LIMIT_CYCLE_MAX_MM))
    bench = rows["sequence"] == "benchmark"
    op = rows["openings_per_4s5"][bench]
    if op.size:  # (a matrix without the benchmark, e.g. the tuning one, does not measure it)
        worst = float(np.max(op))
        out.append(Target("openings / 4.5 s (benchmark)", f"<= {OPENINGS_MAX:.0f}", f"{worst:.1f}",
                          worst <= OPENINGS_MAX, _misses(rows, bench & (rows["openings_per_4s5"] > OPENINGS_MAX))))
    base = {tuple(r[k].item() for k in CELL_KEYS): float(r["air_per_4s5_g"])
            for r in table[table["controller"] == baseline]}
    if base:
        ratio = np.array([_air_ratio(float(r["air_per_4s5_g"]), base[tuple(r[k].item() for k in CELL_KEYS)])
                          for r in rows])
        bad = ratio > 1.0 + 1e-9
        out.append(Target(f"air vs {baseline} (same cell)", f"<= {baseline}'s",
                          f"worst {ratio.max():.2f}x {baseline}'s; above in {int(bad.sum())}/{rows.size} cells",
                          not bad.any(), _misses(rows, bad)))
    constant = ~np.array([is_changing(q) for q in table["sequence"].tolist()], dtype=bool)
    nominal = {c: table[(table["controller"] == c) & (table["plant"] == "paper") & (table["load"] == "nominal")
                        & constant] for c in (controller, baseline)}
    if nominal[controller].size and nominal[baseline].size:
        out.append(_no_worse(nominal[controller], nominal[baseline], baseline, exempt=BY_DESIGN))
    if "at_bound" in rows.dtype.names:
        bad = rows["at_bound"] > 0
        out.append(Target("load estimate at a bound", "in no cell", f"{int(bad.sum())}/{rows.size} cells",
                          not bad.any(), _misses(rows, bad)))
    if "trips" in rows.dtype.names:
        bad = rows["trips"] > 0
        out.append(Target("trips (refused inputs)", "none", f"{int(rows['trips'].sum())} periods in "
                          f"{int(bad.sum())}/{rows.size} cells", not bad.any(), _misses(rows, bad)))
    return out


def _no_worse(rows: np.ndarray, base: np.ndarray, baseline: str, exempt: Sequence[str] = ()) -> Target:
    """'On the nominal paper plant no worse than the baseline in any metric': every column of
    the tables, reduced over the group the same way for both (the openings by their mean); the
    ``exempt`` columns are reported, not counted."""
    worse, shown = [], []
    for col, heading, how, fmt in COLUMNS:
        how = "mean" if how == "meanmax" else how
        a, b = reduce_column(rows, col, how), reduce_column(base, col, how)
        name = heading.replace(" (mean / max)", "").replace(" (mean)", "")
        if col in exempt:
            shown.append(f"{name} {format_value(a, fmt)} vs {format_value(b, fmt)} (by design, not counted)")
        elif (a < b) if how == "pass" else (a > b):
            worse.append(f"{name} {format_value(a, fmt)} vs {format_value(b, fmt)}")
    required = f"no metric worse than {baseline}'s" + (" but the fine pair's overshoot" if exempt else "")
    text = "worse in: " + "; ".join(worse) if worse else f"none of {len(COLUMNS) - len(shown)} worse"
    return Target(f"nominal paper plant vs {baseline}", required, "; ".join([text] + shown), not worse)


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


# ---------------------------------------------------------------------------------------------
# The CI gate (tests/python/test_evaluate.py): the targets as numbers with a stated margin

@dataclass
class GateRow:
    """One row of :func:`gate`: ``measured`` against ``limit`` (the target, or for a target the
    gate's matrix does not meet, a regression bound), which must hold with ``margin`` to spare:
    passes when measured + margin <= limit (or measured - margin >= limit for an at-least)."""
    name: str
    unit: str
    measured: float
    limit: float
    margin: float
    at_least: bool = False
    kind: str = "target"          # "target" or "regression bound" (the target is not met there)
    target: str = ""

    @property
    def spare(self) -> float:
        """How far the measured value is inside its limit (negative: outside)."""
        return self.measured - self.limit if self.at_least else self.limit - self.measured

    @property
    def passed(self) -> bool:
        return self.spare >= self.margin

    def line(self) -> str:
        op = ">=" if self.at_least else "<="
        return (f"{self.name}: {self.measured:.4g} {self.unit} {op} {self.limit:.4g} {self.unit} with margin "
                f"{self.margin:.4g} {self.unit} (spare {self.spare:.4g}; {self.kind}"
                f"{', target ' + self.target if self.target else ''}): {'ok' if self.passed else 'FAIL'}")


def _gate_values(table: np.ndarray, controller: str, baseline: str) -> Dict[str, float]:
    rows = table[table["controller"] == controller]
    eng = rows[rows["engage_steps"] > 0]
    base = {tuple(r[k].item() for k in CELL_KEYS): float(r["air_per_4s5_g"])
            for r in table[table["controller"] == baseline]}
    air = [_air_ratio(float(r["air_per_4s5_g"]), base[tuple(r[k].item() for k in CELL_KEYS)]) for r in rows
           if tuple(r[k].item() for k in CELL_KEYS) in base]
    bench = rows[rows["sequence"] == "benchmark"]
    n = max(int(rows["engage_steps"].sum()), 1)
    ii = table[table["controller"] == baseline]
    nan_max = lambda v: float(np.max(np.where(np.isnan(v), np.inf, v))) if len(v) else 0.0  # noqa: E731
    return {
        "end_reachable": nan_max(np.asarray(eng["end_error_reachable_max_mm"], float)),
        "lag_reachable": nan_max(np.asarray(eng["lag_reachable_max_s"], float)),
        "end_fine_share": float(rows["engage_end_fine"].sum()) / n,
        "limit_cycle": nan_max(np.asarray(eng["limit_cycle_engage_mm"], float)),
        "openings": float(np.max(bench["openings_per_4s5"])) if bench.size else 0.0,
        "air_ratio": max(air) if air else 0.0,
        "at_bound": float(rows["at_bound"].sum()),
        "trips": float(rows["trips"].sum()),
        "pass_over_ii": float(rows["engage_met"].sum()) / n
        - float(ii["engage_met"].sum()) / max(int(ii["engage_steps"].sum()), 1),
    }


# (key, name, unit, limit, margin, at_least, kind, target): the reduced matrix's gate, each row a
# number that moves by what a change moves it (a pass count flips on one step's micrometre: one
# 2 um change of a truck step flipped the old gate). A row passes when the measured value is
# inside its limit by at least its margin. Limits are the targets where the reduced
# matrix meets them; a target it does not meet is a "regression bound": the limit is the value
# measured when the gate was set (issue 21, part 3) plus room, so that IV may not get worse there.
GATE = (
    ("end_reachable", "worst end error, reachable engage-area steps", "mm", END_ERROR_MAX_MM, 0.03, False,
     "target", "< 0.2 mm (the requirement's end error)"),
    # The reach part of the requirement: IV's own delay behind the held-open valve. Not the pass
    # count of reachable steps: a step whose bound is 100 ms leaves 0 ms to any controller.
    ("lag_reachable", "worst t_02 - ramp behind the held-open valve, reachable engage-area steps", "s",
     0.05, 0.01, False, "regression bound", "every reachable step within 0.1 s (measured 0.037 s when set)"),
    ("end_fine_share", "share of engage-area steps ending within 0.1 mm", "", 0.97, 0.005, True,
     "regression bound", ">= 0.99 (measured 0.984 when set)"),
    ("limit_cycle", "worst limit cycle, engage-area steps", "mm", 1.2, 0.2, False, "regression bound",
     "<= 0.2 mm (measured 0.879 mm when set)"),
    ("openings", "openings / 4.5 s on the benchmark, worst cell", "", OPENINGS_MAX, 5.0, False, "target", "<= 30"),
    # Thin: on the paper plant with valveset 2 IV uses 97-99 % of II's air.
    ("air_ratio", "air against II's in the same cell, worst cell", "x", 1.0, 0.005, False, "target", "<= II's"),
    ("trips", "periods with a refused input", "", 0.0, 0.0, False, "target", "none"),
    ("at_bound", "cells with the load estimate at a bound", "", 0.0, 0.0, False, "target", "none"),
    ("pass_over_ii", "engage-area pass rate above II's", "", 0.0, 0.3, True, "target", "IV beats II"),
)


def gate(table: np.ndarray, spec: Sequence[tuple] = GATE, controller: str = TARGET_CONTROLLER,
         baseline: str = REFERENCE_CONTROLLER) -> List[GateRow]:
    """The CI gate's rows over ``table`` (the reduced matrix): each target as a number with the
    margin it must hold by (:data:`GATE`)."""
    v = _gate_values(table, controller, baseline)
    return [GateRow(name, unit, v[key], limit, margin, at_least, kind, target)
            for key, name, unit, limit, margin, at_least, kind, target in spec]
