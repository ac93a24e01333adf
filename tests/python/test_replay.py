"""clutchctl replay LOG: the command line over recorded logs (exit 0 agree, 1 differ, 2 error)."""
import argparse
import json
import signal

import pytest

import can  # python-can>=4: a test dependency; missing, these tests fail instead of skipping

from clutchctl import canbridge as cb, replay, sequences
from clutchctl.cli import UserError


def _parser():
    ap = argparse.ArgumentParser(prog="clutchctl")
    sub = ap.add_subparsers(dest="cmd")
    replay.register_cli(sub)
    cb.register_cli(sub)
    return ap


def _record(path, n=800, valveset=1):
    ref = sequences.benchmark(repeats=1)[:n]
    buses = [can.Bus(interface="virtual", channel=f"replay-{path}") for _ in range(3)]
    log = cb.open_log(str(path))
    ctrl = cb.ControllerBridge(valveset=valveset)
    eps = [cb.Endpoint(cb.ReferenceSender(ref), buses[0]), cb.Endpoint(cb.PlantBridge(valveset=valveset), buses[1]),
           cb.Endpoint(ctrl, buses[2], log)]
    for k in range(n):
        cb.step_lockstep(eps, k * cb.PERIOD_NS)
    # The end of a run, as cb.run() and clutchd do it: the both-closed shutdown frame.
    sid, data = ctrl.node.shutdown_frame()
    log(cb.message(sid, data, n * 1e-3))
    log.stop()
    for b in buses:
        b.shutdown()


def test_cli_agrees_on_a_recorded_log(tmp_path, capsys):
    path = tmp_path / "run.blf"
    _record(path)
    args = _parser().parse_args(["replay", str(path)])
    assert args.fn(args) == 0
    out = capsys.readouterr().out
    assert "801 valve commands replayed: all agree" in out
    assert "shutdown" in out


def test_cli_reports_differences_with_another_controller(tmp_path, capsys):
    # Replaying valveset 1's log with valveset 2's controller (20 ms opening interval) differs.
    path = tmp_path / "run.asc"
    _record(path)
    args = _parser().parse_args(["replay", str(path), "--valveset", "2", "--json", "--examples", "2"])
    assert args.fn(args) == 1
    rep = json.loads(capsys.readouterr().out)
    assert rep["differences"] > 0
    assert len(rep["examples"]) == 2
    assert rep["first_s"] == rep["examples"][0]["t_s"]


def test_cli_errors_are_one_line_user_errors(tmp_path):
    args = _parser().parse_args(["replay", str(tmp_path / "nope.asc")])
    with pytest.raises(UserError, match="no such file"):
        args.fn(args)
    bad = tmp_path / "bad.toml"
    bad.write_text("[safety]\nsafe_state = \"open\"\n")
    _record(tmp_path / "r.asc", n=50)
    args = _parser().parse_args(["replay", str(tmp_path / "r.asc"), "--config", str(bad)])
    with pytest.raises(UserError, match=r"bad.toml:2: safety.safe_state"):
        args.fn(args)


@pytest.mark.parametrize("extra", [[], ["--json"]])
def test_replay_into_a_reader_that_went_away_is_quiet_not_an_input_error(tmp_path, into_closed_pipe, extra):
    # `clutchctl replay LOG | head` exited 2 with "error: [Errno 32] Broken pipe".
    path = tmp_path / "run.asc"
    _record(path, n=50)
    rc, err = into_closed_pipe("replay", str(path), *extra)
    assert (rc, err) == (128 + signal.SIGPIPE, "")


def test_a_log_without_valve_commands_is_ticked_every_ms(tmp_path):
    msgs = [m for m in replay.read_log(str(_write_log(tmp_path)))]
    rep = replay.replay([m for m in msgs if m.arbitration_id != 0x101])
    assert rep.ticked_every_ms and rep.commands == 0
    assert len(rep.replayed) == 300


def _foreign_log(path, ours=(), n=200, t0=1.0):
    """A log clutchctl did not write (python-can's writer) from t0 [s]: OBD and J1939 traffic on
    other IDs, and frames on the ``ours`` IDs of clutchctl (names of CanIds: "sensor", ...) whose
    bytes fail E2E (another tool's frames on the same IDs)."""
    ids = replay.node.CanIds()
    decoders = replay.ours_decoders(ids)
    frames = [(0x7E0, False, bytes([2, 1, 0x0C, 0, 0, 0, 0, 0])), (0x18FEF100, True, bytes(range(8)))]
    frames += [(getattr(ids, name), False, None) for name in ours]
    with can.Logger(str(path)) as log:
        for k in range(n):
            cid, ext, data = frames[k % len(frames)]
            if data is None:  # bytes that fail the ID's E2E check (a rare random pass is skipped)
                data = bytes((k * 37 + j * 11) % 256 for j in range(8))
                while decoders[cid](data)[0] == replay.canc.DecodeStatus.OK:
                    data = bytes([data[0] ^ 1]) + data[1:]
            log(can.Message(timestamp=t0 + k * 1e-3, arbitration_id=cid, is_extended_id=ext, data=data))
    return path


@pytest.mark.parametrize("ours", [(), ("sensor", "reference", "valve_cmd")])
def test_a_log_without_clutchctl_traffic_is_its_own_exit_and_one_line(tmp_path, capsys, ours):
    # Such logs ended with exit 0, "nothing to compare" (the code for "all agree"); with frames
    # on our IDs, 40 of them were "differing commands" with bad CRCs.
    path = _foreign_log(tmp_path / "foreign.asc", ours=ours)
    args = _parser().parse_args(["replay", str(path)])
    assert args.fn(args) == replay.EXIT_NO_TRAFFIC == 3
    out = capsys.readouterr().out
    not_ours = "120 frames on clutchctl's IDs fail E2E: not ours" if ours else "none on clutchctl's IDs"
    assert out == f"{path}: no clutchctl traffic in the log (200 frames, {not_ours}): nothing replayed\n"
    args = _parser().parse_args(["replay", str(path), "--json"])
    assert args.fn(args) == 3
    rep = json.loads(capsys.readouterr().out)
    assert (rep["clutchctl_frames"], rep["not_ours"], rep["commands"]) == (0, 120 if ours else 0, 0)


def test_frames_on_our_ids_that_fail_e2e_are_not_ours_not_differences(tmp_path):
    # Another tool's frames on the valve command ID were "differing commands" with bad CRCs.
    ours = replay.read_log(str(_write_log(tmp_path)))
    other = replay.read_log(str(_foreign_log(tmp_path / "other.asc", ours=("valve_cmd",), n=150, t0=0.0005)))
    rep = replay.replay(sorted(ours + other, key=lambda m: m.timestamp))
    assert (rep.commands, rep.differences, rep.not_ours) == (301, 0, 50)
    assert "50 frames not ours (on clutchctl's IDs, failing E2E)" in rep.text()


def test_the_replay_help_gives_every_exit_code(capsys):
    with pytest.raises(SystemExit):
        _parser().parse_args(["replay", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    for code in ("Exit 0: all agree", "1: they differ", "2: the log or the configuration cannot be used",
                 "3: the log holds no clutchctl traffic"):
        assert code in text, code


def _write_log(tmp_path):
    path = tmp_path / "full.log"
    _record(path, n=300)
    return path


def test_bus_run_rebuilds_the_signals(tmp_path):
    msgs = replay.read_log(str(_write_log(tmp_path)))
    run = replay.bus_run(msgs)
    assert len(run) == 300
    assert run.ref[0] == 0.0 and run.x1[0] == 0.0
    assert run.t[-1] == pytest.approx(0.299)
    # One sample per sensor frame, or a coarser grid holding the latest values.
    assert len(replay.bus_run(msgs, grid_s=None)) == 300
    coarse = replay.bus_run(msgs, grid_s=0.01)
    assert len(coarse) == 30 and coarse.x1[-1] == run.x1[-10]
    assert set(run.keys()) >= {"t", "ref", "x1", "p", "w", "supply_cmd", "exhaust_cmd", "law"}


@pytest.mark.parametrize("suffix", [".asc", ".blf", ".log"])
def test_an_empty_log_is_an_error_not_an_agreement(tmp_path, suffix):
    path = tmp_path / f"empty{suffix}"
    cb.open_log(str(path)).stop()  # a recording with no frame in it
    args = _parser().parse_args(["replay", str(path)])
    with pytest.raises(UserError, match=rf"empty{suffix}'?: no CAN frames in it"):
        args.fn(args)
    from clutchctl import cli
    assert cli.main(["replay", str(path)]) == 2


# ---------------------------------------------------------------------------------------------
# Issue 12 item 6: echoes on udp_multicast, every python-can log format, times from the start

def _udp_group():
    # A group and port of this process, so that parallel test runs on the machine do not meet.
    import os
    pid = os.getpid()
    return f"239.{(pid >> 16) & 0xFF}.{(pid >> 8) & 0xFF}.{pid & 0xFF}", 40000 + pid % 20000


def _record_udp(path, n=400, echoes=None):
    """The benchmark's first n ms over python-can's udp_multicast on loopback, where every
    bus object receives what it sends itself. echoes=False: the bridge before issue 12, which
    logged each of its frames twice (sent, and received back)."""
    import time
    group, port = _udp_group()
    buses = [can.Bus(interface="udp_multicast", channel=group, port=port) for _ in range(3)]
    log = cb.open_log(str(path))
    eps = [cb.Endpoint(cb.ReferenceSender(sequences.benchmark(repeats=1)[:n]), buses[0]),
           cb.Endpoint(cb.PlantBridge(), buses[1]),
           cb.Endpoint(cb.ControllerBridge(), buses[2], log, channel=group, echoes=echoes)]
    try:
        for k in range(n):
            cb.step_lockstep(eps, k * cb.PERIOD_NS)
            time.sleep(2e-4)  # loopback delivery is asynchronous: let the frames arrive
        time.sleep(0.05)
        for ep in eps:  # the last echoes
            cb._drain(ep, n * cb.PERIOD_NS, n * 1e-3, cb.RunStats())
    finally:
        log.stop()
        for b in buses:
            b.shutdown()
    return eps[2]


def _valve_frames(msgs):
    return [m for m in msgs if m.arbitration_id == 0x101]


def test_udp_multicast_bridge_log_holds_each_command_once_and_replays(tmp_path):
    path = tmp_path / "udp.asc"
    ctrl = _record_udp(path)
    assert ctrl.echoes and ctrl.echoes_skipped >= 400  # its valve commands and status frames came back
    msgs = replay.read_log(str(path))
    valves = _valve_frames(msgs)
    assert len(valves) == 400 and not any(m.is_rx for m in valves)
    rep = replay.replay(msgs)
    assert (rep.commands, rep.differences, rep.echoes_skipped) == (400, 0, 0)


def test_replay_skips_the_echoes_of_an_older_udp_multicast_log(tmp_path):
    path = tmp_path / "old.asc"
    _record_udp(path, echoes=False)
    msgs = replay.read_log(str(path))
    valves = _valve_frames(msgs)
    # Sent and echoed: twice as many valve frames as ticks (10850 for 5425 ticks in issue 12).
    assert len(valves) == 800 and sum(m.is_rx for m in valves) == 400
    rep = replay.replay(msgs)
    assert (rep.commands, rep.differences) == (400, 0)
    assert rep.echoes_skipped >= 400 and "echoed frames skipped" in rep.text()
    assert len(_valve_frames(replay.skip_echoes(msgs))) == 400


def test_skip_echoes_keeps_frames_of_others_and_direction_less_logs():
    tx = cb.message(0x101, b"\x01", 0.0, is_rx=False)
    echo = cb.message(0x101, b"\x01", 0.001, is_rx=True)
    other = cb.message(0x101, b"\x02", 0.001, is_rx=True)   # not what was sent
    again = cb.message(0x101, b"\x01", 0.002, is_rx=True)   # a second Rx: its Tx was matched
    assert replay.skip_echoes([tx, echo, other, again]) == [tx, other, again]
    rx_only = [echo, other, again]                          # candump -L: no directions
    assert replay.skip_echoes(rx_only) == rx_only


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    path = tmp_path_factory.mktemp("formats") / "run.blf"
    _record(path)
    msgs = replay.read_log(str(path))
    return msgs, replay.replay(msgs)


@pytest.mark.parametrize("name", ["run.asc", "run.csv", "run.db", "run.log", "run.mf4", "run.trc",
                                  "run.asc.gz", "run.log.gz"])
def test_every_python_can_format_replays_alike(tmp_path, recorded, name):
    msgs, ref = recorded
    path = tmp_path / name
    import time
    with can.Logger(str(path)) as log:
        for m in msgs:
            log(m)
        # python-can's SqliteWriter writes from a thread and drops what is queued at stop().
        deadline = time.monotonic() + 30
        while getattr(log, "num_frames", len(msgs)) < len(msgs) and time.monotonic() < deadline:
            time.sleep(0.05)
    rep = replay.replay(replay.read_log(str(path)))
    assert (rep.commands, rep.differences, rep.sensor_frames) == (ref.commands, 0, ref.sensor_frames)


def test_candump_under_any_name_and_times_from_the_log_start(tmp_path, recorded):
    msgs, ref = recorded
    t0 = 1765000000.0  # candump -L carries wall-clock times
    lines = [f"({t0 + m.timestamp:.6f}) vcan0 {m.arbitration_id:03X}#{bytes(m.data).hex().upper()}"
             for m in msgs]
    path = tmp_path / "candump-2026-12-15.txt"
    path.write_text("\n".join(lines) + "\n")
    rep = replay.replay(replay.read_log(str(path)), _core_config(2))
    assert rep.commands == ref.commands and rep.differences > 0
    assert 0 <= rep.first_s < 0.8   # from the first frame, not since 1970
    bad = tmp_path / "notes.txt"
    bad.write_text("not a CAN log\n")
    with pytest.raises(ValueError, match=r"not a log python-can reads \(\.asc, \.blf, \.csv"):
        replay.read_log(str(bad))


def _core_config(valveset):
    return cb.controller_config(valveset, "III")
