"""Choosing the leaf coordinates over a region (leaf_choice.py)."""

from __future__ import annotations

import numpy as np
import pytest

import extjac
from extjac import polycrank as pc
from extjac.codistribution import TaskCodistribution
from extjac.errors import CodistributionError


def test_choose_leaf_scores_every_choice_and_keeps_the_best(panda_robot):
    from extjac.leaf_choice import choose_leaf
    from extjac.quadrature import Region, probe_points

    task = extjac.FrameTaskMap(panda_robot, "panda_hand", "position")
    region = Region.around(panda_robot.x_reference, 0.5, panda_robot.lower_limits, panda_robot.upper_limits)
    choice = choose_leaf(task, region)
    assert choice.fixed == (6,) and 6 in choice.leaf  # the hand's rotation does not move its origin
    assert choice.exhaustive and choice.compared == 20  # C(6, 3): x7 is a leaf in every admissible choice
    assert choice.points == 1 + 2 * 7 + 2 * 64
    X = probe_points(region, 64)
    scores = {leaf: float(TaskCodistribution(task, leaf=leaf).leaf_determinant(X).min()) for leaf, _ in choice.ranking}
    assert np.isclose(scores[choice.leaf], choice.min_leaf_determinant, rtol=1e-9)
    assert all(choice.min_leaf_determinant >= (1 - 1e-3) * s for s in scores.values())
    assert [d for _, d in choice.ranking[1:]] == sorted((d for _, d in choice.ranking[1:]), reverse=True)
    doc = choice.to_dict()
    assert doc["leaf"] == [j + 1 for j in choice.leaf] and doc["fixed"] == [7] and "best of all 20" in doc["reason"]
    assert choose_leaf(task, region) == choice  # seeded: the same every time


def test_choose_leaf_keeps_the_paper_leaf_on_region_d(polycrank_task):
    """x4 and x5 tie at D's worst corner (9.6e-7 both); x4 is better on the whole of D."""
    from extjac.leaf_choice import choose_leaf

    choice = choose_leaf(polycrank_task, pc.region_d())
    assert choice.leaf == (3,) and 1e-7 < choice.min_leaf_determinant < 1e-5
    assert choice.ranking[1][0] == (4,) and np.isclose(choice.ranking[1][1], choice.min_leaf_determinant, rtol=1e-3)


def test_choose_leaf_beats_the_greedy_choice_where_that_is_singular_over_the_region():
    """Z1 with its gripper joint: the greedy choice at the box's centre (x4) is singular
    inside the box, the choice over the box is not."""
    from extjac.augmenters.region_check import inspect_region
    from extjac.leaf_choice import choose_leaf
    from extjac.quadrature import Region

    z1 = extjac.load_robot("z1")
    task = extjac.FrameTaskMap(z1, "gripperMover", "zxz")
    center = np.array([1.058, 0.2, -1.374, -0.962, -0.217, 0.039, -1.177])
    region = Region.around(center, 0.5, z1.lower_limits, z1.upper_limits)
    greedy = TaskCodistribution(task, reference=center)
    choice = choose_leaf(task, region)
    assert greedy.leaf != choice.leaf
    with pytest.raises(extjac.errors.RegionError, match="singular"):
        inspect_region(greedy, region)
    report = inspect_region(TaskCodistribution(task, leaf=choice.leaf), region)
    assert report.min_leaf_determinant > 1e-3


def test_choose_leaf_with_coordinates_the_task_does_not_move():
    """Baxter whole: 19 coordinates, the left hand moves 7 of them; the other 12 are
    leaves in every admissible choice, so 7 choices remain of C(19, 13)."""
    from extjac.leaf_choice import choose_leaf
    from extjac.quadrature import Region

    baxter = extjac.load_robot("baxter")
    task = extjac.FrameTaskMap(baxter, "left_gripper", "zxz")
    region = Region.around(task.reference, 0.3, baxter.lower_limits, baxter.upper_limits)
    choice = choose_leaf(task, region)
    moving = [baxter.joint_names.index(f"left_{j}") for j in ("s0", "s1", "e0", "e1", "w0", "w1", "w2")]
    assert set(choice.fixed) == set(range(19)) - set(moving)
    assert set(choice.fixed) < set(choice.leaf) and choice.exhaustive and choice.compared == 7
    assert TaskCodistribution(task, leaf=choice.leaf).value(region.center).shape == (13, 19)


def test_choose_leaf_beyond_the_exhaustive_bound_uses_greedy_choices_and_swaps(panda_robot):
    from extjac.leaf_choice import choose_leaf
    from extjac.quadrature import Region

    task = extjac.FrameTaskMap(panda_robot, "panda_hand", "position")
    region = Region.around(panda_robot.x_reference, 0.5, panda_robot.lower_limits, panda_robot.upper_limits)
    full = choose_leaf(task, region)
    bounded = choose_leaf(task, region, max_subsets=5)
    assert not bounded.exhaustive and bounded.compared <= full.compared
    assert bounded.min_leaf_determinant >= 0.5 * full.min_leaf_determinant
    assert "greedy/swapped" in bounded.reason


def test_choose_leaf_refuses_a_region_where_no_choice_is_regular():
    """A box centred on xArm7's zero posture: its Jacobian has rank 5 there, every
    normalisation is singular."""
    from extjac.leaf_choice import choose_leaf
    from extjac.quadrature import Region

    xarm = extjac.load_robot("xarm7")
    task = extjac.FrameTaskMap(xarm, "link_eef", "zxz")
    region = Region(np.full(7, -0.1), np.full(7, 0.1))
    with pytest.raises(CodistributionError, match=r"no choice of 1 leaf coordinate\(s\) normalises omega over the "
                                                  r"region: the best, \['x\d'\], has leaf \|det\|"):
        choose_leaf(task, region)


def test_choose_leaf_bad_input(polycrank_task):
    from extjac.errors import RegionError
    from extjac.leaf_choice import choose_leaf
    from extjac.quadrature import Region

    with pytest.raises(RegionError, match="region has 2 coordinates, the robot 7"):
        choose_leaf(polycrank_task, Region([0, 0], [1, 1]))
    ur5 = extjac.load_robot("ur5")
    with pytest.raises(CodistributionError, match="no redundancy"):
        choose_leaf(extjac.FrameTaskMap(ur5, "tool0", "zxz"), Region.around(np.zeros(6), 0.3))
