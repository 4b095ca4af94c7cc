"""``extjac info`` on robots whose default task cannot be built, and what it adds."""

from __future__ import annotations

import json

import numpy as np
import pytest

from extjac.cli import main
from helpers import PANDA_FINGERS

#: The keys every ``info --json`` had before (tests/test_main.py relies on them).
OLD_KEYS = {"robot", "source", "dof", "nq", "joints", "lower_limits", "upper_limits", "locked_joints", "joint_map",
            "frames", "frame", "chart", "task_dim", "redundancy"}
NEW_KEYS = {"reference", "tip_frames", "finger_joints", "task_valid", "task_error", "redundancy_position",
            "redundancy_position_error", "redundancy_full", "redundancy_full_error"}


def _json(capsys, argv):
    assert main([*argv, "--json"]) == 0
    captured = capsys.readouterr()
    # nothing on stderr but the line naming the joints left out (those that move no task frame)
    assert all(line.startswith(f"extjac {argv[0]}: left out ") for line in captured.err.splitlines())
    return json.loads(captured.out)


def test_a_default_frame_fixed_to_the_base_is_described(capsys):
    """TIAGo's last frame is a laser fixed to the base: the robot is described anyway."""
    info = _json(capsys, ["info", "--robot", "tiago_no_hand"])
    assert set(info) >= OLD_KEYS | NEW_KEYS
    assert info["dof"] == 12 and info["frame"] == "rgbd_laser_link" and info["task_dim"] == 6
    assert info["task_valid"] is False and info["redundancy"] is None
    assert "fixed to the base" in info["task_error"]
    assert info["redundancy_position"] is None and info["redundancy_full"] is None
    assert "fixed to the base" in info["redundancy_position_error"]
    assert info["tip_frames"][0] == "wrist_ft_tool_link"
    assert len(info["reference"]) == 12 and len(info["lower_limits"]) == 12
    assert info["lower_limits"][-1] is None and info["upper_limits"][-1] is None  # a wheel: unbounded


def test_the_suggested_frame_then_works(capsys):
    """The head and the wheels do not move the wrist: they are left out, 8 joints stay."""
    info = _json(capsys, ["info", "--robot", "tiago_no_hand", "--frame", "wrist_ft_tool_link"])
    assert info["task_valid"] is True and info["task_error"] is None and info["redundancy"] == 8 - 6
    assert info["redundancy_position"] == 5 and info["redundancy_full"] == 2
    assert set(info["excluded_joints"]) == {"head_1_joint", "head_2_joint", "wheel_left_joint", "wheel_right_joint"}


def test_baxter_as_text(capsys):
    assert main(["info", "--robot", "baxter"]) == 0
    out = capsys.readouterr().out
    assert "dof        19" in out and "redundancy not a valid task: frame 'sonar_ring' is fixed to the base" in out
    assert "try --frame left_gripper_base_link" in out
    assert "tip frames left_gripper_base_link, right_gripper_base_link, display" in out
    assert "position m = 3: not a valid task (as above)" in out
    assert "fingers    l_gripper_l_finger_joint" in out
    assert "reference  x = " in out and "limits" in out


def test_a_task_larger_than_the_robot_is_described(capsys):
    """The double pendulum has 2 joints: no 3-D or 6-D task (r < 0)."""
    info = _json(capsys, ["info", "--robot", "double_pendulum"])
    assert info["dof"] == 2 and info["task_valid"] is False and info["redundancy"] is None
    assert "only 2 joints" in info["task_error"] and info["tip_frames"] == ["link2"]
    assert info["redundancy_position"] is None and "dimension 3" in info["redundancy_position_error"]
    assert info["redundancy_full"] is None and "dimension 6" in info["redundancy_full_error"]
    assert main(["info", "--robot", "double_pendulum", "--chart", "position"]) == 0
    out = capsys.readouterr().out
    assert "task       frame 'link2', chart 'position': m = 3" in out
    assert "redundancy not a valid task: the task has dimension 3" in out and "try --frame" not in out


def test_the_new_keys_of_a_valid_task(capsys, panda_robot):
    info = _json(capsys, ["info", "--robot", "panda", "--lock", *PANDA_FINGERS, "--frame", "panda_hand"])
    assert info["task_valid"] is True and info["redundancy"] == 1 and info["task_error"] is None
    assert np.allclose(info["reference"], panda_robot.x_reference)
    assert info["redundancy_position"] == 4 and info["redundancy_full"] == 1
    assert info["redundancy_position_error"] is None and info["redundancy_full_error"] is None
    assert info["tip_frames"] == ["panda_hand_tcp"] and info["finger_joints"] == []


def test_the_fingers_are_named_for_lock(capsys):
    """The default frame panda_hand_tcp is not moved by the fingers: they are left out (and
    named); with a frame they move (a finger) they stay, and are named for --lock."""
    info = _json(capsys, ["info", "--robot", "panda"])
    assert info["dof"] == 7 and info["excluded_joints"] == list(PANDA_FINGERS) and info["finger_joints"] == []
    info = _json(capsys, ["info", "--robot", "panda", "--frame", "panda_leftfinger", "--json"][:-1])
    assert info["dof"] == 8 and info["excluded_joints"] == ["panda_finger_joint2"]
    assert info["finger_joints"] == ["panda_finger_joint1"]


def test_the_joint_table(capsys):
    assert main(["info", "--robot", "ur5", "--frame", "tool0"]) == 0
    lines = capsys.readouterr().out.splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith("limits"))
    rows = lines[start + 1:start + 7]
    assert [r.split()[:2] for r in rows] == [[str(i), j] for i, j in enumerate(
        ["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint", "wrist_2_joint",
         "wrist_3_joint"], start=1)]
    assert all(len(r.split()) == 5 for r in rows)


def test_an_explicit_unknown_frame_is_still_an_error(capsys):
    assert main(["info", "--robot", "tiago_no_hand", "--frame", "nosuchframe"]) == 2
    captured = capsys.readouterr()
    assert captured.out == "" and "unknown frame 'nosuchframe'" in captured.err
    assert len(captured.err.strip().splitlines()) == 1


@pytest.mark.parametrize("argv, line", [
    (["info", "--frame"], "extjac: error: info: argument --frame: expected one argument (see extjac info --help)"),
    (["info", "--lock"], "extjac: error: info: argument --lock: expected at least one argument "
                         "(see extjac info --help)"),
    (["inf"], "extjac: error: argument COMMAND: invalid choice: 'inf' (choose from 'robots', 'info', 'fk', "
              "'solve', 'fit', 'reproduce', 'repeat', 'animate', 'bench') (see extjac --help)"),
])
def test_parse_errors_are_one_line(capsys, argv, line):
    assert main(argv) == 2
    captured = capsys.readouterr()
    assert captured.out == "" and captured.err == line + "\n"


def test_lock_can_be_repeated(capsys):
    argv = ["info", "--robot", "panda", "--lock", "panda_finger_joint1", "--lock", "panda_finger_joint2", "--json"]
    assert main(argv) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["dof"] == 7 and set(info["locked_joints"]) == {"panda_finger_joint1", "panda_finger_joint2"}


def test_the_backend_in_use_is_named(capsys):
    """``info`` says which implementation runs the hot paths, and why not the core."""
    from extjac import backend

    info = _json(capsys, ["info"])
    assert info["backend"] == backend.active()
    assert (info["backend_note"] is None) == backend.available()
    with backend.use("python"):
        assert _json(capsys, ["info"])["backend"] == "python"
