"""The calibration report: one HTML page with the parameter table and its figures (matplotlib,
written beside it as PNG): the load curve with the rests it came from, measured against
simulated position and pressure on the held-out segments, and the residuals."""
from __future__ import annotations

import html
import math
import os
from typing import Any

import numpy as np

from .result import _display


def _save(plt: Any, fig: Any, directory: str, out: list, name: str, caption: str) -> None:
    """One figure of the report: laid out, written as ``name`` at 110 dpi, closed, listed."""
    fig.tight_layout()
    fig.savefig(os.path.join(directory, name), dpi=110)
    plt.close(fig)
    out.append((name, caption))


def _figures(cal: Any, directory: str) -> list:
    from .._extras import require
    matplotlib = require("matplotlib", "the calibration report")
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from .fit import fl
    out = []
    m = cal.plant_params.model
    est = cal.estimates
    # 1. The load curve.
    fig, ax = plt.subplots(figsize=(7, 4.2))
    x = np.linspace(0.0, m.x1_max, 300)
    pre = {k: est[f"model.{k}"].preset for k in ("Kl", "Ml", "Ll")}
    ax.plot(x * 1e3, fl(x, m.Kl, m.Ml, m.Ll), "k-", lw=2, label="calibrated fl(x1)")
    ax.plot(x * 1e3, fl(x, pre["Kl"], pre["Ml"], pre["Ll"]), "k--", lw=1, label="preset")
    if cal.rests is not None and len(cal.rests):
        r = cal.rests
        for d, mk, lab in ((1, "^", "rest after a move up"), (-1, "v", "rest after a move down"),
                           (0, "x", "rest after a pulse that did not move it")):
            s = r[:, 2] == d
            if s.any():
                ax.plot(r[s, 0] * 1e3, r[s, 1], mk, ms=4, alpha=0.6, label=lab)
    ax.set_xlabel("x1 [mm]")
    ax.set_ylabel("A (p - P0) at rest, fl [N]")
    ax.set_title("Load curve and the rests it came from")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    _save(plt, fig, directory, out, "load_curve.png",
          "The load curve: calibrated and preset, with the rests (A (p - P0) at rest) approached from below "
          "and above; the gap between the two families is the friction band.")
    v = cal.validation
    if v is not None and len(v["begin"]):
        n = min(len(v["begin"]), 12)
        fig, (a1, a2) = plt.subplots(2, 1, figsize=(9, 5.5), sharex=True)
        t0 = 0.0
        for i in range(n):
            b, e = int(v["begin"][i]), int(v["end"][i])
            t = t0 + np.arange(e - b) * 1e-3
            a1.plot(t, v["x1"][b:e] * 1e3, "C0.", ms=1.5, label="measured" if i == 0 else None)
            a1.plot(t, v["x1_sim"][b:e] * 1e3, "C3-", lw=1, label="calibrated model" if i == 0 else None)
            a2.plot(t, v["p"][b:e] * 1e-5, "C0.", ms=1.5)
            a2.plot(t, v["p_sim"][b:e] * 1e-5, "C3-", lw=1)
            t0 = t[-1] + 0.02
        a1.set_ylabel("x1 [mm]")
        a2.set_ylabel("p [bar abs]")
        a2.set_xlabel("held-out segments, each from its measured rest, laid end to end [s]")
        a1.legend(fontsize=8)
        a1.set_title(f"Held out: position fit {cal.fit.get('position_fit_percent', math.nan):.1f} %, "
                     f"pressure fit {cal.fit.get('pressure_fit_percent', math.nan):.1f} %")
        for a in (a1, a2):
            a.grid(alpha=0.3)
        _save(plt, fig, directory, out, "validation.png",
              "Measured against simulated (open loop from each segment's measured rest, with the logged "
              "valve commands) on segments the fit never saw.")
        ok = np.isfinite(v["x1"]) & np.isfinite(v["x1_sim"])
        fig, (a1, a2) = plt.subplots(1, 2, figsize=(9, 3.2))
        a1.hist((v["x1"][ok] - v["x1_sim"][ok]) * 1e6, bins=60, color="C0")
        a1.set_xlabel("position residual [um]")
        a2.hist((v["p"][ok] - v["p_sim"][ok]) * 1e-2, bins=60, color="C1")
        a2.set_xlabel("pressure residual [hPa]")
        for a in (a1, a2):
            a.set_ylabel("samples")
            a.grid(alpha=0.3)
        _save(plt, fig, directory, out, "residuals.png",
              "Residuals on the held-out segments (measured minus simulated).")
    return out


def write_report(cal: Any, directory: Any) -> str:
    directory = os.fspath(directory)
    os.makedirs(directory, exist_ok=True)
    figs = _figures(cal, directory)
    rows = []
    for e in cal.estimates.values():
        k, u = _display(e.unit)
        f = lambda x: "-" if not math.isfinite(x) else f"{x * k:.5g}"
        iv = f"[{f(e.low)}, {f(e.high)}]" if math.isfinite(e.low) else "-"
        rows.append(f"<tr class='{e.verdict.replace(' ', '-')}'><td><code>{html.escape(e.name)}</code></td>"
                    f"<td>{html.escape(u)}</td><td>{f(e.preset)}</td><td>{f(e.value)}</td><td>{iv}</td>"
                    f"<td>{html.escape(e.verdict)}</td><td>{html.escape(e.reason)}</td></tr>")
    stats = "".join(f"<tr><td>{html.escape(str(k))}</td><td>{html.escape(f'{v:.6g}' if isinstance(v, float) else str(v))}"
                    "</td></tr>" for k, v in cal.fit.items() if not isinstance(v, dict))  # per-parameter: the table
    logs = "".join(f"<li><code>{html.escape(g['name'])}</code> ({g['kind']}, {g['seconds']:.1f} s) "
                   f"sha256 {html.escape(g['sha256'][:16])}...</li>" for g in cal.logs)
    names = cal.correlation_names
    corr = "<tr><th></th>" + "".join(f"<th>{html.escape(n.split('.')[-1])}</th>" for n in names) + "</tr>"
    for i, n in enumerate(names):
        corr += f"<tr><th>{html.escape(n)}</th>" + "".join(
            f"<td style='background:rgba(200,0,0,{min(abs(c), 1.0) * 0.6:.2f})'>{c:+.2f}</td>"
            for c in np.asarray(cal.correlation)[i]) + "</tr>"
    figs_html = "".join(f"<figure><img src='{f}' alt='{html.escape(c)}'><figcaption>{html.escape(c)}</figcaption>"
                        "</figure>" for f, c in figs)
    nrep = cal.fit.get("design_replicates")
    design = (f", and of {nrep} repeats of the plan on the calibrated model, each calibrated again "
              "(--design-bootstrap: the run-to-run spread)") if nrep else (
              " (one log: the run-to-run spread is not in them; --design-bootstrap N adds it)")
    page = f"""<!doctype html><html><head><meta charset="utf-8"><title>clutchctl calibration</title>
<style>body{{font-family:sans-serif;max-width:1000px;margin:2em auto}}td,th{{padding:2px 8px;border-bottom:1px solid #ddd;font-size:90%}}
tr.not-identified{{color:#a00}}tr.weak{{color:#a60}}img{{max-width:100%}}table{{border-collapse:collapse}}</style></head><body>
<h1>Calibration, valveset {cal.valveset} (base preset: {html.escape(cal.base)})</h1>
<p>clutchctl {html.escape(cal.version)}, {html.escape(cal.date)}. Logs:</p><ul>{logs}</ul>
<h2>Parameters</h2><p>95 % intervals: the wider of the Jacobian's (cluster-robust, one cluster per segment)
and a bootstrap's over segments{design}. Not identified: held at the preset.</p>
<table><tr><th>parameter</th><th>unit</th><th>preset</th><th>estimate</th><th>95 % interval</th><th>verdict</th><th>why</th></tr>
{''.join(rows)}</table>
{figs_html}
<h2>Correlation of the estimates</h2><table>{corr}</table>
<h2>Fit statistics</h2><table>{stats}</table>
</body></html>"""
    path = os.path.join(directory, "index.html")
    with open(path, "w", encoding="utf-8") as f:
        f.write(page)
    return path
