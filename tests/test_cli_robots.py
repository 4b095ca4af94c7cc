"""``extjac robots``: the names --robot accepts, their dof and suggested tip frames."""

from __future__ import annotations

import json

import pytest

import extjac
from extjac.cli import main
from extjac.cli.robots import finger_joints, is_finger_frame, tip_frames
from extjac.robot import known_robot_names

# a hand-made arm: two revolute joints, a hand, and two finger joints on the hand
ARM_WITH_FINGERS = """<robot name="gripper_arm">
  <link name="base"/><link name="link1"/><link name="hand"/><link name="left_finger"/><link name="right_finger"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="link1"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="link1"/><child link="hand"/><origin xyz="0 0 0.5"/>
    <axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="finger_a" type="prismatic"><parent link="hand"/><child link="left_finger"/><axis xyz="1 0 0"/>
    <limit lower="0" upper="0.04" effort="1" velocity="1"/></joint>
  <joint name="finger_b" type="prismatic"><parent link="hand"/><child link="right_finger"/><axis xyz="-1 0 0"/>
    <limit lower="0" upper="0.04" effort="1" velocity="1"/></joint>
</robot>
"""


def _json(capsys, argv):
    assert main(argv) == 0
    return json.loads(capsys.readouterr().out)


def test_the_default_listing_names_every_robot_without_loading(capsys):
    out = _json(capsys, ["robots", "--json"])
    names = [r["name"] for r in out["robots"]]
    assert names == known_robot_names() and out["count"] == len(names) and out["details"] is False
    by_name = {r["name"]: r for r in out["robots"]}
    assert by_name["polycrank"] == {"name": "polycrank", "source": "built-in", "base": "fixed",
                                    "description": "polycrank_description/urdf/polycrank.urdf"}
    assert by_name["panda"]["base"] == "fixed" and by_name["panda"]["source"] == "example-robot-data"
    assert by_name["talos"]["base"] == "floating" and by_name["ur5"]["description"].endswith("ur5_robot.urdf")
    assert "dof" not in by_name["panda"]  # nothing was loaded


def test_the_default_listing_as_text(capsys):
    assert main(["robots"]) == 0
    out = capsys.readouterr().out
    lines = out.splitlines()
    assert lines[0].split() == ["NAME", "BASE", "SOURCE", "DESCRIPTION"]
    assert lines[1].split()[:3] == ["polycrank", "fixed", "built-in"]
    assert f"{len(known_robot_names())} robots" in out and "extjac robots --details" in out


def test_details_of_a_few_robots(capsys):
    out = _json(capsys, ["robots", "panda", "ur5", "kinova", "xarm7", "talos", "--json"])
    assert out["details"] is True and [r["name"] for r in out["robots"]] == ["panda", "ur5", "kinova", "xarm7", "talos"]
    panda, ur5, kinova, xarm7, talos = out["robots"]
    assert panda["loaded"] and panda["dof"] == 9 and panda["tip_frames"] == ["panda_hand"]  # not the finger tips
    assert panda["finger_joints"] == ["panda_finger_joint1", "panda_finger_joint2"]
    assert ur5["dof"] == 6 and ur5["tip_frames"] == ["tool0"] and ur5["finger_joints"] == []
    assert kinova["tip_frames"] == ["j2s6s200_end_effector"]  # its fingers are fixed to the last link
    assert xarm7["dof"] == 7 and xarm7["tip_frames"] == ["link_eef"] and xarm7["reason"] is None
    # loaded with its free-flyer root fixed: the 32 one-dof joints of its URDF (legs 12, torso 2, arms 14,
    # grippers 2, head 2)
    assert talos["loaded"] and talos["dof"] == 32 and talos["base"] == "floating"
    assert talos["fixed_base_joints"] == ["root_joint"] and "left_sole_link" in talos["tip_frames"]
    assert panda["fixed_base_joints"] == [] and panda["base"] == "fixed"


def test_details_of_branching_robots(capsys):
    out = _json(capsys, ["robots", "baxter", "tiago_no_hand", "--json"])
    baxter, tiago = out["robots"]
    # Baxter's finger tips are replaced by the grippers they are mounted on; the arms
    # (8 joints) come before the head (1 joint)
    assert baxter["tip_frames"] == ["left_gripper_base_link", "right_gripper_base_link", "display"]
    assert len(baxter["finger_joints"]) == 4
    # TIAGo without hand: the arm (torso + 7 joints) first, then the head and the wheels
    assert tiago["dof"] == 12 and tiago["tip_frames"][0] == "wrist_ft_tool_link"
    assert set(tiago["tip_frames"]) == {"wrist_ft_tool_link", "xtion_rgb_optical_frame", "wheel_left_link",
                                        "wheel_right_link"}


def test_details_as_text(capsys):
    assert main(["robots", "--details", "ur5", "a1"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].split()[:3] == ["NAME", "BASE", "DOF"]
    assert lines[1].split() == ["ur5", "fixed", "6", "tool0"]
    # A1 with its base fixed: four legs of three joints, a foot each
    assert lines[2].split() == ["a1", "floating", "12", "FL_foot,", "FR_foot,", "RL_foot,", "RR_foot"]


def test_a_urdf_file_and_the_finger_heuristic(capsys, tmp_path):
    urdf = tmp_path / "gripper_arm.urdf"
    urdf.write_text(ARM_WITH_FINGERS)
    (entry,) = _json(capsys, ["robots", str(urdf), "--json"])["robots"]
    assert entry["source"] == "file" and entry["loaded"] and entry["dof"] == 4
    assert entry["tip_frames"] == ["hand"] and entry["finger_joints"] == ["finger_a", "finger_b"]
    locked = extjac.load_robot(urdf, lock_joints=["finger_a", "finger_b"])
    assert tip_frames(locked) == ["hand"] and finger_joints(locked) == []


def test_a_file_that_is_no_robot_is_one_line_and_exit_2(capsys, tmp_path):
    bad = tmp_path / "bad.urdf"
    bad.write_text('<robot name="r"><link name="a"/><joint name="j" type="revolute"></robot>')
    assert main(["robots", str(bad)]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("extjac: error: cannot load URDF")


def test_a_robot_extjac_cannot_move_is_listed_with_the_reason(capsys, tmp_path):
    """A URDF that loads but has a joint extjac cannot drive (a planar one past the root,
    where it is no floating base to fix): listed, with the reason, exit 0."""
    planar = tmp_path / "planar.urdf"
    planar.write_text('<robot name="r"><link name="a"/><link name="b"/><link name="c"/>'
                      '<joint name="i" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>'
                      '<limit lower="-1" upper="1" effort="1" velocity="1"/></joint>'
                      '<joint name="j" type="planar"><parent link="b"/><child link="c"/></joint></robot>')
    assert main(["robots", str(planar)]) == 0
    captured = capsys.readouterr()
    assert "cannot load:" in captured.out and "Traceback" not in captured.out + captured.err
    (entry,) = _json(capsys, ["robots", str(planar), "--json"])["robots"]
    assert entry["loaded"] is False and entry["reason"].startswith("cannot load:") and entry["tip_frames"] == []
    assert "JointModelPlanar" in entry["reason"] and entry["base"] is None


def test_an_unknown_name_is_one_line_and_exit_2(capsys):
    assert main(["robots", "panda", "nosuchrobot"]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("extjac: error: unknown robot 'nosuchrobot'")


def test_tip_frames_of_the_locked_panda_and_polycrank(panda_robot, polycrank_robot):
    assert tip_frames(panda_robot) == ["panda_hand_tcp"] and finger_joints(panda_robot) == []
    assert tip_frames(polycrank_robot) == ["tool"]


@pytest.mark.parametrize("name, finger", [
    ("panda_leftfinger", True), ("l_gripper_l_finger_tip", True), ("hand_index_flex_3_link", True),
    ("hand_thumb_link", True), ("hand_mrl_link", True), ("Left_pinky_anchor", True),
    ("panda_hand", False), ("tool0", False), ("spring_link", False),
    ("wrist_ft_tool_link", False),
])
def test_finger_names(name, finger):
    assert is_finger_frame(name) is finger


def test_robots_is_listed_in_the_help():
    from extjac.cli import get_parser

    text = get_parser().format_help()
    assert "robots" in text and "fk" in text


def test_parse_errors_are_one_line(capsys):
    assert main(["robots", "--detail", "--bogus"]) == 2
    captured = capsys.readouterr()
    assert captured.out == "" and captured.err == (
        "extjac: error: robots: unrecognized arguments: --bogus (see extjac robots --help)\n")
