"""The deploy binaries' command line (clutchd, clutch-plant): one clear line and exit code 2 for
a mistake, the summary file, and the in-process ports that need no kernel CAN. The binaries
come from CLUTCHCTL_BIN_DIR or build/cpp/cpp/runtime (``make cpp``)."""
import json
import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
BIN = pathlib.Path(os.environ.get("CLUTCHCTL_BIN_DIR", ROOT / "build" / "cpp" / "cpp" / "runtime"))


def run(prog, *args, timeout=30):
    exe = BIN / prog
    if not exe.is_file():
        pytest.fail(f"{exe} not found: build the C++ tree first (make cpp) or set CLUTCHCTL_BIN_DIR", pytrace=False)
    return subprocess.run([str(exe), *map(str, args)], capture_output=True, text=True, timeout=timeout)


@pytest.mark.parametrize("prog, args, message", [
    ("clutchd", ["--can"], "clutchd: error: --can needs a value (see clutchd --help)"),
    ("clutchd", ["--can", "null", "--bogus"], "clutchd: error: unknown option '--bogus'"),
    ("clutchd", ["--can", "null", "--duration", "-1"], "--duration needs a positive number of seconds, got '-1'"),
    ("clutchd", ["--can", "null", "--time-scale", "0"], "--time-scale needs a whole number in 1..100, got '0'"),
    ("clutchd", ["--can", "null", "--stats-histogram"], "--stats-histogram needs --stats-json FILE"),
    ("clutchd", [], "--can IFACE is required"),
    ("clutch-plant", ["--can", "vcan0", "--valveset", "3"], "clutch-plant: error: --valveset needs a whole number in 1..2, got '3'"),
    ("clutch-plant", ["--can", "vcan0", "--valveset", "1.5"], "clutch-plant: error: --valveset needs a whole number in 1..2, got '1.5'"),
    ("clutch-plant", ["--can", "vcan0", "--priority", "50.5"], "clutch-plant: error: --priority needs a whole number in 0..99, got '50.5'"),
    ("clutch-plant", ["--valveset", "1"], "clutch-plant: error: --can IFACE is required"),
    ("clutch-plant", ["--can", "vcan0", "--time-scale", "x"], "--time-scale needs a whole number in 1..100, got 'x'"),
    ("clutch-plant", ["--can", "vcan0", "--fault", "bogus@1"], "clutch-plant: error: --fault 'bogus@1': unknown kind 'bogus'"),
    ("clutch-plant", ["--can", "vcan0", "--fault", "crc@1:2"], "--fault 'crc@1:2': the value must be a number in [0, 1] (fraction)"),
    ("clutch-plant", ["--can", "vcan0", "--fault", "position-offset@1"], "position-offset needs a value (:V in mm)"),
])
def test_a_command_line_mistake_is_one_line_and_exit_2(prog, args, message):
    r = run(prog, *args)
    assert r.returncode == 2, (r.returncode, r.stderr)
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0], r.stderr
    assert r.stdout == ""


def test_a_bad_config_names_file_line_and_key(tmp_path):
    cfg = tmp_path / "clutch.toml"
    cfg.write_text("[rt]\ncpu_dma_latency_us = -5\n", encoding="utf-8")
    r = run("clutchd", "--check-config", "--config", cfg)
    assert r.returncode == 2
    assert r.stderr.strip() == (f"clutchd: config error: {cfg}:2: rt.cpu_dma_latency_us: must be in -1..1000000, "
                                "got -5"), r.stderr


def test_the_shipped_config_checks():
    r = run("clutchd", "--check-config", "--config", ROOT / "deploy" / "clutch.toml")
    assert r.returncode == 0, r.stderr
    assert r.stdout.startswith("valveset 1, controller type 3")


def test_rationality_off_is_shown_by_check_config_and_warned_at_start(tmp_path):
    r = run("clutchd", "--check-config", "--config", ROOT / "deploy" / "clutch.toml")
    assert "rationality monitors: on" in r.stdout.splitlines(), r.stdout
    cfg = tmp_path / "clutch.toml"
    cfg.write_text("[safety.rationality]\nenabled = false\n", encoding="utf-8")
    r = run("clutchd", "--check-config", "--config", cfg)
    assert r.returncode == 0, r.stderr
    assert "rationality monitors: OFF (safety.rationality.enabled = false)" in r.stdout.splitlines(), r.stdout
    r = run("clutchd", "--can", "null", "--duration", "0.05", "--quiet", "--config", cfg)
    assert r.returncode == 0, r.stderr
    assert "clutchd: warning: the rationality monitors are OFF" in r.stderr, r.stderr
    r = run("clutchd", "--can", "null", "--duration", "0.05", "--quiet")
    assert "rationality" not in r.stderr, r.stderr


def test_clutchd_on_the_in_process_plant_writes_its_summary(tmp_path):
    out = tmp_path / "s.json"
    r = run("clutchd", "--can", "sim", "--duration", "1.0", "--stats-json", out, "--stats-histogram", "--quiet")
    assert r.returncode == 0, r.stderr
    s = json.loads(out.read_text(encoding="utf-8"))
    assert s["node"] == "clutchd" and s["shutdown_sent"] is True
    # Every 1 ms period of the second either ticked or was counted as an overrun.
    assert 995 <= s["ticks"] + s["overruns"] <= 1001, (s["ticks"], s["overruns"])
    assert sum(s["lateness_histogram_us"].values()) == s["ticks"]
    assert s["trips"] == 0 and s["sim"]["sensor_frames"] > 900
    # The in-process plant answers within the period: the newest sample is at most a few
    # periods old at any tick (late wake-ups on a busy machine included), far from the 5 ms timeout.
    assert 0 <= s["max_sensor_age_us"] < 5000, s["max_sensor_age_us"]


def test_an_unwritable_summary_is_exit_1_after_a_clean_shutdown(tmp_path):
    r = run("clutchd", "--can", "null", "--duration", "0.05", "--quiet", "--stats-json", tmp_path / "no" / "s.json")
    assert r.returncode == 1
    assert "clutchd: error: cannot write --stats-json" in r.stderr and "No such file or directory" in r.stderr


def test_a_directory_as_config_is_a_config_error_not_the_defaults(tmp_path):
    r = run("clutchd", "--check-config", "--config", tmp_path)
    assert r.returncode == 2, (r.returncode, r.stdout)
    assert r.stderr.strip() == f"clutchd: config error: {tmp_path}: cannot read the file: Is a directory"
    assert r.stdout == ""


def test_a_summary_write_that_fails_at_flush_is_one_line_and_exit_1():
    # /dev/full (Linux) opens fine; the data fail when they are flushed (ENOSPC).
    r = run("clutchd", "--can", "null", "--duration", "0.05", "--quiet", "--stats-json", "/dev/full")
    assert r.returncode == 1
    lines = r.stderr.strip().splitlines()
    assert lines == ["clutchd: error: cannot write --stats-json /dev/full: No space left on device"], r.stderr


def test_the_exit_codes_are_in_every_help_and_in_the_deploy_docs(capsys):
    for prog in ("clutchd", "clutch-plant"):
        r = run(prog, "--help")
        assert r.returncode == 0
        assert "exit status: 0 done" in r.stdout and "1 runtime" in r.stdout and "2 usage" in r.stdout, r.stdout
    from clutchctl import cli
    assert cli.main(["--help"]) == 0
    out = capsys.readouterr().out
    assert "exit status: 0 done; 1 a runtime failure" in " ".join(out.split())
    doc = (ROOT / "docs" / "DEPLOY.md").read_text(encoding="utf-8")
    section = doc[doc.index("### Exit codes"):]
    for code in ("| 0 | done as asked", "| 1 | runtime failure", "| 2 | usage or configuration error"):
        assert code in section, code


@pytest.mark.parametrize("prog", ["clutchd", "clutch-plant"])
def test_version_is_the_packages(prog):
    # `clutchd --version` was an unknown option.
    import clutchctl
    r = run(prog, "--version")
    assert (r.returncode, r.stdout, r.stderr) == (0, f"{prog} {clutchctl.__version__}\n", "")
    assert "--version" in run(prog, "--help").stdout


def _key_file(tmp_path, mode, text="2b7e151628aed2a6abf7158809cf4f3c\n"):
    p = tmp_path / "secoc.key"
    p.write_text(text, encoding="utf-8")
    p.chmod(mode)
    return p


@pytest.mark.parametrize("prog, extra", [("clutchd", ["--can", "null", "--duration", "0.05"]),
                                         ("clutch-plant", ["--can", "vcan-none", "--duration", "0.05"])])
@pytest.mark.parametrize("mode", [0o644, 0o640, 0o604, 0o660])
def test_a_secoc_key_file_others_may_read_refuses_the_start(tmp_path, prog, extra, mode):
    key = _key_file(tmp_path, mode)
    r = run(prog, *extra, "--secoc-key", key)
    assert r.returncode == 2, (r.returncode, r.stderr)
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    assert lines[0] == (f"{prog}: error: SecOC key file {key}: must be owned by root or by this user "
                        f"(uid {os.geteuid()}) with mode 0600 or 0400, or be a systemd credential "
                        f"(LoadCredential=) (owner uid {os.geteuid()}, mode {mode:04o})"), r.stderr


def test_secoc_key_file_errors_name_the_file(tmp_path):
    for key, what in ((_key_file(tmp_path, 0o600, "not a key\n"), "expected 32 hex digits"),
                      (tmp_path / "missing.key", "No such file or directory")):
        r = run("clutchd", "--can", "null", "--duration", "0.05", "--secoc-key", key)
        assert r.returncode == 2 and r.stderr.count("\n") == 1, r.stderr
        assert r.stderr.startswith(f"clutchd: error: SecOC key file {key}: ") and what in r.stderr, r.stderr
    cfg = tmp_path / "clutch.toml"
    cfg.write_text(f'[secoc]\nkey_file = "{tmp_path / "missing.key"}"\n', encoding="utf-8")
    r = run("clutchd", "--can", "null", "--duration", "0.05", "--config", cfg)
    assert r.returncode == 2 and f"SecOC key file {tmp_path / 'missing.key'}: " in r.stderr, r.stderr
    r = run("clutchd", "--can", "sim", "--duration", "0.05", "--secoc-key", _key_file(tmp_path, 0o600))
    assert r.returncode == 2 and "--can sim has no SecOC" in r.stderr, r.stderr


def test_clutchd_with_a_root_only_key_runs_and_reports_secoc(tmp_path):
    out = tmp_path / "s.json"
    for mode in (0o600, 0o400):
        key = _key_file(tmp_path, mode)
        r = run("clutchd", "--can", "null", "--duration", "0.2", "--secoc-key", key, "--stats-json", out, "--quiet")
        assert r.returncode == 0, r.stderr
        s = json.loads(out.read_text(encoding="utf-8"))
        assert s["secoc"] is True and s["secoc_authenticated"] == 0 and s["ticks"] > 0
        key.unlink()
    r = run("clutchd", "--check-config", "--config", ROOT / "deploy" / "clutch.toml", "--secoc-key", "/k")
    assert "SecOC: key /k" in r.stdout
