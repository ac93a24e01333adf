"""docs/CONTROL.md holds the evaluation report (docs/figures/control/evaluation.md) as
tools/control_doc.py copies it (regenerate both: make control-doc)."""
import importlib.util
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
_spec = importlib.util.spec_from_file_location("control_doc", ROOT / "tools" / "control_doc.py")
control_doc = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(control_doc)
B, E = control_doc.BEGIN, control_doc.END


def test_control_md_holds_the_current_report():
    control = (ROOT / "docs" / "CONTROL.md").read_text(encoding="utf-8")
    report = (ROOT / "docs" / "figures" / "control" / "evaluation.md").read_text(encoding="utf-8")
    assert control_doc.splice(control, report) == control, "docs/CONTROL.md is stale: run make control-doc"


def test_splice_demotes_headings_rewrites_links_and_keeps_the_rest():
    doc = f"intro\n{B}\nold\n{E}\n## Notes\n"
    report = ("### Figures\n\n![heat](pass_rate_heatmap.png)\n![sub](runs/a.png) ![up](../b.png)\n"
              "![abs](https://x/y.png)\n```\n# a comment\n![code](c.png)\n```\n###### six\n")
    out = control_doc.splice(doc, report)
    assert out.startswith("intro\n" + B) and out.endswith(E + "\n## Notes\n")
    assert "#### Figures" in out and "old" not in out
    assert "![heat](figures/control/pass_rate_heatmap.png)" in out
    assert "![sub](figures/control/runs/a.png) ![up](figures/b.png)" in out
    assert "![abs](https://x/y.png)" in out
    assert "\n# a comment\n![code](c.png)\n" in out  # fenced code is copied as it is
    assert "\n###### six\n" in out  # no seventh level
    assert control_doc.splice(out, report) == out  # idempotent


@pytest.mark.parametrize("doc, report", [
    ("no markers here", "### x\n"),
    (f"{B}\n{B}\nx\n{E}\n", "### x\n"),
    (f"{E}\nx\n{B}\n", "### x\n"),
    (f"{B}\nx\n{E}\n", f"### x\n{E}\n"),
])
def test_splice_refuses_bad_markers(doc, report):
    with pytest.raises(SystemExit, match="marker"):
        control_doc.splice(doc, report)


def test_check_reports_a_stale_copy(tmp_path, capsys):
    control = tmp_path / "CONTROL.md"
    report = tmp_path / "figures" / "evaluation.md"
    report.parent.mkdir()
    control.write_text(f"a\n{B}\n\nold\n\n{E}\nb\n", encoding="utf-8")
    report.write_text("new ![p](p.png)\n", encoding="utf-8")
    assert control_doc.main(["--check", str(report), str(control)]) == 1
    assert "stale" in capsys.readouterr().err
    assert control_doc.main([str(report), str(control)]) == 0
    assert control_doc.main(["--check", str(report), str(control)]) == 0
    assert "new ![p](figures/p.png)" in control.read_text(encoding="utf-8")


def test_the_overview_quotes_only_numbers_of_the_current_report():
    """The hand-written "Where IV stands now" opens the page with the report's numbers: each one
    must stand in the generated section, so a new report that changes them fails here until the
    overview says what is true again."""
    import re

    control = (ROOT / "docs" / "CONTROL.md").read_text(encoding="utf-8")
    now = control.split("## Where IV stands now", 1)[1].split("\n## ", 1)[0]
    generated = control.split(B, 1)[1].split(E, 1)[0]
    numbers = re.findall(r"\d+(?:\.\d+)?(?= ?(?:%|mm|cells| of | openings))", now)
    assert len(numbers) >= 6, numbers
    missing = [n for n in numbers if n not in generated]
    assert not missing, f"CONTROL.md's overview quotes numbers the report does not have: {missing}"
