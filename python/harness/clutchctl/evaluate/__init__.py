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
* load: the plant's clutch against the controller's preset ('nominal', 'Kl x0.75' ... 'Ll x1.25':
  one parameter scaled, 'other clutch': Kl and Ll of the other valveset's preset); the controller
  always keeps its preset's model;
* sequence: 'benchmark' (9 s), 'random N' (seeded random clutch sequences, ~9 s: targets in the
  engage area and over the stroke, dwells of 0.3-1 s; the evaluation seeds are not the ones
  baselines are tuned on) or 'smooth' (an engagement ramp 0 -> 16 mm, then slow ramps down
  through the engage area with dwells, played twice); on a plant that changes while it runs (one
  controller object throughout): 'wear N' (20 minutes of a random sequence while the clutch
  wears: Kl -25 %, Ll +15 %, valve capacities -20 %, closing delays +40 %) and 'sag N' (120 s
  while the supply sags from 9.5 to 7 bar and recovers); :func:`changes` gives the schedule;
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

from .cells import (END_FINE_MM, TRIP_REASONS, at_bound, cell_metrics, controller_for, feasibility, fill_time, load_overrides, plant_for,
                    reach_bound, run, run_cell, simulate_cell, smallest_moves)
from .cli import register_cli
from .matrix import (ABLATIONS, CHANGE_KINDS, CHANGING, CHANGING_CONTROLLERS, CHANGING_SEQUENCES,
                     FULL_CONSTANT, SAG_POINTS, SAG_S, TUNING, TUNING_CHANGING_SEQUENCES, TUNING_SEEDS,
                     WEAR_END, WEAR_S, AnyMatrix, Matrices, changes, is_changing, parts_of, with_axes,
                     CONTROLLERS, FILL_TARGET, FULL, LOADS, NOISE, PER, PLANTS, RANDOM_DWELL,
                     RANDOM_ENGAGE_SHARE, RANDOM_MIN_STEP, RANDOM_SEEDS, RANDOM_STROKE, REDUCED,
                     REFERENCE_CONTROLLER, SEEDS, SEQUENCE_S, SEQUENCES, SMOOTH_POINTS, TARGET_CONTROLLER,
                     VALVESETS, Matrix, random_steps, reference)
from .report import extreme_cell, table_from_json, plot_heatmap, plot_worst, report, to_json, worst_cells
from .table import COLUMNS, markdown_table, summary
from .targets import (BY_DESIGN, CELL_KEYS, GATE, GateRow, cell_label, gate, END_ERROR_MAX_MM, END_FINE_SHARE, LIMIT_CYCLE_MAX_MM, OPENINGS_MAX,
                      Target, _no_worse, check_targets, fill_times)

_CELL_KEYS = CELL_KEYS  # the name the tests and older callers use

__all__ = ["ABLATIONS", "CHANGING", "CONTROLLERS", "FULL", "LOADS", "Matrices", "Matrix", "REDUCED", "SEQUENCES",
           "TUNING", "Target", "changes",
           "check_targets", "fill_time", "reference", "report", "run", "run_cell", "summary"]
