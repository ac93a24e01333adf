"""Figures like Figs. 5-7 of the paper, PNG, SVG or PDF by the file's suffix. Needs matplotlib (the
``plot`` extra); it draws on matplotlib's Figure directly, never through pyplot, so no display
and no global backend state is involved.

* :func:`plot_run`: one run, stacked panels sharing the time axis: the position error zoomed on
  the engage-area dwells (the paper's insets at 3-4 s and 8-9 s), position with reference,
  velocity (true and estimated), pressure, valve input (supply / closed / exhaust) and control
  type (global / local / off).
* :func:`plot_compare`: several configurations on the same reference: the zoomed position
  error, the position and the cumulative valve openings, one colour per configuration.
"""
from __future__ import annotations

import os
import textwrap
from typing import Any, List, Optional, Sequence, Tuple

import numpy as np

from .metrics import ENGAGE_AREA, BAND_COARSE, BAND_FINE, steps_of
from .sim import LAW_NAMES, PERIOD

FORMATS = (".png", ".svg", ".pdf")
ERR_LIM_MM = 1.0      # y range of the zoomed error panels [mm]: the paper's +-0.8 mm and a margin
MAX_WINDOWS = 4       # at most this many zoom panels
REF_STYLE = dict(color="black", ls="--", lw=1.0)


def _figure(width: float, height: float):
    try:
        from matplotlib.figure import Figure
    except ModuleNotFoundError:
        raise ModuleNotFoundError("plots need matplotlib: pip install 'clutchctl[plot]'") from None
    fig = Figure(figsize=(width, height), dpi=100)
    if hasattr(fig, "set_layout_engine"):      # matplotlib >= 3.6
        fig.set_layout_engine("constrained")
    else:
        fig.set_constrained_layout(True)
    return fig


def check_path(path: "os.PathLike[str] | str") -> str:
    """The path as str if it ends in .png, .svg or .pdf, else ValueError."""
    path = os.fspath(path)
    if os.path.splitext(path)[1].lower() not in FORMATS:
        raise ValueError(f"plot file {path!r} must end in .png, .svg or .pdf")
    return path


def save(fig: Any, path: "os.PathLike[str] | str") -> str:
    """Writes ``fig`` as PNG, SVG or PDF (by suffix) and returns the path."""
    path = check_path(path)
    fig.savefig(path, dpi=120 if path.lower().endswith(".png") else None)
    return path


def error_windows(ref: np.ndarray, period: float = PERIOD, max_windows: int = MAX_WINDOWS) -> List[Tuple[float, float]]:
    """Time windows [s] of the zoomed error panels: the runs of consecutive steps whose target lies
    in the engage area (for the benchmark, 7-5-4 mm: 2.0-4.0 s and 6.5-8.5 s). If there are none,
    one window over the whole run."""
    lo, hi = ENGAGE_AREA
    spans: List[List[int]] = []
    for a, b in steps_of(ref):
        if lo - 1e-12 <= ref[b - 1] <= hi + 1e-12:
            if spans and spans[-1][1] == a:
                spans[-1][1] = b
            else:
                spans.append([a, b])
    if not spans:
        return [(0.0, len(ref) * period)]
    return [(a * period, b * period) for a, b in spans[:max_windows]]


def _error_row(fig: Any, spec: Any, series: Sequence[Tuple[str, Any, dict]], windows: List[Tuple[float, float]]) -> List[Any]:
    """The row of zoomed error panels [mm], one per window; series: (label, run, style)."""
    sub = spec.subgridspec(1, len(windows), wspace=0.08)
    axes = []
    for i, (t0, t1) in enumerate(windows):
        ax = fig.add_subplot(sub[0, i], sharey=axes[0] if axes else None)
        off: List[str] = []  # series off the scale for most of the window: say so, or they vanish
        for label, run, style in series:
            t = run.t
            m = (t >= t0) & (t < t1)
            e = (run.x1[m] - run.ref[m]) * 1e3
            ax.plot(t[m], e, lw=0.9, label=label, **style)
            if e.size and np.mean(np.abs(e) > ERR_LIM_MM) > 0.5:
                off.append(label)
        ax.axhspan(-BAND_FINE * 1e3, BAND_FINE * 1e3, color="tab:green", alpha=0.12, lw=0)
        for s in (-1, 1):
            ax.axhline(s * BAND_COARSE * 1e3, color="grey", ls=":", lw=0.8)
        ax.axhline(0.0, color="black", lw=0.5)
        ax.set_xlim(t0, t1)
        ax.set_ylim(-ERR_LIM_MM, ERR_LIM_MM)
        if off:
            ax.text(0.01, 0.03, "off scale: " + ", ".join(off), transform=ax.transAxes, fontsize="x-small",
                    color="dimgrey", va="bottom")
        ax.grid(alpha=0.3)
        if i == 0:
            ax.set_ylabel("position\nerror [mm]")
        else:
            ax.tick_params(labelleft=False)
        axes.append(ax)
    lo, hi = (v * 1e3 for v in ENGAGE_AREA)
    axes[0].set_title(f"position error zoomed on the engage area (targets {lo:g}-{hi:g} mm); shaded: "
                      f"\u00b1{BAND_FINE * 1e3:g} mm requirement, dotted: \u00b1{BAND_COARSE * 1e3:g} mm dead band",
                      loc="left", fontsize="small")
    return axes


def _time_axis(ax: Any, t: np.ndarray) -> None:
    """The whole run, its last sample included."""
    ax.set_xlim(t[0], t[-1] + (t[1] - t[0] if len(t) > 1 else PERIOD))


def _steps(ax: Any, t: np.ndarray, y: np.ndarray, ticks: Sequence[Tuple[int, str]], **style: Any) -> None:
    ax.plot(t, y, drawstyle="steps-post", lw=0.8, **style)
    values = [v for v, _ in ticks]
    ax.set_yticks(values)
    ax.set_yticklabels([n for _, n in ticks])
    ax.set_ylim(min(values) - 0.35, max(values) + 0.35)


def plot_run(run: Any, path: "Optional[os.PathLike[str] | str]" = None, title: Optional[str] = None) -> Any:
    """Fig. 5-7 style figure of ``run`` (a clutchctl.Run); written to ``path`` (.png / .svg) when
    given. Returns the matplotlib Figure."""
    if path is not None:
        check_path(path)
    t = run.t
    windows = error_windows(run.ref)
    fig = _figure(11, 12.5)
    gs = fig.add_gridspec(6, 1, height_ratios=[1.3, 2.2, 1.4, 1.4, 0.9, 0.9])
    _error_row(fig, gs[0], [("x1 - ref", run, dict(color="tab:blue"))], windows)

    ax_x = fig.add_subplot(gs[1])
    ax_x.plot(t, run.ref * 1e3, label="reference", **REF_STYLE)
    ax_x.plot(t, run.x1 * 1e3, color="tab:blue", lw=1.0, label="position x1")
    for t0, t1 in windows:
        ax_x.axvspan(t0, t1, color="tab:green", alpha=0.07, lw=0)
    ax_x.set_ylabel("position [mm]")
    ax_x.legend(loc="upper right", fontsize="small")

    ax_v = fig.add_subplot(gs[2], sharex=ax_x)
    ax_v.plot(t, run.x2, color="tab:blue", lw=0.9, label="true x2")
    ax_v.plot(t, run.x2_hat, color="tab:orange", lw=0.9, ls="--", label="estimated (filter)")
    ax_v.set_ylabel("velocity [m/s]")
    ax_v.legend(loc="upper right", fontsize="small")

    ax_p = fig.add_subplot(gs[3], sharex=ax_x)
    ax_p.plot(t, run.p / 1e5, color="tab:red", lw=0.9)
    ax_p.set_ylabel("pressure\n[bar, absolute]")

    ax_w = fig.add_subplot(gs[4], sharex=ax_x)
    _steps(ax_w, t, run.w, [(1, "Supply"), (0, "Closed"), (-1, "Exhaust")], color="tab:purple")
    ax_w.set_ylabel("valve input")

    ax_l = fig.add_subplot(gs[5], sharex=ax_x)
    _steps(ax_l, t, run.law, [(code, LAW_NAMES[code].capitalize()) for code in reversed(range(len(LAW_NAMES)))],
           color="tab:brown")
    ax_l.set_ylabel("control type")
    ax_l.set_xlabel("time [s]")

    for ax in (ax_x, ax_v, ax_p, ax_w, ax_l):
        ax.grid(alpha=0.3)
        _time_axis(ax, t)
        if ax is not ax_l:
            ax.tick_params(labelbottom=False)
    fig.suptitle(textwrap.fill(title or "clutchctl run", 120))  # a long title wraps, not cut off
    if path is not None:
        save(fig, path)
    return fig


def plot_compare(runs: Sequence[Tuple[str, Any]], path: "Optional[os.PathLike[str] | str]" = None,
                 title: Optional[str] = None) -> Any:
    """Overlays several (label, run) on the same reference: zoomed position error, position, and
    cumulative valve openings (supply + exhaust). Returns the Figure; writes ``path`` if given."""
    if path is not None:
        check_path(path)
    if not runs:
        raise ValueError("nothing to compare")
    ref = runs[0][1].ref
    for label, run in runs[1:]:
        if len(run.ref) != len(ref) or not np.array_equal(run.ref, ref):
            raise ValueError(f"run {label!r} has another reference: compare runs of the same sequence")
    # Line styles cycle too, so identical runs (e.g. a dual-mode run that never goes local, and the
    # global run) stay visible on top of each other.
    styles = [dict(color=f"C{i % 10}", ls=("-", "--", "-.", ":")[i % 4]) for i in range(len(runs))]
    windows = error_windows(ref)
    t = runs[0][1].t
    fig = _figure(11, 9.5)
    gs = fig.add_gridspec(3, 1, height_ratios=[1.5, 2.2, 1.6])
    _error_row(fig, gs[0], [(lab, run, st) for (lab, run), st in zip(runs, styles)], windows)

    ax_x = fig.add_subplot(gs[1])
    ax_x.plot(t, ref * 1e3, label="reference", **REF_STYLE)
    for (label, run), st in zip(runs, styles):
        ax_x.plot(run.t, run.x1 * 1e3, lw=0.9, label=label, **st)
    for t0, t1 in windows:
        ax_x.axvspan(t0, t1, color="tab:green", alpha=0.07, lw=0)
    ax_x.set_ylabel("position [mm]")
    ax_x.legend(loc="upper right", fontsize="small")

    ax_o = fig.add_subplot(gs[2], sharex=ax_x)
    for (label, run), st in zip(runs, styles):
        ops = _cum_openings(run.supply_cmd) + _cum_openings(run.exhaust_cmd)
        n_s, n_e = int(_cum_openings(run.supply_cmd)[-1]), int(_cum_openings(run.exhaust_cmd)[-1])
        ax_o.plot(run.t, ops, drawstyle="steps-post", lw=1.0, label=f"{label}: {n_s} supply / {n_e} exhaust", **st)
    ax_o.set_ylabel("valve openings\n(cumulative)")
    ax_o.set_xlabel("time [s]")
    ax_o.legend(loc="upper left", fontsize="small")
    for ax in (ax_x, ax_o):
        ax.grid(alpha=0.3)
        _time_axis(ax, t)
    ax_x.tick_params(labelbottom=False)
    fig.suptitle(title or "clutchctl comparison")
    if path is not None:
        save(fig, path)
    return fig


def _cum_openings(cmd: np.ndarray) -> np.ndarray:
    c = np.asarray(cmd).astype(np.int8)
    rising = np.concatenate(([c[0] == 1], (c[1:] == 1) & (c[:-1] == 0)))
    return np.cumsum(rising)
