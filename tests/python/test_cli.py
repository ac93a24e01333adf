"""The clutchctl command line: output, files, exit codes, one-line errors, subcommand plugins."""
import argparse
import csv
import importlib.machinery
import io
import json
import logging
import pathlib
import re
import signal
import subprocess
import sys
import types
import typing

import numpy as np
import pytest

import clutchctl as cc
from clutchctl import cli
from clutchctl.progress import Progress

DATA = pathlib.Path(__file__).resolve().parents[1] / "data" / "sequences"


def run_cli(capsys, *argv):
    rc = cli.main(list(argv))
    out, err = capsys.readouterr()
    return rc, out, err


def test_simulate_prints_the_table_of_the_benchmark(capsys):
    rc, out, err = run_cli(capsys, "simulate", "--valveset", "1", "--controller", "III")
    assert rc == 0 and err == ""
    lines = out.splitlines()
    assert "reconstruction of Fig. 2" in lines[0] and "valveset 1, controller III" in lines[0]
    rows = [l for l in lines if l.strip() and l.strip()[0].isdigit()]
    assert len(rows) == 13                           # the 9 s benchmark has 13 steps
    assert "requirement" in lines[-1]


def test_simulate_json_parses_and_matches_the_library(capsys, simulated):
    rc, out, err = run_cli(capsys, "simulate", "--valveset", "2", "--controller", "II", "--repeats", "1", "--json")
    assert rc == 0
    doc = json.loads(out)
    run = simulated("II", 2)
    want = cc.metrics.run_metrics(run)
    assert doc["run"]["openings_supply"] == want["openings_supply"]
    assert doc["run"]["air_supplied_g"] == pytest.approx(want["air_supplied_g"])
    assert len(doc["steps"]) == len(cc.metrics.step_metrics(run))
    assert "reconstruction of Fig. 2" in doc["sequence"]
    assert doc["files"] == {"plot": None, "csv": None, "npz": None}


def test_simulate_options_reach_the_simulation(capsys, simulated):
    argv = ["simulate", "--repeats", "1", "--realistic", "--noise-x1-um", "5", "--noise-p-pa", "200",
            "--seed", "3", "--substeps", "8", "--eps", "1e-6", "--set", "Kl=4200", "--json"]
    rc, out, _ = run_cli(capsys, *argv)
    assert rc == 0
    run = simulated("III", 1, realistic=True, x1_noise=5e-6, p_noise=200.0, seed=3, substeps=8, eps=1e-6,
                    Kl=4200)
    assert json.loads(out)["run"] == json.loads(json.dumps(cc.metrics.summary(run)["run"]))


def test_simulate_writes_every_signal_to_csv_and_npz(tmp_path, capsys, simulated):
    c, z = tmp_path / "run.csv", tmp_path / "run.npz"
    rc, out, _ = run_cli(capsys, "simulate", "--repeats", "1", "--csv", str(c), "--npz", str(z))
    assert rc == 0 and f"csv written to {c}" in out and f"npz written to {z}" in out
    run = simulated("III", 1)
    with open(c, newline="") as f:
        header = next(csv.reader(f))
    names = [h.split("[")[0] for h in header]
    assert names == list(run.keys())
    assert "x1[m]" in header and "p[Pa]" in header and "air_in[kg]" in header
    table = np.loadtxt(c, delimiter=",", skiprows=1)
    assert table.shape == (len(run), len(names))
    for i, name in enumerate(names):
        np.testing.assert_allclose(table[:, i], run[name], rtol=1e-11, atol=1e-300, err_msg=name)
    npz = np.load(z)
    for name in run.keys():
        np.testing.assert_array_equal(npz[name], run[name], err_msg=name)
    meta = json.loads(str(npz["meta_json"]))
    assert meta["valveset"] == 1 and "reconstruction of Fig. 2" in meta["sequence"]


def test_simulate_plot_is_the_demo(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    rc, out, _ = run_cli(capsys, "simulate", "--valveset", "1", "--controller", "III", "--plot", "benchmark.png")
    assert rc == 0 and "plot written to benchmark.png" in out
    assert (tmp_path / "benchmark.png").read_bytes()[:4] == b"\x89PNG"
    rc, out, _ = run_cli(capsys, "simulate", "--repeats", "1", "--plot")   # default name
    assert rc == 0 and (tmp_path / "clutchctl-benchmark.png").is_file()


def test_simulate_sequence_files_and_smoothing(capsys):
    rc, out, _ = run_cli(capsys, "simulate", "--sequence", str(DATA / "fig2_reconstruction.csv"), "--json")
    assert rc == 0
    from_file = json.loads(out)["run"]
    rc, out, _ = run_cli(capsys, "simulate", "--repeats", "1", "--json")
    assert json.loads(out)["run"] == from_file        # the example file is the benchmark
    rc, out, _ = run_cli(capsys, "simulate", "--sequence", str(DATA / "engage_steps.toml"),
                         "--smooth", "0.05", "--smooth-shape", "quintic", "--json")
    doc = json.loads(out)
    assert rc == 0 and "smoothed" in doc["sequence"]
    assert doc["steps"][1]["ramp_s"] == pytest.approx(0.049)


BAD = [
    (["simulate", "--valveset", "3"], "invalid choice"),
    (["simulate", "--controller", "V"], "controller must be"),
    (["simulate", "--eps", "-1"], "eps"),
    (["simulate", "--set", "nosuch=1"], "unknown parameter"),
    (["simulate", "--set", "Kl"], "KEY=VALUE"),
    (["simulate", "--set", "Kl=abc"], "must be a number"),
    (["simulate", "--sequence", "nosuch"], "not a built-in sequence"),
    (["simulate", "--sequence", "missing.csv"], "No such file"),
    (["simulate", "--plot", "x.jpg"], ".png, .svg or .pdf"),  # .pdf is a format since issue 12
    (["simulate", "--csv", "/nonexistent-dir/x.csv"], "No such file"),
    (["simulate", "--repeats", "0"], "at least 1"),
    (["simulate", "--noise-x1-um", "-1"], ">= 0"),
    (["simulate", "--smooth", "0.6"], "does not fit"),
    (["compare", "--config", "valveset=1,bogus"], "neither KEY=VALUE"),
    (["compare", "--config", "2/III,eps=-1"], "--config '2/III,eps=-1'"),
    (["compare", "--config", "1/II", "--config", "1/II"], "same"),
    (["compare", "--config", "1/II", "--valveset", "1", "2"], "not both"),
    (["frobnicate"], "invalid choice"),
    ([], "required"),
    # Issue 22: accepted before (7 mm mean error on the benchmark, or NaN x1, exit 0); refused with
    # the field's physical limits now.
    (["simulate", "--set", "dead_band=1e308"], "dead_band must be in [0, 0.005] m (got 1e+308)"),
    (["simulate", "--set", "Kl=1e308"], "model.Kl must be in [0, 100000] N (got 1e+308)"),
    (["simulate", "--set", "A=5e-324"], "model.A must be in [0.0001, 0.1] m^2 (got 4.94066e-324)"),
    (["simulate", "--set", "umax_supply=1e308"], "umax_supply must be in [1e-06, 1] kg/s (got 1e+308)"),
    # Issue 22: ran a law that was neither III nor IV under the name "controller III".
    (["simulate", "--set", "type=IV"], "type=IV contradicts controller III"),
    (["simulate", "--controller", "IV", "--set", "type=III"], "type=III contradicts controller IV"),
]


@pytest.mark.parametrize("argv,words", BAD)
def test_user_mistakes_give_one_line_and_exit_2(capsys, argv, words):
    rc, out, err = run_cli(capsys, *argv)
    assert rc == 2
    assert len(err.strip().splitlines()) == 1, err
    assert err.startswith("clutchctl") and words in err, err
    assert "Traceback" not in err


def test_type_set_to_the_chosen_law_is_that_law_exactly():
    ref = cc.sequences.benchmark()[:300]
    iv = cc.simulate(ref, "IV")
    assert np.array_equal(cc.simulate(ref, "IV", type="IV").x1, iv.x1)
    with pytest.raises(ValueError, match="type=IV contradicts controller III"):
        cc.controller_params(1, "III", type="IV")


def test_a_run_whose_state_becomes_non_finite_raises_and_the_cli_exits_2(capsys):
    # Each value within its field's limits, together too stiff for the plant's RK4 step (a
    # 1 kg/s valve into 0.1 cm^3 behind a 1 g piston of 0.1 m^2): the closed loop stops at the
    # first non-finite state instead of logging NaN.
    over = dict(M=1e-3, D=0.0, umax_supply=1.0, umax_exhaust=1.0, V0=1e-7, A=0.1, substeps=1)
    with pytest.raises(ValueError, match=r"^the simulated state became non-finite at t = 0\.00[0-9] s \(x1 "):
        cc.simulate(np.full(300, 5e-3), "III", plant=cc.plant_params(1, **over))
    argv = ["simulate"] + [a for k, v in over.items() for a in ("--plant-set", f"{k}={v}")]
    rc, out, err = run_cli(capsys, *argv)
    assert rc == 2 and out == "", (rc, out)
    assert len(err.strip().splitlines()) == 1 and "the simulated state became non-finite at t = " in err, err


def test_bad_sequence_file_error_names_file_and_line(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text("[[step]]\nuntil_s = 0.5\nref_mm = 0\n\n[[step]]\nuntil_s = 1.0\nref_mm = 40\n")
    rc, _, err = run_cli(capsys, "simulate", "--sequence", str(bad))
    assert rc == 2 and err.strip() == f"clutchctl simulate: error: {bad}:7: position 40 mm is outside [0, 25] mm"


def test_the_installed_command_exits_2_without_traceback(tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("t_end_s,ref_mm\n0.5,0\n1.0,30\n")
    p = subprocess.run([sys.executable, "-m", "clutchctl", "simulate", "--sequence", str(bad)],
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 2 and p.stdout == ""
    assert p.stderr.strip() == f"clutchctl simulate: error: {bad}:3: position 30 mm is outside [0, 25] mm"
    p = subprocess.run([sys.executable, "-m", "clutchctl", "--help"], capture_output=True, text=True, timeout=120)
    assert p.returncode == 0 and "simulate" in p.stdout and "compare" in p.stdout


@pytest.mark.parametrize("argv", [["simulate", "--repeats", "1"], ["compare", "--repeats", "1", "--json"]])
def test_a_reader_that_goes_away_ends_the_command_quietly_as_sigpipe_would(into_closed_pipe, argv):
    # As `seq 100000 | head -1`: no traceback, no error line, the shell's code for SIGPIPE.
    rc, err = into_closed_pipe(*argv)
    assert (rc, err) == (128 + signal.SIGPIPE, "")


def test_piping_into_head_prints_the_first_line_and_nothing_on_stderr():
    p = subprocess.run(f"'{sys.executable}' -m clutchctl simulate | head -1", shell=True, capture_output=True,
                       text=True, timeout=120)
    assert p.returncode == 0 and len(p.stdout.splitlines()) == 1 and "valveset 1" in p.stdout
    assert p.stderr == ""


def _controller_options(parser, path=()):
    """(subcommand path, the --controller action) of every parser under ``parser``."""
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                yield from _controller_options(sub, path + (name,))
        elif "--controller" in action.option_strings:
            yield " ".join(path), action


def test_every_controller_option_lists_every_controller_the_core_has():
    # simulate's help listed I, II, III; replay's and bridge's I-IV; all six work everywhere.
    names = typing.get_args(cc.ControllerName)
    assert {cc.controller_type(n) for n in names} == set(cc.ControllerType.__members__.values())
    options = dict(_controller_options(cli.build_parser()))
    assert {"simulate", "compare", "replay", "bridge", "fmu export", "montecarlo", "evaluate"} <= set(options)
    for cmd, action in options.items():
        listed = re.findall(r"\b[A-Z]+\b", action.help)
        assert [n for n in names if n not in listed] == [], (cmd, action.help)


@pytest.mark.parametrize("controller", typing.get_args(cc.ControllerName))
def test_simulate_runs_every_controller_its_help_lists(capsys, controller):
    rc, out, err = run_cli(capsys, "simulate", "--repeats", "1", "--controller", controller, "--json")
    assert rc == 0 and json.loads(out)["controller"] == controller, err


def test_compare_table_json_and_figure(tmp_path, capsys, simulated):
    fig = tmp_path / "cmp.svg"
    rc, out, err = run_cli(capsys, "compare", "--repeats", "1", "--config", "valveset=1,controller=II",
                           "--config", "1/III,eps=1e-5,label=tuned", "--json", "--plot", str(fig))
    assert rc == 0 and f"plot written to {fig}" in err   # stdout is the JSON alone
    doc = json.loads(out)
    assert [c["label"] for c in doc["configs"]] == ["VS1 II", "tuned"]
    assert doc["configs"][1]["overrides"] == {"eps": 1e-5}
    run = simulated("II", 1)
    assert doc["configs"][0]["run"]["input_changes"] == cc.metrics.run_metrics(run)["input_changes"]
    assert fig.read_text().lstrip().startswith("<?xml")
    rc, out, _ = run_cli(capsys, "compare", "--repeats", "1", "--valveset", "1", "2", "--controller", "II", "III")
    assert rc == 0
    for label in ("VS1 II", "VS1 III", "VS2 II", "VS2 III"):
        assert sum(line.strip().startswith(label + " ") for line in out.splitlines()) == 1, label


def test_parse_config_shorthand_and_keys():
    base = {"valveset": 1, "controller": "III", "realistic": False, "full_state": False, "overrides": {"seed": 2}}
    cfg = cli.parse_config("2/II, eps=1e-5, realistic=true, noise_x1_um=4, label=my run", base)
    assert (cfg["valveset"], cfg["controller"], cfg["realistic"], cfg["label"]) == (2, "II", True, "my run")
    assert cfg["overrides"] == {"seed": 2, "eps": 1e-5, "x1_noise": pytest.approx(4e-6)}
    assert base["overrides"] == {"seed": 2}          # the shared defaults are not modified


def _fake_plugin(monkeypatch, name, fn):
    mod = types.ModuleType(f"clutchctl.{name}")
    mod.__spec__ = importlib.machinery.ModuleSpec(f"clutchctl.{name}", None)

    def register_cli(sub):
        p = sub.add_parser("fake-cmd", help="a plugin's command")
        p.set_defaults(fn=fn)

    mod.register_cli = register_cli
    monkeypatch.setitem(sys.modules, f"clutchctl.{name}", mod)


def test_plugin_modules_add_commands(monkeypatch, capsys):
    def fn(args):
        raise cli.UserError("plugin says no")

    _fake_plugin(monkeypatch, "fakeplugin", fn)
    monkeypatch.setattr(cli, "PLUGIN_MODULES", ("fakeplugin",))
    rc, _, err = run_cli(capsys, "fake-cmd")
    assert rc == 2 and err.strip() == "clutchctl fake-cmd: error: plugin says no"


def test_a_plugin_value_error_is_a_user_error_and_a_bug_is_not_hidden(monkeypatch, capsys):
    def fn(args):
        raise ValueError(args.what)

    _fake_plugin(monkeypatch, "strict", fn)
    monkeypatch.setattr(cli, "PLUGIN_MODULES", ("strict",))
    monkeypatch.delenv("CLUTCHCTL_TRACEBACK", raising=False)
    monkeypatch.setattr(sys.modules["clutchctl.strict"], "register_cli", _registrar(fn))
    rc, _, err = run_cli(capsys, "fake-cmd", "--what", "bad input\nsecond line")
    assert rc == 2 and err == "clutchctl fake-cmd: error: bad input\n"
    monkeypatch.setenv("CLUTCHCTL_TRACEBACK", "1")
    with pytest.raises(ValueError, match="bad input"):
        cli.main(["fake-cmd", "--what", "bad input"])

    def buggy(args):
        raise RuntimeError("a genuine bug")

    monkeypatch.setattr(sys.modules["clutchctl.strict"], "register_cli", _registrar(buggy))
    monkeypatch.delenv("CLUTCHCTL_TRACEBACK")
    with pytest.raises(RuntimeError, match="genuine bug"):
        cli.main(["fake-cmd", "--what", "x"])


def _chatty(args):
    for name in ("clutchctl.chatty", "can.interfaces.chatty"):  # ours and python-can's
        for level in (logging.DEBUG, logging.INFO, logging.WARNING, logging.ERROR):
            logging.getLogger(name).log(level, "%s at %s", name.split(".")[0], logging.getLevelName(level))
    return 0


@pytest.mark.parametrize("flags, shown", [
    ([], ["clutchctl at INFO", "warning: clutchctl at WARNING", "error: clutchctl at ERROR",
          "warning: can.interfaces.chatty: can at WARNING", "error: can.interfaces.chatty: can at ERROR"]),
    (["-q"], ["warning: clutchctl at WARNING", "error: clutchctl at ERROR",
              "warning: can.interfaces.chatty: can at WARNING", "error: can.interfaces.chatty: can at ERROR"]),
    (["-qq"], ["error: clutchctl at ERROR", "error: can.interfaces.chatty: can at ERROR"]),
    (["-v"], ["debug: clutchctl at DEBUG", "clutchctl at INFO", "warning: clutchctl at WARNING",
              "error: clutchctl at ERROR", "can.interfaces.chatty: can at INFO",
              "warning: can.interfaces.chatty: can at WARNING", "error: can.interfaces.chatty: can at ERROR"]),
    (["-vv"], ["debug: clutchctl at DEBUG", "clutchctl at INFO", "warning: clutchctl at WARNING",
               "error: clutchctl at ERROR", "debug: can.interfaces.chatty: can at DEBUG",
               "can.interfaces.chatty: can at INFO", "warning: can.interfaces.chatty: can at WARNING",
               "error: can.interfaces.chatty: can at ERROR"]),
])
def test_diagnostics_go_through_logging_with_v_and_q(monkeypatch, capsys, flags, shown):
    # python-can's convention: modules log to their logger; the command line's -v / -q choose
    # what reaches stderr (ours at INFO and python-can's at WARNING by default).
    monkeypatch.setitem(sys.modules, "clutchctl.chatty", types.ModuleType("clutchctl.chatty"))
    monkeypatch.setattr(sys.modules["clutchctl.chatty"], "register_cli", _registrar(_chatty), raising=False)
    monkeypatch.setattr(cli, "PLUGIN_MODULES", ("chatty",))
    for argv in ([*flags, "fake-cmd"], ["fake-cmd", *flags]):  # before or after the command
        rc, out, err = run_cli(capsys, *argv)
        assert rc == 0 and out == ""
        assert err.splitlines() == [f"clutchctl fake-cmd: {line}" for line in shown], argv


def _registrar(fn):
    def register_cli(sub):
        p = sub.add_parser("fake-cmd")
        p.add_argument("--what")
        p.set_defaults(fn=fn)
    return register_cli


def test_our_own_commands_let_unexpected_errors_through(monkeypatch):
    def boom(*a, **k):
        raise ValueError("not a user's mistake")

    monkeypatch.setattr(cli.metrics, "step_metrics", boom)
    with pytest.raises(ValueError, match="not a user's mistake"):
        cli.main(["simulate", "--repeats", "1"])


def test_the_analyze_plugin_reports_bad_input_in_one_line(capsys):
    rc, _, err = run_cli(capsys, "analyze", "--x1-ref-mm", "30")
    assert rc == 2 and len(err.splitlines()) == 1 and "--x1-ref-mm" in err


def test_progress_bar_draws_only_when_enabled_and_erases_itself(monkeypatch):
    buf = io.StringIO()
    with Progress(4, "work", stream=buf, delay=0.0, enabled=True) as bar:
        bar.advance(note="one")
        bar.advance(2, note="three")
    text = buf.getvalue()
    assert "work [" in text and "3/4 three" in text and "#" * 18 in text
    assert text.endswith("\r")                       # erased: the next output starts clean
    quiet = io.StringIO()
    with Progress(4, "work", stream=quiet, delay=0.0, enabled=False) as bar:
        bar.advance()
    slow_start = io.StringIO()
    with Progress(4, "work", stream=slow_start, delay=60.0, enabled=True) as bar:
        bar.advance()                                # a quick job never shows a bar
    assert quiet.getvalue() == "" and slow_start.getvalue() == ""
    monkeypatch.delenv("CLUTCHCTL_PROGRESS", raising=False)
    assert Progress(1, stream=io.StringIO()).enabled is False      # not a terminal
    monkeypatch.setenv("CLUTCHCTL_PROGRESS", "1")
    assert Progress(1, stream=io.StringIO()).enabled is True


@pytest.mark.parametrize("setting, message", [
    ("period=0.002", "period must be 0.001 s, the sample period of the reference"),
    ("k=true", "k must be a number, got True"),
    ("x1_meas_max=1e308", "x1_meas_max must be in [-0.1, 0.1] m"),
    ("seed=-1", "seed must be a whole number in [0, 2^64 - 1] (got -1)"),
])
def test_simulate_refuses_unsupported_or_mistyped_settings_with_exit_2(capsys, setting, message):
    rc, out, err = run_cli(capsys, "simulate", "--repeats", "1", "--set", setting)
    assert rc == 2 and out == ""
    assert len(err.splitlines()) == 1 and err.startswith("clutchctl simulate: error: ") and message in err, err


def test_a_sequence_file_beyond_the_bounds_is_exit_2(capsys, tmp_path):
    f = tmp_path / "long.csv"
    f.write_text("t_end_s,ref_mm\n1e12,1\n", encoding="utf-8")
    rc, out, err = run_cli(capsys, "simulate", "--sequence", str(f))
    assert rc == 2 and err.strip() == f"clutchctl simulate: error: {f}:2: the sequence lasts 1e+12 s " \
                                      "(1e+15 samples): at most 600 s and 600000 samples are supported"


def test_plant_set_changes_the_plant_only(capsys, tmp_path):
    # A worn clutch: the plant's Kl differs from the controller's preset. --set would give it
    # to both (the controller would know it); --plant-set gives it to the plant alone.
    import numpy as np
    runs = {}
    for opt in ("--set", "--plant-set"):
        path = tmp_path / f"{opt.strip('-')}.npz"
        rc, out, err = run_cli(capsys, "simulate", "--controller", "II", opt, "Kl=3200",
                               "--npz", str(path))
        assert rc == 0, err
        runs[opt] = np.load(path)
    assert not np.array_equal(runs["--set"]["x1"], runs["--plant-set"]["x1"])
    cfg = cli._base_config(cli.build_parser().parse_args(["simulate", "--plant-set", "Kl=3200"]))
    run = cli._run({**cfg, "valveset": 1, "controller": "II"}, np.zeros(10))
    assert run.plant.model.Kl == 3200.0 and run.controller.model.Kl == 4000.0
    rc, out, err = run_cli(capsys, "simulate", "--plant-set", "Kl")
    assert rc == 2 and "--plant-set" in err and len(err.strip().splitlines()) == 1
