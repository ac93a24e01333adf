"""The report of a table: the pass-rate heat map, the worst cells' trajectories, the markdown
report (docs/CONTROL.md copies it, tools/control_doc.py) and the JSON."""
from __future__ import annotations

import math
import os
from typing import Any, Dict, List, Optional, Sequence, Tuple

import numpy as np

from .. import batch, metrics
from .cells import simulate_cell
from .matrix import TARGET_CONTROLLER, AnyMatrix, is_changing, parts_of
from .table import format_value, markdown_table, summary
from .targets import CELL_KEYS, cell_label, check_targets, fill_times

# ---------------------------------------------------------------------------------------------
# Figures

def _heat_columns(table: np.ndarray) -> List[tuple]:
    return list(dict.fromkeys((r["valveset"].item(), r["plant"].item(), r["load"].item()) for r in table))


def plot_heatmap(table: np.ndarray, path: str) -> str:
    """Pass rate per controller (rows) and (valveset, plant, load) (columns), over seeds and
    sequences."""
    from .. import plots
    ctrls = list(dict.fromkeys(table["controller"].tolist()))
    cols = _heat_columns(table)
    grid = np.full((len(ctrls), len(cols)), np.nan)
    for e in summary(table, ("controller", "valveset", "plant", "load")):
        grid[ctrls.index(e["controller"]), cols.index((e["valveset"], e["plant"], e["load"]))] = e["pass"]
    # Room for the rotated column labels below the rows.
    fig = plots._figure(max(6.0, 0.32 * len(cols) + 2.5), 2.6 + 0.42 * len(ctrls))
    ax = fig.add_subplot(1, 1, 1)
    im = ax.imshow(grid * 100, cmap="RdYlGn", vmin=0, vmax=100, aspect="auto")
    ax.set_yticks(range(len(ctrls)), ctrls)
    ax.set_xticks(range(len(cols)), [f"VS{v} {p} {lo}" for v, p, lo in cols], rotation=90, fontsize=7)
    for i in range(len(ctrls)):
        for j in range(len(cols)):
            if not np.isnan(grid[i, j]):
                ax.text(j, i, f"{grid[i, j] * 100:.0f}", ha="center", va="center", fontsize=6)
    fig.colorbar(im, ax=ax, label="engage-area pass rate [%]", shrink=0.8)
    ax.set_title("engage-area requirement pass rate (over seeds and sequences)")
    return plots.save(fig, path)


def _engage_cells(table: np.ndarray, controller: str) -> np.ndarray:
    """The cells of ``controller`` that have engage-area steps."""
    return table[(table["controller"] == controller) & (table["engage_steps"] > 0)]


def worst_cells(table: np.ndarray, controller: str, n: int = 1) -> List[Any]:
    """The ``n`` worst cells of ``controller``: fewest engage-area steps passed, then the largest
    end error, then the largest engage-area limit cycle."""
    rows = _engage_cells(table, controller)

    def key(r: Any) -> tuple:
        def big(v: float) -> float:
            return math.inf if math.isnan(v) else v
        return (r["engage_met"] / r["engage_steps"], -big(float(r["end_error_max_mm"])),
                -big(float(r["limit_cycle_engage_mm"])))
    return sorted(rows, key=key)[:n]


def extreme_cell(table: np.ndarray, controller: str, column: str) -> Optional[Any]:
    """The cell of ``controller`` with the largest ``column`` over its engage-area cells (a nan,
    never reached, counts as the largest); None if it has none."""
    rows = _engage_cells(table, controller)
    if rows.size == 0:
        return None
    v = np.asarray(rows[column], dtype=float)
    return rows[int(np.argmax(np.where(np.isnan(v), np.inf, v)))]


def plot_worst(table: np.ndarray, plot_dir: str, worst_n: int = 3) -> List[Tuple[str, str]]:
    """Trajectories of each controller's worst cell (``worst_n`` for the target controller, and
    its cells of the largest end error and the largest limit cycle: the tables' worst columns are
    single cells), re-simulated (runs are deterministic). Returns (label, path) pairs."""
    from .. import plots
    out = []

    def plot(row: Any, name: str, what: str) -> None:
        case = {key: row[key].item() for key in CELL_KEYS + ("controller",)}
        path = os.path.join(plot_dir, f"{name}.png")
        label = (f"{cell_label(row)}: {int(row['engage_met'])}/{int(row['engage_steps'])} engage-area "
                 f"steps pass, worst end error {format_value(float(row['end_error_max_mm']), '{:.3f}')} mm, "
                 f"limit cycle {format_value(float(row['limit_cycle_engage_mm']), '{:.3f}')} mm")
        plots.plot_run(simulate_cell(case), path, f"{what} of {row['controller']}: {label}")
        out.append((label, path))

    for ctrl in dict.fromkeys(table["controller"].tolist()):
        for k, row in enumerate(worst_cells(table, ctrl, worst_n if ctrl == TARGET_CONTROLLER else 1)):
            plot(row, f"worst_{ctrl}{'' if k == 0 else f'_{k + 1}'}", "worst cell")
        if ctrl == TARGET_CONTROLLER:
            end = extreme_cell(table, ctrl, "end_error_max_mm")
            cycle = extreme_cell(table, ctrl, "limit_cycle_engage_mm")
            if end is not None:
                same = cell_label(cycle) == cell_label(end)
                plot(end, f"worst_{ctrl}_end", "cell with the largest end error" + (" and limit cycle" if same else ""))
                if not same:
                    plot(cycle, f"worst_{ctrl}_cycle", "cell with the largest limit cycle")
    return out


# ---------------------------------------------------------------------------------------------
# Report

def report(table: np.ndarray, *, figures: Sequence[Tuple[str, str]] = (), heatmap: Optional[str] = None,
           link_dir: Optional[str] = None, wall_s: Optional[float] = None, workers: Optional[int] = None,
           matrix: Optional[AnyMatrix] = None) -> str:
    """The markdown report: tables per controller (overall, per plant, per sequence), IV's
    targets, the fill times, and links to the figures (relative to ``link_dir``)."""
    def link(path: str) -> str:
        return os.path.relpath(path, link_dir) if link_dir else path

    lines: List[str] = []
    if matrix is not None:
        parts = parts_of(matrix)
        head = f"Matrix: {len(matrix)} cells" + (f", in {len(parts)} parts" if len(parts) > 1 else "")
        desc = [("" if len(parts) == 1 else f"{len(m)} cells: ") + f"valvesets {', '.join(map(str, m.valvesets))} x plants "
                f"{', '.join(m.plants)} x loads ({', '.join(m.loads)}) x noise seeds "
                f"{', '.join(map(str, m.seeds))} x sequences ({', '.join(m.sequences)}) x "
                f"controllers ({', '.join(m.controllers)})" for m in parts]
        lines += [head + ": " + "; and ".join(desc) + ".", ""]
        if any(is_changing(q) for m in parts for q in m.sequences):
            lines += ["Sequences 'wear N' and 'sag N' run one controller object on a plant that changes "
                      "during the run (docs/CONTROL.md, \"A clutch that changes during a run\").", ""]
    if wall_s is not None:
        lines += [f"Wall time {wall_s:.1f} s on {workers or os.cpu_count()} worker processes "
                  f"({float(np.sum(table['wall_s'])):.1f} s of run time in the workers).", ""]
    elif "wall_s" in table.dtype.names:
        lines += [f"Reported from saved runs: {float(np.sum(table['wall_s'])):.1f} s of run time in the workers.", ""]
    lines += ["### Per controller", "", markdown_table(summary(table), ("controller",)), ""]
    lines += ["### Per plant", "", markdown_table(summary(table, ("plant", "controller")), ("plant", "controller")), ""]
    lines += ["### Per valveset and plant", "",
              markdown_table(summary(table, ("valveset", "plant", "controller")),
                             ("valveset", "plant", "controller")), ""]
    lines += ["### Per sequence", "",
              markdown_table(summary(table, ("sequence", "controller")), ("sequence", "controller")), ""]
    ctrls = set(table["controller"].tolist())
    if TARGET_CONTROLLER in ctrls:
        lines += [f"### Targets of {TARGET_CONTROLLER}", "", "| target | required | measured | met |",
                  "|---|---|---|---|"]
        targets = check_targets(table)
        lines += [f"| {t.name} | {t.target} | {t.measured} | {'yes' if t.met else 'NO'} |" for t in targets]
        for t in targets:
            if t.cells:
                lines += ["", f"{t.name} missed in (first {len(t.cells)}): " + "; ".join(t.cells)]
        lines += ["", "### Fill time and the 16 mm step", "",
                  "Fill time: supply held open from rest at 0 (nominal load, no noise) until x1 reaches "
                  f"16 mm. {TARGET_CONTROLLER}'s 16 mm step: t_02 (within 0.2 mm) and t_04 (0.4 mm) of "
                  "the benchmark's first 0 -> 16 mm step, worst over the cells (never: some cell ends "
                  "the step outside the band).", "",
                  "| valveset | plant | fill time [s] | 1.2 x fill [s] | IV t_02, nominal load [s] | "
                  "IV t_02, all loads [s] | IV t_04, all loads [s] | nominal t_02 <= 1.2 x fill |",
                  "|---|---|---|---|---|---|---|---|"]
        for f in fill_times(table):
            ok = f["t02_nominal_s"] <= 1.2 * f["fill_s"]
            lines.append(f"| {f['valveset']} | {f['plant']} | {format_value(f['fill_s'], '{:.3f}')} | "
                         f"{format_value(1.2 * f['fill_s'], '{:.3f}')} | {format_value(f['t02_nominal_s'], '{:.3f}')} | "
                         f"{format_value(f['t02_all_s'], '{:.3f}')} | {format_value(f['t04_all_s'], '{:.3f}')} | "
                         f"{'yes' if ok else 'NO'} |")
        lines.append("")
    if heatmap or figures:
        lines += ["### Figures", ""]
        if heatmap:
            lines += [f"![pass-rate heat map]({link(heatmap)})", ""]
        for label, path in figures:
            lines += [f"{label}:", "", f"![{os.path.basename(path)}]({link(path)})", ""]
    return "\n".join(lines)


def table_from_json(docs: Sequence[Dict[str, Any]]) -> np.ndarray:
    """The table of one or more :func:`to_json` documents (the matrix run in parts, or again
    reported without running it): their cells in order, JSON's nulls back to nan."""
    from .cells import run_cell
    keys = CELL_KEYS + ("controller",)
    cells = [c for d in docs for c in d["cells"]]
    cases = [{k: c[k] for k in keys} for c in cells]
    results = [{k: (math.nan if v is None else v) for k, v in c.items() if k not in keys + ("index",)}
               for c in cells]
    return batch._table(cases, results, record=False, worker=run_cell)


def to_json(table: np.ndarray) -> Dict[str, Any]:
    """Every cell, the per-controller summary and the targets, JSON-ready."""
    out: Dict[str, Any] = {"cells": batch.as_dicts(table), "per_controller": summary(table)}
    if TARGET_CONTROLLER in set(table["controller"].tolist()):
        out["targets"] = [t.__dict__ for t in check_targets(table)]
        out["fill"] = fill_times(table)
    return metrics.to_jsonable(out)
