"""The ADC quantiser in calibration's measurement model (clutchctl/calibration/sensor.py), on
synthetic readings whose truth is known."""
import numpy as np
import pytest

from clutchctl.calibration import fit as F
from clutchctl.calibration import sensor as S
from clutchctl.calibration.record import Record
from test_calibration_bootstrap_mutants import make_problem

STEP, SIGMA = 1000.0, 200.0   # the truck's pressure: 10 mbar steps, 200 Pa of noise before them


def quantised(values, sigma, step, rng):
    return step * np.round((np.asarray(values, float) + sigma * rng.standard_normal(np.shape(values))) / step)


def rests_of(rng, n_rests=150, n=60, step=STEP, sigma=SIGMA):
    trues = 1e5 + rng.uniform(0, 5 * step, n_rests)
    return trues, [quantised(np.full(n, t), sigma, step, rng) for t in trues]


def test_the_expected_reading_is_the_mean_of_many_quantised_readings():
    rng = np.random.default_rng(1)
    q = S.Quantiser(STEP, SIGMA)
    y = np.linspace(1e5, 1e5 + 2 * STEP, 41)
    mc = np.array([quantised(np.full(200_000, v), SIGMA, STEP, rng).mean() for v in y])
    # Monte Carlo's own error is about 1000 * 0.5 / sqrt(200000) ~ 1 Pa; the bias it removes, 145 Pa.
    assert np.max(np.abs(S.expected_reading(y, q) - mc)) < 6.0
    assert np.max(np.abs(y - mc)) > 100.0
    # at a level and half-way between two, the mean reading is the value itself (symmetry)
    np.testing.assert_allclose(S.expected_reading(np.array([1e5, 1e5 + 500.0]), q), [1e5, 1e5 + 500.0], atol=1e-6)


def test_no_quantiser_or_noise_of_a_step_leaves_the_values_as_they_are():
    y = np.linspace(0.0, 0.02, 11)
    assert S.expected_reading(y, None) is y
    np.testing.assert_array_equal(S.expected_reading(y, S.Quantiser(6.1e-6, 6.1e-6)), y)
    # a noiseless quantiser is modelled at the floor ratio, never as the staircase itself
    assert S.Quantiser(STEP, 0.0).ratio == S.MIN_RATIO


@pytest.mark.parametrize("sigma", [100.0, 200.0, 400.0])
def test_the_noise_before_the_quantiser_is_found_from_rests(sigma):
    rng = np.random.default_rng(int(sigma))
    _, rests = rests_of(rng, sigma=sigma)
    assert S.estimate_sigma(rests, STEP) == pytest.approx(sigma, rel=0.1)


def test_a_rests_value_under_the_quantiser_beats_the_mean_of_its_readings():
    rng = np.random.default_rng(7)
    trues, rests = rests_of(rng)
    q = S.Quantiser(STEP, S.estimate_sigma(rests, STEP))
    ml = np.array([S.rest_value(r, q) for r in rests])
    mean = np.array([r.mean() for r in rests])
    rms_ml, rms_mean = (float(np.sqrt(np.mean((e - trues) ** 2))) for e in (ml, mean))
    assert rms_ml < 0.7 * rms_mean        # measured: 52 against 109 Pa
    assert rms_ml < 0.08 * STEP


def test_the_step_is_found_only_where_the_readings_are_whole_steps_apart():
    rng = np.random.default_rng(3)
    _, rests = rests_of(rng)
    assert S.detect_step(np.diff(np.concatenate(rests))) == STEP
    assert S.detect_step(rng.normal(0.0, 5.0, 1000)) is None       # unquantised readings
    assert S.detect_step(np.full(10, STEP)) is None                 # too few differences
    d = np.r_[np.full(95, STEP), np.full(5, 1.5 * STEP)]            # 5 % off the grid
    assert S.detect_step(d) is None


def _record(step_p, rng, n_rests=40, n=80):
    """Rests at random pressures, valves closed, with one supply tick between them."""
    ps, xs, cmd = [], [], []
    for t in 1e5 + rng.uniform(0, 5 * STEP, n_rests):
        p = np.full(n, t) + SIGMA * rng.standard_normal(n)
        ps.append(step_p * np.round(p / step_p) if step_p else p)
        xs.append(np.full(n, 5e-3) + 5e-6 * rng.standard_normal(n))
        c = np.zeros(n, np.uint8)
        c[0] = 1
        cmd.append(c)
    cmd = np.concatenate(cmd)
    return Record("r", np.concatenate(xs), np.concatenate(ps), cmd, np.ones(cmd.size, bool), kind="run")


def test_the_pipelines_quantiser_is_found_on_quantised_pressure_and_only_there():
    rng = np.random.default_rng(11)
    rests = [F.Rest(0, 80 * k + 5, 80 * k + 80, 5e-3, 0.0, 0) for k in range(40)]
    rec = _record(STEP, rng)
    noise, out = F.model_quantisers([rec], rests, F.Noise(5e-6, 300.0))
    assert noise.x1_q is None                                     # x1 is not quantised here
    assert noise.p_q is not None and noise.p_q.step == STEP
    assert noise.p_q.sigma == pytest.approx(SIGMA, rel=0.2)
    assert [r.x1 for r in out] == [r.x1 for r in rests]           # untouched channel
    assert all(abs(r.p - rec.p[r.begin:r.end].mean()) < STEP for r in out)
    plain = _record(0.0, np.random.default_rng(11))
    noise2, out2 = F.model_quantisers([plain], rests, F.Noise(5e-6, 300.0))
    assert noise2.x1_q is None and noise2.p_q is None
    assert out2 == list(rests)


def test_the_residuals_compare_readings_with_their_expectation():
    """Problem.residuals on the real plant: with a pressure quantiser each simulated pressure
    enters as its expected reading; without one, as itself."""
    pr = make_problem()
    names = ["umax_supply"]
    plain = F.Problem(pr["recs"], pr["segs"], pr["base"], names, pr["noise"], pr["dead_time"])
    q = S.Quantiser(STEP, SIGMA)
    noise_q = F.Noise(pr["noise"].x1, pr["noise"].p, None, q)
    quant = F.Problem(pr["recs"], pr["segs"], pr["base"], names, noise_q, pr["dead_time"])
    th = plain.theta0(pr["truth"])
    xs, ps = plain.simulate(plain.params(th))
    m = plain.mask
    n = int(m.sum())
    r0, rq = plain.residuals(th), quant.residuals(th)
    np.testing.assert_allclose(r0[n:], (ps[m] - plain.p[m]) / pr["noise"].p)
    np.testing.assert_allclose(rq[n:], (S.expected_reading(ps[m], q) - plain.p[m]) / pr["noise"].p)
    np.testing.assert_array_equal(rq[:n], r0[:n])          # position: no quantiser, the same
    assert np.max(np.abs(rq[n:] - r0[n:])) > 0.3            # the pressure's bias, in noise units


class _Stop(Exception):
    pass


def test_calibrate_models_the_quantiser_only_when_asked(monkeypatch):
    """calibrate(quantiser=True) finds the truck ECU's 1000 Pa pressure steps and the 200 Pa of
    noise before them in a simulated run, and gives the position (6.1 um steps under 5 um of
    noise) no model with a bias; by default it does not model them at all. (Stopped after the rests: the fit
    itself is the calibration tests'.)"""
    import clutchctl as cc
    from clutchctl.calibration import calibrate, plan
    from test_calibration import clutch
    _, truth = clutch(40)
    run = cc.simulate(plan.plan_reference(2, 30.0), "IV", 2, plant=truth)
    seen = {}
    real = F.model_quantisers

    def spy(recs, rests, noise):
        out = real(recs, rests, noise)
        seen["noise"] = out[0]
        return out

    def stop(*args, **kw):
        raise _Stop

    monkeypatch.setattr(F, "model_quantisers", spy)
    monkeypatch.setattr(F, "fit_rests", stop)
    with pytest.raises(_Stop):
        calibrate(run, 2)
    assert seen == {}
    with pytest.raises(_Stop):
        calibrate(run, 2, quantiser=True)
    xq = seen["noise"].x1_q           # 5 um under 6.1 um steps, 0.82 of a step: none, or one without bias
    y = np.linspace(0.0, 0.025, 1001)
    assert xq is None or np.max(np.abs(S.expected_reading(y, xq) - y)) < 1e-6 * xq.step
    assert seen["noise"].p_q.step == pytest.approx(1000.0)
    assert seen["noise"].p_q.sigma == pytest.approx(200.0, rel=0.25)


def test_the_step_is_found_at_any_scale_and_at_the_edges_of_its_rules():
    """A micrometre step (the position's) as well as a kilopascal one; 20 differences are enough;
    exactly 99 % of them on the grid still is."""
    um = 6.1e-6
    assert S.detect_step(np.r_[np.full(10, um), np.full(10, 2 * um)]) == pytest.approx(um)
    assert S.detect_step(np.full(20, STEP)) == STEP
    assert S.detect_step(np.full(19, STEP)) is None
    assert S.detect_step(np.r_[np.full(99, STEP), [1.5 * STEP]]) == STEP      # 99 % exactly


def test_a_rests_readings_are_counted_on_nine_levels_around_its_mode():
    mode, c = S._rest_counts(np.array([0.0, 0.0, 0.0, -4 * STEP, 4 * STEP, 7 * STEP, -9 * STEP]), STEP)
    assert mode == 0.0
    # levels -4 .. +4; readings beyond them count at the outermost
    np.testing.assert_array_equal(c, [2, 0, 0, 0, 3, 0, 0, 0, 2])
    q = S.Quantiser(STEP, SIGMA)
    assert abs(S.rest_value(np.array([1e5] * 30 + [1e5 + 6 * STEP]), q) - 1e5) < STEP


def test_a_level_above_is_as_probable_as_the_level_below():
    """The level probabilities are symmetric about the true value also far out, where a
    difference of two CDFs near 1 would cancel to 0; so an outlier above moves a rest's value as
    far as one below."""
    for ratio in (S.MIN_RATIO, 0.2, 0.5):
        P = S._level_probabilities(np.array([0.0]), ratio, S._LEVELS)[0]
        np.testing.assert_allclose(np.log(P), np.log(P[::-1]), rtol=1e-9)
    q = S.Quantiser(STEP, SIGMA)
    base = [1e5] * 30
    for k in (2, 3, 4):
        up = S.rest_value(np.array(base + [1e5 + k * STEP]), q) - 1e5
        down = S.rest_value(np.array(base + [1e5 - k * STEP]), q) - 1e5
        assert up > 0 and up == pytest.approx(-down, abs=0.01 * STEP)


def test_the_noise_estimate_uses_rests_of_five_readings_and_stays_on_its_grid():
    rng = np.random.default_rng(5)
    _, rests = rests_of(rng, n_rests=400, n=5)
    est = S.estimate_sigma(rests, STEP)
    grid = np.geomspace(S.MIN_RATIO, S.MAX_RATIO, 46) * STEP      # 5 % apart
    assert np.min(np.abs(grid - est)) < 1e-9 * STEP
    assert est == pytest.approx(SIGMA, rel=0.15)
    assert est < S.MAX_RATIO * STEP
    # no rest long enough: the largest ratio, where the model is the identity
    assert S.estimate_sigma([np.full(4, 1e5)], STEP) == S.MAX_RATIO * STEP
    # noise of several steps: never above the grid
    _, noisy = rests_of(rng, sigma=5 * STEP)
    assert S.estimate_sigma(noisy, STEP) == pytest.approx(S.MAX_RATIO * STEP)


def test_the_expected_reading_of_integer_values():
    q = S.Quantiser(STEP, SIGMA)
    y = np.array([100_250, 100_500], dtype=np.int64)
    np.testing.assert_allclose(S.expected_reading(y, q), S.expected_reading(y.astype(float), q))


def test_the_quiet_differences_are_those_between_consecutive_closed_known_ticks():
    p = np.array([0.0, 1.0, 3.0, 6.0, 10.0, 15.0, np.nan, 28.0])
    cmd = np.array([0, 0, 1, 0, 0, 0, 0, 0], np.uint8)
    known = np.array([True, True, True, True, False, True, True, True])
    rec = Record("q", np.zeros(8), p, cmd, known, kind="run")
    # pairs (0,1) quiet; (1,2), (2,3) touch a command; (3,4), (4,5) an unknown one; (5,6), (6,7) a NaN
    np.testing.assert_array_equal(F._quiet_diffs([rec], "p"), [1.0])
    np.testing.assert_array_equal(F._quiet_diffs([rec, rec], "p"), [1.0, 1.0])
    assert F._quiet_diffs([], "p").shape == (0,)


def test_both_channels_quantised_each_gets_its_model_and_the_noise_levels_stay():
    """A position quantised as coarsely as the pressure (10 um steps under 2 um of noise) is
    modelled too, its rests taken at their likeliest level; the noise levels handed in stay."""
    rng = np.random.default_rng(13)
    n, k = 80, 40
    xs, ps, cmd = [], [], []
    for _ in range(k):
        x, p = 5e-3 + rng.uniform(0, 5e-5), 1e5 + rng.uniform(0, 5 * STEP)
        xs.append(quantised(np.full(n, x), 2e-6, 1e-5, rng))
        ps.append(quantised(np.full(n, p), SIGMA, STEP, rng))
        c = np.zeros(n, np.uint8)
        c[0] = 1
        cmd.append(c)
    cmd = np.concatenate(cmd)
    rec = Record("r", np.concatenate(xs), np.concatenate(ps), cmd, np.ones(cmd.size, bool), kind="run")
    rests = [F.Rest(0, n * j + 5, n * j + n, 0.0, 0.0, 0) for j in range(k)]
    noise, out = F.model_quantisers([rec], rests, F.Noise(5e-6, 300.0))
    assert (noise.x1, noise.p) == (5e-6, 300.0)
    assert noise.x1_q.step == pytest.approx(1e-5) and noise.x1_q.sigma == pytest.approx(2e-6, rel=0.3)
    for r in out:
        assert r.x1 == S.rest_value(rec.x1[r.begin:r.end], noise.x1_q)
        assert r.p == S.rest_value(rec.p[r.begin:r.end], noise.p_q)
    # pressure noise of two steps: its quantiser has no bias to model (the estimate tops the grid)
    noisy = Record("n", rec.x1, quantised(np.repeat(1e5 + rng.uniform(0, 5 * STEP, k), n), 2 * STEP, STEP, rng),
                   cmd, np.ones(cmd.size, bool), kind="run")
    noise2, _ = F.model_quantisers([noisy], rests, F.Noise(5e-6, 300.0))
    assert noise2.p_q is None and noise2.x1_q is not None
