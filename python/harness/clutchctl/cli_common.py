"""What the ``clutchctl`` command line and its plugins share: the user's-mistake exception, the
argparse value types and the KEY=VALUE overrides. Low level on purpose (standard library only,
nothing of this package above it): cli.py loads the plugins, so a plugin that imported cli
would close a loop the import graph does not show; both import this instead."""
from __future__ import annotations

import argparse
import importlib.util
import math
from typing import Any, Dict, List, Optional


class UserError(Exception):
    """A mistake of the user's: one line on stderr, exit code 2, no traceback."""


# Parameters whose value is a name ('orifice', 'III'); any other override is a number or a bool.
STRING_PARAMS = {"flow", "type"}


def value(text: str) -> Any:
    """'3' -> 3, '1e-5' -> 1e-05, 'true' -> True, anything else stays a string."""
    low = text.strip().lower()
    if low in ("true", "yes", "on"):
        return True
    if low in ("false", "no", "off"):
        return False
    for conv in (int, float):
        try:
            return conv(text)
        except ValueError:
            pass
    return text.strip()


def key_values(items: Optional[List[str]], option: str, example: str) -> Dict[str, Any]:
    """KEY=VALUE arguments of ``option`` as overrides (numbers in SI units or true/false)."""
    out: Dict[str, Any] = {}
    for item in items or []:
        key, sep, val = item.partition("=")
        if not sep or not key.strip():
            raise UserError(f"{option} {item!r}: expected KEY=VALUE in SI units, e.g. {option} {example}")
        v = value(val)
        if isinstance(v, str) and key.strip() not in STRING_PARAMS:
            raise UserError(f"{option} {item!r}: the value must be a number (SI units) or true/false")
        out[key.strip()] = v
    return out


def _parsed(text: str, conv: Any, noun: str, ok: Any, rule: str) -> Any:
    """conv(text) if ok of it, else the argparse error '<text> is not <noun>' / 'must be <rule>'."""
    try:
        v = conv(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not {noun}") from None
    if not ok(v):
        raise argparse.ArgumentTypeError(f"{text!r} must be {rule}")
    return v


def positive_float(text: str) -> float:
    return _parsed(text, float, "a number", lambda v: v >= 0, ">= 0")


def positive_seconds(text: str) -> float:
    """A duration option: a finite number of seconds above 0 (a run of -1 s or 0 s is a mistake,
    not an empty run that exits 0)."""
    return _parsed(text, float, "a number of seconds", lambda v: v > 0 and math.isfinite(v),
                   "a positive, finite number of seconds")


def positive_int(text: str) -> int:
    return _parsed(text, int, "a whole number", lambda v: v >= 1, "at least 1")


def plots() -> Any:
    """clutchctl.plots, checked before a run, so that a missing matplotlib costs no simulation time."""
    if importlib.util.find_spec("matplotlib") is None:
        raise UserError("--plot needs matplotlib: pip install 'clutchctl[plot]'")
    from . import plots as module
    return module
