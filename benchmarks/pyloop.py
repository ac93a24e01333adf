"""The closed loop written again in plain Python, for the simulator-speed comparison
(benchmarks/bench_sim.py). Same laws and rules as the C++ (cpp/controller/controller.cpp,
laws.hpp, valve_timing.hpp, velocity_filter.hpp, cpp/plant/plant.cpp) for the configuration the
benchmark uses: ideal flow, no valve delays, no sensor noise. SI units.

Three plant integrators share one controller:
  * ``run_rk4``        fixed-step RK4 with the plant's substeps, scalar floats (the fastest Python)
  * ``run_rk4_numpy``  the same RK4 with the state as a numpy array (the "straightforward" one)
  * ``run_solve_ivp``  scipy's adaptive RK45 restarted every period, with dead-stop events
  * ``run_control``    python-control's nlsys / input_output_response, one call per period
  * ``run_control_discrete``  the whole sampled loop as one discrete-time nlsys (dt = 1 ms)
    whose update is controller + RK4 period, in a single input_output_response call

The controller is evaluated once per 1 ms period on the sampled state and its command is held
for the period (zero-order hold), exactly as run_closed_loop does.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Dict, Tuple

import numpy as np


# ----------------------------------------------------------------------------- parameters
@dataclass
class Params:
    """Plain floats copied out of the C++ parameter objects, so that both sides use one preset."""
    A: float
    P0: float
    T0: float
    R: float
    M: float
    D: float
    V0: float
    Kl: float
    Ml: float
    Ll: float
    PS: float
    x1_max: float
    # controller
    ctype: int  # 1 local, 2 global, 3 combined
    k: float
    b: float
    alpha1: float
    beta1: float
    lambda1: float
    alpha2: float
    lambda2: float
    eps: float
    dead_band: float
    near_zero: float
    filter_pole: float
    period: float
    x1_meas_min: float
    x1_meas_max: float
    p_meas_min: float
    p_meas_max: float
    min_open_interval: float
    shared_interval: bool
    min_on: float
    min_off: float
    changeover: float
    # plant
    umax_supply: float
    umax_exhaust: float
    substeps: int

    @classmethod
    def from_core(cls, cp, pp) -> "Params":
        m, g, t = cp.model, cp.gains, cp.timing
        pm = pp.model
        if int(pp.flow) != 0 or pp.dead_time or pp.supply_open_delay or pp.supply_close_delay \
                or pp.exhaust_open_delay or pp.exhaust_close_delay or pp.x1_noise or pp.p_noise \
                or pp.x1_quant or pp.p_quant or pp.x1_init or pp.x2_init or not math.isnan(pp.p_init):
            raise ValueError("pyloop covers the ideal plant without delays, noise or initial offset")
        for name in ("A", "P0", "T0", "R", "M", "D", "V0", "Kl", "Ml", "Ll", "PS", "x1_max"):
            if getattr(m, name) != getattr(pm, name):
                raise ValueError(f"controller and plant models differ in {name}")
        return cls(A=m.A, P0=m.P0, T0=m.T0, R=m.R, M=m.M, D=m.D, V0=m.V0, Kl=m.Kl, Ml=m.Ml,
                   Ll=m.Ll, PS=m.PS, x1_max=m.x1_max, ctype=int(cp.type), k=g.k, b=g.b,
                   alpha1=g.alpha1, beta1=g.beta1, lambda1=g.lambda1, alpha2=g.alpha2,
                   lambda2=g.lambda2, eps=cp.eps, dead_band=cp.dead_band, near_zero=cp.near_zero,
                   filter_pole=cp.filter_pole, period=cp.period, x1_meas_min=cp.x1_meas_min,
                   x1_meas_max=cp.x1_meas_max, p_meas_min=cp.p_meas_min, p_meas_max=cp.p_meas_max,
                   min_open_interval=t.min_open_interval, shared_interval=t.shared_interval,
                   min_on=t.min_on, min_off=t.min_off, changeover=t.changeover,
                   umax_supply=pp.umax_supply, umax_exhaust=pp.umax_exhaust, substeps=pp.substeps)


# ----------------------------------------------------------------------------- controller
_LONG = 1 << 40


def _ticks(s: float, period: float) -> int:
    return int(math.ceil(s / period - 1e-9))


class PyController:
    """Controller::step for the benchmark: refusals, velocity filter (Tustin), laws I/II/III,
    dead band, near-zero rule, valve timing limits. Returns (supply, exhaust, law)."""

    def __init__(self, P: Params) -> None:
        self.P = P
        a, c = P.filter_pole, 2.0 / P.period
        a0 = (c + a) * (c + a)
        self.b0 = a * a * c / a0
        self.a1 = 2.0 * (a * a - c * c) / a0
        self.a2 = (c - a) * (c - a) / a0
        self.s1 = self.s2 = 0.0
        self.primed = False
        self.interval = _ticks(P.min_open_interval, P.period)
        self.on = _ticks(P.min_on, P.period)
        self.off = _ticks(P.min_off, P.period)
        self.change = _ticks(P.changeover, P.period)
        # per valve (supply, exhaust): open, periods since change, periods since opening
        self.vopen = [False, False]
        self.since_change = [_LONG, _LONG]
        self.since_open = [_LONG, _LONG]
        self.since_any_open = _LONG

    def state(self) -> list:
        """Everything step() changes, as floats (for a simulator that owns the state vector)."""
        return [self.s1, self.s2, float(self.primed), float(self.vopen[0]), float(self.vopen[1]),
                float(self.since_change[0]), float(self.since_change[1]),
                float(self.since_open[0]), float(self.since_open[1]), float(self.since_any_open)]

    def load(self, v) -> None:
        self.s1, self.s2, self.primed = float(v[0]), float(v[1]), bool(v[2])
        self.vopen = [bool(v[3]), bool(v[4])]
        self.since_change = [int(v[5]), int(v[6])]
        self.since_open = [int(v[7]), int(v[8])]
        self.since_any_open = int(v[9])

    def _filter(self, x1: float) -> float:
        if not self.primed:
            self.s1 = self.s2 = -self.b0 * x1
            self.primed = True
        y = self.b0 * x1 + self.s1
        self.s1 = -self.a1 * y + self.s2
        self.s2 = -self.b0 * x1 - self.a2 * y
        return y

    def _advance(self, out) -> None:
        opened = False
        for i in (0, 1):
            if self.since_change[i] < _LONG:
                self.since_change[i] += 1
            if self.since_open[i] < _LONG:
                self.since_open[i] += 1
            if out[i] != self.vopen[i]:
                self.since_change[i] = 1
                if out[i]:
                    self.since_open[i] = 1
                    opened = True
                self.vopen[i] = out[i]
        if self.since_any_open < _LONG:
            self.since_any_open += 1
        if opened:
            self.since_any_open = 1

    def _timing(self, want_s: bool, want_e: bool):
        w = [want_s, want_e]
        out = [self.vopen[0], self.vopen[1]]
        for i in (0, 1):
            if self.vopen[i] and not w[i] and self.since_change[i] >= self.on:
                out[i] = False
        for i in (0, 1):
            if self.vopen[i] or not w[i]:
                continue
            j = 1 - i
            other_free = (not out[j]) and (self.change == 0 if self.vopen[j]
                                           else self.since_change[j] >= self.change)
            since = self.since_any_open if self.P.shared_interval else self.since_open[i]
            out[i] = other_free and self.since_change[i] >= self.off and since >= self.interval
        self._advance(out)
        return out[0], out[1]

    def step(self, x1: float, p: float, ref: float):
        P = self.P
        if not (math.isfinite(x1) and P.x1_meas_min <= x1 <= P.x1_meas_max) or \
                not (math.isfinite(p) and P.p_meas_min <= p <= P.p_meas_max):
            self._advance([False, False])
            return False, False, 0
        x2 = self._filter(x1)
        if not (math.isfinite(ref) and 0.0 <= ref <= P.x1_max):
            self._advance([False, False])
            return False, False, 0
        A, M, k = P.A, P.M, P.k
        V = P.V0 + A * x1
        Vs = P.V0 + A * ref
        x3 = p * V                                                           # eq (21)
        fls = P.Kl * (1.0 - math.exp(-P.Ll * ref)) - P.Ml * ref
        x3s = Vs / A * (fls + A * P.P0)                                      # eq (2)
        z1 = x1 - ref                                                        # eqs (23)-(35)
        z2 = x2 + k * z1
        fl = P.Kl * (1.0 - math.exp(-P.Ll * x1)) - P.Ml * x1
        G = fl - P.D * k * z1 + A * P.P0 - M * k * z2
        z3 = x3 - V / A * G
        if P.ctype == 2:
            local = False
        elif P.ctype == 1:
            local = True
        else:
            V1 = 0.5 * (P.alpha1 * z1 * z1 + P.beta1 * z2 * z2 + P.lambda1 * z3 * z3)  # eq (4)
            local = V1 <= P.eps                                              # eq (20)
        if local:
            w = -((z3 > 0.0) - (z3 < 0.0))                                   # eq (8)
        else:
            s = P.lambda2 * (x3 - x3s) - P.alpha2 / M * math.log(V / Vs)     # eq (17)
            w = -((s > 0.0) - (s < 0.0))                                     # eq (18)
        law = 1 if local else 2
        if abs(z1) < P.dead_band or (x1 < P.near_zero and w < 0):
            w, law = 0, 0
        s_cmd, e_cmd = self._timing(w > 0, w < 0)
        return s_cmd, e_cmd, law


# ----------------------------------------------------------------------------- plant, RK4
def _make_derivative(P: Params) -> Callable:
    A, P0, M, D, V0, Kl, Ml, Ll, PS = P.A, P.P0, P.M, P.D, P.V0, P.Kl, P.Ml, P.Ll, P.PS
    RT0, us, ue = P.R * P.T0, P.umax_supply, P.umax_exhaust

    def deriv(x1: float, x2: float, x3: float, s: bool, e: bool):
        V = V0 + A * x1
        p = x3 / V
        fin = us if (s and p < PS) else 0.0      # no flow past PS nor below P0 (ideal valve)
        fout = ue if (e and p > P0) else 0.0
        fl = Kl * (1.0 - math.exp(-Ll * x1)) - Ml * x1
        return x2, (-fl - D * x2 + A * x3 / V - A * P0) / M, RT0 * (fin - fout), fin, fout
    return deriv


def _empty_log(n: int) -> Dict[str, np.ndarray]:
    return {"x1": np.empty(n), "x2": np.empty(n), "x3": np.empty(n), "w": np.empty(n, np.int8),
            "law": np.empty(n, np.int8), "air_in": np.empty(n), "air_out": np.empty(n)}


def _log_and_step(ctl: "PyController", log: Dict[str, np.ndarray], k: int, x, ref_k: float, A: float,
                  V0: float) -> Tuple[bool, bool]:
    """Period k of the array loops: the state x (x1, x2, x3, air in, air out) into the log, then
    the controller's tick on it; returns the valves (supply, exhaust)."""
    log["x1"][k], log["x2"][k], log["x3"][k], log["air_in"][k], log["air_out"][k] = x
    s, e, law = ctl.step(float(x[0]), float(x[2] / (V0 + A * x[0])), ref_k)
    log["w"][k], log["law"][k] = int(s) - int(e), law
    return s, e


def run_rk4(P: Params, ref: np.ndarray) -> Dict[str, np.ndarray]:
    """Fixed-step RK4, ``substeps`` per period, scalar floats; dead stops after each substep
    (_rk4_period, the one RK4 of this file: the same arithmetic as cpp/plant/plant.cpp)."""
    ctl, deriv = PyController(P), _make_derivative(P)
    n, A, V0 = len(ref), P.A, P.V0
    x = (0.0, 0.0, P.P0 * (V0 + A * 0.0), 0.0, 0.0)  # x1, x2, x3, m_in, m_out
    log = _empty_log(n)
    lx1, lx2, lx3, lw, llaw, lin, lout = (log[k] for k in ("x1", "x2", "x3", "w", "law", "air_in", "air_out"))
    refl = ref.tolist()
    for k in range(n):
        lx1[k], lx2[k], lx3[k], lin[k], lout[k] = x
        s, e, law = ctl.step(x[0], x[2] / (V0 + A * x[0]), refl[k])
        lw[k], llaw[k] = int(s) - int(e), law
        x = _rk4_period(P, deriv, k, x, s, e)
    return log


def run_rk4_numpy(P: Params, ref: np.ndarray) -> Dict[str, np.ndarray]:
    """The same RK4 written the textbook way: the state and the derivative as numpy arrays."""
    ctl, d = PyController(P), _make_derivative(P)
    n, ns, T, x1_max = len(ref), P.substeps, P.period, P.x1_max
    A, V0 = P.A, P.V0

    def f(x, s, e):
        a, b, c, fin, fout = d(x[0], x[1], x[2], s, e)
        return np.array([a, b, c, fin, fout])  # the air totals ride along as states 3, 4

    x = np.array([0.0, 0.0, P.P0 * V0, 0.0, 0.0])
    log = _empty_log(n)
    for k in range(n):
        s, e = _log_and_step(ctl, log, k, x, float(ref[k]), A, V0)
        for j in range(ns):
            h = (k + (j + 1) / ns) * T - (k + j / ns) * T
            k1 = f(x, s, e)
            k2 = f(x + 0.5 * h * k1, s, e)
            k3 = f(x + 0.5 * h * k2, s, e)
            k4 = f(x + h * k3, s, e)
            x = x + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
            if x[0] < 0.0:
                x[0], x[1] = 0.0, max(x[1], 0.0)
            elif x[0] > x1_max:
                x[0], x[1] = x1_max, min(x[1], 0.0)
    return log


# ----------------------------------------------------------------------------- adaptive solvers
def _stop_rhs(P: Params):
    """Right-hand side with the dead stops as a constraint: resting on a stop while the net force
    pushes into it, the piston does not move (what the RK4's clamp converges to)."""
    d = _make_derivative(P)
    x1_max = P.x1_max

    def rhs(t, x, s, e):
        a, b, c, fin, fout = d(x[0], x[1], x[2], s, e)
        if (x[0] <= 0.0 and x[1] <= 0.0 and b <= 0.0) or (x[0] >= x1_max and x[1] >= 0.0 and b >= 0.0):
            a = b = 0.0
        return [a, b, c, fin, fout]
    return rhs


def run_solve_ivp(P: Params, ref: np.ndarray, rtol: float = 1e-10,
                  atol=(1e-12, 1e-10, 1e-8, 1e-12, 1e-12)) -> Dict[str, np.ndarray]:
    """scipy.integrate.solve_ivp (RK45) restarted every period with the held command; impacts on
    the dead stops are terminal events after which x2 is zeroed and the period continues."""
    from scipy.integrate import solve_ivp

    ctl, rhs = PyController(P), _stop_rhs(P)
    n, T, x1_max, A, V0 = len(ref), P.period, P.x1_max, P.A, P.V0

    def hit_low(t, x, s, e):
        return x[0]
    hit_low.terminal, hit_low.direction = True, -1.0

    def hit_high(t, x, s, e):
        return x[0] - x1_max
    hit_high.terminal, hit_high.direction = True, 1.0

    x = np.array([0.0, 0.0, P.P0 * V0, 0.0, 0.0])
    log = _empty_log(n)
    for k in range(n):
        s, e = _log_and_step(ctl, log, k, x, float(ref[k]), A, V0)
        t, t_end = k * T, (k + 1) * T
        while True:
            sol = solve_ivp(rhs, (t, t_end), x, method="RK45", rtol=rtol, atol=atol,
                            args=(s, e), events=(hit_low, hit_high))
            x = sol.y[:, -1].copy()
            if sol.status != 1:  # reached t_end
                break
            t = float(sol.t[-1])  # impact: inelastic, then carry on from the stop
            x[0] = min(max(x[0], 0.0), x1_max)
            x[1] = 0.0
            if t_end - t < 1e-12:
                break
    return log


def control_plant(P: Params):
    """The plant as a python-control nlsys (continuous time), inputs: supply, exhaust (0/1)."""
    import control as ct

    rhs = _stop_rhs(P)

    def upd(t, x, u, params):
        return rhs(t, x, u[0] > 0.5, u[1] > 0.5)

    return ct.nlsys(upd, None, inputs=["supply", "exhaust"],
                    states=["x1", "x2", "x3", "m_in", "m_out"], name="actuator")


def run_control(P: Params, ref: np.ndarray, rtol: float = 1e-10,
                atol=(1e-12, 1e-10, 1e-8, 1e-12, 1e-12)) -> Dict[str, np.ndarray]:
    """python-control input_output_response on the nlsys plant, one call per period (RK45 inside,
    same tolerances as run_solve_ivp). input_output_response cannot restart on an event, so the
    inelastic impact is applied at the end of the period (clamp x1 into the stops, zero x2)."""
    import control as ct

    sys, ctl = control_plant(P), PyController(P)
    n, T, x1_max, A, V0 = len(ref), P.period, P.x1_max, P.A, P.V0
    x = np.array([0.0, 0.0, P.P0 * V0, 0.0, 0.0])
    log = _empty_log(n)
    kw = {"method": "RK45", "rtol": rtol, "atol": atol}
    for k in range(n):
        s, e = _log_and_step(ctl, log, k, x, float(ref[k]), A, V0)
        u = np.array([[float(s)] * 2, [float(e)] * 2])
        r = ct.input_output_response(sys, [k * T, (k + 1) * T], u, x, solve_ivp_kwargs=kw)
        x = np.array(r.states[:, -1])
        if x[0] < 0.0:
            x[0], x[1] = 0.0, max(x[1], 0.0)
        elif x[0] > x1_max:
            x[0], x[1] = x1_max, min(x[1], 0.0)
    return log


def _rk4_period(P: Params, deriv, k: int, x, s: bool, e: bool):
    """One period of the plant, on a tuple (x1, x2, x3, m_in, m_out): the RK4 every scalar loop
    here uses (run_rk4, run_control_discrete)."""
    x1, x2, x3, m_in, m_out = x
    ns, T = P.substeps, P.period
    for j in range(ns):
        # The C++ splits the period at (k + j/n) T; the same arithmetic gives the same h.
        h = (k + (j + 1) / ns) * T - (k + j / ns) * T
        a1, a2, a3, i1, o1 = deriv(x1, x2, x3, s, e)
        hh = 0.5 * h
        b1, b2, b3, i2, o2 = deriv(x1 + hh * a1, x2 + hh * a2, x3 + hh * a3, s, e)
        c1, c2, c3, i3, o3 = deriv(x1 + hh * b1, x2 + hh * b2, x3 + hh * b3, s, e)
        d1, d2, d3, i4, o4 = deriv(x1 + h * c1, x2 + h * c2, x3 + h * c3, s, e)
        h6 = h / 6.0
        x1 += h6 * (a1 + 2.0 * b1 + 2.0 * c1 + d1)
        x2 += h6 * (a2 + 2.0 * b2 + 2.0 * c2 + d2)
        x3 += h6 * (a3 + 2.0 * b3 + 2.0 * c3 + d3)
        m_in += h6 * (i1 + 2.0 * i2 + 2.0 * i3 + i4)
        m_out += h6 * (o1 + 2.0 * o2 + 2.0 * o3 + o4)
        if x1 < 0.0:
            x1, x2 = 0.0, max(x2, 0.0)
        elif x1 > P.x1_max:
            x1, x2 = P.x1_max, min(x2, 0.0)
    return x1, x2, x3, m_in, m_out


def run_control_discrete(P: Params, ref: np.ndarray) -> Dict[str, np.ndarray]:
    """python-control applied to the sampled loop as a whole: a discrete-time nlsys (dt = 1 ms)
    with the state [plant (5), controller (10), period index, last w, last law], input the
    reference, and an update function that runs the controller tick and the RK4 period. One
    input_output_response call simulates the run; the update is a pure function of (x, u)."""
    import control as ct

    deriv, ctl = _make_derivative(P), PyController(P)
    A, V0 = P.A, P.V0

    def upd(t, x, u, params):
        ctl.load(x[5:15])
        xp = (x[0], x[1], x[2], x[3], x[4])
        s, e, law = ctl.step(float(xp[0]), float(xp[2] / (V0 + A * xp[0])), float(u[0]))
        k = int(round(x[15]))
        nxt = _rk4_period(P, deriv, k, xp, s, e)
        return [*nxt, *ctl.state(), k + 1.0, float(int(s) - int(e)), float(law)]

    x0 = [0.0, 0.0, P.P0 * (V0 + A * 0.0), 0.0, 0.0, *PyController(P).state(), 0.0, 0.0, 0.0]
    sys = ct.nlsys(upd, None, inputs=["x1_ref"], states=len(x0), outputs=len(x0),
                   dt=P.period, name="closed_loop")
    n = len(ref)
    # n + 1 samples: the state after the last period carries that period's command.
    r = ct.input_output_response(sys, np.arange(n + 1) * P.period, np.append(ref, ref[-1]), x0)
    X = np.asarray(r.states)
    log = _empty_log(n)
    log["x1"][:], log["x2"][:], log["x3"][:] = X[0, :n], X[1, :n], X[2, :n]
    log["air_in"][:], log["air_out"][:] = X[3, :n], X[4, :n]
    log["w"][:], log["law"][:] = X[16, 1:], X[17, 1:]
    return log


def interconnect_error(P: Params) -> str:
    """Why python-control cannot take the loop as plant + controller blocks: the message it gives
    for a continuous plant joined to a 1 ms discrete-time controller."""
    import control as ct

    plant = control_plant(P)
    ctl = ct.nlsys(lambda t, x, u, params: x, lambda t, x, u, params: [0.0, 0.0],
                   inputs=["x1", "x1_ref"], outputs=["supply", "exhaust"], states=1,
                   dt=P.period, name="controller")
    try:
        ct.interconnect([plant, ctl], connections=[["actuator.supply", "controller.supply"],
                                                   ["actuator.exhaust", "controller.exhaust"]],
                        inplist=["controller.x1_ref"], outlist=["actuator.x1"])
    except Exception as e:  # noqa: BLE001 - we report whatever python-control says
        return f"{type(e).__name__}: {e}"
    return "no error (python-control accepted the mixed-timebase interconnection)"
