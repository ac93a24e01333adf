"""The calibration's parts on hand-made inputs, without a calibration run: the result
(calibration/result.py: a Calibration written to clutch.toml and read back, its provenance,
estimates and plant tables as written; TOML strings and keys escaped; the text table's display
units), the plan's staircase (plan.py), a run's columns as a record (record.py) and the
measurement noise of quiet readings (fit.estimate_noise). Quick and in
this process, so that mutmut's campaign sees them (test_calibration.py needs whole calibrations)."""
import math
import sys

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
