"""The lean paths: stepping with plain floats (step_w / measure_xp), arrays that own the C++
log, signal subsets and decimation, chunked runs and streaming to files."""
import subprocess
import sys

import numpy as np
import pytest

import clutchctl as cc
from clutchctl import _core

NOISY = dict(x1_noise=4e-6, p_noise=300.0, p_quant=50.0, seed=9)


@pytest.mark.parametrize("vs,plant,controller", [(1, "paper", "III"), (2, "realistic", "III"),
                                                 (1, "truck", "IV")])
def test_lean_stepping_is_bit_identical_to_simulate(vs, plant, controller, bench2):
    over = NOISY if plant != "truck" else {}
    ref = bench2[:4000]
    run = cc.simulate(ref, controller, vs, plant=plant, **over)
    ctrl = cc.Controller(valveset=vs, controller=controller)
    pl = cc.Plant(valveset=vs, plant=plant, **over)
    rows = []
    for r in ref.tolist():  # the README's loop
        x1, p = pl.measure_xp()
        w = ctrl.step_w(x1, p, r)
        pl.step_w(w)
        rows.append((x1, p, w, pl.state[0]))
    got = np.array(rows)
    np.testing.assert_array_equal(got[:, 0], run.x1_meas)
    np.testing.assert_array_equal(got[:, 1], run.p_meas)
    np.testing.assert_array_equal(got[:, 2], run.w.astype(float))
    np.testing.assert_array_equal(got[:-1, 3], run.x1[1:])
    assert np.count_nonzero(run.w) > 50
    pl = cc.Plant(valveset=vs, plant=plant, **over)
    step = cc.stepper(cc.Controller(valveset=vs, controller=controller), pl)
    ws, x1s = [], []
    for r in ref.tolist():
        x1s.append(pl.state[0])
        ws.append(step(r))
    np.testing.assert_array_equal(ws, run.w)
    np.testing.assert_array_equal(x1s, run.x1)


def test_step_w_and_step_agree_and_bad_w_is_refused():
    a, b = cc.Controller(valveset=1), cc.Controller(valveset=1)
    for x1, p, r in [(0.0, 1e5, 0.01), (0.002, 3e5, 0.01), (0.012, 6e5, 0.01), (float("nan"), 1e5, 0.01)]:
        assert a.step_w(x1, p, r) == b.step(x1, p, r).cmd.w
    pl = cc.Plant(valveset=1)
    assert pl.measure_xp() == (pl.measure().x1, pl.measure().p)
    for bad in (2, -2):
        with pytest.raises(ValueError, match="valve input"):
            pl.step_w(bad)
    assert pl.time == 0.0  # a refused w does not advance the plant


def test_fast_entry_points_check_their_arguments():
    # step_w, measure_xp, Plant.step_w and loop_period are raw CPython calls (bindings/fast_calls.hpp):
    # a wrong self, a wrong type or count of arguments is a TypeError, never a crash, and the
    # values are taken as pybind11 took them (ints, numpy scalars, keywords).
    c, pl = _core.Controller(cc.controller_params(1)), _core.Plant(cc.plant_params(1))
    ref = cc.Controller(valveset=1)
    args = (0.002, 3e5, 0.01)
    w = ref.step(*args).cmd.w
    assert c.step_w(*args) == w
    assert c.step_w(np.float64(0.002), np.float32(3e5), 0.01) == ref.step(0.002, float(np.float32(3e5)), 0.01).cmd.w
    assert c.step_w(0, 300000, 0.01) == ref.step(0.0, 3e5, 0.01).cmd.w
    assert c.step_w(x1_ref=0.01, p=3e5, x1=0.002) == ref.step(*args).cmd.w
    for bad in [("x", 3e5, 0.01), (0.002, None, 0.01), (0.002, 3e5), (0.002, 3e5, 0.01, 1.0)]:
        with pytest.raises(TypeError):
            c.step_w(*bad)
    with pytest.raises(TypeError, match="keyword"):
        c.step_w(0.002, 3e5, x1=0.01)
    with pytest.raises(TypeError, match="keyword"):
        c.step_w(0.002, 3e5, ref=0.01)
    for not_a_controller in (pl, None, 1.0, ref):
        with pytest.raises(TypeError):
            _core.Controller.step_w(not_a_controller, *args)
    for not_a_plant in (c, None, 1.0, cc.Plant(valveset=1)):
        with pytest.raises(TypeError):
            _core.Plant.step_w(not_a_plant, 0)
        with pytest.raises(TypeError):
            _core.Plant.measure_xp(not_a_plant)
    with pytest.raises(TypeError):
        pl.measure_xp(1)
    for bad_w in (1.0, "1", None, np.float64(1.0), 2**40):
        with pytest.raises(TypeError):
            pl.step_w(bad_w)
    pl.step_w(np.int8(1))
    pl.step_w(w=True)
    assert pl.time == pytest.approx(2e-3)
    with pytest.raises(TypeError):
        _core.loop_period(pl, c, 0.01)
    with pytest.raises(TypeError):
        _core.loop_period(c, pl, "0.01")
    assert _core.loop_period(controller=c, plant=pl, x1_ref=0.01) in (-1, 0, 1)

    bare = _core.Controller.__new__(_core.Controller)  # __init__ not run: no C++ object behind it
    with pytest.raises(TypeError, match="initialised"):
        bare.step_w(*args)
    with pytest.raises(TypeError, match="initialised"):
        _core.loop_period(bare, pl, 0.01)
    with pytest.raises(TypeError, match="initialised"):
        _core.Plant.__new__(_core.Plant).measure_xp()

    class Sub(_core.Controller):
        pass

    assert Sub(cc.controller_params(1)).step_w(*args) == w


def test_step_w_refuses_non_finite_input_as_step_does():
    a, b = cc.Controller(valveset=1), cc.Controller(valveset=1)
    nan, inf = float("nan"), float("inf")
    stream = [(0.0, 1.1e5, 0.016), (nan, 1e5, 0.01), (0.003, inf, 0.01), (0.003, 2e5, nan),
              (-inf, 2e5, 0.01), (0.003, 2e5, -1e-3), (0.003, 2e5, 0.01), (nan, nan, nan),
              (nan, 1e5, 0.01), (nan, 1e5, 0.01), (0.004, 2.5e5, 0.012)]
    for x1, p, r in stream:
        assert a.step_w(x1, p, r) == b.step(x1, p, r).cmd.w
    # and the state the refusals left (filter, valve timing) is the same afterwards
    for k in range(200):
        x1, p = 0.004 + 1e-5 * k, 2.5e5 + 300 * k
        assert a.step_w(x1, p, 0.012) == b.step(x1, p, 0.012).cmd.w


def test_arrays_own_the_cpp_buffers(bench1):
    log = _core.run_closed_loop(cc.controller_params(1), cc.plant_params(1), bench1)
    for name, a in log.items():
        assert not a.flags.owndata and a.base is not None, name  # no numpy copy: a capsule owns it
        assert a.flags.writeable and a.shape == (len(bench1),), name
    x1 = log["x1"]
    del log
    assert np.isfinite(x1).all() and x1.max() > 0.01  # the buffer lives as long as the array


@pytest.mark.parametrize("every", [1, 7, 1000])
def test_subset_and_decimation_keep_the_full_runs_samples(every, bench2):
    full = cc.simulate(bench2, "III", 2, plant="realistic", **NOISY)
    part = cc.simulate(bench2, "III", 2, plant="realistic", signals=("t", "x1", "w", "p_meas"), every=every, **NOISY)
    assert list(part.keys()) == ["t", "x1", "p_meas", "w"]
    assert len(part) == -(-len(bench2) // every)
    for name in part.keys():
        np.testing.assert_array_equal(part[name], full[name][::every], err_msg=name)
    assert part.x1 is part["x1"]


def test_log_options_are_checked(bench1):
    with pytest.raises(ValueError, match="unknown signal 'x9'"):
        cc.simulate(bench1, signals=("x1", "x9"))
    with pytest.raises(ValueError, match="unknown signal 'ps'"):
        cc.simulate(bench1, signals=("ps",))  # the paper plant has no supply tank
    with pytest.raises(TypeError, match="not a string"):
        cc.simulate(bench1, signals="x1")
    with pytest.raises(ValueError, match="every"):
        cc.simulate(bench1, every=0)
    with pytest.raises(ValueError, match="at least one"):
        cc.simulate(bench1, signals=())
    assert len(cc.simulate(bench1, signals=("x1",))) == len(bench1)  # a subset without t


@pytest.mark.parametrize("plant,every", [("paper", 1), ("truck", 3)])
def test_chunked_closed_loop_is_bit_identical_to_one_run(plant, every, bench2):
    cp, pp = cc.controller_params(1, "IV"), cc.plant_params(1, plant=plant)
    one = _core.run_closed_loop(cp, pp, bench2, False, None, every)
    loop = _core.ClosedLoop(cp, pp, every=every)
    cuts = [0, 1, 2, 1000, 1001, 4321, len(bench2)]  # uneven, including chunks of one period
    parts = [loop.run(bench2[a:b]) for a, b in zip(cuts, cuts[1:])]
    assert loop.ticks == len(bench2)
    assert parts[0].keys() == one.keys() and ("ps" in one) == (plant == "truck")
    for name in one:
        np.testing.assert_array_equal(np.concatenate([p[name] for p in parts]), one[name], err_msg=name)


def test_simulate_to_file_equals_simulate(tmp_path, bench2):
    run = cc.simulate(bench2, "III", 1, plant="realistic", **NOISY)
    out = cc.simulate_to_file(bench2, tmp_path / "run", "III", 1, chunk_s=0.777, plant="realistic", **NOISY)
    back = cc.open_run(out)
    assert sorted(back.keys()) == sorted(run.keys())
    for name in run.keys():
        assert back[name].dtype == run[name].dtype, name
        np.testing.assert_array_equal(back[name], run[name], err_msg=name)
    sub = cc.open_run(cc.simulate_to_file(bench2, tmp_path / "sub", chunk_s=2, signals=("t", "x1"), every=10))
    np.testing.assert_array_equal(sub.x1, cc.simulate(bench2).x1[::10])
    assert sorted(sub.keys()) == ["t", "x1"]


def _peak_rss_mb(code: str) -> float:
    out = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True)
    return float(out.stdout.split()[-1])


def test_streaming_runs_in_constant_memory(tmp_path):
    # maxrss counts the C++ buffers too; 120 s streamed in 10 s chunks stays near the baseline,
    # far below the ~19 MB its full log would take.
    code = f"""
import resource, numpy as np, clutchctl as cc
ref = np.full(120_000, 0.01)
base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
cc.simulate_to_file(ref, {str(tmp_path / 'long')!r}, chunk_s=10)
print((resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - base) / 1024)
"""
    assert _peak_rss_mb(code) < 8.0


def test_readme_stepping_example_runs_the_lean_path():
    from pathlib import Path
    import re
    readme = (Path(__file__).resolve().parents[2] / "README.md").read_text(encoding="utf-8")
    block = next(b for b in re.findall(r"```python\n(.*?)```", readme, re.S) if "step_w" in b)
    scope = {"cc": cc}
    exec(block, scope)
    plant, ref = scope["plant"], cc.sequences.benchmark()
    assert plant.time == pytest.approx(len(ref) * 1e-3)
    # the same loop as simulate: the state after its last period is where simulate's run ends up
    run = cc.simulate(np.append(ref, ref[-1]), "III", 1)
    assert plant.state[0] == run.x1[-1]
