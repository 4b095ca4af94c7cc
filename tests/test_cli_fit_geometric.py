"""``extjac fit --design geometric`` in process: the design file it writes (POLYCRANK, with and
without ``--optimize``), that file as ``--method`` of solve, repeat and animate, the UR5's
default box (halved while E(h) is not resolved), and the options it refuses.

Expected values come from an independent path (E(h) by
:func:`~extjac.augmenters.approximation_error` on the paper's design), the paper's
constants (its zero-leaf, region D, Problem 1's velocity norm) or the documented defaults.
"""

from __future__ import annotations

import contextlib
import io
import json
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
import pytest

import extjac
from extjac import polycrank as pc
from extjac.augmenters import approximation_error
from extjac.augmenters.geometric import GeometricAugmenter
from extjac.cli import main
from extjac.methods import load_design
from extjac.quadrature import GaussRule, Region
from extjac.task_maps import FrameTaskMap

#: Problem 1's velocity norm with the optimised zero-leaf (measured 0.64528).
OPTIMISED_VELOCITY_NORM = 0.6453


class Run(NamedTuple):
    """One in-process command: its exit code, stdout and stderr."""

    code: int
    out: str
    err: str

    def json(self) -> dict[str, Any]:
        return json.loads(self.out)


def run(argv: list[str]) -> Run:
    """``extjac ARGV`` in process, its output captured (usable in module fixtures, unlike capsys)."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(argv)
    return Run(code, out.getvalue(), err.getvalue())


def middle_half() -> Region:
    """The middle half of D (the default region of the geometric fit on POLYCRANK)."""
    D = pc.region_d()
    return Region(D.lower + 0.25 * D.widths, D.upper - 0.25 * D.widths)


@pytest.fixture(scope="module")
def polycrank_task() -> FrameTaskMap:
    return FrameTaskMap(extjac.load_robot("polycrank"), "tool", "zxz")


# --------------------------------------------------------------- POLYCRANK, no --optimize
@pytest.fixture(scope="module")
def plain(tmp_path_factory) -> tuple[Run, Path]:
    path = tmp_path_factory.mktemp("plain") / "geometric.json"
    return run(["fit", "--robot", "polycrank", "--design", "geometric", "--out", str(path), "--json"]), path


def test_plain_fit_reports_the_papers_design_on_the_middle_of_D(plain):
    result, _ = plain
    assert result.code == 0, result.err
    summary = result.json()
    assert summary["design"] == "geometric" and summary["status"] == "converged" and summary["reason"] == ""
    assert summary["foliation"]["leaf"] == [4]
    assert summary["foliation"]["zero_leaf"] == pc.zero_leaf_point().tolist()
    mid = middle_half()
    assert np.allclose(summary["region"]["lower"], mid.lower, rtol=0, atol=1e-15)
    assert np.allclose(summary["region"]["upper"], mid.upper, rtol=0, atol=1e-15)
    assert "middle half of D" in summary["choices"]["region"]


def test_plain_fit_error_agrees_with_approximation_error(plain):
    """E(h) of the fit against the generic quadrature of the paper's design on GaussRule(4)."""
    summary = plain[0].json()
    expected = approximation_error(pc.geometric_augmenter(), pc.codistribution(), middle_half(), GaussRule(4))
    assert summary["error"]["error"] == pytest.approx(expected.error, rel=1e-10)
    assert summary["error"]["error"] == pytest.approx(0.8405, abs=1e-4)
    assert summary["error"]["points"] == expected.points == 4**5
    assert 0 <= summary["error"]["quadrature_error"] <= 0.05


def test_plain_fit_file_loads_as_the_papers_design(plain, polycrank_task):
    _, path = plain
    design = load_design(path, polycrank_task)
    assert isinstance(design, GeometricAugmenter)
    assert design.leaf == (pc.LEAF_COORDINATE,) and design.direction is None
    assert np.array_equal(design.zero_leaf, pc.geometric_augmenter().zero_leaf)
    meta = json.loads(path.read_text())["metadata"]
    assert meta["status"] == "converged" and meta["error"] == plain[0].json()["error"]


# --------------------------------------------------------------- POLYCRANK, --optimize
@pytest.fixture(scope="module")
def optimised(tmp_path_factory) -> tuple[Run, Path]:
    """The acceptance run (the slow one: L-BFGS-B over the zero-leaf, about 15 s), once."""
    path = tmp_path_factory.mktemp("optimised") / "optimised.json"
    argv = ["fit", "--robot", "polycrank", "--design", "geometric", "--optimize", "--out", str(path), "--json"]
    return run(argv), path


def test_optimised_fit_converges(optimised):
    result, _ = optimised
    summary = result.json()
    assert (result.code, summary["status"]) == (0, "converged"), summary["reason"]


def test_optimised_fit_lowers_E_and_writes_the_optimum(optimised, polycrank_task):
    result, path = optimised
    summary = result.json()
    opt = summary["optimisation"]
    assert opt["ratio"] <= 0.7
    assert opt["before"]["error"] == pytest.approx(0.8405, abs=1e-4)  # the plain design's E(h)
    design = load_design(path, polycrank_task)
    assert design.zero_leaf.tolist() == summary["foliation"]["zero_leaf"] == opt["optimised_foliation"]["zero_leaf"]
    assert not np.allclose(design.zero_leaf, pc.zero_leaf_point())
    # E(h) of the saved design by the independent quadrature: the optimiser's own "after"
    after = approximation_error(design, pc.codistribution(), middle_half(), GaussRule(4))
    assert opt["after"]["error"] == pytest.approx(after.error, rel=1e-9)


def test_optimised_file_solves_problem_1(optimised, capsys):
    _, path = optimised
    assert main(["solve", "--robot", "polycrank", "--method", str(path), "--problem", "1", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["status"] == "completed"
    assert out["velocity_norm"] == pytest.approx(OPTIMISED_VELOCITY_NORM, rel=0.01)


def test_optimised_file_repeats_a_circle(optimised, capsys):
    _, path = optimised
    assert main(["repeat", "--robot", "polycrank", "--method", str(path), "--cycles", "2", "--json"]) == 0
    result = json.loads(capsys.readouterr().out)["methods"][str(path)]
    assert result["status"] == "completed" and result["method"] == "geometric"
    assert len(result["drift"]) == 2 and max(result["drift"]) <= 1e-9


def test_optimised_file_animates(optimised, tmp_path, capsys):
    _, path = optimised
    page = tmp_path / "page.html"
    assert main(["animate", "--robot", "polycrank", "--methods", str(path), "--out", str(page), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["status"] == {str(path): "completed"}
    assert page.is_file() and "<html" in page.read_text()[:2000].lower()


# --------------------------------------------------------------- UR5, position only (r = 3)
def test_ur5_default_box_is_halved_until_E_is_resolved(tmp_path, capsys):
    path = tmp_path / "ur5.json"
    argv = ["fit", "--robot", "ur5", "--chart", "position", "--design", "geometric", "--out", str(path), "--json"]
    assert main(argv) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["status"] == "converged"
    half = summary["choices"]["half_width"]
    assert half["value"] == 0.25 and "not resolved" in half["reason"]
    assert np.allclose(np.subtract(summary["region"]["upper"], summary["region"]["lower"]), 0.5, rtol=0, atol=1e-12)
    assert len(summary["foliation"]["leaf"]) == 3 and path.is_file()


def test_ur5_half_width_given_is_not_converged_but_written(tmp_path, capsys):
    path = tmp_path / "ur5.json"
    argv = ["fit", "--robot", "ur5", "--chart", "position", "--design", "geometric", "--half-width", "0.5",
            "--out", str(path), "--json"]
    assert main(argv) == 3
    captured = capsys.readouterr()
    summary = json.loads(captured.out)
    assert summary["status"] == "not_converged"
    assert "not resolved" in summary["reason"] and "finer rule" in summary["reason"]
    assert summary["error"]["quadrature_error"] > 0.05
    assert "not_converged" in captured.err and "Traceback" not in captured.err
    assert path.is_file()
    assert json.loads(path.read_text())["metadata"]["status"] == "not_converged"


# --------------------------------------------------------------- bad input
BAD_OPTIONS = {
    "rule with geometric": (["--design", "geometric", "--rule", "gauss"], "--rule"),
    "degree with geometric": (["--design", "geometric", "--degree", "3"], "--degree"),
    "points with geometric": (["--design", "geometric", "--points", "100"], "--points"),
    "optimize without geometric": (["--optimize"], "--optimize"),
    "optimize-direction without geometric": (["--optimize-direction"], "--optimize-direction"),
    "zero-leaf without geometric": (["--zero-leaf", *["1"] * 7], "--zero-leaf"),
    "zero-leaf wrong length": (["--design", "geometric", "--zero-leaf", "1", "2"], "--zero-leaf"),
    "starts 0": (["--design", "geometric", "--starts", "0"], "--starts"),
    "design bogus": (["--design", "bogus"], "--design"),
}


@pytest.mark.parametrize("case", list(BAD_OPTIONS), ids=list(BAD_OPTIONS))
def test_bad_option_is_one_line_exit_2_and_writes_nothing(tmp_path, capsys, case):
    extra, option = BAD_OPTIONS[case]
    path = tmp_path / "never.json"
    assert main(["fit", "--robot", "polycrank", *extra, "--out", str(path), "--json"]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("extjac: error: ") and option in lines[0], captured.err
    assert "Traceback" not in captured.err
    assert not path.exists() and list(tmp_path.iterdir()) == []
