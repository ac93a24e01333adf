"""The calibration's segment bootstrap (clutchctl.calibration.fit: bootstrap, _boot_one, _spread)
on a real small problem, in this process: the refits are the real Problem and fit_stage on the C++
plant, not fakes. Written for the mutation campaign's survivors (docs/TESTING.md, "The
survivors"): the existing test (test_calibration.py) replaces Problem and fit_stage with fakes
that ignore their arguments, and the calibrations that bootstrap for real do so in forked workers
that mutmut does not see.

The problem: the truck preset (valveset 2, regulated supply, no sensor noise) driven open loop by
hand-made pulses from the rest stop (supply, then exhaust), five rest-to-rest segments, refitted
for three of the parameters from a start 10 % off."""
import multiprocessing.context as mpc

import numpy as np
import pytest

from clutchctl import _core
from clutchctl.calibration import fit
from clutchctl.calibration.pipeline import plant_preset
from clutchctl.calibration.record import Record

NAMES = ["umax_supply", "latency.supply_open", "model.Kl"]


def make_problem():
    pp = _core.valveset_plant(2, plant_preset("truck"))
    pp.supply_tank.enabled = False
    pp.x1_noise = pp.p_noise = 0.0
    cmd = []
    for kind, n in [(0, 200), (1, 40), (0, 400), (1, 20), (0, 400), (2, 15), (0, 400), (1, 30), (0, 400),
                    (2, 30), (0, 400)]:
        cmd += [kind] * n
    cmd = np.array(cmd, np.uint8)
    xs, ps = _core.run_open_loop(pp, cmd, np.array([0]), np.array([cmd.size]), np.array([0.0]),
                                 np.array([pp.model.P0]))
    rec = Record("pulses", np.asarray(xs), np.asarray(ps), cmd, np.ones(cmd.size, bool), kind="run")
    noise = fit.Noise(1e-6, 100.0)
    segs = fit.make_segments([rec], fit.find_rests(rec, 0, noise, 20))
    assert len(segs) == 5
    truth = {n: fit.get_value(pp, n) for n in NAMES}
    start = {n: 1.1 * v for n, v in truth.items()}
    return dict(recs=[rec], segs=segs, base=pp, noise=noise, dead_time=pp.dead_time, truth=truth, start=start)


@pytest.fixture(scope="module")
def problem():
    return make_problem()


def _boot(pr, **kw):
    return fit.bootstrap(pr["recs"], pr["segs"], pr["base"], NAMES, pr["noise"], pr["dead_time"], pr["start"], **kw)


class _Spy:
    """Records what each real Problem and fit_stage of this process was given, and runs them."""

    def __init__(self, monkeypatch):
        self.problems, self.fits = [], []
        real_problem, real_fit = fit.Problem, fit.fit_stage
        spy = self

        class Problem(real_problem):
            def __init__(self, recs, segments, base, names, noise, dead_time, *a, **k):
                spy.problems.append(dict(recs=recs, segments=list(segments), base=base, names=list(names),
                                         noise=noise, dead_time=dead_time, rest=(a, k)))
                super().__init__(recs, segments, base, names, noise, dead_time, *a, **k)

        def fit_stage(prob, start, **k):
            res = real_fit(prob, start, **k)
            spy.fits.append(dict(problem=prob, start=dict(start), kw=dict(k), evaluations=res.evaluations,
                                 values=dict(res.values)))
            return res

        monkeypatch.setattr(fit, "Problem", Problem)
        monkeypatch.setattr(fit, "fit_stage", fit_stage)


def test_each_refit_fits_a_resample_of_the_segments_from_the_start(problem, monkeypatch):
    """_boot_one: each refit is the real fit of as many segments as there are, drawn with
    replacement from them (every one can be drawn), of the same records, base, parameters, noise
    and dead time, from the given start (no start_cov), run to max_nfev evaluations; its values
    are that fit's."""
    spy = _Spy(monkeypatch)
    out = _boot(problem, reps=12, max_nfev=6, seed=4, workers=1)
    assert out.shape == (12, 3) and np.all(np.isfinite(out))
    assert len(spy.problems) == len(spy.fits) == 12
    drawn = set()
    for row, p, f in zip(out, spy.problems, spy.fits):
        assert p["recs"] is problem["recs"] and p["base"] is problem["base"] and p["noise"] is problem["noise"]
        assert p["names"] == NAMES and p["dead_time"] == problem["dead_time"] and p["rest"] == ((), {})
        assert len(p["segments"]) == 5 and all(any(s is t for t in problem["segs"]) for s in p["segments"])
        drawn |= {problem["segs"].index(s) for s in p["segments"]}
        assert f["start"] == problem["start"] and f["kw"] == {"max_nfev": 6}
        assert f["problem"].n_segments == 5 and f["problem"].names == NAMES
        assert list(row) == [f["values"][n] for n in NAMES]
    assert drawn == set(range(5))                # the first segment is drawn too
    # not all the same resample
    assert len({tuple(problem["segs"].index(s) for s in p["segments"]) for p in spy.problems}) > 1


def test_a_refit_is_reproduced_by_its_seed_and_moves_from_the_start(problem):
    """The same seed gives the same refits, bit for bit (a calibration's intervals can be
    reproduced); another seed other ones. max_nfev bounds how far a refit gets from its start."""
    a = _boot(problem, reps=4, max_nfev=6, seed=4, workers=1)
    b = _boot(problem, reps=4, max_nfev=6, seed=4, workers=1)
    np.testing.assert_array_equal(a, b)
    c = _boot(problem, reps=4, max_nfev=6, seed=5, workers=1)
    assert not np.array_equal(a, c)
    # the load, which every segment's motion sees, is refitted: one evaluation leaves the start
    # (10 % off), 30 reach this noise-free clutch's Kl (a resample without a supply pulse from
    # rest leaves the supply's capacity and latency where they started)
    kl = NAMES.index("model.Kl")
    far = _boot(problem, reps=2, max_nfev=1, seed=4, workers=1)
    near = _boot(problem, reps=2, max_nfev=30, seed=4, workers=1)
    np.testing.assert_allclose(far, [[problem["start"][n] for n in NAMES]] * 2, rtol=1e-12)
    assert np.all(np.abs(near[:, kl] / problem["truth"]["model.Kl"] - 1) < 1e-3)
    assert np.all(np.abs(a[:, kl] / problem["truth"]["model.Kl"] - 1) < 0.05)


def test_rep_i_of_seed_s_is_the_refit_of_seed_1000_s_plus_i(problem):
    """bootstrap's job i of seed s is _boot_one((1000 s + i, max_nfev)): the refits of one seed are
    distinct and those of two seeds (for fewer than 1000 reps) never the same draw."""
    out = _boot(problem, reps=3, max_nfev=6, seed=7, workers=1)
    fit._BOOT.update(recs=problem["recs"], segments=list(problem["segs"]), base=problem["base"], names=NAMES,
                     noise=problem["noise"], dead_time=problem["dead_time"], start=dict(problem["start"]),
                     spread=None)
    try:
        by_hand = [fit._boot_one((7000 + i, 6)) for i in range(3)]
    finally:
        fit._BOOT.clear()
    np.testing.assert_array_equal(out, [[v[n] for n in NAMES] for v in by_hand])


def test_bootstraps_defaults_ten_refits_of_six_evaluations_seed_1_on_two_forked_workers(problem, monkeypatch,
                                                                                         pools):
    """The defaults: 10 refits, 6 evaluations each, seed 1, on a pool of 2 forked workers (fork:
    the workers inherit the problem; a spawned one would not), giving what the same refits give in
    this process."""
    spy = _Spy(monkeypatch)
    default = _boot(problem)
    assert pools == [(mpc.ForkContext, 2)]
    assert spy.fits == []            # the refits ran in the workers, not here
    here = _boot(problem, reps=10, max_nfev=6, seed=1, workers=1)
    assert pools == [(mpc.ForkContext, 2)] and len(spy.fits) == 10   # workers=1: here, no pool
    assert all(f["kw"] == {"max_nfev": 6} for f in spy.fits)
    np.testing.assert_array_equal(default, here)
    assert default.shape == (10, 3)
    # more workers: a pool of that many, the same numbers
    three = _boot(problem, reps=10, max_nfev=6, seed=1, workers=3)
    assert pools[-1] == (mpc.ForkContext, 3) and len(spy.fits) == 10
    np.testing.assert_array_equal(three, here)


def test_the_refits_starts_are_clipped_to_the_search_range(problem, monkeypatch):
    """With start_cov, each refit starts at a draw of N(solution, start_cov) clipped to the
    parameter's search range: a spread wider than the range puts starts on both bounds, never
    beyond."""
    spy = _Spy(monkeypatch)
    cov = np.diag([1.0, 0.0, 0.0])        # umax_supply: sd 1 kg/s against its range [1e-4, 0.2]
    _boot(problem, reps=12, max_nfev=1, seed=3, workers=1, start_cov=cov)
    u = np.array([f["start"]["umax_supply"] for f in spy.fits])
    lo, hi = fit.PARAMS["umax_supply"].lo, fit.PARAMS["umax_supply"].hi
    assert np.all((u >= lo) & (u <= hi))
    assert np.any(u == lo) and np.any(u == hi)
    assert all(f["start"]["model.Kl"] == problem["start"]["model.Kl"] for f in spy.fits)   # variance 0: unmoved


def test_the_pool_forks_whatever_the_default_start_method(problem, pools):
    """The workers are forked even where the process's default start method is another (Python
    3.14 makes it forkserver on Linux): a spawned or forkserver worker would not inherit the
    problem the refits read."""
    import multiprocessing as mp
    before = mp.get_start_method(allow_none=True)
    mp.set_start_method("spawn", force=True)
    try:
        out = _boot(problem, reps=2, max_nfev=1, seed=1, workers=2)
    finally:
        mp.set_start_method(before, force=True)
    assert pools == [(mpc.ForkContext, 2)]
    np.testing.assert_allclose(out, [[problem["start"][n] for n in NAMES]] * 2, rtol=1e-12)


def test_the_spread_is_a_root_of_the_finite_psd_part_of_the_covariance():
    """_spread: a square root S (S S' = C) of the covariance with its unbounded entries (1e100 and
    above: a direction no sample sees, which _sandwich gives 1e200) set to 0 and its negative
    eigenvalues (rounding of a near-singular covariance) clipped to 0; None for None."""
    assert fit._spread(None) is None
    # small variances: a clip at anything but 0 would show
    c = np.diag([4e-8, 1e-10])
    s = fit._spread(c)
    np.testing.assert_allclose(s @ s.T, c, rtol=1e-9, atol=1e-24)
    # an indefinite one: eigenvalues 3e-6 and -1e-6; only the positive part stays, no nan
    c = np.array([[1e-6, 2e-6], [2e-6, 1e-6]])
    s = fit._spread(c)
    assert np.all(np.isfinite(s))
    np.testing.assert_allclose(s @ s.T, 1.5e-6 * np.ones((2, 2)), rtol=1e-9, atol=1e-20)
    # unbounded from 1e100 on, inclusive; just below stays
    s = fit._spread(np.diag([1e100, 4.0, 1e200]))
    np.testing.assert_allclose(s @ s.T, np.diag([0.0, 4.0, 0.0]), rtol=1e-12, atol=1e-12)
    s = fit._spread(np.diag([0.99e100, 4.0]))
    assert (s @ s.T)[0, 0] == pytest.approx(0.99e100, rel=1e-12)
    # an asymmetric rounding of a covariance is taken as its symmetric part
    c = np.array([[2.0, 1.0 + 1e-9], [1.0 - 1e-9, 2.0]])
    s = fit._spread(c)
    np.testing.assert_allclose(s @ s.T, [[2.0, 1.0], [1.0, 2.0]], rtol=1e-12)
