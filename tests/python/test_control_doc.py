"""docs/CONTROL.md holds the evaluation report (docs/figures/control/evaluation.md) as
tools/control_doc.py copies it (regenerate both: make control-doc)."""
import importlib.util
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
_spec = importlib.util.spec_from_file_location("control_doc", ROOT / "tools" / "control_doc.py")
control_doc = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(control_doc)


def test_control_md_holds_the_current_report():
    control = (ROOT / "docs" / "CONTROL.md").read_text(encoding="utf-8")
    report = (ROOT / "docs" / "figures" / "control" / "evaluation.md").read_text(encoding="utf-8")
    assert control_doc.splice(control, report) == control, "docs/CONTROL.md is stale: run make control-doc"


def test_splice_demotes_headings_rewrites_links_and_keeps_the_rest():
    doc = f"intro\n{control_doc.BEGIN}\nold\n{control_doc.END}\n## Notes\n"
    report = "### Figures\n\n![heat](pass_rate_heatmap.png)\n![abs](https://x/y.png)\n"
    out = control_doc.splice(doc, report)
    assert out.startswith("intro\n" + control_doc.BEGIN) and out.endswith(control_doc.END + "\n## Notes\n")
    assert "#### Figures" in out and "old" not in out
    assert "![heat](figures/control/pass_rate_heatmap.png)" in out
    assert "![abs](https://x/y.png)" in out  # only bare file names are relative to the report


def test_splice_refuses_a_doc_without_markers():
    with pytest.raises(SystemExit, match="markers"):
        control_doc.splice("no markers here", "### x\n")


def test_check_reports_a_stale_copy(tmp_path, capsys):
    control = tmp_path / "CONTROL.md"
    report = tmp_path / "evaluation.md"
    control.write_text(f"a\n{control_doc.BEGIN}\n\nold\n\n{control_doc.END}\nb\n")
    report.write_text("new\n")
    assert control_doc.main(["--check", str(report), str(control)]) == 1
    assert "stale" in capsys.readouterr().err
    assert control_doc.main([str(report), str(control)]) == 0
    assert control_doc.main(["--check", str(report), str(control)]) == 0
    assert "new" in control.read_text()
