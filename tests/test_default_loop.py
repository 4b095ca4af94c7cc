"""The default loop of ``repeat`` (:mod:`extjac.default_loop`): placed and sized so that the
pseudo-inverse stays inside the joint limits from the start.

On talos's left arm (its floating base fixed) the default 5 cm horizontal circle takes
the pseudo-inverse outside the joint limits; the loop chosen instead keeps every joint
of the pseudo-inverse's run inside the limits Pinocchio read from the URDF. On the
Panda the default circle is kept."""

from __future__ import annotations

import numpy as np
import pytest

import extjac
from extjac.cli import main
from extjac.cyclic import repeat
from extjac.default_loop import DEFAULT_NORMAL, DEFAULT_SIZE, choose_loop, loop_path
from extjac.inverses import PseudoInverse


@pytest.fixture(scope="module")
def talos_arm():
    robot = extjac.load_robot("talos", tip="gripper_left_base_link")
    return robot, extjac.FrameTaskMap(robot, "gripper_left_base_link", "log")


def test_talos_default_circle_is_moved_inside_the_limits(talos_arm):
    robot, task = talos_arm
    x0 = task.reference
    default = repeat(task, PseudoInverse(), x0, loop_path(task, x0, "circle", DEFAULT_SIZE, 10.0, DEFAULT_NORMAL), 5)
    assert default.status.value == "outside_limits"  # what the choice is for
    choice = choose_loop(task, x0, cycles=5)
    assert choice.inside and (choice.size, choice.normal) != (DEFAULT_SIZE, DEFAULT_NORMAL)
    assert "outside the joint limits: running a" in choice.reason
    run = repeat(task, PseudoInverse(), x0, loop_path(task, x0, "circle", choice.size, 10.0, choice.normal), 5)
    q = robot.q_from_x(run.trajectory.x)
    lower, upper = robot.model.lowerPositionLimit, robot.model.upperPositionLimit
    assert np.all(q >= lower - 1e-9) and np.all(q <= upper + 1e-9)


def test_the_panda_keeps_the_default_circle():
    robot = extjac.load_robot("panda", tip="panda_hand")
    task = extjac.FrameTaskMap(robot, "panda_hand", "log")
    choice = choose_loop(task, task.reference, cycles=2)
    assert choice.inside and (choice.size, choice.normal) == (DEFAULT_SIZE, DEFAULT_NORMAL)


def test_cli_says_which_loop_it_runs_and_a_given_one_is_run_as_given(capsys):
    robot = ["--robot", "talos", "--tip", "gripper_left_base_link"]
    assert main(["repeat", *robot, "--method", "pinv", "--cycles", "2"]) == 0
    assert "extjac repeat: the default 0.05 m horizontal circle takes the pseudo-inverse outside" in \
        capsys.readouterr().err
    assert main(["repeat", *robot, "--method", "pinv", "--cycles", "2", "--radius", "0.05"]) == 3
