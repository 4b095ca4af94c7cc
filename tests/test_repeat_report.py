"""``extjac repeat --report DIR``: the loops' page beside its figure and animation."""

from __future__ import annotations

import base64
import json
import re

from extjac.cli import main


def test_the_report_page_holds_the_loops(capsys, tmp_path):
    """pinv against Eq. 28 on POLYCRANK's circle: the page's table has each method's
    velocity norm and drift after every loop as the JSON reports them, the figure is the
    PNG beside it, and the animation page is linked."""
    out = tmp_path / "report"
    assert main(["repeat", "--cycles", "3", "--method", "pinv", "eq28", "--report", str(out), "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["report"] == {"report": str(out / "index.html"), "figure": str(out / "loops.png"),
                                "animation": str(out / "animation.html")}
    page = (out / "index.html").read_text()
    for method, run in result["methods"].items():
        row = f"<td class=name>{method}</td><td class=name>{run['status']}</td><td>{run['velocity_norm']:.6f}</td>"
        assert row in page
        assert all(f"<td>{d:.2e}</td>" in page for d in run["drift"])
    [data] = re.findall(r"src='data:image/png;base64,([^']+)'", page)
    assert base64.b64decode(data) == (out / "loops.png").read_bytes()
    assert "href='animation.html'" in page and "extjac-legend" in (out / "animation.html").read_text()


def test_a_report_folder_that_cannot_be_made_is_refused_before_any_work(capsys, tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    assert main(["repeat", "--report", str(blocker / "sub")]) == 2
    err = capsys.readouterr().err
    assert "cannot create output directory" in err and "is not a directory" in err
