"""Fixtures shared by the Python tests.

* ``bench1`` / ``bench2``: the benchmark reference (the reconstruction of Fig. 2) played once
  (4.5 s) / twice (9 s, as in Figs. 5-7), positions [m] at 1 ms; a fresh array for every test.
* ``valveset``: 1 and 2, unless the test parametrizes ``valveset`` itself; ``controller_preset``:
  the Appendix A controller III of it.
* ``into_closed_pipe(*argv)``: ``clutchctl ARGV`` in a subprocess whose stdout is a pipe with
  no reader (``clutchctl ... | head -1`` once head has exited): every write is refused; returns
  (exit code, stderr).
* ``simulated(controller, valveset, repeats=1, **overrides)``: the closed-loop run of the
  benchmark, simulated once per session and shared, so its arrays are read-only (a test that
  changes a signal simulates its own run).
* ``pools``: a spy on multiprocessing's pools: every ``Pool`` made from any context appends
  (the context's type, processes) to this list and is then the real pool.
"""
import importlib.util
import os
import subprocess
import sys

import pytest

import clutchctl as cc
from clutchctl import sequences

# The optional dependencies the tests use (the `test` extra), by module: without one, a whole
# test module would fail to import with a traceback; one line naming the extra instead.
TEST_EXTRA = {"cantools": "cantools", "can": "python-can", "distributed": "dask[distributed]",
              "matplotlib": "matplotlib", "scipy": "scipy", "msgpack": "msgpack", "control": "control",
              "asammdf": "asammdf", "pandas": "pandas", "pyarrow": "pyarrow", "fmpy": "fmpy",
              "aiohttp": "aiohttp", "uplot": "uplot-python", "playwright": "playwright"}


def pytest_configure(config):
    # `serial`: a module that must not run beside other tests (make py-test runs it in a second,
    # serial pytest after the parallel one): the QEMU guests, whose timing checks failed once
    # beside the calibrations on the shared 2 cores (docs/TESTING.md, "CI time").
    if config is not None:
        config.addinivalue_line("markers", "serial: runs alone, after the parallel tests (make py-test)")
    missing = [dist for module, dist in TEST_EXTRA.items() if importlib.util.find_spec(module) is None]
    if missing:
        pytest.exit(f"the tests need {', '.join(missing)}: pip install 'clutchctl[test]' "
                    "(in the source tree: pip install '.[test]')", returncode=2)


# The longest module first: test_calibration.py (whole calibrations of long logs, 300 s of the
# 744 s of a serial run at load 5-8; docs/TESTING.md, "CI time"). `make py-test` runs
# pytest-xdist with --dist loadfile --no-loadscope-reorder, which hands out whole files in
# collection order: one to each worker, the next to a worker whenever it is down to its last two
# tests. So the calibrations start at once on one worker and the short files fill in on the
# other. In a serial run the order changes nothing else (a stable sort: every other test keeps
# its place).
FIRST_MODULES = ("test_calibration.py",)


def pytest_collection_modifyitems(session, config, items):
    first = {name: i for i, name in enumerate(FIRST_MODULES)}
    items.sort(key=lambda item: first.get(item.path.name, len(first)))


@pytest.fixture
def bench1():
    return sequences.benchmark(1)


@pytest.fixture
def bench2():
    return sequences.benchmark(2)


@pytest.fixture(params=[1, 2])
def valveset(request):
    return request.param


@pytest.fixture
def controller_preset(valveset):
    return cc.controller_params(valveset)


@pytest.fixture(scope="session")
def simulated():
    runs = {}

    def run(controller="III", valveset=1, repeats=1, **overrides):
        key = (controller, valveset, repeats, tuple(sorted(overrides.items())))
        if key not in runs:
            r = cc.simulate(sequences.benchmark(repeats), controller, valveset, **overrides)
            for signal in r.signals.values():
                signal.flags.writeable = False
            runs[key] = r
        return runs[key]

    return run


@pytest.fixture
def into_closed_pipe():
    def run(*argv, timeout=120):
        r, w = os.pipe()
        os.close(r)
        try:
            p = subprocess.run([sys.executable, "-m", "clutchctl", *argv], stdout=w, stderr=subprocess.PIPE,
                               text=True, timeout=timeout)
        finally:
            os.close(w)
        return p.returncode, p.stderr

    return run


@pytest.fixture
def pools(monkeypatch):
    import multiprocessing.context as mpc
    made = []
    real_pool = mpc.BaseContext.Pool

    def pool(self, processes=None, *a, **k):
        made.append((type(self), processes))
        return real_pool(self, processes, *a, **k)

    monkeypatch.setattr(mpc.BaseContext, "Pool", pool)
    return made
