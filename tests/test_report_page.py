"""The report page of ``extjac reproduce`` from a small results record: its tables, its
figures embedded from disk, and its animation links only when there are animations."""

from __future__ import annotations

import base64
import re

from extjac.paper.report_page import REPORT_PAGE, write_report_page
from extjac.viz.plots import plot_repeatability


def _results(tmp_path, animations: bool) -> dict:
    figure = plot_repeatability({"pinv": [0.1, 0.2], "eq28": [1e-12, 2e-12]}, tmp_path / "repeatability.png")
    cell = {"velocity_norm": 0.5, "paper": 0.25, "relative_difference": 1.0}
    files = {"figure_repeatability": str(figure)}
    if animations:
        files["animation_problem1"] = str(tmp_path / "animation_problem1.html")
    return {
        "table1": {"1": {a: cell for a in ("pinv", "geometric", "variational", "nonoptimal")}},
        "eq28": {"x1<x2": {"fitted": 1.5, "printed": 1.25, "relative_difference": 0.2}},
        "delta_omega_norm": {"1": {"geometric": 0.49, "paper": 0.5}},
        "approximation_error": {"variational": {"over_D": {"error": 2.0, "relative_error": 0.5},
                                                "over_middle_of_D": {"error": 1.0, "relative_error": 0.25}}},
        "repeatability": {"pinv": {"drift": [0.1, 0.2], "velocity_norm": 0.8}},
        "files": files,
        "wall_time": 1.0,
    }


def test_the_page_shows_the_record(tmp_path):
    results = _results(tmp_path, animations=True)
    page = write_report_page(results, tmp_path)
    assert page == tmp_path / REPORT_PAGE
    text = page.read_text()
    assert text.count("0.500000 / 0.250000 / +100.000 %") == 4  # every algorithm's cell of Problem 1
    assert "x1&lt;x2" in text and "x1<x2" not in text  # names are escaped
    [data] = re.findall(r"src='data:image/png;base64,([^']+)'", text)
    assert base64.b64decode(data) == (tmp_path / "repeatability.png").read_bytes()
    assert "href='animation_problem1.html'" in text and "<iframe src='animation_problem1.html'" in text


def test_without_animations_there_is_no_animation_section(tmp_path):
    text = write_report_page(_results(tmp_path, animations=False), tmp_path).read_text()
    assert "<h2>Animations" not in text and "<iframe" not in text and "<h2>Figures" in text
