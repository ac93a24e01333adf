"""Controller IV (and the baselines) on the deploy path: clutchd's configuration, the node's
load estimate frame over the bindings, and the saved estimate across two runs of clutchd on its
in-process plant (--can sim). The binaries come from CLUTCHCTL_BIN_DIR or build/cpp/cpp/runtime."""
import math
import os
import pathlib
import re
import subprocess

import pytest

from clutchctl import _core

node, canc = _core.node, _core.can
ROOT = pathlib.Path(__file__).resolve().parents[2]
BIN = pathlib.Path(os.environ.get("CLUTCHCTL_BIN_DIR", ROOT / "build" / "cpp" / "cpp" / "runtime"))
MS = 1_000_000


def clutchd(*args, timeout=60):
    exe = BIN / "clutchd"
    if not exe.is_file():
        pytest.fail(f"{exe} not found: build the C++ tree first (make cpp) or set CLUTCHCTL_BIN_DIR", pytrace=False)
    return subprocess.run([str(exe), *map(str, args)], capture_output=True, text=True, timeout=timeout)


@pytest.mark.parametrize("name, want", [("IV", "ROBUST"), ("robust", "ROBUST"), ("PID", "PID"), ("pid", "PID"),
                                        ("SMC", "SMC"), ("smc", "SMC")])
def test_config_accepts_iv_and_the_baselines(name, want):
    c = node.parse_config(f'[controller]\nvalveset = 2\ntype = "{name}"\n')
    assert c.controller.type == getattr(_core.ControllerType, want)
    preset = _core.valveset_controller(2, getattr(_core.ControllerType, want))
    assert c.controller.robust.valves.dead_time == _core.valveset_controller(2, _core.ControllerType.ROBUST).robust.valves.dead_time
    assert c.controller.pid.kp == _core.valveset_controller(2, _core.ControllerType.PID).pid.kp
    assert c.controller.model.Kl == preset.model.Kl


def test_config_keys_of_iv_and_the_baselines():
    keys = set(node.config_keys())
    for k in ("controller.robust.fine_tol", "controller.robust.adapt_load", "controller.robust.valves.dead_time",
              "controller.pid.kp", "controller.pid.frame", "controller.smc.phi_off", "can.load_estimate_id",
              "robust.state_file"):
        assert k in keys, k
    c = node.parse_config('[controller]\ntype = "IV"\n[controller.robust]\nfine_tol = 1e-4\nmax_pulse = 20\n'
                          '[controller.robust.valves]\norifice = false\n[can]\nload_estimate_id = 0x190\n')
    assert c.controller.robust.fine_tol == 1e-4 and c.controller.robust.max_pulse == 20
    assert not c.controller.robust.valves.orifice
    assert c.ids.load_estimate == 0x190


@pytest.mark.parametrize("text, message", [
    ('[controller]\ntype = "V"\n', 'x.toml:2: controller.type: must be "I", "II", "III", "IV", "PID" or "SMC"'),
    ('[controller.robust]\nfine_tol = 0\n', "x.toml:2: controller.robust.fine_tol: must be in (0, 0.1] m"),
    ('[controller.robust]\nrest_window = 1\n', "x.toml:2: controller.robust.rest_window: must be in [2, 32]"),
    ('[controller.robust.valves]\n\nkappa = 1\n', "x.toml:3: controller.robust.valves.kappa: must be in (1, 2)"),
    ('[controller.pid]\nframe = 0.5\n', "x.toml:2: controller.pid.frame: expected a whole number"),
    ('[controller.smc]\nlam = -1\n', "x.toml:2: controller.smc.lam: must be in (0, 1e+06] 1/s"),
    ('[can]\nload_estimate_id = 0x101\n', "x.toml: the six CAN IDs must differ"),
    ('[robust]\nstate_file = false\n', 'x.toml:2: robust.state_file: expected a "string"'),
])
def test_config_rejects_bad_values_naming_the_key(text, message):
    with pytest.raises(ValueError) as e:
        node.parse_config(text, "x.toml")
    assert message in str(e.value)


def test_the_node_sends_ivs_load_estimate_with_the_status():
    c = node.parse_config('[controller]\ntype = "IV"\n')
    n = node.ControllerNode(c)
    m = c.controller.model
    n.set_load_estimate(_core.LoadEstimate(Kl=1.1 * m.Kl, Ml=m.Ml, Ll=m.Ll, Fc=12.0, updates=4))
    loads, statuses = [], []
    for k in range(60):
        n.on_frame(0x100, canc.encode(canc.SensorFrame(5e-3, 1.5e5, k % 15)), k * MS)
        if k % 10 == 0:
            n.on_frame(0x110, canc.encode(canc.ReferenceFrame(5e-3, True, canc.TypeCode.UNSPECIFIED, k // 10)), k * MS)
        t = n.tick(k * MS)
        if t.status is not None:
            statuses.append(canc.decode_status(t.status)[1])
            assert t.load is not None and t.load_id == canc.LOAD_ESTIMATE_ID
            st, f = canc.decode_load_estimate(t.load)
            assert st == canc.DecodeStatus.OK
            loads.append(f)
        else:
            assert t.load is None
    assert len(loads) == len(statuses) == 6
    assert all(s.controller_type == canc.TypeCode.ROBUST for s in statuses)
    # The first frame carries the restored estimate; the last one what IV holds by then (the
    # constant sensor values are a rest it learns from: 5 mm at 1.5 bar is a much lighter load).
    assert abs(loads[0].Kl_n - 1.1 * m.Kl) <= 4 and loads[0].Fc_n == 12.0 and loads[0].updates == 4
    assert n.stats["robust_ticks"] == 60
    L = n.load_estimate()
    assert L.updates >= 4
    assert abs(loads[-1].Kl_n - L.Kl) <= 4 and abs(loads[-1].Fc_n - L.Fc) <= 1 and loads[-1].updates == min(L.updates, 15)


def test_controller_load_estimate_binding():
    p = _core.valveset_controller(1, _core.ControllerType.ROBUST)
    c = _core.Controller(p)
    L = c.load_estimate(10e-3)
    assert (L.Kl, L.Ml, L.Ll, L.Fc, L.updates) == (p.model.Kl, p.model.Ml, p.model.Ll, 0.0, 0)
    assert L.p_std > 0
    lo, hi = _core.load_range(p.model, p.robust)
    assert lo.Kl == 0.5 * p.model.Kl and hi.Kl == 1.6 * p.model.Kl and hi.Fc == p.robust.friction_max
    c.set_load_estimate(_core.LoadEstimate(Kl=4200.0, Ml=15000.0, Ll=600.0, Fc=30.0, updates=9))
    L = c.load_estimate(10e-3)
    assert (L.Kl, L.Ml, L.Ll, L.Fc, L.updates) == (4200.0, 15000.0, 600.0, 30.0, 9)
    c.set_load_estimate(_core.LoadEstimate(Kl=1e9, Ml=math.nan, Ll=600.0, Fc=-1.0, updates=9))
    L = c.load_estimate(10e-3)
    assert (L.Kl, L.Ml, L.Fc) == (hi.Kl, 15000.0, 0.0)  # clamped; NaN keeps the value
    # The estimate drives IV's air targets: a changed Kl changes the first move's target.
    out = c.step(1e-3, 1.1e5, 10e-3)
    assert out.Kl_hat == hi.Kl


SAVED = re.compile(r"saved to (\S+): Kl ([\d.e+-]+) N, Ml ([\d.e+-]+) N/m, Ll ([\d.e+-]+) 1/m, "
                   r"Fc ([\d.e+-]+) N, (\d+) rest points")
START = re.compile(r"starts from the saved load estimate (\S+): Kl ([\d.e+-]+) N, Ml ([\d.e+-]+) N/m, "
                   r"Ll ([\d.e+-]+) 1/m, Fc ([\d.e+-]+) N, (\d+) rest points")


def parse_state(path):
    d = {}
    for line in path.read_text(encoding="utf-8").splitlines():
        line = line.split("#", 1)[0].strip()
        if line:
            k, v = (s.strip() for s in line.split("=", 1))
            d[k] = float(v)
    return d


def test_clutchd_saves_ivs_estimate_at_shutdown_and_starts_from_it(tmp_path):
    state = tmp_path / "robust_state.toml"
    cfg = tmp_path / "iv.toml"
    cfg.write_text(f'[controller]\ntype = "IV"\n[robust]\nstate_file = "{state}"\n', encoding="utf-8")
    # First start: no file yet, a warning, the preset.
    r = clutchd("--can", "sim", "--config", cfg, "--duration", "4", "--quiet")
    assert r.returncode == 0, r.stderr
    assert f"clutchd: warning: {state}: cannot open" in r.stderr and "starts from the preset load" in r.stderr
    saved = SAVED.search(r.stderr)
    assert saved, r.stderr
    d = parse_state(state)
    assert d["format"] == 1 and d["updates"] >= 2  # it learned at rest points
    assert not (tmp_path / "robust_state.toml.tmp").exists()
    # Second start: from the file, exactly (the stderr line prints %g of the same values).
    r2 = clutchd("--can", "sim", "--config", cfg, "--duration", "1", "--quiet")
    assert r2.returncode == 0, r2.stderr
    start = START.search(r2.stderr)
    assert start, r2.stderr
    assert start.groups()[1:] == saved.groups()[1:]
    assert "warning" not in r2.stderr
    d2 = parse_state(state)
    assert d2["updates"] >= d["updates"]  # counted on from the restored estimate


MAGIC = "# clutchd: controller IV's load estimate"  # runtime/robust_state.hpp, kLoadStateMagic


@pytest.mark.parametrize("text, why", [
    ("garbage\n", ":2: expected key = value"),
    ("format = 1\nKl = 99999\nMl = 20000\nLl = 500\nFc = 0\nupdates = 3\n", ":3: Kl: must be in [2000, 6400] N"),
    ("format = 1\nKl = 4000\n", "updates: missing"),
    ("", "format: missing"),
])
def test_a_bad_state_file_is_a_warning_and_iv_starts_from_the_preset(tmp_path, text, why):
    state = tmp_path / "robust_state.toml"
    state.write_text(f"{MAGIC}\n{text}", encoding="utf-8")  # a file of ours, bad content
    cfg = tmp_path / "iv.toml"
    cfg.write_text(f'[controller]\ntype = "IV"\n[robust]\nstate_file = "{state}"\n', encoding="utf-8")
    r = clutchd("--can", "sim", "--config", cfg, "--duration", "0.5", "--quiet")
    assert r.returncode == 0, r.stderr
    warn = [line for line in r.stderr.splitlines() if line.startswith("clutchd: warning:")]
    assert len(warn) == 1 and why in warn[0] and warn[0].endswith("controller IV starts from the preset load"), r.stderr
    assert "starts from the saved" not in r.stderr
    assert parse_state(state)["format"] == 1  # replaced by a good one at shutdown


@pytest.mark.parametrize("text", ["", "garbage\n", "format = 1\nKl = 4000\n", "[server]\nport = 22\n"])
def test_a_state_file_of_another_kind_refuses_the_start_and_is_left_alone(tmp_path, text):
    state = tmp_path / "notes.toml"
    state.write_text(text, encoding="utf-8")
    cfg = tmp_path / "iv.toml"
    cfg.write_text(f'[controller]\ntype = "IV"\n[robust]\nstate_file = "{state}"\n', encoding="utf-8")
    r = clutchd("--can", "sim", "--config", cfg, "--duration", "0.3", "--quiet")
    assert r.returncode == 2, r.stderr
    assert r.stderr.strip() == (f"clutchd: config error: robust.state_file {state}: not a controller IV state "
                                f"file (it does not start with \"{MAGIC}\"), left alone"), r.stderr
    assert state.read_text(encoding="utf-8") == text
    cfg.write_text(f'[controller]\ntype = "IV"\n[robust]\nstate_file = "{tmp_path}"\n', encoding="utf-8")
    r = clutchd("--can", "sim", "--config", cfg, "--duration", "0.3", "--quiet")
    assert r.returncode == 2 and "not a regular file" in r.stderr, r.stderr


def test_no_state_file_for_iii_and_none_when_disabled(tmp_path):
    state = tmp_path / "robust_state.toml"
    cfg = tmp_path / "iii.toml"
    cfg.write_text(f'[robust]\nstate_file = "{state}"\n', encoding="utf-8")
    r = clutchd("--can", "sim", "--config", cfg, "--duration", "0.3", "--quiet")
    assert r.returncode == 0 and r.stderr == "", r.stderr  # III: IV never ran, nothing read or written
    assert not state.exists()
    cfg.write_text('[controller]\ntype = "IV"\n[robust]\nstate_file = ""\n', encoding="utf-8")
    r = clutchd("--can", "sim", "--config", cfg, "--duration", "0.3", "--quiet")
    assert r.returncode == 0 and r.stderr == "", r.stderr
    r = clutchd("--check-config", "--config", cfg)
    assert "controller type 4" in r.stdout and "controller IV state file: (none)" in r.stdout
