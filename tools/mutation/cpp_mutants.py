#!/usr/bin/env python3
"""Mutation testing of the C++ rooms (cpp/controller, cpp/plant, cpp/node, cpp/can) against
the ctest suite: docs/TESTING.md, "Mutation testing".

The mutants are universalmutator's (its regular-expression engine, `mutator.mutants_regexp`,
over the project's rules in tools/mutation/cpp.rules: one changed line each); mutants that
change only a comment are dropped. Each mutant is written
over its source file in SRC, the ctest programs are rebuilt incrementally in BUILD (a
CMake tree configured on SRC), and the programs whose binary changed are run:

  killed      a rebuilt test failed
  timeout     a rebuilt test ran past --timeout (counted as detected)
  survived    every rebuilt test passed
  equivalent  the mutant compiled to the same test binaries (trivial compiler equivalence)
              or is listed in tools/mutation/equivalent.toml with its reason
  invalid     it does not compile (not a mutant of the program)
  untested    it compiles but no ctest program contains it (e.g. OS code the VM tests cover)

The source file is restored after its mutants (also on an error or Ctrl-C), then the tree is
rebuilt once more. A sample is deterministic: each mutant's key is a hash of its file, line
number and mutated line, and --per-room N takes the N smallest keys of each room, --every K
the keys divisible by K (about 1 in K, stable when other lines change). With --seed the key
is a hash of the seed and the mutant (`make mutation-ci` seeds with the commit: the same
mutants for the same commit, other ones for the next). --files limits the mutants to some
files; --fixed FILE adds a reviewed list of mutants (``[[cpp]]`` file, original, mutant: the
line's text, not its number, so edits elsewhere leave it valid) that must all be detected.
--baseline after checks the unmutated tree only on the programs that detected a mutant (after
the run; valid, since only a detection needs the unmutated program to pass), instead of the
whole suite first. An entry of equivalent.toml whose id names no mutant of the current source
(its line moved) is reported as stale and counts for nothing (tools/mutation/equivalents.py).
"""
from __future__ import annotations

import argparse
import hashlib
import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

try:
    import tomllib
except ModuleNotFoundError:  # Python < 3.11
    import tomli as tomllib  # type: ignore

ROOMS = ("controller", "plant", "node", "can")
HERE = Path(__file__).resolve().parent
# ctest programs that assert tick counts on the real clock: a loaded machine fails them
# without any mutant (Makefile REAL_CLOCK_TESTS); they test cpp/runtime, not the rooms.
REAL_CLOCK = {"test_loop", "test_sim_port"}


def strip_comments(text: str, strings: bool = False) -> str:
    """``text`` with every C++ comment blanked (newlines kept); with ``strings``, the contents
    of string and character literals too."""
    out, i, n = [], 0, len(text)
    while i < n:
        c = text[i]
        if c == "/" and text.startswith("//", i):
            j = text.find("\n", i)
            j = n if j < 0 else j
            out.append(" " * (j - i))
            i = j
        elif c == "/" and text.startswith("/*", i):
            j = text.find("*/", i + 2)
            j = n if j < 0 else j + 2
            out.append(re.sub(r"[^\n]", " ", text[i:j]))
            i = j
        elif c in "\"'":
            j = i + 1
            while j < n and text[j] != c:
                j += 2 if text[j] == "\\" else 1
            out.append(c + c if strings else text[i:j + 1])
            i = j + 1
        else:
            out.append(c)
            i += 1
    return "".join(out)


def room_files(src: Path, room: str) -> list[Path]:
    files = sorted(p for p in (src / "cpp" / room).rglob("*") if p.suffix in (".cpp", ".hpp"))
    return [p.relative_to(src) for p in files]


def generate(src: Path, rel: Path) -> list:
    """Every mutant of one file that changes code (not only a comment), with its key."""
    import contextlib
    import io

    from universalmutator import mutator

    original = (src / rel).read_text()
    code = strip_comments(original).splitlines()
    lines = original.splitlines(keepends=True)
    with contextlib.redirect_stdout(io.StringIO()):  # it prints the rules it reads
        found = mutator.mutants_regexp(lines, ruleFiles=[str(HERE / "cpp.rules")], ignorePatterns=[])
    mutants, seen = [], set()
    for lineno, new, _rule, _ in found:
        i = lineno - 1
        mutated = new.rstrip("\n")
        if not code[i].strip() or code[i].lstrip().startswith("#"):
            continue  # comments and preprocessor lines
        if strip_comments(mutated, True) == strip_comments(lines[i].rstrip("\n"), True):
            continue  # only a comment or a string changed
        key_text = f"{rel}:{lineno}:{mutated.strip()}"
        if key_text in seen:
            continue
        seen.add(key_text)
        key = hashlib.sha1(key_text.encode()).hexdigest()
        mutants.append({"file": str(rel), "line": lineno, "original": lines[i].strip(),
                        "mutant": mutated.strip(), "id": key[:12], "key": int(key[:15], 16),
                        "text": "".join(lines[:i]) + new + "".join(lines[i + 1:])})
    return mutants


def ctest_programs(build: Path) -> dict:
    """ctest name -> executable path of every test that runs a program of BUILD."""
    out = subprocess.run(["ctest", "--test-dir", str(build), "--show-only=json-v1"],
                         check=True, capture_output=True, text=True).stdout
    progs = {}
    for t in json.loads(out)["tests"]:
        cmd = t.get("command") or []
        if cmd and Path(cmd[0]).is_file() and str(Path(cmd[0]).resolve()).startswith(str(build.resolve())):
            progs[t["name"]] = Path(cmd[0])
    return {k: v for k, v in progs.items() if k not in REAL_CLOCK}


def digest(path: Path) -> str:
    return hashlib.sha1(path.read_bytes()).hexdigest() if path.exists() else ""


def build_tests(build: Path, programs: dict, timeout: float) -> bool:
    targets = sorted({p.name for p in programs.values()})
    try:
        r = subprocess.run(["cmake", "--build", str(build), "-j", "2", "--target", *targets],
                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, timeout=timeout)
    except subprocess.TimeoutExpired:
        return False
    return r.returncode == 0


def run_tests(build: Path, names: list, timeout: float) -> str:
    return judge(build, names, timeout)[0]


def judge(build: Path, names: list, timeout: float) -> tuple:
    """The status of one run of the named programs, and the programs that failed."""
    regex = "^(" + "|".join(re.escape(n) for n in sorted(names)) + ")$"
    r = subprocess.run(["ctest", "--test-dir", str(build), "-R", regex, "--timeout", str(timeout),
                        "--stop-on-failure", "-j", "2"], capture_output=True, text=True)
    if r.returncode == 0:
        return "survived", []
    # "name .....***Failed", "name .....***Timeout", and an abort's "name ...Subprocess aborted***Exception"
    failed = re.findall(r"Test\s+#\d+: (\S+) \.+[^*\n]*\*+(Failed|Exception|Timeout)", r.stdout)
    print("    failed: " + ", ".join(f"{n} ({why})" for n, why in failed), flush=True)
    status = "timeout" if failed and all(why == "Timeout" for _, why in failed) else "killed"
    return status, [n for n, _ in failed] or list(names)


def load_equivalent() -> dict:
    path = HERE / "equivalent.toml"
    if not path.exists():
        return {}
    return {e["id"]: e for e in tomllib.loads(path.read_text()).get("cpp", [])}


def checked_equivalents(entries: dict, mutants: list, rooms) -> tuple:
    """Of the equivalent.toml entries (id -> entry), the reasons of those that name a mutant of
    the current source with their stored text (equivalents.py), and the entries of the rooms
    generated (``mutants``: every mutant of ``rooms``) that name none: stale, never counted."""
    if str(HERE) not in sys.path:
        sys.path.insert(0, str(HERE))
    import equivalents
    by_id = {m["id"]: m for m in mutants}
    good, stale = {}, {}
    for i, e in entries.items():
        status, message = equivalents.judge_cpp(e, by_id)
        if status != "stale":
            good[i] = e["reason"]
        elif e["file"].split("/")[1] in rooms if "file" in e else set(rooms) == set(ROOMS):
            stale[i] = message  # an entry without its file only by a run of every room
    return good, stale


def reseed(mutants: list, seed: str) -> None:
    for m in mutants:
        m["key"] = int(hashlib.sha1(f"{seed}:{m['id']}".encode()).hexdigest()[:15], 16)


def commit_seed(src: Path) -> str:
    r = subprocess.run(["git", "rev-parse", "HEAD"], cwd=src, capture_output=True, text=True)
    return r.stdout.strip() if r.returncode == 0 and r.stdout.strip() else "no-commit"


def load_fixed(path: Path) -> list:
    return tomllib.loads(path.read_text()).get("cpp", [])


def match_fixed(mutants: list, fixed: list) -> tuple:
    """The mutants the fixed entries name (by file and line text), and the entries naming none."""
    chosen, stale = [], []
    for e in fixed:
        hit = [m for m in mutants if m["file"] == e["file"] and m["original"] == e["original"].strip()
               and m["mutant"] == e["mutant"].strip()]
        chosen += hit
        if not hit:
            stale.append(e)
    return chosen, stale


def select(mutants: list, per_room: int | None, every: int | None) -> list:
    if every:
        mutants = [m for m in mutants if m["key"] % every == 0]
    if per_room is not None:
        by_room: dict = {}
        for m in mutants:
            by_room.setdefault(m["room"], []).append(m)
        mutants = [m for ms in by_room.values() for m in sorted(ms, key=lambda m: m["key"])[:per_room]]
    return sorted(mutants, key=lambda m: (m["file"], m["line"], m["id"]))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--src", type=Path, default=Path("."), help="the source tree whose files are mutated")
    ap.add_argument("--build", type=Path, default=Path("build/cpp"), help="a CMake tree configured on --src")
    ap.add_argument("--rooms", nargs="+", default=list(ROOMS), choices=ROOMS)
    ap.add_argument("--per-room", type=int, help="at most N mutants per room (the N smallest keys)")
    ap.add_argument("--every", type=int, help="only the mutants whose key is divisible by K")
    ap.add_argument("--files", nargs="+", help="only mutants of these files (paths in the tree)")
    ap.add_argument("--seed", help="the sample's key is a hash of this and the mutant ('commit': git rev-parse HEAD; default: no seed)")
    ap.add_argument("--fixed", type=Path, help="reviewed mutants ([[cpp]] file, original, mutant) that must all be detected")
    ap.add_argument("--baseline", choices=("all", "after"), default="all",
                    help="the unmutated suite first (all) or, after, only the programs that detected a mutant")
    ap.add_argument("--only-cpp", action="store_true",
                    help="only mutants of .cpp files (one object rebuilt each; a header rebuilds every includer)")
    ap.add_argument("--timeout", type=float, default=120.0, help="per test program [s]")
    ap.add_argument("--out", type=Path, default=Path("build/mutation/cpp.jsonl"),
                    help="one JSON line per mutant (appended; --resume skips the ids already there)")
    ap.add_argument("--resume", action="store_true")
    ap.add_argument("--list", action="store_true", help="count and list the selected mutants, run nothing")
    ap.add_argument("--min-score", type=float,
                    help="exit 1 unless detected/(detected+survived) >= this in every room (with --pooled: over all)")
    ap.add_argument("--pooled", action="store_true", help="--min-score over the rooms together (a small sample)")
    args = ap.parse_args(argv)
    src = args.src.resolve()

    t0 = time.time()
    mutants = []
    for room in args.rooms:
        for rel in room_files(src, room):
            for m in generate(src, rel):
                m["room"] = room
                mutants.append(m)
    total = len(mutants)
    equivalent, stale_equivalent = checked_equivalents(load_equivalent(), mutants, args.rooms)
    for i, why in sorted(stale_equivalent.items()):
        print(f"cpp mutation: STALE equivalent.toml entry {i}: {why}; it counts for nothing: review it "
              "(tools/mutation/equivalents.py)", file=sys.stderr)
    fixed, stale = match_fixed(mutants, load_fixed(args.fixed)) if args.fixed else ([], [])
    if stale:
        for e in stale:
            print(f"cpp mutation: the fixed sample's {e['file']}: {e['original']} -> {e['mutant']} "
                  "is no mutant any more (review it)", file=sys.stderr)
        return 2
    if args.files:
        mutants = [m for m in mutants if m["file"] in args.files]
    if args.only_cpp:
        mutants = [m for m in mutants if m["file"].endswith(".cpp")]
    if args.seed:
        reseed(mutants, commit_seed(src) if args.seed == "commit" else args.seed)
    if args.per_room is not None or args.every:
        mutants = select(mutants, args.per_room, args.every)
    else:
        mutants = select(mutants, None, None) if not fixed else []
    ids = {m["id"] for m in mutants}
    mutants = sorted(mutants + [m for m in fixed if m["id"] not in ids], key=lambda m: (m["file"], m["line"], m["id"]))
    fixed_ids = {m["id"] for m in fixed}
    print(f"cpp mutation: {total} mutants in {', '.join(args.rooms)}; {len(mutants)} selected "
          f"({time.time() - t0:.0f} s to generate)", flush=True)
    if args.list:
        for m in mutants:
            print(f"  {m['id']} {m['file']}:{m['line']}: {m['original']}  ->  {m['mutant']}")
        return 0

    args.out.parent.mkdir(parents=True, exist_ok=True)
    done = set()
    if args.resume and args.out.exists():
        done = {json.loads(line)["id"] for line in args.out.read_text().splitlines() if line.strip()}
    elif args.out.exists():
        args.out.unlink()
    programs = ctest_programs(args.build)
    if not build_tests(args.build, programs, 3600):
        sys.exit("cpp mutation: the unmutated tree does not build")
    base = {n: digest(p) for n, p in programs.items()}
    if args.baseline == "all":
        first = run_tests(args.build, list(programs), args.timeout)
        if first != "survived":
            sys.exit(f"cpp mutation: the unmutated ctest suite fails ({first}); fix that first")

    results = []
    current, original = None, None
    touched = {}  # each mutated source's (atime, mtime) [ns] before its first mutant
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))  # the finally below restores the file
    try:
        for k, m in enumerate(mutants):
            if m["id"] in done:
                continue
            path = src / m["file"]
            if current != path:
                if current is not None:
                    current.write_text(original)
                current, original = path, path.read_text()
                st = path.stat()
                touched.setdefault(path, (st.st_atime_ns, st.st_mtime_ns))
            t, judges = time.time(), []
            objs = _objects(args.build, m["file"])
            path.write_text(m["text"])
            if not build_tests(args.build, programs, 900):
                status, ran = "invalid", []
            else:
                now = {n: digest(p) for n, p in programs.items()}
                ran = [n for n in programs if now[n] != base[n]]
                if not ran:
                    # No test binary changed: the same code (trivial compiler equivalence), or no
                    # ctest program contains the file (its object was not rebuilt, or changed
                    # without any test binary changing).
                    after = _objects(args.build, m["file"])
                    same = all(after.get(o, (0, ""))[1] == d for o, (_, d) in objs.items())
                    rebuilt = any(after.get(o, (0, ""))[0] != mt for o, (mt, _) in objs.items())
                    status = "equivalent" if m["file"].endswith(".hpp") or (rebuilt and same) else "untested"
                else:
                    status, judges = judge(args.build, ran, args.timeout)
            if status == "survived" and m["id"] in equivalent:
                status = "equivalent"
            rec = {k2: m[k2] for k2 in ("room", "file", "line", "original", "mutant", "id")}
            rec.update(status=status, tests=sorted(ran), seconds=round(time.time() - t, 1))
            if judges:
                rec["judges"] = sorted(judges)
            if status == "equivalent" and m["id"] in equivalent:
                rec["reason"] = equivalent[m["id"]]
            elif status == "equivalent":
                rec["reason"] = "same test binaries (trivial compiler equivalence)"
            results.append(rec)
            with args.out.open("a") as f:
                f.write(json.dumps(rec) + "\n")
            print(f"[{k + 1}/{len(mutants)}] {status:10s} {rec['seconds']:6.1f} s  {m['file']}:{m['line']}: "
                  f"{m['mutant']}", flush=True)
            path.write_text(original)  # the next build sees the original unless it is mutated again
    finally:
        if current is not None:
            current.write_text(original)
        if build_tests(args.build, programs, 3600):
            # The tree is built from the restored sources again: give them back their times, so
            # that make does not take a file mutated and restored for an edit (after `make
            # mutation-ci`, the next make target rebuilt the wheel: minutes of CI). Only after
            # that build: an object still compiled from a mutant must stay older than its source.
            for p, (atime, mtime) in touched.items():
                os.utime(p, ns=(atime, mtime))
    if args.baseline == "after":
        judges = sorted({n for r in results if r["status"] in ("killed", "timeout") for n in r.get("judges", r["tests"])})
        if judges and run_tests(args.build, judges, args.timeout) != "survived":
            print("cpp mutation: a program that detected a mutant fails on the unmutated tree: "
                  "its detections count for nothing; fix that first", file=sys.stderr)
            return 2

    all_results = [json.loads(line) for line in args.out.read_text().splitlines() if line.strip()]
    print(summary(all_results))
    print(f"cpp mutation: {len(results)} mutants run in {time.time() - t0:.0f} s")
    missed = [r for r in results if r["id"] in fixed_ids and r["status"] not in ("killed", "timeout")]
    for r in missed:
        print(f"cpp mutation: {r['file']}:{r['line']} {r['mutant']} of the fixed sample is {r['status']}")
    if missed:
        return 1
    if args.min_score is not None:
        return check_score(all_results, args.min_score, args.pooled)
    return 0


def _objects(build: Path, rel: str) -> dict:
    """The objects BUILD compiles the source file REL into: path -> (mtime, digest)."""
    return {o: (o.stat().st_mtime_ns, digest(o)) for o in build.rglob(Path(rel).name + ".o")
            if str(Path(rel).parent) in str(o)}


def tally(results: list) -> dict:
    rooms: dict = {}
    for r in results:
        t = rooms.setdefault(r["room"], {s: 0 for s in
                                         ("killed", "timeout", "survived", "equivalent", "invalid", "untested")})
        t[r["status"]] += 1
    return rooms


def score(t: dict) -> float:
    detected = t["killed"] + t["timeout"]
    return detected / max(detected + t["survived"], 1)


def summary(results: list) -> str:
    lines = ["| room | mutants | killed | timeout | survived | equivalent | invalid | untested | score |",
             "|---|---|---|---|---|---|---|---|---|"]
    for room, t in sorted(tally(results).items(), key=lambda kv: ROOMS.index(kv[0])):
        lines.append(f"| cpp/{room} | {sum(t.values())} | {t['killed']} | {t['timeout']} | {t['survived']} | "
                     f"{t['equivalent']} | {t['invalid']} | {t['untested']} | {score(t):.1%} |")
    for r in results:
        if r["status"] == "survived":
            lines.append(f"survived: {r['id']} {r['file']}:{r['line']}: {r['original']}  ->  {r['mutant']}")
    return "\n".join(lines)


def check_score(results: list, minimum: float, pooled: bool = False) -> int:
    rooms = tally(results)
    if pooled:
        rooms = {"+".join(rooms): {k: sum(t[k] for t in rooms.values()) for k in next(iter(rooms.values()))}}
    bad = {room: score(t) for room, t in rooms.items() if score(t) < minimum}
    for room, s in bad.items():
        print(f"cpp mutation: cpp/{room} scores {s:.1%}, below {minimum:.0%}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
