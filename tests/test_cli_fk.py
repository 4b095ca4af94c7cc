"""``extjac fk``: the task point k(x) of a configuration, what --target takes."""

from __future__ import annotations

import json

import numpy as np
import pytest

import extjac
from extjac import polycrank as pc
from extjac.cli import main
from helpers import PANDA_FINGERS

PANDA_X = [0.1, -0.5, 0.2, -2.0, 0.1, 1.8, 0.6]


def _json(capsys, argv):
    assert main([*argv, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def _one_line_error(capsys, argv, fragment):
    assert main(argv) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("extjac: error: ") and fragment in lines[0], captured.err
    return lines[0]


def test_polycrank_problem1_matches_the_papers_closed_form(capsys):
    x0 = pc.PROBLEM_1.x0
    out = _json(capsys, ["fk", "--x", *(repr(float(v)) for v in x0)])
    assert out["robot"] == "polycrank" and out["frame"] == "tool" and out["chart"] == "zxz"
    assert out["n"] == 7 and out["m"] == 6 and out["x_is_reference"] is False
    assert np.allclose(out["target"], pc.kinematics(np.array(x0)), atol=1e-12)  # Eq. 24
    assert out["position"] == out["target"][:3] and out["angles"] == out["target"][3:]


def test_without_x_the_reference_configuration(capsys, panda_robot):
    out = _json(capsys, ["fk", "--robot", "panda", "--lock", *PANDA_FINGERS, "--frame", "panda_hand"])
    assert out["x_is_reference"] is True and np.allclose(out["x"], panda_robot.x_reference)
    task = extjac.FrameTaskMap(panda_robot, "panda_hand", out["chart"])
    assert np.allclose(out["target"], task.value(panda_robot.x_reference), atol=1e-12)


@pytest.mark.parametrize("chart", ["position", "zxz", "log"])
def test_the_chart_decides_the_angles(capsys, panda_robot, chart):
    out = _json(capsys, ["fk", "--robot", "panda", "--lock", *PANDA_FINGERS, "--frame", "panda_hand",
                         "--chart", chart, "--x", *map(str, PANDA_X)])
    task = extjac.FrameTaskMap(panda_robot, "panda_hand", chart)
    assert out["chart"] == chart and out["m"] == task.m and len(out["target"]) == task.m
    assert np.allclose(out["target"], task.value(np.array(PANDA_X)), atol=1e-12)


def test_the_text_ends_with_a_pasteable_target(capsys, panda_robot):
    argv = ["fk", "--robot", "panda", "--lock", *PANDA_FINGERS, "--frame", "panda_hand", "--chart", "zxz",
            "--x", "0.1", "-0.5", "0.2", "-2", "0.1", "1.8", "0.6"]
    assert main(argv) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].startswith("robot     panda, frame 'panda_hand', chart 'zxz' (m = 6)")
    assert lines[1].startswith("x         0.1 -0.5 0.2 -2 0.1 1.8 0.6  (given")
    target = [float(v) for v in lines[-1].split()[1:]]
    assert lines[-1].startswith("--target ") and len(target) == 6
    task = extjac.FrameTaskMap(panda_robot, "panda_hand", "zxz")
    assert np.allclose(target, task.value(np.array(PANDA_X)), atol=1e-9)  # 10 significant digits


def test_position_only_has_no_angles_line(capsys):
    assert main(["fk", "--robot", "ur5", "--frame", "tool0", "--chart", "position",
                 "--x", "0", "-1", "1.5", "-0.5", "1.2", "0.3"]) == 0
    out = capsys.readouterr().out
    assert "angles" not in out and "position  " in out and len(out.splitlines()[-1].split()) == 4


def test_expressions_are_accepted(capsys):
    out = _json(capsys, ["fk", "--x", "pi/2", "0", "0", "pi/4", "pi/3", "pi/6", "0"])
    assert np.allclose(out["x"], [np.pi / 2, 0, 0, np.pi / 4, np.pi / 3, np.pi / 6, 0])


def test_a_wrong_number_of_joints_is_one_line_and_exit_2(capsys):
    _one_line_error(capsys, ["fk", "--x", "0", "1", "2"], "x: expected 7 values, got 3")
    _one_line_error(capsys, ["fk", "--robot", "ur5", "--x", "0"] + ["0"] * 6, "x: expected 6 values, got 7")
    _one_line_error(capsys, ["fk", "--x", "0", "1", "nan", "0", "0", "0", "0"], "all values must be finite")


def test_a_frame_fixed_to_the_base_suggests_the_tip_frames(capsys):
    line = _one_line_error(capsys, ["fk", "--robot", "tiago_no_hand"], "fixed to the base")
    assert "suggested tip frames: wrist_ft_tool_link" in line and "--frame wrist_ft_tool_link" in line
    out = _json(capsys, ["fk", "--robot", "tiago_no_hand", "--frame", "wrist_ft_tool_link"])
    # the head and the wheels do not move the wrist: left out, the torso and the arm stay
    assert out["frame"] == "wrist_ft_tool_link" and out["n"] == 8 and len(out["x"]) == 8


def test_bad_robot_options_are_one_line(capsys):
    _one_line_error(capsys, ["fk", "--frame", "gripper"], "unknown frame 'gripper'")
    _one_line_error(capsys, ["fk", "--robot", "nosuchrobot"], "unknown robot 'nosuchrobot'")
    _one_line_error(capsys, ["fk", "--chart", "zxq"], "unknown chart 'zxq'")


def test_negative_joint_values_are_values(capsys, panda_robot):
    """``--x -pi/2 ...``: a word starting with a minus that reads as a number is a value."""
    x = [-np.pi / 2, -0.5, 0.2, -3 * np.pi / 4, 0.1, 1.8, -1e-3]
    argv = ["fk", "--robot", "panda", "--lock", *PANDA_FINGERS, "--frame", "panda_hand",
            "--x", "-pi/2", "-0.5", "0.2", "-3*pi/4", "0.1", "1.8", "-1e-3"]
    out = _json(capsys, argv)
    assert out["x"] == x
    expected = extjac.FrameTaskMap(panda_robot, "panda_hand", out["chart"]).value(np.array(x))
    assert np.allclose(out["target"], expected, atol=1e-12)


def test_parse_errors_are_one_line(capsys):
    line = _one_line_error(capsys, ["fk", "--x", "0", "--bogus"], "fk: unrecognized arguments: --bogus")
    assert line.endswith("(see extjac fk --help)")
    _one_line_error(capsys, ["fk", "--x", "9" * 400], "argument --x: not a number: '" + "9" * 21 + "...' "
                                                      "(400 characters; the limit is 100)")
    _one_line_error(capsys, ["fk", "--x", "-pi/0"], "argument --x: not a number: '-pi/0'")
