"""Optional dependencies, each brought by an extra of the package: importing one that is not
installed raises :class:`MissingExtra`, whose one-line message names the extra to install (the
command line prints it and exits 2)."""
from __future__ import annotations

import importlib
from types import ModuleType

# module -> (distribution, extra)
EXTRAS = {
    "can": ("python-can", "can"),
    "cantools": ("cantools", "can"),
    "matplotlib": ("matplotlib", "plot"),
    "distributed": ("dask[distributed]", "dask"),
    "pandas": ("pandas", "parquet"),
    "pyarrow.parquet": ("pyarrow", "parquet"),
    "asammdf": ("asammdf", "mdf"),
    "control": ("control (python-control)", "control"),
    "fmpy": ("fmpy", "fmu"),
    "aiohttp": ("aiohttp", "monitor"),
    "aiohttp.web": ("aiohttp", "monitor"),
    "uplot": ("uplot-python", "monitor"),
}


class MissingExtra(ModuleNotFoundError):
    """An optional dependency is not installed; the message says which extra brings it."""


def require(module: str, purpose: str) -> ModuleType:
    """``import module``, or MissingExtra: "<dist> is not installed (needed for <purpose>):
    pip install 'clutchctl[<extra>]'"."""
    try:
        return importlib.import_module(module)
    except ModuleNotFoundError as e:
        dist, extra = EXTRAS[module]
        raise MissingExtra(f"{dist} is not installed (needed for {purpose}): "
                           f"pip install 'clutchctl[{extra}]'", name=module) from e
