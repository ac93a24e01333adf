"""Parameter objects: the valveset presets of Appendix A with keyword overrides, validated.

All values are SI (m, m/s, Pa, kg/s, s). Overrides are flat keywords, looked up on the object
first and then on its ``model``, ``gains`` and ``timing`` parts (and the baselines' ``pid`` and
``smc``), so ``Kl=4500`` sets the load parameter, ``k=300`` the backstepping gain and ``kp=3e7``
the PID's.
"""
from __future__ import annotations

import functools
import numbers
import os
from typing import Any, Dict, Literal, Optional, Union

import numpy as np

from . import _core

# The names the API documents (the functions also take 'local', 'global', ..., any case, 1-6):
# the C++ table's numerals, every help's list. The Literal is for type checkers, which cannot
# read the table; tests/python/test_params_doc.py checks that it spells the same names.
CONTROLLER_NAMES = tuple(paper for paper, _, _ in _core.controller_type_names())
ControllerName = Literal["I", "II", "III", "IV", "PID", "SMC"]
Valveset = Literal[1, 2]
PlantName = Literal["paper", "realistic", "truck"]
ControllerKind = Union[ControllerName, "_core.ControllerType"]

# Every accepted spelling, from the one table in C++ (controller/controller.hpp, as clutchd and
# the C API read it): the numeral and the word in any case, and the enum's number.
_KINDS = {key: kind for paper, word, kind in _core.controller_type_names()
          for key in (paper.lower(), word, str(int(kind)))}
# The parts of ControllerParams whose fields are flat overrides (the baselines' gains too).
CONTROLLER_PARTS = ("model", "gains", "timing", "pid", "smc")
_FLOWS = {"ideal": _core.FlowModel.IDEAL, "orifice": _core.FlowModel.ORIFICE}


def controller_type(kind: ControllerKind) -> _core.ControllerType:
    """'I' / 'II' / 'III' / 'IV' / 'PID' / 'SMC' (or 'local' / 'global' / 'combined' / 'robust',
    1 to 6) to the enum."""
    if isinstance(kind, _core.ControllerType):
        return kind
    key = str(kind).strip().lower()
    if key not in _KINDS:
        names = CONTROLLER_NAMES
        raise ValueError(f"controller must be {_one_of(names)} "
                         f"({', '.join(_KINDS[n.lower()].name.lower() for n in names)}), got {kind!r}")
    return _KINDS[key]


def _one_of(items: Any) -> str:
    return ", ".join(items[:-1]) + " or " + items[-1]


def controller_list(default: Optional[str] = None) -> str:
    """Every controller name, from ControllerName, with the core's enum name where it differs:
    'I (local), II (global), III (combined), IV (robust), PID or SMC', and '; default III' when a
    default is given. The one list every --controller help shows."""
    names = [n if controller_type(n).name == n else f"{n} ({controller_type(n).name.lower()})"
             for n in CONTROLLER_NAMES]
    return _one_of(names) + (f"; default {default}" if default else "")


def check_valveset(valveset: Any) -> int:
    if valveset not in (1, 2, "1", "2", "I", "II"):
        raise ValueError(f"valveset must be 1 or 2, got {valveset!r}")
    return {"I": 1, "II": 2}.get(valveset, int(valveset))


@functools.lru_cache(maxsize=None)
def fields_of(cls: type) -> Dict[str, dict]:
    # Built once per class: fields() makes its dicts anew on every call, which was most of the
    # cost of a parameter override (a Monte Carlo case sets ~15 of them per run).
    return {f["name"]: f for f in cls.fields()}


def _field(target: Any, key: str) -> Optional[dict]:
    """The C++ visitor's description of field ``key`` of ``target`` (None if it has none)."""
    cls = type(target)
    return fields_of(cls).get(key) if hasattr(cls, "fields") else None


def typed_value(key: str, info: dict, value: Any) -> Any:
    """``value`` as the field's type, or TypeError naming the field: bools only for bool fields
    (no 1 for True), numbers (not bools) for float fields, whole numbers (not bools, not 4.0)
    for int fields, the enum or struct itself for the others. Ranges are validate()'s (the
    visitor's limits)."""
    kind = info["kind"]
    if kind == "bool":
        if not isinstance(value, (bool, np.bool_)):
            raise TypeError(f"{key} must be true or false, got {value!r}")
        return bool(value)
    if kind == "float":
        if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
            raise TypeError(f"{key} must be a number, got {value!r}")
        return float(value)
    if kind == "int":
        if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Integral):
            raise TypeError(f"{key} must be a whole number, got {value!r}")
        return int(value)
    if not isinstance(value, info["type"]):  # an enum or a nested parameter struct
        raise TypeError(f"{key} must be a {info['type'].__name__}, got {value!r}")
    return value


def _apply(obj: Any, overrides: dict, parts: tuple) -> None:
    for key, value in overrides.items():
        for part, target in ((None, obj), *((p, getattr(obj, p)) for p in parts)):
            if not key.startswith("_") and hasattr(target, key) and not callable(getattr(target, key)):
                if key == "type":
                    value = controller_type(value)
                elif key == "flow" and isinstance(value, str):
                    if value.lower() not in _FLOWS:
                        raise ValueError(f"flow must be 'ideal' or 'orifice', got {value!r}")
                    value = _FLOWS[value.lower()]
                info = _field(target, key)
                if info is not None:
                    value = typed_value(key, info, value)
                try:
                    setattr(target, key, value)
                except TypeError as e:
                    if info is not None and info["kind"] == "int":
                        # A whole number the C++ type cannot hold (seed=-1, 2**64): the range,
                        # in validate()'s words.
                        name = key if part is None else f"{part}.{key}"
                        raise ValueError(f"invalid {type(obj).__name__}: {name} must be {info['limits']} "
                                         f"(got {value!r})") from None
                    raise TypeError(f"{key}: {e}") from None
                break
        else:
            raise TypeError(f"unknown parameter {key!r} for {type(obj).__name__}")


def _validated(obj: Any) -> Any:
    msg = obj.validate()
    if msg:
        raise ValueError(f"invalid {type(obj).__name__}: {msg}")
    return obj


def controller_params(valveset: Valveset = 1, controller: ControllerKind = "III", *,
                      belief: Any = None, **overrides: Any) -> _core.ControllerParams:
    """Controller configuration: Appendix A preset for ``valveset`` (1 or 2), law ``controller``
    ('I' local, 'II' global, 'III' dual mode, 'IV', 'PID', 'SMC'), then keyword overrides (SI
    units).

    belief: what the controller believes about its clutch, from a calibration (a
    :class:`clutchctl.calibration.Calibration`, a clutch.toml path of ``clutchctl calibrate``, or
    a PlantParams): its model (load curve, mass, damping, volumes, supply pressure) and, for IV,
    its valves (capacities, latencies, orifice flow), so that IV's load estimate starts from the
    calibrated curve and its first move is sized on the real valves. Overrides apply after it.

    >>> p = controller_params(2, "III", eps=1e-5, k=12.0)
    >>> p = controller_params(2, "IV", belief="clutch.toml")
    """
    vs = check_valveset(valveset)
    p = _core.valveset_controller(vs, controller_type(controller))
    if "type" in overrides and controller_type(overrides["type"]) != p.type:
        # The preset depends on the law (IV's valve belief, the baselines' gains): type set on
        # another law's preset would run neither, under the other law's name.
        raise ValueError(f"type={overrides['type']} contradicts controller {controller}: choose the law "
                         f"as the controller (controller='{overrides['type']}', --controller "
                         f"{overrides['type']}), which loads its preset")
    if belief is not None:
        _apply_belief(p, belief, vs)
    _apply(p, overrides, CONTROLLER_PARTS)
    return _validated(p)


def _apply_belief(p: Any, belief: Any, valveset: int) -> None:
    """Sets the controller's model (and IV's valve belief) from a calibrated plant."""
    if _is_clutch_file(belief):
        from .calibration.result import plant_from_file
        plant = plant_from_file(belief, valveset)
    elif isinstance(belief, _core.PlantParams):
        plant = belief
    elif hasattr(belief, "plant_params") and hasattr(belief, "valveset"):
        if belief.valveset != valveset:
            raise ValueError(f"belief: calibrated for valveset {belief.valveset}, not valveset {valveset}")
        plant = belief.plant_params
    else:
        raise TypeError(f"belief must be a Calibration, a clutch.toml path or PlantParams, got {belief!r}")
    # One definition, in C++ (node/calibration_file.cpp), shared with clutchd's controller.belief.
    q = _core.node.apply_belief(p, plant)
    p.model = q.model
    p.robust = q.robust


PLANTS = ("paper", "realistic", "truck")
PlantKind = Union[PlantName, "_core.PlantPreset"]


_PRESETS = {name: getattr(_core.PlantPreset, name.upper()) for name in PLANTS}


def plant_preset(plant: PlantKind) -> _core.PlantPreset:
    """'paper' / 'realistic' / 'truck' (or the enum) to the PlantPreset."""
    preset = plant if isinstance(plant, _core.PlantPreset) else _PRESETS.get(str(plant).strip().lower())
    if preset is None:
        raise ValueError(f"plant must be one of {', '.join(PLANTS)}, got {plant!r}")
    return preset


def plant_choice(plant: Optional[PlantKind], realistic: Optional[bool]) -> _core.PlantPreset:
    """The preset from ``plant`` and the older ``realistic`` flag. Both given must agree:
    realistic=False is the paper plant only; realistic=True the realistic plant or the truck
    (which has the realistic valves too)."""
    if plant is None:
        return _core.PlantPreset.REALISTIC if realistic else _core.PlantPreset.PAPER
    preset = plant_preset(plant)
    if realistic is not None and bool(realistic) == (preset == _core.PlantPreset.PAPER):
        raise ValueError(f"realistic={bool(realistic)} contradicts plant={plant!r}")
    return preset


def plant_params(valveset: Valveset = 1, realistic: Optional[bool] = None, *,
                 plant: Optional[PlantKind] = None, **overrides: Any) -> _core.PlantParams:
    """Simulated-actuator configuration: the preset ``plant`` for ``valveset``, then keyword
    overrides (SI units), e.g. ``x1_noise=5e-6`` [m], ``p_quant=100`` [Pa], ``seed=3``.

    plant: a calibration file ('clutch.toml', from ``clutchctl calibrate``; its valveset must
    match), or 'paper' (Appendix A, ideal valves; the default), 'realistic' (adds the Table II valve
    delays, the Table IV dead time, orifice flow and the 16 l/s exhaust) or 'truck' (realistic
    plus piston friction, a supply tank with a governed compressor, valve capacities off the
    datasheet and ECU sensor quantisation). ``realistic=True`` is the older spelling of
    plant='realistic'; giving both, they must agree.

    >>> p = plant_params(2, plant="truck", Kl=4500.0)
    """
    if _is_clutch_file(plant):
        # A calibration (clutchctl calibrate): its base preset with the calibrated fields.
        from .calibration.result import plant_from_file
        if realistic is False:
            raise ValueError(f"realistic=False contradicts the calibrated plant {os.fspath(plant)!r}")
        return plant_from_file(plant, check_valveset(valveset), **overrides)
    p = _core.valveset_plant(check_valveset(valveset), plant_choice(plant, realistic))
    _apply(p, overrides, ("model",))
    return _validated(p)


def plant_argument(text: str) -> str:
    """A command line's --plant: a preset name (lower case) or a calibration file (FILE.toml of
    ``clutchctl calibrate``); argparse.ArgumentTypeError for anything else."""
    import argparse
    if _is_clutch_file(text):
        return text
    if text.strip().lower() in PLANTS:
        return text.strip().lower()
    raise argparse.ArgumentTypeError(f"invalid choice: {text!r} (choose from {', '.join(PLANTS)} or a "
                                     "calibration file FILE.toml)")


def _is_clutch_file(plant: Any) -> bool:
    """A plant given as a calibration file (clutch.toml) rather than a preset name."""
    from .calibration.result import is_clutch_file
    return is_clutch_file(plant)


def split_overrides(overrides: dict) -> tuple[dict, dict]:
    """Splits flat keywords into (controller, plant) overrides; a key both know goes to both
    (e.g. Kl: the controller's model and the plant's), a key neither knows raises TypeError."""
    c_obj, p_obj = _core.ControllerParams(), _core.PlantParams()
    c, p = {}, {}

    def knows(obj: Any, parts: tuple, key: str) -> bool:
        return any(hasattr(t, key) for t in (obj, *(getattr(obj, q) for q in parts)))

    for key, value in overrides.items():
        in_c = knows(c_obj, CONTROLLER_PARTS, key)
        in_p = knows(p_obj, ("model",), key)
        if not (in_c or in_p) or key.startswith("_"):
            raise TypeError(f"unknown parameter {key!r}")
        if in_c:
            c[key] = value
        if in_p:
            p[key] = value
    return c, p


# ------------------------------------------------------------------ docs/PARAMETERS.md
def _flat_fields(cls: Any, prefix: str = "") -> list:
    """(dotted path, field description) for every leaf field of a parameter class, nested
    structs expanded in place (from the C++ visitors, ``cls.fields()``)."""
    out = []
    for f in cls.fields():
        path = prefix + f["name"]
        if f["kind"] == "struct":
            out += _flat_fields(f["type"], path + ".")
        else:
            out.append((path, f))
    return out


def _value(obj: Any, path: str) -> str:
    for part in path.split("."):
        obj = getattr(obj, part)
    if isinstance(obj, bool):
        return "true" if obj else "false"
    if hasattr(obj, "name") and not isinstance(obj, (int, float)):
        return obj.name.lower()
    if isinstance(obj, float):
        return "NaN" if obj != obj else f"{obj:.6g}"
    return str(obj)


def _table(cls: Any, presets: dict) -> list:
    lines = ["| Field | Unit | Limits | " + " | ".join(presets) + " | Meaning |",
             "| --- | --- | --- | " + " | ".join("---" for _ in presets) + " | --- |"]
    for path, f in _flat_fields(cls):
        vals = " | ".join(_value(p, path) for p in presets.values())
        cell = f["doc"].replace("|", "\\|")
        lines.append(f"| `{path}` | {f['unit'] or '-'} | {f['limits'] or '-'} | {vals} | {cell} |")
    return lines


def _node_table() -> list:
    """The node's fields under their clutchd keys (``key`` of each ControllerNodeConfig field;
    nested structs under their table), defaults of ControllerNodeConfig()."""
    cfg = _core.node.ControllerNodeConfig()
    lines = ["| clutchd key | Field | Unit | Limits | default | Meaning |",
             "| --- | --- | --- | --- | --- | --- |"]
    for f in cfg.fields():
        if f["name"] == "controller":
            continue
        rows = (_flat_fields(f["type"], f["name"] + ".") if f["kind"] == "struct" else [(f["name"], f)])
        for path, g in rows:
            key = f"`{f['key'] + path[len(f['name']):] if f['kind'] == 'struct' else f['key']}`"
            if g["key_unit"]:
                key += f" (in {g['key_unit']})"
            cell = g["doc"].replace("|", "\\|")
            lines.append(f"| {key} | `{path}` | {g['unit'] or '-'} | {g['limits'] or '-'} | "
                         f"{_value(cfg, path)} | {cell} |")
    return lines


class _ControllerPreset:
    """A valveset's controller preset as the table shows it: the Appendix A one, except the
    option groups of IV and the baselines, which come from the preset of the controller that
    uses them (IV's sets its valve belief to Table II, the baselines their tuned gains)."""

    _OWNER = {"robust": "ROBUST", "pid": "PID", "smc": "SMC"}

    def __init__(self, valveset: int) -> None:
        self._presets = {kind: _core.valveset_controller(valveset, getattr(_core.ControllerType, kind))
                         for kind in ("COMBINED", *self._OWNER.values())}

    def __getattr__(self, name: str) -> Any:
        if name.startswith("_"):  # not a field (copy and pickle probe such names before __init__)
            raise AttributeError(name)
        return getattr(self._presets[self._OWNER.get(name, "COMBINED")], name)


def parameter_markdown() -> str:
    """docs/PARAMETERS.md: every parameter field with its unit, limits, preset values and
    meaning, generated from the C++ field descriptions (``make params-doc`` writes it)."""
    ctl = {f"{'I' * v}": _ControllerPreset(v) for v in (1, 2)}
    plant = {}
    for v in (1, 2):
        for preset in ("paper", "realistic", "truck"):
            plant[f"{'I' * v} {preset}"] = _core.valveset_plant(v, getattr(_core.PlantPreset, preset.upper()))
    lines = [
        "# Parameters",
        "",
        "<!-- Generated by tools/gen_param_table.py (`make params-doc`) from the C++ field",
        "     descriptions (`for_each_field` of each parameter struct); do not edit by hand. -->",
        "",
        "Every parameter field, SI units, as described once in C++ (`for_each_field` beside each",
        "struct; `cpp/model/fields.hpp`). The same descriptions give `validate()` its per-field",
        "checks (the limits below; cross-field checks such as PS > P0 follow in code), clutchd's",
        "`controller.*` configuration keys (docs/DEPLOY.md), the Python properties and their",
        "docstrings, and this table. Python overrides are flat keywords",
        "(`controller_params(2, \"III\", Kl=4500, k=300)`, `plant_params(1, x1_noise=5e-6)`).",
        "",
        "## ControllerParams",
        "",
        "The controller's configuration; columns I and II: the Appendix A presets",
        "(`valveset_controller`), and for the `robust.*`, `pid.*` and `smc.*` rows the preset of the",
        "controller that uses them (`valveset_controller(v, ControllerType.ROBUST / PID / SMC)`: IV's",
        "valve belief is Table II, the baselines' gains are their tuned ones). clutchd key:",
        "`controller.` + the field (`controller.model.Kl`).",
        "",
        *_table(_core.ControllerParams, ctl),
        "",
        "## PlantParams",
        "",
        "The simulated actuator; columns: the presets of `valveset_plant` (realistic: Table II",
        "delays, Table IV dead time, orifice flow, the 16 l/s exhaust; truck: realistic with",
        "friction, a supply tank and truck valves).",
        "",
        *_table(_core.PlantParams, plant),
        "",
        "## ControllerNodeConfig: the controller node's safety keys",
        "",
        "clutchd's node (docs/DEPLOY.md, docs/SAFETY.md): timeouts, frame checks, safe state and",
        "recovery, the rationality, tracking and slow-drift monitors, the E2E windows and the",
        "escalation; column: the defaults (clutchd's). Each row's clutchd key comes from the same",
        "description (`ControllerNodeConfig::for_each_field`, cpp/node/node_config.hpp); a key in ms",
        "sets a field in s. The `controller.*` keys are ControllerParams above; the `can.*`, `rt.*`,",
        "`robust.*` and `secoc.*` keys are in docs/DEPLOY.md.",
        "",
        *_node_table(),
        "",
    ]
    return "\n".join(lines)
