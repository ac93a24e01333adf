"""Calibration (docs/CALIBRATION.md): simulated clutches calibrated within the issue's
tolerances, a log through the real node path agreeing with the run file, every bad input one
line, the report, clutch.toml where a preset goes."""
import math
import os

import numpy as np
import pytest

import clutchctl as cc
from clutchctl import cli
from clutchctl.calibration import (CalibrationInputError, calibrate, fit, plan, plant_from_file,
                                   read_clutch_toml)
from clutchctl.calibration.record import record_from_messages

import can  # a test dependency (pyproject.toml [test]): missing, these tests fail, not skip

PLAN_S = 60.0  # a shorter plan than the 120 s default keeps CI quick; the benchmark runs the 120 s one


def clutch(seed):
    """A truck clutch off the preset (the benchmark's draw, other seeds)."""
    import importlib.util
    spec = importlib.util.spec_from_file_location(
        "bench_calibrate", os.path.join(os.path.dirname(__file__), "..", "..", "benchmarks", "bench_calibrate.py"))
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod, mod.draw_clutch(seed)


def _within_tolerances(bench, pp, truth):
    """The issue's accuracy targets, as the benchmark scores them."""
    assert bench.fl_error(pp, truth) <= 0.01
    assert abs(pp.friction.Fc - truth.friction.Fc) <= max(15.0, 0.1 * truth.friction.Fc)
    for k in fit.LATENCY_EDGES:
        assert abs(fit.get_value(pp, k) - fit.get_value(truth, k)) <= 0.3e-3, k
    for k in ("umax_supply", "umax_exhaust"):
        assert abs(getattr(pp, k) / getattr(truth, k) - 1) <= 0.05, k


@pytest.fixture(scope="module")
def plan_ref():
    return plan.plan_reference(2, PLAN_S)


@pytest.mark.parametrize("seed", [31])
def test_simulated_clutches_within_the_tolerances(seed, plan_ref, tmp_path):
    bench, truth = clutch(seed)
    run = cc.simulate(plan_ref, "IV", 2, plant=truth)
    log = str(tmp_path / "bench.log")
    bench.can_log(run, log)
    cal = calibrate(log, 2)
    _within_tolerances(bench, cal.plant_params, truth)
    for n in fit.PARAMS:
        assert cal.estimates[n].verdict in ("identified", "weak"), (n, cal.estimates[n])
    assert cal.fit["position_fit_percent"] > 90 and cal.fit["pressure_fit_percent"] > 90
    # The statistics name what went in: stage A's rests are the moved ones off the stops, at
    # least the 6 it needs, of all rests found; every fifth segment held out.
    assert 6 <= cal.fit["rests_load"] < cal.fit["rests"]
    assert cal.fit["segments_held_out"] == (cal.fit["segments_fit"] + cal.fit["segments_held_out"]) // 5
    # What the data cannot split is said so, never a confident number.
    assert cal.estimates["dead_time"].verdict == "not identified"
    assert cal.estimates["friction.Fv"].verdict == "not identified"
    assert cal.logs[0]["frames"]["sensor_ok"] == len(plan_ref)


def _node_path_log(ref, truth, path):
    """The plan through clutchd's controller node and the bench twin on python-can's virtual bus,
    in lock step, recorded to a candump log (the bridge's writer)."""
    from clutchctl import canbridge as cb
    ch = f"calib-{os.getpid()}"
    buses = [can.Bus(interface="virtual", channel=ch) for _ in range(3)]
    pcfg = cc._core.node.PlantNodeConfig()
    pcfg.plant = truth
    plant = cb.PlantBridge(pcfg)
    ctrl = cb.ControllerBridge(valveset=2, controller="IV")
    tcu = cb.ReferenceSender(ref, every=1)
    log = cb.open_log(path)
    eps = [cb.Endpoint(tcu, buses[0]), cb.Endpoint(plant, buses[1]), cb.Endpoint(ctrl, buses[2], log)]
    try:
        for k in range(len(ref)):
            cb.step_lockstep(eps, k * cb.PERIOD_NS, delay=0)
    finally:
        log.stop()
        for b in buses:
            b.shutdown()


def test_node_path_log_gives_the_run_files_estimate(tmp_path):
    plan_ref = plan.plan_reference(2, 40.0)
    _, truth = clutch(33)
    truth.x1_noise = truth.p_noise = 0.0  # the node and the simulator draw their noise apart
    log = str(tmp_path / "node.log")
    _node_path_log(plan_ref, truth, log)
    run = cc.simulate(plan_ref, "IV", 2, plant=truth)
    a = calibrate(log, 2, bootstrap=0)
    b = calibrate(run, 2, bootstrap=0)
    # The same by the measures calibration is judged on (the accuracy targets: the load
    # curve within 1 % of fl(16 mm), Fc within 10 % or 15 N, latencies within 0.3 ms, capacities
    # within 5 %), the others within the 10 % an "identified" verdict claims (fit.IDENTIFIED_REL).
    # The two see the same clutch through the DBC's quantisation (0.5 um, 1 Pa) or without it.
    pa, pb = a.plant_params, b.plant_params
    x = np.linspace(1e-3, 16e-3, 151)
    fa, fb = (fit.fl(x, q.model.Kl, q.model.Ml, q.model.Ll) for q in (pa, pb))
    assert np.max(np.abs(fa - fb)) <= 0.01 * fb[-1]
    for n in fit.PARAMS:
        if n in fit.LOAD:
            continue
        va, vb = a.estimates[n].value, b.estimates[n].value
        if fit.PARAMS[n].latency:
            tol = 0.3e-3
        elif n == "friction.Fc":
            tol = max(15.0, 0.1 * abs(vb))
        elif n in ("umax_supply", "umax_exhaust"):
            tol = 0.05 * abs(vb)
        else:
            tol = fit.IDENTIFIED_REL * abs(vb)
        assert abs(va - vb) <= tol, (n, va, vb)


def _frames(msgs_spec):
    return [can.Message(arbitration_id=i, data=d, is_extended_id=False, timestamp=t) for t, i, d in msgs_spec]


def test_e2e_failures_are_dropped_and_counted_and_gaps_are_not_filled():
    canc, ids = cc._core.can, cc._core.node.CanIds()
    spec = []
    for k in range(10):
        s = bytearray(canc.encode(canc.SensorFrame(0.005, 3e5, k % 15)))
        if k == 3:
            s[0] ^= 1  # CRC broken
        if k in (6, 7):
            continue  # lost
        spec.append((k * 1e-3, ids.sensor, bytes(s)))
        spec.append((k * 1e-3 + 1e-4, ids.valve_cmd, canc.encode(canc.ValveCmdFrame(k == 1, False, k % 15))))
    rec = record_from_messages(_frames(spec))
    assert rec.frames.dropped == {"sensor bad_crc": 1}
    assert rec.frames.lost["sensor"] == 3  # 3 (CRC) and 6, 7 by the counter
    assert len(rec) == 10
    assert np.isnan(rec.x1[[3, 6, 7]]).all() and not rec.cmd_known[[6, 7]].any()
    assert rec.cmd[1] == 1 and rec.cmd[2] == 0


def _cli(args, capsys):
    code = cli.main(args)
    return code, capsys.readouterr()


@pytest.mark.parametrize("make, expect", [
    ("empty", "no CAN frames"),
    ("foreign", "no valid sensor frames"),
    ("no_valves", "no valid valve command frames"),
    ("short", "usable ticks"),
    ("missing", "no such file"),
    ("parked", "rests after a move"),
])
def test_bad_input_is_one_line_and_exit_2(make, expect, tmp_path, capsys):
    canc, ids = cc._core.can, cc._core.node.CanIds()
    path = tmp_path / "in.log"
    lines = []
    n = {"short": 2000, "parked": 15000}.get(make, 200)
    for k in range(n):
        t = 1.7e9 + k * 1e-3
        if make == "foreign":
            lines.append(f"({t:.6f}) vcan0 18F#0011223344556677")
            continue
        s = canc.encode(canc.SensorFrame(0.005, 3e5, k % 15))
        lines.append(f"({t:.6f}) vcan0 {ids.sensor:03X}#{s.hex()}")
        if make != "no_valves":
            v = canc.encode(canc.ValveCmdFrame(False, False, k % 15))
            lines.append(f"({t + 1e-4:.6f}) vcan0 {ids.valve_cmd:03X}#{v.hex()}")
    if make == "empty":
        path.write_text("")
    elif make != "missing":
        path.write_text("\n".join(lines) + "\n")
    code, out = _cli(["calibrate", str(path), "--valveset", "2", "--out", str(tmp_path / "c.toml")], capsys)
    assert code == 2
    err = out.err.strip()
    assert expect in err and "\n" not in err and "Traceback" not in err
    assert not (tmp_path / "c.toml").exists()


@pytest.fixture(scope="module")
def run36(plan_ref):
    _, truth = clutch(36)
    return cc.simulate(plan_ref, "IV", 2, plant=truth)


def test_nan_in_a_run_file_is_missing_data_not_a_number(run36):
    run = run36
    sig = {k: np.array(run[k], copy=True) for k in ("x1_meas", "p_meas", "supply_cmd", "exhaust_cmd")}
    sig["x1_meas"][5000:5300] = np.nan
    cal = calibrate(cc.Signals(sig), 2, bootstrap=0)
    assert all(math.isfinite(e.value) for e in cal.estimates.values())


def test_another_valvesets_traffic_is_refused(run36):
    run = run36
    with pytest.raises(CalibrationInputError, match="valveset 2"):
        calibrate(run, 1)


def test_toml_report_and_use_everywhere_a_preset_goes(run36, tmp_path, capsys):
    cal = calibrate(run36, 2, bootstrap=0)
    path = str(tmp_path / "clutch.toml")
    cal.to_toml(path)
    doc = read_clutch_toml(path)
    assert doc["valveset"] == 2 and doc["calibration"]["clutchctl"] == cc.__version__
    pp = plant_from_file(path)
    assert pp.model.Kl == cal.plant_params.model.Kl and pp.friction.Fc == cal.plant_params.friction.Fc
    assert cc.plant_params(2, plant=path).umax_supply == cal.plant_params.umax_supply
    with pytest.raises(ValueError, match="valveset 2"):
        cc.plant_params(1, plant=path)
    r = cc.simulate(cc.sequences.benchmark(1), "IV", 2, plant=path)
    assert np.isfinite(r.x1).all()
    code, out = _cli(["simulate", "--valveset", "2", "--controller", "IV", "--plant", path], capsys)
    assert code == 0 and "calibrated plant clutch.toml" in out.out
    code, out = _cli(["simulate", "--valveset", "1", "--plant", path], capsys)
    assert code == 2 and "valveset 2" in out.err
    page = cal.report(tmp_path / "report")
    with open(page, encoding="utf-8") as f:
        text = f.read()
    for fig in ("load_curve.png", "validation.png", "residuals.png"):
        assert fig in text and os.path.getsize(tmp_path / "report" / fig) > 5000
    assert "model.Kl" in text and "not identified" in text
    df = cal.table()  # pandas: a test dependency
    assert set(df["verdict"]) <= {"identified", "weak", "not identified", "given"}


def test_the_design_bootstrap_widens_the_intervals_and_keeps_the_estimates(run36, plan_ref):
    """Three repeats of the plan on the calibrated model (docs/CALIBRATION.md, "The design
    bootstrap"): the estimates are the same calibration's (no verdict changes here), each
    interval the larger of the one log's and the repeats', and the repeats' sensors are the log's (the truck ECU's 1000 Pa and
    25 mm / 4096 steps under 200 Pa and 5 um of noise)."""
    kw = dict(bootstrap=0, restarts=0)
    plain = calibrate(run36, 2, **kw)
    cal = calibrate(run36, 2, design_bootstrap=3, plan=plan_ref, **kw)
    assert cal.fit["design_replicates"] == 3 and cal.fit["design_failed"] == 0
    assert cal.fit["design_sensor_p_quant"] == pytest.approx(1000.0, rel=1e-6)
    assert 150.0 <= cal.fit["design_sensor_p_noise"] <= 260.0
    # Position: 5 um of noise on 6.1 um steps is too fine a grid to bias (sensor.py): the noise
    # measured, with the grid in it, and no step.
    assert cal.fit["design_sensor_x1_quant"] == 0.0
    assert 4.5e-6 <= cal.fit["design_sensor_x1_noise"] <= 6.5e-6
    one, rep = cal.fit["halfwidth_one_log"], cal.fit["halfwidth_design"]
    widened = 0
    for n in fit.PARAMS:
        a, b = plain.estimates[n], cal.estimates[n]
        assert b.value == a.value, n
        if b.verdict in ("identified", "weak") and a.verdict in ("identified", "weak"):
            assert (b.high - b.low) / 2 == pytest.approx(max(one[n], rep[n]), rel=1e-9), n
            assert (a.high - a.low) / 2 == pytest.approx(one[n], rel=1e-9), n
            assert rep[n] > 0, n
            widened += rep[n] > one[n]
    # The run-to-run spread of the load curve's rests is what one log misses (7-9x the
    # Jacobian's on the benchmark's tuning clutch): at least the load's three are widened.
    assert all(rep[n] > one[n] for n in ("model.Kl", "model.Ml", "model.Ll")), (one, rep)
    assert widened >= 3


@pytest.mark.parametrize("args, expect", [
    (["--design-bootstrap", "3"], "needs the plan"),
    (["--design-bootstrap", "2", "--plan", "P"], "at least 3"),
    (["--plan", "P"], "read by --design-bootstrap"),
    (["--design-bootstrap", "3", "--plan", "SHORT"], "give the plan the bench ran"),
    (["--design-bootstrap", "3", "--plan", "NONE"], "No such file"),
])
def test_design_bootstrap_input_is_one_line_and_exit_2(args, expect, run36, plan_ref, tmp_path, capsys):
    log = tmp_path / "run.npz"
    cli.write_npz(run36, str(log), {})
    plan_path = tmp_path / "plan.csv"
    plan_path.write_text(plan.plan_csv(2, PLAN_S))
    short = tmp_path / "short.csv"
    short.write_text(plan.plan_csv(2, 30.0))
    args = [{"P": str(plan_path), "SHORT": str(short), "NONE": str(tmp_path / "none.csv")}.get(a, a) for a in args]
    code, out = _cli(["calibrate", str(log), "--valveset", "2", "--out", str(tmp_path / "c.toml"), *args], capsys)
    err = out.err.strip()
    assert code == 2 and expect in err and "\n" not in err and "Traceback" not in err, err
    assert not (tmp_path / "c.toml").exists()


def test_plan_stays_within_the_stroke_and_time_and_loads_as_a_sequence(tmp_path, capsys):
    path = tmp_path / "plan.csv"
    code, _ = _cli(["calibrate", "plan", "--valveset", "2", "--out", str(path)], capsys)
    assert code == 0
    seq = cc.sequences.load(path)
    assert 60.0 <= seq.duration <= 300.0
    assert seq.ref.min() >= 0.0 and seq.ref.max() <= 0.025
    for part in ("staircase", "steps", "strokes", "ramps"):
        assert f"# {part}" in path.read_text()
    code, out = _cli(["calibrate", "plan", "--valveset", "2", "--out", str(path), "--seconds", "400"], capsys)
    assert code == 2 and "--seconds" in out.err


@pytest.fixture(scope="module")
def clutch_toml(run36, tmp_path_factory):
    path = tmp_path_factory.mktemp("cal") / "clutch.toml"
    calibrate(run36, 2, bootstrap=0).to_toml(path)
    return path


def test_the_c_plus_plus_reader_and_the_python_reader_agree(clutch_toml):
    vs, pp = cc._core.node.load_calibrated_plant(str(clutch_toml))
    py = plant_from_file(clutch_toml)
    assert vs == 2
    for n in list(fit.PARAMS) + ["dead_time", "model.PS"]:
        assert fit.get_value(pp, n) == fit.get_value(py, n), n
    assert not pp.supply_tank.enabled and not py.supply_tank.enabled


def test_iv_believes_the_calibration_in_python_and_in_clutchds_config(clutch_toml, tmp_path):
    cal_plant = plant_from_file(clutch_toml)
    p = cc.controller_params(2, "IV", belief=clutch_toml)
    assert p.model.Kl == cal_plant.model.Kl and p.model.V0 == cal_plant.model.V0
    assert p.robust.valves.umax_supply == cal_plant.umax_supply
    assert p.robust.valves.dead_time + p.robust.valves.supply_open_delay == pytest.approx(
        fit.get_value(cal_plant, "latency.supply_open"), abs=1e-15)
    # IV's friction estimate starts at the calibrated Fc, not at 0 as from the preset.
    assert cal_plant.friction.Fc > 0 and p.robust.friction_init == cal_plant.friction.Fc
    assert cc.controller_params(2, "IV").robust.friction_init == 0.0
    cfg = tmp_path / "clutchd.toml"
    cfg.write_text(f'[controller]\nvalveset = 2\ntype = "IV"\nbelief = "{clutch_toml.name}"\n', encoding="utf-8")
    import shutil
    shutil.copy(clutch_toml, tmp_path / clutch_toml.name)  # relative to the configuration file
    node_cfg = cc._core.node.load_config(str(cfg))
    assert node_cfg.controller.model.Kl == p.model.Kl
    assert node_cfg.controller.robust.valves.umax_exhaust == p.robust.valves.umax_exhaust
    assert node_cfg.controller.robust.friction_init == p.robust.friction_init
    cfg.write_text(f'[controller]\nbelief = "{clutch_toml.name}"\n', encoding="utf-8")
    with pytest.raises(ValueError, match="calibrated for valveset 2: set controller.valveset = 2"):
        cc._core.node.load_config(str(cfg))


def test_clutch_plant_takes_the_calibration(clutch_toml, tmp_path):
    from test_daemon_cli import run
    bad = tmp_path / "bad.toml"
    bad.write_text("x = 1\n")
    r = run("clutch-plant", "--can", "vcan-none", "--plant", bad)
    assert r.returncode == 2 and "not a clutchctl calibration" in r.stderr and len(r.stderr.splitlines()) == 1
    r = run("clutch-plant", "--can", "vcan-none", "--plant", clutch_toml, "--valveset", "1")
    assert r.returncode == 2 and "calibrated for valveset 2" in r.stderr
    # A good file is taken: the daemon goes on to open the bus (none here), exit 1, not 2.
    r = run("clutch-plant", "--can", "vcan-none", "--plant", clutch_toml, "--duration", "0.1")
    assert r.returncode == 1 and "calibrat" not in r.stderr, r.stderr


def test_the_plant_fmu_carries_the_calibration(clutch_toml, tmp_path):
    from clutchctl import fmu
    from test_fmu import _assert_same
    c = fmu.export_fmu(tmp_path / "c.fmu", valveset=2, controller="IV")
    p = fmu.export_fmu(tmp_path / "p.fmu", "plant", valveset=2, preset=str(clutch_toml))
    ref = cc.sequences.benchmark(1)
    _assert_same(fmu.cosimulate(c, p, ref), cc.simulate(ref, "IV", 2, plant=str(clutch_toml)))


def test_a_valve_the_log_never_opens_is_not_identified_and_stays_at_the_preset():
    # Open loop, supply pulses only: nothing in the data depends on the exhaust valve.
    base = cc.plant_params(2, plant="truck", x1_noise=5e-6, p_noise=200.0, seed=3)
    base.supply_tank.enabled = False
    plant = cc._core.Plant(base)
    cols = {k: [] for k in ("x1_meas", "p_meas", "supply_cmd", "exhaust_cmd")}
    for k in range(40000):
        m = plant.measure()
        s = 500 < k < 36000 and k % 400 < 2 + (k // 400) % 3
        for key, v in (("x1_meas", m.x1), ("p_meas", m.p), ("supply_cmd", int(s)), ("exhaust_cmd", 0)):
            cols[key].append(v)
        plant.step(cc._core.ValveCommand(s, False))
    cal = calibrate(cc.Signals({k: np.array(v) for k, v in cols.items()}), 2, bootstrap=0)
    for n in ("umax_exhaust", "latency.exhaust_open", "latency.exhaust_close"):
        e = cal.estimates[n]
        assert e.verdict == "not identified" and e.value == e.preset and math.isnan(e.low), e
        assert fit.get_value(cal.plant_params, n) == pytest.approx(e.preset, rel=1e-12)
    for n in ("umax_supply", "latency.supply_open", "model.Kl"):
        assert cal.estimates[n].verdict == "identified"


def test_a_command_after_a_lost_sensor_frame_belongs_to_the_tick_it_was_held_over():
    canc, ids = cc._core.can, cc._core.node.CanIds()
    spec = []
    for k in range(8):
        if k != 5:  # sensor frame 5 lost; the valve command of that period opens the supply
            spec.append((k * 1e-3, ids.sensor, canc.encode(canc.SensorFrame(0.005, 3e5, k % 15))))
        spec.append((k * 1e-3 + 1e-4, ids.valve_cmd, canc.encode(canc.ValveCmdFrame(k == 5, False, k % 15))))
    rec = record_from_messages(_frames(spec))
    assert len(rec) == 8 and np.isnan(rec.x1[5])
    # Tick 5's command was sent in tick 5's period (by its time), though its sensor frame never
    # came: tick 5 holds the supply command, tick 4 keeps its own (closed).
    assert rec.cmd_known.all() and rec.cmd[5] == 1 and rec.cmd[4] == 0 == rec.cmd[6]


def test_evaluate_perturbs_the_calibrated_load_not_the_presets(clutch_toml):
    from clutchctl import evaluate
    kl = plant_from_file(clutch_toml).model.Kl
    assert evaluate.load_overrides("Kl x1.2", 2, str(clutch_toml)) == {"Kl": pytest.approx(1.2 * kl, rel=1e-15)}
    assert evaluate.plant_for(str(clutch_toml), 2, "Kl x1.2", 1).model.Kl == pytest.approx(1.2 * kl, rel=1e-15)


def test_valveset_1_from_two_logs_together(tmp_path):
    """Valveset 1's clutch (other valves, other latencies) recorded in two sessions: the two
    CAN logs are one data set, both counted, and the estimate is within the tolerances."""
    bench, _ = clutch(43)
    truth = bench.draw_clutch(43, 1)
    ref = plan.plan_reference(1, 40.0)
    logs = []
    for k in range(2):
        t = fit.clone(truth)
        t.seed = truth.seed + k  # another session: another noise draw, the same clutch
        run = cc.simulate(ref, "IV", 1, plant=t)
        logs.append(str(tmp_path / f"session{k}.log"))
        bench.can_log(run, logs[-1])
    cal = calibrate(logs, 1, bootstrap=0)
    assert cal.valveset == 1 and len(cal.logs) == 2
    assert [entry["frames"]["sensor_ok"] for entry in cal.logs] == [len(ref), len(ref)]
    _within_tolerances(bench, cal.plant_params, truth)


def test_supply_bar_is_the_models_supply(tmp_path, capsys):
    """A bench on 8 bar: with --supply-bar 8 the model's supply is 8 bar, said so in the result,
    and the capacities are within 5 % (fitted against 9.5 bar they would be some 15 % off: the
    option is used by the fit, not only recorded)."""
    bench, truth = clutch(44)
    truth.model.PS = 8.0e5
    run = cc.simulate(plan.plan_reference(2, PLAN_S), "IV", 2, plant=truth)
    log = str(tmp_path / "bench8.log")
    bench.can_log(run, log)
    right = calibrate(log, 2, supply_bar=8.0, bootstrap=0)
    assert right.plant_params.model.PS == 8.0e5
    assert right.estimates["model.PS"].verdict == "given" and "supply-bar" in right.estimates["model.PS"].reason
    _within_tolerances(bench, right.plant_params, truth)
    # On the command line: a supply at or below ambient, or not a number, is one line, exit 2.
    for bad in ("0.5", "nan", "-3"):
        code, out = _cli(["calibrate", log, "--valveset", "2", "--supply-bar", bad,
                          "--out", str(tmp_path / "c.toml")], capsys)
        err_line = out.err.strip()
        assert code == 2 and "--supply-bar" in err_line and "\n" not in err_line, (bad, out.err)
    assert not (tmp_path / "c.toml").exists()


def test_the_fast_candump_reader_reads_what_python_can_reads(tmp_path):
    """candump -L is read without python-can's reader (it took half a calibration's time), so
    it must give the very record python-can's messages give: on a log with bad CRCs, a short
    frame, a repeated counter, lost frames, an extended ID of the sensor's number, an error
    frame and foreign traffic."""
    from clutchctl.calibration.record import candump_frames, record_from_frames
    from clutchctl.replay import read_log
    canc, ids = cc._core.can, cc._core.node.CanIds()
    lines = []
    for k in range(400):
        t = 1.7e9 + k * 1e-3
        s = bytearray(canc.encode(canc.SensorFrame(0.002 + 1e-5 * k, 2e5 + 10 * k, (k - (k > 200)) % 15)))
        if k % 37 == 5:
            s[3] ^= 0x40  # CRC broken
        if k % 53 == 9:
            continue      # lost
        data = bytes(s)[:6] if k == 77 else bytes(s)  # a short frame
        lines.append(f"({t:.6f}) can0 {ids.sensor:03X}#{data.hex().upper()}")
        v = canc.encode(canc.ValveCmdFrame(k % 7 == 0, k % 11 == 0 and k % 7 != 0, k % 15))
        lines.append(f"({t + 2e-4:.6f}) can0 {ids.valve_cmd:03X}#{v.hex()}")
        if k % 50 == 0:
            lines.append(f"({t + 3e-4:.6f}) can0 {ids.sensor:08X}#{bytes(s).hex()}")  # extended
            lines.append(f"({t + 4e-4:.6f}) can0 20000080#0000000000000000")         # error frame
            lines.append(f"({t + 5e-4:.6f}) can0 7E0#1122")                          # foreign
    path = tmp_path / "bench.log"
    path.write_text("\n".join(lines) + "\n")
    fast = record_from_frames(candump_frames(str(path)))
    slow = record_from_messages(read_log(str(path)))
    assert fast.frames.as_dict() == slow.frames.as_dict()
    f = fast.frames
    assert f.error_frames == 8 and f.other == 16 and f.dropped["sensor bad_dlc"] == 1
    assert f.dropped["sensor bad_crc"] > 5 and f.dropped["sensor repeated"] == 1 and f.lost["sensor"] > 5
    for k in ("x1", "p", "cmd", "cmd_known"):
        np.testing.assert_array_equal(getattr(fast, k), getattr(slow, k), err_msg=k)
    # Beyond plain classic frames (direction flags, remote or FD frames): python-can reads it.
    for extra in (f"(1.7e9) can0 {ids.sensor:03X}#00 T", f"(1.7e9) can0 {ids.sensor:03X}#R",
                  f"(1.7e9) can0 {ids.sensor:03X}##1" + "00" * 12, "not a candump line"):
        other = tmp_path / "other.log"
        other.write_text("\n".join(lines[:10] + [extra]) + "\n")
        assert candump_frames(str(other)) is None, extra


def test_the_plans_header_states_its_duration_and_each_part_once():
    from clutchctl.calibration import plan
    text = plan.plan_csv(2, 60.0)
    last = plan.plan_points(2, 60.0)[-1][0]
    assert text.splitlines()[0].startswith(f"# clutchctl calibration plan, valveset 2, {last:.1f} s:")
    parts = [line for line in text.splitlines()[2:] if line.startswith("#")]
    assert parts and len(parts) == len(set(parts))
    assert text.splitlines()[2].startswith("# ")   # the first part is named before its points


def test_bootstrap_refits_start_away_from_the_solution(monkeypatch):
    """With start_cov, each refit starts at its own draw of N(solution, start_cov), clipped to the
    search range; an unbounded (not identified) direction does not move the start."""
    names = ["model.Kl", "umax_supply", "friction.Fc"]
    cov = np.diag([(0.02 * 2.0e4) ** 2, (0.01 * 1e-3) ** 2, 1e200])
    root = fit._spread(cov)
    finite = np.diag([cov[0, 0], cov[1, 1], 0.0])
    assert np.allclose(root @ root.T, finite, rtol=1e-9, atol=0.0)
    starts = []

    class Fake:
        def __init__(self, *a, **k):
            pass

    def fake_fit(problem, start, max_nfev):
        starts.append(dict(start))
        return type("R", (), {"values": dict(start)})()

    monkeypatch.setattr(fit, "Problem", Fake)
    monkeypatch.setattr(fit, "fit_stage", fake_fit)
    sol = {"model.Kl": 2.0e4, "umax_supply": 1e-3, "friction.Fc": 150.0}
    segs = list(range(12))
    out = fit.bootstrap([], segs, None, names, None, 0.0, sol, reps=40, workers=1, start_cov=cov)
    assert out.shape == (40, 3)
    kl = np.array([s["model.Kl"] for s in starts])
    assert np.all(kl != sol["model.Kl"]) and 0.5 * 400 < kl.std() < 1.5 * 400
    assert all(s["friction.Fc"] == 150.0 for s in starts)
    for s in starts:
        for n in names:
            assert fit.PARAMS[n].lo <= s[n] <= fit.PARAMS[n].hi
    starts.clear()
    fit.bootstrap([], segs, None, names, None, 0.0, sol, reps=3, workers=1)
    assert starts == [sol] * 3
