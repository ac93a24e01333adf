"""``clutchctl evaluate``: the matrix from the command line."""
from __future__ import annotations

import argparse
import json
import logging
import os
import time
from typing import Any

from ..calibration.result import read_clutch_toml
from ..cli_common import plots, positive_int as _positive_int
from ..params import controller_list, plant_argument
from .cells import controller_for, run
from .matrix import CONTROLLERS, FULL, REDUCED, TUNING, parts_of, with_axes
from .report import plot_heatmap, plot_worst, report, table_from_json, to_json

log = logging.getLogger("clutchctl.evaluate")  # the name the command's messages always had

# ---------------------------------------------------------------------------------------------
# CLI

def _cmd(args: argparse.Namespace) -> int:
    matrix = REDUCED if args.reduced else TUNING if args.set == "tuning" else FULL
    if args.part is not None:
        parts = parts_of(matrix)
        if args.part >= len(parts):
            raise ValueError(f"--part {args.part}: this matrix has {len(parts)} part(s), 0 to {len(parts) - 1}")
        matrix = parts[args.part]
    if args.controller:
        matrix = with_axes(matrix, controllers=tuple(args.controller))
    if args.plant:
        # A calibration (clutch.toml) is a plant of the matrix on its own valveset.
        files = [p for p in args.plant if p.lower().endswith(".toml")]
        vsets = {read_clutch_toml(f)["valveset"] for f in files}
        if len(vsets) > 1:
            raise ValueError("--plant: the calibration files are of different valvesets")
        matrix = with_axes(matrix, plants=tuple(args.plant),
                           valvesets=tuple(vsets) or parts_of(matrix)[0].valvesets)
    for name in {c for m in parts_of(matrix) for c in m.controllers}:  # a bad name fails here, not in a worker
        controller_for(name, 1, "paper")
    if args.plot_dir:
        plots()  # matplotlib checked before the runs
        os.makedirs(args.plot_dir, exist_ok=True)
    t0 = time.monotonic()
    if args.from_json:
        docs = []
        for path in args.from_json:
            with open(path) as f:
                docs.append(json.load(f))
        table = table_from_json(docs)
        if len(table) != len(matrix):
            raise ValueError(f"--from-json: the files hold {len(table)} cells, the matrix {len(matrix)}")
        wall = None
    else:
        table = run(matrix, executor=None if args.executor == "process" else args.executor,
                    max_workers=args.workers)
        wall = time.monotonic() - t0
    heat, figs = None, []
    if args.plot_dir:
        heat = plot_heatmap(table, os.path.join(args.plot_dir, "pass_rate_heatmap.png"))
        figs = plot_worst(table, args.plot_dir)
    link_dir = os.path.dirname(os.path.abspath(args.markdown)) if args.markdown else args.plot_dir
    text = report(table, figures=figs, heatmap=heat, link_dir=link_dir,
                  wall_s=wall, workers=args.workers, matrix=matrix)
    if args.markdown:
        with open(args.markdown, "w") as f:
            f.write(text + "\n")
    else:
        print(text)
    if args.json:
        with open(args.json, "w") as f:
            json.dump(to_json(table), f, indent=1)
    log.info("%d cells in %.1f s", len(matrix), time.monotonic() - t0)
    return 0


def register_cli(subparsers: Any) -> None:
    """Adds ``clutchctl evaluate``."""
    s = subparsers.add_parser("evaluate", help="the controller evaluation matrix: tables, heat map, worst cells",
                              description="Runs every controller on every valveset, plant, load error, noise "
                                          "seed and sequence (docs/CONTROL.md) and prints markdown tables.")
    s.add_argument("--reduced", action="store_true", help="the small CI matrix (II and IV, a few cells per plant)")
    s.add_argument("--set", choices=("eval", "tuning"), default="eval",
                   help="the evaluation matrix (default) or the tuning matrix (random 1001-1005, wear/sag 1001, "
                        "noise seeds 101, 102: what IV is tuned on)")
    s.add_argument("--part", type=int, default=None, metavar="N",
                   help="only part N of the matrix: 0 the constant plant, 1 the changing plant (wear, sag)")
    s.add_argument("--plant", action="append", type=plant_argument, metavar="{paper,realistic,truck,FILE.toml}",
                   help="the matrix's plants (repeatable; default all three presets); a calibration of "
                        "`clutchctl calibrate` (clutch.toml) runs on its own valveset, its loads perturbed as a "
                        "preset's")
    s.add_argument("--controller", nargs="+", metavar="NAME",
                   help=f"controllers instead of the matrix's (default: {' '.join(CONTROLLERS)}): "
                        f"{controller_list()}")
    s.add_argument("--executor", choices=("process", "serial", "dask"), default="process",
                   help="process pool (default), in this process, or a local dask.distributed cluster")
    s.add_argument("--workers", type=_positive_int, default=None, help="worker processes (default: the CPU count)")
    s.add_argument("--plot-dir", metavar="DIR", help="write the heat map and the worst cells' trajectories here")
    s.add_argument("--markdown", metavar="FILE", help="write the report here instead of stdout")
    s.add_argument("--json", metavar="FILE", help="every cell, the summaries and the targets as JSON")
    s.add_argument("--from-json", nargs="+", metavar="FILE",
                   help="report the cells of these --json files (the matrix's parts, in order) instead of running "
                        "them; the matrix options say which matrix they are")
    s.set_defaults(fn=_cmd)
