"""The python-can bridge on the virtual bus: the C++ nodes closing the loop in Python, logs."""
import re

import numpy as np
import pytest

import can  # python-can>=4: a test dependency; missing, these tests fail instead of skipping

from clutchctl import _core, canbridge as cb, metrics, replay  # noqa: E402

_channel = iter(range(10**6))


def _buses(n):
    ch = f"test-{next(_channel)}"
    return [can.Bus(interface="virtual", channel=ch) for _ in range(n)]


def closed_loop(ref, delay, valveset=1, log=None, plant_kw=None, ctrl_kw=None):
    """TCU, plant and controller over a virtual bus in lockstep; the controller's endpoint logs."""
    buses = _buses(3)
    plant = cb.PlantBridge(valveset=valveset, **(plant_kw or {}))
    plant.keep_trace = True
    ctrl = cb.ControllerBridge(valveset=valveset, **(ctrl_kw or {}))
    ctrl.keep_ticks = True
    tcu = cb.ReferenceSender(ref)
    eps = [cb.Endpoint(tcu, buses[0]), cb.Endpoint(plant, buses[1]), cb.Endpoint(ctrl, buses[2], log)]
    try:
        for k in range(len(ref)):
            cb.step_lockstep(eps, k * cb.PERIOD_NS, delay=delay)
    finally:
        for b in buses:
            b.shutdown()
    return plant, ctrl, tcu


def as_run(ref, plant, ctrl):
    sup = np.array([t.cmd.supply for t in ctrl.ticks], np.int8)
    exh = np.array([t.cmd.exhaust for t in ctrl.ticks], np.int8)
    n = len(ref)
    return replay.BusRun({
        "t": np.arange(n) * 1e-3, "ref": np.asarray(ref), "x1": np.array([x[1] for x in plant.trace]),
        "supply_cmd": sup, "exhaust_cmd": exh, "w": (sup - exh).astype(np.int8),
        "law": np.array([int(t.ctrl.law) for t in ctrl.ticks], np.int8),
        "air_in": np.zeros(n), "air_out": np.zeros(n)})


@pytest.mark.parametrize("valveset", [1, 2])
def test_zero_delay_over_the_bus_is_the_simulation_bit_for_bit(valveset, simulated, bench1):
    # Plant, then controller in the same period: the loop of simulate(); the frames' 0.5 um /
    # 1 Pa coding must not change a single command (the measurements carry no noise here).
    plant, ctrl, _ = closed_loop(bench1, 0, valveset)
    sim = simulated("III", valveset)
    run = as_run(bench1, plant, ctrl)
    assert np.array_equal(run.supply_cmd, sim.supply_cmd)
    assert np.array_equal(run.exhaust_cmd, sim.exhaust_cmd)
    assert np.array_equal(run.x1, sim.x1)
    assert ctrl.node.stats["trips"] == 0


@pytest.mark.parametrize("valveset", [1, 2])
def test_one_period_transport_delay_tracks_like_the_simulation(valveset, bench1, simulated):
    # Every frame used one period late (the worst case of two free-running 1 ms loops). Measured
    # (benchmark, 4.5 s): t_02 later by 0..2 ms; the end errors move within the 0.4 mm dead band
    # (where the piston stops inside it is not controlled); commands differ in ~60 of 4500 ticks.
    plant, ctrl, _ = closed_loop(bench1, 1, valveset)
    sim = simulated("III", valveset)
    bus, ref_steps = metrics.step_metrics(as_run(bench1, plant, ctrl)), metrics.step_metrics(sim)
    assert len(bus) == len(ref_steps) == 7
    diffs = np.count_nonzero(as_run(bench1, plant, ctrl).w != sim.w)
    assert 0 < diffs < 200  # it does differ (else this test would not test the delay)
    for b, s in zip(bus, ref_steps):
        if np.isnan(s.t_02):
            assert np.isnan(b.t_02) or b.t_02 > 0.3
            continue
        assert s.t_02 - 1e-9 <= b.t_02 <= s.t_02 + 0.003   # a delay never speeds it up
        assert b.end_error_mm < 0.4                          # inside the dead band
        assert b.overshoot_mm < s.overshoot_mm + 0.3
    assert ctrl.node.stats["trips"] == 0


@pytest.mark.parametrize("suffix", [".asc", ".blf", ".log"])
def test_log_round_trip(tmp_path, suffix, bench1):
    path = tmp_path / f"run{suffix}"
    log = cb.open_log(str(path))
    closed_loop(bench1[:300], 0, log=log)
    log.stop()
    msgs = replay.read_log(str(path))
    ids = [m.arbitration_id for m in msgs]
    # The controller endpoint logs what it receives (sensor, reference) and sends (valve, status).
    assert ids.count(0x100) == 300 and ids.count(0x101) == 300
    assert ids.count(0x110) == 30 and ids.count(0x180) == 30
    for m in msgs:
        assert len(m.data) == 8 and not m.is_extended_id
    valve = [m for m in msgs if m.arbitration_id == 0x101]
    # Timestamps survive at 1 us: tick k at k ms.
    assert [replay.t_ns(m.timestamp) for m in valve] == [k * 1_000_000 for k in range(300)]
    st, f = _core.can.decode_valve_cmd(bytes(valve[5].data))
    assert st == _core.can.DecodeStatus.OK and f.counter == 5


@pytest.mark.parametrize("suffix", [".asc", ".log"])
def test_replay_of_a_recorded_log_agrees(tmp_path, suffix, bench1):
    path = str(tmp_path / f"run{suffix}")
    log = cb.open_log(path)
    closed_loop(bench1[:1500], 1, log=log)
    log.stop()
    rep = replay.replay(replay.read_log(path))
    assert rep.commands == 1500
    assert rep.differences == 0, rep.text()
    assert sum(1 for c in rep.replayed if c.supply or c.exhaust) > 20  # it acted


def _tamper(msgs, t_index, new_supply, new_exhaust):
    """A copy of msgs with the valve command at tick t_index rewritten (valid CRC and counter)."""
    out = []
    for m in msgs:
        if m.arbitration_id == 0x101 and replay.t_ns(m.timestamp) == t_index * 1_000_000:
            _, f = _core.can.decode_valve_cmd(bytes(m.data))
            data = _core.can.encode(_core.can.ValveCmdFrame(new_supply, new_exhaust, f.counter))
            m = can.Message(arbitration_id=0x101, data=data, is_extended_id=False, timestamp=m.timestamp)
        out.append(m)
    return out


def test_replay_of_a_tampered_log_reports_the_differences(tmp_path, bench1):
    path = str(tmp_path / "run.asc")
    log = cb.open_log(path)
    closed_loop(bench1[:1500], 0, log=log)
    log.stop()
    msgs = replay.read_log(path)
    rep0 = replay.replay(msgs)
    k = next(i for i, c in enumerate(rep0.replayed) if c.supply)  # the first supply command
    tampered = _tamper(msgs, k, False, True)  # supply -> exhaust
    rep = replay.replay(tampered)
    assert rep.differences == 1
    assert rep.first_s == pytest.approx(k * 1e-3, abs=1e-6)
    assert (rep.examples[0].recorded, rep.examples[0].replayed) == ("exhaust", "supply")
    assert "1 differ" in rep.text()
    # A tampered sensor value changes what the node computes: reported too.
    out = []
    for m in msgs:
        if m.arbitration_id == 0x100 and 600_000_000 <= replay.t_ns(m.timestamp) < 620_000_000:
            _, f = _core.can.decode_sensor(bytes(m.data))
            m = can.Message(arbitration_id=0x100, is_extended_id=False, timestamp=m.timestamp,
                            data=_core.can.encode(_core.can.SensorFrame(f.x1_m + 3e-3, f.p_pa, f.counter)))
        out.append(m)
    rep = replay.replay(out)
    assert rep.differences > 0
    assert rep.first_s >= 0.6 - 1e-9


def test_real_time_python_loop_closes_the_loop(tmp_path, bench1):
    # The not-real-time Python loop on the virtual bus, 0.9 s: the first step (0 -> 16 mm at
    # 0.5 s) is reached; the loop overruns now and then, which the nodes tolerate.
    ref = bench1[:900].copy()
    ref[100:] = 16e-3  # step at 0.1 s
    buses = _buses(3)
    plant = cb.PlantBridge(valveset=1)
    ctrl = cb.ControllerBridge(valveset=1, sensor_timeout=0.02)
    tcu = cb.ReferenceSender(ref)
    eps = [cb.Endpoint(tcu, buses[0]), cb.Endpoint(plant, buses[1]), cb.Endpoint(ctrl, buses[2])]
    try:
        stats = cb.run(eps, until=lambda: tcu.done)
    finally:
        for b in buses:
            b.shutdown()
    # Every period of the 0.9 s is ticked or counted missed (the TCU advances by both), and the
    # loop did tick: a count of ticks alone (> 500) can fail on a loaded machine.
    assert stats.periods + stats.overruns >= ref.size
    assert stats.periods >= 90
    assert abs(plant.node.state[0] - 16e-3) < 0.5e-3
    assert len(tcu.status) > 30  # the TCU reads the status frames
    assert tcu.status[-1][1].enabled
    # The controller's last word was the shutdown frame: the plant holds both closed.
    assert not plant.node.command.supply and not plant.node.command.exhaust


def test_error_frames_become_bus_events():
    ctrl = cb.ControllerBridge(valveset=1)
    busoff = can.Message(arbitration_id=cb.CAN_ERR_BUSOFF, is_error_frame=True, data=bytes(8))
    passive = can.Message(arbitration_id=cb.CAN_ERR_CRTL, is_error_frame=True, data=bytes([0, 0x20, 0, 0, 0, 0, 0, 0]))
    assert cb.bus_event_of_error_frame(busoff) == _core.node.BusEvent.BUS_OFF
    assert cb.bus_event_of_error_frame(passive) == _core.node.BusEvent.ERROR_PASSIVE
    ctrl.receive(busoff, 0)
    t = ctrl.node.tick(1_000_000)
    assert t.active & _core.node.FAULT_BITS["CanBusOff"]


def test_bad_log_names_are_user_errors(tmp_path):
    with pytest.raises(ValueError, match=r"x\.xyz.*python-can writes \.asc, \.blf, \.csv, \.db, \.log, \.mf4, \.trc, \.txt"):
        cb.open_log(str(tmp_path / "x.xyz"))
    with pytest.raises(ValueError, match="x.db.*SizedRotatingLogger"):
        cb.open_log(str(tmp_path / "x.db"), max_bytes=1000)
    with pytest.raises(ValueError, match="no such file"):
        replay.read_log(str(tmp_path / "missing.asc"))
    with pytest.raises(ValueError, match="cannot open CAN bus"):
        cb.open_bus("no-such-interface", "x")


@pytest.mark.parametrize("duration", ["-1", "0", "nan", "inf", "soon"])
def test_bridge_refuses_a_non_positive_duration(duration, capsys):
    from clutchctl import cli
    assert cli.main(["bridge", "--node", "plant", "--interface", "virtual", "--duration", duration]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--duration" in err[0] and repr(duration) in err[0], err
    assert cli.main(["bridge", "--node", "tcu", "--interface", "virtual", "--repeats", "0"]) == 2


def test_bridge_on_udp_multicast_logs_its_channel_and_no_echoes(tmp_path, capsys):
    # python-can's udp_multicast hands every sender its own frames back; the bridge drops them.
    import os
    from clutchctl import cli, replay
    pid = os.getpid()
    group = f"239.{(pid >> 16) & 0xFF}.{(pid >> 8) & 0xFF}.{(pid + 1) & 0xFF}"
    path = tmp_path / "ctrl.log"
    assert cli.main(["bridge", "--node", "controller", "--interface", "udp_multicast", "--channel", group,
                     "--duration", "0.3", "--log", str(path)]) == 0
    assert "rx 0," in capsys.readouterr().out  # alone on the group: nothing but its own echoes came
    lines = path.read_text().split()
    assert lines and lines[1::4] == [group] * (len(lines) // 4)      # "(t) CHANNEL ID#DATA T"
    msgs = replay.read_log(str(path))
    assert msgs and not any(m.is_rx for m in msgs)
    assert msgs[0].channel == group


# ---- python-can's conventions: bus options and configuration, every writer, rotation, times --
def _bridge_cli(capsys, *argv):
    from clutchctl import cli
    rc = cli.main(["bridge", *argv])
    out, err = capsys.readouterr()
    return rc, out, err


def test_bridge_opens_the_bus_as_python_cans_tools_do(capsys, monkeypatch, tmp_path):
    # It took only --interface / --channel (default socketcan vcan0) and ignored CAN_INTERFACE
    # and python-can's configuration file.
    rc, out, err = _bridge_cli(capsys, "--node", "plant", "-i", "virtual", "-c", "short-names", "-b", "500000",
                               "--duration", "0.02")
    assert (rc, err) == (0, "") and out.startswith("bridge plant on virtual:short-names: "), out
    monkeypatch.setenv("CAN_INTERFACE", "virtual")
    monkeypatch.setenv("CAN_CHANNEL", "from-env")
    rc, out, err = _bridge_cli(capsys, "--node", "plant", "--duration", "0.02")
    assert (rc, err) == (0, "") and out.startswith("bridge plant on virtual:from-env: "), out
    monkeypatch.delenv("CAN_INTERFACE")
    monkeypatch.delenv("CAN_CHANNEL")
    monkeypatch.setenv("HOME", str(tmp_path))
    (tmp_path / ".canrc").write_text("[default]\ninterface = virtual\nchannel = from-canrc\n")
    rc, out, err = _bridge_cli(capsys, "--node", "tcu", "--duration", "0.02", "--bus-kwargs", "receive_own_messages=True")
    assert (rc, err) == (0, "") and out.startswith("bridge tcu on virtual:from-canrc: "), out
    (tmp_path / ".canrc").unlink()
    rc, out, err = _bridge_cli(capsys, "--node", "plant", "--duration", "0.02")
    assert rc == 2 and out == "" and err.count("\n") == 1 and "give -i/--interface" in err, err
    rc, out, err = _bridge_cli(capsys, "--node", "plant", "-i", "virtual", "--bus-kwargs", "oops")
    assert rc == 2 and "--bus-kwargs 'oops': expected KEY=VALUE" in err, err


@pytest.mark.parametrize("suffix", [".asc", ".blf", ".csv", ".db", ".log", ".mf4", ".trc", ".txt", ".asc.gz"])
def test_bridge_logs_in_every_python_can_format_with_wall_clock_times(tmp_path, capsys, suffix):
    # Logs were .asc / .blf / .log only, their times counting from 0 (1 January 1970 in the
    # ASC header).
    import time as _time
    path = tmp_path / f"run{suffix}"
    before = _time.time()
    rc, out, err = _bridge_cli(capsys, "--node", "controller", "--interface", "virtual", "--channel", f"fmt{suffix}",
                               "--duration", "0.05", "--log", str(path))
    after = _time.time()
    assert (rc, err) == (0, "") and f"log written to {path}" in out
    assert path.stat().st_size > 0
    if suffix == ".txt":  # python-can's Printer: no reader, the text says when
        assert _time.strftime("%Y") in path.read_text() or "Timestamp:" in path.read_text()
        return
    valve = [m for m in replay.read_log(str(path)) if m.arbitration_id == 0x101]
    assert len(valve) >= 5
    if suffix.startswith(".asc"):  # python-can's ASC reader counts from the header's date
        import gzip
        with (gzip.open(path, "rt") if suffix.endswith(".gz") else open(path)) as f:
            head = f.readline()
        assert head.startswith("date ") and _time.strftime("%b %d", _time.localtime(before)) in head, head
    else:  # the wall clock (BLF keeps its start at 1 ms)
        assert before - 0.01 <= valve[0].timestamp <= after + 0.01, (before, valve[0].timestamp, after)


def test_bridge_rotates_its_log_by_size(tmp_path, capsys):
    path = tmp_path / "run.log"
    rc, out, err = _bridge_cli(capsys, "--node", "controller", "--interface", "virtual", "--channel", "rotate",
                               "--duration", "0.3", "--log", str(path), "--file-size", "2000")
    assert (rc, err) == (0, "")
    files = sorted(tmp_path.glob("run*.log"))
    assert len(files) >= 3 and path in files, files
    assert f"log written to {path} (and {len(files) - 1} rotated files)" in out
    assert all(f.stat().st_size < 4000 for f in files)
    rx, tx = (int(x) for x in re.search(r"rx (\d+), tx (\d+)", out).groups())
    assert sum(len(replay.read_log(str(f))) for f in files) == rx + tx  # every frame, in one of them
    rc, _, err = _bridge_cli(capsys, "--node", "plant", "-i", "virtual", "--file-size", "100")
    assert rc == 2 and "give --log too" in err
