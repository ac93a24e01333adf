"""Controller IV from Python: the stepped loop is bit-identical to the C++ run, its parameters are
validated, and on a worn clutch it holds the paper's requirement where II does not."""
import numpy as np
import pytest

import clutchctl as cc
from clutchctl import _core, metrics, sequences

BENCH = sequences.benchmark(2)
NOISE = dict(x1_noise=5e-6, p_noise=200.0, seed=4)


@pytest.mark.parametrize("vs", [1, 2])
def test_python_stepped_iv_is_bit_identical_to_the_cpp_run(vs):
    ref = BENCH[:4000]
    run = cc.simulate(ref, "IV", vs, realistic=True, **NOISE)
    ctrl, plant = cc.Controller(valveset=vs, controller="IV"), cc.Plant(valveset=vs, realistic=True, **NOISE)
    x1, w, kl = [], [], []
    for r in ref:
        x1.append(plant.state[0])
        y = plant.measure()
        out = ctrl.step(y.x1, y.p, r)
        w.append(out.cmd.w)
        kl.append(out.Kl_hat)
        plant.step(out)
    np.testing.assert_array_equal(np.array(x1), run.x1)
    np.testing.assert_array_equal(np.array(w), run.w.astype(int))
    assert np.count_nonzero(run.w) > 5
    assert np.isfinite(kl).all()


def test_iv_parameters_are_validated():
    with pytest.raises(ValueError, match="robust.fine_tol"):
        p = cc.controller_params(1, "IV")
        p.robust.fine_tol = -1.0
        cc.Controller(p)
    with pytest.raises(ValueError, match="robust.rest_window"):
        p = cc.controller_params(1, "IV")
        p.robust.rest_window = 100
        cc.Controller(p)


@pytest.mark.parametrize("vs", [1, 2])
def test_iv_meets_the_requirement_on_a_worn_clutch_where_ii_does_not(vs):
    plant = cc.plant_params(vs, True, Kl=0.8 * cc.plant_params(vs).model.Kl, **NOISE)
    res = {}
    for name in ("II", "IV"):
        run = cc.simulate(BENCH, controller=cc.controller_params(vs, name), plant=plant)
        steps = [s for s in metrics.step_metrics(run) if s.in_engage_area]
        res[name] = (sum(bool(s.meets_requirement) for s in steps), len(steps),
                     max(s.end_error_mm for s in steps))
    met, n, worst = res["IV"]
    assert met == n == 6
    assert worst <= 0.1
    assert res["II"][0] < n  # the baseline does not: the test could fail


@pytest.mark.parametrize("vs", [1, 2])
def test_iv_learns_the_truck_friction_after_one_reversal_and_none_where_there_is_none(vs):
    truck = cc.plant_params(vs, plant="truck", **NOISE)
    run = cc.simulate(BENCH, "IV", vs, plant=truck)
    fc = truck.friction.Fc
    # By 2 s the benchmark has made its first reversal (16 -> 10 mm at 1.5 s) and rested twice:
    # the estimate is most of the way there (with the former prior std of 30 N: 42-56 N).
    assert run.Fc_hat[2000] >= 0.6 * fc
    assert 0.6 * fc <= run.Fc_hat[-1] <= 1.2 * fc
    for plant in ("paper", "realistic"):  # frictionless pistons: noise must not become friction
        assert np.max(cc.simulate(BENCH, "IV", vs, plant=plant, **NOISE).Fc_hat) < 20.0


def test_iv_estimate_and_mode_are_reported():
    ctrl = cc.Controller(valveset=1, controller="IV")
    out = ctrl.step(0.0, 1.095e5, 5e-3)
    assert out.mode == _core.RobustMode.MOVE
    assert out.cmd.supply
    assert out.Kl_hat == cc.controller_params(1).model.Kl  # the prior until a rest is seen
    assert out.p_eq_std > 0


def _cell_run(valveset, plant, load, seed, sequence, **robust):
    """A matrix cell's IV run with ``robust`` parameters overridden."""
    from clutchctl import evaluate
    cp = evaluate.controller_for("IV", valveset, plant)
    for k, v in robust.items():
        setattr(cp.robust, k, v)
    return cc.simulate(evaluate.reference(sequence), cp, plant=evaluate.plant_for(plant, valveset, load, seed))


def _cell_step(valveset, plant, load, seed, sequence, index, span, **robust):
    """Step ``index`` of a matrix cell's IV run with ``robust`` parameters overridden (its from ->
    to span [mm] checked, so a changed sequence cannot silently move the test) and the run."""
    run = _cell_run(valveset, plant, load, seed, sequence, **robust)
    step = metrics.step_metrics(run)[index]
    assert (step.from_mm, step.ref_mm) == pytest.approx(span, abs=0.01)
    return step, run


def _hunting_step(sec_reach):
    """The 5.0 -> 6.8 mm step of tuning sequence 'random 1005' on the paper plant (valveset 2,
    Kl x0.8, noise seed 101): its two nearest rests, 6.66 and 6.95 mm, are each 0.14 mm off (the
    ideal valves' air lattice), and a pulse sized on the estimate's slope looks like an
    improvement from either."""
    return _cell_step(2, "paper", "Kl x0.8", 101, "random 1005", 4, (5.0, 6.8), sec_reach=sec_reach)[0]


def test_iv_sizes_pulses_on_the_measured_slope_once_one_made_the_error_worse():
    with_sec = _hunting_step(cc.controller_params(2, "IV").robust.sec_reach)
    without = _hunting_step(0.0)
    # Without the measured slope IV alternates between the two rests to the end of the dwell;
    # with it, it stays at one. Measured: limit cycle 0.313 mm -> 0, end error 0.14 mm either way.
    assert without.limit_cycle_mm > 0.2
    assert with_sec.limit_cycle_mm <= 0.1
    assert with_sec.openings_supply + with_sec.openings_exhaust < without.openings_supply + without.openings_exhaust
    assert with_sec.end_error_mm < 0.2


def _soft_clutch_first_step(pair_gain):
    """The first step (0 -> 6.7 mm) of tuning sequence 'random 1005' on the realistic plant,
    valveset 2 with the other valveset's clutch (noise seed 102): the move ends 0.27 mm short,
    and on that soft clutch one supply pulse moves the piston far past the target while no
    supply/exhaust pair lands within the 0.05 mm tolerance."""
    return _cell_step(2, "realistic", "other clutch", 102, "random 1005", 1, (0.0, 6.7), pair_gain=pair_gain)[0]


def test_iv_takes_the_nearest_pair_where_none_fits_the_tolerance():
    nearest = _soft_clutch_first_step(cc.controller_params(2, "IV").robust.pair_gain)
    strict = _soft_clutch_first_step(0.0)
    # Measured: 0.27 mm (fails the requirement) -> 0.013 mm with two more openings.
    assert strict.end_error_mm > 0.2 and not strict.meets_requirement
    assert nearest.end_error_mm < 0.1 and nearest.meets_requirement


def _stuck_rest_run(stuck_noise):
    """Validation cell VS2 truck, nominal clutch, noise seed 103, sequence 'random 1011' (not a
    tuning or evaluation sequence): in its first dwells several pulses do not move the piston,
    and the rests after them lie inside the stick band."""
    step, run = _cell_step(2, "truck", "nominal", 103, "random 1011", 3, (3.4, 6.9), stuck_noise=stuck_noise)
    return step, run, [s for s in metrics.step_metrics(run) if s.in_engage_area]


def test_iv_weights_rests_after_a_stuck_pulse_less():
    default = cc.controller_params(2, "IV").robust
    assert default.stuck_noise > default.force_noise
    step, run, engage = _stuck_rest_run(default.stuck_noise)
    bad_step, bad_run, bad_engage = _stuck_rest_run(default.force_noise)
    hi = _core.load_range(cc.controller_params(2, "IV").model, default)[1]
    # Weighted like a rest after sliding, those rests drive Ml onto its bound and Fc onto
    # friction_max, and IV hunts over millimetres (measured: 4.8 mm end error, 5 of 11 steps
    # pass, 125 openings); weighted as the band allows: 0.04 mm, 11 of 11, 37 openings (Ml still
    # wanders to 81 000 N/m against 20 000: rests at one position cannot separate it from Kl, Ll).
    # A closed-loop effect only: every rest at 75 N passes here too (0.09 mm); that the weight
    # applies to stuck rests alone is test_robust's case and the next test.
    assert bad_step.end_error_mm > 1.0 and sum(s.meets_requirement for s in bad_engage) < len(bad_engage)
    assert np.max(bad_run.Ml_hat) >= hi.Ml and np.max(bad_run.Fc_hat) >= hi.Fc
    assert step.end_error_mm < 0.1 and all(s.meets_requirement for s in engage)
    assert np.max(run.Ml_hat) < hi.Ml and np.max(run.Fc_hat) < 0.5 * hi.Fc
    openings = [(t["openings_supply"] + t["openings_exhaust"]) for t in map(metrics.run_metrics, (run, bad_run))]
    assert openings[0] < 0.5 * openings[1]


def test_stuck_noise_has_no_part_where_no_pulse_sticks():
    # On the frictionless realistic plant every fine pulse moves the piston, so no rest is a
    # stuck one and stuck_noise must change nothing (the C++ test_robust case checks the
    # weighting itself on a synthetic stuck pulse).
    runs = [_cell_run(1, "realistic", "Kl x0.8", 101, "random 1001", stuck_noise=n)
            for n in (cc.controller_params(1, "IV").robust.stuck_noise, 1000.0)]
    np.testing.assert_array_equal(runs[0].x1, runs[1].x1)
    np.testing.assert_array_equal(runs[0].Kl_hat, runs[1].Kl_hat)
    assert np.count_nonzero(np.diff(runs[0].Kl_hat)) > 5  # the estimate did learn there
