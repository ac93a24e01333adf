"""The parameter descriptions of the C++ visitors reach Python whole, and docs/PARAMETERS.md is
the table generated from them (regenerate: make params-doc)."""
import math
import pathlib

import pytest

import clutchctl
from clutchctl import _core, stability
from clutchctl.params import parameter_markdown

ROOT = pathlib.Path(__file__).resolve().parents[2]
CLASSES = (_core.ActuatorModel, _core.Gains, _core.ValveTimingParams, _core.ControllerParams,
           _core.PlantParams)
# Checked by the parent's validate() only while in use: the truck options while enabled, IV's
# and the baselines' for their controller type (C++ test_fields).
OPTIONS = (_core.FrictionParams, _core.SupplyTankParams, _core.RobustParams, _core.ValveBelief,
           _core.PidParams, _core.SmcParams)


def _properties(cls):
    return {n for n, v in vars(cls).items() if isinstance(v, property)}


def test_committed_parameter_table_is_the_generated_one():
    committed = (ROOT / "docs" / "PARAMETERS.md").read_text(encoding="utf-8")
    assert committed == parameter_markdown(), "docs/PARAMETERS.md is stale: run make params-doc"


@pytest.mark.parametrize("cls", CLASSES + OPTIONS, ids=lambda c: c.__name__)
def test_fields_lists_every_property_once_with_its_docstring(cls):
    fields = cls.fields()
    names = [f["name"] for f in fields]
    assert len(names) == len(set(names))
    assert set(names) == _properties(cls)
    for f in fields:
        doc = getattr(cls, f["name"]).__doc__
        assert doc.startswith(f["doc"])
        if f["unit"]:
            assert f"[{f['unit']}]" in doc
        if f["limits"]:
            assert doc.endswith(", " + f["limits"])


@pytest.mark.parametrize("cls", CLASSES, ids=lambda c: c.__name__)
def test_a_value_beyond_each_limit_is_refused_naming_the_field(cls):
    for f in cls.fields():
        if f["kind"] != "float":
            continue
        bad = [math.nan] if not f["nan_ok"] else []
        if math.isfinite(f["min"]):
            bad.append(f["min"] if not f["min_inclusive"] else f["min"] - max(1.0, abs(f["min"])))
        if math.isfinite(f["max"]):
            bad.append(f["max"] if not f["max_inclusive"] else f["max"] + max(1.0, abs(f["max"])))
        for v in bad:
            obj = cls()
            setattr(obj, f["name"], v)
            assert obj.validate().startswith(f["name"] + " must be "), (f["name"], v)


def test_stability_reads_the_model_fields_from_the_binding():
    assert stability._MODEL_FIELDS == tuple(f["name"] for f in _core.ActuatorModel.fields())
    snap = stability.model_snapshot(1)
    assert vars(snap) == {n: getattr(_core.valveset_model(1), n) for n in stability._MODEL_FIELDS}


def test_the_named_presets_are_the_ones_in_use():
    assert clutchctl.controller_params(1).filter_pole == _core.FILTER_POLE
    assert clutchctl.controller_params(2).timing.min_open_interval == _core.VALVESET2_MIN_OPEN_INTERVAL
    assert clutchctl.plant_params(1).umax_supply == _core.rated_umax(_core.ActuatorModel())


def test_controller_names_come_from_the_one_cpp_table():
    """params reads the C++ table (controller/controller.hpp) that clutchd and the C API read:
    the Literal for type checkers spells the same numerals, and every spelling still works."""
    from typing import get_args

    from clutchctl import params

    table = _core.controller_type_names()
    assert [p for p, _, _ in table] == list(params.CONTROLLER_NAMES) == list(get_args(params.ControllerName))
    assert [k for _, _, k in table] == list(_core.ControllerType.__members__.values())
    for paper, word, kind in table:
        assert kind.name == word.upper()
        for spelling in (paper, paper.lower(), word, word.upper(), str(int(kind)), int(kind), f" {paper} "):
            assert params.controller_type(spelling) == kind, spelling
    with pytest.raises(ValueError, match="controller must be I, II, III, IV, PID or SMC"):
        params.controller_type("V")
