"""Real SocketCAN: clutchd and clutch-plant closing the loop over vcan0, a python-can TCU
talking to clutchd, the fail-safe when the plant stops, the SIGTERM path, and replay of the
recorded bus (tests/vm/socketcan_scenarios.py produces the artifacts, this file checks them).

Runs natively where vcan0 exists (a developer's Linux box: ``ip link add dev vcan0 type vcan;
ip link set vcan0 up``), else inside the tools/vm/vmrun guest (a stock Debian kernel under
QEMU). It is never skipped silently: without vcan0 and without a usable VM it FAILS, unless
CLUTCHCTL_SKIP_VM=1 says to skip it knowingly. The binaries come from CLUTCHCTL_BIN_DIR or
build/cpp/cpp/runtime (``make cpp``).

In the guest CPU-bound code runs ~20x slower on one emulated CPU, so every node runs with a
--time-scale there (N ms of wall clock per 1 ms period; the node logic still sees 1 ms
periods), calibrated in the guest before the scenarios: 8 when the machine is calm, more when
its cores are loaded (CLUTCHCTL_VCAN_TIME_SCALE overrides); no real-time latency is asserted. The guest
also stalls now and then (host scheduling: seen up to 100 ms of wall clock, 10-25 ms of node
time at scale 4). The checks that depend on timing measure such stalls and take them into
account: the overshoot envelope grows with the frame gaps measured in that step on the
recorded bus, and a sensor-timeout trip is accepted only when clutchd's newest sample really
was older than the timeout at a tick (its max_sensor_age_us), then it must recover.
"""
import json
import math
import os
import pathlib
import re
import subprocess
import sys
import time

import numpy as np
import pytest

import can  # noqa: F401 (python-can>=4 is a test dependency: missing, these tests fail, not skip)

import clutchctl  # noqa: E402
from clutchctl import _core, metrics, replay, sequences  # noqa: E402

# Alone, after the parallel tests (make py-test): the guest's timing checks are not for sharing
# the cores with other tests (tests/python/conftest.py).
pytestmark = pytest.mark.serial

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tools" / "vm"))
import can_available  # noqa: E402

SCENARIOS = ROOT / "tests" / "vm" / "socketcan_scenarios.py"
VM_CONFIG = ROOT / "tests" / "vm" / "clutch-vm.toml"
SENSOR_TIMEOUT = 20e-3  # [s] as in tests/vm/clutch-vm.toml
PERIOD = 1e-3
FAULT = _core.node.FAULT_BITS
# Paths the guest does not see from the host's read-only root (tmpfs there): shared explicitly.
_GUEST_HIDDEN = ("/tmp/", "/var/tmp/", "/run/", "/dev/shm/")


def _bin_dir() -> pathlib.Path:
    d = pathlib.Path(os.environ.get("CLUTCHCTL_BIN_DIR", ROOT / "build" / "cpp" / "cpp" / "runtime"))
    missing = [b for b in ("clutchd", "clutch-plant") if not (d / b).is_file()]
    if missing:
        pytest.fail(f"{', '.join(missing)} not found in {d}: build the C++ tree first (make cpp) or set "
                    "CLUTCHCTL_BIN_DIR", pytrace=False)
    return d


def _shares(paths):
    out = []
    for p in paths:
        p = os.path.realpath(str(p))
        if any((p + "/").startswith(h) for h in _GUEST_HIDDEN) and not (p + "/").startswith(str(ROOT) + "/"):
            out.append(p)
    return sorted(set(out))


def vcan_run(argv, what, out, bins, vm_timeout=1200):
    """Runs argv (a scenario script) where vcan0 is: natively if it is here, else in the
    tools/vm/vmrun guest with ROOT, out, the venv, the binaries and the extension shared; skips
    only on CLUTCHCTL_SKIP_VM=1, fails when neither is available or the run fails. Returns
    (CompletedProcess, native, elapsed [s])."""
    native = can_available.native_vcan("vcan0")
    t0 = time.monotonic()
    if native:
        r = subprocess.run(argv, cwd=ROOT, capture_output=True, text=True, timeout=300)
    else:
        if not can_available.vm_ready():
            pytest.fail("no vcan0 here and the QEMU runner is not set up: run `bash tools/vm/setup.sh` "
                        "(installs qemu, busybox-static, can-utils, a Debian kernel), or set "
                        "CLUTCHCTL_SKIP_VM=1 to skip these tests knowingly", pytrace=False)
        import clutchctl._core as core_mod
        shares = _shares([ROOT, out, sys.prefix, bins, pathlib.Path(core_mod.__file__).parent])
        vm = can_available.vmrun_argv(argv, timeout=vm_timeout, workdirs=[str(ROOT)] + shares)
        r = subprocess.run(vm, cwd=ROOT, capture_output=True, text=True, timeout=vm_timeout + 60)
    elapsed = time.monotonic() - t0
    if r.returncode != 0:
        pytest.fail(f"{what} failed ({'native' if native else 'VM'}, exit {r.returncode}):\n"
                    f"{r.stdout}\n{r.stderr}", pytrace=False)
    return r, native, elapsed


def skip_unless_vcan_or_vm():
    """The one way these tests are skipped: no vcan0 here and CLUTCHCTL_SKIP_VM=1."""
    if not can_available.native_vcan("vcan0") and os.environ.get("CLUTCHCTL_SKIP_VM") == "1":
        pytest.skip("no vcan0 here and CLUTCHCTL_SKIP_VM=1: SocketCAN tests skipped on request")


def time_scale_arg():
    """--time-scale of the scenarios: 1 natively, calibrated in the guest (CLUTCHCTL_VCAN_TIME_SCALE overrides)."""
    return os.environ.get("CLUTCHCTL_VCAN_TIME_SCALE", "1" if can_available.native_vcan("vcan0") else "auto")


@pytest.fixture(scope="module")
def artifacts(tmp_path_factory):
    skip_unless_vcan_or_vm()
    bins = _bin_dir()
    out = tmp_path_factory.mktemp("vcan")
    # In the guest the scale is calibrated there, now (socketcan_scenarios.calibrate: 8 when the
    # machine is calm, up to 64 when its cores are loaded); the run takes about 12 s of wall
    # clock per unit of scale plus the boot (measured), so the timeouts follow the largest one.
    argv = [sys.executable, str(SCENARIOS), "--bin-dir", str(bins), "--out", str(out),
            "--config", str(VM_CONFIG), "--time-scale", time_scale_arg()]
    r, native, elapsed = vcan_run(argv, "the SocketCAN scenarios", out, bins)
    m = re.search(r"^time scale (\d+)$", r.stdout, re.M)
    assert m, r.stdout
    scale = int(m.group(1))
    info = {"dir": out, "native": native, "scale": scale, "elapsed_s": elapsed, "stdout": r.stdout}
    (out / "run.json").write_text(json.dumps({k: str(v) for k, v in info.items()}), encoding="utf-8")
    return info


def _load(art, name):
    """The candump log in node time (wall time / time scale from the first reference frame) and
    the JSON files of one scenario."""
    d = art["dir"]
    msgs = replay.read_log(str(d / f"{name}.log"))
    refs = [m for m in msgs if m.arbitration_id == 0x110]
    assert refs, f"{name}: no reference frame on the bus"
    t0 = refs[0].timestamp
    for m in msgs:
        m.timestamp = t0 + (m.timestamp - t0) / art["scale"]
    js = {k: json.loads((d / f"{name}-{k}.json").read_text(encoding="utf-8"))
          for k in ("clutchd", "plant", "tcu") if (d / f"{name}-{k}.json").exists()}
    return msgs, t0, js


def _gaps(msgs, can_id, t_from=-math.inf, t_to=math.inf):
    """Largest interval [s] between consecutive frames of can_id with times in [t_from, t_to)."""
    ts = [m.timestamp for m in msgs if m.arbitration_id == can_id and t_from <= m.timestamp < t_to]
    return max((b - a for a, b in zip(ts, ts[1:])), default=0.0)


def _count(msgs, can_id, t_from=-math.inf, t_to=math.inf):
    return sum(1 for m in msgs if m.arbitration_id == can_id and t_from <= m.timestamp < t_to)


def _valves(msgs):
    out = []
    for m in msgs:
        if m.arbitration_id == 0x101:
            st, f = _core.can.decode_valve_cmd(bytes(m.data))
            assert st == _core.can.DecodeStatus.OK
            out.append((m.timestamp, f.supply, f.exhaust))
    return out


def _stall(msgs, t_from, t_to):
    """A step's stall [s] in its transient [t_from, t_to) on the bus, as extra dead time on the
    valve path: a period for every tick clutchd missed (it sends one valve frame per tick, so a
    missing frame is a missed tick: the plant ran that period on the previous command), plus how
    much longer than 1.5 periods the largest gap between the plant's sensor frames was (jitter
    up to half a period counts as one late tick). Missed ticks scattered through a step escape
    a largest-gap measure: seen under load, 12 missed ticks in a 16 mm step's transient with no
    gap over 5.8 ms, and the step 15 ms later than simulated (extra pulses)."""
    periods = round((t_to - t_from) / PERIOD)
    missed = max(0, periods - _count(msgs, 0x101, t_from, t_to))
    return PERIOD * missed + max(0.0, _gaps(msgs, 0x100, t_from, t_to) - 1.5 * PERIOD)


class _OvershootEnvelope:
    """The overshoot [mm] of step k of `ref` (1 ms samples, controller III, valveset I) in the
    envelope the simulation gives for 0 to D ms of extra dead time on the valve path, D = 3 ms
    (the loop's two transport periods plus one late tick) plus the stall rounded up to whole
    ms: the overshoot depends on when the last valve closes, far from monotonically (simulated
    at 7 mm: 0.26, 0.18, 0.36, 0.16, 0.76 mm for 0-4 ms of dead time). D is capped at the
    plant's longest dead time (28 periods with no valve delay): a longer stall gets no more
    allowance than that (seen under load: a 26 ms stall made the simulation raise)."""

    def __init__(self, ref):
        self.ref, self.sims = ref, {}

    def _sim(self, d_ms):
        if d_ms not in self.sims:
            self.sims[d_ms] = [m.overshoot_mm for m in metrics.step_metrics(
                clutchctl.simulate(self.ref, "III", 1, dead_time=d_ms * 1e-3))]
        return self.sims[d_ms]

    def __call__(self, k, stall):
        """(envelope [mm], D [ms]) of step k after a measured stall [s]."""
        d_max = min(28, 3 + math.ceil(stall * 1e3 - 1e-6))
        return max(self._sim(d)[k] for d in range(d_max + 1)), d_max


def test_closed_loop_over_vcan_tracks_like_the_simulation(artifacts):
    msgs, t0, js = _load(artifacts, "loop")
    ref = sequences.benchmark(repeats=1)
    bus = metrics.step_metrics(replay.bus_run(msgs, t0=t0, t_end=t0 + len(ref) * PERIOD - PERIOD))
    sim = metrics.step_metrics(clutchctl.simulate(ref, "III", 1))
    rows = []
    assert [round(s.ref_mm, 3) for s in bus] == [round(s.ref_mm, 3) for s in sim]
    # Valve openings from the frames themselves (a 1 ms grid over jittery frame times can miss
    # or merge one-tick pulses).
    v = _valves(msgs)
    openings = []
    for b in bus:
        w = [(s_, e_) for t, s_, e_ in v if t0 + b.t_start <= t < t0 + b.t_end]
        openings.append((sum(1 for a, c in zip(w, w[1:]) if c[0] and not a[0]),
                         sum(1 for a, c in zip(w, w[1:]) if c[1] and not a[1])))
    for b, s, (os_, oe) in zip(bus, sim, openings):
        rows.append(f"{s.ref_mm:5.1f} mm: t_04 {s.t_04:.3f}/{b.t_04:.3f} s, t_02 {s.t_02:.3f}/{b.t_02:.3f} s, "
                    f"end |e| {s.end_error_mm:.3f}/"
                    f"{b.end_error_mm:.3f} mm, overshoot {s.overshoot_mm:.3f}/{b.overshoot_mm:.3f} mm, "
                    f"openings {s.openings_supply}+{s.openings_exhaust}/{os_}+{oe}")
    # "Close": the in-process loop with every frame one period late (test_canbridge) moves t_02
    # by at most 2 ms and keeps every end error inside the 0.4 mm dead band. The bus adds the
    # 10 ms phase of the reference frames, scheduling jitter and stalls of the emulated machine.
    # A step's stall is measured in its transient (the first 150 ms) on the bus (_stall). So:
    # - time to the dead band (t_04, where the controller stops) within 5 ms plus the stall (a
    #   frozen plant delays the step that much; a tick clutchd missed holds a valve a period
    #   too long, which later pulses must correct; a random 0 or 1 period of delay at every
    #   tick, in-process, moved t_04 by at most 3 ms in 20 seeded runs);
    # - t_02 likewise, where the simulation settles inside 0.2 mm (end error below 0.15 mm: the
    #   engage-area steps of the paper's requirement). Elsewhere the position only grazes 0.2 mm
    #   on its way into the dead band, and a millisecond's difference in when the valve closes
    #   decides whether it gets there (seen at the release to 0 mm: never within 0.2 mm over the
    #   bus, end error 0.296 mm against 0.295 simulated, t_04 within 1 ms);
    # - end error below the dead band;
    # - overshoot: in the simulation's envelope for the step's stall (_OvershootEnvelope),
    #   plus 0.05 mm.
    envelope = _OvershootEnvelope(ref)
    checked = []
    for k, (b, s) in enumerate(zip(bus, sim)):
        if math.isnan(s.t_04):
            continue
        stall = _stall(msgs, t0 + b.t_start, t0 + min(b.t_end, b.t_start + 0.15))
        env, d_max = envelope(k, stall)
        checked.append((b, s, env, stall))
        rows[k] += f", stall {stall * 1e3:.1f} ms, envelope {env:.3f} mm (0-{d_max} ms)"
    print("\nsimulation / vcan (" + ("native" if artifacts["native"] else f"VM, time scale {artifacts['scale']}")
          + f", scenarios {artifacts['elapsed_s']:.1f} s):\n  " + "\n  ".join(rows))
    for b, s, env, stall in checked:
        assert abs(b.t_04 - s.t_04) <= 5e-3 + stall, rows
        if s.end_error_mm < 0.15:
            assert abs(b.t_02 - s.t_02) <= 5e-3 + stall, rows
        assert b.end_error_mm < 0.4, rows
        assert b.overshoot_mm <= env + 0.05, rows
    _assert_trips_explained(msgs, t0, len(ref) * PERIOD, js["clutchd"], artifacts["scale"])


# A recovery needs recovery_frames (10) good samples and a fresh reference (every 10 ms); the
# status frame that shows it comes every 10 ms [node s].
RECOVERY_S = 10 * PERIOD + 10e-3 + 10e-3


def _last_trip(msgs):
    """The node time of the status frame (0x180) where the daemon last went from enabled to not
    enabled with no enabled frame after it (a trip the run ended in), or None."""
    st = []
    for m in msgs:
        if m.arbitration_id == 0x180:
            status, f = _core.can.decode_status(bytes(m.data))
            if status == _core.can.DecodeStatus.OK:
                st.append((m.timestamp, f.enabled))
    last_on = max((i for i, (_, on) in enumerate(st) if on), default=None)
    if last_on is None or last_on + 1 >= len(st):
        return None
    return st[last_on + 1][0]


def _stalled(clutchd):
    """Whether clutchd's newest sensor sample was ever older than the timeout at a tick
    (max_sensor_age_us: bus silence, kernel delivery and its own lateness together)."""
    return clutchd["max_sensor_age_us"] * 1e-6 > SENSOR_TIMEOUT


def _assert_trips_explained(msgs, t0, duration, clutchd, scale=1):
    """No trip, unless the emulated machine stalled the data for longer than the sensor
    timeout: clutchd's newest sample was then really older than the timeout at a tick (the
    candump log alone does not show every such delay: once a trip came with no sensor gap over
    11.5 ms in the log, likely frames handed to clutchd's socket later than their receive
    stamps; not pinned down). Then the trip is
    the right answer: it must be the sensor timeout alone, rare, and clutchd must be back in
    control afterwards (one recovery per trip besides the start-up one)."""
    silence = _gaps(msgs, 0x100, t0, t0 + duration)  # longest sensor-frame silence on the bus
    age = clutchd["max_sensor_age_us"] * 1e-3
    if not _stalled(clutchd):
        assert clutchd["trips"] == 0, (f"a trip with the newest sample never older than {age:.1f} ms "
                                       f"(timeout {SENSOR_TIMEOUT * 1e3:g} ms)", clutchd)
        return
    print(f"\nemulator stall: newest sample up to {age:.1f} ms old at a tick (bus silent for up to "
          f"{silence * 1e3:.1f} ms): {clutchd['trips']} trip(s), {clutchd['recoveries']} recoveries")
    assert 1 <= clutchd["trips"] <= 2, clutchd
    assert set(clutchd["faults_ever"]) <= {"SensorTimeout", "ReferenceTimeout", "Overrun"}, clutchd
    if clutchd["recoveries"] == clutchd["trips"]:
        # One recovery short: the run may have ended in its last trip before a recovery could
        # complete (seen once). Then no status frame says enabled after it, and it began within
        # a recovery's time (and the daemon's lateness) of the TCU's last reference frame.
        t_trip = _last_trip(msgs)
        t_ref = max(m.timestamp for m in msgs if m.arbitration_id == 0x110)
        late = clutchd["lateness_us"]["max"] * 1e-6 / scale
        assert t_trip is not None and t_ref - t_trip <= RECOVERY_S + late, (t_trip, t_ref, late, clutchd)
    else:
        assert clutchd["recoveries"] == clutchd["trips"] + 1, clutchd


def _status_log(enabled_until, end=2.6):
    """Synthetic candump messages to `end` [node s]: status frames and references every 10 ms,
    the status enabled until `enabled_until` (None: never)."""
    out = []
    for k in range(int(round(end / 10e-3)) + 1):
        t = k * 10e-3
        f = _core.can.StatusFrame()
        f.enabled = enabled_until is not None and t <= enabled_until + 1e-9
        out.append(can.Message(timestamp=t, arbitration_id=0x180, data=_core.can.encode(f), is_extended_id=False))
        out.append(can.Message(timestamp=t, arbitration_id=0x110, data=bytes(8), is_extended_id=False))
    return out


def test_a_trip_the_run_ended_in_is_told_from_one_that_never_recovered():
    assert _last_trip(_status_log(2.58)) == pytest.approx(2.59)
    assert _last_trip(_status_log(None)) is None   # never enabled: no trip to tell
    assert _last_trip(_status_log(2.6)) is None    # enabled to the end
    stats = {"recoveries": 1, "trips": 1, "lateness_us": {"max": 500.0}, "max_sensor_age_us": 25e3,
             "faults_ever": ["SensorTimeout"]}
    _assert_trips_explained(_status_log(2.58), 0.0, 2.6, stats)   # too late to recover: explained
    with pytest.raises(AssertionError):
        _assert_trips_explained(_status_log(1.5), 0.0, 2.6, stats)  # stayed tripped for 1.1 s
    with pytest.raises(AssertionError):
        _assert_trips_explained(_status_log(2.58), 0.0, 2.6, dict(stats, recoveries=0))


def test_python_can_talks_to_clutchd(artifacts):
    _, _, js = _load(artifacts, "loop")
    tcu = js["tcu"]
    st = tcu["status"]
    # 4.5 s of status frames every 10 ms of the daemon's ticks, read by python-can: at least 80 %
    # of those the daemon sent while the TCU ran (on a loaded machine the daemon misses periods,
    # up to a third of them measured, and sends fewer).
    msgs, t0, _ = _load(artifacts, "loop")
    sent = _count(msgs, 0x180, t0, t0 + 4.5)
    assert sent >= 0.5 * 450, sent
    assert len(st) >= 0.8 * sent, (len(st), sent)
    assert tcu["bad_status"] == 0
    assert st[-1]["enabled"]
    assert all(s["controller_type"] == 3 for s in st)          # controller III, as configured
    assert any(s["law"] == 2 for s in st)                       # the global law acted
    assert not any(s["faults"] & FAULT["SensorE2E"] for s in st[50:])
    # No sensor timeout once running, unless the emulator stalled the data for that long.
    if not _stalled(js["clutchd"]):
        assert not any(s["faults"] & FAULT["SensorTimeout"] for s in st[50:])


def test_sigterm_sends_both_valves_closed_last(artifacts):
    msgs, _, js = _load(artifacts, "loop")
    v = _valves(msgs)
    assert any(s for _, s, _ in v) and any(e for _, _, e in v)  # the loop used both valves
    _, s, e = v[-1]
    assert not s and not e
    assert js["clutchd"]["shutdown_sent"] is True
    assert js["tcu"]["clutchd_rc"] == 0, js["tcu"]["clutchd_stderr"]


def _tries(art, name):
    """The kill scenario's tries as the scenario reported them (kill_scenario: tried again when
    the supply was closed at the kill)."""
    m = re.search(rf"^{name}: (\d+ tr\w+), premise", art["stdout"], re.M)
    return f"{name}: {m.group(1) if m else '? tries'}"


def test_failsafe_when_the_plant_stops(artifacts):
    msgs, _, js = _load(artifacts, "failsafe")
    sensors = [m.timestamp for m in msgs if m.arbitration_id == 0x100]
    last_sensor = sensors[-1]
    v = _valves(msgs)
    before = [(t, s, e) for t, s, e in v if t <= last_sensor]
    assert before[-1][1], "the supply valve should be open when the plant stops (see the scenario)"
    after = [(t, s, e) for t, s, e in v if t > last_sensor]
    assert after, "clutchd sent nothing after the plant stopped"
    # From the first both-closed frame after the timeout on, everything stays closed.
    open_after = [t for t, s, e in after if s or e]
    last_open = max(open_after) if open_after else last_sensor
    closed_from = min(t for t, s, e in after if t > last_open)
    delay = closed_from - last_sensor
    # The daemon stamps a frame with the tick that reads it (up to one period after it
    # arrived) and trips at the first tick more than the timeout later: timeout + 2 periods,
    # plus the scheduling jitter of the run (its largest wake-up lateness, in node time).
    jitter = js["clutchd"]["lateness_us"]["max"] * 1e-6 / artifacts["scale"]
    print(f"\n{_tries(artifacts, 'failsafe')}; valves closed {delay * 1e3:.2f} ms after the last sensor frame (timeout "
          f"{SENSOR_TIMEOUT * 1e3:g} ms, allowance {(SENSOR_TIMEOUT + 2 * PERIOD + jitter) * 1e3:.2f} ms)")
    assert delay <= SENSOR_TIMEOUT + 2 * PERIOD + jitter
    assert len(after) - len(open_after) > 50  # and it keeps sending the safe command
    sts = [s for s in js["tcu"]["status"]]
    assert any(s["faults"] & FAULT["SensorTimeout"] for s in sts)
    assert not sts[-1]["enabled"]
    assert js["clutchd"]["trips"] >= 1 and "SensorTimeout" in js["clutchd"]["faults_ever"]


def test_sigkill_and_restart_of_clutchd(artifacts):
    """clutchd SIGKILLed 10 ms after it opened the supply (docs/SAFETY.md, fault matrix R3): the twin's valve
    driver drops the dead daemon's last command (supply open) within its valve timeout; a new
    clutchd starts safe, takes over and reaches the target."""
    msgs, t0, js = _load(artifacts, "restart")
    scale = artifacts["scale"]
    # The kill and the restart from the scenario's own wall clock (the log's, in the guest),
    # in the log's node time: t0 + (wall - t0) / scale.
    t_kill = t0 + (js["tcu"]["killed_wall"] - t0) / scale
    t_restart = t0 + (js["tcu"]["clutchd_restarted_wall"] - t0) / scale
    valves = [m for m in msgs if m.arbitration_id == 0x101]
    last_m = [m for m in valves if m.timestamp <= t_kill + PERIOD][-1]   # the dead daemon's last
    t_last = last_m.timestamp
    t_new = next(m.timestamp for m in valves if m.timestamp >= t_restart)
    st, last = _core.can.decode_valve_cmd(bytes(last_m.data))
    assert st == _core.can.DecodeStatus.OK and last.supply, "the supply valve should be open at the kill"
    # The twin (valveset 1, ideal valves) keeps its air x3 = p V(x1) constant once both valves
    # are closed, and supplies R T0 Umax dt (~1.4 J) per period while the supply is open.
    model = _core.valveset_model(1)
    x3 = []
    for m in msgs:
        if m.arbitration_id == 0x100 and t_last <= m.timestamp < t_new:
            status, f = _core.can.decode_sensor(bytes(m.data))
            assert status == _core.can.DecodeStatus.OK
            x3.append((m.timestamp, f.p_pa * model.V(f.x1_m)))
    t_drop = next(t for (ta, a), (t, b) in zip(x3, x3[1:]) if b - a < 0.2)
    plant_late = js["plant"]["lateness_us"]["max"] * 1e-6 / scale
    bound = 5e-3 + 2 * PERIOD + plant_late  # the valve timeout (clutch-plant's default 5 ms)
    second = json.loads((artifacts["dir"] / "restart-clutchd2.json").read_text(encoding="utf-8"))
    # The new daemon: safe (both closed) at first, then acting: the first valve frame that opens
    # a valve after its start.
    after = [(t, s_, e_) for t, s_, e_ in _valves(msgs) if t >= t_new]
    t_act = next(t for t, s_, e_ in after if s_ or e_)
    ctrl_late = second["lateness_us"]["max"] * 1e-6 / scale
    # recovery_frames (10) good samples and a reference (every 10 ms), one counter resync of
    # the twin (the new daemon's counter starts at 0), 2 periods of transport, the lateness.
    rec_bound = 10 * PERIOD + 10e-3 + 3 * PERIOD + ctrl_late
    last_sensor = [m for m in msgs if m.arbitration_id == 0x100][-1]
    status, f = _core.can.decode_sensor(bytes(last_sensor.data))
    print(f"\n{_tries(artifacts, 'restart')}; clutchd SIGKILL: the twin dropped its command {(t_drop - t_last) * 1e3:.2f} ms after the last frame "
          f"(bound {bound * 1e3:.2f} ms); the restarted daemon acted {(t_act - t_new) * 1e3:.2f} ms after its first "
          f"frame (bound {rec_bound * 1e3:.2f} ms); end position {f.x1_m * 1e3:.3f} mm (target 16 mm)")
    assert t_drop - t_last <= bound
    assert t_act - t_new <= rec_bound
    assert abs(f.x1_m - 16e-3) < 0.4e-3
    assert js["tcu"]["clutchd_rc"] == 0, js["tcu"]["clutchd_stderr"]
    _assert_trips_explained(msgs, t_new, 2.5 - (t_new - t0), second, artifacts["scale"])


def test_replay_of_the_vcan_log(artifacts):
    # candump carries the kernel's receive times, not the ticks at which clutchd read the
    # frames: a sensor frame that arrived between clutchd's read and its send is replayed one
    # tick early. Such races must stay rare.
    msgs, _, _ = _load(artifacts, "loop")
    cfg = _core.node.load_config(str(VM_CONFIG))
    rep = replay.replay(msgs, cfg)
    print(f"\nreplay of the vcan log: {rep.text()}")
    # Most of the daemon's commands replayed (one per tick it ran; a loaded machine misses some).
    assert rep.commands >= 0.9 * _count(msgs, 0x101) and rep.commands > 2000, rep.text()
    assert rep.differences <= 0.01 * rep.commands, rep.text()


def test_controller_iv_over_vcan_with_its_saved_load_estimate(artifacts):
    """clutchd with controller IV: the status says IV, the load estimate frame (0x181) comes
    with every status frame, it started from the saved estimate and saved it again at SIGTERM,
    and it ends on the last target."""
    msgs, t0, js = _load(artifacts, "iv")
    tcu = js["tcu"]
    assert tcu["clutchd_rc"] == 0, tcu["clutchd_stderr"]
    assert "controller IV starts from the saved load estimate" in tcu["clutchd_stderr"], tcu["clutchd_stderr"]
    assert "controller IV's load estimate saved to" in tcu["clutchd_stderr"], tcu["clutchd_stderr"]
    st = tcu["status"]
    n_sent = _count(msgs, 0x180)
    assert len(st) >= 0.8 * n_sent and n_sent >= 0.5 * 260 and all(s["controller_type"] == 4 for s in st)
    loads = []
    for m in msgs:
        if m.arbitration_id == _core.can.LOAD_ESTIMATE_ID:
            status, f = _core.can.decode_load_estimate(bytes(m.data))
            assert status == _core.can.DecodeStatus.OK
            loads.append(f)
    n_status = sum(1 for m in msgs if m.arbitration_id == 0x180)
    assert abs(len(loads) - n_status) <= 1 and len(loads) >= 0.5 * 260
    assert all(b.counter == _core.can.next_counter(a.counter) for a, b in zip(loads, loads[1:]))
    assert loads[0].updates >= 5 and abs(loads[0].Kl_n - 4200.0) <= 4.0  # the restored estimate
    saved = {}
    for line in (artifacts["dir"] / "iv-state.toml").read_text(encoding="utf-8").splitlines():
        line = line.split("#", 1)[0].strip()
        if line:
            k, v = (x.strip() for x in line.split("=", 1))
            saved[k] = float(v)
    assert saved["updates"] >= 5
    assert abs(saved["Kl"] - loads[-1].Kl_n) <= 4.0
    # On target at the end (IV's coarse tolerance is 0.3 mm; the fine one 0.05 mm at 5 mm).
    last = [m for m in msgs if m.arbitration_id == 0x100][-1]
    status, f = _core.can.decode_sensor(bytes(last.data))
    assert status == _core.can.DecodeStatus.OK
    print(f"\nIV over vcan: {len(loads)} load estimate frames, end position {f.x1_m * 1e3:.3f} mm (target 5 mm), "
          f"estimate Kl {loads[-1].Kl_n:g} N, {loads[-1].updates} rest points")
    assert abs(f.x1_m - 5e-3) < 0.4e-3
    _assert_trips_explained(msgs, t0, 2.6, js["clutchd"], artifacts["scale"])


def test_secoc_closed_loop_and_a_forged_sender_over_vcan(artifacts):
    """SecOC (docs/SAFETY.md): clutchd and clutch-plant with one key, a signing TCU, and from
    0.4 to 1.0 s a forger without the key on the sensor ID (made-up MACs, and genuine pairs
    replayed 100 ms late). Every frame the two nodes sent verifies with an independent CMAC
    (Python's `cryptography`); every forged or replayed frame is refused and counted; the forged
    0 mm never drives the piston (it would have opened the supply to the end stop); after the
    forger stops the loop is on target."""
    sys.path.insert(0, str(ROOT / "tests" / "vm"))
    import secoc_frames as sf
    msgs, t0, js = _load(artifacts, "secoc")
    key = bytes.fromhex((artifacts["dir"] / "secoc-key.hex").read_text().strip())
    tcu, ctl, plant = js["tcu"], js["clutchd"], js["plant"]
    assert tcu["clutchd_rc"] == 0 and tcu["plant_rc"] == 0, (tcu["clutchd_stderr"], tcu["plant_stderr"])
    assert ctl["secoc"] is True and plant["secoc"] is True
    forged, replayed = tcu["forger"]["forged"], tcu["forger"]["replayed"]
    assert forged >= 20 and replayed >= 20, tcu["forger"]
    # The genuine streams verify frame by frame in Python; the forger's pairs on 0x100 fail.
    # The receivers' start reference, as the nodes take it: the wall clock in ms - 2^31.
    ref0 = int(tcu["wall_start"] * 1000) - (1 << 31)
    v_ok, v_bad, _ = sf.verify_log(key, msgs, sf.VALVE_CMD_ID, ref0)
    r_ok, r_bad, _ = sf.verify_log(key, msgs, sf.REFERENCE_ID, ref0)
    s_ok, s_bad, s_unsure = sf.verify_log(key, msgs, sf.SENSOR_ID, ref0)
    n_valve = sum(1 for m in msgs if m.arbitration_id == sf.VALVE_CMD_ID)
    print(f"\nSecOC over vcan: valve {v_ok}/{n_valve} verified, reference {r_ok} (+{r_bad} failed), sensor {s_ok} "
          f"(+{s_bad} failed, {s_unsure} unsure; forger sent {forged} forged and {replayed} replayed pairs); clutchd authenticated "
          f"{ctl['secoc_authenticated']}, refused {ctl['secoc_bad_mac']} bad MAC, {ctl['secoc_replayed']} replayed, "
          f"{ctl['secoc_unpaired']} unpaired; {ctl['trips']} trips; plant authenticated "
          f"{plant['secoc_authenticated']}, refused {plant['secoc_refused']}")
    # Every complete pair in the log verifies. candump in the loaded guest drops frames (seen: a
    # fifth of them), so the counts are bounded from below only.
    n_ref = sum(1 for m in msgs if m.arbitration_id == sf.REFERENCE_ID)
    assert v_bad == 0 and v_ok >= n_valve // 2 and v_ok > 300
    assert r_bad == 0 and r_ok >= n_ref // 2 and r_ok > 20
    # Sensor: the plant's pairs verify; the forger's fail (a forged frame between a genuine one
    # and its authentication frame spoils that pair too).
    assert s_ok > 300 and s_bad + s_unsure > 0  # candump drops the forger's frames as well
    # What the nodes counted (every frame, not candump's sample): clutchd took the plant's
    # sensor frames, the plant took every command clutchd sent.
    assert ctl["secoc_authenticated"] >= 0.8 * plant["ticks"], (ctl, plant)
    # clutchd: every forged and replayed pair refused (each refuses its own authentication frame
    # or, interleaved with a genuine pair, the data frame it displaced: at least one per pair).
    refused = ctl["secoc_bad_mac"] + ctl["secoc_replayed"] + ctl["secoc_unpaired"]
    assert refused >= forged + replayed, ctl
    assert ctl["secoc_replayed"] >= 1 and ctl["secoc_bad_mac"] >= forged // 2, ctl
    assert plant["secoc_refused"] == 0 and plant["secoc_authenticated"] >= v_ok - 2, plant
    # The genuine position (frames whose authentication verifies) never ran off towards the end
    # stop while the forger claimed 0 mm, and the 5 mm step after it was reached.
    genuine = []
    held = None
    last = ref0
    for m in msgs:
        if m.arbitration_id == sf.SENSOR_ID:
            held = (m.timestamp, bytes(m.data))
        elif m.arbitration_id == sf.AUTH_ID[sf.SENSOR_ID] and held is not None:
            a = bytes(m.data)
            fv = sf.reconstruct(last, int.from_bytes(a[:4], "little"))
            if sf.tag(key, sf.DATA_ID[sf.SENSOR_ID], held[1], fv)[:4] == a[4:]:
                last = fv
                st, f = _core.can.decode_sensor(held[1])
                assert st == _core.can.DecodeStatus.OK
                genuine.append((held[0] - t0, f.x1_m))
            held = None
    # Below 11 mm throughout (the forged 0 mm would open the supply and take the piston to the
    # end stop, 25 mm), except after a stall of the emulated machine: a twin that stalled with
    # the supply in force integrates the stalled periods with it, as a real piston would move on
    # (seen: a 13 ms stall in the 10 mm stroke, 11.49 mm; a 28 ms stall in the stroke back to
    # 10 mm after a reference timeout's trip, 11.05 mm). A reading at or above 11 mm must then
    # lie in the simulation's overshoot envelope of the 10 mm step for the stall measured on
    # the bus in the 150 ms before it (the loop test's allowance: _stall, _OvershootEnvelope);
    # with no stall there, the bound is 11 mm.
    ref = np.repeat(np.asarray(tcu["reference"]), 10)  # the TCU's 10 ms samples at 1 ms
    k10 = next(i for i, m in enumerate(metrics.step_metrics(clutchctl.simulate(ref, "III", 1)))
               if abs(m.ref_mm - 10.0) < 1e-6)
    envelope = _OvershootEnvelope(ref)
    high = []
    for t, x in genuine:
        if x < 11e-3:
            continue
        stall = _stall(msgs, t0 + t - 0.15, t0 + t)
        bound = 11e-3
        if stall > 0:
            env, d_max = envelope(k10, stall)
            bound = max(11e-3, 10e-3 + (env + 0.05) * 1e-3)
        high.append((round(t, 4), x, round(stall * 1e3, 1), bound))
    if high:
        print(f"at or above 11 mm after stalls (t [s], x1 [m], stall [ms], bound [m]): {high[:5]}")
    assert all(x < bound for _, x, _, bound in high), high
    assert abs(genuine[-1][1] - 5e-3) < 0.4e-3, genuine[-1]
    # Refused frames count as E2E rejections; the loaded guest adds timeouts and overruns.
    assert set(ctl["faults_ever"]) <= {"SensorE2E", "ReferenceE2E", "SensorTimeout", "ReferenceTimeout", "Overrun"}, ctl
