"""FMI 2.0 co-simulation FMUs (docs/FMU.md): FMPy's model-description checks and simulate_fmu on
each FMU, and the closed loop of the two FMUs under a small FMPy master bit-identical to
clutchctl.simulate (same code, same order: the tolerance is zero)."""
import shutil
import subprocess
import sys
import zipfile

import numpy as np
import pytest

import clutchctl as cc
from clutchctl import cli, fmu
from clutchctl._extras import MissingExtra

import fmpy  # the `test` extra brings fmpy (also the `fmu` extra)
from fmpy.fmi1 import FMICallException  # what every failed FMI call raises, FMI 2 too
from fmpy.fmi2 import FMU2Slave
from fmpy.validation import validate_fmu


@pytest.fixture(scope="module")
def fmus(tmp_path_factory):
    """Exported once: (controller III of valveset 1, the paper plant of valveset 1)."""
    d = tmp_path_factory.mktemp("fmu")
    return fmu.export_fmu(d / "c.fmu"), fmu.export_fmu(d / "p.fmu", "plant")


def _variables(path):
    md = fmpy.read_model_description(str(path))
    return md, {v.name: v for v in md.modelVariables}


# ---- the files ----------------------------------------------------------------------------
@pytest.mark.parametrize("which, ident", [(0, "clutchctl_controller"), (1, "clutchctl_plant")])
def test_each_fmu_passes_fmpys_model_description_checks(fmus, which, ident):
    path = fmus[which]
    assert validate_fmu(str(path)) == []
    names = zipfile.ZipFile(path).namelist()
    assert sorted(names) == sorted(["modelDescription.xml", f"binaries/linux64/{ident}.so",
                                    "resources/clutchctl.cfg"])
    # The binary is the package's library, as built with the extension.
    assert zipfile.ZipFile(path).read(f"binaries/linux64/{ident}.so") == fmu.library_path().read_bytes()


def test_controller_interface_units_and_start_values(fmus):
    md, v = _variables(fmus[0])
    assert md.fmiVersion == "2.0" and md.coSimulation.modelIdentifier == "clutchctl_controller"
    assert md.defaultExperiment.stepSize == "0.001"
    assert {n: (v[n].causality, v[n].type, v[n].unit) for n in ("x1", "p", "x1_ref")} == {
        "x1": ("input", "Real", "m"), "p": ("input", "Real", "Pa"), "x1_ref": ("input", "Real", "m")}
    assert (v["supply_cmd"].causality, v["supply_cmd"].type) == ("output", "Boolean")
    assert (v["exhaust_cmd"].causality, v["exhaust_cmd"].type) == ("output", "Boolean")
    assert v["valveset"].start == "1" and v["controller"].start == "3"
    preset = cc.controller_params(1, "III")
    assert float(v["model.Kl"].start) == preset.model.Kl and v["model.Kl"].unit == "N"
    assert float(v["gains.k"].start) == preset.gains.k and v["gains.k"].unit == "1/s"
    assert float(v["eps"].start) == preset.eps and v["eps"].unit == "J^2"
    # Every unit used is defined, with SI base exponents.
    units = {u.name: u for u in md.unitDefinitions}
    assert {x.unit for x in md.modelVariables if x.unit} <= set(units)
    pa = units["Pa"].baseUnit
    assert (pa.kg, pa.m, pa.s) == (1, -1, -2)
    # IV's parameters and outputs belong to IV only.
    assert "robust.fine_tol" not in v and "Kl_hat" not in v


def test_plant_interface(fmus):
    md, v = _variables(fmus[1])
    assert {n: v[n].causality for n in ("supply_cmd", "exhaust_cmd", "x1", "x2", "p", "x1_meas")} == {
        "supply_cmd": "input", "exhaust_cmd": "input", "x1": "output", "x2": "output", "p": "output",
        "x1_meas": "output"}
    assert v["x2"].unit == "m/s" and v["p"].unit == "Pa"
    assert v["valveset"].start == "1" and v["preset"].start == "0"
    assert v["p_init"].start == "NaN"  # NaN: ambient P0, as in PlantParams


def test_default_experiment_enumerations_and_display_units(fmus):
    # DefaultExperiment had no stopTime (FMPy ran 1 s), tolerance or stepSize beyond 0.001;
    # controller, preset and flow were bare Integers; mm and bar were not offered for display.
    for path in fmus:
        md, v = _variables(path)
        de = md.defaultExperiment
        assert (de.startTime, de.stopTime, de.stepSize) == ("0.0", "9.0", "0.001"), path
        assert 0 < float(de.tolerance) < 1e-3
        units = {u.name: {d.name: (d.factor, d.offset) for d in u.displayUnits} for u in md.unitDefinitions}
        assert units["m"] == {"mm": (1000.0, 0.0)} and units["Pa"] == {"bar": (1e-5, 0.0)}
        shown = {x.name: x.displayUnit for x in md.modelVariables if x.unit in ("m", "Pa")}
        assert shown and set(shown.values()) <= {"mm", "bar"} and shown["x1" if "x1" in shown else "x1_init"] == "mm"
    types = {t.name: t for t in _variables(fmus[0])[0].typeDefinitions} | \
        {t.name: t for t in _variables(fmus[1])[0].typeDefinitions}
    want = {"controller": [(n, int(cc.controller_type(n))) for n in ("I", "II", "III", "IV", "PID", "SMC")],
            "preset": [("paper", 0), ("realistic", 1), ("truck", 2)], "flow": [("ideal", 0), ("orifice", 1)]}
    for which, name in ((0, "controller"), (1, "preset"), (1, "flow")):
        var = _variables(fmus[which])[1][name]
        assert var.type == "Enumeration" and var.causality == "parameter", name
        assert [(i.name, int(i.value)) for i in types[var.declaredType.name].items] == want[name], name


def test_fmpy_runs_the_default_experiment_to_its_stop_time(fmus):
    res = fmpy.simulate_fmu(str(fmus[1]), output=["x1"])
    assert res["time"][-1] == pytest.approx(9.0)


def test_export_is_deterministic_and_overrides_become_start_values(tmp_path):
    a = fmu.export_fmu(tmp_path / "a.fmu", valveset=2, controller="IV", Kl=4500.0)
    b = fmu.export_fmu(tmp_path / "b.fmu", valveset=2, controller="IV", Kl=4500.0)
    assert a.read_bytes() == b.read_bytes()
    md, v = _variables(a)
    assert float(v["model.Kl"].start) == 4500.0 and v["controller"].start == "4"
    assert {"robust.fine_tol", "Kl_hat", "iv_mode"} <= set(v)
    cfg = zipfile.ZipFile(a).read("resources/clutchctl.cfg").decode()
    assert "model.Kl = 4500.0" in cfg and f"guid = {md.guid}" in cfg
    # Only the overrides are written: the other parameters follow valveset and controller.
    assert "gains.k" not in cfg


def test_bad_overrides_are_refused_at_export(tmp_path):
    with pytest.raises(ValueError, match=r"Kl must be in \[0, 100000\] N"):
        fmu.export_fmu(tmp_path / "x.fmu", Kl=-1.0)
    with pytest.raises(TypeError, match="unknown parameter 'nosuch'"):
        fmu.export_fmu(tmp_path / "x.fmu", "plant", nosuch=1.0)
    assert not (tmp_path / "x.fmu").exists()


def test_the_library_exports_only_the_fmi_functions():
    nm = shutil.which("nm")
    assert nm, "nm (binutils) is needed to build the package and to check its exports"
    out = subprocess.run([nm, "-D", "--defined-only", str(fmu.library_path())], capture_output=True,
                         text=True, check=True).stdout
    names = {line.split()[-1] for line in out.splitlines() if line.strip()}
    assert names == {n for n in names if n.startswith("fmi2")} | {"clutchctl_fmu_describe"}
    assert {"fmi2Instantiate", "fmi2DoStep", "fmi2GetReal", "fmi2SetBoolean", "fmi2FreeInstance"} <= names
    needed = subprocess.run(["readelf", "-d", str(fmu.library_path())], capture_output=True, text=True).stdout
    assert "libstdc++" not in needed  # the C++ runtime is linked in: any importer can load it


# ---- FMPy runs each FMU -------------------------------------------------------------------
def test_simulate_fmu_runs_the_controller(fmus):
    inputs = np.array([(0.0, 0.0, 1.095e5, 5e-3), (1.0, 0.0, 1.095e5, 5e-3)],
                      dtype=[("time", float), ("x1", float), ("p", float), ("x1_ref", float)])
    r = fmpy.simulate_fmu(str(fmus[0]), stop_time=0.02, input=inputs, output=["supply_cmd", "exhaust_cmd", "law"])
    assert len(r) == 21
    # At rest at 0 with the reference at 5 mm the controller supplies air.
    assert r["supply_cmd"][1:].all() and not r["exhaust_cmd"].any()


def test_simulate_fmu_runs_the_plant(fmus):
    inputs = np.array([(0.0, True, False), (1.0, True, False)],
                      dtype=[("time", float), ("supply_cmd", bool), ("exhaust_cmd", bool)])
    r = fmpy.simulate_fmu(str(fmus[1]), stop_time=0.1, input=inputs, output=["x1", "p"])
    assert r["x1"][0] == 0.0 and r["x1"][-1] > 1e-3 and r["p"][-1] > r["p"][0]
    # The FMU's plant is the package's: the same supply run through clutchctl.Plant.
    plant = cc.Plant(cc.plant_params(1))
    for _ in range(100):
        plant.step(+1)
    assert r["x1"][-1] == plant.state[0]


# ---- the closed loop of the two FMUs ------------------------------------------------------
def _assert_same(out, run):
    assert set(out) <= set(run.keys()) and len(out) >= 27  # every signal both have
    for name, col in out.items():
        ref = run[name]
        assert col.shape == ref.shape, name
        # Zero tolerance: the same compiled core steps in the same order.
        assert np.array_equal(col.astype(ref.dtype), ref, equal_nan=True), name


def test_closed_loop_of_the_two_fmus_is_bit_identical_to_simulate(fmus, bench2):
    out = fmu.cosimulate(*fmus, bench2)
    _assert_same(out, cc.simulate(bench2, "III", 1))
    assert len(out["x1"]) == 9000 and out["supply_cmd"].any() and out["exhaust_cmd"].any()


@pytest.mark.parametrize("valveset, controller, preset", [(2, "IV", "truck"), (1, "PID", "realistic"),
                                                           (2, "II", "paper")])
def test_closed_loop_other_configurations(tmp_path, bench1, valveset, controller, preset):
    c = fmu.export_fmu(tmp_path / "c.fmu", valveset=valveset, controller=controller)
    p = fmu.export_fmu(tmp_path / "p.fmu", "plant", valveset=valveset, preset=preset)
    out = fmu.cosimulate(c, p, bench1)
    run = cc.simulate(bench1, controller, valveset, plant=preset)
    _assert_same(out, run)


def test_parameters_set_by_the_importer(fmus, bench1):
    # Set through fmi2SetReal / fmi2SetInteger before initialisation: valveset 2 moves every
    # unset parameter to valveset 2's preset; eps and the plant's Kl are set on top.
    out = fmu.cosimulate(*fmus, bench1, controller_start={"valveset": 2, "eps": 2e-6},
                         plant_start={"valveset": 2, "model.Kl": 4800.0})
    run = cc.simulate(bench1, cc.controller_params(2, "III", eps=2e-6), plant=cc.plant_params(2, Kl=4800.0))
    _assert_same(out, run)


# ---- the FMI state machine refuses, without crashing --------------------------------------
def _slave(path, tmp_path, name="x"):
    md = fmpy.read_model_description(str(path))
    unzipped = fmpy.extract(str(path), unzipdir=str(tmp_path / name))
    s = FMU2Slave(guid=md.guid, unzipDirectory=unzipped, modelIdentifier=md.coSimulation.modelIdentifier,
                  instanceName=name)
    return s, {v.name: v.valueReference for v in md.modelVariables}


def test_invalid_parameters_fail_initialisation_with_the_reason(fmus, tmp_path, capsys):
    s, vr = _slave(fmus[1], tmp_path)
    s.instantiate()  # FMPy's default logger prints the FMU's messages
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.setReal([vr["model.Kl"]], [-1.0])
    with pytest.raises(FMICallException):
        s.exitInitializationMode()
    assert ("[ERROR] fmi2ExitInitializationMode: invalid parameters: model.Kl must be in [0, 100000] N"
            in capsys.readouterr().out)
    s.freeInstance()


def test_misuse_is_an_error_not_a_crash(fmus, tmp_path):
    s, vr = _slave(fmus[0], tmp_path)
    s.instantiate()
    with pytest.raises(FMICallException):
        s.setInteger([vr["valveset"]], [3])  # outside [1, 2]
    with pytest.raises(FMICallException):
        s.setReal([vr["supply_cmd"]], [1.0])  # a Boolean output
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.exitInitializationMode()
    with pytest.raises(FMICallException):
        s.setReal([vr["eps"]], [1e-5])  # fixed after initialisation
    with pytest.raises(FMICallException):
        s.doStep(currentCommunicationPoint=0.0, communicationStepSize=0.0015)  # not whole periods
    with pytest.raises(FMICallException):
        s.doStep(currentCommunicationPoint=0.5, communicationStepSize=0.001)  # not the FMU's time
    s.doStep(currentCommunicationPoint=0.0, communicationStepSize=0.002)  # two ticks
    s.terminate()
    s.freeInstance()


def test_a_wrong_guid_is_refused(fmus, tmp_path):
    md = fmpy.read_model_description(str(fmus[0]))
    unzipped = fmpy.extract(str(fmus[0]), unzipdir=str(tmp_path / "g"))
    s = FMU2Slave(guid="{00000000-0000-0000-0000-000000000000}", unzipDirectory=unzipped,
                  modelIdentifier=md.coSimulation.modelIdentifier, instanceName="g")
    with pytest.raises(Exception, match="Failed to instantiate"):
        s.instantiate()


# ---- the command line ---------------------------------------------------------------------
def test_cli_export(tmp_path, capsys):
    out = tmp_path / "plant.fmu"
    assert cli.main(["fmu", "export", str(out), "--plant", "--valveset", "2", "--preset", "truck",
                     "--set", "Kl=5000"]) == 0
    assert "FMU of the plant (clutchctl_plant)" in capsys.readouterr().out
    _, v = _variables(out)
    assert v["preset"].start == "2" and float(v["model.Kl"].start) == 5000.0
    assert validate_fmu(str(out)) == []


@pytest.mark.parametrize("argv, message", [
    (["--set", "nosuch=1"], "unknown parameter 'nosuch'"),
    (["--preset", "truck"], "--preset is a plant option"),
    (["--set", "eps=-1"], "eps must be in [0, 1000] J^2"),
])
def test_cli_export_mistakes_are_one_line_exit_2(tmp_path, capsys, argv, message):
    assert cli.main(["fmu", "export", str(tmp_path / "x.fmu"), *argv]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("clutchctl fmu: error: ") and message in err


@pytest.mark.parametrize("argv, message", [
    (["out.fmu", "--plant", "--controller", "IV"],
     "--controller is a controller option: the plant FMU has none (drop --controller or --plant)"),
    (["out.zip"], "out.zip: an FMU's file name ends in .fmu"),
    (["out.zip", "--plant"], "out.zip: an FMU's file name ends in .fmu"),
])
def test_cli_export_refuses_what_it_used_to_ignore(tmp_path, capsys, monkeypatch, argv, message):
    # `--plant --controller IV` silently wrote a plant FMU, and out.zip was accepted.
    monkeypatch.chdir(tmp_path)
    assert cli.main(["fmu", "export", *argv]) == 2
    assert capsys.readouterr().err == f"clutchctl fmu: error: {message}\n"
    assert list(tmp_path.iterdir()) == []
    with pytest.raises(ValueError, match="ends in .fmu"):
        fmu.export_fmu(tmp_path / "x.zip")


def test_cosimulate_without_fmpy_names_the_extra(fmus, monkeypatch):
    monkeypatch.setitem(sys.modules, "fmpy", None)
    with pytest.raises(MissingExtra, match=r"pip install 'clutchctl\[fmu\]'"):
        fmu.cosimulate(*fmus, [0.0])
