"""Known tasks: POLYCRANK registers itself on ``import extjac``; generic code finds its
defaults by asking the registry, and a task registered the same way is used the same way."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import extjac
from extjac import known_tasks as kt
from extjac import polycrank as pc
from extjac.cli.options import default_chart, default_start
from extjac.errors import InvalidValueError
from extjac.inverses import PseudoInverse
from extjac.known_tasks import (
    KnownTask,
    closed_form_codistribution,
    known_task,
    known_task_of,
    register_task,
)
from extjac.methods import METHOD_NAMES, make_inverse
from extjac.quadrature import Region
from helpers import PANDA_FINGERS, regular_polycrank_configurations


@pytest.fixture(scope="module")
def panda_hand_task():
    return extjac.FrameTaskMap(extjac.load_robot("panda", lock_joints=PANDA_FINGERS), "panda_hand", "log")


def test_polycrank_is_registered_with_the_papers_data(polycrank_robot, polycrank_task):
    known = known_task(polycrank_robot)
    assert known is known_task("polycrank", "tool") is known_task_of(polycrank_task)
    assert (known.robot, known.frame, known.redundancy, known.chart) == ("polycrank", "tool", 1, "zxz")
    np.testing.assert_array_equal(known.start, pc.PROBLEM_1.x0)
    assert set(known.problems) == {"1", "2"} and known.default_problem == "1"
    np.testing.assert_array_equal(known.region.lower, pc.REGION_D_LOWER)
    np.testing.assert_array_equal(known.region.upper, pc.REGION_D_UPPER)
    np.testing.assert_array_equal(known.zero_leaf, pc.zero_leaf_point())
    assert known.leaf == (pc.LEAF_COORDINATE,) and known.compare_methods == ("pinv", "eq28")
    assert not known.target_near_start and set(known.methods) == {"eq28"}


def test_the_published_values_are_table1s_by_method(polycrank_task):
    published = known_task_of(polycrank_task).published
    for problem in ("1", "2"):
        row = pc.TABLE1[problem]
        assert published.velocity_norm(problem, "eq28", 1.0, 10.0) == row["variational"]
        assert published.velocity_norm(problem, "pinv", 1.0, 10.0) == row["pinv"]
        assert published.velocity_norm(problem, "geometric", 1.0, 10.0) == row["geometric"]
        assert published.velocity_norm(problem, "pinv", 0.5, 10.0) is None  # another γ: not Table 1's run
        assert published.delta_omega_norms["geometric"][problem] == pc.DELTA_OMEGA_NORM[problem]
    assert published.velocity_norm("1 (modified)", "pinv", 1.0, 10.0) is None
    assert published.fit_label == "Eq. 28" and dict(published.fit_coefficients) == pc.EQ28_COEFFICIENTS


def test_only_the_task_itself_is_the_known_task(polycrank_robot, panda_hand_task):
    assert known_task_of(extjac.FrameTaskMap(polycrank_robot, "tool", "position")) is None  # r = 4, not 1
    assert known_task(polycrank_robot, "link3") is None and known_task("panda") is None
    assert known_task_of(panda_hand_task) is None
    # the robot-level facts hold on any of its frames
    assert known_task(polycrank_robot) is not None


def test_closed_form_omega_only_on_the_known_leaf(polycrank_task, panda_hand_task):
    X = regular_polycrank_configurations(20, seed=3)
    for leaf in (None, 3, (3,), np.array([3])):
        closed = closed_form_codistribution(polycrank_task, leaf)
        assert closed is not None
        np.testing.assert_allclose(closed.value(X)[:, 0], pc.omega(X), rtol=1e-14, atol=0)
    assert closed_form_codistribution(polycrank_task, (2,)) is None
    assert closed_form_codistribution(panda_hand_task) is None


def test_import_extjac_registers_polycrank():
    import subprocess
    import sys

    probe = "import extjac; from extjac.known_tasks import _TASKS; print(sorted(_TASKS))"
    done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=300, check=True)
    assert done.stdout.strip() == "[('polycrank', 'tool')]"


def test_a_task_is_registered_once_and_by_its_names():
    with pytest.raises(InvalidValueError, match="the task of robot 'polycrank', frame 'tool' is registered already"):
        register_task("polycrank", "tool", lambda: known_task("polycrank"))
    with pytest.raises(InvalidValueError, match="a known task needs a robot and a frame name"):
        register_task("", "tool", lambda: known_task("polycrank"))


def _panda_task(panda_hand_task: extjac.FrameTaskMap, robot: str = "panda") -> KnownTask:
    """A made-up known task of the Panda's hand: its own chart, start, region and method."""
    start = np.array(panda_hand_task.reference)
    target = panda_hand_task.value(start)
    return KnownTask(
        name="a test's Panda", robot=robot, frame="panda_hand", redundancy=1, chart="zyx",
        problems={"a": kt.Problem("a", start, target)}, default_problem="a",
        region=Region(start - 0.1, start + 0.1), region_reason="the test's box", leaf=(0,), leaf_reason="x1",
        zero_leaf=start, methods={"damped": lambda task, options: PseudoInverse(options.cond_max, damping=0.1)},
        compare_methods=("pinv", "damped"),
    )


def test_generic_code_uses_a_registered_task(monkeypatch, panda_hand_task):
    monkeypatch.setattr(kt, "_TASKS", dict(kt._TASKS))  # registered for this test only
    register_task("panda", "panda_hand", lambda: _panda_task(panda_hand_task))
    robot = panda_hand_task.robot
    assert default_chart(robot, "panda_hand") == "zyx" and default_chart(robot, "panda_link7") == "log"
    np.testing.assert_array_equal(default_start(robot, panda_hand_task), panda_hand_task.reference)
    assert "damped" in METHOD_NAMES and list(METHOD_NAMES)[:2] == ["pinv", "eq28"]
    inverse = make_inverse("damped", panda_hand_task)
    assert isinstance(inverse, PseudoInverse) and inverse.damping == 0.1
    from extjac.augmenters import plan_fit

    plan = plan_fit(panda_hand_task)
    assert plan.region_why.reason == "the test's box" and plan.codistribution.leaf == (0,)
    assert plan.leaf_why.reason == "x1" and plan.center is None and not plan.closed


def test_a_registered_task_must_be_the_one_it_is_registered_as(monkeypatch, panda_hand_task):
    monkeypatch.setattr(kt, "_TASKS", dict(kt._TASKS))
    register_task("panda", "panda_hand", lambda: _panda_task(panda_hand_task, robot="fr3"))
    with pytest.raises(InvalidValueError, match="registered for robot 'panda', frame 'panda_hand' is 'fr3'"):
        known_task("panda")


def test_a_known_task_is_frozen(polycrank_task):
    known = known_task_of(polycrank_task)
    with pytest.raises(dataclasses.FrozenInstanceError):
        known.chart = "log"  # type: ignore[misc]
    with pytest.raises(ValueError, match="read-only"):
        known.zero_leaf[0] = 1.0
    start = known.start
    start[0] = 9.0  # a copy
    np.testing.assert_array_equal(known.start, pc.PROBLEM_1.x0)
