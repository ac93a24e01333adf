"""The mutation campaigns' own logic (tools/mutation, docs/TESTING.md): what counts as a code
change, the deterministic sample and the score. The rules themselves are checked where
universalmutator is installed (`make mutation` installs it)."""
import importlib.util
import pathlib
import sys

import pytest

TOOLS = pathlib.Path(__file__).resolve().parents[2] / "tools" / "mutation"


def _load(name):
    spec = importlib.util.spec_from_file_location(name, TOOLS / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod
    spec.loader.exec_module(mod)
    return mod


cpp = _load("cpp_mutants")
py = _load("py_mutants")


def test_comments_are_blanked_and_strings_kept_or_emptied():
    src = 'a = 1; // b < c\n/* x\n y */ s = "p // q";\n'
    out = cpp.strip_comments(src)
    assert out.count("\n") == src.count("\n") and "b < c" not in out and "y */" not in out
    assert '"p // q"' in out
    assert '""' in cpp.strip_comments(src, strings=True)


def test_the_sample_is_a_stable_subset():
    ms = [{"room": r, "file": f"cpp/{r}/x.cpp", "line": i, "id": str(i), "key": k}
          for i, (r, k) in enumerate([("can", 9), ("can", 3), ("can", 6), ("plant", 4), ("plant", 2)])]
    two = cpp.select(ms, per_room=2, every=None)
    assert sorted(m["key"] for m in two) == [2, 3, 4, 6]
    # One more mutant elsewhere does not move the others' choice.
    more = cpp.select(ms + [{"room": "plant", "file": "cpp/plant/y.cpp", "line": 1, "id": "x", "key": 100}], 2, None)
    assert [m["key"] for m in more] == [m["key"] for m in two]
    assert sorted(m["key"] for m in cpp.select(ms, None, 3)) == [3, 6, 9]


def test_the_score_counts_detected_against_survived_only():
    rs = ([{"room": "can", "status": "killed"}] * 8 + [{"room": "can", "status": "timeout"}]
          + [{"room": "can", "status": "survived"}] + [{"room": "can", "status": s} for s in
                                                       ("equivalent", "invalid", "untested")])
    t = cpp.tally(rs)["can"]
    assert cpp.score(t) == pytest.approx(0.9)
    assert cpp.check_score(rs, 0.9) == 0 and cpp.check_score(rs, 0.95) == 1
    rs2 = rs + [{"room": "plant", "status": "killed"}] * 10
    assert cpp.check_score(rs2, 0.95) == 1 and cpp.check_score(rs2, 0.95, pooled=True) == 0


def test_python_rooms_name_modules_and_their_tests():
    root = TOOLS.parents[1]
    for room, paths in py.MODULES.items():
        for p in paths:
            assert (root / "python/harness/clutchctl" / p[len("src/clutchctl/"):]).is_file(), p
        for t in py.TESTS[room]:
            assert (root / t).is_file(), t
    assert py.module_of("clutchctl.calibration.fit.x_fit__mutmut_3") == "calibration"
    assert py.module_of("clutchctl.metrics.x_dwells__mutmut_1") == "metrics"


def test_tests_narrows_the_judges_to_known_test_files(tmp_path, monkeypatch, capsys):
    """py_mutants --tests: only the rooms' own test files, named in mutmut's test selection."""
    with pytest.raises(SystemExit) as e:
        py.main(["--tests", "tests/python/test_nothing_here.py"])
    assert e.value.code == 2 and "test_nothing_here.py" in capsys.readouterr().err
    with pytest.raises(SystemExit) as e:  # another room's tests
        py.main(["--rooms", "metrics", "--tests", "tests/python/test_calibration_parts.py"])
    assert e.value.code == 2 and "not a test file of the rooms" in capsys.readouterr().err
    with pytest.raises(SystemExit) as e:  # a resumed stage keeps the selection it was staged with
        py.main(["--resume", "--rooms", "calibration", "--tests", "tests/python/test_calibration_parts.py"])
    assert e.value.code == 2 and "fresh stage" in capsys.readouterr().err
    monkeypatch.setattr(py, "installed_package", lambda: tmp_path / "nowhere")

    def fake_copy(src, dst, **kw):  # the staged tree's directories, empty
        pathlib.Path(dst).mkdir(parents=True, exist_ok=True)
    monkeypatch.setattr(py.shutil, "copytree", fake_copy)
    (tmp_path / "nowhere").mkdir()
    with pytest.raises(SystemExit):  # no compiled _core in the fake install: stops after the copy
        py.stage(tmp_path / "st", ["calibration"], tests=["tests/python/test_calibration_parts.py"])
    (tmp_path / "nowhere" / "_core.fake.so").write_bytes(b"")
    def fake_copy2(a, b):
        b = pathlib.Path(b)
        (b / pathlib.Path(a).name if b.is_dir() else b).write_bytes(b"")
    monkeypatch.setattr(py.shutil, "copy2", fake_copy2)
    py.stage(tmp_path / "st", ["calibration"], tests=["tests/python/test_calibration_parts.py"])
    text = (tmp_path / "st" / "pyproject.toml").read_text()
    assert 'pytest_add_cli_args_test_selection = ["tests/python/test_calibration_parts.py"]' in text
    py.stage(tmp_path / "st", ["calibration"])
    text = (tmp_path / "st" / "pyproject.toml").read_text()
    assert '"tests/python/test_calibration.py", "tests/python/test_calibration_bootstrap_mutants.py"' in text


def test_the_rules_mutate_operators_not_templates_comments_or_exponents():
    import universalmutator  # noqa: F401  (installed by make install: missing, this fails, not skips)
    import tempfile
    with tempfile.TemporaryDirectory() as tmp:
        src = pathlib.Path(tmp)
        (src / "cpp/can").mkdir(parents=True)
        (src / "cpp/can/x.cpp").write_text(
            "#include <array>\n"
            "std::array<double, 3> a;  // if (x < y) never\n"
            "bool f(int n) { return n < 4 && g(2e-5); }\n"
            "int h(int k) {\n  k = k + 1;\n  return k;\n}\n")
        found = {(m["line"], m["mutant"]) for m in cpp.generate(src, pathlib.Path("cpp/can/x.cpp"))}
    assert {line for line, _ in found} == {2, 3, 5}, found   # not the include
    # The template's bracket and the comment are left alone; its size is a literal like any.
    assert {m for line, m in found if line == 2} == {"std::array<double, (3 + 1)> a;  // if (x < y) never"}
    assert (3, "bool f(int n) { return n <= 4 && g(2e-5); }") in found
    assert (3, "bool f(int n) { return n < 4 || g(2e-5); }") in found
    assert (5, ";/*k = k + 1;*/") in found
    assert not any("e-(" in m for _, m in found)   # no literal mutant inside an exponent


def test_the_ci_draw_is_the_commits_and_moves_with_it():
    """py_mutants --sample: N names per room by a hash of seed and name, the same for the same
    seed (a commit), another set for another; a mutant added elsewhere leaves the choice alone."""
    names = [f"clutchctl.metrics.x_f__mutmut_{i}" for i in range(1, 60)] + \
            [f"clutchctl.sequences.x_g__mutmut_{i}" for i in range(1, 60)]
    a, b = py.draw(names, 5, "c0ffee"), py.draw(names, 5, "c0ffee")
    assert a == b and len(a) == 10
    assert sum(py.module_of(n) == "metrics" for n in a) == 5
    assert py.draw(names, 5, "decade") != a
    more = names + ["clutchctl.metrics.x_h__mutmut_1"]
    assert set(py.draw(more, 5, "c0ffee")) - set(a) <= {"clutchctl.metrics.x_h__mutmut_1"}
    seeded = [{"id": f"{i:012x}", "key": i} for i in range(40)]
    cpp.reseed(seeded, "c0ffee")
    again = [dict(m) for m in seeded]
    cpp.reseed(again, "c0ffee")
    assert [m["key"] for m in seeded] == [m["key"] for m in again] != list(range(40))


def test_a_fixed_cpp_mutant_is_found_by_its_text_and_a_stale_one_is_named():
    ms = [{"file": "cpp/node/e2e.cpp", "line": 90, "original": "if (a > b) x;", "mutant": "if (a >= b) x;", "id": "1"},
          {"file": "cpp/node/e2e.cpp", "line": 91, "original": "if (a > b) x;", "mutant": "if (!(a > b)) x;", "id": "2"}]
    moved = [dict(m, line=m["line"] + 7) for m in ms]   # lines added above: still the same mutants
    entry = {"file": "cpp/node/e2e.cpp", "original": "if (a > b) x;", "mutant": "if (a >= b) x;"}
    for tree in (ms, moved):
        chosen, stale = cpp.match_fixed(tree, [entry])
        assert [m["id"] for m in chosen] == ["1"] and stale == []
    chosen, stale = cpp.match_fixed(ms, [dict(entry, original="if (a < b) x;")])
    assert chosen == [] and len(stale) == 1


def test_the_ci_sample_names_existing_tests():
    """tools/mutation/ci_sample.toml: each reviewed mutant names the test that kills it, and
    that test exists (removing it must be a conscious edit of this file too)."""
    import re
    try:
        import tomllib
    except ModuleNotFoundError:  # Python < 3.11
        import tomli as tomllib
    root = TOOLS.parents[1]
    sample = tomllib.loads((TOOLS / "ci_sample.toml").read_text())
    assert sample["python"] and sample["cpp"]
    for e in sample["python"] + sample["cpp"]:
        path, _, name = e["killed_by"].partition("::")
        text = (root / path).read_text()
        pattern = rf"^def {re.escape(name)}\(" if path.endswith(".py") else rf'^TEST_CASE\("{re.escape(name)}"\)'
        assert re.search(pattern, text, re.M), e["killed_by"]


# --- equivalent.toml names what it argues (tools/mutation/equivalents.py) ---------------------
eq = _load("equivalents")


def test_every_equivalent_entry_still_names_the_change_it_argues():
    """Each [[python]] entry of equivalent.toml stores its mutant's change and the hash of its
    function then: an unchanged hash means mutmut still numbers that function's mutants as when
    the change was checked, so the name still makes it. A function edited since fails here: run
    `.venv/bin/python tools/mutation/equivalents.py --write` (it regenerates the mutants and
    compares), then reread the reason. The same for ci_sample.toml's [[python]] entries (a fixed
    name that came to mean another mutant would guard another test). Each [[cpp]] id must be a mutant of the current source
    with the stored text (an edit above its line moves it: the entry would silently stop
    applying)."""
    entries = eq.load()
    assert entries["python"] and entries["cpp"]
    fixed = eq.load(eq.CI_SAMPLE)["python"]   # the CI sample's reviewed names: the same renumbering
    assert fixed
    edited = [e["name"] for e in entries["python"] + fixed
              if not e.get("change") or e.get("function_hash") != eq.current_hash(e["name"])]
    assert not edited, ("functions edited since their equivalent.toml entry was checked (run "
                        "tools/mutation/equivalents.py --write, then reread each reason): " + ", ".join(edited))
    by_id = eq.cpp_mutants_by_id()   # universalmutator (make install): missing, this fails
    stale = [f"{e['id']} ({e['reason'][:40]}...): {msg}" for e in entries["cpp"]
             for status, msg in [eq.judge_cpp(e, by_id)] if status != "ok"]
    assert not stale, "equivalent.toml's [[cpp]] entries that name no current mutant:\n" + "\n".join(stale)


def test_a_renumbered_python_entry_is_stale_and_an_edited_function_needs_a_unique_change():
    entry = {"name": "clutchctl.sequences.x_f__mutmut_60", "change": ["- a = b < c", "+ a = b <= c"],
             "function_hash": "h0", "reason": "r"}
    assert eq.judge_python(entry, ["- a = b < c", "+ a = b <= c"], "h0")[0] == "ok"
    # mutmut renumbered the function: mutant 60 is another change now.
    assert eq.judge_python(entry, ["- a = b < c", "+ a = b > c"], "h1")[0] == "stale"
    assert eq.judge_python(entry, None, "h1")[0] == "stale"             # no mutant 60 any more
    # Edited, the same change at the same number: counted, unless another mutant makes it too.
    assert eq.judge_python(entry, entry["change"], "h1", makers=[entry["name"]])[0] == "edited"
    assert eq.judge_python(entry, entry["change"], "h1",
                           makers=[entry["name"], "clutchctl.sequences.x_f__mutmut_9"])[0] == "ambiguous"
    assert eq.judge_python(dict(entry, change=[]), entry["change"], "h0")[0] == "unchecked"
    assert set(eq.COUNTED) == {"ok", "edited"}


def test_the_stored_change_is_the_diffs_changed_lines_and_the_hash_sees_only_code(tmp_path):
    diff = ("--- src/clutchctl/m.py\n+++ src/clutchctl/m.py\n@@ -3,7 +3,7 @@\n"
            "     x = 1\n-    return a - 1\n+    return a + 1\n ")
    assert eq.change_of(diff) == ["- return a - 1", "+ return a + 1"]
    assert eq.split_name("clutchctl.calibration.result.xǁCalibrationǁtext__mutmut_41") == (
        "clutchctl.calibration.result", "xǁCalibrationǁtext", 41)
    src = tmp_path / "m.py"
    src.write_text("def f(a):\n    x = 1\n    return a - 1\n\n\nclass C:\n    def g(self):\n        return 2\n")
    h = eq.function_hash(eq.function_source(src, "x_f"))
    assert eq.function_source(src, "xǁCǁg").strip() == "def g(self):\n        return 2"
    assert eq.function_source(src, "x_g") is None
    src.write_text("def f(a):\n\n        x = 1\n        return a - 1\n")        # blank lines, indentation
    assert eq.function_hash(eq.function_source(src, "x_f")) == h
    src.write_text("def f(a):\n    x = 1\n    y = a\n    return a - 1\n")      # a line added
    assert eq.function_hash(eq.function_source(src, "x_f")) != h


def test_the_campaign_counts_a_stale_python_entry_as_survived(monkeypatch):
    """py_mutants counts an equivalent.toml entry only while the named mutant makes the stored
    change (here the real function's hash; mutmut's diffs stand in for a staged tree)."""
    name = "clutchctl.sequences.x_from_points__mutmut_60"
    entry = {"name": name, "change": ["- i = 1", "+ i = 2"], "function_hash": eq.current_hash(name), "reason": "r"}
    diffs = {name: "--- a\n+++ a\n@@ -1 +1 @@\n-i = 1\n+i = 2"}
    monkeypatch.setattr(eq, "mutant_diffs", lambda stage, names: {n: diffs.get(n) for n in names})
    good, stale = py.checked_equivalents(pathlib.Path("."), {name: entry}, [name], [name])
    assert good == {name: "r"} and stale == {}
    diffs[name] = "--- a\n+++ a\n@@ -1 +1 @@\n-i = 1\n+i = 3"          # renumbered: another change
    good, stale = py.checked_equivalents(pathlib.Path("."), {name: entry}, [name], [name])
    assert good == {} and stale[name].startswith("stale")


def test_a_cpp_entry_counts_only_while_its_id_is_a_mutant_of_the_source():
    m = {"id": "abc", "file": "cpp/plant/plant.cpp", "line": 156, "original": "a < b;", "mutant": "a <= b;"}
    text = {k: m[k] for k in ("file", "line", "original", "mutant")}
    assert eq.judge_cpp(dict(text, id="abc", reason="r"), {"abc": m})[0] == "ok"
    assert eq.judge_cpp(dict(text, id="abc", reason="r"), {})[0] == "stale"          # the line moved
    assert eq.judge_cpp(dict(text, id="abc", line=127, reason="r"), {"abc": m})[0] == "stale"
    moved = dict(m, id="def", line=160)
    assert eq.cpp_candidates(dict(text, id="abc"), {"def": moved}) == [moved]
    good, stale = cpp.checked_equivalents({"abc": dict(text, id="abc", reason="r"),
                                           "old": dict(text, id="old", reason="s")}, [m], ["plant"])
    assert good == {"abc": "r"} and list(stale) == ["old"]
    # An entry of a room the run did not generate is not reported by it.
    assert cpp.checked_equivalents({"old": dict(text, id="old", reason="s")}, [], ["node"])[1] == {}


def test_the_fields_are_written_after_the_name_and_the_rest_is_kept():
    text = ('# head\n\n[[python]]\nname = "clutchctl.m.x_f__mutmut_1"\nreason = "r \\"q\\""\n\n'
            '[[cpp]]\nid = "abc"\nfile = "old"\nreason = "s"\n')
    out = eq.rewrite(text, {"clutchctl.m.x_f__mutmut_1": {"change": ["- a", '+ "b"'], "function_hash": "h"},
                            "abc": {"file": "cpp/x.cpp", "line": 3, "original": "a;", "mutant": "b;"}})
    try:
        import tomllib
    except ModuleNotFoundError:  # Python < 3.11
        import tomli as tomllib
    data = tomllib.loads(out)
    assert out.startswith("# head\n") and data["python"][0] == {
        "name": "clutchctl.m.x_f__mutmut_1", "change": ["- a", '+ "b"'], "function_hash": "h", "reason": 'r "q"'}
    assert data["cpp"][0] == {"id": "abc", "file": "cpp/x.cpp", "line": 3, "original": "a;", "mutant": "b;", "reason": "s"}
    again = eq.rewrite(out, {"clutchctl.m.x_f__mutmut_1": {"function_hash": "h2"}})
    assert tomllib.loads(again)["python"][0]["change"] == ["- a", '+ "b"']
    assert tomllib.loads(again)["python"][0]["function_hash"] == "h2"


def test_ctest_failures_are_named_also_an_abort(monkeypatch, capsys):
    """cpp_mutants.judge names each failing program from ctest's lines, an aborted one included
    ("Subprocess aborted***Exception"), and calls a run of timeouts only a timeout."""
    out = ("1/3 Test #5: test_config ......................Subprocess aborted***Exception: SegFault  0.1 sec\n"
           "2/3 Test #6: test_xcp .........................***Failed    0.2 sec\n"
           "3/3 Test #7: test_e2e .........................   Passed    0.2 sec\n")

    class R:
        returncode, stdout = 8, out
    monkeypatch.setattr(cpp.subprocess, "run", lambda *a, **k: R())
    assert cpp.judge(pathlib.Path("b"), ["test_config", "test_xcp", "test_e2e"], 10) == (
        "killed", ["test_config", "test_xcp"])
    assert "test_config (Exception), test_xcp (Failed)" in capsys.readouterr().out
    R.stdout = "1/1 Test #2: test_plant .......................***Timeout  60.0 sec\n"
    assert cpp.judge(pathlib.Path("b"), ["test_plant"], 10) == ("timeout", ["test_plant"])
    R.returncode = 0
    assert cpp.judge(pathlib.Path("b"), ["test_plant"], 10) == ("survived", [])
