"""Bad input from Python: a clear error naming what is wrong, or the safe valve state; never a
crash and never a command computed from NaN."""
import math
import re

import numpy as np
import pytest

import clutchctl as cc
from clutchctl import _core

NAN, INF = float("nan"), float("inf")


@pytest.mark.parametrize("kw,field", [
    (dict(M=-1.0), "model.M"), (dict(A=0.0), "model.A"), (dict(Kl=NAN), "model.Kl"),
    (dict(eps=-1e-7), "eps"), (dict(k=0.0), "gains.k"), (dict(min_open_interval=-0.02), "timing.min_open_interval"),
    (dict(x1_meas_min=0.03), "x1_meas_min"), (dict(p_meas_min=2e6), "p_meas_min"), (dict(PS=1e5), "model.PS"),
])
def test_invalid_controller_parameters_name_the_field(kw, field):
    with pytest.raises(ValueError, match=rf"invalid ControllerParams: {field}\b"):
        cc.controller_params(1, "III", **kw)


@pytest.mark.parametrize("kw,field", [
    (dict(M=-1.0), "model.M"), (dict(V0=0.0), "model.V0"), (dict(substeps=0), "substeps"),
    (dict(dead_time=-1e-3), "dead_time"), (dict(x1_init=0.03), "x1_init"), (dict(p_noise=INF), "p_noise"),
    (dict(umax_supply=NAN), "umax_supply"), (dict(x1_max=-0.025), "model.x1_max"),
])
def test_invalid_plant_parameters_name_the_field(kw, field):
    with pytest.raises(ValueError, match=rf"invalid PlantParams: {field}\b"):
        cc.plant_params(1, **kw)


def test_unknown_or_mistyped_overrides(bench1):
    with pytest.raises(TypeError, match="unknown parameter 'Kll'"):
        cc.controller_params(1, Kll=4000)
    with pytest.raises(TypeError, match="unknown parameter 'colour'"):
        cc.simulate(bench1, colour="red")
    with pytest.raises(TypeError, match="substeps"):
        cc.plant_params(1, substeps="four")
    with pytest.raises(ValueError, match="valveset must be 1 or 2"):
        cc.controller_params(3)
    with pytest.raises(ValueError, match="controller must be I, II, III, IV, PID or SMC"):
        cc.simulate(bench1, controller="V")
    with pytest.raises(ValueError, match="flow must be"):
        cc.plant_params(1, flow="laminar")


def test_direct_construction_of_invalid_params_is_refused_by_cpp(bench1):
    p = _core.ControllerParams()
    p.gains.lambda1 = -1.0
    with pytest.raises(ValueError, match="gains.lambda1"):
        _core.Controller(p)
    q = _core.PlantParams()
    q.period = 0.0
    with pytest.raises(ValueError, match="period"):
        _core.Plant(q)
    with pytest.raises(ValueError, match="gains.lambda1"):
        cc.simulate(bench1, controller=p)


@pytest.mark.parametrize("bad", [NAN, INF, -INF, -0.5e-3, 0.026])
def test_bad_reference_sample_is_named(bad, bench1):
    ref = bench1
    ref[1234] = bad
    with pytest.raises(ValueError, match=r"reference sample 1234 \(t = 1.234 s\)"):
        cc.simulate(ref)
    with pytest.raises(ValueError, match="1-D"):
        cc.simulate(np.zeros((3, 3)))
    with pytest.raises(ValueError, match="non-empty"):
        cc.simulate([])


@pytest.mark.parametrize("x1,p,ref,reason", [
    (NAN, 2e5, 5e-3, cc.OffReason.BAD_POSITION), (INF, 2e5, 5e-3, cc.OffReason.BAD_POSITION),
    (0.1, 2e5, 5e-3, cc.OffReason.BAD_POSITION), (5e-3, NAN, 5e-3, cc.OffReason.BAD_PRESSURE),
    (5e-3, -1.0, 5e-3, cc.OffReason.BAD_PRESSURE), (5e-3, 1e8, 5e-3, cc.OffReason.BAD_PRESSURE),
    (5e-3, 2e5, NAN, cc.OffReason.BAD_REFERENCE), (5e-3, 2e5, 0.03, cc.OffReason.BAD_REFERENCE),
])
def test_bad_measurements_give_the_safe_state(x1, p, ref, reason):
    c = cc.Controller(valveset=2)
    assert c.step(0.0, 1.1e5, 16e-3).cmd.supply  # a valve is open before the bad tick
    out = c.step(x1, p, ref)
    assert (out.cmd.supply, out.cmd.exhaust) == (False, False)
    assert out.law == cc.Law.OFF and out.reason == reason
    after = c.step(1e-3, 1.2e5, 16e-3)
    assert math.isfinite(after.x2_hat) and after.reason == cc.OffReason.NONE


def test_bad_velocity_measurement_and_plant_input():
    c = cc.Controller(valveset=1)
    assert c.step(5e-3, 2e5, 10e-3, x2=NAN).reason == cc.OffReason.BAD_VELOCITY
    p = cc.Plant(valveset=1)
    with pytest.raises(ValueError, match=r"\+1 \(supply\), 0 \(closed\) or -1 \(exhaust\)"):
        p.step(2)
    with pytest.raises(ValueError, match="could not convert"):
        c.step("five", 2e5, 5e-3)
    with pytest.raises(TypeError):
        c.step(None, 2e5, 5e-3)


@pytest.mark.parametrize("make,kw,message", [
    (cc.controller_params, dict(k=True), "k must be a number, got True"),
    (cc.controller_params, dict(eps="1e-5"), "eps must be a number, got '1e-5'"),
    (cc.controller_params, dict(shared_interval=None), "shared_interval must be true or false, got None"),
    (cc.controller_params, dict(shared_interval=1), "shared_interval must be true or false, got 1"),
    (cc.plant_params, dict(substeps=4.0), "substeps must be a whole number, got 4.0"),
    (cc.plant_params, dict(seed=False), "seed must be a whole number, got False"),
    (cc.plant_params, dict(Kl=None), "Kl must be a number, got None"),
    (cc.plant_params, dict(flow=1), "flow must be a FlowModel, got 1"),
])
def test_override_types_are_checked_naming_the_field(make, kw, message):
    with pytest.raises(TypeError, match=re.escape(message)):
        make(1, **kw)


@pytest.mark.parametrize("make,kw,message", [
    (cc.controller_params, dict(x1_meas_max=1e308), "invalid ControllerParams: x1_meas_max must be in [-0.1, 0.1] m"),
    (cc.controller_params, dict(p_meas_max=1e12), "invalid ControllerParams: p_meas_max must be in (0, 1e+07] Pa"),
    (cc.controller_params, dict(x1_max=1.0), "invalid ControllerParams: model.x1_max must be in [0.0001, 0.1] m"),
    (cc.plant_params, dict(PS=1e9), "invalid PlantParams: model.PS must be in (0, 1e+07] Pa"),
    (cc.plant_params, dict(seed=-1), "invalid PlantParams: seed must be a whole number in [0, 2^64 - 1] (got -1)"),
    (cc.plant_params, dict(seed=2 ** 64), "invalid PlantParams: seed must be a whole number in [0, 2^64 - 1]"),
    (cc.plant_params, dict(substeps=2 ** 40), "invalid PlantParams: substeps must be in [1, 10000]"),
])
def test_override_ranges_are_checked_naming_the_field(make, kw, message):
    with pytest.raises(ValueError, match=re.escape(message)):
        make(1, **kw)


def test_overrides_of_the_right_type_pass_numpy_scalars_included(bench1):
    p = cc.plant_params(1, seed=np.int64(3), Kl=np.float64(4500.0), substeps=8, x1_noise=0)
    assert p.seed == 3 and p.model.Kl == 4500.0 and p.substeps == 8 and p.x1_noise == 0.0
    c = cc.controller_params(2, shared_interval=np.bool_(True), k=300, eps=1e-5)
    assert c.timing.shared_interval is True and c.gains.k == 300.0
    with pytest.raises(ValueError, match=re.escape("seed must be a whole number in [0, 2^64 - 1] (got -1)")):
        cc.simulate(bench1[:100], seed=-1)


def test_a_period_other_than_the_reference_sample_period_is_refused(bench1):
    with pytest.raises(ValueError, match=r"period must be 0.001 s, the sample period of the reference.*got 0.002 s"):
        cc.simulate(bench1[:100], period=0.002)
    p = cc.controller_params(1)
    p.period = 0.0005
    with pytest.raises(ValueError, match=r"period must be 0.001 s.*got 0.0005 s for the controller"):
        cc.simulate(bench1[:100], controller=p)
    q = cc.plant_params(1)
    q.period = 0.002
    with pytest.raises(ValueError, match=r"got 0.002 s for the plant"):
        cc.simulate(bench1[:100], plant=q)
