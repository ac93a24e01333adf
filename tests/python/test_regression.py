"""Regression against the golden trajectories in tests/data/golden, and the comparison, report
and storage logic of clutchctl.regression on synthetic data.

The golden files are only read here. Regenerate them on purpose (docs/REGRESSION.md):
    python -m clutchctl.regression --write tests/data/golden
"""
import hashlib
import json
import re
import shutil
from pathlib import Path

import numpy as np
import pytest

import clutchctl
from clutchctl import regression as R

GOLDEN = Path(__file__).resolve().parents[1] / "data" / "golden"
kN = 9000         # samples of the 9 s benchmark at 1 ms
kPeriod = 1e-3    # [s]


def synthetic(n=kN):
    """A run-like dict: float signals in SI units and int8 signals, as the loop logs them."""
    t = np.arange(n) * kPeriod
    x1 = 8e-3 * (1 - np.cos(2 * np.pi * t / 4.5))          # [m]
    p = 1e5 + 4e5 * np.sin(np.pi * t / 9) ** 2               # [Pa]
    x2 = 8e-3 * 2 * np.pi / 4.5 * np.sin(2 * np.pi * t / 4.5)  # [m/s] = x1', 0 at t = 0
    w = np.zeros(n, np.int8)
    w[np.sin(7 * t) > 0.5] = 1
    w[np.sin(7 * t) < -0.5] = -1
    law = np.where(w != 0, 2, 0).astype(np.int8)
    return {"t": t, "ref": np.round(x1, 3), "x1": x1, "x2": x2, "p": p, "w": w, "law": law}


def copy(sig):
    return {k: v.copy() for k, v in sig.items()}


# --- compare / format_report on synthetic data --------------------------------------------------

def test_an_identical_copy_matches():
    sig = synthetic()
    assert R.compare(copy(sig), sig) == []
    assert R.compare(copy(sig), sig, rtol=0.0, atol_fraction=0.0) == []
    assert "matches the golden" in R.format_report([], "case")


def test_a_perturbed_float_signal_is_caught_at_the_right_time():
    sig, run = synthetic(), synthetic()
    bump = np.zeros(kN)
    bump[2503:2718] = 0.31e-3 * np.sin(np.pi * np.arange(215) / 214)   # peak at index 2610
    run["x1"] = run["x1"] + bump
    diffs = R.compare(run, sig)
    assert [d.signal for d in diffs] == ["x1"]
    d = diffs[0]
    assert d.first == 2504            # bump[2503] is exactly 0
    assert d.t_first == pytest.approx(2.504)
    assert d.worst == 2610 and d.max_abs == pytest.approx(0.31e-3, rel=1e-6)
    report = R.format_report(diffs, "vs1-III-paper")
    assert "x1: first differs at t=2.504 s, max |diff| 0.31 mm at t=2.610 s" in report
    assert report.startswith("vs1-III-paper: 1 signal differ")


def test_an_integer_signal_must_match_exactly():
    sig, run = synthetic(), synthetic()
    run["w"][2503:2517] = np.where(run["w"][2503:2517] == 1, 0, 1)     # 14 samples changed
    run["law"][4000] = 1
    diffs = {d.signal: d for d in R.compare(run, sig)}
    assert set(diffs) == {"w", "law"}
    assert diffs["w"].count == 14 and diffs["w"].t_first == pytest.approx(2.503)
    text = R.format_report(list(diffs.values()))
    assert "w: 14 samples differ, first at t=2.503 s" in text
    assert "law: 1 sample differ, first at t=4.000 s (golden 0 off, now 1 local)" in text


def test_signals_are_listed_in_order_of_first_difference():
    sig, run = synthetic(), synthetic()
    run["p"][5000:] += 1.0           # 1 Pa: far above tolerance
    run["x2"][3000] += 1e-3
    run["w"][7000] = 1 - run["w"][7000]
    assert [d.signal for d in R.compare(run, sig)] == ["x2", "p", "w"]


def test_tolerance_rounding_passes_a_real_change_fails():
    sig = synthetic()
    small, big = copy(sig), copy(sig)
    small["p"] = sig["p"] * (1 + 1e-12)          # what another libm/compiler does
    big["p"] = sig["p"] * (1 + 1e-7)             # a change
    assert R.compare(small, sig) == []
    assert [d.signal for d in R.compare(big, sig)] == ["p"]
    # Bit-identical asked for: one ulp is a difference.
    ulp = copy(sig)
    ulp["p"][123] = np.nextafter(sig["p"][123], np.inf)
    assert [d.first for d in R.compare(ulp, sig, rtol=0.0, atol_fraction=0.0)] == [123]
    assert R.compare(ulp, sig) == []


def test_near_zero_samples_are_judged_on_the_signals_scale():
    sig = synthetic()
    assert sig["x2"][0] == 0.0
    peak = np.abs(sig["x2"]).max()
    tiny, real = copy(sig), copy(sig)
    tiny["x2"][0] = 1e-3 * R.ATOL_FRACTION * peak    # a relative test against 0 would fail
    real["x2"][0] = 10 * R.ATOL_FRACTION * peak
    assert R.compare(tiny, sig) == []
    assert [d.signal for d in R.compare(real, sig)] == ["x2"]
    # A signal that is zero throughout has no scale: it must stay exactly zero.
    zero = {"t": sig["t"], "air_out": np.zeros(kN)}
    moved = {"t": sig["t"], "air_out": np.zeros(kN)}
    moved["air_out"][-1] = 1e-300
    assert [d.signal for d in R.compare(moved, zero)] == ["air_out"]


def test_nan_matches_nan_only():
    sig = synthetic()
    sig["p"][10] = np.nan
    same, other = copy(sig), copy(sig)
    assert R.compare(same, sig) == []
    other["p"][10] = 1e5
    other["p"][20] = np.nan
    (d,) = R.compare(other, sig)
    assert d.signal == "p" and d.count == 2 and d.first == 10 and d.max_abs == np.inf


def test_missing_unexpected_length_and_dtype_are_reported():
    sig = synthetic()
    run = copy(sig)
    del run["x2"]
    run["extra"] = np.zeros(kN)
    run["law"] = run["law"].astype(float)
    run["p"] = run["p"][:-5]
    problems = {(d.signal, d.problem) for d in R.compare(run, sig)}
    assert problems == {("x2", "missing"), ("extra", "unexpected"), ("law", "dtype"), ("p", "length")}
    text = R.format_report(R.compare(run, sig))
    assert "p: 8995 samples, golden 9000" in text and "x2: in the golden, missing" in text


def test_a_run_object_is_accepted(bench1):
    ref = bench1[:500]
    run = clutchctl.simulate(ref, "III", 1)
    assert R.compare(run, dict(run.signals)) == []
    with pytest.raises(TypeError, match="mapping"):
        R.compare([1, 2, 3], run)


# --- storage ------------------------------------------------------------------------------------

def test_the_float_codec_is_lossless_for_every_bit_pattern():
    rng = np.random.default_rng(0)
    special = np.array([0.0, -0.0, np.inf, -np.inf, np.nan, 5e-324, -2.2e-308, 1.7e308, 1.0])
    payload_nan = np.array([0x7FF8DEADBEEF0001], dtype=np.uint64).view(np.float64)
    bits = rng.integers(0, 2**63, 2000, dtype=np.uint64, endpoint=True).view(np.float64)
    smooth = np.cumsum(rng.normal(size=2000))
    for a in (special, payload_nan, bits, smooth, np.zeros(1)):
        for order in (0, 1, 2):
            enc = R._shuffle(R._residual(a.view(np.uint64), order))
            assert np.array_equal(R.decode_float(enc, order).view(np.uint64), a.view(np.uint64))
        enc, order = R.encode_float(a)
        assert np.array_equal(R.decode_float(enc, order).view(np.uint64), a.view(np.uint64))


def test_a_golden_file_round_trips_bit_exact_and_is_deterministic(tmp_path):
    sig = synthetic(2000)
    sig["x1_meas"] = sig["x1"].copy()              # stored as a reference to x1
    sig["p"][7] = np.nan
    a, b = tmp_path / "a.npz", tmp_path / "b.npz"
    sha = R.save_golden(a, sig)
    R.save_golden(b, sig)
    assert a.read_bytes() == b.read_bytes()
    assert sha == hashlib.sha256(a.read_bytes()).hexdigest()
    back = R.load_golden(a)
    assert list(back) == list(sig)
    for k in sig:
        assert back[k].dtype == sig[k].dtype
        assert back[k].tobytes() == sig[k].tobytes(), k


def test_a_bad_golden_file_is_refused(tmp_path, monkeypatch):
    junk = tmp_path / "junk.npz"
    junk.write_bytes(b"not a zip")
    with pytest.raises(ValueError, match="cannot read golden file"):
        R.load_golden(junk)
    plain = tmp_path / "plain.npz"
    np.savez(plain, x1=np.zeros(3))
    with pytest.raises(ValueError, match="not a clutchctl golden file"):
        R.load_golden(plain)

    fake = tmp_path / "fake_checksum.npz"
    with monkeypatch.context() as m:
        m.setattr(R, "_sha", lambda a: "0" * 64)   # recorded checksums that do not fit the data
        R.save_golden(fake, synthetic(100))
    with pytest.raises(ValueError, match="does not decode to its checksum"):
        R.load_golden(fake)


# --- the goldens --------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def metadata():
    meta = json.loads((GOLDEN / R.METADATA).read_text())
    assert meta["format"] == R.FORMAT
    return meta


def test_the_goldens_hold_the_whole_matrix_as_generated(metadata):
    assert list(metadata["cases"]) == list(R.CASE_NAMES)
    for case in R.CASES:
        entry = metadata["cases"][case.name]
        for key, value in case.describe().items():
            assert entry[key] == value, f"{case.name}: {key} changed; regenerate the goldens"
        data = (GOLDEN / entry["file"]).read_bytes()
        assert hashlib.sha256(data).hexdigest() == entry["sha256"], f"{entry['file']} was modified"
    # The repository's budget: 375 kB of .npz per case (3 MB for the original 8 cases).
    assert sum(f.stat().st_size for f in GOLDEN.glob("*.npz")) < 375e3 * len(R.CASES)


def test_a_golden_runs_the_truck_with_viscous_friction(metadata):
    # friction.Fv is 0 in every preset, so only a case that sets it pins the viscous term.
    cases = [c for c in R.CASES if c.friction_Fv]
    assert [c.name for c in cases] == ["vs2-IV-truck-Fv2000"]
    for case in cases:
        assert metadata["cases"][case.name]["plant_params"]["friction.Fv"] == case.friction_Fv
        assert metadata["cases"][case.name]["plant_params"]["friction.enabled"] is True
        assert R.Case(2, "IV", True, "truck").name in R.CASE_NAMES   # beside the same case without it
    with pytest.raises(ValueError, match="needs the truck plant"):
        R.Case(1, "IV", True, friction_Fv=1.0)


@pytest.mark.parametrize("case", R.CASES, ids=R.CASE_NAMES)
def test_the_benchmark_matches_its_golden(case, metadata):
    result = R.check_case(case, GOLDEN, metadata=metadata)
    assert result.ok, ("\n" + result.report() + "\n(if the change is intended: " + R.COMMAND
                       + ", and put its report in the commit message; docs/REGRESSION.md)")
    golden = R.load_golden(GOLDEN / f"{case.name}.npz")
    assert len(golden["t"]) == kN and set(golden) == set(metadata["cases"][case.name]["signals"])


@pytest.mark.parametrize("change, first_signals", [
    ({"Kl": 4040.0}, {"x1", "p", "x3_err", "V2", "s"}),   # 1 % stiffer load: plant and model
    ({"k": 383.0}, {"z2", "z3", "V1"}),                    # a controller gain only
])
def test_a_real_change_is_caught(change, first_signals):
    case = R.CASES[2]   # vs1-III-paper
    run = clutchctl.simulate(clutchctl.sequences.benchmark(R.REPEATS), case.controller,
                             case.valveset, realistic=case.realistic, **case.overrides, **change)
    diffs = R.compare(run, R.load_golden(GOLDEN / f"{case.name}.npz"))
    assert diffs, f"{change} went unnoticed"
    assert diffs[0].signal in first_signals
    assert 0.49 < diffs[0].t_first < 0.51      # the first reference step, at 0.5 s


# --- the command line (always on copies; the real goldens are only read) ------------------------

def test_check_prints_a_match(capsys):
    assert R.main(["--check", str(GOLDEN), "--case", "vs1-II-paper"]) == 0
    assert "vs1-II-paper: matches" in capsys.readouterr().out   # bit-identical or within tolerance


def test_check_reports_what_moved(tmp_path, capsys):
    case = R.CASES[0]
    shutil.copy(GOLDEN / R.METADATA, tmp_path)
    moved = clutchctl.simulate(clutchctl.sequences.benchmark(R.REPEATS), case.controller,
                               case.valveset, realistic=case.realistic, **case.overrides, Kl=4040.0)
    R.save_golden(tmp_path / f"{case.name}.npz", moved.signals)
    assert R.main(["--check", str(tmp_path), "--case", case.name]) == 1
    out = capsys.readouterr().out
    assert re.search(rf"^{case.name}: \d+ signals differ", out, re.M)
    assert "\n  x1: first differs at t=0.50" in out


def test_write_reports_changes_and_keeps_unchanged_files(tmp_path, capsys):
    case = R.CASES[0]   # vs1-II-paper; its "previous golden" here is the realistic-plant run
    shutil.copy(GOLDEN / f"{R.CASES[1].name}.npz", tmp_path / f"{case.name}.npz")
    assert R.write(tmp_path, [case]) == 1
    out = capsys.readouterr().out
    assert re.search(rf"^{case.name}: \d+ signals differ", out, re.M) and "wrote 1 of 1 cases" in out
    assert json.loads((tmp_path / R.METADATA).read_text())["cases"][case.name]["controller"] == "II"
    before = (tmp_path / f"{case.name}.npz").read_bytes()
    assert R.write(tmp_path, [case]) == 0
    assert "unchanged (bit-identical), kept" in capsys.readouterr().out
    assert (tmp_path / f"{case.name}.npz").read_bytes() == before


def test_a_missing_directory_is_one_line(tmp_path, capsys):
    assert R.main(["--check", str(tmp_path / "nowhere")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("clutchctl.regression: error:") and err.count("\n") == 1
