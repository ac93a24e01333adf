"""clutchctl.model: the plant's derivative, valve flow and nlsys are the C++ plant's, and the
solve_ivp example of docs/MODEL.md reproduces simulate's plant trajectory."""
from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

import clutchctl
from clutchctl import _core, model

DOC = Path(__file__).resolve().parents[2] / "docs" / "MODEL.md"


def rk4_period(m: model.PlantModel, x: np.ndarray, u: np.ndarray, h: float, n: int) -> np.ndarray:
    for _ in range(n):
        k1 = m.f(0.0, x, u)
        k2 = m.f(0.0, x + 0.5 * h * k1, u)
        k3 = m.f(0.0, x + 0.5 * h * k2, u)
        k4 = m.f(0.0, x + h * k3, u)
        x = x + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    return x


@pytest.mark.parametrize("plant", ["paper", "realistic"])
@pytest.mark.parametrize("w", [1, 0, -1])
def test_rk4_of_f_is_the_plants_period(plant, w):
    # The plant's own RK4 over f, from a state away from the stops and the pressure limits:
    # a period of Plant.step to rounding (the same functions; only the summation order differs).
    p = clutchctl.plant_params(1, plant=plant, dead_time=0.0, supply_open_delay=0.0, supply_close_delay=0.0,
                               exhaust_open_delay=0.0, exhaust_close_delay=0.0)
    m = model.PlantModel(p)
    x = np.array([5e-3, 0.01, 3.0e5 * p.model.V(5e-3)])
    plant_ = _core.Plant(p)
    plant_.set_state(*x)
    plant_.step(_core.ValveCommand(w > 0, w < 0))
    mine = rk4_period(m, x, model.openings(w), p.period / p.substeps, p.substeps)
    np.testing.assert_allclose(mine, plant_.state, rtol=1e-13, atol=0)


def test_shapes_units_and_the_mass_flow_form():
    m = model.PlantModel(valveset=2)
    md = m.model
    x = np.array([4e-3, -0.02, 2.5e5 * md.V(4e-3)])
    d = m.f(0.0, x, [1.0, 0.0])
    assert d.shape == (3,)
    # The paper plant's ideal supply valve: +Umax below PS, so x3' = R T0 Umax.
    assert d[2] == pytest.approx(md.R * md.T0 * m.params.umax_supply, rel=1e-15)
    assert d[0] == x[1]
    # The mass-flow form is _core.derivative, vectorised.
    mdot = np.array([0.0, 0.01, -0.005])
    many = m.f_mdot(0.0, np.repeat(x[:, None], 3, axis=1), mdot)
    assert many.shape == (3, 3)
    for k in range(3):
        assert tuple(many[:, k]) == _core.derivative(md, *x, mdot[k])
    # f with openings = f_mdot with the flows it implies.
    flows = m.flows(x, [1.0, 0.0])
    np.testing.assert_array_equal(m.f_mdot(0.0, x, flows[0] - flows[1]), d)
    # Columns of states and inputs, as solve_ivp(vectorized=True) passes them.
    xs = np.stack([x, x * [1.0, 0.0, 1.0]], axis=1)
    us = model.openings(np.array([1, -1]))
    both = m.f(0.0, xs, us)
    np.testing.assert_array_equal(both[:, 0], d)
    np.testing.assert_array_equal(both[:, 1], m.f(0.0, xs[:, 1], us[:, 1]))
    np.testing.assert_array_equal(model.openings([1, 0, -1]), [[1, 0, 0], [0, 0, 1]])
    with pytest.raises(ValueError, match="3 rows"):
        m.f(0.0, x[:2], [1.0, 0.0])
    with pytest.raises(ValueError, match="2 rows"):
        m.f(0.0, x, 1.0)


def test_valve_flow_model():
    m = model.PlantModel(valveset=1, plant="realistic")
    pp, md = m.params, m.model
    p = np.array([md.P0, 2e5, 6e5, 9e5, md.PS, 1e6])  # 2e5: choked (ratio < 0.528)
    q = m.valve_flow(p, u1=1.0, u2=1.0)
    assert q.shape == (2, 6)
    # Orifice flow: choked (the rated flow) at a low pressure ratio, none at or above PS; the
    # exhaust none at ambient, more the higher the chamber pressure.
    assert q[0, 0] == pytest.approx(pp.umax_supply, rel=1e-12)
    assert q[0, 4] == 0.0 and q[0, 5] == 0.0
    assert q[1, 0] == 0.0 and np.all(np.diff(q[1, :5]) > 0)
    assert np.all(np.diff(q[0, 1:5]) < 0)
    # Openings scale; a higher supply pressure (the plant's supply-tank path) gives a choked
    # flow proportional to it.
    np.testing.assert_array_equal(m.valve_flow(p, 0.5, 0.0), np.stack([0.5 * q[0], 0 * q[1]]))
    assert m.valve_flow(2e5, 1.0, 0.0, ps=2 * md.PS)[0] == pytest.approx(2 * pp.umax_supply, rel=1e-12)
    # The same flows as at the states of those pressures.
    x = np.stack([np.full(6, 3e-3), np.zeros(6), p * md.V(3e-3)])
    np.testing.assert_allclose(m.flows(x, [1.0, 1.0]), q, rtol=1e-14)
    with pytest.raises(ValueError, match="above model.P0"):
        m.valve_flow(2e5, ps=0.5e5)


def test_truck_options_and_mixed_arguments_are_refused():
    with pytest.raises(ValueError, match="friction and supply tank"):
        model.PlantModel(plant="truck")
    with pytest.raises(TypeError, match="either params"):
        model.PlantModel(clutchctl.plant_params(1), Kl=4000.0)


def doc_example() -> str:
    text = DOC.read_text(encoding="utf-8")
    m = re.search(r"<!-- example: solve_ivp -->\s*```python\n(.*?)```", text, re.S)
    assert m, "docs/MODEL.md lost its solve_ivp example"
    return m.group(1)


def test_the_docs_solve_ivp_example_reproduces_simulate():
    scope: dict = {}
    exec(compile(doc_example(), str(DOC), "exec"), scope)  # noqa: S102 - our own docs
    run, x = scope["run"], scope["x"]
    assert x.shape == (3, len(run))
    # The tolerance docs/MODEL.md states: RK4 at 0.25 ms against an adaptive solve at 1e-10.
    assert np.max(np.abs(x[0] - run.x1)) < 1e-9        # [m]
    assert np.max(np.abs(x[1] - run.x2)) < 1e-6        # [m/s]
    assert np.max(np.abs(x[2] - run.x3) / run.x3) < 1e-9
    # And the run did move: three steps, both valves used.
    assert run.x1.max() > 6.5e-3 and run.supply_cmd.any() and run.exhaust_cmd.any()


def test_orifice_plant_without_delays_is_reproduced_too():
    code = doc_example().replace('cc.simulate(ref, "III", 1)', 'cc.simulate(ref, "III", 1, plant="realistic", '
                                 'dead_time=0.0, supply_open_delay=0.0, supply_close_delay=0.0, '
                                 'exhaust_open_delay=0.0, exhaust_close_delay=0.0)')
    assert "realistic" in code
    scope: dict = {}
    exec(compile(code, str(DOC), "exec"), scope)  # noqa: S102
    run, x = scope["run"], scope["x"]
    assert np.max(np.abs(x[0] - run.x1)) < 1e-9
    assert np.max(np.abs(x[1] - run.x2)) < 1e-6
    assert np.max(np.abs(x[2] - run.x3) / run.x3) < 1e-9


def test_valve_history_refuses_delayed_valves():
    run = clutchctl.simulate(np.full(20, 1e-3), "III", 1, plant="realistic")
    with pytest.raises(ValueError, match="lag their commands"):
        model.valve_history(run)


def test_nlsys():
    import control as ct  # a test dependency: a missing one fails here, it is not skipped
    m = model.PlantModel(valveset=1)
    sys = m.nlsys()
    assert sys.state_labels == ["x1", "x2", "x3"]
    assert sys.input_labels == ["u1", "u2"] and sys.output_labels == ["x1", "p"]
    x = np.array([5e-3, 0.0, 3e5 * m.model.V(5e-3)])
    np.testing.assert_array_equal(sys.dynamics(0.0, x, [0.0, 1.0]), m.f(0.0, x, [0.0, 1.0]))
    np.testing.assert_allclose(sys.output(0.0, x, [0.0, 0.0]), [5e-3, 3e5], rtol=1e-15)
    # At the equilibrium of eq (2), valves closed: at rest (x2' = 0 to rounding).
    xs = np.array([5e-3, 0.0, m.model.x3_star(5e-3)])
    assert np.max(np.abs(sys.dynamics(0.0, xs, [0.0, 0.0]))) < 1e-9
    lin = sys.linearize(xs, [0.0, 0.0])
    assert lin.A.shape == (3, 3) and lin.B.shape == (3, 2)
    # x3' = R T0 Umax per unit supply opening.
    assert lin.B[2, 0] == pytest.approx(m.model.R * m.model.T0 * m.params.umax_supply, rel=1e-6)
    resp = ct.input_output_response(sys, np.linspace(0.0, 0.01, 11), np.zeros((2, 11)), xs)
    assert np.allclose(resp.outputs[0], 5e-3, atol=1e-12)
    with pytest.raises(ValueError, match="outputs"):
        m.nlsys(outputs=("x9",))
