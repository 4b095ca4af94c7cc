"""The main job, in process: `extjac reproduce --out TMP --json`."""

from __future__ import annotations

import json

import numpy as np
import pytest
from PIL import Image

from extjac import polycrank as pc
from extjac.cli import main

# Tolerances of the earlier issues, per problem and algorithm.
TOLERANCE = {
    ("1", "pinv"): 1e-5, ("2", "pinv"): 1e-2,
    ("1", "variational"): 1e-3, ("2", "variational"): 1e-2,
    ("1", "geometric"): 1e-3, ("2", "geometric"): 1e-2,
}


@pytest.fixture(scope="module")
def reproduced(tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduce")
    capture = pytest.MonkeyPatch()
    import io
    import sys

    buf = io.StringIO()
    capture.setattr(sys, "stdout", buf)
    try:
        code = main(["reproduce", "--out", str(out), "--json", "--quiet"])
    finally:
        capture.undo()
    return code, json.loads(buf.getvalue()), out


def test_exit_code_and_files(reproduced):
    code, results, out = reproduced
    assert code == 0
    expected = {"problem1.png", "problem2.png", "repeatability.png", "animation_problem1.html",
                "animation_problem2.html", "results.json", "variational.json", "index.html"}
    assert expected <= {p.name for p in out.iterdir()}
    assert not [p for p in out.iterdir() if p.name.startswith(".")]  # no temporaries left
    on_disk = json.loads((out / "results.json").read_text())
    assert on_disk["table1"] == results["table1"]


@pytest.mark.parametrize("key", sorted(TOLERANCE))
def test_table1_within_tolerance(reproduced, key):
    problem, algorithm = key
    row = reproduced[1]["table1"][problem][algorithm]
    assert row["status"] == "completed"
    assert abs(row["velocity_norm"] / pc.TABLE1[problem][algorithm] - 1) <= TOLERANCE[key]


def test_nonoptimal_is_clearly_worse(reproduced):
    for problem in "12":
        row = reproduced[1]["table1"][problem]
        assert row["nonoptimal"]["velocity_norm"] > 1.25 * row["pinv"]["velocity_norm"]


def test_fitted_eq28_and_delta_omega(reproduced):
    results = reproduced[1]
    for name, printed in pc.EQ28_COEFFICIENTS.items():
        assert abs(results["eq28"][name]["fitted"] / printed - 1) <= 1e-3
    assert abs(results["delta_omega_norm"]["1"]["geometric"] - 0.490342) < 1e-4
    errors = results["approximation_error"]
    assert errors["variational"]["over_D"]["error"] > 0
    assert errors["geometric"]["over_middle_of_D"]["error"] < errors["variational"]["over_middle_of_D"]["error"]


def test_repeatability_in_the_report(reproduced):
    rep = reproduced[1]["repeatability"]
    assert max(rep["variational"]["drift"]) < 1e-6 and max(rep["geometric"]["drift"]) < 1e-6
    assert rep["pinv"]["drift"][0] > 1e-2


@pytest.mark.parametrize("name, size", [("problem1.png", (1200, 620)), ("problem2.png", (1200, 620)),
                                        ("repeatability.png", (800, 500))])
def test_pngs_open_and_are_not_blank(reproduced, name, size):
    with Image.open(reproduced[2] / name) as img:
        assert img.size == size
        px = np.asarray(img.convert("RGB")).astype(int)
    background = np.median(px.reshape(-1, 3), axis=0)
    assert np.mean(np.abs(px - background).sum(axis=2) > 30) > 0.03


def test_the_report_page_holds_every_result(reproduced):
    """index.html: Table 1 with the paper's printed numbers beside extjac's, Eq. 28, the
    three figures embedded as the PNGs on disk, links to both animations."""
    import base64
    import re

    _, results, out = reproduced
    page = (out / "index.html").read_text()
    assert results["files"]["report"] == str(out / "index.html")
    for problem, row in results["table1"].items():
        for algorithm, cell in row.items():
            assert f"{cell['velocity_norm']:.6f} / {pc.TABLE1[problem][algorithm]:.6f}" in page
    for name, printed in pc.EQ28_COEFFICIENTS.items():
        assert f"<td class=name>{name}</td><td>{results['eq28'][name]['fitted']:.6f}</td><td>{printed:.6f}</td>" in page
    images = re.findall(r"src='data:image/png;base64,([^']+)'", page)
    on_disk = [(out / f).read_bytes() for f in ("problem1.png", "problem2.png", "repeatability.png")]
    assert sorted(base64.b64decode(i) for i in images) == sorted(on_disk)
    assert "href='animation_problem1.html'" in page and "href='animation_problem2.html'" in page


def test_the_report_page_renders_in_a_browser(reproduced, tmp_path):
    """Headless Chromium opens index.html from the folder (no server): the DOM has Table 1,
    and the screenshot shows the figures' pinv blue, which only the embedded PNGs draw."""
    from browser import LOADED, browser

    url = (reproduced[2] / "index.html").as_uri()
    with browser(tmp_path) as b:
        dom = b.page_dom(url, ready=LOADED)
        assert "Table 1: velocity norms" in dom and "0.645166" in dom and "<img" in dom
        px = b.shot(url, tmp_path / "page.png", ready=LOADED, size=(1300, 4200))
    blue = np.array([0x1F, 0x4E, 0x9C])  # COLORS["pinv"]
    assert np.count_nonzero(np.abs(px - blue).sum(axis=2) < 40) > 500


def test_text_report(reproduced):
    from extjac.paper.report import format_report

    text = format_report(reproduced[1])
    assert "Table 1" in text and "Problem 1" in text and "0.645166" in text and "Total wall time" in text
    assert "x5^2" in text and "Repeatability" in text and "animation_problem1" in text


def test_reproduce_into_an_unwritable_place(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("not a directory")
    assert main(["reproduce", "--out", str(blocker / "out"), "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "cannot create output directory" in err[0]


def test_readme_shows_this_table(reproduced):
    """The Table 1 block in the README and on the paper's page is what reproduce prints (to its 6 digits)."""
    from pathlib import Path

    from extjac.paper.report import format_report

    root = Path(__file__).resolve().parents[1]
    printed = [line for line in format_report(reproduced[1]).splitlines() if line.startswith("Problem ")][:2]
    for shown in (root / "README.md", root / "docs" / "paper.md"):  # the README and the paper's page
        text = shown.read_text()
        for line in printed:
            assert line in text, shown.name


def test_interrupted_reproduce_keeps_earlier_outputs(reproduced, monkeypatch, capsys):
    """Ctrl-C half way: earlier results stay as they were; the message says what is missing."""
    import shutil

    import extjac.viz.plots as plots

    out = reproduced[2].parent / "interrupted"
    shutil.copytree(reproduced[2], out)
    before = (out / "results.json").read_bytes()

    def interrupt(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(plots, "plot_repeatability", interrupt)
    assert main(["reproduce", "--out", str(out), "--quiet", "--no-animation"]) == 130
    err = [line for line in capsys.readouterr().err.strip().splitlines() if not line.startswith("extjac: warning")]
    assert len(err) == 1 and "interrupted during extjac reproduce (figures)" in err[0]
    assert "not written (earlier versions untouched): repeatability.png, results.json" in err[0]
    assert "written: problem1.png, problem2.png, variational.json" in err[0]
    assert (out / "results.json").read_bytes() == before
    assert not [p for p in out.iterdir() if p.name.startswith(".")]


def test_interrupted_fit_says_the_file_was_not_written(monkeypatch, tmp_path, capsys):
    import extjac.augmenters.variational as variational

    def interrupt(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(variational, "assemble_ritz", interrupt)
    out = tmp_path / "h.json"
    assert main(["fit", "--out", str(out)]) == 130
    assert "interrupted during extjac fit; not written" in capsys.readouterr().err
    assert not out.exists()


def test_foliation_section_meets_the_open_problem_target(reproduced):
    """The optimised foliation's E(h) on the middle half of D is at most 0.7x the paper's (the same Gauss 6
    nodes), and the paper's foliation in the section is the one whose Table 1 column reproduces the paper."""
    f = reproduced[1]["foliation"]
    paper, optimised = f["paper_foliation"], f["optimised_foliation"]
    assert optimised["middle_of_D"]["error"] <= 0.7 * paper["middle_of_D"]["error"]
    assert optimised["middle_of_D"]["rule"] == paper["middle_of_D"]["rule"]
    assert paper["foliation"]["zero_leaf"] == pytest.approx(pc.zero_leaf_point().tolist(), abs=1e-15)
    for problem in "12":
        assert abs(paper["table1"][problem]["velocity_norm"] / pc.TABLE1[problem]["geometric"] - 1) <= \
            TOLERANCE[(problem, "geometric")]
        for design in (paper, optimised, f["variational"]):
            assert design["table1"][problem]["status"] == "completed"
    for design in (paper, optimised, f["variational"]):
        assert design["repeatability"]["largest_drift"] <= 1e-9


def test_foliation_section_e_over_d_converges(reproduced):
    """E(h) over D of both geometric designs: no point left out, the two graded rules within 1 %, and
    below the integral of |omega|^2 (a smooth h cannot follow omega's growth at the faces)."""
    f = reproduced[1]["foliation"]
    for label in ("paper_foliation", "optimised_foliation"):
        over = f[label]["over_D"]
        assert over["excluded_fraction"] == 0.0 and over["quadrature_difference"] < 1e-2
        assert 0.9 < over["relative_error"] < 1.0
    assert reproduced[1]["approximation_error"]["geometric"]["over_D"]["error"] == f["paper_foliation"]["over_D"][
        "error"]
