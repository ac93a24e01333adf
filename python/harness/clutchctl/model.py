"""The plant as equations, for embedding in other tools: the derivative of model (1) with the
simulated plant's valve flow, the valve flow itself, and a python-control ``nlsys``.

Every number comes from the C++ plant that :func:`clutchctl.simulate` integrates
(``Plant::flows`` and ``derivative`` in cpp/plant/plant.hpp, bound in cpp/bindings/laws.cpp);
nothing here re-writes the equations in Python. SI units throughout:

* state ``x = (x1, x2, x3)``: piston position [m], velocity [m/s], accumulated air
  ``x3 = p V(x1)`` [J] (p the absolute chamber pressure [Pa]); the rates are
  ``(x1', x2', x3')`` [m/s, m/s^2, J/s];
* input ``u = (u1, u2)``: the openings of the supply and the exhaust valve, dimensionless,
  1 open and 0 closed (the plant's physical valve states; a fraction in between scales that
  valve's flow, for linearisation or a proportional valve). The valve input ``w`` of the rest
  of the API (``run.w``, ``Controller.step_w``, ``Plant.step_w``: +1 supply, 0 closed,
  -1 exhaust, in units of the rated flow Umax) is ``u1 - u2``; :func:`openings` converts;
* the mass-flow form takes the net mass flow ``mdot`` into the chamber [kg/s] instead of u.

    >>> from clutchctl import model
    >>> m = model.PlantModel(valveset=1, plant="realistic")
    >>> m.f(0.0, m.x0, model.openings(+1))          # supply open, from rest
    >>> m.valve_flow(3e5, u1=1.0, u2=0.0)              # (into, out of) the chamber [kg/s]
    >>> sys = m.nlsys()                                # control.NonlinearIOSystem

What the derivative leaves out, as model (1) does: the dead stops at 0 and x1_max (inelastic
impacts handled by the simulator's integrator), the valve dead time and switching delays (the
plant's discrete part: the physical opening lags the command), and the truck plant's friction
and supply tank (refused here). docs/MODEL.md has a ``solve_ivp`` example that reproduces
``simulate`` and the tolerance it meets.
"""
from __future__ import annotations

from typing import Any, Optional, Sequence, Tuple

import numpy as np

from . import _core
from ._extras import require
from .params import PlantKind, Valveset, _validated, plant_params

__all__ = ["INPUTS", "OUTPUTS", "STATES", "UNITS", "PlantModel", "openings", "valve_history"]

# Names of the nlsys signals and their units (the same names as the logged signals of a Run).
STATES = ("x1", "x2", "x3")
INPUTS = ("u1", "u2")
OUTPUTS = ("x1", "p")
UNITS = {"x1": "m", "x2": "m/s", "x3": "J", "u1": "1", "u2": "1", "p": "Pa", "mdot": "kg/s",
         "x1'": "m/s", "x2'": "m/s^2", "x3'": "J/s"}


def openings(w: Any) -> np.ndarray:
    """The valve input ``w`` (+1 supply, 0 closed, -1 exhaust; scalar or array) as the openings
    ``u = (u1, u2)``: ``u1 = max(w, 0)``, ``u2 = max(-w, 0)``; shape (2, *w.shape)."""
    w = np.asarray(w, dtype=float)
    return np.stack([np.maximum(w, 0.0), np.maximum(-w, 0.0)])


def _flat(*arrays: Any) -> Tuple[Tuple[int, ...], list]:
    """Broadcast, then C-contiguous 1-D float copies for the C++ loops; and the common shape."""
    parts = np.broadcast_arrays(*[np.asarray(a, dtype=float) for a in arrays])
    return parts[0].shape, [np.ascontiguousarray(p).reshape(-1) for p in parts]


def _rows(x: Any, n: int, what: str) -> np.ndarray:
    a = np.asarray(x, dtype=float)
    if a.ndim == 0 or a.shape[0] != n:
        raise ValueError(f"{what} must have {n} rows (shape ({n},) or ({n}, k)), got shape {a.shape}")
    return a


class PlantModel:
    """Model (1) of one plant configuration: ``PlantModel(valveset=1, plant="realistic",
    Kl=4200.0)`` (the presets and keyword overrides of :func:`clutchctl.plant_params`) or
    ``PlantModel(params)`` with a PlantParams. Plants 'paper' and 'realistic'; the truck
    plant's friction and supply tank are not part of model (1) and are refused."""

    def __init__(self, params: Optional[_core.PlantParams] = None, *, valveset: Valveset = 1,
                 plant: Optional[PlantKind] = None, realistic: Optional[bool] = None,
                 **overrides: Any) -> None:
        if params is not None and (overrides or plant is not None or realistic is not None):
            raise TypeError("give either params or a preset with keyword overrides, not both")
        self.params = _validated(params) if params is not None else plant_params(valveset, realistic,
                                                                                  plant=plant, **overrides)
        if self.params.friction.enabled or self.params.supply_tank.enabled:
            raise ValueError("the truck plant's friction and supply tank are not part of model (1): "
                             "clutchctl.model covers plants with both off (paper, realistic)")
        self._plant = _core.Plant(self.params)  # the flows' gains, calibrated once by the plant
        self.model = self.params.model
        self._volume = np.vectorize(self.model.V, otypes=[float])  # V(x1) [m^3], the C++ one

    @property
    def x0(self) -> np.ndarray:
        """The plant's initial state (x1 [m], x2 [m/s], x3 [J]), as ``Plant.reset`` sets it."""
        return np.array(self._plant.state)

    def pressure(self, x: Any) -> np.ndarray:
        """Chamber pressure p = x3 / V(x1) [Pa, absolute] of states ``x`` (3 rows)."""
        x = _rows(x, 3, "x")
        return x[2] / self._volume(x[0])

    def f(self, t: float, x: Any, u: Any) -> np.ndarray:
        """``x' = f(t, x, u)``: the rates (x1', x2', x3') [m/s, m/s^2, J/s] at states ``x`` (shape
        (3,) or (3, k)) with valve openings ``u = (u1, u2)`` (shape (2,) or (2, k)); the same
        shape out. The plant's valve flow (ideal +-Umax or orifice, no filling above the supply
        pressure, no venting below ambient) at the supply pressure model.PS. ``t`` is unused
        (the model is time-invariant); it is there for ``solve_ivp`` and python-control."""
        x, u = _rows(x, 3, "x"), _rows(u, 2, "u")
        shape, flat = _flat(x[0], x[1], x[2], u[0], u[1])
        return _core.plant_rates(self._plant, *flat).reshape((3,) + shape)

    def f_mdot(self, t: float, x: Any, mdot: Any) -> np.ndarray:
        """``x' = f(t, x, mdot)``: model (1) for a net mass flow ``mdot`` into the chamber
        [kg/s] (scalar, shape (k,) or broadcasting with x[0]); rates as :meth:`f`."""
        x = _rows(x, 3, "x")
        shape, flat = _flat(x[0], x[1], x[2], mdot)
        return _core.mass_flow_rates(self.model, *flat).reshape((3,) + shape)

    def flows(self, x: Any, u: Any) -> np.ndarray:
        """Mass flows [kg/s] at states ``x``: row 0 through the supply valve into the chamber,
        row 1 through the exhaust valve out of it, each scaled by its opening in ``u``. The
        net flow into the chamber is row 0 - row 1 (= x3' / (R T0))."""
        x, u = _rows(x, 3, "x"), _rows(u, 2, "u")
        shape, flat = _flat(x[0], x[2], u[0], u[1])
        return _core.valve_flows(self._plant, *flat).reshape((2,) + shape)

    def valve_flow(self, p: Any, u1: Any = 1.0, u2: Any = 1.0, ps: Optional[float] = None) -> np.ndarray:
        """The valve flow model as a function of the pressures: mass flows [kg/s] at chamber
        pressure ``p`` [Pa, absolute; any shape], row 0 through the supply valve (opening
        ``u1``) into the chamber, row 1 through the exhaust valve (opening ``u2``) to ambient
        model.P0. ``ps``: the supply pressure [Pa, absolute], default model.PS; another value
        is the plant's own supply-tank path (the valve gains stay calibrated at model.PS, so the
        orifice's choked flow scales with ps)."""
        model = self.model
        plant = self._plant
        if ps is not None:
            if not (np.isscalar(ps) and np.isfinite(ps) and ps > model.P0):
                raise ValueError(f"ps must be a supply pressure above model.P0 = {model.P0:g} Pa, got {ps!r}")
            params = _core.PlantParams()
            for fd in params.fields():  # a copy: struct fields are assigned by value
                setattr(params, fd["name"], getattr(self.params, fd["name"]))
            params.supply_tank.enabled = True
            params.supply_tank.p_init = float(ps)
            plant = _core.Plant(params)
        # The plant reads p as x3 / V(x1); at x1 = 0 that is x3 / V0 (p to within one rounding).
        shape, flat = _flat(0.0, np.asarray(p, dtype=float) * model.V0, u1, u2)
        return _core.valve_flows(plant, *flat).reshape((2,) + shape)

    def nlsys(self, name: str = "clutch", outputs: Sequence[str] = OUTPUTS, **kwargs: Any) -> Any:
        """A python-control ``NonlinearIOSystem`` (extra ``control``): states x1 [m], x2 [m/s],
        x3 [J]; inputs u1, u2 (supply / exhaust opening, 1 open); outputs x1 [m] and p [Pa]
        (``outputs`` picks and orders any of x1, x2, x3, p). The units are in ``UNITS`` (python-
        control has no unit field; the names are those of a Run's signals). Other keywords go to
        ``control.nlsys`` (e.g. ``dt``)."""
        ct = require("control", "clutchctl.model.PlantModel.nlsys")
        known = (*STATES, "p")
        bad = [o for o in outputs if o not in known]
        if bad or not outputs:
            raise ValueError(f"outputs must be some of {', '.join(known)}, got {list(outputs)!r}")
        rows = [("p" if o == "p" else STATES.index(o)) for o in outputs]

        def updfcn(t: float, x: np.ndarray, u: np.ndarray, params: Any) -> np.ndarray:
            return self.f(t, x, u)

        def outfcn(t: float, x: np.ndarray, u: np.ndarray, params: Any) -> np.ndarray:
            return np.array([self.pressure(x) if r == "p" else x[r] for r in rows])

        return ct.nlsys(updfcn, outfcn, states=list(STATES), inputs=list(INPUTS),
                        outputs=list(outputs), name=name, **kwargs)


def valve_history(run: Any) -> Tuple[np.ndarray, np.ndarray]:
    """The valve openings of ``run`` as a zero-order hold: ``(edges, u)``, u of shape (2, n) held
    on [edges[k], edges[k+1]) [s]. From the logged commands (supply_cmd, exhaust_cmd), so it is
    the plant's physical valve state only for a plant without dead time and switching delays
    (the paper plant; realistic valves with the delays set to 0): ValueError otherwise."""
    p = getattr(run, "plant", None)
    if p is not None:
        delays = {k: getattr(p, k) for k in ("dead_time", "supply_open_delay", "supply_close_delay",
                                              "exhaust_open_delay", "exhaust_close_delay")}
        late = {k: v for k, v in delays.items() if v != 0.0}
        if late:
            raise ValueError(f"the run's valves lag their commands ({', '.join(f'{k}={v:g} s' for k, v in late.items())}): "
                             "the commands are not the physical openings; run with the delays set to 0")
    t = np.asarray(run["t"], dtype=float)
    period = float(t[1] - t[0]) if t.size > 1 else _core.ControllerParams().period
    u = np.stack([np.asarray(run["supply_cmd"], dtype=float), np.asarray(run["exhaust_cmd"], dtype=float)])
    return np.append(t, t[-1] + period), u
