"""Stage C's restarts (clutchctl.calibration.fit.restart_stage; docs/CALIBRATION.md, "Interval
coverage"): the cheapest of the solution and refits from starts drawn around it. On the small real
problem of test_calibration_bootstrap_mutants (the truck preset driven open loop by hand-made
pulses, five segments, three parameters), with a "solution" left where one evaluation from a
start far off stopped: a basin that is not the lowest. Its covariance is set to sd = 10 % of each
value (the Jacobian's there is meaningless), so that starts 3 sd away span +-30 %."""
import numpy as np
import pytest

from clutchctl.calibration import fit

from test_calibration_bootstrap_mutants import NAMES, make_problem


@pytest.fixture(scope="module")
def stuck():
    pr = make_problem()
    prob = fit.Problem(pr["recs"], pr["segs"], pr["base"], NAMES, pr["noise"], pr["dead_time"])
    far = {n: 1.3 * v for n, v in pr["truth"].items()}
    one = fit.fit_stage(prob, far, max_nfev=1)    # one evaluation: stopped 30 % off
    cov = np.diag([(0.1 * one.values[n]) ** 2 for n in NAMES])
    best = fit.StageResult(NAMES, dict(one.values), cov, one.dof, one.cost, one.evaluations)
    return pr, prob, best


def test_no_restart_is_the_solution_itself(stuck):
    _, prob, best = stuck
    assert fit.restart_stage(prob, best, 0, 10.0, 25) is best


def test_a_restart_that_finds_a_cheaper_basin_wins_and_lands_near_the_truth(stuck):
    pr, prob, best = stuck
    out = fit.restart_stage(prob, best, 3, 3.0, 25, workers=1)
    assert out is not best and out.cost < 0.01 * best.cost
    for n in NAMES:   # noise-free data: the cheaper basin is the clutch's
        assert out.values[n] == pytest.approx(pr["truth"][n], rel=1e-2), n
        assert abs(best.values[n] - pr["truth"][n]) > 0.05 * abs(pr["truth"][n]), n


def test_restarts_are_reproducible_and_do_not_depend_on_the_workers(stuck):
    _, prob, best = stuck
    a = fit.restart_stage(prob, best, 3, 3.0, 8, seed=3, workers=1)
    b = fit.restart_stage(prob, best, 3, 3.0, 8, seed=3, workers=2)   # forked
    assert a is not best and a.values == b.values and a.cost == b.cost
    c = fit.restart_stage(prob, best, 3, 3.0, 8, seed=4, workers=1)
    assert c.values != a.values                   # other starts


def test_the_starts_are_drawn_around_the_solution_and_clipped_to_the_range(stuck, monkeypatch):
    """Each start is solution + sigmas x the Jacobian's sd x a standard normal draw (a direction
    without finite variance does not move), clipped to the search range; the cheapest of the
    solution and the refits is returned, the solution on a tie."""
    _, prob, best = stuck
    seen = []

    kw = []

    def fake_fit(problem, start, max_nfev, loss):
        seen.append(dict(start))
        kw.append((max_nfev, loss))
        return fit.StageResult(best.names, dict(start), best.cov, best.dof, best.cost + 1.0, 0)

    monkeypatch.setattr(fit, "fit_stage", fake_fit)
    cov = best.cov.copy()
    cov[1, :] = cov[:, 1] = 0.0
    cov[1, 1] = np.inf                                # latency: no information
    tight = fit.StageResult(best.names, dict(best.values), cov, best.dof, best.cost, 0)
    out = fit.restart_stage(prob, tight, 400, 3.0, 5, seed=7, workers=1)
    assert out is tight                               # every refit dearer: the solution stays
    assert len(seen) == 400 and set(kw) == {(5, "soft_l1")}
    sd = np.sqrt(np.diag(cov))
    for i, n in enumerate(best.names):
        v = np.array([s[n] for s in seen])
        lo, hi = fit.PARAMS[n].lo, fit.PARAMS[n].hi
        assert np.all((lo <= v) & (v <= hi)), n
        if not np.isfinite(sd[i]):
            assert np.all(v == best.values[n]), n
            continue
        inside = (v > lo) & (v < hi)
        z = (v[inside] - best.values[n]) / (3.0 * sd[i])
        assert abs(z.mean()) < 0.2 and 0.85 < z.std() < 1.15, (n, z.mean(), z.std())
    seen.clear()
    assert fit.restart_stage(prob, tight, 1, 3.0, 5, seed=7, workers=1) is tight and len(seen) == 1


def test_a_tie_keeps_the_solution_the_default_seed_is_0_and_a_wide_draw_is_clipped(stuck, monkeypatch):
    _, prob, best = stuck
    a = fit.restart_stage(prob, best, 2, 3.0, 8, workers=1)
    assert a.values == fit.restart_stage(prob, best, 2, 3.0, 8, seed=0, workers=1).values
    seen = []

    def same_cost(problem, start, max_nfev, loss):
        seen.append(dict(start))
        return fit.StageResult(best.names, dict(start), best.cov, best.dof, best.cost, 0)

    monkeypatch.setattr(fit, "fit_stage", same_cost)
    assert fit.restart_stage(prob, best, 3, 3.0, 5, workers=1) is best   # equal cost: the solution
    # an sd far beyond the search range: starts clipped to both of its ends
    wide = fit.StageResult(best.names, dict(best.values), np.diag([1.0, 1.0, 1e12]), best.dof, best.cost, 0)
    fit.restart_stage(prob, wide, 60, 1.0, 5, workers=1)
    for n in best.names:
        v = {s[n] for s in seen[3:]}
        assert min(v) == fit.PARAMS[n].lo and max(v) == fit.PARAMS[n].hi, n
