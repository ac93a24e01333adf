"""Reference sequences: the benchmark, files (good and bad, with line numbers), smooth ramps."""
import math
import pathlib

import numpy as np
import pytest

from clutchctl import sequences as sq
from clutchctl.sequences import SequenceError

DATA = pathlib.Path(__file__).resolve().parents[1] / "data" / "sequences"
MM = 1e-3
PERIOD = sq.PERIOD


# --- the benchmark ---------------------------------------------------------------------------

def test_benchmark_is_the_fig2_reconstruction_at_1ms():
    one = sq.benchmark(1)
    assert one.shape == (4500,)
    # (time [s], expected [mm]) on both sides of every switch of EQUATIONS.md's reconstruction
    for t, mm in [(0.0, 0), (0.499, 0), (0.5, 16), (1.499, 16), (1.5, 10), (2.0, 7), (2.5, 5),
                  (3.499, 5), (3.5, 4), (3.999, 4), (4.0, 0), (4.499, 0)]:
        assert one[int(round(t / PERIOD))] == pytest.approx(mm * MM), t
    two = sq.benchmark()
    assert two.shape == (9000,)
    np.testing.assert_array_equal(two[4500:], one)


def test_builtin_benchmark_is_labelled_as_a_reconstruction():
    seq = sq.builtin("benchmark")
    assert "reconstruction of Fig. 2" in seq.label
    assert seq.duration == pytest.approx(9.0)
    np.testing.assert_array_equal(seq.ref, sq.benchmark(2))
    assert len(seq.steps) == 14 and seq.steps[-1][0] == pytest.approx(9.0)
    with pytest.raises(SequenceError, match="unknown sequence"):
        sq.builtin("fig9")


def test_steps_and_points_from_python_lists():
    ref = sq.from_steps([(0.002, 0.0), (0.005, 3e-3)])
    np.testing.assert_array_equal(ref, [0, 0, 3e-3, 3e-3, 3e-3])
    assert sq.to_steps(ref) == ((0.002, 0.0), (0.005, 3e-3))
    # linear between points, the first value held before the first point, a repeated time jumps
    prof = sq.from_points([(0.002, 1e-3), (0.006, 5e-3), (0.006, 2e-3), (0.008, 2e-3)])
    np.testing.assert_allclose(prof, [1e-3, 1e-3, 1e-3, 2e-3, 3e-3, 4e-3, 2e-3, 2e-3], rtol=0, atol=1e-15)
    for bad in ([], [(0.0, 0.0)], [(0.5, 0.03)], [(0.5, 0.0), (0.4, 0.0)], [(math.nan, 0.0)]):
        with pytest.raises(SequenceError):
            sq.from_steps(bad)
    with pytest.raises(SequenceError, match="outside"):
        sq.from_points([(0.0, 0.0), (1.0, -1e-3)])
    # the value as a plain number, not numpy's repr (np.float64(0.03))
    with pytest.raises(SequenceError) as info:
        sq.from_steps([(0.5, 0.0), (1.0, 0.03)])
    assert str(info.value) == "step 1: position 0.03 m is outside [0, 0.025] m (positions are in metres)"


# --- files -------------------------------------------------------------------------------------

@pytest.mark.parametrize("name", ["fig2_reconstruction.csv", "fig2_reconstruction.toml"])
def test_example_files_give_the_benchmark(name):
    seq = sq.load(DATA / name)
    np.testing.assert_array_equal(seq.ref, sq.benchmark(1))
    assert sq.repeat(seq, 2).ref.shape == (9000,)


def test_example_files_in_ms_and_points_load():
    eng = sq.load(DATA / "engage_steps.toml")
    assert eng.label == "steps around the engage point"
    assert eng.steps[1] == pytest.approx((0.9, 5e-3))
    rel = sq.load(DATA / "slow_release.csv")
    assert rel.steps is None and rel.duration == pytest.approx(3.8)
    # halfway along the slow 7 -> 4 mm release (1.6 s -> 2.6 s)
    assert rel.ref[2100] == pytest.approx(5.5e-3)
    assert rel.ref.min() >= 0 and rel.ref.max() <= 16e-3 + 1e-15


@pytest.mark.parametrize("col", sorted(sq._TIME_COLS))
def test_every_csv_time_column_means_its_unit(col, tmp_path):
    """A CSV's time column in s or ms gives the same sequence (the mutation draw's survivor
    sequences.x_load_csv__mutmut_86 multiplied the ms column by 1000 instead of dividing)."""
    kind, _ = sq._TIME_COLS[col]
    ms = col.endswith("_ms")
    rows = [(0.3, 0.0), (0.9, 5.0), (1.5, 3.5)] if kind == "steps" else [(0.0, 0.0), (0.5, 5.0), (1.5, 5.0)]
    body = "".join(f"{t * 1e3 if ms else t:g},{x:g}\n" for t, x in rows)
    path = tmp_path / "s.csv"
    path.write_text(f"{col},ref_mm\n{body}")
    seq = sq.load(path)
    assert seq.duration == pytest.approx(1.5)
    if kind == "steps":
        np.testing.assert_allclose(seq.steps, [(0.3, 0.0), (0.9, 5e-3), (1.5, 3.5e-3)], rtol=1e-12, atol=0)
    else:
        assert seq.ref[250] == pytest.approx(2.5e-3) and seq.ref[1000] == pytest.approx(5e-3)


@pytest.mark.parametrize("suffix", [".csv", ".toml"])
def test_save_then_load_is_exact(tmp_path, suffix):
    rng = np.random.default_rng(4)
    ends = np.cumsum(rng.integers(1, 400, size=12)) * PERIOD
    steps = [(float(t), float(r)) for t, r in zip(ends, rng.uniform(0, 25e-3, size=12))]
    path = tmp_path / f"s{suffix}"
    sq.save(path, steps, name="random steps")
    seq = sq.load(path)
    assert [t for t, _ in seq.steps] == [t for t, _ in steps]
    # positions go through mm and back: equal to the last bit or so
    np.testing.assert_allclose([r for _, r in seq.steps], [r for _, r in steps], rtol=4e-16, atol=0)
    np.testing.assert_allclose(seq.ref, sq.from_steps(steps), rtol=4e-16, atol=0)


def test_the_benchmark_repeated_is_refused_only_beyond_the_longest_sequence():
    """benchmark(n) is n x 4.5 s: accepted up to MAX_DURATION_S, refused one repeat beyond (a
    mutation survivor checked n x the last step's start, 4.0 s)."""
    n = int(sq.MAX_DURATION_S // sq.FIG2_RECONSTRUCTION[-1][0])
    assert sq.benchmark(n).size == n * sq.benchmark(1).size
    with pytest.raises(SequenceError, match=r"the benchmark x%d" % (n + 1)):
        sq.benchmark(n + 1)


def test_to_steps_inverts_from_steps_on_the_benchmark():
    assert sq.to_steps(sq.benchmark(1)) == sq.FIG2_RECONSTRUCTION


BAD_FILES = [
    # (suffix, text, line, words in the message)
    (".csv", "t_end_s,ref_mm\n0.5,0\n1.0,30\n", 3, "30 mm is outside"),
    (".csv", "# comment\n\nt_end_s,ref_mm\n0.5,0\n0.4,3\n", 5, "at least one period after"),
    (".csv", "0.5,0\n1.0,3\n", 1, "header with units"),
    # numbers in exponent form, either case, and signed: still numbers, so still "no header"
    (".csv", "5e-1,+3.0E-3\n1.0,3\n", 1, "header with units"),
    (".csv", "time,pos\n0,0\n", 1, "exactly one time and one position"),
    (".csv", "t_end_s,ref_mm\n0.5,0\n1.0,abc\n", 3, "'abc' is not a number"),
    # float() would take these as 5, 5, 10 and 1 mm, and nan (issue 22): plain ASCII decimals only.
    (".csv", "t_end_s,ref_mm\n0.5,0\n1.0,\u0665\n", 3, "'\u0665' is not a number"),
    (".csv", "t_end_s,ref_mm\n0.5,0\n1.0,\uff15\n", 3, "'\uff15' is not a number"),
    (".csv", "t_end_s,ref_mm\n0.5,0\n1.0,1_0\n", 3, "'1_0' is not a number"),
    (".csv", "t_end_s,ref_mm\n0.5,0\n\u0661.0,1\n", 3, "'\u0661.0' is not a number"),
    (".csv", "t_end_s,ref_mm\n0.5,0\n1.0,nan\n", 3, "'nan' is not a number"),
    (".csv", "t_end_s,ref_mm\n0.5,0,7\n", 2, "3 fields, the header has 2"),
    (".csv", "time_s,position_mm\n0,0\n0.5,4\n0.4,4\n", 4, "before the previous point"),
    (".csv", "t_end_s,ref_mm\n-0.5,0\n", 2, "not negative"),
    (".toml", "[[step]]\nuntil_s = 0.5\nref_mm = 0\n\n[[step]]\nuntil_s = 1.0\nref_mm = 40\n", 7, "40 mm is outside"),
    (".toml", "[[step]]\nuntil_s = 0.5\nref_mm = = 0\n", 3, "not valid TOML"),
    (".toml", "[[step]]\nuntil_s = 0.5\nref_m = 0\nfoo = 1\n", 4, "unknown key 'foo'"),
    (".toml", "[[step]]\nuntil_s = 0.5\nref_mm = 0\n[[step]]\nuntil_s = 0.5\nref_mm = 2\n", 5, "at least one period after"),
    (".toml", "[[step]]\nuntil_s = 0.5\nref_mm = 'five'\n", 3, "'five' is not a number"),
    (".toml", "[[step]]\nuntil_s = 0.5\n", 1, "needs exactly one time and one position"),
]


@pytest.mark.parametrize("suffix,text,line,words", BAD_FILES)
def test_bad_files_name_the_file_and_the_line(tmp_path, suffix, text, line, words):
    path = tmp_path / f"bad{suffix}"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(SequenceError) as info:
        sq.load(path)
    err = info.value
    assert isinstance(err, ValueError)
    assert err.line == line
    msg = str(err)
    assert msg.startswith(f"{path}:{line}: "), msg
    assert words.split()[0] in msg and words.split()[-1] in msg, msg
    assert "\n" not in msg


@pytest.mark.parametrize("suffix,text,words", [
    (".csv", "", "empty file"),
    (".csv", "# only a comment\n", "empty file"),
    (".csv", "t_end_s,ref_mm\n", "no steps"),
    (".toml", "name = 'x'\n", "either [[step]]"),
    (".toml", "[[step]]\nuntil_s=1\nref_mm=0\n[[point]]\ntime_s=0\nposition_mm=0\n", "not both"),
    (".toml", "steps = 3\n", "unknown key 'steps': expected [[step]] or [[point]] tables and an optional name"),
    (".txt", "t_end_s,ref_mm\n1,0\n", "must end in .csv or .toml"),
])
def test_bad_files_without_a_line(tmp_path, suffix, text, words):
    path = tmp_path / f"bad{suffix}"
    path.write_text(text)
    with pytest.raises(SequenceError, match=words.replace("[", r"\[").replace("]", r"\]")) as info:
        sq.load(path)
    assert str(info.value).startswith(str(path))


def _load_error(path, text):
    """The one-line message sq.load gives for a file of ``text`` at ``path``."""
    path.write_text(text, encoding="utf-8")
    with pytest.raises(SequenceError) as info:
        sq.load(path)
    return str(info.value)


# --- smooth profiles ---------------------------------------------------------------------------


def _ramps(ref):
    """(start, target index) of each transition of a piecewise-constant reference."""
    return np.flatnonzero(np.diff(ref) != 0) + 1


@pytest.mark.parametrize("shape", sq.SHAPES)
def test_smooth_ramps_stay_in_range_are_monotone_and_arrive_on_time(shape):
    ref = sq.benchmark(2)
    dur = 0.12
    out = sq.smooth(ref, dur, shape)
    n = int(round(dur / PERIOD))
    assert out.shape == ref.shape
    assert out.min() >= 0.0 and out.max() <= 25e-3
    for k in _ramps(ref):
        a, b = ref[k - 1], ref[k]
        seg = out[k - 1:k + n]                      # from the last old sample to the new value
        assert seg[0] == a and seg[-1] == b
        d = np.diff(seg) * np.sign(b - a)
        assert np.all(d >= 0), k                    # monotone towards the new value
        assert np.all(d[1:-1] > 0)                  # and really moving in between
        np.testing.assert_array_equal(out[k + n - 1:k + n + 50], b)  # then the dwell, untouched
    # continuous: no jump bigger than the steepest part of the biggest ramp
    peak = {"cosine": math.pi / 2, "quintic": 1.875}[shape]
    assert np.max(np.abs(np.diff(out))) <= peak * 16e-3 / n * 1.0001


def test_smooth_respects_rate_and_acceleration_limits():
    ref = sq.benchmark(1)
    rate, accel = 0.2, 8.0      # [m/s], [m/s^2]
    for shape in sq.SHAPES:
        out = sq.smooth(ref, 0.0, shape, max_rate=rate, max_accel=accel)
        v = np.diff(out) / PERIOD
        acc = np.diff(out, 2) / PERIOD ** 2
        assert np.max(np.abs(v)) <= rate * (1 + 1e-9)
        assert np.max(np.abs(acc)) <= accel * (1 + 1e-9)
        # the limits bind: the 16 mm ramp is not slower than it has to be by more than a sample
        assert np.max(np.abs(v)) > 0.9 * rate or np.max(np.abs(acc)) > 0.9 * accel
    np.testing.assert_array_equal(sq.smooth(ref, 0.0), ref)


def test_smooth_without_a_duration_leaves_the_steps_as_they_are():
    """smooth()'s duration defaults to 0 s: without it and without limits every step stays a step
    (the benchmark's 0.5 s dwells would not hold a default of a second: that raises instead)."""
    ref = sq.benchmark(1)
    np.testing.assert_array_equal(sq.smooth(ref), ref)
    for shape in sq.SHAPES:
        np.testing.assert_array_equal(sq.smooth(ref, shape=shape), ref)


def test_smooth_refuses_a_ramp_longer_than_its_dwell_and_bad_arguments():
    with pytest.raises(ValueError, match="does not fit"):
        sq.smooth(sq.benchmark(1), 0.6)       # the 10 mm dwell lasts 0.5 s
    with pytest.raises(ValueError, match="shape"):
        sq.smooth(sq.benchmark(1), 0.1, "linear")
    with pytest.raises(ValueError, match="max_rate"):
        sq.smooth(sq.benchmark(1), 0.1, max_rate=0.0)
    with pytest.raises(ValueError, match="duration"):
        sq.smooth(sq.benchmark(1), -0.1)


# --- bounds: huge, deep or malformed files are one clear error ----------------------------------

@pytest.mark.parametrize("suffix, text, line", [
    (".csv", "t_end_s,ref_mm\n0.5,0\n1e12,5\n", 3),
    (".csv", "time_s,position_mm\n0,0\n601,5\n", 3),
    (".toml", "[[step]]\nuntil_s = 0.5\nref_mm = 0\n[[step]]\nuntil_s = 1e12\nref_mm = 5\n", 5),
])
def test_a_sequence_longer_than_the_maximum_names_its_line(tmp_path, suffix, text, line):
    f = tmp_path / f"long{suffix}"
    f.write_text(text, encoding="utf-8")
    with pytest.raises(SequenceError, match=rf"long{suffix}:{line}: the sequence lasts .* at most 600 s"):
        sq.load(f)


def test_lists_and_repeats_are_bounded_too():
    with pytest.raises(SequenceError, match="at most 600 s"):
        sq.from_steps([(1e12, 0.0)])
    with pytest.raises(SequenceError, match="at most 600 s"):
        sq.from_points([(0.0, 0.0), (1e12, 0.0)])
    with pytest.raises(SequenceError, match=r"x1000000 lasts 4.5e\+06 s"):
        sq.builtin("benchmark", 10 ** 6)
    with pytest.raises(SequenceError, match="at most 600 s"):
        sq.benchmark(10 ** 6)
    with pytest.raises(SequenceError, match="600000 samples"):
        sq.from_steps([(1.0, 0.0)], period=1e-6)
    assert sq.builtin("benchmark", 133).duration == pytest.approx(598.5)  # just inside


def test_a_file_above_the_size_limit_is_refused_before_parsing(tmp_path, monkeypatch):
    monkeypatch.setattr(sq, "MAX_FILE_BYTES", 1000)
    f = tmp_path / "big.csv"
    f.write_text("t_end_s,ref_mm\n" + "".join(f"{k * 0.001 + 0.001:.3f},1\n" for k in range(200)), encoding="utf-8")
    with pytest.raises(SequenceError, match=r"big.csv: larger than 1000 bytes"):
        sq.load(f)


def test_deeply_nested_toml_is_a_sequence_error_not_a_recursion_error(tmp_path):
    f = tmp_path / "deep.toml"
    f.write_text("name = " + "[" * 100000 + "]" * 100000 + "\n", encoding="utf-8")
    with pytest.raises(SequenceError, match="deep.toml: not valid TOML for a sequence: .* nested too deeply"):
        sq.load(f)


def test_csv_errors_and_bad_bytes_are_sequence_errors_naming_the_line(tmp_path):
    f = tmp_path / "wide.csv"
    f.write_text('t_end_s,ref_mm\n0.5,0\n"' + "x" * 200000 + '",1\n', encoding="utf-8")
    with pytest.raises(SequenceError, match=r"wide.csv:3: not valid CSV: field larger than field limit"):
        sq.load(f)
    g = tmp_path / "latin1.csv"
    g.write_bytes(b"t_end_s,ref_mm\n0.5,0\n# caf\xe9\n1.0,1\n")
    with pytest.raises(SequenceError, match=r"latin1.csv:3: not UTF-8 text \(byte 0xe9\)"):
        sq.load(g)


def test_toml_sequences_load_in_linear_time(tmp_path):
    # 4000 steps took 85 s while each step's lines were looked up in the whole text again.
    import time
    n = 20000
    f = tmp_path / "many.toml"
    f.write_text("".join(f"[[step]]\nuntil_s = {(k + 1) * 0.002:.3f}\nref_mm = {k % 20}\n" for k in range(n)),
                 encoding="utf-8")
    t0 = time.perf_counter()
    seq = sq.load(f)
    assert time.perf_counter() - t0 < 10.0
    assert len(seq.steps) == n and seq.duration == pytest.approx(n * 0.002)
    # A bad value deep in the file still names its own line.
    f.write_text(f.read_text(encoding="utf-8") + "[[step]]\nuntil_s = 41\nref_mm = 'x'\n", encoding="utf-8")
    with pytest.raises(SequenceError, match=rf"many.toml:{3 * n + 3}: ref_mm: 'x' is not a number"):
        sq.load(f)


# --- survivors of the mutation campaign (docs/TESTING.md, "Mutation testing") -----------------

def test_a_name_saved_in_toml_is_loaded_back(tmp_path):
    path = tmp_path / "named.toml"
    sq.save(path, [(0.5, 0.0), (1.0, 5e-3)], name="engage twice")
    assert sq.load(path).label == "engage twice"
    sq.save(path, [(0.5, 0.0), (1.0, 5e-3)])
    assert sq.load(path).label == "sequence named.toml"   # no name: the file's label


def test_a_points_profile_from_a_file_keeps_its_label(tmp_path):
    """A points profile is labelled as a step sequence is: the file's name, or the TOML's name
    (a mutation survivor, _rows_to_sequence_125, dropped the label of a points profile only)."""
    ramp = tmp_path / "ramp.csv"
    ramp.write_text("time_s,position_mm\n0,0\n0.5,5\n")
    seq = sq.load(ramp)
    assert seq.steps is None and seq.label == "sequence ramp.csv"
    named = tmp_path / "ramp.toml"
    named.write_text('name = "slow ramp"\n[[point]]\ntime_s = 0\nposition_mm = 0\n'
                     "[[point]]\ntime_s = 0.5\nposition_mm = 5\n")
    seq = sq.load(named)
    assert seq.steps is None and seq.label == "slow ramp"


def test_saving_to_another_suffix_names_the_file(tmp_path):
    path = tmp_path / "steps.txt"
    with pytest.raises(SequenceError, match=r"steps\.txt: sequence files must end in \.csv or \.toml") as e:
        sq.save(path, [(0.5, 0.0)])
    assert e.value.path == str(path) and not path.exists()


def test_to_steps_of_one_sample_is_one_step():
    assert sq.to_steps([4e-3]) == ((0.001, 4e-3),)
    with pytest.raises(SequenceError, match=r"^reference must be a non-empty 1-D array$"):
        sq.to_steps([])
    with pytest.raises(SequenceError, match=r"^reference must be a non-empty 1-D array$"):
        sq.to_steps([[1e-3, 2e-3]])


def test_smoothing_argument_errors_say_what_is_allowed():
    with pytest.raises(ValueError, match=r"^duration must be >= 0, got -1"):
        sq.smooth(sq.benchmark(1), duration=-1)
    with pytest.raises(ValueError, match=r"^max_rate must be > 0, got 0"):
        sq.smooth(sq.benchmark(1), max_rate=0)
    with pytest.raises(ValueError, match=r"^reference must be a non-empty 1-D array$"):
        sq.smooth([], duration=0.1)


def test_toml_errors_give_the_line_once_and_the_columns_needed(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[[step]]\nuntil_s = 0.5\nref_mm = = 3\n")
    with pytest.raises(SequenceError, match=r"bad\.toml:3: not valid TOML") as e:
        sq.load(bad)
    assert "(at line" not in str(e.value)   # tomllib's own position is replaced by ours
    two = tmp_path / "two.toml"
    two.write_text("[[step]]\nuntil_s = 0.5\n")
    with pytest.raises(SequenceError, match="e.g. until_s and ref_mm"):
        sq.load(two)
    table = tmp_path / "table.toml"
    table.write_text("step = [1, 2]\n")
    with pytest.raises(SequenceError, match="step 1 must be a table"):
        sq.load(table)


def test_a_points_profile_must_last_a_period_and_keeps_its_period(tmp_path):
    one = tmp_path / "one.csv"
    one.write_text("time_s,position_mm\n0,2\n")
    with pytest.raises(SequenceError, match=r"one\.csv:2: the profile must last at least one period"):
        sq.load(one)
    two = tmp_path / "two.csv"
    two.write_text("time_s,position_mm\n0,0\n0.1,5\n")
    assert sq.load(two, period=2e-3).period == 2e-3
    # exactly one period is enough (a mutation survivor refused it)
    short = tmp_path / "short.csv"
    short.write_text("time_s,position_mm\n0,0\n0.001,5\n")
    assert sq.load(short).period == 1e-3


def test_a_bad_number_names_its_column_and_a_bad_ramp_its_positions(tmp_path):
    for text, col in (("t_end_s,ref_mm\n0.5,0\n1.0,abc\n", "ref_mm"), ("t_end_s,ref_mm\n0.5,0\nx,3\n", "t_end_s")):
        bad = tmp_path / "bad.csv"
        bad.write_text(text)
        with pytest.raises(SequenceError, match=rf"bad\.csv:3: {col}: '\w+' is not a number"):
            sq.load(bad)
    with pytest.raises(ValueError, match=r"0\.600 s ramp from 16 to 10 mm at t = 1\.500 s does not fit"):
        sq.smooth(sq.benchmark(1), 0.6)
    # the dwell it does not fit in is the 10 mm one, 1.5 s to 2.0 s (a mutation survivor gave
    # its end plus its start)
    with pytest.raises(ValueError, match=r"does not fit in its 0\.500 s dwell; "):
        sq.smooth(sq.benchmark(1), 0.6)


def test_step_end_times_out_of_order_say_what_is_required():
    for steps in ([(0.0, 0.0), (0.5, 3e-3)], [(0.5, 0.0), (0.5, 3e-3)], [(0.5, 0.0), (0.2, 3e-3)]):
        with pytest.raises(SequenceError, match=r"^step end times must be increasing, at least one period "
                                                r"\(0\.001 s\) apart, and the first one positive$"):
            sq.from_steps(steps)


def test_a_sequence_file_is_utf8_whatever_the_locale(tmp_path):
    """save writes UTF-8 under an ASCII locale too (a mutation survivor left the encoding to the
    locale: the same bytes here, where the locale is UTF-8). The child process imports the
    package from this process's path, so a mutant under test is the one it runs."""
    import os
    import subprocess
    import sys
    sq.save(tmp_path / "here.toml", [(0.5, 4e-3)], name="Kupplung \u00e9")   # in-process too
    env = dict(os.environ, LC_ALL="C", LANG="C", PYTHONUTF8="0", PYTHONPATH=os.pathsep.join(sys.path))
    if env.get("MUTANT_UNDER_TEST") in ("stats", "fail"):  # mutmut's own passes: the child runs the original
        env["MUTANT_UNDER_TEST"] = ""
    code = ("import sys; from clutchctl import sequences as sq; "
            "sq.save(sys.argv[1], [(0.5, 4e-3)], name='Kupplung \\u00e9')")
    for suffix in (".toml", ".csv"):
        path = tmp_path / f"there{suffix}"
        subprocess.run([sys.executable, "-c", code, str(path)], env=env, check=True, cwd=tmp_path)
        assert "Kupplung \u00e9" in path.read_bytes().decode("utf-8")
        assert sq.load(path).steps == ((0.5, 4e-3),)


def test_a_toml_error_at_the_end_of_the_file_has_no_line(tmp_path):
    """tomllib places some errors "at end of document", with no line: the message has no line
    number then (a mutation survivor read the line from a match that is not there)."""
    cut = tmp_path / "cut.toml"
    cut.write_text("[[step]]\nuntil_s = ")
    with pytest.raises(SequenceError, match=r"/cut\.toml: not valid TOML: Invalid value \(at end of document\)$") as e:
        sq.load(cut)
    assert e.value.line is None


def test_steps_one_period_apart_are_allowed_and_a_bad_time_is_named():
    """The shortest step is one period (a mutation survivor wanted two); a NaN point time is
    refused by its own check (another let it through to a later one); a too-long sequence
    says how many samples it has."""
    np.testing.assert_array_equal(sq.from_steps([(0.001, 0.0), (0.002, 3e-3)]), [0.0, 3e-3])
    with pytest.raises(SequenceError, match=r"^point times must be finite, non-negative and not decreasing$"):
        sq.from_points([(0.0, 0.0), (float("nan"), 3e-3), (0.5, 3e-3)])
    with pytest.raises(SequenceError, match=r"^the sequence lasts 700 s \(700000 samples\): at most 600 s"):
        sq.from_steps([(700.0, 3e-3)])


def test_a_profile_starting_before_time_zero_is_refused_and_one_point_holds_its_position():
    """The first point's time is the one that must not be negative, whatever the later ones are;
    a profile of one point holds that point's position to its time (a mutation survivor,
    from_points_24, tested the second point's time: a profile from -0.1 s passed, and a profile
    of one point failed with an IndexError)."""
    with pytest.raises(SequenceError, match=r"^point times must be finite, non-negative and not decreasing$"):
        sq.from_points([(-0.1, 0.0), (0.5, 3e-3)])
    np.testing.assert_array_equal(sq.from_points([(0.003, 2e-3)]), [2e-3, 2e-3, 2e-3])


def test_toml_without_a_reader_says_what_to_install(tmp_path, monkeypatch):
    """On Python 3.9 and 3.10 (pyproject: >= 3.9) without tomli, a TOML sequence is one line that
    names what is missing."""
    path = tmp_path / "seq.toml"
    path.write_text("[[step]]\nuntil_s = 0.5\nref_mm = 0\n", encoding="utf-8")
    monkeypatch.setattr(sq, "_toml_module", lambda: None)
    with pytest.raises(SequenceError) as info:
        sq.load(path)
    assert str(info.value) == f"{path}: reading TOML needs Python 3.11 or the 'tomli' package"


def test_a_toml_point_without_its_position_names_the_keys_a_point_takes(tmp_path):
    path = tmp_path / "seq.toml"
    path.write_text("[[point]]\ntime_s = 0.5\n", encoding="utf-8")
    with pytest.raises(SequenceError) as info:
        sq.load(path)
    assert str(info.value).endswith("[[point]] needs exactly one time and one position, e.g. time_s and position_mm")


def test_a_step_to_the_end_of_the_stroke_is_allowed():
    """The reference may stay within [0, X1_MAX]: the stroke's end itself is a position."""
    ref = sq.from_steps([(0.5, 0.0), (1.0, sq.X1_MAX)])
    assert ref.max() == sq.X1_MAX
    with pytest.raises(SequenceError, match="outside"):
        sq.from_steps([(0.5, 0.0), (1.0, np.nextafter(sq.X1_MAX, 1.0))])


def test_a_quoted_key_with_a_bad_value_names_its_tables_line(tmp_path):
    """tomllib gives no positions; a key the line scanner does not read (a quoted one) is
    reported at its [[step]] header, not without a line."""
    path = tmp_path / "seq.toml"
    path.write_text('[[step]]\nuntil_s = 0.5\nref_mm = 0\n\n[[step]]\nuntil_s = 1.0\n"ref_mm" = 40\n', encoding="utf-8")
    with pytest.raises(SequenceError) as info:
        sq.load(path)
    assert info.value.line == 5, str(info.value)
    assert str(info.value).startswith(f"{path}:5: ")


def test_a_saved_csv_has_the_lowercase_header_the_docs_name(tmp_path):
    path = tmp_path / "seq.csv"
    sq.save(path, [(0.5, 0.0), (1.0, 0.004)], name="two")
    assert path.read_text(encoding="utf-8").splitlines()[:2] == ["# two", "t_end_s,ref_mm"]
    # without a name, no comment line: the header comes first (a mutation survivor, save_22,
    # wrote "# None")
    sq.save(path, [(0.5, 0.0), (1.0, 0.004)])
    assert path.read_text(encoding="utf-8").splitlines()[:2] == ["t_end_s,ref_mm", "0.5,0.0"]


def test_a_first_step_of_exactly_one_period_loads(tmp_path):
    """A step file's first end time needs only to be one period in (a mutation survivor,
    _rows_to_sequence_16, wanted two periods)."""
    path = tmp_path / "short_first.csv"
    path.write_text("t_end_s,ref_mm\n0.001,2\n0.005,4\n")
    seq = sq.load(path)
    np.testing.assert_array_equal(seq.ref, [2e-3, 4e-3, 4e-3, 4e-3, 4e-3])
    assert seq.steps == ((0.001, 2e-3), (0.005, 4e-3))


def test_a_sequence_of_exactly_the_longest_duration_is_allowed():
    """MAX_DURATION_S (600 s) is the longest sequence, inclusive: 600 s is refused only one
    period beyond it (a mutation survivor refused 600 s itself)."""
    assert sq.from_steps([(0.5, 0.0), (sq.MAX_DURATION_S, 5e-3)]).size == sq.MAX_SAMPLES
    assert sq.from_points([(0.0, 0.0), (sq.MAX_DURATION_S, 5e-3)]).size == sq.MAX_SAMPLES
    with pytest.raises(SequenceError, match=r"lasts 600\.001 s"):
        sq.from_steps([(0.5, 0.0), (sq.MAX_DURATION_S + sq.PERIOD, 5e-3)])


def test_a_period_that_is_not_positive_is_a_sequence_error():
    """A zero period is one SequenceError ("inf samples"), not a ZeroDivisionError (a mutation
    survivor divided by it)."""
    with pytest.raises(SequenceError, match=r"^the sequence lasts 1 s \(inf samples\): at most 600 s"):
        sq.from_steps([(1.0, 0.0)], period=0.0)


def test_a_toml_error_is_tomllibs_message_without_its_position(tmp_path):
    """tomllib's "(at line 3, column 10)" is replaced by the file:line prefix, and nothing else
    of its message changes (a mutation survivor put text in the position's place)."""
    bad = tmp_path / "bad.toml"
    bad.write_text("[[step]]\nuntil_s = 0.5\nref_mm = = 3\n", encoding="utf-8")
    with pytest.raises(SequenceError) as e:
        sq.load(bad)
    assert str(e.value) == f"{bad}:3: not valid TOML: Invalid value"


def test_a_repeated_point_profile_is_no_step_sequence():
    """Only a step sequence has steps: a point profile repeated, and repeated again, has None
    (a mutation survivor gave it "", which the next repeat took for an empty step list)."""
    prof = sq.Sequence(sq.from_points([(0.0, 0.0), (0.5, 5e-3), (1.0, 5e-3)]), "profile")
    twice = sq.repeat(prof, 2)
    assert twice.steps is None and len(twice) == 2 * len(prof)
    again = sq.repeat(twice, 2)
    assert again.steps is None and len(again) == 4 * len(prof)
    steps = sq.repeat(sq.Sequence(sq.from_steps([(0.5, 0.0), (1.0, 5e-3)]), "s", ((0.5, 0.0), (1.0, 5e-3))), 2)
    assert steps.steps == ((0.5, 0.0), (1.0, 5e-3), (1.5, 0.0), (2.0, 5e-3))


def test_smoothing_a_float32_or_integer_reference_ramps_in_float64():
    """smooth() works in float64 whatever the reference's dtype: a float32 reference gives the
    ramp of its values in float64, an integer one is not truncated (a mutation survivor kept the
    input's dtype: float32 ramps, integer ramps rounded to whole metres)."""
    ref = np.r_[np.zeros(100), np.full(300, 5e-3)]
    f32 = ref.astype(np.float32)
    out = sq.smooth(f32, 0.05)
    assert out.dtype == np.float64
    np.testing.assert_array_equal(out, sq.smooth(f32.astype(np.float64), 0.05))
    ints = sq.smooth([0] * 100 + [1] * 300, 0.05)   # a unit step (1 m: smooth checks no stroke)
    assert ints.dtype == np.float64 and 0.0 < ints[110] < 1.0
    np.testing.assert_array_equal(ints, sq.smooth(np.r_[np.zeros(100), np.ones(300)], 0.05))


def test_a_point_outside_the_stroke_is_named_by_its_index():
    with pytest.raises(SequenceError, match=r"^point 1: position .*0\.03.* m is outside \[0, 0\.025\] m"):
        sq.from_points([(0.0, 0.0), (0.5, 0.03)])


def test_a_ramp_that_fills_its_whole_dwell_fits():
    """A ramp may take the whole dwell up to the next step (k + n == the next edge); one period
    more does not fit (a mutation survivor refused the exact fit)."""
    ref = np.r_[np.zeros(100), np.full(50, 5e-3), np.full(100, 3e-3)]
    out = sq.smooth(ref, 0.050)
    assert out[149] == 5e-3 and out[148] < 5e-3 and out[150] < 5e-3
    with pytest.raises(ValueError, match="does not fit in its 0.050 s dwell"):
        sq.smooth(ref, 0.051)


def test_a_profiles_duration_is_its_last_points_time():
    """The 600 s limit applies to the last point, not to an earlier one."""
    with pytest.raises(SequenceError, match="the profile lasts 700 s"):
        sq.from_points([(0.0, 0.0), (1.0, 1e-3), (700.0, 1e-3)])


def test_toml_errors_about_the_tables_and_the_name_name_the_file(tmp_path):
    f = tmp_path / "flat.toml"
    assert _load_error(f, "step = 5\n") == f"{f}: step must be an array of tables: write [[step]]"
    g = tmp_path / "named.toml"
    assert _load_error(g, "name = 3\n[[step]]\nuntil_s = 1.0\nref_mm = 2.0\n") == f"{g}: name must be a string"


def test_an_empty_profile_and_an_unknown_shape_say_what_is_needed():
    """The messages in full (mutation survivors of a CI draw: from_points_6, the empty profile's
    message gone; smooth_7, the shapes joined with filler text)."""
    with pytest.raises(SequenceError, match=r"^a profile needs at least one point$"):
        sq.from_points([])
    with pytest.raises(ValueError, match=r"^smoothing shape must be one of cosine, quintic, got 'linear'$"):
        sq.smooth(sq.benchmark(1), 0.1, "linear")


def test_a_ramp_of_two_periods_passes_its_midpoint_and_one_period_is_the_step():
    """A ramp lasting n periods puts its samples at g(1/n), ..., g(1): two periods give the
    shape's midpoint (0.5 for both shapes) and then the new value; a ramp of one period or less
    is the step itself (a mutation survivor, smooth_93, left two-period ramps as steps)."""
    ref = np.r_[np.zeros(5), np.full(5, 4e-3)]
    for shape in sq.SHAPES:
        two = sq.smooth(ref, 2e-3, shape)
        np.testing.assert_allclose(two[4:7], [0.0, 2e-3, 4e-3], rtol=0, atol=1e-15)
        np.testing.assert_array_equal(sq.smooth(ref, 1e-3, shape), ref)


def test_step_and_header_errors_say_what_came_before_and_what_was_given(tmp_path):
    """The messages in full (mutation survivors of a CI draw: _rows_to_sequence_78, the previous
    end time swapped for 0 and None; load_csv_65, the header joined with filler text)."""
    twice = tmp_path / "twice.csv"
    twice.write_text("t_end_s,ref_mm\n0.5,0\n0.5,2\n")
    with pytest.raises(SequenceError) as info:
        sq.load(twice)
    assert str(info.value) == (f"{twice}:3: end time 0.5 s must be at least one period (1 ms) after the "
                               "previous one (0.5 s)")
    first = tmp_path / "first.csv"
    first.write_text("t_end_s,ref_mm\n0,0\n")
    with pytest.raises(SequenceError) as info:
        sq.load(first)
    assert str(info.value) == (f"{first}:2: end time 0 s must be at least one period (1 ms) after the "
                               "previous one (0 s)")
    header = tmp_path / "header.csv"
    header.write_text("time,pos\n0,0\n")
    with pytest.raises(SequenceError) as info:
        sq.load(header)
    assert str(info.value).startswith(f"{header}:1: header 'time,pos' needs exactly one time and one position "
                                      "column (time column one of t_end_s, ")


# --- the whole sequences room under mutmut (issue 25, 2026-12-25): its survivors -----------------

def test_list_errors_say_what_is_wrong_in_full():
    """The messages of from_steps, from_points, benchmark and repeat, whole (survivors
    from_steps_7/_8/_22/_23, benchmark_5, repeat_4, from_points_53: filler or no text); decreasing
    point times are refused by from_points itself (from_points_27 dropped that test); a profile
    whose last point rounds to sample 0 lasts no period (from_points_51 returned an empty one)."""
    with pytest.raises(SequenceError, match=r"^a sequence needs at least one step$"):
        sq.from_steps([])
    for t in (math.inf, math.nan):
        with pytest.raises(SequenceError, match=r"^step end times must be finite$"):
            sq.from_steps([(0.5, 0.0), (t, 1e-3)])
    with pytest.raises(SequenceError, match=r"^point times must be finite, non-negative and not decreasing$"):
        sq.from_points([(0.0, 0.0), (0.5, 1e-3), (0.4, 1e-3)])
    for last in (0.0, 0.0004):     # 0 and 0.4 periods: both round to 0 samples
        with pytest.raises(SequenceError, match=r"^a profile must last at least one period \(0\.001 s\)$"):
            sq.from_points([(0.0, 1e-3), (last, 1e-3)])
    with pytest.raises(SequenceError, match=r"^repeats must be at least 1, got 0$"):
        sq.benchmark(0)
    seq = sq.Sequence(sq.from_steps([(0.5, 0.0)]), "s", ((0.5, 0.0),))
    with pytest.raises(SequenceError, match=r"^repeats must be at least 1, got 0$"):
        sq.repeat(seq, 0)


def test_a_profiles_last_segment_ramps_to_its_last_point():
    """Between the last two points the profile is linear too: (0, 0) to (4 ms, 4 mm) is 0, 1, 2,
    3 mm at 0-3 ms (survivor from_points_85 paired the last segment's start with itself: flat)."""
    np.testing.assert_allclose(sq.from_points([(0.0, 0.0), (0.004, 4e-3)]), [0.0, 1e-3, 2e-3, 3e-3],
                               rtol=0, atol=1e-15)
    np.testing.assert_allclose(sq.from_points([(0.001, 1e-3), (0.002, 1e-3), (0.005, 4e-3)]),
                               [1e-3, 1e-3, 1e-3, 2e-3, 3e-3], rtol=0, atol=1e-15)


def test_to_steps_of_steps_one_sample_long():
    """A step of one sample is a step with its own value (survivor to_steps_33 took each step's
    value from the sample before its last: the previous step's here)."""
    assert sq.to_steps([1e-3, 2e-3, 2e-3, 3e-3]) == ((0.001, 1e-3), (0.003, 2e-3), (0.004, 3e-3))


def test_repeat_once_is_the_sequence_and_a_repeat_keeps_its_period_and_whole_nanoseconds():
    """repeat(seq, 1) is seq itself (survivors repeat_2, _3 refused one); a repeat keeps the
    sequence's period (repeat_38 gave it the default 1 ms: half the duration at 2 ms); the step
    times of a repeat are t + i x duration rounded to the nanosecond, so an end time given to
    0.1 ns (0.5000000004 s, as a file may write it) is 0.5 s and 1.5 s (repeat_28 kept 10
    decimals: 0.5000000004 and 1.5000000004)."""
    steps = ((0.5, 0.0), (1.0, 5e-3))
    seq = sq.Sequence(sq.from_steps(steps), "s", steps)
    assert sq.repeat(seq, 1) is seq
    slow = sq.Sequence(sq.from_steps(steps, 2e-3), "slow", steps, 2e-3)
    twice = sq.repeat(slow, 2)
    assert twice.period == 2e-3 and len(twice) == 1000 and twice.duration == pytest.approx(2.0)
    assert twice.steps == ((0.5, 0.0), (1.0, 5e-3), (1.5, 0.0), (2.0, 5e-3))
    fine = ((0.5000000004, 0.0), (1.0, 5e-3))
    again = sq.repeat(sq.Sequence(sq.from_steps(fine), "fine", fine), 2)
    assert again.steps == ((0.5, 0.0), (1.0, 5e-3), (1.5, 0.0), (2.0, 5e-3))


def test_builtin_names_every_built_in_and_plays_one_without_a_default_once(monkeypatch):
    """The unknown-name message whole, listing the built-ins joined by ', ' (survivors builtin_4,
    _6, _7); a built-in without an entry in DEFAULT_REPEATS is played once (builtin_12, _15 gave
    it None and 2 repeats; builtin_14, argued equivalent while BUILTIN had only the benchmark,
    gives None too)."""
    with pytest.raises(SequenceError) as info:
        sq.builtin("fig9")
    assert str(info.value) == "unknown sequence 'fig9': built-in sequences are benchmark, or give a .csv or .toml file"
    asked = []

    def ramp(repeats):
        asked.append(repeats)
        return sq.Sequence(sq.from_points([(0.0, 0.0), (0.5, 5e-3)]), "ramp")

    monkeypatch.setitem(sq.BUILTIN, "ramp", ramp)
    assert sq.builtin("ramp").label == "ramp" and asked == [1]
    sq.builtin("ramp", 3)
    assert asked == [1, 3]
    with pytest.raises(SequenceError) as info:
        sq.builtin("fig9")
    assert str(info.value) == ("unknown sequence 'fig9': built-in sequences are benchmark, ramp, "
                               "or give a .csv or .toml file")


def test_csv_header_and_empty_file_errors_in_full(tmp_path):
    """The messages whole (survivors load_csv_54/_56/_57/_111, _columns_help_4,
    _rows_to_sequence_7/_13/_14: filler text, the position columns joined by 'XX, XX', "no
    steps" for a point file); a header with two position columns is refused (load_csv_35 let
    one time column with any number of position columns through); a field with a letter after
    its digits is no number (_number_3 stripped 'X' with the blanks); a .txt is no sequence
    file (load_24)."""
    cases = [
        ("rows.csv", "0.5,0\n1.0,3\n", ":1: the first row must be a header with units, e.g. "
                                      "'t_end_s,ref_mm' or 'time_s,position_mm'"),
        ("two.csv", "t_end_s,ref_mm,position_mm\n0.5,0,0\n",
         ":1: header 't_end_s,ref_mm,position_mm' needs exactly one time and one position column "
         "(time column one of t_end_s, t_end_ms, until_s, until_ms, time_s, time_ms, t_s, t_ms; "
         "position column one of ref_mm, position_mm, x1_mm, ref_m, position_m, x1_m)"),
        ("empty.csv", "", ": empty file: expected a header such as 't_end_s,ref_mm' and rows"),
        ("nopoints.csv", "time_s,position_mm\n", ": no points in the file"),
        ("nosteps.csv", "t_end_s,ref_mm\n", ": no steps in the file"),
        ("x.csv", "t_end_s,ref_mm\n0.5,5X\n", ":2: ref_mm: '5X' is not a number (plain ASCII decimals only)"),
        ("seq.txt", "t_end_s,ref_mm\n0.5,5\n", ": sequence files must end in .csv or .toml"),
    ]
    for name, text, tail in cases:
        path = tmp_path / name
        assert _load_error(path, text) == f"{path}{tail}"


def test_a_file_position_outside_the_stroke_in_full_and_the_stroke_end_loads(tmp_path):
    """30 mm is refused as "position 30 mm is outside [0, 25] mm" (survivors
    _rows_to_sequence_33/_34/_35 printed 30.03, 2.5e-05 and 25.025); 25 mm, the stroke's end,
    loads (_24 refused positions from 25 mm - 1e-9 mm up); a TOML nan is refused at its line
    with the file (_18 let it through to from_steps, whose message names neither)."""
    far = tmp_path / "far.csv"
    assert _load_error(far, "t_end_s,ref_mm\n0.5,0\n1.0,30\n") == f"{far}:3: position 30 mm is outside [0, 25] mm"
    end = tmp_path / "end.csv"
    end.write_text("t_end_s,ref_mm\n0.5,0\n1.0,25\n", encoding="utf-8")
    seq = sq.load(end)
    assert seq.steps == ((0.5, 0.0), (1.0, sq.X1_MAX)) and seq.ref.max() == sq.X1_MAX
    # a hair beyond the end is the file's error too, with its line and in mm (it used to pass the
    # file's check and fail in from_steps, in metres and without the file)
    hair = tmp_path / "hair.csv"
    assert _load_error(hair, "t_end_s,ref_mm\n0.5,0\n1.0,25.0000000001\n") == f"{hair}:3: position 25.0000000001 mm is outside [0, 25] mm"
    nan = tmp_path / "nan.toml"
    assert _load_error(nan, "[[step]]\nuntil_s = 0.5\nref_mm = nan\n") == f"{nan}:3: position nan mm is outside [0, 25] mm"


@pytest.mark.parametrize("mm", ["0", "25"])
def test_a_toml_steps_bad_time_is_named_at_its_time_key_at_either_end_of_the_stroke(tmp_path, mm):
    """A step whose end time is wrong is reported at its until_s line when its position is
    within the stroke, its ends included (survivors load_toml_204, _206 took 0 and 25 mm for
    outside and named the ref_mm line)."""
    path = tmp_path / "seq.toml"
    path.write_text(f"[[step]]\nuntil_s = 0.5\nref_mm = 2\n[[step]]\nuntil_s = 0.5\nref_mm = {mm}\n",
                    encoding="utf-8")
    with pytest.raises(SequenceError) as info:
        sq.load(path)
    assert str(info.value) == (f"{path}:5: end time 0.5 s must be at least one period (1 ms) after the "
                               "previous one (0.5 s)")


def test_toml_table_errors_in_full(tmp_path):
    """Neither kind of table, both, and a step that is no table: the messages whole (survivors
    load_toml_81/_83/_84/_86/_87/_91: filler or capitals, ", not both" always or never;
    _121/_124: the file not named)."""
    cases = [
        ("name = 'x'\n", ": expected either [[step]] tables (until_s, ref_mm) or [[point]] tables "
                         "(time_s, position_mm)"),
        ("[[step]]\nuntil_s = 1\nref_mm = 0\n[[point]]\ntime_s = 0\nposition_mm = 0\n",
         ": expected either [[step]] tables (until_s, ref_mm) or [[point]] tables (time_s, position_mm), "
         "not both"),
        ("step = [1, 2]\n", ": step 1 must be a table"),
    ]
    for text, tail in cases:
        path = tmp_path / "seq.toml"
        assert _load_error(path, text) == f"{path}{tail}"


def test_keys_under_another_table_are_not_a_steps(tmp_path):
    """The line scanner stops taking keys for a step at the next table header, indented or not:
    a quoted key of the step (which it does not read) is named at its [[step]] header, not at a
    key of the same name in a later [name] table (survivors _TomlLines.__init___15/_16 did not
    see the indented header and named line 5; _17 failed with a TypeError)."""
    path = tmp_path / "seq.toml"
    assert _load_error(path, '[[step]]\nuntil_s = 0.5\n"ref_mm" = "x"\n  [name]\n  ref_mm = 1\n') == f"{path}:1: ref_mm: 'x' is not a number"


def test_a_file_loaded_at_another_period_is_sampled_at_it(tmp_path):
    """load(path, period) samples steps and points at that period and keeps it (survivors
    _rows_to_sequence_101 kept the default period, _105 and _134 sampled at 1 ms, load_19 read a
    TOML at 1 ms)."""
    steps = tmp_path / "steps.csv"
    steps.write_text("t_end_s,ref_mm\n0.5,0\n1.0,5\n", encoding="utf-8")
    toml = tmp_path / "steps.toml"
    toml.write_text("[[step]]\nuntil_s = 0.5\nref_mm = 0\n[[step]]\nuntil_s = 1.0\nref_mm = 5\n", encoding="utf-8")
    for path in (steps, toml):
        seq = sq.load(path, period=2e-3)
        assert seq.period == 2e-3 and len(seq) == 500 and seq.duration == pytest.approx(1.0)
        assert seq.ref[249] == 0.0 and seq.ref[250] == 5e-3
    points = tmp_path / "points.csv"
    points.write_text("time_s,position_mm\n0,0\n0.008,4\n", encoding="utf-8")
    seq = sq.load(points, period=2e-3)
    assert seq.period == 2e-3
    np.testing.assert_allclose(seq.ref, [0.0, 1e-3, 2e-3, 3e-3], rtol=0, atol=1e-15)


def test_a_file_of_exactly_the_size_limit_loads(tmp_path, monkeypatch):
    """MAX_FILE_BYTES is inclusive: a file of exactly that many bytes loads, one byte more is
    refused (survivor _read_text_11 refused the exact size)."""
    monkeypatch.setattr(sq, "MAX_FILE_BYTES", 1000)
    head = "t_end_s,ref_mm\n0.5,2\n"                       # 21 bytes
    text = head + "#" + "x" * (1000 - len(head) - 2) + "\n"
    assert len(text.encode()) == 1000
    path = tmp_path / "exact.csv"
    path.write_text(text, encoding="utf-8")
    assert sq.load(path).steps == ((0.5, 2e-3),)
    assert _load_error(path, text + "\n") == f"{path}: larger than 1000 bytes: not a sequence file (at most 600 s of steps or points)"


@pytest.mark.skipif(not hasattr(__import__("os"), "mkfifo"), reason="needs a named pipe (POSIX)")
def test_a_file_that_never_ends_is_refused_after_the_limit(tmp_path, monkeypatch):
    """A file is read only to MAX_FILE_BYTES + 1 bytes, so one that does not end (/dev/zero, a
    pipe) is refused without being read to its end (survivor _read_text_8 read it whole). The
    pipe here is fed 1 MiB, far above the 1000-byte limit and the pipe's buffer: the reader
    closes it after 1001 bytes and the feeder's next write finds it broken."""
    import os
    import threading
    monkeypatch.setattr(sq, "MAX_FILE_BYTES", 1000)
    fifo = tmp_path / "endless.csv"
    os.mkfifo(fifo)
    ended = []

    def feed():
        try:
            with open(fifo, "wb", buffering=0) as f:
                for _ in range(256):
                    f.write(b"#" * 4096)
            ended.append("fed to the end")
        except BrokenPipeError:
            ended.append("reader closed")

    feeder = threading.Thread(target=feed, daemon=True)
    feeder.start()
    with pytest.raises(SequenceError) as info:
        sq.load(fifo)
    assert str(info.value) == f"{fifo}: larger than 1000 bytes: not a sequence file (at most 600 s of steps or points)"
    feeder.join(30)
    assert ended == ["reader closed"]


def test_smoothing_errors_in_full():
    """The max_accel argument's message and the ramp that does not fit, whole (survivors
    smooth_13/_14 named "XXmax_accelXX" and "MAX_ACCEL", _114/_115 changed the advice)."""
    with pytest.raises(ValueError) as info:
        sq.smooth(sq.benchmark(1), max_accel=0)
    assert str(info.value) == "max_accel must be > 0, got 0"
    with pytest.raises(ValueError) as info:
        sq.smooth(sq.benchmark(1), 0.6)
    assert str(info.value) == ("a 0.600 s ramp from 16 to 10 mm at t = 1.500 s does not fit in its 0.500 s "
                               "dwell; use a shorter ramp or looser limits")


@pytest.mark.parametrize("shape", sq.SHAPES)
def test_a_one_period_ramp_is_the_step_bit_for_bit(shape):
    """A ramp of one period is not computed: the step stays as it is. 16 -> 7 mm shows it:
    a + (b - a) x g(1) = 0.016 + (0.007 - 0.016) is not the double 0.007 (survivor smooth_92
    computed the one-sample ramp)."""
    ref = np.r_[np.full(5, 16e-3), np.full(5, 7e-3)]
    out = sq.smooth(ref, 1e-3, shape)
    np.testing.assert_array_equal(out, ref)
    assert out[5] == 7e-3


def test_rate_and_acceleration_limits_stretch_a_ramp_by_its_height():
    """A limited ramp lasts as long as its height |b - a| needs, not |b + a| (survivors smooth_74,
    _85): 10 -> 4 mm (6 mm), cosine (peak slope pi/2, peak curvature pi^2/2): at 0.15 m/s,
    T = (pi/2) 6e-3 / 0.15 = 62.83 ms, 63 samples; at 8 m/s^2, T = sqrt((pi^2/2) 6e-3 / 8) =
    60.84 ms, 61 samples (the mutants: 147 and 93 samples)."""
    ref = np.r_[np.full(100, 10e-3), np.full(200, 4e-3)]
    for limits, n in (({"max_rate": 0.15}, 63), ({"max_accel": 8.0}, 61)):
        out = sq.smooth(ref, 0.0, **limits)
        assert out[99] == 10e-3 and 4e-3 < out[100 + n - 2] < 10e-3 and out[100 + n - 1] == 4e-3, limits
        np.testing.assert_array_equal(out[100 + n - 1:], 4e-3)


def test_a_step_too_small_to_ramp_leaves_the_next_step_ramped_from_it():
    """Under a rate limit of 0.15 m/s a 0.05 mm step ramps in (pi/2) 5e-5 / 0.15 = 0.52 ms: one
    sample, so it stays a step; the 3.95 mm step after its one-sample dwell still ramps, from
    0.05 mm, in 41.36 ms: 42 samples, the first 0.05 + 3.95 (1 - cos(pi / 42)) / 2 = 0.055522 mm
    (survivor smooth_94 stopped smoothing at the first short ramp; smooth_62 started the ramp
    from the value two samples back, 0 mm: 0.0056 mm, below the dwell it leaves)."""
    ref = np.r_[np.zeros(100), [5e-5], np.full(100, 4e-3)]
    out = sq.smooth(ref, 0.0, max_rate=0.15)
    np.testing.assert_array_equal(out[:101], ref[:101])
    assert out[101] == pytest.approx(5.55225e-5, rel=1e-5)
    assert np.all(np.diff(out[100:143]) > 0) and out[141] < 4e-3 and out[142] == 4e-3
    np.testing.assert_array_equal(out[142:], 4e-3)
