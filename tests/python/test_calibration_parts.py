"""The calibration's parts on hand-made inputs, without a calibration run: the result
(calibration/result.py: a Calibration written to clutch.toml and read back, its provenance,
estimates and plant tables as written; TOML strings and keys escaped; the text table's display
units), the plan's staircase (plan.py), a run's columns as a record (record.py) and the
measurement noise of quiet readings (fit.estimate_noise). Quick and in
this process, so that mutmut's campaign sees them (test_calibration.py needs whole calibrations).
The design bootstrap's parts (pipeline.py) run with the estimator, _solve, replaced by a stand-in
that records what it is given (in forked workers too) and returns chosen estimates."""
import json
import math
import multiprocessing.context as mpc
import os
import re
import sys
from types import SimpleNamespace

import numpy as np
import pytest

from clutchctl._extras import MissingExtra
from clutchctl.calibration import CalibrationInputError, plan
from clutchctl.calibration.record import record_from_run
from clutchctl.calibration.result import (Calibration, ClutchFileError, Estimate, _display, _toml_value,
                                          read_clutch_toml)

try:
    import tomllib
except ModuleNotFoundError:  # Python < 3.11
    import tomli as tomllib

# A log name with what a TOML basic string must escape: a quote, a backslash, a tab; and a
# character beyond the BMP, which it must not (JSON would write a surrogate pair).
ODD_NAME = 'bench "B"\\run\t2 \U0001F527.blf'


def _calibration(valveset=1):
    nan, inf = math.nan, math.inf
    estimates = {
        "model.Kl": Estimate("model.Kl", "N/m", 5000.0, 5630.6, 5500.0, 5760.25, "identified", ""),
        "dead_time": Estimate("dead_time", "s", 1e-3, 1e-3, nan, nan, "not identified", 'the "log" never says'),
        "friction.Fv": Estimate("friction.Fv", "N s/m", 0.0, 12.5, 0.0, inf, "weak", "one side only"),
    }
    return Calibration(
        valveset=valveset, base="paper", plant_params=None, estimates=estimates,
        correlation_names=["model.Kl", "friction.Fv"], correlation=np.array([[1.0, -0.25], [-0.25, 1.0]]),
        fit={"position_fit_percent": 97.1, "segments": 5, "method": "held out", "converged": True,
             "held out %": 20.0, "per_segment": [96.0, 98.0]},
        logs=[{"name": ODD_NAME, "sha256": "ab" * 32, "kind": "can", "seconds": 61.0},
              {"name": "run.csv", "kind": "run"}, {"name": "old.log"}],
        version="0.9.0", date="2026-12-24T10:00:00+00:00",
        plant_fields={"umax_supply": 0.0138, "model.Kl": 5630.6, "friction.Fc": 126.2, "friction.Fv": 12.5})


@pytest.mark.parametrize("valveset", [1, 2])
def test_a_written_clutch_toml_reads_back_with_its_provenance(tmp_path, valveset):
    """Every table of a written clutch.toml reads back as written: [calibration] (version, date,
    valveset, base, each log's name, sha256 and kind), [calibration.fit] (its scalars), [plant]
    flattened to the registry's dotted names, [estimates.*] with NaN and inf kept."""
    path = tmp_path / "clutch.toml"
    assert _calibration(valveset).to_toml(path) == str(path)
    doc = read_clutch_toml(path)
    assert doc["valveset"] == valveset and doc["base"] == "paper"
    assert doc["plant"] == {"umax_supply": 0.0138, "model.Kl": 5630.6, "friction.Fc": 126.2, "friction.Fv": 12.5}
    cal = doc["calibration"]
    assert {k: cal[k] for k in ("clutchctl", "date", "valveset", "base")} == {
        "clutchctl": "0.9.0", "date": "2026-12-24T10:00:00+00:00", "valveset": valveset, "base": "paper"}
    assert cal["logs"] == [{"name": ODD_NAME, "sha256": "ab" * 32, "kind": "can"},
                           {"name": "run.csv", "sha256": "", "kind": "run"},
                           {"name": "old.log", "sha256": "", "kind": ""}]   # what a log does not say: ""
    # The fit's scalars, a key that needs quotes among them; a list is not a fit statistic.
    assert cal["fit"] == {"position_fit_percent": 97.1, "segments": 5, "method": "held out",
                          "converged": True, "held out %": 20.0}
    assert set(cal) == {"clutchctl", "date", "valveset", "base", "logs", "fit"}
    # [plant] holds the top-level fields; the dotted ones are its sub-tables'.
    with open(path, "rb") as f:
        raw = tomllib.load(f)
    assert raw["plant"] == {"umax_supply": 0.0138, "model": {"Kl": 5630.6}, "friction": {"Fc": 126.2, "Fv": 12.5}}
    est = doc["estimates"]
    assert est["model"]["Kl"] == {"unit": "N/m", "preset": 5000.0, "value": 5630.6, "low": 5500.0,
                                  "high": 5760.25, "verdict": "identified", "reason": ""}
    dt = est["dead_time"]
    assert math.isnan(dt["low"]) and math.isnan(dt["high"])
    assert (dt["verdict"], dt["reason"], dt["value"]) == ("not identified", 'the "log" never says', 1e-3)
    assert est["friction"]["Fv"]["high"] == math.inf and est["friction"]["Fv"]["low"] == 0.0


def test_the_file_starts_with_what_it_is_and_where_it_goes(tmp_path):
    """The header comment says what the file is and where it is used; the tables follow in the
    order of the module text."""
    path = tmp_path / "clutch.toml"
    _calibration().to_toml(path)
    text = path.read_text(encoding="utf-8")
    lines = text.splitlines()
    assert lines[0] == "# clutchctl calibration of one clutch: use it wherever a plant preset goes"
    assert all(line.startswith("# ") for line in lines[:4]) and lines[4] == ""
    assert "--plant clutch.toml" in lines[1] and "SI units" in lines[2] and "docs/PARAMETERS.md" in lines[3]
    heads = [line for line in lines if line.startswith("[")]
    assert heads == ["[calibration]", "[calibration.fit]", "[plant]", "[plant.friction]", "[plant.model]",
                     "[estimates.model.Kl]", "[estimates.dead_time]", "[estimates.friction.Fv]"]


@pytest.mark.parametrize("value, toml", [
    (True, "true"), (False, "false"), (3, "3"), (np.int64(-7), "-7"), (0.1, "0.1"), (np.float32(0.5), "0.5"),
    (math.nan, "nan"), (math.inf, "inf"), (-math.inf, "-inf"),
    ('a "q" \\ b', '"a \\"q\\" \\\\ b"'), ("tab\there", '"tab\\u0009here"'), ("del\x7f", '"del\\u007F"'),
    ("\U0001F527", '"\U0001F527"'), ("aXb", '"aXb"'), ([1, "x"], '[1, "x"]'), ({"a_b": 1, "c d": 2.5}, '{ a_b = 1, "c d" = 2.5 }'),
])
def test_toml_values_are_written_as_toml_reads_them(value, toml):
    """Each kind of value as TOML text, exactly, and TOML reads it back as the value."""
    assert _toml_value(value) == toml
    back = tomllib.loads(f"v = {toml}\n")["v"]
    if isinstance(value, float) and math.isnan(value):
        assert math.isnan(back)
    else:
        assert back == (value.item() if isinstance(value, np.generic) else value)


def test_a_value_toml_has_no_form_for_is_refused():
    with pytest.raises(TypeError, match="no TOML for object"):
        _toml_value(object())


def test_a_file_without_a_base_is_the_truck_and_a_bad_valveset_is_named(tmp_path):
    path = tmp_path / "clutch.toml"
    path.write_text("[calibration]\nvalveset = 2\n[plant]\numax_supply = 0.01\n", encoding="utf-8")
    doc = read_clutch_toml(path)
    assert (doc["base"], doc["estimates"], doc["plant"]) == ("truck", {}, {"umax_supply": 0.01})
    for bad in ("3", "0", '"1"'):
        path.write_text(f"[calibration]\nvalveset = {bad}\n[plant]\n", encoding="utf-8")
        with pytest.raises(ClutchFileError) as e:
            read_clutch_toml(path)
        assert str(e.value) == f"{path}: calibration.valveset must be 1 or 2, got {tomllib.loads('v = ' + bad)['v']!r}"


def test_the_text_table_shows_people_units():
    """SI inside, mm / bar / ms / g/s / cm^3 in the command line's table; other units as they
    are, none as "-"."""
    assert _display("m") == (1e3, "mm") and _display("Pa") == (1e-5, "bar") and _display("s") == (1e3, "ms")
    assert _display("kg/s") == (1e3, "g/s") and _display("m^3") == (1e6, "cm^3")
    assert _display("N/m") == (1.0, "N/m") and _display("") == (1.0, "-")
    cal = _calibration()
    cal.estimates = {"x0": Estimate("x0", "m", 0.004, 0.0045, 0.0044, 0.0046),
                     "V0": Estimate("V0", "m^3", 2e-5, 2.5e-5, verdict="weak", reason="few rests"),
                     "Kl": Estimate("Kl", "N/m", 5000.0, 5630.6, 5500.0, 5760.0)}
    rows = [line.split() for line in cal.text().splitlines()]
    assert rows[0] == ["parameter", "unit", "preset", "estimate", "95", "%", "interval", "verdict"]
    assert rows[1] == ["x0", "mm", "4", "4.5", "[4.4,", "4.6]", "identified"]
    assert rows[2] == ["V0", "cm^3", "20", "25", "-", "weak", "(few", "rests)"]
    assert rows[3] == ["Kl", "N/m", "5000", "5630.6", "[5500,", "5760]", "identified"]
    # The columns are aligned: each row's cell starts where its heading does.
    lines = cal.text().splitlines()
    for heading, cells in (("unit", ["mm", "cm^3", "N/m"]), ("preset", ["4", "20", "5000"]),
                           ("95 % interval", ["[4.4, 4.6]", "-", "[5500, 5760]"]),
                           ("verdict", ["identified", "weak (few rests)", "identified"])):
        col = lines[0].index(heading)
        assert [line[col:col + len(c)] for line, c in zip(lines[1:], cells)] == cells, heading
    cal.estimates = {"Fv": Estimate("Fv", "N s/m", math.nan, math.inf, verdict="not identified")}
    assert cal.text().splitlines()[1].split() == ["Fv", "N", "s/m", "-", "-", "-", "not", "identified"]


def test_the_dict_form_carries_every_part():
    cal = _calibration()
    d = cal.as_dict()
    assert (d["valveset"], d["base"], d["clutchctl"], d["date"]) == (1, "paper", "0.9.0", "2026-12-24T10:00:00+00:00")
    assert d["logs"] is cal.logs and d["fit"] is cal.fit and d["plant"] is cal.plant_fields
    assert d["estimates"]["model.Kl"] == {"name": "model.Kl", "unit": "N/m", "preset": 5000.0, "value": 5630.6,
                                          "low": 5500.0, "high": 5760.25, "verdict": "identified", "reason": ""}
    assert d["correlation"] == {"names": ["model.Kl", "friction.Fv"], "matrix": [[1.0, -0.25], [-0.25, 1.0]]}
    assert cal.intervals == {"model.Kl": (5500.0, 5760.25), "friction.Fv": (0.0, math.inf)}


def test_the_table_without_pandas_names_the_extra(monkeypatch):
    monkeypatch.setitem(sys.modules, "pandas", None)
    with pytest.raises(MissingExtra) as e:
        _calibration().table()
    assert str(e.value) == "pandas is not installed (needed for Calibration.table()): pip install 'clutchctl[parquet]'"


def test_the_staircase_climbs_the_stroke_then_comes_down_between_its_stairs():
    """The plan's staircase rests at 1, 2.25, ... 16 mm going up, then at 16.4, 15.15, ... 1.4 mm
    coming down from above the top stair, each further down rest between two up ones (the load curve from below and from above;
    a mutation survivor left one stair up)."""
    for seconds in (60.0, 120.0):
        pts = plan.plan_points(2, seconds)
        stairs = [x for t, x, part in pts if part == "staircase"][::2]   # each rest is two points
        up, down = stairs[:13], stairs[13:]
        np.testing.assert_allclose(up, 1.0 + 1.25 * np.arange(13))
        np.testing.assert_allclose(down, 16.4 - 1.25 * np.arange(13))
        assert len(stairs) == 26
        assert down[0] > up[-1] and all(any(a < x < b for a, b in zip(up, up[1:])) for x in down[1:])
        assert pts[-1][0] == pytest.approx(seconds)


def _columns(n=6):
    return {"x1_meas": np.full(n, 5e-3), "p_meas": np.full(n, 2e5),
            "supply_cmd": np.zeros(n), "exhaust_cmd": np.zeros(n)}


def test_a_run_without_its_columns_names_the_missing_ones():
    cols = _columns()
    del cols["p_meas"], cols["exhaust_cmd"]
    with pytest.raises(CalibrationInputError) as e:
        record_from_run(cols, "bench.csv")
    assert str(e.value) == ("bench.csv: a run file needs the columns x1_meas, p_meas, supply_cmd, "
                            "exhaust_cmd; missing p_meas, exhaust_cmd")


def test_a_runs_commands_both_open_or_not_0_1_are_unknown_ticks():
    """A tick whose commands are not 0 or 1, or open both valves (no controller commands that),
    is a tick of unknown command with the valves taken as closed; the others are the commands
    as bits (supply 1, exhaust 2)."""
    cols = _columns()
    cols["supply_cmd"] = np.array([0, 1, 1, 0.5, np.nan, 0])
    cols["exhaust_cmd"] = np.array([0, 0, 1, 0, 0, 1])
    rec = record_from_run(cols, "r")
    assert rec.cmd_known.tolist() == [True, True, False, False, False, True]
    assert rec.cmd.tolist() == [0, 1, 0, 0, 0, 2] and rec.cmd.dtype == np.uint8
    assert rec.kind == "run" and rec.name == "r"


def test_a_runs_missing_samples_are_nan_whatever_they_are_given_as():
    """NaN or None (a JSON null) in x1 or p is a missing sample, NaN in both of the record's
    signals; numbers of any dtype become float64 [SI] (a mutation survivor kept p as given:
    None failed, float32 stayed float32)."""
    cols = _columns()
    cols["p_meas"] = [2e5, None, 2.5e5, 2e5, 2e5, 2e5]
    cols["x1_meas"] = np.array([5e-3, 5e-3, 5e-3, np.nan, 5e-3, 5e-3], np.float32)
    rec = record_from_run(cols)
    assert rec.x1.dtype == np.float64 and rec.p.dtype == np.float64
    assert np.isnan(rec.x1).tolist() == np.isnan(rec.p).tolist() == [False, True, False, True, False, False]
    assert rec.p[2] == 2.5e5 and rec.x1[0] == np.float32(5e-3)
    cols = _columns()
    cols["p_meas"] = np.full(6, 2e5, np.float32)
    assert record_from_run(cols).p.dtype == np.float64


def test_a_file_that_is_no_calibration_is_named_with_what_is_wrong(tmp_path):
    missing = tmp_path / "none.toml"
    with pytest.raises(ClutchFileError) as e:
        read_clutch_toml(missing)
    assert str(e.value) == f"{missing}: no such file"
    bad = tmp_path / "bad.toml"
    bad.write_text("[calibration\n", encoding="utf-8")
    with pytest.raises(ClutchFileError) as e:
        read_clutch_toml(bad)
    assert str(e.value).startswith(f"{bad}: not a TOML file: ")
    for text in ("[calibration]\nvalveset = 2\n", "[plant]\numax_supply = 0.01\n"):   # one table of the two
        bad.write_text(text, encoding="utf-8")
        with pytest.raises(ClutchFileError) as e:
            read_clutch_toml(bad)
        assert str(e.value) == (f"{bad}: not a clutchctl calibration (no [calibration] and [plant] tables; "
                                "write one with `clutchctl calibrate`)")


def test_the_estimates_table_is_indexed_by_name():
    df = _calibration().table()   # pandas: a test dependency
    assert df.index.tolist() == ["model.Kl", "dead_time", "friction.Fv"] and df.index.name == "name"
    assert df.loc["model.Kl", "value"] == 5630.6 and df.loc["dead_time", "verdict"] == "not identified"
    assert list(df.columns) == ["unit", "preset", "value", "low", "high", "verdict", "reason"]


def test_clutch_toml_is_utf8_whatever_the_locale(tmp_path):
    """to_toml writes UTF-8 under an ASCII locale too (TOML files are UTF-8). The child process
    imports the package from this process's path, so a mutant under test is the one it runs; it
    starts in a UTF-8 locale (its environment, where mutmut names the mutant, decodes as such)
    and switches to the ASCII "C" locale before it writes."""
    import os
    import subprocess
    _calibration().to_toml(tmp_path / "here.toml")   # in-process too (mutmut traces only this process)
    env = dict(os.environ, LC_ALL="C.UTF-8", LANG="C.UTF-8", PYTHONUTF8="0", PYTHONPATH=os.pathsep.join(sys.path))
    if env.get("MUTANT_UNDER_TEST") in ("stats", "fail"):  # mutmut's own passes: the child runs the original
        env["MUTANT_UNDER_TEST"] = ""
    code = ("import locale, sys; locale.setlocale(locale.LC_CTYPE, 'C'); "
            "assert locale.getpreferredencoding(False) != 'UTF-8'; "
            "from clutchctl.calibration.result import Calibration; "
            f"Calibration(2, 'paper', None, {{}}, [], None, {{}}, [{{'name': {ascii(ODD_NAME)}}}]).to_toml(sys.argv[1])")
    path = tmp_path / "clutch.toml"
    subprocess.run([sys.executable, "-c", code, str(path)], env=env, check=True, cwd=tmp_path)
    with open(path, "rb") as f:
        assert tomllib.load(f)["calibration"]["logs"] == [{"name": ODD_NAME, "sha256": "", "kind": ""}]


# --- The measurement noise (fit.estimate_noise) on hand-made records -------------------------

def _quiet_record(x1, p):
    """A record with the valves closed and every command known throughout."""
    from clutchctl.calibration.record import Record
    n = len(x1)
    return Record("quiet", np.asarray(x1, float), np.asarray(p, float), np.zeros(n, np.uint8),
                  np.ones(n, bool), kind="run")


def test_the_noise_of_white_readings_is_their_standard_deviation_channel_by_channel():
    """Independent Gaussian readings: their first differences have sd sigma sqrt 2, and the
    median absolute deviation of a normal is 0.6745 sd, so the estimate is sigma, each channel its
    own (2 um and 300 Pa here; 20,000 readings: the estimator's error is about 1 %)."""
    from clutchctl.calibration import fit as F
    rng = np.random.default_rng(5)
    n = 20000
    noise = F.estimate_noise([_quiet_record(5e-3 + 2e-6 * rng.standard_normal(n),
                                            1.5e5 + 300.0 * rng.standard_normal(n))])
    assert noise.x1 == pytest.approx(2e-6, rel=0.04)
    assert noise.p == pytest.approx(300.0, rel=0.04)
    assert noise.x1_q is None and noise.p_q is None


def test_a_steady_drift_with_the_valves_closed_is_no_noise():
    """The differences are taken about their median: a piston creeping at a steady 2 mm/s and a
    pressure leaking at a steady 2 bar/s (valves closed) give the same estimate as the same
    noise without the drift."""
    from clutchctl.calibration import fit as F
    rng = np.random.default_rng(6)
    n = 2000
    ex, ep = 1e-6 * rng.standard_normal(n), 200.0 * rng.standard_normal(n)
    k = np.arange(n)
    still = F.estimate_noise([_quiet_record(5e-3 + ex, 6e5 + ep)])
    drift = F.estimate_noise([_quiet_record(5e-3 + 2e-6 * k + ex, 6e5 - 200.0 * k + ep)])
    assert drift.x1 == pytest.approx(still.x1, rel=1e-6) and drift.p == pytest.approx(still.p, rel=1e-6)
    assert still.x1 == pytest.approx(1e-6, rel=0.15) and still.p == pytest.approx(200.0, rel=0.15)


def test_ten_quiet_differences_are_enough_and_fewer_give_the_floors():
    """Below 10 quiet differences the estimate is its floor, 0.5 um and 1 Pa; from 10 on it is
    the data's (here noise of 20 um and 500 Pa)."""
    from clutchctl.calibration import fit as F
    rng = np.random.default_rng(7)
    x, p = 5e-3 + 20e-6 * rng.standard_normal(11), 1.5e5 + 500.0 * rng.standard_normal(11)
    ten = F.estimate_noise([_quiet_record(x, p)])            # 11 readings: 10 differences
    assert 10e-6 < ten.x1 < 40e-6 and 250.0 < ten.p < 1000.0
    nine = F.estimate_noise([_quiet_record(x[:10], p[:10])])
    assert (nine.x1, nine.p) == (0.5e-6, 1.0)


def test_readings_quieter_than_the_floor_or_constant_give_the_floor():
    """A sensor quieter than 0.5 um and 1 Pa, or one whose readings never change, is taken at
    those floors."""
    from clutchctl.calibration import fit as F
    rng = np.random.default_rng(8)
    n = 500
    quiet = F.estimate_noise([_quiet_record(5e-3 + 1e-8 * rng.standard_normal(n), 1.5e5 + 0.01 * rng.standard_normal(n))])
    constant = F.estimate_noise([_quiet_record(np.full(n, 5e-3), np.full(n, 1.5e5))])
    assert (quiet.x1, quiet.p) == (0.5e-6, 1.0)
    assert (constant.x1, constant.p) == (0.5e-6, 1.0)


def test_readings_on_a_coarse_grid_that_mostly_repeat_have_the_steps_noise():
    """Readings quantised coarsely (10 um, 100 Pa) against their noise mostly repeat: the median
    difference is 0, and the noise is then that of the rounding, step / sqrt 12, from the
    smallest change seen."""
    from clutchctl.calibration import fit as F
    rng = np.random.default_rng(9)
    n = 5000

    def grid(base, step):   # 0.4 step above a level, noise 0.1 step: a change on ~27 % of ticks
        return step * np.round((base + 0.4 * step + 0.1 * step * rng.standard_normal(n)) / step)

    x, p = grid(5e-3, 10e-6), grid(1.5e5, 100.0)
    d = np.diff(p)
    assert 0.1 < np.mean(d != 0) < 0.45 and np.min(np.abs(d[d != 0])) == pytest.approx(100.0)
    noise = F.estimate_noise([_quiet_record(x, p)])
    assert noise.x1 == pytest.approx(10e-6 / math.sqrt(12.0), rel=1e-9)
    assert noise.p == pytest.approx(100.0 / math.sqrt(12.0), rel=1e-9)


# ------------------------------------------------------------- the pipeline's small rules
def test_the_fit_percent_is_matlab_compares():
    """100 (1 - |y - y^| / |y - mean y|): 100 for a perfect model, 0 for the mean, below 0 for
    worse; NaN where y has no variation or fewer than 2 samples pair up (NaN pairs skipped)."""
    from clutchctl.calibration.pipeline import _compare_fit
    y = np.array([0.0, 1.0, 2.0, 3.0])
    assert _compare_fit(y, y) == 100.0
    assert _compare_fit(y, np.full(4, 1.5)) == 0.0
    assert _compare_fit(y, np.array([0.0, 1.0, 2.0, 4.0])) == pytest.approx(100.0 * (1.0 - 1.0 / math.sqrt(5.0)))
    assert _compare_fit(y, 2.0 * y) < 0.0
    assert math.isnan(_compare_fit(np.full(4, 2.0), np.full(4, 2.0)))
    assert math.isnan(_compare_fit(np.array([1.0, np.nan, 3.0]), np.array([np.nan, 2.0, 3.0])))
    both = np.array([0.0, np.nan, 1.0, 2.0, 3.0])
    assert _compare_fit(both, np.array([0.0, 7.0, 1.0, 2.0, 4.0])) == pytest.approx(100.0 * (1.0 - 1.0 / math.sqrt(5.0)))


def test_the_verdicts_edges_relative_and_for_latencies():
    """A 95 % half-width within 10 % of the value is identified, within 50 % weak, beyond it or
    infinite (or the singular-information marker above 1e90) not identified; latencies by their
    absolute half-width, 0.3 ms and 1 ms."""
    from clutchctl.calibration import fit as F
    from clutchctl.calibration.pipeline import _verdict
    assert F.IDENTIFIED_REL == 0.10 and F.WEAK_REL == 0.50
    assert F.IDENTIFIED_LAT == 0.3e-3 and F.WEAK_LAT == 1.0e-3
    assert not F.PARAMS["model.Kl"].latency and F.PARAMS["latency.supply_open"].latency
    assert _verdict("model.Kl", 1000.0, 100.0) == ("identified", "")
    assert _verdict("model.Kl", -1000.0, 100.0) == ("identified", "")
    assert _verdict("model.Kl", 1000.0, 100.01) == ("weak", "95 % interval +-10 %")
    assert _verdict("model.Kl", 1000.0, 500.0) == ("weak", "95 % interval +-50 %")
    assert _verdict("model.Kl", 1000.0, 500.5) == ("not identified", "95 % interval +-50 % of the value (> 50 %)")
    assert _verdict("model.Kl", 0.0, 1e-6)[0] == "not identified"
    for hw in (math.inf, math.nan, 2e90):
        assert _verdict("model.Kl", 1000.0, hw) == (
            "not identified", "no sample of the data is sensitive to it (singular information)")
    assert _verdict("model.Kl", 1e92, 1e89)[0] == "identified"
    lat = "latency.supply_open"
    assert _verdict(lat, 5e-3, 0.3e-3) == ("identified", "")
    assert _verdict(lat, 5e-3, 0.31e-3) == ("weak", "95 % interval +-0.31 ms")
    assert _verdict(lat, 5e-3, 1.0e-3) == ("weak", "95 % interval +-1.00 ms")
    assert _verdict(lat, 5e-3, 1.2e-3) == ("not identified", "95 % interval +-1.20 ms (> 1 ms)")
    assert _verdict(lat, 0.0, 0.1e-3) == ("identified", "")  # absolute: a zero latency is no obstacle


@pytest.mark.parametrize("valveset", [1, 2])
def test_another_valvesets_traffic_is_named_by_its_supply_latency(valveset):
    """The supply opening latency nearer the other valveset's preset, and more than 1.5 ms from
    this one's, is that valveset's traffic: one line naming --valveset; nearer this one's, or
    within 1.5 ms of it, passes."""
    from clutchctl import _core
    from clutchctl.calibration import fit as F
    from clutchctl.calibration.pipeline import _check_valveset_traffic
    from clutchctl.params import plant_preset
    lat = {v: F.get_value(_core.valveset_plant(v, plant_preset("truck")), "latency.supply_open") for v in (1, 2)}
    mine, theirs = lat[valveset], lat[3 - valveset]
    assert abs(mine - theirs) > 3e-3  # the rule needs presets this far apart
    _check_valveset_traffic({"latency.supply_open": mine}, valveset, "truck")
    _check_valveset_traffic({"latency.supply_open": mine + 0.4 * (theirs - mine)}, valveset, "truck")
    with pytest.raises(CalibrationInputError) as e:
        _check_valveset_traffic({"latency.supply_open": theirs}, valveset, "truck")
    assert f"like valveset {3 - valveset}'s" in str(e.value) and f"(give --valveset {3 - valveset})" in str(e.value)
    assert "\n" not in str(e.value)
    with pytest.raises(CalibrationInputError):
        _check_valveset_traffic({"latency.supply_open": mine + 0.6 * (theirs - mine)}, valveset, "truck")
    near = mine + 1.4e-3 * (1 if theirs > mine else -1)  # nearer theirs would need them < 2.8 ms apart
    _check_valveset_traffic({"latency.supply_open": near}, valveset, "truck")
    # The paper's valves have no latency on either valveset: equally near both, never the other's.
    _check_valveset_traffic({"latency.supply_open": 3e-3}, valveset, "paper")


def test_lost_frames_between_alive_counters_wrap_at_15():
    from clutchctl.calibration.record import _counter_step
    assert _counter_step(None, 7) == 0
    assert [_counter_step(3, n) for n in (4, 5, 6)] == [0, 1, 2]
    assert _counter_step(14, 0) == 0 and _counter_step(13, 1) == 2
    assert _counter_step(5, 5) == 14  # the same counter again: a whole cycle lost, not none


def _rests_on_curve(model, Kl, Ml, Ll, Ff, xs_mm, directions):
    from clutchctl.calibration import fit as F
    from clutchctl.fitting import fl
    out = []
    for i, (x_mm, d) in enumerate(zip(xs_mm, directions)):
        x = x_mm * 1e-3
        force = fl(np.array([x]), Kl, Ml, Ll)[0] + d * Ff
        out.append(F.Rest(0, 100 * i, 100 * i + 50, x, model.P0 + force / model.A, d))
    return out


def test_stage_a_finds_the_load_curve_and_friction_band_of_exact_rests():
    """Rests on eq (22) with the friction band +-Ff by direction: stage A returns the curve and
    the band; rests with no move before them or within 0.3 mm of a stop are not load points."""
    from clutchctl import _core
    from clutchctl.calibration import fit as F
    from clutchctl.params import plant_preset
    model = _core.valveset_plant(2, plant_preset("truck")).model
    truth = dict(Kl=1.1 * model.Kl, Ml=0.9 * model.Ml, Ll=1.05 * model.Ll, Ff=140.0)
    xs = [1.0, 3.0, 5.0, 7.0, 9.0, 11.0, 13.0, 15.0]
    rests = (_rests_on_curve(model, *truth.values(), xs, [1] * 8)
             + _rests_on_curve(model, *truth.values(), [x + 0.5 for x in xs], [-1] * 8))
    noise_free = F.fit_rests(rests, model, model.x1_max)
    assert noise_free.Kl == pytest.approx(truth["Kl"], rel=1e-4)
    assert noise_free.Ml == pytest.approx(truth["Ml"], rel=1e-4)
    assert noise_free.Ll == pytest.approx(truth["Ll"], rel=1e-4)
    assert noise_free.F == pytest.approx(truth["Ff"], rel=1e-3)
    assert noise_free.used == 16 and noise_free.residual_n < 1e-3
    # Off-curve rests that must be left out: no move before it, on the lower stop, on the upper.
    bad = _rests_on_curve(model, 0.0, 0.0, 1.0, 0.0, [6.0, 0.2, model.x1_max * 1e3 - 0.1], [0, 1, -1])
    again = F.fit_rests(rests + bad, model, model.x1_max)
    assert again.used == 16 and again.Kl == pytest.approx(truth["Kl"], rel=1e-4)
    with pytest.raises(CalibrationInputError, match="only 5 rests after a move"):
        F.fit_rests(rests[:5] + bad, model, model.x1_max)
    with pytest.raises(CalibrationInputError, match=r"span only 2\.50 mm"):
        F.fit_rests(_rests_on_curve(model, *truth.values(), [5.0, 5.5, 6.0, 6.5, 7.0, 7.5], [1, -1] * 3),
                    model, model.x1_max)


def test_a_rests_direction_is_that_of_the_last_motion_onto_it():
    """Rests begin quiet_ticks after the last command; a rest with no tick clearly elsewhere since
    the previous one has direction 0; otherwise the sign of the arrival from the last such tick
    (an overshoot above that comes back down is a rest from above)."""
    from clutchctl.calibration import fit as F
    from clutchctl.calibration.record import Record
    x = np.concatenate([np.full(100, 5e-3),                      # rest 1: no move before it
                        np.linspace(5e-3, 7e-3, 10), np.full(100, 7e-3),   # up: +1
                        np.linspace(7e-3, 9e-3, 10), np.linspace(9e-3, 8e-3, 10), np.full(100, 8e-3),  # overshoot: -1
                        np.linspace(8e-3, 4e-3, 10), np.full(100, 4e-3)])  # down: -1
    cmd = np.zeros(x.size, np.uint8)
    cmd[100:110] = 1
    cmd[210:230] = 1
    cmd[330:340] = 2
    p = 1.5e5 + 1e7 * x
    rec = Record("moves", x, p, cmd, np.ones(x.size, bool), kind="run")
    rests = F.find_rests(rec, 3, F.Noise(x1=5e-6, p=200.0), quiet_ticks=5)
    assert [r.direction for r in rests] == [0, 1, -1, -1]
    assert [r.x1 for r in rests] == pytest.approx([5e-3, 7e-3, 8e-3, 4e-3])
    assert [r.begin for r in rests] == [5, 115, 235, 345] and [r.end for r in rests] == [100, 210, 330, 440]
    assert {r.record for r in rests} == {3}
    assert rests[1].p == pytest.approx(1.5e5 + 1e7 * 7e-3)


def test_stage_as_edges_rms_and_messages():
    """The stroke's ends: a rest exactly STOP_MARGIN from a stop is not a load point; 3 mm of span
    exactly is enough; the rms residual has n - 4 degrees of freedom; the messages say what is
    missing and how to get it, in mm."""
    from clutchctl import _core
    from clutchctl.calibration import fit as F
    from clutchctl.fitting import fl
    from clutchctl.params import plant_preset
    model = _core.valveset_plant(2, plant_preset("truck")).model
    th = (model.Kl, model.Ml, model.Ll, 120.0)
    xs = [2.0, 4.0, 6.0, 8.0, 10.0, 12.0]
    base = _rests_on_curve(model, *th, xs, [1, -1] * 3)
    edge = _rests_on_curve(model, *th, [F.STOP_MARGIN * 1e3, (model.x1_max - F.STOP_MARGIN) * 1e3], [1, -1])
    assert F.fit_rests(base + edge, model, model.x1_max).used == 6
    three = _rests_on_curve(model, *th, [5.0, 5.5, 6.0, 7.0, 7.5, 8.0], [1, -1] * 3)
    assert 8.0 * 1e-3 - 5.0 * 1e-3 == 3e-3  # exactly the least span, in doubles
    assert F.fit_rests(three, model, model.x1_max).used == 6
    # Rests 20 N off the curve at random: the rms residual has n - 4 degrees of freedom.
    rng = np.random.default_rng(2)
    noisy = []
    for r in _rests_on_curve(model, *th, [1.0 + 1.25 * i for i in range(12)], [1, -1] * 6):
        noisy.append(F.Rest(r.record, r.begin, r.end, r.x1, r.p + 20.0 * rng.standard_normal() / model.A,
                            r.direction))  # 20 N of force noise
    A = F.fit_rests(noisy, model, model.x1_max)
    x = np.array([r.x1 for r in noisy])
    s = np.array([r.direction for r in noisy], float)
    resid = model.A * (np.array([r.p for r in noisy]) - model.P0) - fl(x, A.Kl, A.Ml, A.Ll) - s * A.F
    assert A.residual_n == pytest.approx(math.sqrt(resid @ resid / (12 - 4)), rel=1e-9)
    assert 5.0 < A.residual_n < 60.0
    with pytest.raises(CalibrationInputError) as e:
        F.fit_rests(base[:5], model, model.x1_max)
    assert str(e.value) == ("only 5 rests after a move, off the stops: the load curve needs at least 6, across "
                            "the stroke (run the calibration plan: clutchctl calibrate plan)")
    narrow = _rests_on_curve(model, *th, [5.0, 5.5, 6.0, 6.5, 7.0, 7.9949], [1, -1] * 3)
    with pytest.raises(CalibrationInputError) as e:
        F.fit_rests(narrow, model, model.x1_max)
    assert str(e.value) == ("the rests span only 2.99 mm of stroke: the load curve needs rests across it "
                            "(run the calibration plan)")


def test_the_verdicts_messages_round_as_printed():
    """The half-widths in the reasons, in ms and % as a person reads them (values near a rounding
    edge, so that the unit's factor shows), and a half-width of exactly 1e90 is still a number."""
    from clutchctl.calibration.pipeline import _verdict
    lat = "latency.supply_open"
    assert _verdict(lat, 5e-3, 0.9949e-3) == ("weak", "95 % interval +-0.99 ms")
    assert _verdict(lat, 5e-3, 4.9949e-3) == ("not identified", "95 % interval +-4.99 ms (> 1 ms)")
    assert _verdict("model.Kl", 1000.0, 394.9) == ("weak", "95 % interval +-39 %")
    assert _verdict("model.Kl", 1e91, 1e90) == ("identified", "")


def test_the_other_valvesets_message_gives_each_latency_in_ms():
    from clutchctl import _core
    from clutchctl.calibration import fit as F
    from clutchctl.calibration.pipeline import _check_valveset_traffic
    from clutchctl.params import plant_preset
    mine = F.get_value(_core.valveset_plant(1, plant_preset("truck")), "latency.supply_open")
    theirs = F.get_value(_core.valveset_plant(2, plant_preset("truck")), "latency.supply_open")
    with pytest.raises(CalibrationInputError) as e:  # 4.9949 ms: the factor's 0.1 % would show
        _check_valveset_traffic({"latency.supply_open": 4.9949e-3}, 1, "truck")
    assert str(e.value) == (f"the supply valve opens 4.99 ms after its command, like valveset 2's "
                            f"({theirs * 1e3:.2f} ms), not valveset 1's ({mine * 1e3:.2f} ms): is this valveset "
                            "2's traffic? (give --valveset 2)")
    assert f"{theirs * 1e3:.2f} {mine * 1e3:.2f}" == "5.00 0.67"


def test_the_fit_percent_needs_two_pairs_and_works_in_metres():
    from clutchctl.calibration.pipeline import _compare_fit
    assert _compare_fit(np.array([0.0, 2.0]), np.array([0.0, 2.0])) == 100.0  # two pairs are enough
    assert math.isnan(_compare_fit(np.array([0.0, np.nan, 2.0]), np.array([np.nan, 1.0, 2.0])))
    y = np.array([5e-3, 6e-3, 7e-3])  # a position [m]: |y - mean y| is far below 1
    assert _compare_fit(y, np.array([5e-3, 6e-3, 8e-3])) == pytest.approx(100.0 * (1.0 - 1e-3 / math.sqrt(2e-6)))


def _piecewise_record(parts, p_of_x=lambda x: 1.5e5 + 1e7 * x):
    """A record from (x1 [m] or (from, to) ramp, ticks, command) parts."""
    from clutchctl.calibration.record import Record
    xs, cmds = [], []
    for x, n, c in parts:
        xs.append(np.linspace(x[0], x[1], n) if isinstance(x, tuple) else np.full(n, float(x)))
        cmds.append(np.full(n, c, np.uint8))
    x = np.concatenate(xs)
    return Record("parts", x, p_of_x(x), np.concatenate(cmds), np.ones(x.size, bool), kind="run")


def test_find_rests_edges_odd_runs_and_the_previous_rest():
    """Odd run lengths (every tick scanned once), a rest exactly min_ticks long after its quiet
    ticks, a disturbed closed run followed by a good one, and a rest with no move since the
    previous rest (direction 0 even though the piston moved before that one); the first tick of
    the record counts as where the piston came from."""
    from clutchctl.calibration import fit as F
    q, m = 5, F.REST_MIN_TICKS
    rec = _piecewise_record([
        (3e-3, 1, 0),                      # tick 0: where it came from (2 mm below)
        (5e-3, q + 30, 0),                 # rest 1 at [q, 36): +1 from tick 0, in its quiet ticks
        ((5e-3, 7e-3), 11, 1),             # an odd number of supply ticks
        (7e-3, q + m, 0),                  # rest 2: exactly min_ticks after its quiet ticks
        (7e-3, 3, 2),                      # a pulse that does not move the piston
        (7e-3, q + 30, 0),                 # rest 3: no move since rest 2: direction 0
        ((7e-3, 9e-3), 9, 1),
        (9e-3, q + m - 1, 0),              # one tick too short: no rest
        (9e-3, 1, 1),
        (9e-3, q + 25, 0),                 # rest 4: +1 (the move before the short run)
        (9e-3, 1, 2),
        (9e-3, q + 20, 0),                 # closed, but it slides 0.1 mm 10 ticks before its end:
        (8.9e-3, 10, 0),                   #   too short a still tail, no rest
        (8.9e-3, 1, 2),
        (8.9e-3, q + 30, 0),               # rest 5: the scan goes on past that run
    ])
    rests = F.find_rests(rec, 0, F.Noise(x1=5e-6, p=200.0), quiet_ticks=q)
    assert [round(r.x1 * 1e3, 6) for r in rests] == [5.0, 7.0, 7.0, 9.0, 8.9]
    assert [r.direction for r in rests] == [1, 1, 0, 1, -1]
    starts = np.cumsum([0, 1, q + 30, 11, q + m, 3, q + 30, 9, q + m - 1, 1, q + 25, 1, q + 20, 10, 1])
    assert [r.begin for r in rests] == [q, starts[3] + q, starts[5] + q, starts[9] + q, starts[14] + q]
    assert [r.end for r in rests] == [starts[2], starts[4], starts[6], starts[10], rec.x1.size]
    assert rests[1].end - rests[1].begin == m


def test_find_rests_bands_by_the_noise_and_their_floors():
    """A rest starts after the last tick outside 4 sigma of its tail's median (10 um and 1500 Pa at
    least; exactly on the band is inside), and a move counts for the direction beyond 3 bands (30
    um at least). Dyadic values, so that the edges are exact in doubles."""
    from clutchctl.calibration import fit as F
    q = 5
    x0, p0 = 2.0 ** -7, 2.0 ** 18          # 7.8125 mm, 2.62 bar
    sx, sp = 2.0 ** -18, 512.0             # bands 2^-16 m (15.3 um) and 2048 Pa
    bx, bp = 4 * sx, 4 * sp

    def one(x_first, p_first, noise=F.Noise(x1=sx, p=sp)):
        x = np.full(q + 40, x0)
        p = np.full(q + 40, p0)
        x[q], p[q] = x_first, p_first      # the first tick after the quiet ones
        from clutchctl.calibration.record import Record
        rec = Record("b", x, p, np.zeros(x.size, np.uint8), np.ones(x.size, bool), kind="run")
        (r,) = F.find_rests(rec, 0, noise, quiet_ticks=q)
        return r.begin
    assert one(x0 + bx, p0) == q and one(x0 + 1.25 * bx, p0) == q + 1   # on the band: in; beyond: out
    assert one(x0, p0 + bp) == q and one(x0, p0 + 1.125 * bp) == q + 1
    quiet = F.Noise(x1=1e-7, p=10.0)                                     # the floors then
    assert one(x0 + 2.0 ** -17, p0, quiet) == q                          # 7.6 um < 10 um
    assert one(x0 + 2.0 ** -16, p0, quiet) == q + 1                      # 15.3 um > 10 um
    assert one(x0, p0 + 1500.0, quiet) == q and one(x0, p0 + 1500.5, quiet) == q + 1
    # The direction's threshold: 3 bands (45.8 um here) from the rest.
    from clutchctl.calibration.record import Record
    for away, d in ((3.5 * bx, 1), (3 * bx, 0), (2.5 * bx, 0)):  # exactly 3 bands away: not beyond
        x = np.concatenate([np.full(3, x0 - away), np.full(q + 40, x0)])
        cmd = np.zeros(x.size, np.uint8)
        cmd[:3] = 1  # supplying up from below
        rec = Record("d", x, np.full(x.size, p0), cmd, np.ones(x.size, bool), kind="run")
        (r,) = F.find_rests(rec, 0, F.Noise(x1=sx, p=sp), quiet_ticks=q)
        assert r.direction == d, away


def test_a_jump_across_the_rest_counts_from_its_last_side():
    """The direction is that of the last tick beyond the threshold, not of the one before it: down
    past the rest, then up onto it, is a rest from below."""
    from clutchctl.calibration import fit as F
    rec = _piecewise_record([(7e-3, 30, 0), (7.4e-3, 1, 1), (6.6e-3, 1, 1), (7e-3, 45, 0)])
    rests = F.find_rests(rec, 0, F.Noise(x1=5e-6, p=200.0), quiet_ticks=5)
    assert [r.direction for r in rests] == [0, 1]


def test_stage_a_is_robust_to_one_odd_rest():
    """One rest 2 kN off the curve (a stop taken for a rest, a stuck reading): the soft-L1 loss of
    stage A keeps the curve within 1 % of fl(16 mm) (0.07 %); plain least squares moves it by 3.9 %."""
    from clutchctl import _core
    from clutchctl.calibration import fit as F
    from clutchctl.fitting import fl
    from clutchctl.params import plant_preset
    model = _core.valveset_plant(2, plant_preset("truck")).model
    th = (model.Kl, model.Ml, model.Ll, 120.0)
    xs = [1.0 + 1.0 * i for i in range(16)]
    rests = _rests_on_curve(model, *th, xs, [1, -1] * 8)
    odd = rests[10]
    rests[10] = F.Rest(odd.record, odd.begin, odd.end, odd.x1, odd.p + 2000.0 / model.A, odd.direction)
    A = F.fit_rests(rests, model, model.x1_max)
    x = np.linspace(1e-3, 16e-3, 31)
    scale = abs(fl(np.array([16e-3]), *th[:3])[0])
    worst = np.max(np.abs(fl(x, A.Kl, A.Ml, A.Ll) - fl(x, *th[:3]))) / scale
    assert worst < 0.01, worst


def _bus(ticks, sensor_lost=(), valve_lost=()):
    """Frames of a bus at 1 kHz: a sensor frame then a valve command each tick, with E2E counters
    0..14; the ticks in sensor_lost / valve_lost lose that frame (its counter still advances)."""
    from clutchctl import _core
    from clutchctl.calibration.record import Frames
    can, ids = _core.can, _core.node.CanIds()
    ts, cid, data = [], [], []
    for k in range(ticks):
        s = can.SensorFrame()
        s.x1_m, s.p_pa, s.counter = 5e-3, 2e5, k % 15
        v = can.ValveCmdFrame()
        v.supply, v.exhaust, v.counter = k % 2 == 0, False, k % 15
        for frame, lost, i in ((s, sensor_lost, ids.sensor), (v, valve_lost, ids.valve_cmd)):
            if k not in lost:
                ts.append(k * 1e-3 + (0.0 if i == ids.sensor else 2e-4))
                cid.append(i)
                data.append(np.frombuffer(can.encode(frame), np.uint8))
    n = len(ts)
    return Frames(ts=np.array(ts), can_id=np.array(cid, np.int64), extended=np.zeros(n, bool),
                  error=np.zeros(n, bool), dlc=np.full(n, 8, np.uint8), data=np.array(data))


def test_lost_frames_are_counted_per_kind_and_reported_under_lost():
    from clutchctl.calibration.record import record_from_frames
    rec = record_from_frames(_bus(40, sensor_lost={10}, valve_lost={20, 21, 30}), name="bench.log")
    counts = rec.frames
    assert counts.lost == {"sensor": 1, "valve": 3}
    assert counts.sensor_ok == 39 and counts.valve_ok == 37
    assert counts.as_dict() == {"sensor_ok": 39, "valve_ok": 37, "dropped": {}, "lost": {"sensor": 1, "valve": 3},
                                "other": 0, "error_frames": 0}
    assert rec.name == "bench.log" and len(rec) == 40
    assert not rec.cmd_known[20] and rec.cmd_known[19] and rec.cmd[18] == 1 and rec.cmd[19] == 0
    assert np.isnan(rec.x1[10]) and rec.x1[11] == pytest.approx(5e-3, abs=1e-6)


def test_a_candump_logs_record_is_named_by_its_file(tmp_path):
    from clutchctl.calibration.record import load_record
    fr = _bus(30)
    lines = [f"({t:.6f}) can0 {int(i):03X}#{bytes(d).hex().upper()}" for t, i, d in zip(fr.ts, fr.can_id, fr.data)]
    path = tmp_path / "bench_run_3.log"
    path.write_text("\n".join(lines) + "\n")
    rec = load_record(str(path))
    assert rec.name == "bench_run_3.log" and rec.kind == "can" and rec.frames.sensor_ok == 30


# ------------------------------------------------------------------ the design bootstrap's parts
def _rest_record(step_p, seed=3):
    """Ten quiet rests of 2000 ticks at spread levels; pressure under 200 Pa of noise, read on a
    grid of ``step_p`` [Pa] (1: a log's own resolution; 1000: the truck ECU's ADC), position
    under 5 um read at 0.5 um."""
    from clutchctl.calibration import fit as F
    rng = np.random.default_rng(seed)
    n = 20000
    lv = np.repeat(np.linspace(1.2e5, 4.4e5, 10) + 137.0, 2000)
    xv = np.repeat(np.linspace(2e-3, 14e-3, 10), 2000)
    p = np.round((lv + 200.0 * rng.standard_normal(n)) / step_p) * step_p
    x1 = np.round((xv + 5e-6 * rng.standard_normal(n)) / 0.5e-6) * 0.5e-6
    rec = _quiet_record(x1, p)
    rests = [F.Rest(0, k * 2000, (k + 1) * 2000, float(xv[k * 2000]), float(lv[k * 2000]), 0) for k in range(10)]
    return rec, rests, F.estimate_noise([rec])


def test_the_repeats_sensors_are_the_logs_an_adc_step_only_where_coarse():
    """The replicates read as the log's sensors do: the ECU's 1000 Pa steps with the 200 Pa of
    noise under them; a log's own 1 Pa / 0.5 um resolution is no ADC (the noise measured, no
    step: taken as a step, its noise would be a fraction of it and the repeats noise-free)."""
    from clutchctl.calibration.pipeline import _sensors_seen
    rec, rests, noise = _rest_record(1000.0)
    s = _sensors_seen([rec], rests, noise)
    assert s["p_quant"] == pytest.approx(1000.0) and s["p_noise"] == pytest.approx(200.0, rel=0.15)
    assert s["x1_quant"] == 0.0 and s["x1_noise"] == noise.x1 and 4.5e-6 < noise.x1 < 5.5e-6
    rec, rests, noise = _rest_record(1.0)
    s = _sensors_seen([rec], rests, noise)
    assert s["p_quant"] == 0.0 and s["p_noise"] == noise.p and 185.0 < noise.p < 215.0


def test_readings_on_no_grid_have_no_quantiser():
    """Readings with continuous noise (no ADC grid in their differences) have no quantiser on
    either channel: None, as for a grid too fine to bias the readings."""
    from clutchctl.calibration import fit as F
    rng = np.random.default_rng(4)
    rec, rests, _ = _rest_record(1000.0)
    smooth = _quiet_record(rec.x1 + 1e-7 * rng.standard_normal(len(rec)), rec.p + 50.0 * rng.standard_normal(len(rec)))
    assert F.find_quantisers([smooth], rests) == {"x1": None, "p": None}
    assert F.find_quantisers([rec], rests)["x1"] is None     # 0.5 um steps under 5 um of noise: no ADC


class _FakeStage:
    def __init__(self, values):
        self.values, self.names = dict(values), list(values)


LAT = "latency.supply_open"
# The stage C solution the design tests give: a load, a valve capacity and a latency (which the
# replicates' truth sets as dead time + the valve's delay).
SOLUTION = {"model.Kl": 5000.0, "umax_supply": 0.01, LAT: 6e-3}


def _truck():
    from clutchctl import _core
    from clutchctl.params import plant_preset
    preset = _core.valveset_plant(2, plant_preset("truck"))
    preset.supply_tank.enabled = False
    return preset


class _Estimator:
    """pipeline._solve replaced, with its signature: each call's arguments are written to a file as
    one JSON line (so that the calls in a forked worker are seen too; the preset by its id(), which
    a forked worker shares), and it returns ``returns(i)`` for replicate i, or raises it; i is read
    from the noise seed of the plant the replicate's runs were simulated on (DESIGN_SEED + 1000 i
    + j), None for a call before any replicate (calibrate's own on the log)."""

    def __init__(self, monkeypatch, path, returns):
        from clutchctl import sim
        from clutchctl.calibration import pipeline
        self.path, self.plants = path, []
        real_simulate = sim.simulate
        replicate = {}

        def simulate(ref, ctl, vs, plant):
            self.plants.append(plant)
            replicate["i"] = (plant.seed - pipeline.DESIGN_SEED) // 1000
            return real_simulate(ref, ctl, vs, plant=plant)

        def solve(recs, vs, base, preset, max_iterations, restarts, quantiser, workers, bar=None):
            with open(path, "a") as f:
                f.write(json.dumps(dict(pid=os.getpid(), logs=len(recs), vs=vs, base=base, preset=id(preset),
                                        max_iterations=max_iterations, restarts=restarts, quantiser=quantiser,
                                        workers=workers, bar=bar is not None)) + "\n")
            out = returns(replicate.get("i"))
            if isinstance(out, Exception):
                raise out
            return SimpleNamespace(C=_FakeStage(out)) if isinstance(out, dict) else out
        monkeypatch.setattr(pipeline, "_solve", solve)
        monkeypatch.setattr(sim, "simulate", simulate)

    def take(self):
        """The calls so far, in the order written; forgotten."""
        if not self.path.exists():
            return []
        calls = [json.loads(line) for line in self.path.read_text().splitlines()]
        self.path.unlink()
        return calls


class _Bar:
    def __init__(self):
        self.notes = []

    def advance(self, n=1, note=""):
        self.notes += [note] * n


def _design(est, reps=4, workers=1, max_iterations=7, restarts=2, quantiser=True):
    """_design_halfwidths on a 50 ms plan and two logs, with SOLUTION as stage C's and the
    estimator ``est``."""
    from clutchctl.calibration import pipeline
    preset = _truck()
    rec, rests, noise = _rest_record(1000.0)
    bar = _Bar()
    hw, st = pipeline._design_halfwidths([rec, rec], rests, noise, _FakeStage(SOLUTION), 2, "truck", preset,
                                         np.zeros(50), reps, max_iterations, restarts, quantiser, workers, bar)
    return SimpleNamespace(hw=hw, stats=st, calls=est.take(), notes=bar.notes, preset=preset)


def _around(kl_offsets, umax_offsets=None):
    """Replicate i's estimates: SOLUTION moved by the i-th offsets."""
    umax_offsets = umax_offsets or [0.0] * len(kl_offsets)
    return lambda i: {"model.Kl": 5000.0 + kl_offsets[i], "umax_supply": 0.01 + umax_offsets[i], LAT: 6e-3}


def test_the_design_half_width_is_t_times_the_rms_about_the_truth(monkeypatch, tmp_path):
    """Four replicates at Kl 5000 + (10, -10, 30, 10) N/m around a truth of 5000: the half-width
    is t(0.975, 4) x rms = 2.776 x 17.32 N/m (about the truth, so a bias widens it: the
    replicates' own standard deviation is 16.3); each replicate runs the plan once per log (2)
    with its own sensor seeds, and is calibrated by the estimator with the valveset, base,
    preset, iterations, restarts and quantiser option given, serially (workers 1: workers=1 runs
    the replicates in this process); the progress advances once a replicate."""
    from scipy import stats
    offs = [10.0, -10.0, 30.0, 10.0]
    est = _Estimator(monkeypatch, tmp_path / "calls.jsonl", _around(offs))
    plants = est.plants
    d = _design(est)
    assert d.calls == [dict(pid=os.getpid(), logs=2, vs=2, base="truck", preset=id(d.preset), max_iterations=7,
                            restarts=2, quantiser=True, workers=1, bar=False)] * 4
    assert d.notes == ["design bootstrap"] * 4
    rms = math.sqrt(np.mean(np.square(offs)))
    assert d.hw[0] == pytest.approx(stats.t.ppf(0.975, 4) * rms, rel=1e-12) and d.hw[1] == d.hw[2] == 0.0
    st = d.stats
    assert st["design_replicates"] == 4 and st["design_failed"] == 0
    assert st["design_estimates"]["model.Kl"] == [5000.0 + o for o in offs]
    assert st["design_max_mean_shift_sd"] == pytest.approx(10.0 / np.std(offs, ddof=1))
    got = [c.seed for c in plants]
    assert len(set(got)) == 8 and got[:2] == [7100, 7101] and got[2] == 8100
    assert all(c.p_quant == pytest.approx(1000.0) and 150 < c.p_noise < 250 for c in plants)
    # The replicates' truth is the solution given (stage C's), not the preset: its supply latency
    # is the dead time and the valve's delay.
    assert all(c.model.Kl == 5000.0 and c.umax_supply == 0.01 for c in plants)
    assert all(c.dead_time + c.supply_open_delay == pytest.approx(6e-3, abs=1e-15) for c in plants)


def test_the_mean_shift_is_in_each_parameters_own_standard_deviations_whatever_its_scale(monkeypatch, tmp_path):
    """umax_supply's replicates 0.01 + (3, 3, 3, 1) x 1e-4 kg/s lie 2.5 of their standard
    deviations (1e-4) above the truth on average, Kl's (above) 0.61: the largest shift is
    umax_supply's, though its spread is far below 1 in its units (the latency, with no spread,
    has no shift)."""
    offs = [10.0, -10.0, 30.0, 10.0]
    est = _Estimator(monkeypatch, tmp_path / "calls.jsonl", _around(offs, [3e-4, 3e-4, 3e-4, 1e-4]))
    assert _design(est).stats["design_max_mean_shift_sd"] == pytest.approx(2.5, rel=1e-9)


def test_the_repeats_run_on_a_pool_of_forked_workers_with_the_same_result(monkeypatch, tmp_path, pools):
    """workers > 1: the replicates run on a pool of min(workers, replicates) forked workers (fork,
    whatever the default start method: they inherit the replicates' truth and plan; a spawned one
    would not), each calibrated there serially (workers 1); the half-widths, the statistics and
    the progress are those of the same replicates run in this process (workers=1, no pool)."""
    est = _Estimator(monkeypatch, tmp_path / "calls.jsonl", _around([10.0, -10.0, 30.0, 10.0],
                                                                    [3e-4, 3e-4, 3e-4, 1e-4]))
    here = _design(est)
    assert pools == [] and {c["pid"] for c in here.calls} == {os.getpid()}
    for workers, size in ((2, 2), (8, 4)):
        forked = _design(est, workers=workers)
        assert pools[-1] == (mpc.ForkContext, size)
        assert len(forked.calls) == 4 and os.getpid() not in {c.pop("pid") for c in forked.calls}
        assert forked.calls == [dict(logs=2, vs=2, base="truck", preset=id(forked.preset), max_iterations=7,
                                     restarts=2, quantiser=True, workers=1, bar=False)] * 4
        np.testing.assert_array_equal(forked.hw, here.hw)
        assert forked.stats == here.stats
        assert forked.notes == here.notes == ["design bootstrap"] * 4
    # forked whatever the process's default start method (Python 3.14 makes it forkserver on Linux)
    import multiprocessing as mp
    before = mp.get_start_method(allow_none=True)
    mp.set_start_method("spawn", force=True)
    try:
        spawn_default = _design(est, workers=2)
    finally:
        mp.set_start_method(before, force=True)
    assert pools[-1] == (mpc.ForkContext, 2) and len(pools) == 3
    np.testing.assert_array_equal(spawn_default.hw, here.hw)


def test_the_repeats_are_calibrated_by_the_estimator_calibrate_runs_on_the_log(monkeypatch, tmp_path):
    """calibrate(..., design_bootstrap=3, plan=...) with its other defaults (but bootstrap=0: the
    segment bootstrap needs real segments): each replicate runs the plan once per log (one here)
    and is calibrated by the estimator call the log's own calibration makes, with the same
    valveset, base, preset, iterations, restarts and quantiser option, but serially (workers 1)
    in one of calibrate's 2 forked workers, and with no progress bar of its own. Replicates that
    give stage C's solution back add nothing to its intervals."""
    from clutchctl.calibration import calibrate, pipeline
    from clutchctl.calibration import fit as F
    rec, rests, noise = _rest_record(1000.0)
    preset = _truck()
    names = list(SOLUTION)
    values = {n: F.get_value(preset, n) for n in names}
    sd = np.array([1e-6 * values[n] for n in names])
    C = SimpleNamespace(names=names, values=values, cov=np.diag(sd ** 2), dof=1000, evaluations=3, cost=1.0)
    solution = pipeline._Solution(noise, rests, SimpleNamespace(used=0, F=0.0, residual_n=0.0), [], [], C,
                                  SimpleNamespace(n_residuals=100), 0, preset.dead_time)
    est = _Estimator(monkeypatch, tmp_path / "calls.jsonl", lambda i: solution if i is None else values)
    run = {"x1_meas": rec.x1, "p_meas": rec.p, "supply_cmd": np.zeros(len(rec)), "exhaust_cmd": np.zeros(len(rec))}
    cal = calibrate(run, 2, design_bootstrap=3, plan=np.zeros(len(rec)), bootstrap=0)
    first, *replicates = est.take()
    # calibrate's own call, on its defaults (the preset is the one calibrate made: any id)
    assert first == dict(pid=os.getpid(), logs=1, vs=2, base="truck", preset=first["preset"], max_iterations=25,
                         restarts=pipeline.RESTARTS, quantiser=False, workers=2, bar=True)
    assert len(replicates) == 3 and os.getpid() not in {c["pid"] for c in replicates}
    assert all(c == {**first, "pid": c["pid"], "workers": 1, "bar": False} for c in replicates)
    assert cal.fit["design_replicates"] == 3 and cal.fit["design_failed"] == 0
    assert cal.fit["halfwidth_design"] == {n: 0.0 for n in names}


def test_a_plan_of_another_length_than_the_log_is_refused_before_the_fit(monkeypatch, tmp_path):
    from clutchctl.calibration import calibrate
    rec, _, _ = _rest_record(1000.0)
    est = _Estimator(monkeypatch, tmp_path / "calls.jsonl", lambda i: RuntimeError("not to be called"))
    run = {"x1_meas": rec.x1, "p_meas": rec.p, "supply_cmd": np.zeros(len(rec)), "exhaust_cmd": np.zeros(len(rec))}
    with pytest.raises(CalibrationInputError, match=r"^the plan \(--plan\) is 5\.0 s, the log run 20\.0 s: "):
        calibrate(run, 2, design_bootstrap=3, plan=np.zeros(5000), bootstrap=0)
    assert est.take() == []


def _quiet(name, seconds):
    from clutchctl.calibration.record import Record
    n = int(round(seconds * 1000))
    return Record(name, np.full(n, 5e-3), np.full(n, 2e5), np.zeros(n, np.uint8), np.ones(n, bool), kind="run")


def test_the_plan_must_last_each_logs_time_within_a_fifth():
    """A 10 s log takes a plan of 8 to 12 s, both ends included; of several logs, each must match
    it, and the message names the one that does not."""
    from clutchctl.calibration.pipeline import PERIOD, _check_design_length
    log = _quiet("bench.log", 10.0)
    assert log.duration_s == 10.0 and PERIOD == 1e-3
    for ticks in (8000, 10000, 12000):
        _check_design_length(np.zeros(ticks), [log])
    for ticks in (7999, 12001, 5000, 15000, 25000):
        with pytest.raises(CalibrationInputError, match=rf"^the plan \(--plan\) is {ticks / 1000:.1f} s, the log "
                                                        r"bench\.log 10\.0 s: give the plan"):
            _check_design_length(np.zeros(ticks), [log])
    with pytest.raises(CalibrationInputError) as e:
        _check_design_length(np.zeros(10000), [log, _quiet("second.log", 20.0)])
    assert str(e.value) == ("the plan (--plan) is 10.0 s, the log second.log 20.0 s: give the plan the bench ran "
                            "(the design bootstrap repeats it once per log)")


@pytest.mark.parametrize("reps, fails, ok", [(4, (1,), False), (4, (), True), (4, (0, 1), False), (3, (), True),
                                             (3, (2,), False), (5, (4,), True), (5, (0, 3), False)])
def test_a_repeat_that_cannot_be_calibrated_is_counted_and_more_than_a_fifth_refused(monkeypatch, tmp_path, reps,
                                                                                     fails, ok):
    """One failure in four is more than 20 %: refused with the first reason, never ignored; one in
    five is not (four good ones left); three good repeats are enough for a spread."""
    def ret(i):
        return RuntimeError("singular matrix\nmore") if i in fails else {**SOLUTION, "model.Kl": 5000.0 + i}
    est = _Estimator(monkeypatch, tmp_path / "calls.jsonl", ret)
    if ok:
        st = _design(est, reps=reps).stats
        assert st["design_failed"] == len(fails) and st["design_replicates"] == reps - len(fails)
        assert st["design_estimates"]["model.Kl"] == [5000.0 + i for i in range(reps) if i not in fails]
    else:
        with pytest.raises(CalibrationInputError) as e:
            _design(est, reps=reps)
        assert str(e.value) == (f"the design bootstrap: {len(fails)} of {reps} repeats of the plan on the calibrated "
                                "model could not be calibrated (first: RuntimeError: singular matrix); is --plan the "
                                "plan the bench ran?")


def test_a_replicate_gives_its_estimates_in_the_solutions_order_or_why_it_failed(monkeypatch, tmp_path):
    """Replicate i: the plan once per log on the truth, seeds DESIGN_SEED + 1000 i + j, then its
    estimates in the order of the solution's names and no reason; or no estimates and the first
    line of the estimator's error."""
    from clutchctl.calibration import pipeline
    preset = _truck()
    truth = pipeline.F.set_values(preset, SOLUTION, preset.dead_time)
    monkeypatch.setattr(pipeline, "_DESIGN", dict(truth=truth, reference=np.zeros(50), vs=2, base="truck",
                                                  preset=preset, names=["umax_supply", "model.Kl"], max_iterations=7,
                                                  restarts=2, quantiser=True, logs=2))
    est = _Estimator(monkeypatch, tmp_path / "calls.jsonl",
                     lambda i: {"model.Kl": 5000.0 + i, "umax_supply": 0.02} if i == 1 else ValueError("bad\nmore"))
    plants = est.plants
    assert pipeline._design_one(1) == ([0.02, 5001.0], "")
    assert [p.seed for p in plants] == [8100, 8101]
    assert pipeline._design_one(2) == (None, "ValueError: bad")


@pytest.mark.parametrize("value, ok", [(0, True), (3, True), (12, True), (2, False), (1, False), (-1, False),
                                       (2.5, False), (True, False), ("4", False), (None, False)])
def test_the_number_of_repeats_is_zero_or_at_least_three_whole(value, ok):
    from clutchctl.calibration.pipeline import _design_reps
    if ok:
        assert _design_reps(value) == value
    elif isinstance(value, int) and not isinstance(value, bool):
        with pytest.raises(CalibrationInputError, match=rf"^design_bootstrap \(--design-bootstrap\) {value}: 0 \(off\) "
                                                        r"or at least 3 repeats for a spread$"):
            _design_reps(value)
    else:
        with pytest.raises(CalibrationInputError, match=r"^design_bootstrap must be a whole number of repeats "
                                                        rf"\(0: off\), got {re.escape(repr(value))}$"):
            _design_reps(value)


def test_the_plan_is_a_sequence_a_file_or_positions_in_the_stroke(tmp_path):
    from clutchctl import sequences
    from clutchctl.calibration.pipeline import _design_reference
    ref = plan.plan_reference(2, 30.0)
    assert _design_reference(None, 0, 0.025) is None and _design_reference(ref, 0, 0.025) is None
    np.testing.assert_array_equal(_design_reference(ref, 3, 0.025), ref)
    path = tmp_path / "plan.csv"
    path.write_text(plan.plan_csv(2, 30.0))
    seq = sequences.load(path)
    np.testing.assert_array_equal(_design_reference(seq, 3, 0.025), seq.ref)
    np.testing.assert_array_equal(_design_reference(str(path), 3, 0.025), seq.ref)
    # the whole stroke, both ends included
    np.testing.assert_array_equal(_design_reference([0.0, 0.025], 3, 0.025), [0.0, 0.025])
    for bad, msg in ((None, "needs the plan"), (np.zeros((5, 2)), "1-D"), (np.array([0.0, np.nan]), "finite"),
                     (np.array([0.0, 0.03]), r"\[0, 0.025\]"), (["a"], "1-D array"), ([], "1-D"),
                     (np.array([-1e-9, 0.01]), "finite values in"), (str(tmp_path / "none.csv"), "No such file")):
        with pytest.raises(CalibrationInputError, match=msg):
            _design_reference(bad, 3, 0.025)
    # what to give, in full
    with pytest.raises(CalibrationInputError) as e:
        _design_reference(None, 3, 0.025)
    assert str(e.value) == ("the design bootstrap (--design-bootstrap) needs the plan the bench ran (--plan PLAN, "
                            "calibrate(..., plan=...)): clutchctl calibrate plan --out PLAN")
    with pytest.raises(CalibrationInputError) as e:
        _design_reference(["a"], 3, 0.025)
    assert str(e.value) == "the plan: positions [m] at 1 ms (a 1-D array) or a sequence file"
