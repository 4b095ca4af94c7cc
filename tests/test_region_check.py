"""The region inspection: singular points on the faces, singular sets inside, graded faces."""

from __future__ import annotations

import numpy as np
import pytest

from extjac import polycrank as pc
from extjac.augmenters.region_check import inspect_region
from extjac.codistribution import TaskCodistribution
from extjac.errors import RegionError
from extjac.quadrature import Region


def test_region_containing_a_singularity(polycrank_task):
    lower = np.array(pc.REGION_D_LOWER)
    upper = np.array(pc.REGION_D_UPPER)
    lower[4], upper[4] = 2.0, 4.0  # contains x5 = π
    with pytest.raises(RegionError, match=r"contains a singular configuration of omega near x = .*crossed along x5"):
        inspect_region(pc.codistribution(), Region(lower, upper))
    with pytest.raises(RegionError, match="contains a singular configuration"):
        inspect_region(TaskCodistribution(polycrank_task, leaf=(3,)), Region(lower, upper))


def test_regular_region_passes_inspection():
    report = inspect_region(pc.codistribution(), pc.region_d())
    assert 1e-7 < report.min_leaf_determinant < 1e-5  # the corner of D nearest to both singularities


def test_report_names_the_graded_faces_and_the_dependent_coordinates():
    report = inspect_region(pc.codistribution(), pc.region_d())
    assert report.dependent == (0, 1, 2, 3, 4)
    assert report.graded_faces == {0: "both", 1: "both", 4: "upper"}
    doc = report.to_dict()
    assert doc["dependent"] == ["x1", "x2", "x3", "x4", "x5"]
    assert doc["graded_faces"] == {"x1": "both", "x2": "both", "x5": "upper"}
    assert doc["face_growth"]["x5 upper"] > 3.0 > doc["face_growth"]["x5 lower"]


def test_the_full_grid_is_kept_up_to_six_dependent_coordinates():
    """D (five dependent coordinates): the 5^5 grid, the report as before."""
    from extjac.augmenters.region_check import FULL_GRID_MAX_DEPENDENT

    report = inspect_region(pc.codistribution(), pc.region_d())
    assert FULL_GRID_MAX_DEPENDENT == 6 and report.design == "grid" and report.points == 5**5
    assert report.to_dict()["design"] == "grid" and report.to_dict()["points"] == 3125


def test_lines_through_sampled_points_find_what_the_grid_finds():
    """The sampled design, forced on D: the same dependent coordinates and graded
    faces, the same worst corner, and the same refusal of a box around x5 = π."""
    grid = inspect_region(pc.codistribution(), pc.region_d())
    lines = inspect_region(pc.codistribution(), pc.region_d(), full_grid_max=2)
    assert lines.design == "lines" and lines.points == 5 * 5 * (1 + 32 + 32)  # 2^5 corners, all of them
    assert lines.dependent == grid.dependent and lines.graded_faces == grid.graded_faces
    assert np.isclose(lines.min_leaf_determinant, grid.min_leaf_determinant, rtol=1e-6)
    lower, upper = np.array(pc.REGION_D_LOWER), np.array(pc.REGION_D_UPPER)
    lower[4], upper[4] = 2.0, 4.0
    with pytest.raises(RegionError, match="contains a singular configuration of omega near x = .*crossed along x5"):
        inspect_region(pc.codistribution(), Region(lower, upper), full_grid_max=2)


def test_inspection_of_a_fifteen_joint_chain_is_polynomial(tmp_path):
    """ω of a 6-D task on 15 joints depends on 13 of them: the grid would have 5^13
    points (1.2e9), the lines 5 · 13 · (1 + 128 + 32)."""
    import time

    import extjac
    from chain_robot import load_chain

    robot = load_chain(tmp_path)
    task = extjac.FrameTaskMap(robot, "tool", "zxz")
    region = Region.around(task.reference, 0.2, robot.lower_limits, robot.upper_limits)
    codist = TaskCodistribution(task, leaf=_regular_leaf(task, region))
    started = time.perf_counter()
    report = inspect_region(codist, region)
    assert time.perf_counter() - started < 20
    assert len(report.dependent) > 6 and report.design == "lines"
    assert report.points == 5 * len(report.dependent) * (1 + 128 + 32)
    assert report.min_leaf_determinant > codist.singular_tol


def _regular_leaf(task, region):
    from extjac.leaf_choice import choose_leaf

    return choose_leaf(task, region).leaf


def test_regular_codistribution_tries_the_next_choices_and_says_why():
    """Z1 around its old reference: the three best-scored leaf choices all meet a
    singular set inside the box of 0.5 rad; the error names each."""
    import extjac
    from extjac.augmenters.region_check import regular_codistribution

    z1 = extjac.load_robot("z1")
    task = extjac.FrameTaskMap(z1, "gripperMover", "zxz")
    center = np.array([0.0, 0.2618, -0.2618, 0.0, 0.0, 0.0, -0.1])
    wide = Region.around(center, 0.5, z1.lower_limits, z1.upper_limits)
    with pytest.raises(RegionError, match=r"contains a singular configuration .* \(other leaf choices tried: leaf x"):
        regular_codistribution(task, wide)
    narrow = Region.around(center, 0.25, z1.lower_limits, z1.upper_limits)
    chosen = regular_codistribution(task, narrow)
    assert chosen.choice is not None and chosen.report.min_leaf_determinant > 1e-3
    assert chosen.codistribution.leaf == chosen.choice.ranking[len(chosen.rejected)][0]
    given = regular_codistribution(task, narrow, leaf=chosen.codistribution.leaf)
    assert given.choice is None and given.rejected == () and given.report == chosen.report


def test_inspection_memory_stays_bounded_on_a_forty_joint_chain(tmp_path):
    """ω of a 40-joint chain at the 30 590 points of the lines is 30 590 × 34 × 40
    numbers (333 MB): evaluated in chunks, the inspection's peak stays below a third
    of that (and below MAX_FORMS_BYTES)."""
    import tracemalloc

    import extjac
    from chain_robot import load_chain
    from extjac.augmenters.region_singularities import MAX_FORMS_BYTES

    robot = load_chain(tmp_path, 40)
    task = extjac.FrameTaskMap(robot, "tool", "zxz")
    region = Region.around(task.reference, 0.05, robot.lower_limits, robot.upper_limits)
    codist = TaskCodistribution(task, leaf=_regular_leaf(task, region))
    tracemalloc.start()
    try:
        report = inspect_region(codist, region)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    forms = report.points * codist.r * codist.n * 8
    assert report.design == "lines" and report.points == 5 * 38 * (1 + 128 + 32) and forms > 3e8
    assert peak < forms / 3 and peak < MAX_FORMS_BYTES
    assert report.min_leaf_determinant > codist.singular_tol


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"grid": 1}, "grid must be an integer in [2, 65], got 1"),
        ({"grid": 3.5}, "grid must be an integer in [2, 65], got 3.5"),
        ({"growth_threshold": float("nan")}, "growth_threshold must be positive and finite, got nan"),
        ({"samples": -1}, "samples must be an integer in [0, 100000], got -1"),
        ({"seed": -3}, "seed must be an integer ≥ 0, got -3"),
        ({"grid": 65, "full_grid_max": 6}, "the inspection grid would have 65^5 = 1.16e+09 points"),
    ],
)
def test_inspection_parameters_are_checked(kwargs, message):
    from extjac.errors import InvalidValueError

    with pytest.raises(InvalidValueError) as err:
        inspect_region(pc.codistribution(), pc.region_d(), **kwargs)
    assert message in str(err.value)


def test_leaf_coordinates_must_be_integers(polycrank_task):
    from extjac.errors import CodistributionError, InvalidValueError

    with pytest.raises(InvalidValueError, match="leaf coordinate must be an integer, got 2.5"):
        TaskCodistribution(polycrank_task, leaf=(2.5,))
    with pytest.raises(InvalidValueError, match="leaf coordinates must be integers, got 'x4'"):
        TaskCodistribution(polycrank_task, leaf="x4")
    with pytest.raises(CodistributionError, match=r"leaf coordinates must be in 0..6 \(0-based\), got \[7\]"):
        TaskCodistribution(polycrank_task, leaf=(7,))
    assert TaskCodistribution(polycrank_task, leaf=(np.int64(3),)).leaf == (3,)
