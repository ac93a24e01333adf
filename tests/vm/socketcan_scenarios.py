#!/usr/bin/env python3
"""Real-SocketCAN scenarios: clutchd and clutch-plant on a vcan interface, a python-can TCU,
candump recording the bus. Produces artifacts only (logs, JSON); the checks are in
tests/python/test_socketcan_vm.py, which runs this natively where vcan0 exists and inside the
tools/vm/vmrun guest elsewhere.

    socketcan_scenarios.py --bin-dir build/cpp/cpp/runtime --out DIR [--iface vcan0]

Scenarios (each writes DIR/<name>.log (candump -L), <name>-clutchd.json, <name>-plant.json,
<name>-tcu.json):
  loop      the benchmark (4.5 s) as reference frames every 10 ms from python-can; then SIGTERM
  failsafe  0 mm, then 16 mm at 0.5 s; once the supply has been open 5 ms for it (and still is)
            the plant is killed (SIGKILL); the reference goes on to 2 s, then SIGTERM
  restart   0 mm, then 16 mm at 0.5 s; once the supply has been open 10 ms (and still is)
            clutchd is killed (SIGKILL), a new clutchd starts 280 ms later
            (restart-clutchd2.json); to 2.5 s, then SIGTERM
  (both tried again, up to 3 times, when the log shows the supply closed at the kill after
  all: kill_scenario)
  iv        controller IV (the same configuration with type = "IV"), started from a saved load
            estimate (DIR/iv-state.toml, written here first): 0, 10 mm at 0.2 s, 5 mm at 1.4 s,
            to 2.6 s, then SIGTERM (clutchd saves the estimate again); DIR/iv.toml is its config
  secoc     SecOC: clutchd and clutch-plant with one key (a root-only file), the TCU signing its
            references (tests/vm/secoc_frames.py); 0, 10 mm at 0.2 s, 5 mm at 1.2 s, to 2 s;
            from 0.4 to 1.0 s a forger without the key sends, every 3 ms, either a sensor frame
            (correct CRC, counter = genuine + 1, 0 mm) with a made-up MAC or a genuine sensor
            pair recorded 100 ms before (a replay); DIR/secoc-key.hex is the (test) key
Timing: in the TCG guest CPU-bound code runs ~20x slower on one emulated CPU; --time-scale N
stretches every node's period to N ms of wall clock (the node logic sees 1 ms periods), so the
loop keeps up there; --time-scale auto measures the scale this machine needs now (calibrate()). The log's timestamps are wall clock. No real-time latency is asserted from
these runs (the JSON files carry what was measured).
"""
from __future__ import annotations

import argparse
import json
import os
import shutil
import signal
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
CONFIG = os.path.join(HERE, "clutch-vm.toml")


def start(argv, out_path=None):
    out = open(out_path, "wb") if out_path else subprocess.DEVNULL
    return subprocess.Popen(argv, stdout=out, stderr=subprocess.PIPE)


def stop(p, sig=signal.SIGTERM, timeout=10.0):
    if p.poll() is None:
        p.send_signal(sig)
    try:
        p.wait(timeout)
    except subprocess.TimeoutExpired:
        p.kill()
        p.wait()
    err = p.stderr.read().decode(errors="replace") if p.stderr else ""
    return p.returncode, err


def tcu(iface, reference, period_s=0.01, key=None):
    """Sends reference (positions [m] at period_s) as reference frames, reads the status; with
    a SecOC key each frame is followed by its authentication frame."""
    import can
    from clutchctl import canbridge as cb
    bus = can.Bus(interface="socketcan", channel=iface,
                  can_filters=[{"can_id": 0x180, "can_mask": 0x7FF, "extended": False}])
    sender = cb.ReferenceSender(reference, every=1)
    if key is not None:
        import secoc_frames as sf
        plain_tick = sender.tick
        fv = [int(time.time() * 1000)]  # the wall clock in ms, as clutchd and clutch-plant

        def signed_tick(now_ns, periods=1):
            out = []
            for can_id, data in plain_tick(now_ns, periods):
                out += [(can_id, data), (sf.AUTH_ID[can_id], sf.auth_frame(key, can_id, data, fv[0]))]
                fv[0] += 1
            return out
        sender.tick = signed_tick
    try:
        # Bounded: a TCU starved of CPU must not hang the test (it then fails on the data).
        stats = cb.run([cb.Endpoint(sender, bus)], 3.0 * len(reference) * period_s + 5.0,
                       until=lambda: sender.done, period_ns=int(period_s * 1e9))
    finally:
        bus.shutdown()
    return sender, stats


def wait_for(iface, can_id, timeout_s):
    """Blocks until a frame of can_id is on the bus; returns False after timeout_s [s, wall
    clock]. The scenarios are timed from such events, not from the wall clock: on a loaded
    machine a process starts late by an unknown amount."""
    import can
    bus = can.Bus(interface="socketcan", channel=iface,
                  can_filters=[{"can_id": can_id, "can_mask": 0x7FF, "extended": False}])
    try:
        end = time.time() + timeout_s
        while time.time() < end:
            m = bus.recv(timeout=0.05)
            if m is not None:
                return True
        return False
    finally:
        bus.shutdown()


def kill_while_supply_open(iface, proc, after_s, timeout_s):
    """SIGKILLs proc while clutchd's supply valve is open: once the newest valve frame on the
    bus has said supply = 1 for after_s [s, wall clock] (by this watcher's clock), and only if
    the newest frame still says so at the kill; an opening that closed first re-arms it for the
    next one. Returns the wall time of the kill, or None after timeout_s.

    Why the newest frame: the guest's Python sees a frame late (measured: 136 ms of node time
    at time scale 8), and the frame it reads first is the oldest queued one; killing a fixed
    time after *that* found the opening long closed (controller III pulses the supply near the
    target). A raw socket of the standard library (no python-can), drained to its newest frame
    before every decision, keeps the watcher's own latency to a few statements."""
    import socket
    import struct
    from clutchctl import _core
    fmt = "=IB3x8s"  # struct can_frame
    sock = socket.socket(socket.AF_CAN, socket.SOCK_RAW, socket.CAN_RAW)
    sock.setsockopt(socket.SOL_CAN_RAW, socket.CAN_RAW_FILTER, struct.pack("=II", 0x101, 0x7FF))
    sock.bind((iface,))
    try:
        end = time.time() + timeout_s
        armed = None
        while time.time() < end:
            sock.settimeout(0.05)
            try:
                frame = sock.recv(16)
            except socket.timeout:
                continue
            sock.setblocking(False)
            while True:  # to the newest queued frame
                try:
                    frame = sock.recv(16)
                except BlockingIOError:
                    break
            _, dlc, data = struct.unpack(fmt, frame)
            st, f = _core.can.decode_valve_cmd(bytes(data[:dlc]))
            if st != _core.can.DecodeStatus.OK or not f.supply:
                armed = None
                continue
            now = time.time()
            if armed is None:
                armed = now
            if now - armed >= after_s:
                proc.kill()
                return now
        return None
    finally:
        sock.close()


def log_frames(log, can_id):
    """(wall time [s], data hex) of every frame of can_id (3 hex digits) in candump log `log`
    (-L format), in order."""
    head = f"{can_id:03X}#"
    with open(log) as f:
        for line in f:
            parts = line.split()
            if len(parts) >= 3 and parts[2].startswith(head):
                yield float(parts[0].strip("()")), parts[2][len(head):]


def supply_open_at(log, t_wall):
    """Whether the last valve frame in candump log `log` (-L format) at or before t_wall [s,
    wall clock] had the supply open (the kill scenarios' premise, checked again by the tests)."""
    from clutchctl import _core
    last = None
    for t, data in log_frames(log, 0x101):
        if t > t_wall:
            break
        last = data
    if last is None:
        return False
    st, f = _core.can.decode_valve_cmd(bytes.fromhex(last))
    return st == _core.can.DecodeStatus.OK and bool(f.supply)


def wait_for_log(path, timeout_s):
    """Until candump has written its first lines (it buffers its output: a few KB)."""
    end = time.time() + timeout_s
    while time.time() < end and (not os.path.exists(path) or os.path.getsize(path) == 0):
        time.sleep(0.05)


def calibrate(args, scales=(8, 16, 32, 64), max_missed=0.05, node_s=0.5):
    """The smallest time scale at which a miniature of the scenarios (clutch-plant, clutchd,
    candump and the python-can TCU on the bus for node_s [s of node time]) misses at most
    max_missed of clutchd's and the plant's periods: the share of the CPU this machine gives
    the guest now, measured, instead of a scale that holds only when it is calm (measured under
    a load average of 20 on 2 cores: 56 % of the periods missed at scale 8; clutchd and the
    plant alone missed 10 % there, so the TCU and candump are part of the probe)."""
    import tempfile
    d = tempfile.mkdtemp(prefix="calib", dir=args.out)
    for scale in scales:
        dump = start(["candump", "-L", args.iface], os.devnull)
        procs = {prog: start([os.path.join(args.bin_dir, prog), "--can", args.iface, "--quiet", "--time-scale",
                              str(scale), "--stats-json", os.path.join(d, f"{prog}-{scale}.json")]
                             + (["--config", args.config] if prog == "clutchd" else []))
                 for prog in ("clutch-plant", "clutchd")}
        time.sleep(0.3)
        tcu(args.iface, [0.0] * int(node_s * 100), 0.01 * scale)
        missed = 0.0
        for prog, pr in procs.items():
            stop(pr)
            try:
                with open(os.path.join(d, f"{prog}-{scale}.json")) as f:
                    js = json.load(f)
                missed = max(missed, js["overruns"] / max(1, js["ticks"] + js["overruns"]))
            except (OSError, ValueError, KeyError):
                missed = 1.0
        stop(dump, signal.SIGINT)
        print(f"calibration: time scale {scale}: {100 * missed:.1f} % of the periods missed", flush=True)
        if missed <= max_missed:
            return scale
    return scales[-1]


def scenario(name, args, reference, config=None, kill=None, step_s=0.5, kill_after_open_s=0.0,
             restart_after_s=None, secoc_key=None, forge=None):
    """kill: None, "plant" or "clutchd", SIGKILLed kill_after_open_s [node s] after clutchd opens
    the supply valve for the step at step_s; a clutchd killed is started again restart_after_s
    [node s] later. secoc_key: every node and the TCU authenticate with it; forge: (from, to)
    [node s after the TCU starts] of the forger (tests/vm/secoc_frames.py)."""
    out = args.out
    log = os.path.join(out, f"{name}.log")
    # With --plant-priority > 0 the daemons run SCHED_FIFO; candump must then not be starved by
    # them, or the kernel drops frames from its socket buffer and the log has gaps.
    rt = ["chrt", "-f", "30"] if args.plant_priority > 0 and os.geteuid() == 0 and shutil.which("chrt") else []
    dump = start(rt + ["candump", "-L", args.iface], log)
    time.sleep(0.3)  # candump is listening before anything is sent (checked below: its log fills)
    if forge is not None:  # a process of its own (a thread would take the TCU's interpreter lock)
        forger = subprocess.Popen([sys.executable, os.path.join(HERE, "secoc_frames.py"), "forge", args.iface,
                                   str(args.time_scale), f"{forge[0]},{forge[1]}"],
                                  stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        if forger.stdout.readline().strip() != b"ready":
            raise SystemExit(f"the forger did not start: {forger.stderr.read().decode(errors='replace')}")
    key_args = []
    if secoc_key is not None:
        import secoc_frames as sf
        key_args = ["--secoc-key", sf.write_key(secoc_key)]
    plant = start([os.path.join(args.bin_dir, "clutch-plant"), "--can", args.iface, "--quiet",
                   "--priority", str(args.plant_priority), "--time-scale", str(args.time_scale),
                   "--stats-json", os.path.join(out, f"{name}-plant.json")] + key_args)
    def clutchd(stats):
        return start([os.path.join(args.bin_dir, "clutchd"), "--can", args.iface, "--config", config or args.config,
                      "--quiet", "--time-scale", str(args.time_scale),
                      "--stats-json", os.path.join(out, stats)] + key_args)
    # The TCU starts once the plant's sensor frames are in candump's log and clutchd sends: a
    # plant that came up late made the first step start without samples (seen at time scale 32).
    wait_for_log(log, 60.0)
    ctrl = clutchd(f"{name}-clutchd.json")
    wait_for(args.iface, 0x101, 60.0)
    t0 = time.time()
    killed_at = restarted_at = None
    forged = {"forged": 0, "replayed": 0}
    if forge is not None:
        forger.stdin.write(f"{time.time()!r}\n".encode())
        forger.stdin.flush()
    if kill is None:
        sender, stats = tcu(args.iface, reference, 0.01 * args.time_scale, key=secoc_key)
    else:
        # The TCU runs on while a process is SIGKILLed (no shutdown frame): the plant (the
        # daemon's sensor timeout must trip), or clutchd and then a new clutchd (the twin's
        # valve driver must drop the dead daemon's command, the new daemon must take over).
        import threading
        res = {}
        th = threading.Thread(target=lambda: res.update(zip(("sender", "stats"), tcu(args.iface, reference, 0.01 * args.time_scale))))
        th.start()
        time.sleep(max(0.0, step_s - 0.1) * args.time_scale)
        victim = plant if kill == "plant" else ctrl
        killed_at = kill_while_supply_open(args.iface, victim, kill_after_open_s * args.time_scale,
                                           2.0 * step_s * args.time_scale + 5.0)
        if killed_at is None:
            print(f"{name}: the supply valve never opened for the step", flush=True)
            killed_at = time.time()
            victim.kill()
        if kill == "clutchd":
            ctrl.wait()
            time.sleep(restart_after_s * args.time_scale)
            restarted_at = time.time()
            ctrl = clutchd(f"{name}-clutchd2.json")
        th.join()
        sender, stats = res["sender"], res["stats"]
    if forge is not None:
        fout, ferr = forger.communicate(timeout=120)
        if forger.returncode != 0:
            raise SystemExit(f"the forger failed: {ferr.decode(errors='replace')}")
        forged = json.loads(fout)
    ctrl_rc, ctrl_err = stop(ctrl)       # SIGTERM: the daemon sends both-closed and exits
    plant_rc, plant_err = stop(plant)
    time.sleep(0.2)
    stop(dump, signal.SIGINT)
    statuses = [{"t": t_ns * 1e-9, "faults": f.faults, "enabled": f.enabled, "law": int(f.law),
                 "controller_type": int(f.controller_type),
                 "overruns": f.overruns, "max_lateness_s": f.max_lateness_s} for t_ns, f in sender.status]
    # killed_wall: the plant's SIGKILL (failsafe) or clutchd's (restart).
    info = {"name": name, "wall_start": t0, "time_scale": args.time_scale, "killed_wall": killed_at,
            "clutchd_restarted_wall": restarted_at, "tcu_periods": stats.periods,
            "tcu_overruns": stats.overruns, "tcu_lateness_us": stats.lateness_us(), "status": statuses,
            "bad_status": sender.bad_status, "clutchd_rc": ctrl_rc, "clutchd_stderr": ctrl_err,
            "plant_rc": plant_rc, "plant_stderr": plant_err, "forger": forged,
            "forge": list(forge) if forge is not None else None, "reference": [float(x) for x in reference]}
    with open(os.path.join(out, f"{name}-tcu.json"), "w") as f:
        json.dump(info, f, indent=1)
    print(f"{name}: tcu {stats.periods} periods ({stats.overruns} missed), {len(statuses)} status frames, "
          f"clutchd rc {ctrl_rc}, plant rc {plant_rc}", flush=True)
    return info


def kill_premise(name, args, info):
    """The kill scenarios' premise, as their tests check it: the supply open in the last valve
    frame before the plant's last sensor frame (failsafe), or at the kill plus one period
    (restart: the dead daemon's last command)."""
    log = os.path.join(args.out, f"{name}.log")
    if name == "restart":
        return supply_open_at(log, info["killed_wall"] + 1e-3 * args.time_scale)
    last_sensor = None
    for last_sensor, _ in log_frames(log, 0x100):
        pass
    return last_sensor is not None and supply_open_at(log, last_sensor)


def kill_scenario(name, args, reference, tries=3, **kw):
    """A kill scenario, tried again (up to `tries` times) when its premise did not hold: the
    kill's timing is the guest's, and a starved guest can still find the supply pulse closed
    at the kill (kill_while_supply_open decides on the newest frame it has read, not on the
    bus's). The behaviour is checked on the last try only, as strictly as on the first; the
    earlier tries' artifacts are kept as <name>-try<k>.*."""
    for k in range(1, tries + 1):
        info = scenario(name, args, reference, **kw)
        held = kill_premise(name, args, info)
        if held or k == tries:
            break
        print(f"{name}: try {k}: the supply was closed at the kill; trying again", flush=True)
        for fn in os.listdir(args.out):
            if fn == f"{name}.log" or fn.startswith(f"{name}-") and not fn.startswith(f"{name}-try"):
                os.rename(os.path.join(args.out, fn), os.path.join(args.out, f"{name}-try{k}{fn[len(name):]}"))
    print(f"{name}: {k} tr{'y' if k == 1 else 'ies'}, premise {'held' if held else 'NOT held'}", flush=True)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--bin-dir", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--iface", default="vcan0")
    ap.add_argument("--config", default=CONFIG)
    ap.add_argument("--only", choices=("loop", "failsafe", "iv", "restart", "secoc"))
    ap.add_argument("--time-scale", default="1",
                    help="N ms of wall clock per 1 ms period for every node (slow emulators), or "
                         "'auto': calibrated on this machine now (calibrate())")
    ap.add_argument("--plant-priority", type=int, default=0,
                    help="SCHED_FIFO of clutch-plant and (30) candump; 0: normal scheduling (default)")
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)
    # Import everything before any daemon starts: in the guest these imports take seconds.
    import can  # noqa: F401
    import numpy as np
    from clutchctl import canbridge, sequences  # noqa: F401
    args.time_scale = calibrate(args) if args.time_scale == "auto" else int(args.time_scale)
    print(f"time scale {args.time_scale}", flush=True)
    t = time.time()
    if args.only in (None, "loop"):
        ref = sequences.benchmark(repeats=1)[::10]      # 4.5 s, one value per 10 ms
        scenario("loop", args, ref)
    if args.only in (None, "failsafe"):
        # 0 then 16 mm at 0.5 s: the plant dies 5 ms after the supply valve opened (controller
        # III pulses it near the target: 30 ms later it was seen closed at time scale 64), so
        # the stale samples keep asking for air until the timeout trips.
        ref = np.concatenate([np.zeros(50), np.full(150, 16e-3)])            # 2 s
        kill_scenario("failsafe", args, ref, kill="plant", kill_after_open_s=0.005)
    if args.only in (None, "iv"):
        state = os.path.join(args.out, "iv-state.toml")
        with open(args.config) as f:
            text = f.read()
        assert 'type = "III"' in text
        with open(os.path.join(args.out, "iv.toml"), "w") as f:
            f.write(text.replace('type = "III"', 'type = "IV"') + f'\n[robust]\nstate_file = "{state}"\n')
        # A clutch 5 % stiffer than the model, learned in an earlier run.
        with open(state, "w") as f:
            # The magic first line of clutchd's state files: another file is refused (issue 22).
            f.write("# clutchd: controller IV's load estimate (written by the VM scenario)\n"
                    "format = 1\nKl = 4200\nMl = 20000\nLl = 500\nFc = 10\nupdates = 5\n")
        ref = np.concatenate([np.zeros(20), np.full(120, 10e-3), np.full(120, 5e-3)])  # 2.6 s
        scenario("iv", args, ref, config=os.path.join(args.out, "iv.toml"))
    if args.only in (None, "restart"):
        # 0 then 16 mm at 0.5 s; clutchd SIGKILLed 10 ms after it opened the supply for the
        # step, a new clutchd started 280 ms later; the reference goes on to 2.5 s.
        ref = np.concatenate([np.zeros(50), np.full(200, 16e-3)])            # 2.5 s
        kill_scenario("restart", args, ref, kill="clutchd", kill_after_open_s=0.01, restart_after_s=0.28)
    if args.only in (None, "secoc"):
        sys.path.insert(0, HERE)
        import secoc_frames  # noqa: F401 (before the daemons start, as above)
        key = bytes(range(0x40, 0x50))  # a test key; the checks read it from DIR/secoc-key.hex
        with open(os.path.join(args.out, "secoc-key.hex"), "w") as f:
            f.write(key.hex() + "\n")
        ref = np.concatenate([np.zeros(20), np.full(100, 10e-3), np.full(80, 5e-3)])  # 2 s
        scenario("secoc", args, ref, secoc_key=key, forge=(0.4, 1.0))
    print(f"scenarios done in {time.time() - t:.1f} s", flush=True)


if __name__ == "__main__":
    main()
