"""FMI 2.0 co-simulation FMUs of the controller tick and of the plant (docs/FMU.md).

``export_fmu`` (``clutchctl fmu export OUT.fmu``) zips the FMU library the wheel ships
(``clutchctl_fmu.so``, built with the extension: no compiler needed) with a
``modelDescription.xml`` and the configuration in ``resources/clutchctl.cfg``. The variable
table (names, valueReferences, units, limits, start values) comes from the library itself
(``clutchctl_fmu_describe``), so the description and the binary cannot disagree.

``cosimulate`` is a small co-simulation master (FMPy's ``FMU2Slave``, extra ``fmu``): the two
FMUs in closed loop, in the order of :func:`clutchctl.simulate`, for a bit-identical trajectory.
"""
from __future__ import annotations

import argparse
import ctypes
import functools
import hashlib
import math
import re
import tempfile
import uuid
import zipfile
from pathlib import Path
from typing import Any, Dict, List, NamedTuple, Optional, Sequence, Tuple, Union, get_args
from xml.etree import ElementTree as ET

import numpy as np

from . import _core, sequences
from ._extras import require
from .params import (ControllerKind, ControllerName, PlantKind, Valveset, _flat_fields, _is_clutch_file,
                     controller_list, controller_params, controller_type, plant_argument, plant_params,
                     plant_preset)

LIBRARY = "clutchctl_fmu.so"
MODEL_IDENTIFIERS = {"controller": "clutchctl_controller", "plant": "clutchctl_plant"}
CONFIG = "clutchctl.cfg"
# A fixed time stamp for every zip entry: the same export gives the same bytes.
_ZIP_TIME = (1980, 1, 1, 0, 0, 0)


class Variable(NamedTuple):
    """One row of the library's variable table (SI units; "" where none)."""
    vr: int
    name: str
    type: str         # Real, Integer, Boolean
    causality: str    # parameter, input, output
    variability: str  # fixed, continuous, discrete
    unit: str
    start: Optional[float]
    min: Optional[float]
    max: Optional[float]
    description: str


def library_path() -> Path:
    """The FMU library installed in the package (built with the extension by the wheel)."""
    path = Path(__file__).with_name(LIBRARY)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: this clutchctl was installed without its FMU library "
                                "(build the wheel with scikit-build-core: pip install .)")
    return path


@functools.lru_cache(maxsize=None)
def _describe_fn() -> Any:
    fn = ctypes.CDLL(str(library_path())).clutchctl_fmu_describe
    fn.argtypes = [ctypes.c_char_p]
    fn.restype = ctypes.c_char_p
    return fn


def _number(text: str) -> Optional[float]:
    return float(text) if text else None


def describe(config: str) -> Tuple[float, List[Variable]]:
    """(period [s], variables) of a configuration text, from the library; ValueError with the
    library's message for one the FMU would refuse (its parameters validated as at start)."""
    text = _describe_fn()(config.encode()).decode()
    if text.startswith("error\t"):
        raise ValueError(text[len("error\t"):])
    period, variables = 0.0, []
    for line in text.splitlines():
        f = line.split("\t")
        if f[0] == "period":
            period = float(f[1])
        elif f[0] == "var":
            variables.append(Variable(int(f[1]), f[2], f[3], f[4], f[5], f[6], _number(f[7]),
                                      _number(f[8]), _number(f[9]), f[10]))
    return period, variables


# ------------------------------------------------------------------ configuration
def _leaf_number(value: Any) -> float:
    if isinstance(value, bool):
        return float(value)
    if hasattr(value, "__int__") and not isinstance(value, float):
        return float(int(value))  # enums (FlowModel) and integers
    return float(value)


def _leaf(obj: Any, path: str) -> float:
    for part in path.split("."):
        obj = getattr(obj, part)
    return _leaf_number(obj)


def _changed(params: Any, preset: Any, skip: Tuple[str, ...] = ()) -> Dict[str, float]:
    """Dotted leaf paths whose value differs from the preset's (NaN equals NaN): the export's
    overrides, so that an unset parameter keeps following valveset and controller/preset."""
    out = {}
    for path, _ in _flat_fields(type(params)):
        a, b = _leaf(params, path), _leaf(preset, path)
        if path not in skip and not (a == b or (math.isnan(a) and math.isnan(b))):
            out[path] = a
    return out


def _config_text(kind: str, values: Dict[str, float], guid: str = "") -> str:
    lines = ["# clutchctl FMU configuration: start values of the parameters (SI units)", f"kind = {kind}"]
    if guid:
        lines.append(f"guid = {guid}")
    lines += [f"{k} = {v!r}" for k, v in values.items()]
    return "\n".join(lines) + "\n"


def controller_config(valveset: Valveset = 1, controller: ControllerKind = "III", full_state: bool = False,
                      **overrides: Any) -> Dict[str, float]:
    """The controller FMU's parameter start values: the preset, then overrides as for
    :func:`clutchctl.controller_params` (flat SI keywords: ``eps=1e-5``, ``Kl=4500``)."""
    kind = controller_type(controller)
    cp = controller_params(valveset, kind, **overrides)
    preset = _core.valveset_controller(int(valveset), kind)
    return {"valveset": float(valveset), "controller": float(int(kind)), "full_state": float(bool(full_state)),
            **_changed(cp, preset, skip=("type",))}


def plant_config(valveset: Valveset = 1, preset: PlantKind = "paper", **overrides: Any) -> Dict[str, float]:
    """The plant FMU's parameter start values: the preset ('paper', 'realistic', 'truck'), then
    overrides as for :func:`clutchctl.plant_params`."""
    if _is_clutch_file(preset):
        # A calibration: its base preset, and every calibrated field as a start value.
        from .calibration.result import read_clutch_toml
        choice = plant_preset(read_clutch_toml(preset)["base"])
        pp = plant_params(valveset, plant=preset, **overrides)
    else:
        choice = plant_preset(preset)
        pp = plant_params(valveset, plant=choice, **overrides)
    return {"valveset": float(valveset), "preset": float(int(choice)),
            **_changed(pp, _core.valveset_plant(int(valveset), choice))}


# ------------------------------------------------------------------ model description
_SI = {  # unit symbol -> exponents of the SI base units (FMI BaseUnit attributes)
    "1": {}, "m": {"m": 1}, "s": {"s": 1}, "kg": {"kg": 1}, "K": {"K": 1}, "rad": {"rad": 1},
    "N": {"kg": 1, "m": 1, "s": -2}, "Pa": {"kg": 1, "m": -1, "s": -2}, "J": {"kg": 1, "m": 2, "s": -2},
}


def base_unit(unit: str) -> Dict[str, int]:
    """SI base exponents of a unit as the field descriptions write it: space-separated factors
    with ``^n`` powers, each ``/`` dividing by the factor or parenthesised group after it
    ("J/(kg K)", "N s/m", "m^2", "1/Pa")."""
    tokens = re.findall(r"[()/]|[^\s()/]+", unit)
    pos = 0

    def atom() -> Dict[str, int]:
        nonlocal pos
        tok = tokens[pos]
        pos += 1
        if tok == "(":
            inner = product(")")
            pos += 1
            return inner
        name, _, power = tok.partition("^")
        if name not in _SI:
            raise ValueError(f"unit {unit!r}: unknown symbol {name!r}")
        return {k: v * int(power or 1) for k, v in _SI[name].items()}

    def product(end: Optional[str]) -> Dict[str, int]:
        nonlocal pos
        out: Dict[str, int] = {}
        while pos < len(tokens) and tokens[pos] != end:
            sign = 1
            if tokens[pos] == "/":
                sign, pos = -1, pos + 1
            for k, v in atom().items():
                out[k] = out.get(k, 0) + sign * v
        return {k: v for k, v in out.items() if v}

    return product(None)


# Parameters whose integer codes name something: FMI Enumerations (set with fmi2SetInteger, as
# before), their items the names the API takes (controller_type, plant_preset, flow=...).
def _enumerations() -> Dict[str, Tuple[str, List[Tuple[str, int, str]]]]:
    ctl = [(n, int(controller_type(n)), controller_type(n).name.lower()) for n in get_args(ControllerName)]
    return {"controller": ("clutchctl.Controller", ctl),
            "preset": ("clutchctl.PlantPreset",
                       [(k.lower(), int(v), f"the {k.lower()} plant") for k, v in _core.PlantPreset.__members__.items()]),
            "flow": ("clutchctl.FlowModel",
                     [(k.lower(), int(v), f"{k.lower()} valve flow") for k, v in _core.FlowModel.__members__.items()])}


# How tools show positions and pressures: unit -> (display unit, factor: display = factor * value).
DISPLAY_UNITS = {"m": ("mm", 1e3), "Pa": ("bar", 1e-5)}
# DefaultExperiment: the benchmark played twice (Figs. 5-7); the fixed-step RK4 of the plant
# and the controller's tick use no tolerance, the value is for tools that want one.
TOLERANCE = 1e-6


def _num(x: float, integer: bool = False) -> str:
    if integer:
        return str(int(x))
    return "NaN" if math.isnan(x) else repr(float(x))


def _start(v: Variable) -> str:
    assert v.start is not None
    if v.type == "Boolean":
        return "true" if v.start else "false"
    return _num(v.start, v.type == "Integer")


def model_description(kind: str, variables: Sequence[Variable], period: float, guid: str, model_name: str,
                      description: str, version: str) -> str:
    """modelDescription.xml (FMI 2.0, co-simulation) of the variables ``describe`` gave."""
    root = ET.Element("fmiModelDescription", {
        "fmiVersion": "2.0", "modelName": model_name, "guid": guid, "description": description,
        "author": "the clutchctl developers", "version": version, "license": "MIT",
        "generationTool": f"clutchctl {version}", "variableNamingConvention": "structured",
        "numberOfEventIndicators": "0"})
    ET.SubElement(root, "CoSimulation", {
        "modelIdentifier": MODEL_IDENTIFIERS[kind], "needsExecutionTool": "false",
        "canHandleVariableCommunicationStepSize": "true", "canInterpolateInputs": "false",
        "maxOutputDerivativeOrder": "0", "canRunAsynchronuously": "false",
        "canBeInstantiatedOnlyOncePerProcess": "false", "canNotUseMemoryManagementFunctions": "true",
        "canGetAndSetFMUstate": "false", "canSerializeFMUstate": "false",
        "providesDirectionalDerivative": "false"})
    units = sorted({v.unit for v in variables if v.unit and v.type == "Real"})
    if units:
        defs = ET.SubElement(root, "UnitDefinitions")
        for u in units:
            unit = ET.SubElement(defs, "Unit", {"name": u})
            ET.SubElement(unit, "BaseUnit", {k: str(e) for k, e in base_unit(u).items()})
            if u in DISPLAY_UNITS:
                shown, factor = DISPLAY_UNITS[u]
                ET.SubElement(unit, "DisplayUnit", {"name": shown, "factor": repr(factor)})
    enums = {name: e for name, e in _enumerations().items() if any(v.name == name for v in variables)}
    if enums:
        types = ET.SubElement(root, "TypeDefinitions")
        for type_name, items in enums.values():
            enum = ET.SubElement(ET.SubElement(types, "SimpleType", {"name": type_name}), "Enumeration")
            for item, value, text in items:
                ET.SubElement(enum, "Item", {"name": item, "value": str(value), "description": text})
    stop = round(len(sequences.benchmark(2)) * period, 9)
    ET.SubElement(root, "DefaultExperiment", {"startTime": "0.0", "stopTime": repr(stop),
                                              "tolerance": repr(TOLERANCE), "stepSize": repr(period)})
    mv = ET.SubElement(root, "ModelVariables")
    outputs = []
    for index, v in enumerate(variables, start=1):
        attrs = {"name": v.name, "valueReference": str(v.vr), "description": v.description,
                 "causality": v.causality, "variability": v.variability}
        if v.causality == "output":
            attrs["initial"] = "calculated"
            outputs.append(index)
        sv = ET.SubElement(mv, "ScalarVariable", attrs)
        typed: Dict[str, str] = {}
        if v.causality != "output":
            typed["start"] = _start(v)
        if v.type != "Boolean":
            for key in ("min", "max"):
                bound = getattr(v, key)
                if bound is not None:
                    typed[key] = _num(bound, v.type == "Integer")
        if v.type == "Real" and v.unit:
            typed["unit"] = v.unit
            if v.unit in DISPLAY_UNITS:
                typed["displayUnit"] = DISPLAY_UNITS[v.unit][0]
        if v.name in enums and v.type == "Integer":
            ET.SubElement(sv, "Enumeration", {"declaredType": enums[v.name][0], **typed})
        else:
            ET.SubElement(sv, v.type, typed)
    ms = ET.SubElement(root, "ModelStructure")
    # No output depends on an input at the same instant: the controller samples its inputs at
    # a step's start, the plant's outputs are its state (no direct feedthrough).
    for tag in ("Outputs", "InitialUnknowns"):
        group = ET.SubElement(ms, tag)
        for index in outputs:
            ET.SubElement(group, "Unknown", {"index": str(index), "dependencies": ""})
    ET.indent(root)
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"


# ------------------------------------------------------------------ export
def export_fmu(path: Union[str, Path], kind: str = "controller", valveset: Valveset = 1,
               controller: ControllerKind = "III", preset: PlantKind = "paper", full_state: bool = False,
               **overrides: Any) -> Path:
    """Writes an FMI 2.0 co-simulation FMU to ``path``: ``kind='controller'`` (the tick of
    ``controller`` for ``valveset``; inputs x1 [m], p [Pa], x1_ref [m]; outputs supply_cmd,
    exhaust_cmd, ...) or ``kind='plant'`` (the ``preset`` plant; inputs supply_cmd, exhaust_cmd;
    outputs x1, x2, p, ...). Overrides: flat SI keywords as for :func:`clutchctl.simulate`;
    they become the parameters' start values. Deterministic: the same call gives the same bytes."""
    from . import __version__
    if Path(path).suffix.lower() != ".fmu":
        raise ValueError(f"{path}: an FMU's file name ends in .fmu")
    if kind == "controller":
        values = controller_config(valveset, controller, full_state, **overrides)
        names = {controller_type(n): n for n in get_args(ControllerName)}
        name = f"clutchctl controller {names[controller_type(controller)]} (valveset {valveset})"
        text = ("The 1 ms controller tick of clutchctl (Langjord & Johansen 2011): inputs sampled at "
                "each step's start, valve commands held over the step")
    elif kind == "plant":
        if full_state:
            raise ValueError("full_state is a controller parameter")
        values = plant_config(valveset, preset, **overrides)
        label = (f"calibrated {Path(preset).name}" if _is_clutch_file(preset)
                 else plant_preset(preset).name.lower())
        name = f"clutchctl plant {label} (valveset {valveset})"
        text = ("The simulated electropneumatic clutch actuator of clutchctl (model (1), RK4): valve "
                "commands held over each step")
    else:
        raise ValueError(f"kind must be 'controller' or 'plant', got {kind!r}")
    lib = library_path().read_bytes()
    period, variables = describe(_config_text(kind, values))
    digest = hashlib.sha256(lib + _config_text(kind, values).encode() + __version__.encode()).hexdigest()
    guid = "{" + str(uuid.UUID(digest[:32])) + "}"
    xml = model_description(kind, variables, period, guid, name, text, __version__)
    out = Path(path)
    entries = {
        "modelDescription.xml": xml.encode(),
        f"binaries/linux64/{MODEL_IDENTIFIERS[kind]}.so": lib,
        f"resources/{CONFIG}": _config_text(kind, values, guid).encode(),
    }
    with zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as z:
        for arc, data in entries.items():
            info = zipfile.ZipInfo(arc, _ZIP_TIME)
            info.compress_type = zipfile.ZIP_DEFLATED
            info.external_attr = (0o755 if arc.endswith(".so") else 0o644) << 16
            z.writestr(info, data)
    return out


# ------------------------------------------------------------------ co-simulation master
CONTROLLER_SIGNALS = ("supply_cmd", "exhaust_cmd", "w", "law", "reason", "timing_limited", "x2_hat",
                      "x3_hat", "x3_err", "z1", "z2", "z3", "V1", "V2", "s")
PLANT_SIGNALS = ("x1", "x2", "x3", "p", "x1_meas", "p_meas", "air_in", "air_out", "supply_open",
                 "exhaust_open")


class _Slave:
    """One FMU instantiated by FMPy, its variables by name."""

    def __init__(self, fmpy: Any, path: Path, workdir: str, name: str, start: Dict[str, float]) -> None:
        from fmpy.fmi2 import FMU2Slave
        md = fmpy.read_model_description(str(path))
        self.vars = {v.name: v for v in md.modelVariables}
        unzipped = fmpy.extract(str(path), unzipdir=str(Path(workdir) / name))
        self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipped,
                             modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
        self.fmu.instantiate()
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        for key, value in start.items():
            self.set([key], [value])
        self.fmu.exitInitializationMode()

    def vrs(self, names: Sequence[str], type_: str) -> List[int]:
        missing = [n for n in names if n not in self.vars or self.vars[n].type != type_]
        if missing:
            raise KeyError(f"no {type_} variables {missing} in this FMU")
        return [self.vars[n].valueReference for n in names]

    def set(self, names: Sequence[str], values: Sequence[float]) -> None:
        for n, value in zip(names, values):
            t = self.vars[n].type
            setter = {"Real": self.fmu.setReal, "Integer": self.fmu.setInteger, "Enumeration": self.fmu.setInteger,
                      "Boolean": self.fmu.setBoolean}[t]
            setter([self.vars[n].valueReference], [value if t == "Real" else int(value)])

    def readers(self, names: Sequence[str]) -> List[Tuple[Any, List[int], List[int]]]:
        """(getter, valueReferences, column indices) per variable type of ``names``."""
        out = []
        for t, getter in (("Real", self.fmu.getReal), ("Integer", self.fmu.getInteger),
                          ("Boolean", self.fmu.getBoolean)):
            idx = [i for i, n in enumerate(names) if self.vars[n].type == t]
            if idx:
                out.append((getter, [self.vars[names[i]].valueReference for i in idx], idx))
        return out


def _read(readers: List[Tuple[Any, List[int], List[int]]], row: np.ndarray) -> None:
    for getter, vrs, idx in readers:
        row[idx] = getter(vrs)


def cosimulate(controller_fmu: Union[str, Path], plant_fmu: Union[str, Path], reference: Any, *,
               controller_start: Optional[Dict[str, float]] = None,
               plant_start: Optional[Dict[str, float]] = None) -> Dict[str, np.ndarray]:
    """The closed loop of the two FMUs over ``reference`` (positions [m], one per period),
    stepped by FMPy in the order of :func:`clutchctl.simulate`: at t_k the plant's sample
    (x1_meas, p_meas) and x1_ref = reference[k] go to the controller, its step gives the
    command, the plant's step holds it over [t_k, t_k+1] (Gauss-Seidel; a Jacobi master delays
    the command by one period). Returns the signals as simulate names them, sampled at t_k
    (plant state and the command computed at t_k). Needs FMPy (extra ``fmu``)."""
    fmpy = require("fmpy", "clutchctl fmu / cosimulate")
    ref = np.ascontiguousarray(reference, dtype=float)
    n = len(ref)
    with tempfile.TemporaryDirectory(prefix="clutchctl-fmu-") as work:
        ctl = _Slave(fmpy, Path(controller_fmu), work, "controller", controller_start or {})
        plant = _Slave(fmpy, Path(plant_fmu), work, "plant", plant_start or {})
        period = float(plant.fmu.getReal(plant.vrs(["period"], "Real"))[0])
        ctl_period = float(ctl.fmu.getReal(ctl.vrs(["period"], "Real"))[0])
        if ctl_period != period:
            raise ValueError(f"the controller's period {ctl_period} s is not the plant's {period} s")
        ctl_names = [s for s in CONTROLLER_SIGNALS if s in ctl.vars]
        plant_names = [s for s in PLANT_SIGNALS if s in plant.vars]
        ctl_rows = np.zeros((n, len(ctl_names)))
        plant_rows = np.zeros((n, len(plant_names)))
        ctl_read, plant_read = ctl.readers(ctl_names), plant.readers(plant_names)
        meas = plant.vrs(["x1_meas", "p_meas"], "Real")
        ctl_in = ctl.vrs(["x1", "p", "x1_ref"], "Real")
        cmd_out = ctl.vrs(["supply_cmd", "exhaust_cmd"], "Boolean")
        cmd_in = plant.vrs(["supply_cmd", "exhaust_cmd"], "Boolean")
        try:
            for k in range(n):
                t = k * period  # the FMUs count periods: no summed step sizes
                _read(plant_read, plant_rows[k])
                x1, p = plant.fmu.getReal(meas)
                ctl.fmu.setReal(ctl_in, [x1, p, ref[k]])
                ctl.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=period)
                _read(ctl_read, ctl_rows[k])
                plant.fmu.setBoolean(cmd_in, ctl.fmu.getBoolean(cmd_out))
                plant.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=period)
        finally:
            for s in (ctl, plant):
                s.fmu.terminate()
                s.fmu.freeInstance()
    out: Dict[str, np.ndarray] = {"t": np.arange(n) * period, "ref": ref.copy()}
    for names, rows, slave in ((plant_names, plant_rows, plant), (ctl_names, ctl_rows, ctl)):
        for i, name in enumerate(names):
            t = slave.vars[name].type
            out[name] = rows[:, i] if t == "Real" else rows[:, i].astype(np.int8)
    return out


# ------------------------------------------------------------------ command line
def _cmd_export(args: argparse.Namespace) -> int:
    from .cli_common import UserError, key_values as _key_values
    overrides = _key_values(args.set, "--set", "Kl=4500")
    kind = "plant" if args.plant else "controller"
    if args.preset is not None and not args.plant:
        raise UserError("--preset is a plant option: give --plant too")
    if args.controller is not None and args.plant:
        raise UserError("--controller is a controller option: the plant FMU has none (drop --controller or --plant)")
    try:
        path = export_fmu(args.out, kind, args.valveset, args.controller or "III", args.preset or "paper",
                          args.full_state, **overrides)
    except TypeError as e:  # an unknown override key
        raise UserError(str(e)) from None
    _, variables = describe(zipfile.ZipFile(path).read(f"resources/{CONFIG}").decode())
    counts = {c: sum(v.causality == c for v in variables) for c in ("parameter", "input", "output")}
    print(f"{path}: FMI 2.0 co-simulation FMU of the {kind} ({MODEL_IDENTIFIERS[kind]}), "
          f"{counts['input']} inputs, {counts['output']} outputs, {counts['parameter']} parameters")
    return 0


def register_cli(subparsers: Any) -> None:
    """Adds ``clutchctl fmu export``."""
    f = subparsers.add_parser("fmu", help="FMI 2.0 co-simulation FMUs of the controller and the plant",
                              description="FMUs for Simulink, Modelica tools, FMPy (docs/FMU.md).")
    sub = f.add_subparsers(dest="fmu_cmd", required=True, metavar="ACTION")
    e = sub.add_parser("export", help="write an FMU of the controller (default) or of the plant",
                       description="Writes OUT.fmu: the controller tick (inputs x1 [m], p [Pa], x1_ref [m]; "
                                   "outputs supply_cmd, exhaust_cmd, ...) or, with --plant, the plant "
                                   "(inputs supply_cmd, exhaust_cmd; outputs x1, x2, p, ...). 1 ms steps.")
    e.add_argument("out", metavar="OUT.fmu", help="the FMU file to write")
    e.add_argument("--plant", action="store_true", help="the plant instead of the controller")
    e.add_argument("--valveset", type=int, choices=(1, 2), default=1, help="Appendix A preset (default 1)")
    e.add_argument("--controller", default=None, help=controller_list("III"))
    e.add_argument("--preset", default=None, type=plant_argument, metavar="{paper,realistic,truck,FILE.toml}",
                   help="plant preset with --plant (default paper), or a calibration of `clutchctl calibrate`")
    e.add_argument("--full-state", action="store_true",
                   help="controller: use the input x2 instead of the velocity filter")
    e.add_argument("--set", action="append", metavar="KEY=VALUE",
                   help="a parameter's start value in SI units, e.g. --set Kl=4500 --set eps=1e-5")
    e.set_defaults(fn=_cmd_export)
