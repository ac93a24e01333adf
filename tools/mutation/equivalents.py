#!/usr/bin/env python3
"""Checks that tools/mutation/equivalent.toml (and ci_sample.toml's Python names) still name what
they argue: docs/TESTING.md, "Mutation testing", "Equivalent entries and their check".

mutmut numbers a function's mutants in the order it finds them, so an edited function renumbers
its mutants: a ``[[python]]`` entry such as ``clutchctl.sequences.x_from_points__mutmut_60`` can
silently come to name another, real mutant, which the campaign would then count as equivalent
without running the argument. So each ``[[python]]`` entry stores what its mutant changed when
the entry was checked:

  change         the changed lines of mutmut's diff of the function ("- " the original line,
                 "+ " the mutant's, each stripped), as ``mutmut show`` prints them
  function_hash  a hash of the function's source then (its lines stripped, blank ones dropped)

A C++ id is already a hash of the file, the line number and the mutated line (cpp_mutants.py):
it cannot come to name another mutant, but an edit above the line moves it and the id then names
no mutant at all, and the entry silently stops applying. Each ``[[cpp]]`` entry stores the file,
line, original and mutant text of its id, to show what it argues and to find the mutant again.

An entry counts as equivalent in a campaign (py_mutants.py, cpp_mutants.py) only when:

  python  the mutant of that name still makes the stored change, and either the function is
          unchanged (the same hash: mutmut gives it the same numbering) or no other mutant of
          the function makes the same change (after an edit, the same change made twice could
          be the other occurrence);
  cpp     its id is a mutant of the current source (and the stored text, if any, is its text).

Anything else is *stale*: the campaigns report it loudly and count the mutant as survived.
ci_sample.toml's ``[[python]]`` entries (the reviewed names CI must detect) store the same two
fields, and ``py_mutants.py --fixed`` refuses a run whose fixed name no longer makes its change.

  equivalents.py              check every entry: exit 1 if one is stale, unchecked (no stored
                              change) or its function edited since
  equivalents.py --write      also fill the stored change of unchecked entries (new ones: write
                              the name and the reason, then this), and the hash of an entry whose
                              function was edited but whose mutant still makes its change (then
                              reread its reason); it never rewrites a stale entry's change: it
                              prints where that change went (the names that make it now)

The check of the hash alone needs no mutmut (tests/python/test_mutation_tools.py runs it on every
``make test``); whatever it cannot settle (a missing change, an edited function; ``--all``: every
entry) is settled by generating the mutants of those files with mutmut in a staged tree
(``--stage``, as py_mutants.py does; about a minute for calibration/fit.py on the shared machine).
"""
from __future__ import annotations

import argparse
import ast
import hashlib
import json
import re
import subprocess
import sys
from pathlib import Path

try:
    import tomllib
except ModuleNotFoundError:  # Python < 3.11
    import tomli as tomllib  # type: ignore

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
EQUIVALENT = HERE / "equivalent.toml"
CI_SAMPLE = HERE / "ci_sample.toml"   # its [[python]] entries are checked alike
PACKAGE = ROOT / "python" / "harness"
COUNTED = ("ok", "edited")   # the python statuses an entry counts as equivalent with

# --- Python: what a mutant of mutmut's name changes ------------------------------------------

_NAME = re.compile(r"^(?P<module>[\w.]+)\.(?P<key>x(?:_\w+|ǁ\w+ǁ\w+))__mutmut_(?P<n>\d+)$")


def split_name(name: str) -> tuple:
    """mutmut's mutant name -> (module, function key, number): ``clutchctl.metrics``,
    ``x_step_metrics`` (a function) or ``xǁCalibrationǁtext`` (a method), 3."""
    m = _NAME.match(name)
    if not m:
        raise ValueError(f"not a mutmut mutant name: {name}")
    return m["module"], m["key"], int(m["n"])


def source_path(module: str, root: Path = PACKAGE) -> Path:
    return root / (module.replace(".", "/") + ".py")


def function_source(path: Path, key: str) -> str | None:
    """The source lines (decorators included) of the function or method of mutmut's key in the
    file, or None if there is none."""
    text = path.read_text(encoding="utf-8")
    lines = text.splitlines()
    for node in ast.parse(text).body:
        found = []
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            found = [(f"x_{node.name}", node)]
        elif isinstance(node, ast.ClassDef):
            found = [(f"xǁ{node.name}ǁ{f.name}", f) for f in node.body
                     if isinstance(f, (ast.FunctionDef, ast.AsyncFunctionDef))]
        for k, f in found:
            if k == key:
                first = min([f.lineno] + [d.lineno for d in f.decorator_list])
                return "\n".join(lines[first - 1:f.end_lineno])
    return None


def function_hash(source: str | None) -> str | None:
    """A hash of a function's source: its lines stripped, blank lines dropped (indentation and
    blank lines do not change mutmut's mutants; anything else might)."""
    if source is None:
        return None
    body = "\n".join(line.strip() for line in source.splitlines() if line.strip())
    return hashlib.sha256(body.encode()).hexdigest()[:12]


def current_hash(name: str, root: Path = PACKAGE) -> str | None:
    module, key, _ = split_name(name)
    path = source_path(module, root)
    return function_hash(function_source(path, key)) if path.is_file() else None


def change_of(diff: str | None) -> list | None:
    """The changed lines of a unified diff, "- " / "+ " and the line stripped; None for none."""
    if diff is None:
        return None
    out = []
    for line in diff.splitlines():
        if line.startswith(("---", "+++", "@@")) or not line or line[0] not in "-+":
            continue
        out.append(f"{line[0]} {line[1:].strip()}")
    return out


def judge_python(entry: dict, now_change: list | None, now_hash: str | None, makers=None) -> tuple:
    """(status, message) of one ``[[python]]`` entry: ``now_change`` is what the mutant of its
    name changes now (None: no such mutant), ``now_hash`` its function's hash now (None: no such
    function), ``makers`` the names of that function's mutants whose change is the stored one
    (needed only after an edit; None: not known).

      ok         the stored change, the function unedited: counted as equivalent
      edited     the stored change, made by no other mutant of the edited function: counted
                 (reread the reason: its argument may rest on the lines that changed)
      ambiguous  the function edited and its stored change made by several mutants: which one
                 the reason argues cannot be told; not counted
      stale      another change, or no mutant of that name: not counted
      unchecked  no stored change: not counted (fill it: equivalents.py --write)
    """
    stored = entry.get("change")
    if not stored:
        return "unchecked", "no stored change (new entry? run tools/mutation/equivalents.py --write)"
    if now_change is None:
        return "stale", "mutmut makes no mutant of that name any more"
    if list(now_change) != list(stored):
        return "stale", "its mutant now changes " + " / ".join(now_change)
    if now_hash is not None and entry.get("function_hash") == now_hash:
        return "ok", ""
    if makers is not None and len(makers) > 1:
        return "ambiguous", ("the function was edited and " + ", ".join(sorted(makers, key=_number))
                             + " all make the stored change")
    if makers is None:
        return "ambiguous", "the function was edited; whether another mutant makes the same change is not known"
    return "edited", "the function was edited since the entry was checked; the mutant still makes the stored change"


def _number(name: str) -> int:
    return split_name(name)[2]


_DIFFS = r"""
import json, sys
from mutmut.mutation.diff_apply import get_diff_for_mutant
out = {}
for name, path in json.load(sys.stdin):
    try:
        out[name] = get_diff_for_mutant(name, path=path)
    except (FileNotFoundError, KeyError, ValueError):
        out[name] = None
print(json.dumps(out))
"""


def mutant_diffs(stage: Path, names: list) -> dict:
    """name -> mutmut's diff of that mutant in a staged tree whose mutants are generated
    (py_mutants.py's stage), None where there is no such mutant."""
    if not names:
        return {}
    pairs = [[n, f"src/{split_name(n)[0].replace('.', '/')}.py"] for n in names]
    r = subprocess.run([sys.executable, "-c", _DIFFS], cwd=stage, input=json.dumps(pairs),
                       capture_output=True, text=True, check=True)
    return json.loads(r.stdout)


def check_python(entries: list, stage: Path, generated: list, root: Path = PACKAGE) -> list:
    """(entry, status, message, change now) for each entry, against the mutants generated in
    ``stage`` (``generated``: their names) and the sources under ``root``."""
    generated_set = set(generated)
    diffs = mutant_diffs(stage, [e["name"] for e in entries if e["name"] in generated_set])
    out = []
    for e in entries:
        now = change_of(diffs.get(e["name"]))
        h = current_hash(e["name"], root)
        makers = None
        if now is not None and e.get("change") and list(now) == list(e["change"]) and e.get("function_hash") != h:
            module, key, _ = split_name(e["name"])
            siblings = [n for n in generated if n.startswith(f"{module}.{key}__mutmut_")]
            makers = [n for n, d in mutant_diffs(stage, siblings).items() if change_of(d) == list(e["change"])]
        status, message = judge_python(e, now, h, makers)
        out.append((e, status, message, now))
    return out


def where_it_went(entry: dict, stage: Path, generated: list) -> list:
    """The names of the entry's function that make its stored change now."""
    module, key, _ = split_name(entry["name"])
    siblings = [n for n in generated if n.startswith(f"{module}.{key}__mutmut_")]
    return sorted((n for n, d in mutant_diffs(stage, siblings).items() if change_of(d) == list(entry.get("change") or [])),
                  key=_number)


# --- C++: an id of cpp_mutants.py -------------------------------------------------------------

def judge_cpp(entry: dict, by_id: dict) -> tuple:
    """(status, message): ok when the id is a mutant of the current source whose text is the
    stored one (unchecked: no stored text yet, but the id is a mutant), stale otherwise."""
    m = by_id.get(entry["id"])
    if m is None:
        return "stale", "no mutant of the current source has this id (its line moved or changed)"
    stored = {k: entry[k] for k in ("file", "line", "original", "mutant") if k in entry}
    if not stored:
        return "unchecked", "no stored text (run tools/mutation/equivalents.py --write)"
    now = {k: m[k] for k in stored}
    if now != stored:
        return "stale", f"the id's mutant is {m['file']}:{m['line']}: {m['mutant']}"
    return "ok", ""


def cpp_mutants_by_id(src: Path = ROOT) -> dict:
    if str(HERE) not in sys.path:
        sys.path.insert(0, str(HERE))
    import cpp_mutants
    return {m["id"]: m for room in cpp_mutants.ROOMS for rel in cpp_mutants.room_files(src, room)
            for m in cpp_mutants.generate(src, rel)}


def cpp_candidates(entry: dict, by_id: dict) -> list:
    """The current mutants with the entry's stored file, original and mutant text."""
    if "mutant" not in entry:
        return []
    return [m for m in by_id.values() if m["file"] == entry.get("file") and m["original"] == entry.get("original")
            and m["mutant"] == entry["mutant"]]


# --- The file ---------------------------------------------------------------------------------

def load(path: Path = EQUIVALENT) -> dict:
    data = tomllib.loads(path.read_text(encoding="utf-8")) if path.exists() else {}
    return {"python": data.get("python", []), "cpp": data.get("cpp", [])}


def _toml_str(s) -> str:
    return json.dumps(s, ensure_ascii=False) if isinstance(s, str) else str(s)


def rewrite(text: str, updates: dict) -> str:
    """``text`` (equivalent.toml) with the stored fields of some entries replaced: ``updates``
    maps a python name or a cpp id to {field: value}. The other lines (reasons, comments) are
    kept as they are; the fields go right after the name or id line."""
    lines = text.splitlines(keepends=True)
    out, i = [], 0
    fields = ("change", "function_hash", "file", "line", "original", "mutant")
    while i < len(lines):
        line = lines[i]
        m = re.match(r'^(name|id)\s*=\s*"(.*)"\s*$', line)
        key = json.loads(f'"{m[2]}"') if m else None
        if key is None or key not in updates:
            out.append(line)
            i += 1
            continue
        out.append(line)
        i += 1
        # The stored fields this entry has (right after its name or id), as written.
        kept = {}
        while i < len(lines) and not lines[i].startswith("[[") and lines[i].strip():
            f = re.match(r"^(\w+)\s*=", lines[i])
            if not (f and f[1] in fields):
                break
            start = i
            if lines[i].rstrip().endswith("["):
                while not lines[i].strip().startswith("]"):
                    i += 1
            i += 1
            kept[f[1]] = "".join(lines[start:i])
        for f in fields:
            if f not in updates[key]:
                out.append(kept.get(f, ""))
                continue
            v = updates[key][f]
            if isinstance(v, list):
                out.append(f"{f} = [\n" + "".join(f"  {_toml_str(x)},\n" for x in v) + "]\n")
            else:
                out.append(f"{f} = {_toml_str(v)}\n")
    return "".join(out)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--write", action="store_true",
                    help="fill unchecked entries' stored change and the hash of edited ones")
    ap.add_argument("--all", action="store_true", help="regenerate and compare every python entry, not only the doubtful")
    ap.add_argument("--stage", type=Path, default=ROOT / "build/mutation/py-equivalent")
    ap.add_argument("--file", type=Path, nargs="+", default=[EQUIVALENT, CI_SAMPLE],
                    help="the files whose entries are checked (default: equivalent.toml and ci_sample.toml)")
    args = ap.parse_args(argv)
    data = {f: load(f) for f in args.file}
    updates: dict = {f: {} for f in args.file}
    bad = 0

    # Python: the entries the hash alone cannot settle, checked against mutmut's mutants.
    entries = [(f, e) for f in args.file for e in data[f]["python"]]
    doubtful = [(f, e) for f, e in entries if args.all or not e.get("change")
                or e.get("function_hash") != current_hash(e["name"])]
    print(f"equivalents: {len(entries)} python entries, {len(entries) - len(doubtful)} "
          f"with their function unedited; {len(doubtful)} to check with mutmut", flush=True)
    if doubtful:
        if str(HERE) not in sys.path:
            sys.path.insert(0, str(HERE))
        import py_mutants
        files = sorted({f"src/{split_name(e['name'])[0].replace('.', '/')}.py" for _, e in doubtful})
        rooms = sorted({py_mutants.module_of(e["name"]) for _, e in doubtful})
        py_mutants.stage(args.stage, rooms, only=files)
        generated = py_mutants.generate(args.stage)
        checked = check_python([e for _, e in doubtful], args.stage, generated)
        for (f, _), (e, status, message, now) in zip(doubtful, checked):
            print(f"  {status:9s} {e['name']} ({f.name})" + (f": {message}" if message else ""))
            if status == "unchecked" and now is not None:
                print("            " + "\n            ".join(now))
                if args.write:
                    updates[f][e["name"]] = {"change": now, "function_hash": current_hash(e["name"])}
                    continue
            elif status == "edited" and args.write:
                updates[f][e["name"]] = {"function_hash": current_hash(e["name"])}
                print("            hash updated: reread its reason")
                continue
            elif status == "stale" and e.get("change"):
                went = where_it_went(e, args.stage, generated)
                print("            stored: " + " / ".join(e["change"]))
                print("            made now by: " + (", ".join(went) if went else "no mutant of the function"))
            if status != "ok":
                bad += 1

    # C++: each id against the mutants of the current source (ci_sample.toml's entries have no
    # id: cpp_mutants.py finds them by their text, and names a stale one itself).
    cpp_entries = [(f, e) for f in args.file for e in data[f]["cpp"] if "id" in e]
    if cpp_entries:
        by_id = cpp_mutants_by_id()
        print(f"equivalents: {len(cpp_entries)} cpp entries, against {len(by_id)} mutants of the current source")
        for f, e in cpp_entries:
            status, message = judge_cpp(e, by_id)
            if status == "ok":
                continue
            print(f"  {status:9s} {e['id']} ({f.name}): {message}")
            if status == "unchecked" and args.write:
                m = by_id[e["id"]]
                updates[f][e["id"]] = {k: m[k] for k in ("file", "line", "original", "mutant")}
                print(f"            {m['file']}:{m['line']}: {m['original']}  ->  {m['mutant']}")
                continue
            for m in cpp_candidates(e, by_id):
                print(f"            the same text is now {m['id']} ({m['file']}:{m['line']})")
            bad += 1

    for f, ups in updates.items():
        if not ups:
            continue
        f.write_text(rewrite(f.read_text(encoding="utf-8"), ups), encoding="utf-8")
        again = load(f)  # what was written reads back as given
        got = {e.get("name", e.get("id")): e for e in again["python"] + again["cpp"]}
        for k, fields in ups.items():
            assert all(got[k].get(fld) == v for fld, v in fields.items()), k
        print(f"equivalents: {len(ups)} entries written to {f}")
    print("equivalents: " + ("every entry names the change it argues" if not bad else f"{bad} entries to review"))
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
