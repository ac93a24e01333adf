"""The layering of docs/ARCHITECTURE.md holds: every `#include "..."` of cpp/** stays within
its folder and the folders its row of the table "What may include what" names, OS and clock
headers stay in the OS layer, pybind11 in the bindings. The table is read from the document,
so the document and the check cannot drift apart."""
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
CPP = ROOT / "cpp"
DOC = ROOT / "docs" / "ARCHITECTURE.md"
SOURCES = ("*.hpp", "*.cpp", "*.h")

_INCLUDE = re.compile(r'^\s*#\s*include\s*([<"])([^>"]+)[>"]', re.M)
# Headers that reach the OS or a clock: allowed only where ALLOWED_OS says.
_OS_HEADER = re.compile(r"^(sys/|linux/|net/|netinet/|arpa/)|^(unistd|pthread|sched|fcntl|poll|signal|"
                        r"time|dlfcn|termios)\.h$|^(chrono|thread|mutex|condition_variable|future|"
                        r"ctime|csignal|shared_mutex|atomic)$")
ALLOWED_OS = ("cpp/runtime/", "cpp/can/socketcan.")


def allowed_includes(markdown):
    """{folder: set of folders it may include} from the table under "What may include what"."""
    section = markdown.split("## What may include what", 1)[1].split("\n## ", 1)[0]
    table = {}
    for line in section.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if not line.startswith("|") or not re.fullmatch(r"`cpp/\w+`", cells[0]):
            continue
        deps = re.findall(r"`(cpp/\w+)`", cells[1]) if len(cells) > 1 else []
        table[cells[0].strip("`")] = set(deps)
    return table


TABLE = allowed_includes(DOC.read_text(encoding="utf-8"))


def sources(root=CPP):
    return sorted(p for pattern in SOURCES for p in root.rglob(pattern))


def includes(path):
    """(kind, header) for every #include of a file: kind '"' or '<'."""
    return _INCLUDE.findall(path.read_text(encoding="utf-8"))


def folder_of(path, root=CPP):
    return "cpp/" + path.relative_to(root).parts[0]


def layer_violations(root=CPP):
    """One line per quoted include under ``root`` (a cpp/ tree) that the table forbids or that
    names no file: "x.hpp" without a folder is the including file's own folder."""
    bad = []
    for path in sources(root):
        own = folder_of(path, root)
        for kind, header in includes(path):
            if kind != '"':
                continue
            target = "cpp/" + header.split("/")[0] if "/" in header else own
            name = f"cpp/{path.relative_to(root)}"
            if target != own and target not in TABLE.get(own, set()):
                bad.append(f'{name}: #include "{header}" ({own} may not include {target})')
            elif not (root / header).is_file() and not (path.parent / header).is_file():
                bad.append(f'{name}: #include "{header}" names no file under cpp/')
    return bad


def test_the_table_is_read_from_the_document():
    assert {"cpp/model", "cpp/plant", "cpp/controller", "cpp/bindings"} <= set(TABLE)
    assert TABLE["cpp/model"] == set()
    assert "cpp/controller" not in TABLE["cpp/plant"]
    assert "cpp/runtime" not in TABLE["cpp/bindings"]


def test_every_folder_of_cpp_has_a_row():
    folders = {folder_of(p) for p in sources()}
    assert folders, "no C++ sources found"
    assert folders <= set(TABLE), f"folders without a row in docs/ARCHITECTURE.md: {sorted(folders - set(TABLE))}"
    assert all(deps <= set(TABLE) for deps in TABLE.values()), "the table names a folder it has no row for"


def test_no_folder_includes_a_folder_it_may_not():
    bad = layer_violations()
    assert not bad, "\n".join(bad)


def test_the_check_catches_a_plant_including_the_controller(tmp_path):
    for rel, text in {"model/m.hpp": "", "controller/c.hpp": '#include "model/m.hpp"\n',
                      "plant/p.hpp": '#include "model/m.hpp"\n#include "controller/c.hpp"\n'
                                     '#include "q.hpp"\n#include "plant/gone.hpp"\n',
                      "plant/q.hpp": ""}.items():
        (tmp_path / rel).parent.mkdir(exist_ok=True)
        (tmp_path / rel).write_text(text)
    assert layer_violations(tmp_path) == [
        'cpp/plant/p.hpp: #include "controller/c.hpp" (cpp/plant may not include cpp/controller)',
        'cpp/plant/p.hpp: #include "plant/gone.hpp" names no file under cpp/']


def test_os_and_clock_headers_only_in_the_os_layer():
    bad = [f"{p.relative_to(ROOT)}: <{h}>" for p in sources() for kind, h in includes(p)
           if kind == "<" and _OS_HEADER.search(h)
           and not str(p.relative_to(ROOT)).startswith(ALLOWED_OS)]
    assert not bad, "OS or clock headers outside cpp/runtime and cpp/can/socketcan.*:\n" + "\n".join(bad)


def test_pybind11_only_in_the_bindings():
    bad = [f"{p.relative_to(ROOT)}: <{h}>" for p in sources() for kind, h in includes(p)
           if h.startswith("pybind11/") and folder_of(p) != "cpp/bindings"]
    assert not bad, "\n".join(bad)


def test_the_parts_of_iv_include_only_the_model_and_each_other():
    """docs/ARCHITECTURE.md: cpp/controller/robust/ never includes the mode machine or the tick."""
    parts = CPP / "controller" / "robust"
    assert parts.is_dir()
    bad = [f"{p.relative_to(ROOT)}: {h}" for p in sources(parts) for kind, h in includes(p)
           if kind == '"' and not h.startswith(("model/", "controller/robust/"))]
    assert not bad, "\n".join(bad)


# --- Every source file is on the map -----------------------------------------------------------
# A file is on the map when a backticked name in the part of "## The map" that describes its
# folder matches it (`x.*`, `x.cpp`, `fmi2/*.h`): the row of its cpp/, tools/ or benchmarks/
# folder, the Python package's table, or that table's row of a subpackage (`calibration/`).
MAPPED = ("cpp", "python/harness/clutchctl", "tools", "benchmarks")
_SOURCE_SUFFIXES = {".cpp", ".hpp", ".h", ".py", ".pyi", ".sh"}
PACKAGE = "python/harness/clutchctl"


def _rows(text):
    """(first cell, whole row) of every markdown table row in text."""
    return [(line.strip().strip("|").split("|")[0].strip(), line)
            for line in text.splitlines() if line.startswith("|")]


def map_sections(markdown):
    """{folder prefix: text that must name its files}; the longest prefix wins."""
    section = markdown.split("## The map", 1)[1].split("\n## ", 1)[0]
    folders, package = section.split("The Python package", 1)
    out = {}
    for first, row in _rows(folders):
        for folder in re.findall(r"`([\w./-]+/)`", first):
            out[folder] = row
    out[PACKAGE + "/"] = package
    for first, row in _rows(package):
        if re.fullmatch(r"`\w+/`", first):
            out[PACKAGE + "/" + first.strip("`")] = row
    return out


def source_files(root=ROOT):
    """Source files under the mapped folders: by suffix, plus extensionless scripts in tools/."""
    found = []
    for top in MAPPED:
        for p in sorted((root / top).rglob("*")):
            if not p.is_file() or "__pycache__" in p.parts:
                continue
            rel = p.relative_to(root).as_posix()
            if p.suffix in _SOURCE_SUFFIXES or (rel.startswith("tools/") and not p.suffix
                                                 and p.read_bytes()[:2] == b"#!"):
                found.append(rel)
    return found


def unmapped(files, markdown):
    import fnmatch
    sections = map_sections(markdown)
    missing = []
    for rel in files:
        prefix = max((f for f in sections if rel.startswith(f)), key=len, default=None)
        if prefix is None:
            missing.append(f"{rel} (no row for its folder)")
            continue
        names = re.findall(r"`([^`\s]+)`", sections[prefix])
        inner, base = rel[len(prefix):], rel.rsplit("/", 1)[-1]
        if not any(fnmatch.fnmatchcase(inner, n) or fnmatch.fnmatchcase(base, n) for n in names):
            missing.append(rel)
    return missing


def test_every_source_file_is_on_the_map():
    files = source_files()
    assert len(files) > 100, "too few source files found: the walk is broken"
    missing = unmapped(files, DOC.read_text(encoding="utf-8"))
    assert not missing, "source files docs/ARCHITECTURE.md does not name:\n" + "\n".join(missing)


def test_the_map_check_catches_a_new_file():
    doc = DOC.read_text(encoding="utf-8")
    assert unmapped(["cpp/plant/plant.cpp", f"{PACKAGE}/calibration/fit.py"], doc) == []
    # A name on the map of another folder does not count: calibration/cli.py needs its own row.
    assert unmapped(["cpp/plant/brake.cpp", f"{PACKAGE}/calibration/sim.py",
                     "tools/new_tool.py"], doc) == [
        "cpp/plant/brake.cpp", f"{PACKAGE}/calibration/sim.py", "tools/new_tool.py"]


# --- No plugin imports the command line that loads it --------------------------------------------
def _plugin_modules():
    """cli.PLUGIN_MODULES, read from cli.py (no import: this file checks sources only)."""
    import ast
    tree = ast.parse((ROOT / PACKAGE / "cli.py").read_text(encoding="utf-8"))
    for node in tree.body:
        if isinstance(node, ast.Assign) and any(getattr(t, "id", "") == "PLUGIN_MODULES" for t in node.targets):
            return ast.literal_eval(node.value)
    raise AssertionError("cli.py has no PLUGIN_MODULES")


def _module_files(dotted):
    path = ROOT / PACKAGE / dotted.replace(".", "/")
    return sorted(path.rglob("*.py")) if path.is_dir() else [path.with_suffix(".py")]


def imports_of(path):
    """The absolute module names a file imports, outside an `if __name__ == "__main__":` block
    (a module run as a program may call the command line; importing it does not)."""
    import ast
    rel = path.relative_to(ROOT / "python" / "harness").with_suffix("")
    package = list(rel.parts[:-1])  # the package a relative import starts from
    found = set()

    def visit(node):
        if (isinstance(node, ast.If) and isinstance(node.test, ast.Compare)
                and getattr(node.test.left, "id", "") == "__name__"):
            return
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = package[:len(package) - node.level + 1] if node.level else []
            mod = ".".join(base + ([node.module] if node.module else []))
            found.add(mod)
            found.update(f"{mod}.{a.name}" for a in node.names)
        for child in ast.iter_child_nodes(node):
            visit(child)

    visit(ast.parse(path.read_text(encoding="utf-8")))
    return found


def test_no_plugin_imports_cli():
    """cli.py loads the plugins by name (import_module): a plugin importing cli back would be a
    loop the import graph does not show. Their shared helpers are in cli_common."""
    plugins = _plugin_modules()
    assert "evaluate" in plugins and "calibration.cli" in plugins
    bad = [f"{p.relative_to(ROOT)}" for name in plugins for p in _module_files(name)
           if "clutchctl.cli" in imports_of(p)]
    assert not bad, "plugins that import clutchctl.cli (use clutchctl.cli_common):\n" + "\n".join(bad)
    common = imports_of(ROOT / PACKAGE / "cli_common.py")
    # Only the figures, imported when asked for: nothing of the package above cli_common.
    assert {m for m in common if m.startswith("clutchctl")} <= {"clutchctl", "clutchctl.plots"}, common


def test_the_import_check_sees_a_relative_import_of_cli(tmp_path):
    sub = ROOT / PACKAGE / "calibration" / "cli.py"
    assert "clutchctl.cli_common" in imports_of(sub) and "clutchctl.cli" not in imports_of(sub)
    assert "clutchctl.cli" in imports_of(ROOT / PACKAGE / "__main__.py")


# --- Private names stay private ----------------------------------------------------------------
# What another module of the package imports is that module's interface and has a public name.
# Left, named here so that the list can only shrink: params' validation helpers (sim, api,
# model, fmu, calibration), calibration's own, and the evaluate package's test hook _no_worse.
KNOWN_PRIVATE_IMPORTS = {
    ("api.py", "params", "_validated"), ("model.py", "params", "_validated"), ("sim.py", "params", "_validated"),
    ("fmu.py", "params", "_flat_fields"), ("fmu.py", "params", "_is_clutch_file"),
    ("calibration/result.py", "params", "_apply"), ("calibration/result.py", "params", "_validated"),
    ("calibration/result.py", "sequences", "_toml_module"), ("calibration/report.py", "result", "_display"),
    ("evaluate/__init__.py", "targets", "_no_worse"),
}


def private_imports(root=ROOT / PACKAGE):
    import ast
    found = set()
    for p in sorted(root.rglob("*.py")):
        for n in ast.walk(ast.parse(p.read_text(encoding="utf-8"))):
            if isinstance(n, ast.ImportFrom) and n.level and n.module:
                found.update((p.relative_to(root).as_posix(), n.module, a.name) for a in n.names
                             if a.name.startswith("_") and not a.name.startswith("__"))
    return found


def test_no_module_imports_another_modules_private_names():
    found = private_imports()
    assert not any(f == "batch.py" for f, _, _ in found), "batch.py imports private names"
    new = found - KNOWN_PRIVATE_IMPORTS
    assert not new, "private names imported from another module (give them a public name):\n" + \
        "\n".join(f"{f}: from .{m} import {n}" for f, m, n in sorted(new))


def test_node_and_runtime_each_have_their_own_namespace():
    """cpp/node is clutchctl::node, cpp/runtime clutchctl::runtime: no room opens the other's."""
    opened = re.compile(r"^namespace clutchctl::(node|runtime)\b", re.M)
    bad = [f"{p.relative_to(ROOT)}: clutchctl::{ns}" for p in sources() for ns in opened.findall(p.read_text())
           if folder_of(p) != f"cpp/{ns}"]
    assert not bad, "\n".join(bad)
    assert any(opened.search(p.read_text()) for p in sources(CPP / "node"))
