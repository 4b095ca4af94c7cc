"""The bad-input corpus: each case through the Python API and the command line.

Every case asserts the error class and a message fragment naming the problem (API),
exit code 2 and one line on stderr with the fragment (CLI), and that no output file
is left behind. The table is the documentation: ``CASES`` lists case, inputs, error.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import psutil
import pytest

import corpus_api
import corpus_cli
import corpus_files
import corpus_robot
import corpus_solver
import extjac
from corpus import P1, SINGULAR_X0, TARGET, X0, Case, augmenter_file, d_with, make_urdfs, region_args, task, write
from extjac import errors
from extjac import polycrank as pc
from extjac.augmenters import MonomialBasis, fit_variational
from extjac.augmenters.geometric import GeometricAugmenter
from extjac.cli import main
from extjac.inverses import PseudoInverse
from extjac.methods import MethodOptions, make_inverse
from extjac.quadrature import Region
from extjac.solver import SolveOptions, solve

BASE_CASES = [
    Case("missing URDF", errors.URDFError, "missing.urdf: file not found",
         lambda t: extjac.load_robot(t / "missing.urdf"), lambda t: ["info", "--robot", str(t / "missing.urdf")]),
    Case("malformed XML", errors.URDFError, "malformed XML",
         lambda t: extjac.load_robot(t / "malformed.urdf"), lambda t: ["info", "--robot", str(t / "malformed.urdf")],
         inputs=make_urdfs),
    Case("joint refers to a missing link", errors.URDFError, "refers to child link 'b', which is not defined",
         lambda t: extjac.load_robot(t / "dangling.urdf"), lambda t: ["info", "--robot", str(t / "dangling.urdf")],
         inputs=make_urdfs),
    Case("mesh that cannot be found", errors.URDFError, "package://gone/m.stl could not be found",
         lambda t: extjac.load_robot(t / "meshless.urdf"), lambda t: ["info", "--robot", str(t / "meshless.urdf")],
         inputs=make_urdfs),
    Case("unknown robot name", errors.UnknownRobotError, "unknown robot 'polycrunk'",
         lambda t: extjac.load_robot("polycrunk"), lambda t: ["info", "--robot", "polycrunk"]),
    Case("unknown frame", errors.UnknownFrameError, "unknown frame 'gripper'",
         lambda t: task(frame="gripper"), lambda t: ["info", "--frame", "gripper"]),
    Case("chart name typo", errors.ChartError, "unknown chart 'zxy2'; valid charts",
         lambda t: task(chart="zxy2"), lambda t: ["info", "--chart", "zxy2"]),
    Case("unknown joint to lock", errors.UnknownJointError, "unknown joint 'joint9'",
         lambda t: extjac.load_robot("polycrank", lock_joints=["joint9"]), lambda t: ["info", "--lock", "joint9"]),
    Case("frame fixed to the base", errors.InvalidValueError, "frame 'base_link' is fixed to the base",
         lambda t: task(frame="base_link"), lambda t: ["info", "--frame", "base_link"]),
    Case("x0 of the wrong length", errors.ShapeError, "x0: expected 7 values, got 6",
         lambda t: solve(task(), PseudoInverse(), P1.x0[:6], P1.target),
         lambda t: ["solve", "--x0"] + X0[:6] + ["--target"] + TARGET + ["--plot", str(t / "p.png")]),
    Case("target of the wrong length", errors.ShapeError, "target: expected 6 values, got 5",
         lambda t: solve(task(), PseudoInverse(), P1.x0, P1.target[:5]),
         lambda t: ["solve", "--x0"] + X0 + ["--target"] + TARGET[:5] + ["--plot", str(t / "p.png")]),
    Case("NaN in x0", errors.InvalidValueError, "x0: all values must be finite, got nan",
         lambda t: solve(task(), PseudoInverse(), np.r_[np.nan, P1.x0[1:]], P1.target),
         lambda t: ["solve", "--x0", "nan"] + X0[1:] + ["--target"] + TARGET),
    Case("inf in target", errors.InvalidValueError, "target: all values must be finite, got inf",
         lambda t: solve(task(), PseudoInverse(), P1.x0, np.r_[P1.target[:5], np.inf]),
         lambda t: ["solve", "--x0"] + X0 + ["--target"] + TARGET[:5] + ["inf"]),
    Case("NaN in the region", errors.RegionError, "region bounds must be finite: x3",
         lambda t: Region(*d_with(2, lo=np.nan)),
         lambda t: ["fit", "--out", str(t / "h.json")] + region_args(*d_with(2, lo=np.nan))),
    Case("inverted region", errors.RegionError, "region is inverted in x1",
         lambda t: Region(*d_with(0, lo=2.0)),
         lambda t: ["fit", "--out", str(t / "h.json")] + region_args(*d_with(0, lo=2.0))),
    Case("empty region", errors.RegionError, "region is empty in x6",
         lambda t: Region(*d_with(5, lo=0.5, hi=0.5)),
         lambda t: ["fit", "--out", str(t / "h.json")] + region_args(*d_with(5, lo=0.5, hi=0.5))),
    Case("degree 0", errors.ExtjacError, "degree must be at least 1, got 0",
         lambda t: MonomialBasis.full(7, 0), lambda t: ["fit", "--degree", "0", "--out", str(t / "h.json")]),
    Case("region containing a singular configuration", errors.RegionError, "contains a singular configuration",
         lambda t: fit_variational(task(), Region(*d_with(4, lo=2.0, hi=4.0)), MonomialBasis.full(7, 1),
                                   codistribution=pc.codistribution()),
         lambda t: ["fit", "--out", str(t / "h.json")] + region_args(*d_with(4, lo=2.0, hi=4.0))),
    Case("region touching a singularity", errors.RegionError, "touches a singularity of omega on",
         lambda t: fit_variational(task(), Region(*d_with(4, hi=np.pi)), MonomialBasis.full(7, 1),
                                   codistribution=pc.codistribution()),
         lambda t: ["fit", "--out", str(t / "h.json")] + region_args(*d_with(4, hi=np.pi))),
    Case("start exactly at a kinematic singularity", errors.SingularityError, "kinematic singularity at x",
         lambda t: solve(task(), PseudoInverse(), [float(v) for v in SINGULAR_X0], P1.target),
         lambda t: ["solve", "--x0"] + SINGULAR_X0 + ["--target"] + TARGET),
    Case("truncated augmenter JSON", errors.AugmenterError, "is not valid JSON (truncated?)",
         lambda t: make_inverse(str(augmenter_file(t, "truncated")), task()),
         lambda t: ["solve", "--method", str(augmenter_file(t, "truncated"))]),
    Case("augmenter of another format version", errors.AugmenterError, "format version 99 is not supported",
         lambda t: make_inverse(str(augmenter_file(t, "version")), task()),
         lambda t: ["solve", "--method", str(augmenter_file(t, "version"))]),
    Case("augmenter made for another robot", errors.AugmenterError, "made for robot 'panda'",
         lambda t: make_inverse(str(augmenter_file(t, "robot")), task()),
         lambda t: ["solve", "--method", str(augmenter_file(t, "robot"))]),
    Case("augmenter made for another frame", errors.AugmenterError, "frame differ",
         lambda t: make_inverse(str(augmenter_file(t, "frame")), task()),
         lambda t: ["solve", "--method", str(augmenter_file(t, "frame"))]),
    Case("geometric design with one leaf coordinate for r = 4", errors.CodistributionError,
         "need 4 distinct leaf coordinate(s) (the redundancy), got [2]",
         lambda t: GeometricAugmenter(task(chart="position"), pc.zero_leaf_point(), leaf=2),
         lambda t: ["solve", "--chart", "position", "--method", "geometric", "--leaf", "3", "--target", "0.3", "0.5",
                    "1.6"]),
    Case("leaf coordinate where omega vanishes", errors.CodistributionError, "cannot be normalised on leaf",
         lambda t: solve(task(), make_inverse("geometric", task(), MethodOptions(leaf=2)), P1.x0, P1.target),
         lambda t: ["solve", "--method", "geometric", "--leaf", "3"]),
    Case("negative gamma", errors.InvalidValueError, "gamma must be positive and finite, got -1",
         lambda t: solve(task(), PseudoInverse(), P1.x0, P1.target, SolveOptions(gamma=-1.0)),
         lambda t: ["solve", "--gamma", "-1"]),
    Case("negative theta_max", errors.InvalidValueError, "theta_max must be positive and finite, got -10",
         lambda t: solve(task(), PseudoInverse(), P1.x0, P1.target, SolveOptions(theta_max=-10.0)),
         lambda t: ["solve", "--theta-max", "-10"]),
    Case("unknown method", errors.InvalidValueError, "unknown method 'pinw'",
         lambda t: make_inverse("pinw", task()), lambda t: ["solve", "--method", "pinw"]),
    Case("start outside the joint limits", errors.InvalidValueError, "x0 is outside the joint limits",
         lambda t: solve(task(), PseudoInverse(), np.r_[20.0, P1.x0[1:]], P1.target),
         lambda t: ["solve", "--x0", "20"] + X0[1:] + ["--target"] + TARGET),
    Case("output into a directory that cannot be written", errors.OutputError, "cannot create output directory",
         lambda t: extjac.paper.experiments.reproduce(write(t / "file", "x") / "out"),
         lambda t: ["reproduce", "--quiet", "--out", str(write(t / "file", "x") / "out")]),
    Case("output into a missing directory", errors.OutputError, "does not exist",
         lambda t: pc.eq28_augmenter().save(t / "missing" / "h.json"),
         lambda t: ["fit", "--out", str(t / "missing" / "h.json")]),
]


CASES = BASE_CASES + corpus_files.CASES + corpus_robot.CASES + corpus_solver.CASES + corpus_api.CASES + corpus_cli.CASES


def _files(folder: Path) -> set[str]:
    return {str(p.relative_to(folder)) for p in folder.rglob("*")}


@pytest.fixture(autouse=True, scope="module")
def _imports():
    import extjac.paper.experiments  # noqa: F401  (used by the reproduce case)


@pytest.mark.parametrize("case", CASES, ids=[c.name for c in CASES])
def test_python_api(case, tmp_path):
    case.inputs(tmp_path)
    before = _files(tmp_path)
    with pytest.raises(case.error) as err:
        case.api(tmp_path)
    assert case.fragment in str(err.value)
    assert "\n" not in str(err.value).strip()
    new = _files(tmp_path) - before - {p for p in _files(tmp_path) if p.endswith(".json") or p == "file"}
    assert not new, f"left behind: {new}"


@pytest.mark.parametrize("case", CASES, ids=[c.name for c in CASES])
def test_command_line(case, tmp_path, capsys):
    case.inputs(tmp_path)
    argv = case.cli(tmp_path)
    before = _files(tmp_path)
    assert main(argv) == 2
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("extjac: error: "), captured.err
    assert (case.cli_fragment or case.fragment) in lines[0]
    assert "Traceback" not in captured.err and captured.out == ""
    assert _files(tmp_path) == before, f"left behind: {_files(tmp_path) - before}"
    assert not psutil.Process().children(recursive=True), "a child process outlived the command"


def test_the_corpus_is_large_enough():
    assert len(CASES) >= 25


@pytest.mark.parametrize("names", [["x1", "x1"], ["1", "x1"]], ids=["duplicated monomial", "constant"])
def test_singular_ritz_matrix(names):
    with pytest.raises(errors.FitError, match="Ritz matrix M is singular"):
        fit_variational(task(), pc.region_d(), MonomialBasis.from_names(names, 7),
                        codistribution=pc.codistribution())


def test_path_through_an_algorithmic_singularity(tmp_path, capsys):
    """Not an input error: the solve stops there, says so, and keeps what it computed."""
    traj = solve(task(), make_inverse("nonoptimal", task(), MethodOptions(seed=2)), P1.x0, P1.target)
    assert traj.status == "algorithmic_singularity" and np.all(np.isfinite(traj.x))
    assert main(["solve", "--method", "nonoptimal", "--seed", "2", "--json"]) == 3
    captured = capsys.readouterr()
    out = json.loads(captured.out)
    assert out["status"] == "algorithmic_singularity" and out["singularity"]["kind"] == "algorithmic"
    assert "stopped early" in captured.err


def test_limits_stop_a_solve(capsys):
    assert main(["solve", "--max-steps", "3", "--json"]) == 3
    assert json.loads(capsys.readouterr().out)["status"] == "max_steps"
    traj = solve(task(), PseudoInverse(), P1.x0, P1.target, SolveOptions(time_budget=1e-4))
    assert traj.status == "timeout" and np.all(np.isfinite(traj.x))


HUGE = 10**5000  # Python refuses to print it: a message built with repr() of it would itself fail


@pytest.mark.parametrize("call", [
    lambda: solve(task(), PseudoInverse(), P1.x0, P1.target, SolveOptions(rtol=HUGE)),
    lambda: solve(task(), PseudoInverse(), P1.x0, P1.target, SolveOptions(limits=HUGE)),
    lambda: solve(task(), PseudoInverse(), P1.x0, P1.target, SolveOptions(discrete=HUGE)),
    lambda: PseudoInverse(cond_max=HUGE),
    lambda: MethodOptions(zero_leaf=HUGE),
    lambda: extjac.quadrature.get_rule(HUGE),
], ids=["rtol", "limits", "discrete", "cond_max", "zero_leaf", "rule name"])
def test_a_huge_integer_is_named_not_printed(call):
    with pytest.raises(errors.InvalidValueError, match="an integer of about 5000 digits"):
        call()
