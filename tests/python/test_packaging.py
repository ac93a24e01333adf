"""Packaging and typing: the version, the DBC shipped in the package, the extras and what a
missing one says, the build requirements, the Literal names of the API, precise stubs and
readable reprs."""
import ast
import os
import platform
import subprocess
import sys
import typing
from importlib import metadata
from pathlib import Path

import pytest

import clutchctl as cc
from clutchctl import _core, api, cli, params, sim

if sys.version_info >= (3, 11):
    import tomllib
else:
    import tomli as tomllib

ROOT = Path(__file__).resolve().parents[2]
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())
BUSLOAD = ROOT / "can" / "busload.py"


def _requirement_name(req):
    return req.split(";")[0].split("[")[0].split(">")[0].split("=")[0].split("<")[0].strip().lower()


# ---- version ---------------------------------------------------------------------------------

def test_version_comes_from_the_installed_metadata(capsys):
    assert cc.__version__ == metadata.version("clutchctl") == PYPROJECT["project"]["version"]
    assert cli.main(["--version"]) == 0
    assert capsys.readouterr().out == f"clutchctl {cc.__version__}\n"


def test_version_of_the_console_script():
    exe = Path(sys.executable).with_name("clutchctl")
    out = subprocess.run([str(exe), "--version"], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == f"clutchctl {cc.__version__}"


# ---- submodules ------------------------------------------------------------------------------

def test_every_submodule_is_an_attribute_imported_on_first_use():
    # PEP 562: cc.fmu, cc.interop, ... raised AttributeError until imported; `import clutchctl`
    # still imports none of the heavy ones.
    here = Path(cc.__file__).parent  # modules and subpackages (evaluate/, calibration/)
    names = sorted({f.stem for f in here.glob("*.py")} | {f.parent.name for f in here.glob("*/__init__.py")})
    names = [n for n in names if not n.startswith("_")]
    assert {"fmu", "interop", "model", "replay", "canbridge", "evaluate", "stability"} <= set(names)
    code = ("import sys, clutchctl as cc; lazy = ('fmu', 'interop', 'model', 'replay', 'canbridge', "
            "'evaluate', 'plots', 'regression'); "
            "assert not [n for n in lazy if 'clutchctl.' + n in sys.modules], sys.modules.keys(); "
            f"names = {names!r}; missing = [n for n in names if n not in dir(cc)]; assert not missing, missing; "
            "mods = [getattr(cc, n) for n in names]; "
            "assert [m.__name__ for m in mods] == ['clutchctl.' + n for n in names]; "
            "assert all(sys.modules[m.__name__] is m for m in mods); "
            "print(cc.fmu.__name__, cc.interop.__name__, cc.model.__name__, cc.replay.__name__)")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    assert p.stdout.split() == ["clutchctl.fmu", "clutchctl.interop", "clutchctl.model", "clutchctl.replay"]


def test_an_unknown_attribute_is_still_an_attribute_error():
    for name in ("no_such_module", "__main__", "_extras_or_not"):
        with pytest.raises(AttributeError, match=f"module 'clutchctl' has no attribute '{name}'"):
            getattr(cc, name)
    assert not hasattr(cc, "simulte")


# ---- the process's malloc settings ---------------------------------------------------------

# Whether glibc serves a 3 MiB block by mmap (its default threshold is 128 kB, raised only by
# the free of a larger mmapped block) or from the heap (clutchctl's 4 MiB threshold): mmap adds
# one to mallinfo2's hblks. Probe each setting once: the free moves the default threshold.
_MALLOC_PROBE = """
import ctypes
class _Info(ctypes.Structure):
    _fields_ = [(n, ctypes.c_size_t) for n in ("arena", "ordblks", "smblks", "hblks", "hblkhd", "usmblks",
                                               "fsmblks", "uordblks", "fordblks", "keepcost")]
_libc = ctypes.CDLL(None)
_libc.mallinfo2.restype = _Info
_libc.malloc.restype = ctypes.c_void_p
def mmapped():
    before = _libc.mallinfo2().hblks
    block = _libc.malloc(3 << 20)
    after = _libc.mallinfo2().hblks
    _libc.free(ctypes.c_void_p(block))
    return after == before + 1
"""
_GLIBC = platform.libc_ver()[0] == "glibc" and tuple(map(int, platform.libc_ver()[1].split("."))) >= (2, 33)


def _malloc_probe(code, **env):
    p = subprocess.run([sys.executable, "-c", _MALLOC_PROBE + code], capture_output=True, text=True, timeout=120,
                       env={**os.environ, **env})
    assert p.returncode == 0, p.stderr
    return p.stdout.split()


@pytest.mark.skipif(not _GLIBC, reason="glibc >= 2.33 (mallinfo2) only")
def test_importing_the_library_leaves_the_process_malloc_settings_alone():
    # Importing clutchctl set glibc's thresholds for the whole process; now a call opts in.
    assert _malloc_probe("import clutchctl as cc; print(mmapped(), cc.tune_malloc(), mmapped())") == \
        ["True", "True", "False"]
    assert _malloc_probe("import clutchctl as cc; print(cc.tune_malloc(), mmapped())", CLUTCHCTL_MALLOPT="0") == \
        ["False", "True"]


@pytest.mark.skipif(not _GLIBC, reason="glibc >= 2.33 (mallinfo2) only")
def test_the_command_line_opts_in_for_itself():
    code = "from clutchctl import cli; cli.main(['--version']); print(mmapped())"
    assert _malloc_probe(code) == ["clutchctl", cc.__version__, "False"]
    assert _malloc_probe(code, CLUTCHCTL_MALLOPT="0") == ["clutchctl", cc.__version__, "True"]


# ---- the DBC as package data ---------------------------------------------------------------

def test_dbc_path_is_the_source_dbc_installed_into_the_package():
    path = cc.dbc_path()
    assert path.name == "clutchctl.dbc"
    assert path.parent == Path(cc.__file__).parent
    assert path.read_bytes() == (ROOT / "can" / "clutchctl.dbc").read_bytes()


def test_the_dbc_has_one_source_in_git():
    tracked = subprocess.run(["git", "ls-files", "*.dbc"], cwd=ROOT, capture_output=True, text=True,
                             check=True).stdout.split()
    assert tracked == ["can/clutchctl.dbc"]


# ---- metadata: license, classifiers, extras, build requirements ----------------------------

def test_license_and_classifiers():
    meta = metadata.metadata("clutchctl")
    assert (ROOT / "LICENSE").read_text().startswith("MIT License\n\nCopyright (c) 2026 the clutchctl developers")
    classifiers = set(meta.get_all("Classifier"))
    assert {"License :: OSI Approved :: MIT License", "Operating System :: POSIX :: Linux",
            "Programming Language :: C++", "Topic :: Scientific/Engineering"} <= classifiers
    assert {f"Programming Language :: Python :: 3.{v}" for v in range(9, 14)} <= classifiers
    assert meta["Requires-Python"] == ">=3.9"


def test_extras():
    extras = PYPROJECT["project"]["optional-dependencies"]
    assert {_requirement_name(r) for r in extras["can"]} == {"python-can", "cantools"}
    assert {_requirement_name(r) for r in extras["plot"]} == {"matplotlib"}
    assert {_requirement_name(r) for r in extras["control"]} == {"control"}
    assert {_requirement_name(r) for r in extras["mdf"]} == {"asammdf"}
    assert {_requirement_name(r) for r in extras["parquet"]} == {"pandas", "pyarrow"}
    assert {_requirement_name(r) for r in extras["fmu"]} == {"fmpy"}
    assert {_requirement_name(r) for r in extras["monitor"]} == {"aiohttp", "uplot-python", "python-can"}
    assert extras["all"] == ["clutchctl[can,plot,dask,control,mdf,parquet,fmu,monitor]"]
    assert set(metadata.metadata("clutchctl").get_all("Provides-Extra")) >= {
        "can", "plot", "dask", "control", "mdf", "parquet", "fmu", "all", "test"}


def test_the_test_extra_has_everything_the_tests_need():
    import conftest
    test_extra = {_requirement_name(r) for r in PYPROJECT["project"]["optional-dependencies"]["test"]}
    assert {_requirement_name(d) for d in conftest.TEST_EXTRA.values()} <= test_extra
    assert "pytest" in test_extra


def test_build_requires_only_what_the_build_needs():
    names = {_requirement_name(r) for r in PYPROJECT["build-system"]["requires"]}
    assert names == {"scikit-build-core", "pybind11", "cmeel-eigen"}


# ---- a missing optional dependency: one line naming the extra, exit 2 ---------------------

def _one_line(capsys):
    err = capsys.readouterr().err
    assert err.count("\n") == 1, err
    return err


@pytest.mark.parametrize("argv, what", [
    (["bridge", "--node", "plant", "--interface", "virtual", "--duration", "0.01"], "the CAN bridge"),
    (["replay", "recording.asc"], "replay"),
])
def test_missing_python_can_names_the_can_extra(monkeypatch, capsys, argv, what):
    monkeypatch.setitem(sys.modules, "can", None)  # import can -> ModuleNotFoundError
    assert cli.main(argv) == 2
    err = _one_line(capsys)
    assert err.startswith(f"clutchctl {argv[0]}: error: python-can is not installed (needed for {what})")
    assert "pip install 'clutchctl[can]'" in err


def test_missing_extra_is_a_module_not_found_error_for_library_callers(monkeypatch):
    from clutchctl import canbridge
    monkeypatch.setitem(sys.modules, "can", None)
    with pytest.raises(ModuleNotFoundError, match=r"pip install 'clutchctl\[can\]'"):
        canbridge.open_bus("virtual", "x")


def test_busload_without_cantools_names_the_can_extra():
    code = ("import runpy, sys; sys.modules['cantools'] = None; sys.argv = ['busload.py']; "
            f"runpy.run_path({str(BUSLOAD)!r}, run_name='__main__')")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode == 2
    assert r.stdout == ""
    assert r.stderr == "can/busload.py: error: cantools is not installed: pip install 'clutchctl[can]'\n"


def test_busload_runs_with_cantools():
    r = subprocess.run([sys.executable, str(BUSLOAD)], capture_output=True, text=True, check=True)
    assert "500 kbit/s: load 53.3 % nominal" in r.stdout  # with the load-estimate and supervisor frames


def test_tests_without_their_extra_say_so_in_one_line(monkeypatch):
    import conftest
    monkeypatch.setitem(conftest.TEST_EXTRA, "clutchctl_no_such_module", "no-such-dist")
    with pytest.raises(pytest.exit.Exception) as e:
        conftest.pytest_configure(None)
    assert e.value.returncode == 2
    assert str(e.value) == ("the tests need no-such-dist: pip install 'clutchctl[test]' "
                            "(in the source tree: pip install '.[test]')")


# ---- typing ----------------------------------------------------------------------------------

def test_literal_names_of_controllers_and_valvesets():
    assert typing.get_args(cc.ControllerName) == ("I", "II", "III", "IV", "PID", "SMC")
    assert typing.get_args(cc.Valveset) == (1, 2)
    assert typing.get_args(cc.PlantName) == params.PLANTS
    for name in typing.get_args(cc.ControllerName):
        for v in typing.get_args(cc.Valveset):
            assert cc.controller_params(v, name).type == cc.controller_type(name)
    for fn, arg in ((sim.simulate, "valveset"), (params.controller_params, "valveset"),
                    (params.plant_params, "valveset"), (api.Controller.__init__, "valveset"),
                    (api.Plant.__init__, "valveset")):
        assert typing.get_type_hints(fn)[arg] == cc.Valveset, fn
    assert cc.ControllerName in typing.get_args(typing.get_type_hints(sim.simulate)["controller"])
    assert cc.ControllerName in typing.get_args(typing.get_type_hints(api.Controller.__init__)["controller"])


def test_decoder_stubs_are_precise_tuples():
    tree = ast.parse((Path(cc.__file__).with_name("_core") / "can.pyi").read_text())
    returns = {n.name: ast.unparse(n.returns) for n in tree.body
               if isinstance(n, ast.FunctionDef) and n.name.startswith("decode_")}
    assert returns == {"decode_sensor_many": "dict[str, numpy.ndarray]",
                       "decode_valve_cmd_many": "dict[str, numpy.ndarray]",
                       "decode_sensor": "tuple[DecodeStatus, SensorFrame]",
                       "decode_valve_cmd": "tuple[DecodeStatus, ValveCmdFrame]",
                       "decode_reference": "tuple[DecodeStatus, ReferenceFrame]",
                       "decode_status": "tuple[DecodeStatus, StatusFrame]",
                       "decode_load_estimate": "tuple[DecodeStatus, LoadEstimateFrame]",
                       "decode_supervisor": "tuple[DecodeStatus, SupervisorFrame]"}
    can = _core.can
    status, frame = can.decode_sensor(can.encode(can.SensorFrame(0.004, 2e5, 3)))
    assert status == can.DecodeStatus.OK and isinstance(frame, can.SensorFrame)
    status, _ = can.decode_status(b"\0" * 8, dlc=7)
    assert status == can.DecodeStatus.BAD_DLC


# ---- reprs -----------------------------------------------------------------------------------

def _leaf_names(cls):
    for f in cls.fields():
        yield f["name"]
        if f["kind"] == "struct":
            yield from _leaf_names(f["type"])


@pytest.mark.parametrize("cls", [_core.ControllerParams, _core.PlantParams, _core.ActuatorModel,
                                 _core.Gains, _core.ValveTimingParams, _core.RobustParams])
def test_parameter_reprs_name_every_field(cls):
    text = repr(cls())
    assert text.startswith(f"{cls.__name__}(")
    for name in _leaf_names(cls):
        assert f"{name}=" in text, name


def test_parameter_repr_shows_values_enums_by_name_and_nests():
    p = cc.controller_params(2, "II", eps=1e-5, k=300)
    text = repr(p)
    assert "\n    type=ControllerType.GLOBAL,\n" in text
    assert "\n    eps=1e-05,\n" in text
    assert "k=300.0" in text
    assert "\n    model=ActuatorModel(\n        A=0.0123,\n" in text  # nested, indented
    assert repr(cc.Gains()).count("\n") == 0  # short ones stay on one line


def test_output_and_run_reprs(simulated):
    ctrl, plant = cc.Controller(valveset=1), cc.Plant(valveset=1)
    y = plant.measure()
    assert repr(y) == f"Measurement(x1={y.x1!r}, p={y.p!r})"
    out = repr(ctrl.step(y.x1, y.p, 0.005))
    assert out.startswith("ControllerOutput(\n    cmd=ValveCommand(supply=True, exhaust=False),\n    law=Law.GLOBAL,")
    assert "reason=OffReason.NONE" in out and "x3_err=" in out
    run = simulated("III", 1)
    assert repr(run).startswith(f"Run(controller III, {len(run)} samples, t = 0 to {run.t[-1]:g} s; signals: t ref x1 ")
    assert repr(cc.simulate(run.ref[:5], "PID", 2)).startswith("Run(controller PID, 5 samples")
