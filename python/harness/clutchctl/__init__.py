"""clutchctl: dual-mode switched control of an electropneumatic clutch actuator
(Langjord & Johansen, IEEE/ASME Trans. Mechatronics 2011). The controller and the plant are
C++ (``clutchctl._core``); this package is the friendly layer on top. SI units throughout."""
import importlib as _importlib
from importlib import metadata as _metadata
from importlib import resources as _resources
from pathlib import Path as _Path
from typing import Any as _Any, List as _List

from . import _core, metrics, sequences
from ._core import (ActuatorModel, ControllerOutput, ControllerParams, ControllerType, FlowModel,
                    Gains, Law, OffReason, PlantParams, ValveCommand, ValveTimingParams, tune_malloc)
from .api import Controller, Plant, stepper
from .params import (ControllerName, PlantName, Valveset, controller_params, controller_type,
                     plant_params)
from .sim import Run, Signals, open_run, simulate, simulate_to_file


def _version() -> str:
    try:
        return _metadata.version("clutchctl")
    except _metadata.PackageNotFoundError:  # imported from a source tree that was never installed
        return "0+unknown"


__version__ = _version()


# The submodules not imported above, imported on first use as attributes (PEP 562), so that
# `import clutchctl` stays light and `cc.fmu`, `cc.replay`, ... work without an import of their own.
_LAZY = ("batch", "calibration", "canbridge", "cli", "cli_common", "evaluate", "fitting", "fmu", "interop",
         "model", "monitor", "montecarlo", "plots", "progress", "regression", "replay", "stability", "xcp")
# Functions of lazy submodules that are the package's own API: name -> submodule.
_LAZY_FUNCTIONS = {"calibrate": "calibration"}


def __getattr__(name: str) -> _Any:
    if name in _LAZY:
        return _importlib.import_module(f"{__name__}.{name}")  # which also sets the attribute
    if name in _LAZY_FUNCTIONS:
        fn = getattr(_importlib.import_module(f"{__name__}.{_LAZY_FUNCTIONS[name]}"), name)
        globals()[name] = fn
        return fn
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> _List[str]:
    return sorted(set(globals()) | set(_LAZY) | set(_LAZY_FUNCTIONS))


def dbc_path() -> _Path:
    """The CAN database shipped in the package: can/clutchctl.dbc of the source tree, installed
    into the wheel at build time. The file to give cantools and other CAN tools."""
    path = _Path(str(_resources.files(__name__).joinpath("clutchctl.dbc")))
    if not path.is_file():
        raise FileNotFoundError(f"{path}: the package was installed without its CAN database")
    return path


__all__ = [
    "ActuatorModel", "Controller", "ControllerName", "ControllerOutput", "ControllerParams",
    "ControllerType", "FlowModel", "Gains", "Law", "OffReason", "Plant", "PlantName", "PlantParams",
    "Run", "ValveCommand", "ValveTimingParams", "Valveset", "controller_params", "controller_type",
    "Signals", "dbc_path", "metrics", "open_run", "plant_params", "sequences", "simulate",
    "simulate_to_file", "stepper", "tune_malloc",
]
