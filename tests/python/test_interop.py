"""Runs in other tools' formats (issue 12, item 2): units, pandas, python-control, MDF4,
parquet, CSV headers, --plot .pdf / .svg, --json FILE, and the one line of a missing extra."""
import csv
import json
import sys

import numpy as np
import pytest

import clutchctl as cc
from clutchctl import cli, interop
from clutchctl._extras import MissingExtra

import asammdf  # the `test` extra brings asammdf, control, pandas, pyarrow
import control
import pandas as pd
import pyarrow.parquet as pq


@pytest.fixture(scope="module")
def run():
    return cc.simulate(cc.sequences.benchmark(repeats=1)[:600], "III", 1, plant="truck")


def test_every_signal_has_a_unit_in_one_table(run):
    units = run.units
    assert list(units) == list(run.keys())
    assert all(units.values()), [n for n, u in units.items() if not u]
    assert units["t"] == "s" and units["x1"] == "m" and units["p"] == "Pa" and units["ps"] == "Pa"
    assert units["w"] == units["law"] == units["supply_open"] == "1"
    assert units["V1"] == units["s"] == "mixed"
    assert cli.SIGNAL_UNITS is interop.UNITS


def test_csv_header_has_a_unit_on_every_column(run, tmp_path):
    path = tmp_path / "r.csv"
    cli.write_csv(run, str(path))
    with open(path) as f:
        head = next(csv.reader(f))
    assert head == [f"{n}[{run.units[n]}]" for n in run.keys()]
    assert {"V1[mixed]", "V2[mixed]", "s[mixed]", "w[1]", "timing_limited[1]"} <= set(head)
    data = np.loadtxt(path, delimiter=",", skiprows=1)
    np.testing.assert_array_equal(data[:, head.index("w[1]")], run.w)


def test_to_pandas_is_indexed_by_time_with_units(run):
    df = run.to_pandas()
    assert df.index.name == "t" and len(df) == len(run)
    np.testing.assert_array_equal(df.index.to_numpy(), run.t)
    assert list(df.columns) == [n for n in run.keys() if n != "t"]
    for n in df.columns:
        np.testing.assert_array_equal(df[n].to_numpy(), run[n], err_msg=n)
        assert df[n].dtype == run[n].dtype, n
    assert df.attrs["units"] == run.units
    assert df["x1"].attrs["units"]["x1"] == "m"  # a column carries its frame's attrs


def test_to_timeresponse_is_python_control_data(run):
    tr = run.to_timeresponse()
    assert isinstance(tr, control.TimeResponseData)
    assert tr.input_labels == ["w", "ref"]
    assert tr.output_labels == ["x1", "x2", "p", "x1_meas", "p_meas", "x2_hat"]
    assert tr.state_labels == ["x1", "x2", "x3"]
    np.testing.assert_array_equal(tr.time, run.t)
    np.testing.assert_array_equal(tr.outputs[tr.output_labels.index("p")], run.p)
    np.testing.assert_array_equal(tr.inputs[0], run.w)
    np.testing.assert_array_equal(tr.states[2], run.x3)


@pytest.mark.parametrize("module,method,extra", [("control", "to_timeresponse", "control"),
                                                  ("pandas", "to_pandas", "parquet")])
def test_a_missing_package_is_an_import_error_naming_the_extra(run, monkeypatch, module, method, extra):
    monkeypatch.setitem(sys.modules, module, None)
    with pytest.raises(ImportError, match=rf"pip install 'clutchctl\[{extra}\]'") as e:
        getattr(run, method)()
    assert isinstance(e.value, MissingExtra) and "\n" not in str(e.value)


def test_mdf4_channels_carry_units_and_the_time_master(run, tmp_path, capsys):
    path = tmp_path / "r.mf4"
    assert cli.main(["simulate", "--repeats", "1", "--plant", "truck", "--mdf", str(path)]) == 0
    assert f"mdf written to {path}" in capsys.readouterr().out
    ref = cc.simulate(cc.sequences.benchmark(repeats=1), "III", 1, plant="truck")
    with asammdf.MDF(str(path)) as mdf:
        assert mdf.version.startswith("4.")
        master = mdf.groups[0].channels[mdf.masters_db[0]]
        assert master.unit == "s"
        for n in ref.keys():
            if n == "t":
                continue
            sig = mdf.get(n, raw=True)
            assert sig.unit == ("" if ref.units[n] in ("1", "mixed") else ref.units[n]), n
            np.testing.assert_array_equal(sig.timestamps, ref.t)
            np.testing.assert_array_equal(sig.samples, ref[n], err_msg=n)
        assert "valveset 1, controller III" in mdf.header.comment


def test_mdf4_time_master_is_t_dimensionless_channels_have_no_unit_codes_have_names(tmp_path):
    # The master was "time" (the README says t), dimensionless channels carried the literal
    # units "1" and "mixed", and the code channels had no value-to-text conversion.
    run = cc.simulate(cc.sequences.benchmark(repeats=1)[:1500], "IV", 1, plant="truck")
    path = tmp_path / "iv.mf4"
    interop.write_mdf(run, str(path))
    names = {"w": {-1: "exhaust", 0: "closed", 1: "supply"},
             "law": {0: "off", 1: "local", 2: "global"},
             "reason": {i: cc._core.to_string(cc.OffReason(i)) for i in range(9)},
             "iv_mode": {0: "settle", 1: "move", 2: "pulse", 3: "hold", 4: "release"}}
    assert names["reason"][1] == "dead_band" and interop.code_names() == names
    # The DBC's value tables name the same codes (DeadBand for dead_band).
    import cantools
    db = cantools.database.load_file(str(cc.dbc_path()))
    for n, (frame, signal) in {"law": ("ClutchStatus", "STS_ActiveLaw"), "reason": ("ClutchStatus", "STS_OffReason"),
                               "iv_mode": ("ClutchLoadEstimate", "LDE_Mode")}.items():
        choices = db.get_message_by_name(frame).get_signal_by_name(signal).choices
        assert {int(k): str(v).lower() for k, v in choices.items()} == \
            {k: v.replace("_", "") for k, v in names[n].items()}, n
    with asammdf.MDF(str(path)) as mdf:
        master = mdf.groups[0].channels[mdf.masters_db[0]]
        assert (master.name, master.unit) == ("t", "s")
        assert "time" not in mdf.channels_db and list(mdf.channels_db["t"]) == [(0, mdf.masters_db[0])]
        for n in ("w", "law", "reason", "iv_mode", "supply_open", "V1", "s"):
            assert mdf.get(n).unit == "", n
        assert mdf.get("x1").unit == "m" and mdf.get("Ll_hat").unit == "1/m"
        for n, table in names.items():
            raw, text = mdf.get(n, raw=True).samples, mdf.get(n).samples
            assert len(set(raw.tolist())) > 1, n  # the run uses more than one code
            assert [t.decode() for t in text] == [table[int(v)] for v in raw], n


def test_parquet_round_trips_with_units(run, tmp_path):
    path = tmp_path / "r.parquet"
    interop.write_parquet(run, str(path), {"config": "test"})
    back = pd.read_parquet(path)
    pd.testing.assert_frame_equal(back, run.to_pandas(), check_flags=False)
    assert back.attrs["units"] == run.units and back.attrs["meta"] == {"config": "test"}
    assert pq.read_schema(path).field("p").metadata == {b"unit": b"Pa"}


def test_cli_parquet_and_pdf_svg_plots(tmp_path, capsys):
    files = {k: tmp_path / f"r.{k}" for k in ("parquet", "pdf", "svg")}
    assert cli.main(["simulate", "--repeats", "1", "--parquet", str(files["parquet"]),
                     "--plot", str(files["pdf"])]) == 0
    assert cli.main(["compare", "--repeats", "1", "--controller", "II", "III", "--plot", str(files["svg"])]) == 0
    capsys.readouterr()
    assert len(pd.read_parquet(files["parquet"])) == 4500
    assert files["pdf"].read_bytes().startswith(b"%PDF")
    assert b"<svg" in files["svg"].read_bytes()[:2000]


def test_cli_missing_extra_is_one_line_and_exit_2(tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "asammdf", None)
    assert cli.main(["simulate", "--repeats", "1", "--mdf", str(tmp_path / "r.mf4")]) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.count("\n") == 1
    assert "asammdf is not installed" in err and "pip install 'clutchctl[mdf]'" in err
    assert not (tmp_path / "r.mf4").exists()


@pytest.mark.parametrize("cmd", [["simulate"], ["compare", "--controller", "II", "III"]])
def test_json_into_a_file_or_on_stdout(tmp_path, capsys, cmd):
    path = tmp_path / "m.json"
    assert cli.main([*cmd, "--repeats", "1", "--json", str(path)]) == 0
    out = capsys.readouterr().out
    assert f"json written to {path}" in out and "benchmark" in out   # the table stays on stdout
    doc = json.loads(path.read_text())
    assert cli.main([*cmd, "--repeats", "1", "--json"]) == 0          # bare --json: stdout, as before
    assert json.loads(capsys.readouterr().out)["sequence"] == doc["sequence"]
    if cmd == ["simulate"]:
        assert doc["files"]["json"] == str(path)
