"""clutchctl monitor (docs/MONITOR.md): the decoding of the bus into what the page shows, the
command line's errors, and the page in a real browser: Playwright driving Debian's chromium
(/usr/bin/chromium, headless; Playwright's own browser download cannot work here) against the
monitor of a python-can virtual bus on which the controller node, the plant twin and a TCU run
(canbridge, about 1 ms in Python). The browser part needs chromium and playwright (the test
extra; .ci/run installs chromium through the Makefile): missing, it fails, not skips.
"""
import asyncio
import pathlib
import sys
import threading
import time

import numpy as np
import pytest

import can

from clutchctl import _core, canbridge as cb, cli, monitor, replay

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tools"))
import monitor_screenshot  # noqa: E402

C = _core.can
_channel = iter(range(10**6))


def _msg(can_id, data, t=0.0):
    return can.Message(timestamp=t, arbitration_id=can_id, data=data, is_extended_id=False)


def _sensor(x1, p, counter):
    f = C.SensorFrame()
    f.x1_m, f.p_pa, f.counter = x1, p, counter
    return C.encode(f)


# ---------------------------------------------------------------------------------------------
# What the page is given

def test_bus_state_decodes_counts_bad_frames_and_names_faults():
    s = monitor.BusState(keep_s=1.0, bitrate=500_000)
    ref = C.ReferenceFrame()
    ref.x1_ref_m, ref.enable = 7e-3, True
    s.feed(_msg(0x110, C.encode(ref), 0.0))
    for k in range(5):
        s.feed(_msg(0x100, _sensor(1e-3 * k, 2e5 + k, k), 1e-3 * k))
    v = C.ValveCmdFrame()
    v.supply = True
    s.feed(_msg(0x101, C.encode(v), 0.005))
    st = C.StatusFrame()
    st.faults = (1 << monitor.FAULTS["SensorE2E"]) | (1 << monitor.FAULTS["Overrun"])
    st.enabled = True
    s.feed(_msg(0x180, C.encode(st), 0.006))
    bad = bytearray(_sensor(2e-3, 2e5, 5))
    bad[3] ^= 0x40                                            # CRC no longer matches
    s.feed(_msg(0x100, bytes(bad), 0.007))
    s.feed(_msg(0x100, _sensor(2e-3, 2e5, 4), 0.008))         # the counter repeated
    s.feed(_msg(0x100, b"\x00\x01", 0.009))                   # too short
    s.feed(_msg(0x102, bytes(8), 0.009))                      # a SecOC authentication frame
    s.feed(_msg(0x333, bytes(8), 0.009))                      # not ours
    seq, rows, valves = s.since(0)
    assert [r[1] for r in rows[:5]] == pytest.approx([0, 1, 2, 3, 4])        # x1 [mm]
    assert all(r[2] == pytest.approx(7.0) for r in rows)                      # the target [mm]
    assert rows[4][3] == pytest.approx(2.00004)                                # p [bar]
    assert valves == [[0.005, 1, 0]]
    assert s.since(seq) == (seq, [], [])                                       # each row once
    snap = s.snapshot()
    assert snap["status"]["faults"] == ["SensorE2E", "Overrun"] and snap["status"]["enabled"]
    assert snap["faults_recent"] == ["Overrun", "SensorE2E"]
    assert snap["bad"] == {"sensor": {"BAD_CRC": 1, "COUNTER_REPEATED": 1, "BAD_DLC": 1}}
    assert snap["bad_total"] == 3 and snap["other"] == 1 and snap["secoc"]["sensor"] == 1
    assert snap["frames"] == 13 and snap["fps"] == 13
    assert snap["bus_load"] == pytest.approx((12 * (47 + 64) + 47 + 16) / 500_000)


def test_rows_older_than_the_window_are_dropped():
    s = monitor.BusState(keep_s=1.0)
    for k in range(30):
        s.feed(_msg(0x100, _sensor(1e-3, 2e5, k % 15), 0.125 * k))   # exact in binary
    _, rows, _ = s.since(0)
    assert [r[0] for r in rows] == [0.125 * k for k in range(21, 30)]   # 1 s before the newest, on


def test_a_bus_that_fails_is_shown_and_reopened():
    s, opened = monitor.BusState(), []

    class Failing:
        def recv(self, timeout):
            raise can.CanOperationError("the adapter went away")

        def shutdown(self):
            pass

    def open_bus():
        opened.append(1)
        if len(opened) == 1:
            raise OSError("no such device")
        return Failing()

    src = monitor.BusSource(s, monitor.Recorder(), open_bus, "test").start()
    t0 = time.monotonic()
    while len(opened) < 3 and time.monotonic() - t0 < 20:
        time.sleep(0.05)
    src.close()
    snap = s.snapshot()
    assert len(opened) >= 3 and not snap["connected"]
    assert snap["disconnects"] >= 1 and "went away" in snap["last_error"]


def test_a_log_is_played_at_its_speed(tmp_path):
    path = str(tmp_path / "run.asc")
    w = can.Logger(path)
    for k in range(200):   # 0.2 s of sensor frames
        w.on_message_received(_msg(0x100, _sensor(1e-3 * (k % 10), 2e5, k % 15), 1000.0 + 1e-3 * k))
    w.stop()
    s = monitor.BusState()
    src = monitor.LogSource(s, monitor.Recorder(), path, speed=0.5)   # 0.4 s of wall clock
    t0 = time.monotonic()
    src.start()
    while not s.snapshot()["ended"] and time.monotonic() - t0 < 30:   # at its end it waits for a seek
        time.sleep(0.01)
    took = time.monotonic() - t0
    src.close()
    _, rows, _ = s.since(0)
    assert len(rows) == 200 and s.snapshot()["ended"] and s.snapshot()["bad_total"] == 0
    assert rows[-1][0] == pytest.approx(0.199) and took >= 0.39      # paced, not as fast as it reads


@pytest.mark.parametrize("suffix", [".blf", ".mf4"])
def test_the_recorder_writes_what_replay_reads(tmp_path, suffix):
    rec = monitor.Recorder()
    path = str(tmp_path / f"rec{suffix}")
    rec.start(path)
    with pytest.raises(ValueError, match="already recording"):
        rec.start(path)
    sent = [_msg(0x100, _sensor(1e-3 * k, 2e5, k % 15), 100.0 + 1e-3 * k) for k in range(50)]
    for m in sent:
        rec.put(m)
    assert rec.stop() == (path, 50)
    back = replay.read_log(path)
    assert [bytes(m.data) for m in back] == [bytes(m.data) for m in sent]
    assert [m.arbitration_id for m in back] == [0x100] * 50
    with pytest.raises(ValueError, match="record to .blf or .mf4"):
        rec.start(str(tmp_path / "x.asc"))


# ---------------------------------------------------------------------------------------------
# The command line

@pytest.mark.parametrize("argv, text", [
    (["--simulate", "-i", "virtual"], "give one source"),
    (["no-such.blf"], "no-such.blf: no such file"),
    (["--speed", "2", "--simulate"], "--speed plays a LOG"),
    (["--simulate", "--record-dir", "/no/such/dir"], "not a directory"),
    (["--simulate", "--sequence", "nope"], "nope"),
    (["-i", "nosuch", "-c", "x"], "cannot open CAN bus interface='nosuch'"),
    (["--speed", "0", "x.blf"], "--speed must be above 0"),
    (["--simulate", "--controller", "V"], "V"),
])
def test_monitor_mistakes_are_one_line(argv, text, capsys):
    assert cli.main(["monitor", *argv]) == 2
    err = capsys.readouterr().err
    assert text in err and err.count("\n") == 1 and "Traceback" not in err, err


@pytest.mark.parametrize("how", ["options", "environment"])
def test_monitor_serves_a_live_bus_and_prints_its_address(how, capsys, monkeypatch):
    ch = f"cli-{next(_channel)}"
    if how == "options":
        argv = ["-i", "virtual", "-c", ch]
    else:   # python-can's convention: CAN_INTERFACE / CAN_CHANNEL where no option is given
        monkeypatch.setenv("CAN_INTERFACE", "virtual")
        monkeypatch.setenv("CAN_CHANNEL", ch)
        argv = []
    assert cli.main(["monitor", *argv, "--port", "0", "--duration", "1"]) == 0
    out = capsys.readouterr().out
    assert out.startswith(f"clutchctl monitor: virtual:{ch} on http://127.0.0.1:"), out


def test_monitor_without_its_extra_names_it(monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "aiohttp", None)  # import aiohttp -> ModuleNotFoundError
    assert cli.main(["monitor", "--simulate"]) == 2
    assert "pip install 'clutchctl[monitor]'" in capsys.readouterr().err


def test_monitor_says_when_its_port_is_taken(capsys):
    import socket
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    s.listen()
    try:
        assert cli.main(["monitor", "--simulate", "--port", str(s.getsockname()[1]), "--duration", "5"]) == 2
    finally:
        s.close()
    assert "cannot serve on 127.0.0.1:" in capsys.readouterr().err


# ---------------------------------------------------------------------------------------------
# The page in chromium

class Served(threading.Thread):
    """A Monitor served on a free port from an event loop of its own."""

    def __init__(self, mon):
        super().__init__(daemon=True)
        self.monitor, self.ready, self.stop_ev = mon, threading.Event(), None

    def run(self):
        self.loop = asyncio.new_event_loop()

        async def main():
            self.stop_ev = asyncio.Event()
            await monitor.serve(self.monitor, "127.0.0.1", 0, lambda url: self.ready.set(), self.stop_ev)
        self.loop.run_until_complete(main())
        self.loop.close()

    def __enter__(self):
        self.start()
        assert self.ready.wait(30), "the monitor did not start"
        return self

    def __exit__(self, *exc):
        if self.stop_ev is not None:
            self.loop.call_soon_threadsafe(self.stop_ev.set)
        self.join(20)


class Bench:
    """The controller node, the twin and a TCU (steps every 0.4 s between 2 and 12 mm) on a
    virtual channel at about 1 ms, and the monitor of that channel."""

    def __init__(self, tmp):
        self.channel = f"monitor-{next(_channel)}"
        self.stop_nodes = threading.Event()
        ref = np.repeat(np.tile([2e-3, 12e-3, 6e-3, 10e-3], 200), 400)
        self.buses = [can.Bus(interface="virtual", channel=self.channel) for _ in range(4)]
        self.eps = [cb.Endpoint(cb.ReferenceSender(ref), self.buses[0]),
                    cb.Endpoint(cb.PlantBridge(valveset=1), self.buses[1]),
                    cb.Endpoint(cb.ControllerBridge(valveset=1), self.buses[2])]
        self.state, self.rec = monitor.BusState(), monitor.Recorder()
        src = monitor.BusSource(self.state, self.rec,
                                lambda: can.Bus(interface="virtual", channel=self.channel), "test bench")
        self.monitor = monitor.Monitor(self.state, self.rec, src, record_dir=str(tmp))
        self.server = Served(self.monitor)
        self.nodes = threading.Thread(target=cb.run, args=(self.eps,), kwargs={"stop": self.stop_nodes}, daemon=True)

    def inject_bad_sensor_frames(self, n=20):
        """Sensor frames with a broken CRC from a fourth node: the controller rejects them
        (SensorE2E in its next status frame), the monitor counts them."""
        for k in range(n):
            bad = bytearray(_sensor(5e-3, 3e5, k % 15))
            bad[0] ^= 0xFF
            self.buses[3].send(_msg(0x100, bytes(bad), time.time()))
            time.sleep(0.001)

    def close(self):
        self.stop_nodes.set()
        self.nodes.join(10)
        self.server.__exit__()
        for b in self.buses:
            b.shutdown()


@pytest.fixture
def bench(tmp_path):
    b = Bench(tmp_path)
    b.nodes.start()
    b.server.__enter__()
    try:
        yield b
    finally:
        b.close()


def _rows_on_page(page):
    return page.evaluate("window.monitorState.rows.length")


def test_page_in_chromium_plots_live_values_shows_faults_records_and_exports(bench, tmp_path):
    with monitor_screenshot.browser() as browser:
        page = browser.new_page(viewport={"width": 1280, "height": 900}, accept_downloads=True)
        page.goto(bench.monitor.url)
        page.wait_for_function("window.monitorState && window.monitorState.rows.length > 500", timeout=60_000)
        page.wait_for_selector("#conn.ok", timeout=30_000)

        # The curves move: the plot's x range and data follow the bus.
        x_max = page.evaluate("window.monitorPlots.x.scales.x.max")
        n0 = _rows_on_page(page)
        page.wait_for_function(f"window.monitorState.rows.length > {n0 + 300}", timeout=60_000)
        page.wait_for_function(f"window.monitorPlots.x.scales.x.max > {x_max}", timeout=30_000)
        # Real values: the page's rows are the sensor frames the monitor decoded (x1, target and
        # p of the same frame time), and the clutch follows the TCU's steps.
        page_rows = page.evaluate("window.monitorState.rows.slice(-200)")
        _, srv_rows, _ = bench.state.since(0)
        by_t = {round(r[0], 6): r for r in srv_rows}
        matched = [r for r in page_rows if round(r[0], 6) in by_t]
        assert len(matched) >= 150
        for r in matched:   # [t, x1 mm, target mm or None, p bar]
            want = by_t[round(r[0], 6)]
            assert [v is None for v in r] == [v is None for v in want]
            assert [v for v in r if v is not None] == pytest.approx([v for v in want if v is not None])
        plotted = page.evaluate("window.monitorPlots.x.data")
        assert len(plotted[0]) > 100 and len(plotted) == 3
        x1 = [v for v in plotted[1] if v is not None]
        assert max(x1) > 4.0 and min(x1) < 3.5, (min(x1), max(x1))     # 2 mm <-> 12 mm steps
        targets = {round(v, 3) for v in plotted[2] if v is not None}
        assert targets & {2.0, 12.0, 6.0, 10.0}
        p = [v for v in page.evaluate("window.monitorPlots.p.data[1]") if v is not None]
        assert 1.0 < min(p) and max(p) < 15.0                          # absolute pressure [bar]
        valves = page.evaluate("window.monitorPlots.v.data")
        assert 1 in valves[1] and -1 in valves[2]                      # both valves opened
        assert page.inner_text("#status").count("III") >= 1

        # A fault on the bus shows its name: the monitor's own part (from the status frame
        # that names it reaching the monitor to the page showing it, measured in the browser by
        # a MutationObserver) within 200 ms, and the counter of bad frames counts the frames.
        # On a loaded machine one try can meet a stalled browser or event loop: the best of up
        # to three (each after the fault has gone inactive again) must be within 200 ms.
        page.evaluate("""() => { window.faultShown = null;
            new MutationObserver(() => { if (!window.faultShown &&
                document.querySelector('.fault.active[data-fault="SensorE2E"]')) window.faultShown = Date.now(); })
            .observe(document.getElementById('faults'), {subtree: true, childList: true, attributes: true}); }""")
        tries = []
        for _ in range(3):
            t_inject = time.time()
            bench.inject_bad_sensor_frames()
            page.wait_for_function("window.faultShown !== null", timeout=30_000)
            shown = page.evaluate("window.faultShown") / 1e3
            t_frame = bench.state.fault_fed_wall.get("SensorE2E")
            assert t_frame is not None and t_frame >= t_inject
            tries.append((shown - t_frame, shown - t_inject))
            if shown - t_frame <= 0.2:
                break
            page.wait_for_selector('.fault[data-fault="SensorE2E"]:not(.active)', timeout=30_000)
            page.evaluate("window.faultShown = null")
        print("\nSensorE2E on the page: " + ", ".join(f"{1e3 * a:.0f} ms after its status frame reached the "
                                                       f"monitor ({1e3 * b:.0f} ms after the injection)" for a, b in tries))
        assert min(a for a, _ in tries) <= 0.2, tries
        # Every bad frame counted (the counter reaches the page with a later update than the
        # fault's name, so wait for it rather than read it at once).
        page.wait_for_function("parseInt(document.querySelector('#bad-total').innerText) >= 20", timeout=30_000)

        # Pause freezes the plot while the data goes on.
        page.click("#pause")
        frozen = page.evaluate("window.monitorPlots.x.data[0].length && window.monitorPlots.x.data[0].slice(-1)[0]")
        page.wait_for_function(f"window.monitorState.rows.slice(-1)[0][0] > {frozen} + 0.5", timeout=30_000)
        assert page.evaluate("window.monitorPlots.x.data[0].slice(-1)[0]") == frozen
        page.click("#pause")
        page.select_option("#window", "60")
        page.click("#marker")
        assert "marker at" in page.inner_text("#msg")

        # Record with one click, stop with another: a BLF that clutchctl replay reads.
        page.click("#record")
        page.wait_for_selector("text=recording to", timeout=10_000)
        n1 = _rows_on_page(page)
        page.wait_for_function(f"window.monitorState.rows.length > {n1 + 500}", timeout=60_000)
        page.click("#record")
        page.wait_for_selector("text=recorded", timeout=10_000)
        blf = sorted(tmp_path.glob("monitor-*.blf"))
        assert len(blf) == 1
        rep = replay.replay(replay.read_log(str(blf[0])))
        assert rep.clutchctl_frames > 1000 and rep.commands > 300 and rep.sensor_frames > 300
        assert cli.main(["replay", str(blf[0])]) in (0, 1)   # read and compared (2, 3: not)

        # PNG export: a download of the three plots.
        with page.expect_download(timeout=30_000) as d:
            page.click("#png")
        png = tmp_path / "export.png"
        d.value.save_as(png)
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 10_000


def test_documented_screenshot_command_serves_the_simulated_loop(tmp_path):
    """tools/monitor_screenshot.py: `clutchctl monitor --simulate` in a subprocess, the page in
    chromium, a screenshot once the plot holds data (how docs/monitor.png is made)."""
    out = tmp_path / "monitor.png"
    info = monitor_screenshot.main([str(out), "--seconds", "3"])
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert info["rows"] > 1000 and info["source"].startswith("simulated")


def _write_log(path, seconds):
    """`seconds` of sensor frames at 1 ms, x1 = t [s] in mm (1 mm at 1 s), in a log."""
    w = can.Logger(path)
    for k in range(int(seconds * 1000)):
        w.on_message_received(_msg(0x100, _sensor(1e-6 * k, 2e5, k % 15), 500.0 + 1e-3 * k))
    w.stop()


def test_a_log_is_scrubbed_and_its_speed_changed_from_the_page(tmp_path):
    path = str(tmp_path / "run.blf")
    _write_log(path, 20.0)
    state, rec = monitor.BusState(), monitor.Recorder()
    src = monitor.LogSource(state, rec, path, speed=1.0)
    with Served(monitor.Monitor(state, rec, src)) as srv, monitor_screenshot.browser() as browser:
        page = browser.new_page()
        page.goto(srv.monitor.url)
        page.wait_for_selector("#logctl:not([hidden])", timeout=60_000)
        page.wait_for_function("window.monitorState.rows.length > 50", timeout=60_000)
        assert page.evaluate("window.monitorState.rows[0][0]") < 1.0
        # The slider to 15 s: the page starts over there, and x1 (= t in mm) says where it is.
        page.eval_on_selector("#scrub", "e => { e.value = 15; e.dispatchEvent(new Event('change')); }")
        page.wait_for_function("window.monitorState.rows.length > 20 && window.monitorState.rows[0][0] >= 14.99",
                               timeout=60_000)
        first = page.evaluate("window.monitorState.rows[0]")
        assert first[0] == pytest.approx(15.0, abs=2e-3) and first[1] == pytest.approx(15.0, abs=0.02)   # s, mm
        # x10: 2 s of the log in well under 2 s of wall clock.
        page.select_option("#speed", "10")
        t0, p0 = time.monotonic(), page.evaluate("window.monitorState.rows.slice(-1)[0][0]")
        page.wait_for_function(f"window.monitorState.rows.slice(-1)[0][0] > {p0 + 2.0}", timeout=60_000)
        assert time.monotonic() - t0 < 1.8 and src.speed == 10.0
        assert "log at" in page.inner_text("#msg")
