"""The ``clutchctl`` command line: simulate the clutch actuator under the dual-mode controller
and compare configurations. Positions in mm, pressures in Pa or bar, as each option says.

  clutchctl simulate --valveset 1 --controller III --plot benchmark.png
  clutchctl simulate --sequence my.csv --smooth 0.1 --plant truck --json
  clutchctl compare --valveset 2 --controller I II III --plot
  clutchctl compare --config "valveset=1,controller=II" --config "1/III,eps=1e-5"

Other modules add subcommands through ``register_cli(subparsers)``: each adds its parsers with
``set_defaults(fn=callable(args) -> int)`` and reports a user's mistake by raising
:class:`UserError`, ValueError or OSError (one line on stderr, exit 2; set
``CLUTCHCTL_TRACEBACK=1`` to see the traceback of a ValueError / OSError instead).
"""
from __future__ import annotations

import argparse
import importlib
import contextlib
import json
import logging
import os
import select
import signal
import sys
from typing import Any, Dict, Iterator, List, NoReturn, Optional, Tuple

from . import __version__, interop, metrics, sequences, tune_malloc
from ._extras import MissingExtra
# The helpers plugins share live in cli_common (no plugin imports this module, which loads them);
# the old private names stay for callers outside the package.
from .cli_common import STRING_PARAMS, UserError, key_values as _key_values, plots as _plots
from .cli_common import positive_float as _positive_float, positive_int as _positive_int
from .cli_common import positive_seconds, value as _value
from .params import (PLANTS, plant_choice, controller_list, controller_params, plant_argument, plant_params,
                     split_overrides)
from .progress import Progress
from .sim import simulate

EXIT_USAGE = 2
# The reader of stdout went away (`clutchctl simulate | head -1`): what a shell reports for a
# tool that SIGPIPE ended.
EXIT_PIPE = 128 + signal.SIGPIPE
EXIT_TEXT = ("exit status: 0 done; 1 a runtime failure or a negative result (replay: the commands "
             "differ); 2 a usage, configuration or input error (one line on stderr); 3 replay: the log "
             "holds no clutchctl traffic; 130 interrupted; "
             f"{EXIT_PIPE} the reader of stdout went away (as SIGPIPE: nothing printed)")
# The modules of this package that add subcommands.
PLUGIN_MODULES = ("stability", "fitting", "canbridge", "replay", "evaluate", "fmu", "montecarlo",
                  "calibration.cli", "xcp", "monitor")
# Units of the logged signals (the one table is clutchctl.interop.UNITS).
SIGNAL_UNITS = interop.UNITS
PLANT_TEXT = {"paper": "paper plant", "realistic": "realistic valves", "truck": "truck plant"}


class _Parser(argparse.ArgumentParser):
    """argparse, but a usage mistake is one line (argparse prints the usage block too)."""

    def error(self, message: str) -> NoReturn:
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message} (see '{self.prog} --help')\n")


# ---------------------------------------------------------------------------------------------
# Configurations

def _base_config(args: argparse.Namespace) -> Dict[str, Any]:
    """The plant / controller options shared by simulate and compare, as simulate() keywords."""
    over: Dict[str, Any] = {}
    if args.eps is not None:
        over["eps"] = args.eps
    if args.noise_x1_um is not None:
        over["x1_noise"] = args.noise_x1_um * 1e-6
    if args.noise_p_pa is not None:
        over["p_noise"] = args.noise_p_pa
    if args.seed is not None:
        over["seed"] = args.seed
    if args.substeps is not None:
        over["substeps"] = args.substeps
    over.update(_key_values(args.set, "--set", "Kl=4500"))
    plant_only = _key_values(getattr(args, "plant_set", None), "--plant-set", "Kl=3200")
    plant = plant_name(args.plant, True if args.realistic else None, "--plant")
    cfg = {"plant": plant, "realistic": plant != "paper", "full_state": bool(args.full_state),
           "overrides": over}
    if plant_only:
        cfg["plant_overrides"] = plant_only
    return cfg


def plant_name(plant: Optional[str], realistic: Optional[bool], what: str) -> str:
    """'paper' / 'realistic' / 'truck' from a plant name and the older realistic flag (both
    given must agree); a contradiction is a UserError naming ``what``."""
    if plant is not None and plant.lower().endswith(".toml"):
        if realistic is False:
            raise UserError(f"{what}: realistic=false contradicts the calibrated plant {plant!r}")
        return plant  # a calibration file: read (and checked) by plant_params
    try:
        return plant_choice(plant, realistic).name.lower()
    except ValueError as e:
        raise UserError(f"{what}: {e}") from None


def _cfg_plant(cfg: Dict[str, Any]) -> str:
    return cfg.get("plant") or ("realistic" if cfg["realistic"] else "paper")




def parse_config(spec: str, base: Dict[str, Any]) -> Dict[str, Any]:
    """A --config SPEC: comma-separated KEY=VALUE items (valveset, controller, plant, realistic,
    full_state, label, noise_x1_um, noise_p_pa, or any parameter in SI units such as eps, k, Kl,
    seed) and optionally one shorthand VALVESET/CONTROLLER item such as '2/III'."""
    cfg = {"valveset": base["valveset"], "controller": base["controller"], "plant": _cfg_plant(base),
           "full_state": base["full_state"], "overrides": dict(base["overrides"]), "label": None}
    plant: Optional[str] = None
    realistic: Optional[bool] = None
    for item in (s.strip() for s in spec.split(",")):
        if not item:
            continue
        key, sep, val = item.partition("=")
        key = key.strip()
        if not sep:
            vs, slash, ctrl = item.partition("/")
            if not slash or not vs.strip() or not ctrl.strip():
                raise UserError(f"--config {spec!r}: {item!r} is neither KEY=VALUE nor VALVESET/CONTROLLER "
                                "(e.g. '2/III')")
            cfg["valveset"], cfg["controller"] = _value(vs), ctrl.strip()
        elif key in ("valveset", "controller", "label"):
            cfg[key] = _value(val) if key == "valveset" else val.strip()
        elif key == "plant":
            plant = val.strip()
        elif key in ("realistic", "full_state"):
            v = _value(val)
            if not isinstance(v, bool) and v not in (0, 1):
                raise UserError(f"--config {spec!r}: {key} must be true or false, got {val!r}")
            if key == "realistic":
                realistic = bool(v)
            else:
                cfg[key] = bool(v)
        elif key in ("noise_x1_um", "noise_p_pa"):
            v = _value(val)
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                raise UserError(f"--config {spec!r}: {key} must be a number, got {val!r}")
            cfg["overrides"]["x1_noise" if key == "noise_x1_um" else "p_noise"] = v * (1e-6 if key == "noise_x1_um" else 1.0)
        elif key:
            v = _value(val)
            if isinstance(v, str) and key not in STRING_PARAMS:
                raise UserError(f"--config {spec!r}: {key} must be a number (SI units) or true/false, got {val!r}")
            cfg["overrides"][key] = v
        else:
            raise UserError(f"--config {spec!r}: empty key in {item!r}")
    if plant is not None or realistic is not None:
        cfg["plant"] = plant_name(plant, realistic, f"--config {spec!r}")
    cfg["realistic"] = cfg["plant"] != "paper"
    cfg["spec"] = spec
    return cfg


def describe(cfg: Dict[str, Any]) -> str:
    """'valveset 1, controller III, paper plant, eps=1e-05'"""
    plant = _cfg_plant(cfg)
    parts = [f"valveset {cfg['valveset']}", f"controller {cfg['controller']}",
             PLANT_TEXT.get(plant, f"calibrated plant {os.path.basename(plant)}")]
    if cfg.get("full_state"):
        parts.append("true velocity")
    o = cfg["overrides"]
    if "x1_noise" in o:
        parts.append(f"x1 noise {o['x1_noise'] * 1e6:g} um")
    if "p_noise" in o:
        parts.append(f"p noise {o['p_noise']:g} Pa")
    parts += [f"{k}={v:g}" if isinstance(v, float) else f"{k}={v}" for k, v in o.items()
              if k not in ("x1_noise", "p_noise")]
    return ", ".join(parts)


def _short_label(cfg: Dict[str, Any]) -> str:
    if cfg.get("label"):
        return cfg["label"]
    parts = [f"VS{cfg['valveset']} {cfg['controller']}"]
    if _cfg_plant(cfg) != "paper":
        parts.append(_cfg_plant(cfg))
    if cfg.get("full_state"):
        parts.append("true velocity")
    for k, v in cfg.get("plant_overrides", {}).items():
        parts.append(f"plant {k}={v:g}" if isinstance(v, float) else f"plant {k}={v}")
    for k, v in cfg["overrides"].items():
        if k == "x1_noise" and isinstance(v, (int, float)):
            parts.append(f"x1 noise {v * 1e6:g} um")
        elif k == "p_noise" and isinstance(v, (int, float)):
            parts.append(f"p noise {v:g} Pa")
        else:
            parts.append(f"{k}={v:g}" if isinstance(v, float) else f"{k}={v}")
    return " ".join(parts[:1]) + (" (" + ", ".join(parts[1:]) + ")" if len(parts) > 1 else "")


def _run(cfg: Dict[str, Any], ref: Any, what: str = "") -> Any:
    try:
        plant_only = cfg.get("plant_overrides")
        if plant_only:
            # The plant differs from what the controller believes (a worn or replaced clutch):
            # build both explicitly, the plant-only values on the plant alone.
            c_over, p_over = split_overrides(cfg["overrides"])
            cp = controller_params(cfg["valveset"], cfg["controller"], **c_over)
            pp = plant_params(cfg["valveset"], plant=_cfg_plant(cfg), **{**p_over, **plant_only})
            return simulate(ref, cp, plant=pp, full_state=cfg["full_state"])
        return simulate(ref, cfg["controller"], cfg["valveset"], plant=_cfg_plant(cfg),
                        full_state=cfg["full_state"], **cfg["overrides"])
    except (ValueError, TypeError) as e:
        raise UserError(f"{what}{e}") from None


def _sequence(args: argparse.Namespace) -> sequences.Sequence:
    name = args.sequence
    try:
        if name in sequences.BUILTIN:
            seq = sequences.builtin(name, args.repeats)
        elif os.path.splitext(name)[1].lower() in (".csv", ".toml"):
            seq = sequences.repeat(sequences.load(name), 1 if args.repeats is None else args.repeats)
        else:
            raise UserError(f"--sequence {name!r}: not a built-in sequence ({', '.join(sequences.BUILTIN)}) "
                            "nor a .csv / .toml file")
        if args.smooth:
            try:
                ref = sequences.smooth(seq.ref, args.smooth, args.smooth_shape)
            except ValueError as e:
                raise UserError(f"--smooth {args.smooth:g}: {e}") from None
            seq = sequences.Sequence(ref, f"{seq.label}, smoothed ({args.smooth_shape} ramps of {args.smooth:g} s)",
                                     None, seq.period)
    except OSError as e:
        raise UserError(f"--sequence {name!r}: {e.strerror or e}") from None
    except ValueError as e:
        raise UserError(str(e)) from None
    return seq


def _default_plot(args: argparse.Namespace, stem: str) -> Optional[str]:
    if args.plot is None:
        return None
    path = stem if args.plot == "" else args.plot
    if os.path.splitext(path)[1].lower() not in (".png", ".svg", ".pdf"):
        raise UserError(f"--plot {path!r}: the file must end in .png, .svg or .pdf")
    return path


def _seq_stem(args: argparse.Namespace) -> str:
    name = args.sequence
    return name if name in sequences.BUILTIN else os.path.splitext(os.path.basename(name))[0]


def _write(what: str, path: str, writer: Any) -> None:
    try:
        writer(path)
    except OSError as e:
        raise UserError(f"{what} {path!r}: {e.strerror or e}") from None


def write_csv(run: Any, path: str) -> None:
    """Every logged signal, one row per 1 ms, header 'name[unit]' on every column ("1":
    dimensionless, "mixed": V1, V2, s; 12 significant digits; the .npz output is exact)."""
    interop.write_csv(run, path)


def write_npz(run: Any, path: str, meta: Dict[str, Any]) -> None:
    """Every logged signal under its own name (exact), plus 'meta_json' (configuration, units)."""
    import numpy as np
    np.savez_compressed(path, **{n: run[n] for n in run.keys()},
                        meta_json=np.array(json.dumps({**meta, "units": SIGNAL_UNITS})))


def _note(args: argparse.Namespace, text: str) -> None:
    # With --json on stdout, stdout is for the JSON alone.
    print(text, file=sys.stderr if args.json == "-" else sys.stdout)


def _emit_json(args: argparse.Namespace, doc: Dict[str, Any]) -> bool:
    """--json: the document on stdout (bare --json) or into FILE; False without --json."""
    if not args.json:
        return False
    text = json.dumps(metrics.to_jsonable(doc), indent=2)
    if args.json == "-":
        print(text)
    else:
        def dump(p: str) -> None:
            with open(p, "w") as f:
                f.write(text + "\n")
        _write("--json", args.json, dump)
    return args.json == "-"


# --mdf / --parquet: (writer, the optional module it needs, checked before the run).
_DATA_WRITERS = {"mdf": (interop.write_mdf, "asammdf"), "parquet": (interop.write_parquet, "pyarrow.parquet")}


def _check_writers(args: argparse.Namespace) -> None:
    from ._extras import require
    for what, (_, module) in _DATA_WRITERS.items():
        if getattr(args, what, None):
            require(module, f"--{what}")


# ---------------------------------------------------------------------------------------------
# Subcommands

def _cmd_simulate(args: argparse.Namespace) -> int:
    base = _base_config(args)
    cfg = {"valveset": args.valveset, "controller": args.controller, **base, "label": None}
    plot = _default_plot(args, f"clutchctl-{_seq_stem(args)}.png")
    plots = _plots() if plot else None
    _check_writers(args)
    seq = _sequence(args)
    stages = 1 + bool(plot) + bool(args.csv) + bool(args.npz) + bool(args.mdf) + bool(args.parquet)
    with Progress(stages, "clutchctl simulate") as bar:
        bar.set_note(f"simulating {seq.duration:g} s")
        run = _run(cfg, seq.ref)
        steps = metrics.step_metrics(run)
        totals = metrics.run_metrics(run, steps=steps)
        bar.advance(note="")
        title = f"{describe(cfg)}\n{seq.label}, {seq.duration:g} s"
        if plot:
            bar.set_note("plotting")
            _write("--plot", plot, lambda p: plots.plot_run(run, p, title))
            bar.advance()
        meta = {"sequence": seq.label, "config": describe(cfg), "valveset": cfg["valveset"],
                "controller": cfg["controller"], "plant": cfg["plant"], "realistic": cfg["realistic"],
                "full_state": cfg["full_state"], "overrides": cfg["overrides"]}
        if args.csv:
            bar.set_note("writing CSV")
            _write("--csv", args.csv, lambda p: write_csv(run, p))
            bar.advance()
        if args.npz:
            _write("--npz", args.npz, lambda p: write_npz(run, p, meta))
            bar.advance()
        for what, (writer, _) in _DATA_WRITERS.items():
            path = getattr(args, what)
            if path:
                bar.set_note(f"writing {what}")
                _write(f"--{what}", path, lambda p: writer(run, p, meta))
                bar.advance()
    files = {"plot": plot, "csv": args.csv, "npz": args.npz}
    files.update({what: getattr(args, what) for what in _DATA_WRITERS if getattr(args, what)})
    if args.json and args.json != "-":
        files["json"] = args.json
    out = {**meta, "duration_s": seq.duration, "steps": [s.as_dict() for s in steps],
           "run": totals, "files": files}
    if not _emit_json(args, out):
        print(f"{seq.label}, {seq.duration:g} s; {describe(cfg)}")
        print(metrics.format_table(steps, totals))
    for what, path in files.items():
        if path:
            _note(args, f"{what} written to {path}")
    return 0


def _cmd_compare(args: argparse.Namespace) -> int:
    base = _base_config(args)
    vss, ctrls = args.valveset or [1], args.controller or ["I", "II", "III"]
    if args.config:
        if len(args.valveset or []) > 1 or len(args.controller or []) > 1:
            raise UserError("give either --config specs or lists of --valveset / --controller, not both")
        # A single --valveset / --controller is the default of every spec.
        base.update(valveset=vss[0], controller=ctrls[0] if args.controller else "III")
        cfgs = [parse_config(spec, base) for spec in args.config]
    else:
        cfgs = [{**base, "overrides": dict(base["overrides"]), "valveset": v, "controller": c, "label": None}
                for v in vss for c in ctrls]
    plot = _default_plot(args, "clutchctl-compare.png")
    plots = _plots() if plot else None
    seq = _sequence(args)
    labels = [_short_label(c) for c in cfgs]
    if len(set(labels)) != len(labels):
        raise UserError("two configurations are the same (or share a label): " +
                        next(lab for lab in labels if labels.count(lab) > 1))
    results: List[Tuple[str, Dict[str, Any], Any, list, dict]] = []
    with Progress(len(cfgs) + bool(plot), "clutchctl compare") as bar:
        for i, (cfg, label) in enumerate(zip(cfgs, labels)):
            bar.set_note(label)
            what = f"--config {cfg['spec']!r}: " if "spec" in cfg else f"{label}: "
            run = _run(cfg, seq.ref, what)
            steps = metrics.step_metrics(run)
            results.append((label, cfg, run, steps, metrics.run_metrics(run, steps=steps)))
            bar.advance()
        if plot:
            bar.set_note("plotting")
            title = f"{seq.label}, {seq.duration:g} s"
            _write("--plot", plot, lambda p: plots.plot_compare([(r[0], r[2]) for r in results], p, title))
            bar.advance()
    out = {"sequence": seq.label, "duration_s": seq.duration, "plot": plot,
           "configs": [{"label": lab, "config": describe(cfg), "valveset": cfg["valveset"],
                        "controller": cfg["controller"], "plant": cfg["plant"],
                        "realistic": cfg["realistic"],
                        "full_state": cfg["full_state"], "overrides": cfg["overrides"],
                        "run": tot, "steps": [s.as_dict() for s in st]}
                       for lab, cfg, _, st, tot in results]}
    if not _emit_json(args, out):
        print(f"{seq.label}, {seq.duration:g} s")
        print(metrics.format_comparison([(r[0], r[4]) for r in results]))
        lo, hi = (v * 1e3 for v in metrics.ENGAGE_AREA)
        print(f"  req met: engage-area steps (targets {lo:g}-{hi:g} mm) within 0.2 mm by 0.1 s and "
              "with end |e| < 0.2 mm; worst: over those steps")
    for what, path in (("plot", plot), ("json", None if args.json == "-" else args.json)):
        if path:
            _note(args, f"{what} written to {path}")
    return 0


# ---------------------------------------------------------------------------------------------
# Parser

def _add_common(p: argparse.ArgumentParser) -> Any:
    """Sequence, plant and output options; returns the output group."""
    seq = p.add_argument_group("sequence")
    seq.add_argument("--sequence", default="benchmark", metavar="NAME|FILE",
                     help="built-in 'benchmark' (the reconstruction of Fig. 2; default), or a .csv "
                          "(t_end_s,ref_mm or time_s,position_mm) or .toml ([[step]] until_s, ref_mm) file")
    seq.add_argument("--repeats", type=_positive_int, default=None,
                     help="times the sequence is played (default: 2 for the benchmark, as in Figs. 5-7; 1 for files)")
    seq.add_argument("--smooth", type=_positive_float, default=0.0, metavar="SECONDS",
                     help="replace each step by a smooth ramp of this duration (clutch release)")
    seq.add_argument("--smooth-shape", choices=sequences.SHAPES, default="cosine",
                     help="ramp shape for --smooth (default: cosine)")
    plant = p.add_argument_group("plant and controller")
    plant.add_argument("--plant", type=plant_argument, default=None, metavar="{paper,realistic,truck,FILE.toml}",
                       help="paper (Appendix A, ideal valves; default), realistic (valve delays of Tables "
                            "II, IV, orifice flow, 16 l/s exhaust) or truck (realistic plus piston friction, "
                            "a supply tank, off-datasheet valve capacities, ECU quantisation), or FILE.toml: a calibration of `clutchctl calibrate`")
    plant.add_argument("--realistic", action="store_true", help="the same as --plant realistic")
    plant.add_argument("--full-state", action="store_true",
                       help="give the controller the true velocity instead of the filtered estimate")
    plant.add_argument("--eps", type=float, default=None, help="switching level eps_bar of controller III")
    plant.add_argument("--noise-x1-um", type=_positive_float, default=None, metavar="UM",
                       help="position measurement noise, standard deviation [um]")
    plant.add_argument("--noise-p-pa", type=_positive_float, default=None, metavar="PA",
                       help="pressure measurement noise, standard deviation [Pa]")
    plant.add_argument("--seed", type=int, default=None, help="noise seed")
    plant.add_argument("--substeps", type=_positive_int, default=None, help="RK4 steps per 1 ms period")
    plant.add_argument("--set", action="append", metavar="KEY=VALUE",
                       help="any controller or plant parameter in SI units, e.g. --set Kl=4500 --set k=300 "
                            "(a key both know, such as Kl, goes to both)")
    plant.add_argument("--plant-set", action="append", metavar="KEY=VALUE",
                       help="a plant parameter the controller does not know, e.g. a worn clutch: "
                            "--plant-set Kl=3200 (the controller keeps its preset)")
    out = p.add_argument_group("output")
    out.add_argument("--json", nargs="?", const="-", default=None, metavar="FILE",
                     help="metrics as JSON: on stdout (bare --json, or --json -), or into FILE")
    return out


# ---------------------------------------------------------------------------------------------
# Diagnostics: every module logs to its logger (logging.getLogger(__name__), as python-can's do
# under "can"); -v / -q choose what of it reaches stderr, for our loggers and python-can's.

# verbosity (-v count minus -q count) -> the level of clutchctl's loggers, of python-can's.
_LEVELS = {-2: (logging.ERROR, logging.ERROR), -1: (logging.WARNING, logging.WARNING),
           0: (logging.INFO, logging.WARNING), 1: (logging.DEBUG, logging.INFO), 2: (logging.DEBUG, logging.DEBUG)}


def _add_verbosity(parser: argparse.ArgumentParser) -> None:
    """-v / -q on ``parser`` and every subcommand under it, so they go before or after it."""
    parser.add_argument("-v", "--verbose", action="count", default=argparse.SUPPRESS,
                        help="more diagnostics on stderr: -v clutchctl's debug messages and python-can's "
                             "info, -vv python-can's debug too")
    parser.add_argument("-q", "--quiet", action="count", default=argparse.SUPPRESS,
                        help="fewer diagnostics on stderr: -q warnings and errors only, -qq errors only")
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub in set(action.choices.values()):
                _add_verbosity(sub)


class _Stderr(logging.StreamHandler):  # type: ignore[type-arg]
    """A handler on sys.stderr as it is at each message (a caller or a test may replace it)."""

    @property  # type: ignore[override]
    def stream(self) -> Any:
        return sys.stderr

    @stream.setter
    def stream(self, _: Any) -> None:
        pass


class _Format(logging.Formatter):
    """'clutchctl simulate: warning: text'; info without its level; python-can's with its logger."""

    def __init__(self, prog: str) -> None:
        super().__init__()
        self.prog = prog

    def format(self, record: logging.LogRecord) -> str:
        level = "" if record.levelno == logging.INFO else f"{record.levelname.lower()}: "
        name = "" if record.name.split(".")[0] == __package__ else f"{record.name}: "
        return f"{self.prog}: {level}{name}{record.getMessage()}"


@contextlib.contextmanager
def _diagnostics(args: argparse.Namespace) -> Iterator[None]:
    """Our loggers' and python-can's messages on stderr at the levels of -v / -q while the
    command runs; the handler and the levels as they were afterwards."""
    verbosity = max(-2, min(2, getattr(args, "verbose", 0) - getattr(args, "quiet", 0)))
    handler = _Stderr()
    handler.setFormatter(_Format(f"clutchctl {args.cmd}"))
    loggers = [logging.getLogger(n) for n in (__package__, "can")]
    before = [lg.level for lg in loggers]
    for lg, level in zip(loggers, _LEVELS[verbosity]):
        lg.setLevel(level)
        lg.addHandler(handler)
    try:
        yield
    finally:
        for lg, level in zip(loggers, before):
            lg.removeHandler(handler)
            lg.setLevel(level)


def build_parser(plugins: Optional[Tuple[str, ...]] = None) -> argparse.ArgumentParser:
    """The parser, with the subcommands of the ``plugins`` modules (default PLUGIN_MODULES)."""
    ap = _Parser(prog="clutchctl", description=__doc__.split("\n\n")[0], epilog=EXIT_TEXT,
                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--version", action="version", version=f"clutchctl {__version__}")
    sub = ap.add_subparsers(dest="cmd", required=True, metavar="COMMAND")

    s = sub.add_parser("simulate", help="run a clutch sequence on the simulated plant: metrics, plot, data",
                       description="Runs a reference sequence (default: the benchmark, a reconstruction of "
                                   "Fig. 2, played twice) in closed loop and prints the metrics per step.")
    s.add_argument("--valveset", type=int, choices=(1, 2), default=1, help="Appendix A preset (default 1)")
    s.add_argument("--controller", default="III", help=controller_list("III"))
    out = _add_common(s)
    out.add_argument("--plot", nargs="?", const="", default=None, metavar="FILE",
                     help="figure like Figs. 5-7, .png, .svg or .pdf (default name: clutchctl-<sequence>.png)")
    out.add_argument("--csv", metavar="FILE", help="every logged signal at 1 ms, CSV (units in the header)")
    out.add_argument("--npz", metavar="FILE", help="every logged signal at 1 ms, numpy .npz (exact)")
    out.add_argument("--mdf", metavar="FILE", help="every logged signal, MDF4 (.mf4; asammdf, extra 'mdf')")
    out.add_argument("--parquet", metavar="FILE",
                     help="every logged signal, parquet (pandas + pyarrow, extra 'parquet')")
    s.set_defaults(fn=_cmd_simulate)

    c = sub.add_parser("compare", help="several configurations on the same sequence: one table, one figure",
                       description="Runs several configurations on one sequence. Either --config specs, "
                                   "or every combination of --valveset and --controller (default: "
                                   "valveset 1 with I, II, III). Options outside --config apply to all.")
    c.add_argument("--config", action="append", metavar="SPEC",
                   help="e.g. 'valveset=1,controller=III,eps=1e-5,label=tuned' or '2/III,Kl=4500' "
                        "(keys: valveset, controller, plant, realistic, full_state, label, noise_x1_um, noise_p_pa, "
                        "or any parameter in SI units)")
    c.add_argument("--valveset", type=int, choices=(1, 2), nargs="+", help="valvesets to combine")
    c.add_argument("--controller", nargs="+", help=f"controllers to combine: {controller_list()}")
    out = _add_common(c)
    out.add_argument("--plot", nargs="?", const="", default=None, metavar="FILE",
                   help="comparison figure, .png, .svg or .pdf (default name: clutchctl-compare.png)")
    c.set_defaults(fn=_cmd_compare)

    for name in PLUGIN_MODULES if plugins is None else plugins:
        before = set(sub.choices)
        importlib.import_module(f"{__package__}.{name}").register_cli(sub)
        for cmd in set(sub.choices) - before:
            sub.choices[cmd].set_defaults(_plugin=True)
    _add_verbosity(ap)
    return ap


def _stdout_reader_gone() -> bool:
    """Whether stdout is a pipe whose reading end is closed (Linux reports POLLERR for it)."""
    try:
        fd = sys.stdout.fileno()
    except (AttributeError, OSError, ValueError):  # replaced by a non-file (captured output)
        return False
    poll = select.poll()
    poll.register(fd, 0)  # POLLERR and POLLHUP are reported whatever the mask
    return any(events & select.POLLERR for _, events in poll.poll(0))


def main(argv: Optional[List[str]] = None) -> int:
    """Runs one command; returns the exit code (argparse's own exits included, so callers and
    tests get a code rather than SystemExit). Output into a pipe whose reader went away (``|
    head``) ends the command quietly with EXIT_PIPE, as SIGPIPE ends a C tool (Python ignores
    the signal, so the write fails instead; the signal itself would also end the process in
    the middle of a socket write). The command is a program of its own, so it takes glibc's
    malloc settings that keep a run's freed log for the next (clutchctl.tune_malloc)."""
    tune_malloc()
    try:
        rc = _main(argv)
        sys.stdout.flush()  # what the interpreter would flush at exit, while we can still catch
        return rc
    except BrokenPipeError:
        if not _stdout_reader_gone():
            raise
        # The unwritten rest goes nowhere, so the interpreter's last flush fails no more.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return EXIT_PIPE


def _main(argv: Optional[List[str]]) -> int:
    ap = build_parser()
    try:
        args = ap.parse_args(argv)
    except SystemExit as e:  # --help (0) or a usage mistake (2), already printed
        return e.code if isinstance(e.code, int) else EXIT_USAGE
    fn = getattr(args, "fn", None) or getattr(args, "func", None)
    if fn is None:
        ap.error(f"command {args.cmd!r} has no handler")
    # Plugin commands report bad input as ValueError / OSError (their own API's errors); ours
    # convert at the point of input and raise UserError, so anything else from them is a bug.
    # A missing optional dependency is one line naming its extra, for any command.
    expected: Tuple[type, ...] = (UserError, MissingExtra)
    if getattr(args, "_plugin", False) and os.environ.get("CLUTCHCTL_TRACEBACK") != "1":
        expected = (UserError, MissingExtra, ValueError, OSError)
    try:
        with _diagnostics(args):
            rc = fn(args)
    except expected as e:
        if isinstance(e, BrokenPipeError) and _stdout_reader_gone():
            raise  # not the input's fault: main() ends quietly
        # One line, whatever the message underneath looks like.
        text = " ".join(str(e).split("\n")[0].split()) or type(e).__name__
        print(f"clutchctl {args.cmd}: error: {text}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print("clutchctl: interrupted", file=sys.stderr)
        return 130
    return 0 if rc is None else int(rc)


if __name__ == "__main__":
    sys.exit(main())
