"""clutchctl.batch: sweeps and Monte Carlo runs give the same numbers as single runs, in order,
reproducibly, on any executor. Short references keep it fast."""
from __future__ import annotations

import math
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

import clutchctl
from clutchctl import batch, metrics, sequences
import metrics_oracle  # tests/python/metrics_oracle.py: the numpy oracle of the table metrics

# 0.6 s: rest, a 5 mm step, back to 2 mm. Both laws act; every step settles.
STEPS = [(0.1, 0.0), (0.4, 5e-3), (0.6, 2e-3)]
SHORT = dict(reference=STEPS)


def direct(**case):
    """The metrics of one case computed here, without the batch machinery."""
    c = dict(case)
    ref = sequences.from_steps(c.pop("reference"))
    run = clutchctl.simulate(ref, c.pop("controller", "III"), c.pop("valveset", 1),
                             realistic=c.pop("realistic", False), **c)
    steps, totals = metrics.step_metrics(run), metrics.run_metrics(run)
    return steps, totals


def test_sweep_rows_are_the_full_grid_in_order_and_match_single_runs():
    grid = {"Kl": [3500.0, 4500.0], "controller": ["II", "III"]}
    table = batch.sweep(SHORT, grid, executor="serial", progress=False)
    assert [(r["Kl"], r["controller"]) for r in table] == [
        (3500.0, "II"), (3500.0, "III"), (4500.0, "II"), (4500.0, "III")]
    assert list(table["index"]) == [0, 1, 2, 3]
    for row in table:
        steps, totals = direct(reference=STEPS, Kl=float(row["Kl"]), controller=str(row["controller"]))
        assert row["t_02_max"] == max(s.t_02 for s in steps)
        assert row["t_04_max"] == max(s.t_04 for s in steps)
        assert row["end_error_mm_max"] == max(s.end_error_mm for s in steps)
        assert row["end_error_mm_mean"] == pytest.approx(np.mean([s.end_error_mm for s in steps]), rel=1e-12)
        assert row["unsettled"] == sum(math.isnan(s.t_02) for s in steps)
        for key in ("openings_supply", "openings_exhaust", "air_supplied_g", "air_exhausted_g"):
            assert row[key] == totals[key]
    # The parameter reaches the plant and the controller: a different load, a different run.
    assert table["air_supplied_g"][1] != table["air_supplied_g"][3]


def test_process_pool_gives_the_serial_table():
    grid = {"Kl": [3800.0, 4200.0], "eps": [5e-7, 2e-6]}
    serial = batch.sweep(SHORT, grid, executor="serial", progress=False)
    pooled = batch.sweep(SHORT, grid, max_workers=2, chunksize=1, progress=False)
    same = [n for n in serial.dtype.names if n != "wall_s"]
    np.testing.assert_array_equal(serial[same], pooled[same])
    assert np.all(pooled["wall_s"] > 0)


def test_any_executor_works_and_is_left_running():
    with ThreadPoolExecutor(max_workers=2) as ex:
        table = batch.sweep(SHORT, {"Kl": [4000.0, 4400.0]}, executor=ex, progress=False)
        assert ex.submit(lambda: 7).result() == 7  # not shut down by the batch
    assert len(table) == 2 and not np.isnan(table["end_error_mm_max"]).any()


def test_monte_carlo_is_reproducible_and_draws_from_the_distributions():
    dists = {"Kl": ("normal", 4000.0, 200.0), "supply_open_delay": ("uniform", 0.3e-3, 0.7e-3),
             "controller": ("choice", ["II", "III"])}
    base = dict(SHORT, realistic=True, x1_noise=5e-6)
    a = batch.monte_carlo(4, dists, base=base, seed=3, executor="serial", progress=False)
    b = batch.monte_carlo(4, dists, base=base, seed=3, max_workers=2, progress=False)
    c = batch.monte_carlo(4, dists, base=base, seed=4, executor="serial", progress=False)
    same = [n for n in a.dtype.names if n != "wall_s"]
    np.testing.assert_array_equal(a[same], b[same])
    assert not np.array_equal(a["Kl"], c["Kl"])
    assert np.all((a["supply_open_delay"] >= 0.3e-3) & (a["supply_open_delay"] < 0.7e-3))
    assert set(a["controller"]) <= {"II", "III"}
    # Each run gets its own noise seed unless one is given.
    assert len(set(a["seed"])) == 4
    fixed = batch.monte_carlo(2, {"Kl": ("normal", 4000.0, 1e-9)}, base=dict(base, seed=5),
                              executor="serial", progress=False)
    assert list(fixed["seed"]) == [5, 5]


def test_noise_seed_changes_the_run():
    # 0.1 mm of position noise is enough to change some valve decisions of this short run.
    base = dict(SHORT, x1_noise=1e-4, Kl=4000.0)
    table = batch.sweep(base, {"seed": [1, 1, 2]}, executor="serial", progress=False)
    cols = [m for m in batch.METRICS if m != "wall_s"]
    assert table[cols][0] == table[cols][1]
    assert table[cols][0] != table[cols][2]


def test_bad_cases_raise_with_the_case_or_are_recorded():
    with pytest.raises(ValueError, match=r"Kl.*-1"):
        batch.sweep(SHORT, {"Kl": [4000.0, -1.0]}, executor="serial", progress=False)
    with pytest.raises(ValueError, match="no_such_param"):
        batch.sweep(SHORT, {"no_such_param": [1.0]}, max_workers=1, progress=False)
    table = batch.sweep(SHORT, {"Kl": [4000.0, -1.0]}, executor="serial", progress=False,
                        on_error="record")
    assert table["error"][0] == "" and "Kl" in table["error"][1]
    assert not math.isnan(table["t_04_max"][0]) and math.isnan(table["t_04_max"][1])
    assert table["openings_supply"][1] == -1


@pytest.mark.parametrize("call, message", [
    (lambda: batch.sweep(SHORT, {"Kl": 4000.0}), "non-empty list"),
    (lambda: batch.sweep(SHORT, {"Kl": []}), "non-empty list"),
    (lambda: batch.monte_carlo(0, {"Kl": ("normal", 1, 1)}), "positive integer"),
    (lambda: batch.monte_carlo(2, {"Kl": ("gamma", 1, 1)}), "unknown kind"),
    (lambda: batch.monte_carlo(2, {"Kl": ("normal", 1)}), "takes 2"),
    (lambda: batch.monte_carlo(2, {"Kl": lambda rng, n: [1.0]}), r"shape \(1,\)"),
    (lambda: batch.run_batch([SHORT], max_workers=0), "max_workers"),
    (lambda: batch.run_batch([SHORT], on_error="ignore"), "on_error"),
    (lambda: batch.run_batch([dict(SHORT, wall_s=1.0)], executor="serial"), "clash"),
])
def test_bad_arguments_are_refused(call, message):
    with pytest.raises(ValueError, match=message):
        call()


def test_dask_client_executor():
    import distributed  # a test dependency: a missing one fails here, it is not skipped

    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        table = batch.sweep(SHORT, {"Kl": [3800.0, 4200.0]}, executor=client.get_executor(),
                            progress=False)
    serial = batch.sweep(SHORT, {"Kl": [3800.0, 4200.0]}, executor="serial", progress=False)
    same = [n for n in serial.dtype.names if n != "wall_s"]
    np.testing.assert_array_equal(serial[same], table[same])


def test_dask_takes_a_chunk_as_one_value_with_its_own_key():
    """The chunk wrapper keeps dask from hashing every case into the task key (its client CPU per
    run was ~7 % of a run), and two chunks of equal cases still get different keys."""
    import dask.base

    cases = [{"Kl": 4000.0 + i, "noise": {"seed": i}} for i in range(32)]
    a, b = batch._Chunk(cases, "x-0"), batch._Chunk(list(cases), "x-32")
    assert dask.base.tokenize(a) != dask.base.tokenize(b)
    assert dask.base.tokenize(a) == dask.base.tokenize(batch._Chunk([], "x-0"))  # the token alone
    assert batch._run_chunk(a, True, lambda c: {"k": c["Kl"]}) == [{"k": c["Kl"]} for c in cases]


def test_default_chunks_are_larger_on_dask():
    """About 4 tasks per worker; at most 32 cases per task on a pool, 256 on dask (its cost per
    task is ~10x a pool's)."""
    import distributed

    assert batch._default_chunksize(1000, 2, None) == 32
    assert batch._default_chunksize(1000, 2, "dask") == 125
    assert batch._default_chunksize(10**4, 2, "dask") == 256
    assert batch._default_chunksize(5, 2, "dask") == 1
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster, distributed.Client(cluster) as client:
        assert batch._default_chunksize(1000, 2, client.get_executor()) == 125
    with ThreadPoolExecutor(1) as pool:
        assert batch._default_chunksize(1000, 2, pool) == 32


def metrics_the_slow_way(run):
    """The table's columns from metrics.step_metrics / run_metrics, step by step."""
    steps = metrics.step_metrics(run)
    totals = metrics.run_metrics(run, steps=steps)
    t02 = [s.t_02 for s in steps]
    reached = [v for v in t02 if not math.isnan(v)]
    errs = [s.end_error_mm for s in steps]

    def nanmax(v):
        return math.nan if any(math.isnan(x) for x in v) else float(max(v))

    def nan_if_none(v):
        return math.nan if v is None else float(v)

    return {
        "t_02_max": nanmax(t02), "t_04_max": nanmax([s.t_04 for s in steps]),
        "t_02_mean": float(np.mean(reached)) if reached else math.nan, "unsettled": len(t02) - len(reached),
        "end_error_mm_max": float(max(errs)), "end_error_mm_mean": float(np.mean(errs)),
        "engage_steps": totals["engage_steps"], "engage_met": totals["engage_steps_met"],
        "engage_t_02_max": nan_if_none(totals["engage_worst_t_02"]),
        "engage_end_error_mm_max": nan_if_none(totals["engage_worst_end_error_mm"]),
        **{k: totals[k] for k in ("max_overshoot_mm", "openings_supply", "openings_exhaust", "air_supplied_g",
                                  "air_exhausted_g")},
    }


@pytest.mark.parametrize("reference, kw", [
    (sequences.benchmark(1), dict(plant="realistic", x1_noise=5e-6, p_noise=1e3, seed=4)),
    (sequences.benchmark(1), dict(controller="II", Kl=4600.0)),
    # smooth ramps (ramp_s > 0), a 20 ms dwell (shorter than the 50 ms end window)
    (sequences.smooth(sequences.from_steps([(0.05, 0.0), (0.4, 5e-3), (0.42, 5.5e-3), (0.8, 2e-3)]), 0.015),
     dict(plant="realistic")),
    # a step too short to be reached, and no engage-area step
    (sequences.from_steps([(0.05, 0.0), (0.08, 20e-3), (0.3, 1e-3)]), {}),
])
def test_table_metrics_are_the_step_metrics_bit_for_bit(reference, kw):
    kw = dict(kw)
    run = clutchctl.simulate(reference, kw.pop("controller", "III"), 1, **kw)
    slow = metrics_the_slow_way(run)
    for fast in (batch.run_metrics(run), metrics_oracle.table_metrics(run)):  # C++, numpy
        assert fast.keys() == slow.keys()
        for key, want in slow.items():
            got = fast[key]
            assert got == want or (math.isnan(want) and math.isnan(got)), (key, got, want)
            assert type(got) is type(want) or isinstance(want, float), key


def _same_metrics(got, want, what):
    assert list(got) == list(want), what
    for key, v in want.items():
        assert got[key] == v or (math.isnan(v) and math.isnan(got[key])), (what, key, got[key], v)
        assert type(got[key]) is type(v), (what, key)


def _random_references(rng, count):
    """Step sequences of random dwells (5-400 ms: some shorter than the 50 ms end window, some
    too short to settle) over 0-20 mm, every other one with smooth ramps."""
    out = []
    for i in range(count):
        t, steps = 0.0, []
        for _ in range(int(rng.integers(1, 9))):
            t += float(rng.uniform(0.005, 0.4))
            steps.append((t, float(rng.choice([0.0, rng.uniform(0.0, 20e-3), 5e-3]))))
        ref = sequences.from_steps(steps)
        shortest = min(np.diff([0.0] + [t for t, _ in steps]))
        out.append(sequences.smooth(ref, float(rng.uniform(0.003, 0.9 * shortest))) if i % 2 else ref)
    return out


def test_cpp_table_metrics_are_the_python_reference_on_many_runs():
    """The metrics come from C++ (batch.run_metrics, run_case); the numpy oracle
    (metrics_oracle.py) is the reference, itself checked against metrics.step_metrics above. Bit for bit on the Monte
    Carlo's own runs and on random references under every controller and plant."""
    from clutchctl import _core, montecarlo

    runs = []
    for case in montecarlo.cases(40, seed=5):
        c = dict(case)
        ref = batch._reference(c.pop("reference"), c.pop("repeats"))
        runs.append((case, ref, *batch._params(c)))
    rng = np.random.default_rng(3)
    kinds = [("I", "paper"), ("II", "realistic"), ("III", "truck"), ("IV", "realistic"), ("PID", "paper"),
             ("SMC", "realistic")]
    for i, ref in enumerate(_random_references(rng, 60)):
        controller, plant = kinds[i % len(kinds)]
        case = dict(reference=ref, controller=controller, plant=plant, x1_noise=float(rng.uniform(0, 1e-5)),
                    seed=i + 1)
        c = dict(case)
        c.pop("reference")
        runs.append((case, ref, *batch._params(c)))
    for case, ref, cp, pp in runs:
        run = clutchctl.simulate(ref, cp, plant=pp, signals=batch.METRIC_SIGNALS)
        want = metrics_oracle.table_metrics(run)
        _same_metrics(batch.run_metrics(run), want, "table_metrics")
        if isinstance(case["reference"], str):
            whole = batch.run_case(case)
        else:  # an array reference: the C++ run directly (a case takes steps)
            whole = _core.run_table_metrics(cp, pp, ref, False, batch._BANDS)
        whole.pop("wall_s", None)
        _same_metrics(whole, want, "run_case")
    # Both the constants and numpy's summation order matter: a sum whose order shows.
    a = np.array([1e16, 1.0, -1e16, 1.0] * 40 + [3.0] * 7)
    for n in (1, 7, 8, 50, 129, 167):
        assert _core.table_metrics(np.zeros(n), a[:n], np.zeros(n, np.int8), np.zeros(n, np.int8), np.zeros(n),
                                   np.zeros(n), batch._BANDS)["end_error_mm_mean"] == np.mean(np.abs(a[:n][-50:])) * 1e3


def test_parameter_plan_makes_the_general_paths_objects():
    """_params works out once per set of keys where each one goes; its objects equal the
    general path's, and every case it does not cover, or that is invalid, takes the general path
    (same objects, same messages)."""
    from clutchctl import montecarlo

    cases = [dict(c) for c in montecarlo.cases(5, seed=2)]
    for c in cases:
        del c["reference"], c["repeats"]
    cases += [dict(valveset=2, controller="II", k=300.0, Kl=4500, shared_interval=True),
              dict(controller="IV", plant="truck", seed=3), dict(controller="PID", kp=3e7),
              dict(plant="realistic", **{"plant.Kl": 4100.0}, substeps=2),
              dict(realistic=True, flow="ideal"), dict(controller="PID", type="PID")]
    for c in cases:
        fast, general = batch._params(c), batch._params_general(dict(c))
        assert [repr(p) for p in fast] == [repr(p) for p in general], c
    for bad in (dict(Kl=-1.0), dict(seed=-1), dict(seed=1.5), dict(shared_interval=1), dict(valveset=None),
                dict(valveset=3), dict(no_such=1.0), dict(Kl=4000.0, **{"plant.Kl": 4100.0}),
                dict(plant="realistic", realistic=False), dict(x1_noise="5e-6"),
                dict(controller="PID", type="III")):  # neither law: refused (issue 22)
        with pytest.raises((ValueError, TypeError)) as fast:
            batch._params(bad)
        with pytest.raises((ValueError, TypeError)) as general:
            batch._params_general(dict(bad))
        assert (fast.type, str(fast.value)) == (general.type, str(general.value)), bad


def test_executor_names_and_the_plant_key():
    grid = {"Kl": [3900.0, 4300.0]}
    serial = batch.sweep(dict(SHORT, plant="realistic"), grid, executor="serial", progress=False)
    pooled = batch.sweep(dict(SHORT, plant="realistic"), grid, executor="process", max_workers=2, progress=False)
    same = [n for n in serial.dtype.names if n != "wall_s"]
    np.testing.assert_array_equal(serial[same], pooled[same])
    # plant="realistic" is the realistic plant (orifice flow): another run than the paper's.
    paper = batch.sweep(SHORT, grid, executor="serial", progress=False)
    assert not np.array_equal(paper["air_supplied_g"], serial["air_supplied_g"])
    with pytest.raises(ValueError, match="executor"):
        batch.run_batch([SHORT], executor="threads")


def test_the_cpp_metrics_take_the_python_definitions_at_any_period():
    """The bands the C++ table metrics use are clutchctl.metrics' constants, and the period the
    one asked for (the module's own copy is built at import, so a mutant of the builder is
    seen only by calling it)."""
    b = batch._bands(2e-3)
    assert (b.fine, b.coarse, b.end_window, b.reach_time) == (
        metrics.BAND_FINE, metrics.BAND_COARSE, metrics.END_WINDOW, metrics.REQ_REACH_TIME)
    assert (b.steady_error, b.engage_lo, b.engage_hi, b.period) == (
        metrics.REQ_STEADY_ERROR, *metrics.ENGAGE_AREA, 2e-3)


# --- survivors of the mutation campaign (docs/TESTING.md, "Mutation testing") -----------------

def test_the_plan_finds_each_key_on_its_part():
    """_part_of names the part a flat key lives on (None: the params object itself); a method
    or a private name is no key (mutation survivors made every key the object's own, or read
    the key from None: the fast path was then never taken, and no test looked)."""
    from clutchctl.params import CONTROLLER_PARTS
    cp = clutchctl._core.valveset_controller(1, batch.controller_type("III"))
    assert batch._part_of(cp, "k", CONTROLLER_PARTS) == "gains"
    assert batch._part_of(cp, "Kl", CONTROLLER_PARTS) == "model"
    assert batch._part_of(cp, "eps", CONTROLLER_PARTS) is None
    for not_a_key in ("validate", "_pybind11_conduit_v1_", "no_such"):
        with pytest.raises(TypeError):
            batch._part_of(cp, not_a_key, CONTROLLER_PARTS)
    assert callable(batch._plan(1, "III", None, None, ("k", "Kl", "eps")))


def test_full_state_reaches_the_controller():
    """A case's full_state gives the controller the true velocity: controller I (the one that
    reads it) runs differently, as simulate(full_state=True) does (a mutation survivor dropped
    the key; the tests only ran controllers that do not read it)."""
    case = dict(reference=[(0.3, 0.0), (0.8, 5e-3), (1.3, 3e-3)], controller="I")
    est, true = batch.run_case(case), batch.run_case(dict(case, full_state=True))
    run = clutchctl.simulate(sequences.from_steps(case["reference"]), controller="I", full_state=True)
    assert true["openings_supply"] == metrics.run_metrics(run)["openings_supply"]
    assert (est["openings_supply"], est["end_error_mm_max"]) != (true["openings_supply"], true["end_error_mm_max"])


def test_distribution_errors_name_the_mistake():
    """draw_cases' distributions: every kind drawn, each mistake its own message (mutation
    survivors dropped "integers", the check of an empty or kind-less spec, the empty choice's
    message)."""
    cases = batch.draw_cases(20, {"n": ("integers", 1, 4), "c": ("choice", ["a"])}, seed=1)
    assert {c["n"] for c in cases} <= {1, 2, 3} and {c["c"] for c in cases} == {"a"}
    for spec in ((), (3, 1.0), "uniform"):
        with pytest.raises(ValueError, match=r"^distribution for 'x' must be \(kind, \.\.\.\) or a callable"):
            batch.draw_cases(2, {"x": spec})
    with pytest.raises(ValueError, match=r"^distribution for 'x': choice needs at least one value$"):
        batch.draw_cases(2, {"x": ("choice", [])})
    with pytest.raises(ValueError, match=r"unknown kind 'gamma' \(one of choice, integers, lognormal, normal, uniform\)"):
        batch.draw_cases(2, {"x": ("gamma", 1.0, 2.0)})
