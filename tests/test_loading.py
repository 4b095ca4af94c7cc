"""Loading any robot: duplicate names, cutting at a tip, names close to known ones,
and a reference configuration inside the joint limits."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import extjac
from extjac.cli import main
from extjac.errors import RobotLoadError, UnknownFrameError, UnknownJointError, UnknownRobotError
from extjac.robot import FRAME_TYPE_PREFERENCE, find_frame, reference_inside_limits
from extjac.robot.loading import chain_joints, close_robot_names


def _revolute(name: str, parent: str, child: str, xyz: str, axis: str, lower: float = -3, upper: float = 3,
              kind: str = "revolute") -> str:
    return (f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
            f'<origin xyz="{xyz}"/><axis xyz="{axis}"/>'
            f'<limit lower="{lower}" upper="{upper}" effort="1" velocity="1"/></joint>')


def _link(name: str) -> str:
    return (f'<link name="{name}"><inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" '
            'iyz="0" izz="0.01"/></inertial></link>')


#: A joint and a link both called gripperStator (and a fixed joint and a link both called "tip").
_DUPLICATES = (
    '<robot name="dup">' + "".join(_link(n) for n in ("base", "l1", "l2", "gripperStator", "tip"))
    + _revolute("j1", "base", "l1", "0 0 0.1", "0 0 1")
    + _revolute("j2", "l1", "l2", "0 0 0.2", "0 1 0")
    + _revolute("gripperStator", "l2", "gripperStator", "0.3 0 0", "0 1 0")
    + '<joint name="tip" type="fixed"><parent link="gripperStator"/><child link="tip"/><origin xyz="0.2 0 0"/>'
    + "</joint></robot>"
)


@pytest.fixture(scope="module")
def duplicates(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("dup") / "dup.urdf"
    path.write_text(_DUPLICATES)
    return path


# ----------------------------------------------------------------------------- duplicate names


def test_a_joint_and_a_link_of_the_same_name(duplicates):
    robot = extjac.load_robot(duplicates)
    assert robot.nx == 3 and robot.frame_names.count("gripperStator") == 2
    fid = robot.frame_id("gripperStator")
    frame = robot.model.frames[fid]
    assert frame.type == pin.FrameType.BODY and frame.parentJoint == robot.model.getJointId("gripperStator")
    assert robot.model.frames[robot.frame_id("tip")].type == pin.FrameType.BODY
    assert extjac.FrameTaskMap(robot, "gripperStator", "position").m == 3


def test_locking_the_joint_of_a_duplicated_name(duplicates):
    full = extjac.load_robot(duplicates)
    robot = extjac.load_robot(duplicates, lock_joints=["gripperStator"])
    assert robot.joint_names == ["j1", "j2"] and robot.locked_joints == ("gripperStator",)
    assert robot.frame_names.count("gripperStator") == 2  # the names are given back after the reduction
    assert robot.model.frames[robot.frame_id("gripperStator")].type == pin.FrameType.BODY
    x = np.array([0.3, -0.2])
    placements = []
    for r, xr in ((robot, x), (full, np.append(x, 0.0))):
        data = r.model.createData()
        pin.framesForwardKinematics(r.model, data, r.q_from_x(xr))
        placements.append(data.oMf[r.frame_id("tip")].homogeneous)
    assert np.allclose(placements[0], placements[1], atol=1e-14)


def test_locking_does_not_rename_the_callers_model(duplicates):
    model = pin.buildModelFromUrdf(str(duplicates))
    before = [f.name for f in model.frames]
    robot = extjac.load_robot(model, lock_joints=["j1"])
    assert [f.name for f in model.frames] == before and robot.nx == 2


def test_find_frame_prefers_the_link():
    assert FRAME_TYPE_PREFERENCE[0] == "BODY"
    model = pin.Model()
    jid = model.addJoint(0, pin.JointModelRZ(), pin.SE3.Identity(), "a")
    model.addJointFrame(jid, 0)
    model.addFrame(pin.Frame("a", jid, 1, pin.SE3.Identity(), pin.FrameType.OP_FRAME))
    model.addFrame(pin.Frame("a", jid, 1, pin.SE3.Identity(), pin.FrameType.BODY))
    ids = [i for i, f in enumerate(model.frames) if f.name == "a"]
    assert find_frame(model, "a") == ids[2]
    assert find_frame(model, "nothing") is None


def test_so100_with_its_root_locked():
    robot = extjac.load_robot("so100", lock_joints=["root_joint"])
    assert robot.nx == 6 and "gripper" in robot.joint_names
    frame = robot.model.frames[robot.frame_id("gripper")]  # the link, carried by wrist_roll
    assert frame.type == pin.FrameType.BODY and robot.model.names[frame.parentJoint] == "wrist_roll"
    assert robot.visual_model.ngeoms > 0


def test_so100_from_the_command_line(capsys):
    assert main(["info", "--robot", "so100", "--lock", "root_joint", "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["dof"] == 6 and info["locked_joints"] == ["root_joint"]


# ------------------------------------------------------------------------------------------ tip


@pytest.fixture(scope="module")
def baxter_left():
    return extjac.load_robot("baxter", tip="left_gripper")


def test_baxter_left_arm(baxter_left):
    robot = baxter_left
    assert robot.nx == 7 and robot.joint_names == ["left_s0", "left_s1", "left_e0", "left_e1", "left_w0",
                                                   "left_w1", "left_w2"]
    assert robot.tip == "left_gripper" and robot.default_frame == "left_gripper"
    assert "head_pan" in robot.locked_joints and "right_w2" in robot.locked_joints
    assert len(robot.locked_joints) == 19 - 7
    task = extjac.FrameTaskMap(robot)
    assert task.frame == "left_gripper" and task.redundancy == 1
    # the cut robot places the hand where the whole robot does, the rest at the reference
    full = extjac.load_robot("baxter")
    x = robot.x_reference + np.linspace(-0.2, 0.2, 7)
    q_full = np.array(full.q_reference)
    for name, value in zip(robot.joint_names, x, strict=True):
        q_full[full.model.joints[full.model.getJointId(name)].idx_q] = value
    whole = extjac.FrameTaskMap(full, "left_gripper", "position").value(full.x_from_q(q_full))
    assert np.allclose(extjac.FrameTaskMap(robot, chart="position").value(x), whole, atol=1e-12)


def test_tiago_arm():
    with_torso = extjac.load_robot("tiago", tip="arm_tool_link")
    assert with_torso.nx == 8 and with_torso.joint_names[0] == "torso_lift_joint"
    arm = extjac.load_robot("tiago", tip="arm_tool_link", lock_joints=["torso_lift_joint"])
    assert arm.joint_names == [f"arm_{i}_joint" for i in range(1, 8)]
    assert arm.locked_joints[0] == "torso_lift_joint" and "wheel_left_joint" in arm.locked_joints
    assert extjac.FrameTaskMap(arm).redundancy == 1


def test_chain_joints(duplicates):
    model = pin.buildModelFromUrdf(str(duplicates))
    assert chain_joints(model, "tip") == ["j1", "j2", "gripperStator"]
    assert chain_joints(model, "l2") == ["j1", "j2"]
    robot = extjac.load_robot(duplicates, tip="l2")
    assert robot.joint_names == ["j1", "j2"] and robot.locked_joints == ("gripperStator",)


def test_unknown_tip_lists_the_frames():
    with pytest.raises(UnknownFrameError, match="unknown frame 'left_hand_tool' of robot 'baxter'") as err:
        extjac.load_robot("baxter", tip="left_hand_tool")
    assert "left_gripper" in err.value.frames


def test_tip_fixed_to_the_base_and_nothing_to_move(duplicates):
    with pytest.raises(RobotLoadError, match="tip frame 'base' of 'dup' is fixed to the base"):
        extjac.load_robot(duplicates, tip="base")
    with pytest.raises(RobotLoadError, match="'dup' has nothing to move: locking all 3 of its joints leaves 0"):
        extjac.load_robot(duplicates, lock_joints=["j1", "j2", "gripperStator"])
    with pytest.raises(RobotLoadError, match="locking all 3 of its joints leaves 0"):
        extjac.load_robot(duplicates, tip="tip", lock_joints=["j1", "j2", "gripperStator"])
    with pytest.raises(UnknownJointError, match="unknown joint 'j9'"):
        extjac.load_robot(duplicates, tip="tip", lock_joints=["j9"])


def test_a_urdf_without_joints(tmp_path):
    path = tmp_path / "still.urdf"
    path.write_text('<robot name="still"><link name="a"/></robot>')
    with pytest.raises(RobotLoadError, match="still.urdf: has no movable joint .*a robot needs at least one"):
        extjac.load_robot(path)


def test_a_model_without_joints():
    with pytest.raises(RobotLoadError, match="robot 'empty' has nothing to move: it has no joints"):
        extjac.load_robot(pin.Model(), name="empty")


def test_tip_from_the_command_line(capsys):
    assert main(["info", "--robot", "baxter", "--tip", "left_gripper", "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["dof"] == 7 and info["frame"] == "left_gripper" and info["redundancy"] == 1
    assert main(["info", "--robot", "baxter", "--tip", "left_gripper", "--frame", "left_wrist", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["frame"] == "left_wrist"
    assert main(["info", "--robot", "tiago", "--tip", "arm_tool_link", "--lock", "torso_lift_joint", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["dof"] == 7
    assert main(["info", "--robot", "baxter", "--tip", "nowhere"]) == 2
    assert "unknown frame 'nowhere'" in capsys.readouterr().err


# ----------------------------------------------------------------------------- unknown names


def test_unknown_robot_suggests_close_names(capsys):
    with pytest.raises(UnknownRobotError) as err:
        extjac.load_robot("xarm")
    message = str(err.value)
    assert "unknown robot 'xarm': did you mean 'xarm7'?" in message
    assert "`extjac robots` lists them all" in message and "more)" not in message
    assert err.value.close == ["xarm7"]
    assert close_robot_names("PNDA") == ["panda"] and close_robot_names("nosuchrobot") == []
    assert main(["info", "--robot", "polycrunk"]) == 2
    assert "did you mean 'polycrank'?" in capsys.readouterr().err


# ------------------------------------------------------------- the reference inside the limits


def test_kinova_reference_is_turned_inside_its_limits():
    import example_robot_data

    kinova = extjac.load_robot("kinova")
    assert kinova.reference_adjusted == ("j2s6s200_joint_3",)
    assert np.array_equal(kinova.q_reference, example_robot_data.load("kinova").q0)  # kept as given
    assert kinova.joint_limits.contains(kinova.x_reference)
    given = kinova.x_from_q(kinova.q_reference)
    assert np.allclose(kinova.x_reference - given, [0, 0, 2 * np.pi, 0, 0, 0], atol=1e-12)  # the same posture
    assert extjac.load_robot("panda").reference_adjusted == ()


def test_the_rule_for_joints_outside_their_limits(tmp_path):
    links = "".join(_link(f"l{i}") for i in range(7))
    joints = (_revolute("inside", "l0", "l1", "0 0 0.1", "0 0 1", -1, 1)
              + _revolute("turned_up", "l1", "l2", "0 0 0.1", "0 1 0", 6.0, 7.0)
              + _revolute("turned_down", "l2", "l3", "0 0 0.1", "0 1 0", -7.0, -6.0)
              + _revolute("middle", "l3", "l4", "0 0 0.1", "0 1 0", 0.5, 1.0)
              + _revolute("slide", "l4", "l5", "0 0 0.1", "1 0 0", 0.1, 0.3, kind="prismatic")
              + '<joint name="spin" type="continuous"><parent link="l5"/><child link="l6"/>'
                '<origin xyz="0 0 0.1"/><axis xyz="0 0 1"/></joint>')
    path = tmp_path / "limits.urdf"
    path.write_text(f'<robot name="limits">{links}{joints}</robot>')
    robot = extjac.load_robot(path)
    assert robot.reference_adjusted == ("turned_up", "turned_down", "middle", "slide")
    assert np.allclose(robot.x_reference, [0, 2 * np.pi, -2 * np.pi, 0.75, 0.2, 0], atol=1e-12)
    assert np.array_equal(robot.q_reference, pin.neutral(robot.model))
    assert robot.joint_limits.contains(robot.x_reference)
    q, moved = reference_inside_limits(robot.model, robot.q_reference)
    assert moved == robot.reference_adjusted and np.allclose(robot.x_from_q(q), robot.x_reference)


def test_fit_around_the_kinova_reference(tmp_path, capsys):
    out = tmp_path / "kinova.json"
    assert main(["fit", "--robot", "kinova", "--chart", "position", "--degree", "1", "--points", "256",
                 "--out", str(out), "--json"]) == 0
    assert out.is_file()


def test_lock_joints_accepts_any_sequence_of_names(duplicates):
    for lock in (("j1",), ["j1"], (n for n in ["j1"])):
        assert extjac.load_robot(duplicates, lock_joints=lock).joint_names == ["j2", "gripperStator"]
    with pytest.raises(extjac.errors.InvalidValueError, match="lock_joints must be a list of names, got None"):
        extjac.load_robot(duplicates, lock_joints=None)
