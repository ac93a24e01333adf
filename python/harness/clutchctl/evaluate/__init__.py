"""The controller evaluation matrix (docs/CONTROL.md): every controller on every plant, load
error, noise seed and sequence, summarised into markdown tables, a pass-rate heat map and the
trajectories of the worst cells.

    >>> from clutchctl import evaluate
    >>> table = evaluate.run(evaluate.REDUCED)          # a numpy structured array, one row per cell
    >>> print(evaluate.report(table))                    # markdown
    >>> [(t.name, t.measured, t.met) for t in evaluate.check_targets(table)]   # IV's targets

A *cell* is (valveset, plant, load, seed, sequence, controller):

* plant: the preset by name ('paper', 'realistic', 'truck'; :func:`clutchctl.plant_params`), with
  measurement noise (x1 5 um, p 200 Pa std; the truck's ECU quantisation comes on top) and the
  noise ``seed``;
* load: the plant's clutch against the controller's preset ('nominal', 'Kl x0.8' ... 'Ll x1.2':
  one parameter scaled, 'other clutch': Kl and Ll of the other valveset's preset); the controller
  always keeps its preset's model;
* sequence: 'benchmark' (9 s), 'random N' (seeded random clutch sequences, ~9 s: targets in the
  engage area and over the stroke, dwells of 0.3-1 s; the evaluation seeds are not the ones
  baselines are tuned on) or 'smooth' (an engagement ramp 0 -> 16 mm, then slow ramps down
  through the engage area with dwells, played twice);
* controller: a name :func:`clutchctl.controller_params` knows ('II', 'III', 'IV', ...) or an
  ablation of IV, 'IV-<switch>' with that switch of ``ControllerParams.robust`` off.

The paper plant has ideal valves without delays, so a controller there believes in ideal valves
(``robust.valves = ValveBelief()``); on the realistic and truck plants it keeps the datasheet's
(Table II). The valve capacity spread of the truck is not in any belief: it is what IV's
rated-flow adaptation is for.

The package's modules: ``matrix`` (the dimensions and the sequences' references), ``cells``
(one cell's run and metrics, running the matrix), ``table`` (reductions), ``targets`` (IV's
targets), ``report`` (figures, markdown, JSON) and ``cli`` (``clutchctl evaluate``). Every
name is here too, as ``clutchctl.evaluate.<name>``.
"""
from __future__ import annotations

from .cells import (cell_metrics, controller_for, feasibility, fill_time, load_overrides, plant_for,
                    reach_bound, run, run_cell, simulate_cell, smallest_moves)
from .cli import register_cli
from .matrix import (ABLATIONS, CONTROLLERS, FILL_TARGET, FULL, LOADS, NOISE, PER, PLANTS, RANDOM_DWELL,
                     RANDOM_ENGAGE_SHARE, RANDOM_MIN_STEP, RANDOM_SEEDS, RANDOM_STROKE, REDUCED,
                     REFERENCE_CONTROLLER, SEEDS, SEQUENCE_S, SEQUENCES, SMOOTH_POINTS, TARGET_CONTROLLER,
                     VALVESETS, Matrix, random_steps, reference)
from .report import extreme_cell, plot_heatmap, plot_worst, report, to_json, worst_cells
from .table import COLUMNS, markdown_table, summary
from .targets import CELL_KEYS, Target, _no_worse, check_targets, fill_times

_CELL_KEYS = CELL_KEYS  # the name the tests and older callers use

__all__ = ["ABLATIONS", "CONTROLLERS", "FULL", "LOADS", "Matrix", "REDUCED", "SEQUENCES", "Target",
           "check_targets", "fill_time", "reference", "report", "run", "run_cell", "summary"]
