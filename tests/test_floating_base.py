"""Floating bases: a free-flyer or planar root joint is fixed at the reference pose unless
``free_base=True`` (which is refused); mimic and passive joints load as Pinocchio loads them."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from example_robot_data.robots_loader import ROBOTS

import extjac
from extjac.errors import RobotLoadError, UnsupportedJointError
from extjac.robot.floating import floating_base_joints

#: An arm frame of each floating-base robot: a link the URDF itself names.
ARM_FRAMES = {"talos": "gripper_left_base_link", "pr2": "r_gripper_palm_link", "romeo": "l_wrist"}
#: The URDF joint types that are one coordinate of x each (continuous: an unbounded revolute joint).
ONE_DOF = ("revolute", "continuous", "prismatic")


def _urdf_joints(path: str) -> list[ET.Element]:
    """The URDF's joints (direct children of <robot>: not a transmission's <joint>)."""
    return ET.parse(path).getroot().findall("joint")


def _urdf_chain(path: str, link: str) -> list[str]:
    """The 1-dof joints from the URDF's root link to ``link``, root first, read from the XML."""
    by_child = {j.find("child").get("link"): j for j in _urdf_joints(path)}
    chain = []
    while link in by_child:
        joint = by_child[link]
        if joint.get("type") in ONE_DOF:
            chain.append(joint.get("name"))
        link = joint.find("parent").get("link")
    return chain[::-1]


def _placement(robot: extjac.robot.Robot, frame: str, q: np.ndarray) -> np.ndarray:
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    return data.oMf[robot.frame_id(frame)].homogeneous


@pytest.fixture(scope="module", params=list(ARM_FRAMES))
def floating(request):
    """(name, arm frame, example-robot-data's own robot, extjac's whole robot, cut at the arm
    frame, cut there with root_joint locked explicitly)."""
    name = request.param
    frame = ARM_FRAMES[name]
    wrapper = ROBOTS[name](verbose=False).robot
    whole = extjac.load_robot(name)
    tipped = extjac.load_robot(wrapper, tip=frame)
    locked = extjac.load_robot(wrapper, tip=frame, lock_joints=["root_joint"])
    return name, frame, wrapper, whole, tipped, locked


def test_example_robot_data_gives_these_robots_a_free_flyer_root(floating):
    _, _, wrapper, *_ = floating
    model = wrapper.model
    jid = model.getJointId("root_joint")
    assert model.parents[jid] == 0 and model.joints[jid].shortname() == "JointModelFreeFlyer"
    assert floating_base_joints(model) == ["root_joint"]


def test_the_base_is_fixed_without_lock_joints(floating):
    _, _, _, whole, tipped, _ = floating
    assert whole.fixed_base_joints == ("root_joint",) and "root_joint" in whole.locked_joints
    assert "root_joint" not in whole.joint_names and tipped.fixed_base_joints == ("root_joint",)
    # every 1-dof joint of the URDF is a coordinate (mimic joints too: Pinocchio's parser
    # reads <mimic> only when asked), an unbounded (continuous) one stored as cos, sin in q
    joints = _urdf_joints(whole.source)
    movable = [j.get("name") for j in joints if j.get("type") in ONE_DOF]
    assert sorted(whole.joint_names) == sorted(movable)
    assert whole.nq == len(movable) + sum(j.get("type") == "continuous" for j in joints)


def test_an_arm_frame_is_a_full_pose_task_on_its_chain(floating):
    _, frame, _, whole, tipped, _ = floating
    chain = _urdf_chain(whole.source, frame)  # the URDF file example-robot-data loads
    task = extjac.FrameTaskMap(tipped, frame, "log")
    assert task.m == 6 and task.n == len(chain) >= 7
    assert tipped.joint_names == chain


def test_the_fixed_base_is_root_joint_locked_explicitly(floating):
    _, frame, wrapper, _, tipped, locked = floating
    assert locked.fixed_base_joints == () and locked.locked_joints[0] == "root_joint"
    assert (tipped.nq, tipped.nx, tipped.joint_names) == (locked.nq, locked.nx, locked.joint_names)
    np.testing.assert_allclose(tipped.q_reference, locked.q_reference, rtol=0, atol=1e-12)
    reference = _placement(tipped, frame, tipped.q_reference)
    np.testing.assert_allclose(reference, _placement(locked, frame, locked.q_reference), rtol=0, atol=1e-12)
    # and the base is where example-robot-data's reference puts it (TALOS's 1.019 m up)
    data = wrapper.model.createData()
    pin.framesForwardKinematics(wrapper.model, data, wrapper.q0)
    fid = wrapper.model.getFrameId(frame, pin.FrameType.BODY)
    np.testing.assert_allclose(reference, data.oMf[fid].homogeneous, rtol=0, atol=1e-12)


def test_free_base_is_refused_in_one_line(floating):
    name, frame, wrapper, *_ = floating
    for tip in (None, frame):
        with pytest.raises(UnsupportedJointError, match="'root_joint' is of type JointModelFreeFlyer: it is the "
                                                        "floating base") as caught:
            extjac.load_robot(wrapper, tip=tip, free_base=True, name=name)
        message = str(caught.value)
        assert "\n" not in message and f"robot {name!r}" in message and "1-dof joints" in message
        assert "fixed at the reference pose" in message
    # with the root locked there is no free base to keep
    assert extjac.load_robot(wrapper, tip=frame, lock_joints=["root_joint"], free_base=True).nx >= 7


def test_a_passive_joint_is_a_joint_as_pinocchio_loads_it():
    """TALOS's SRDF calls its gripper joints passive; Pinocchio reads no <passive_joint>."""
    robot = extjac.load_robot("talos_full")
    loader = ROBOTS["talos_full"]
    srdf = Path(robot.source).parents[1] / loader.srdf_subpath / loader.srdf_filename
    passive = [e.get("name") for e in ET.parse(srdf).getroot().iter("passive_joint")]
    assert "gripper_left_inner_double_joint" in passive
    assert set(passive) <= set(robot.joint_names) and robot.fixed_base_joints == ("root_joint",)


def test_a_tip_on_the_base_itself_is_refused():
    with pytest.raises(RobotLoadError, match="tip frame 'base_link' of 'pr2' is fixed to the base: only the "
                                             "floating base root_joint moves it"):
        extjac.load_robot("pr2", tip="base_link")


# --------------------------------------------------------------------- hand-made models

def _link(name: str) -> str:
    return (f'<link name="{name}"><inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" '
            'iyz="0"/></inertial></link>')


def _revolute(name: str, parent: str, child: str, x: float, extra: str = "") -> str:
    return (f'<joint name="{name}" type="revolute"><parent link="{parent}"/><child link="{child}"/>'
            f'<origin xyz="{x} 0 0"/><axis xyz="0 0 1"/><limit lower="-2" upper="2" effort="1" velocity="1"/>'
            f"{extra}</joint>")


def _urdf(tmp_path: Path, body: str) -> Path:
    path = tmp_path / "robot.urdf"
    path.write_text(f'<robot name="handmade">{body}</robot>')
    return path


def _planar_arm(tmp_path: Path) -> Path:
    """A planar base (world → base), then two 1 m links turning about z, a tool 1 m on."""
    links = "".join(_link(n) for n in ("world", "base", "l1", "l2", "tool"))
    return _urdf(tmp_path, links + '<joint name="base_planar" type="planar"><parent link="world"/>'
                 '<child link="base"/><axis xyz="0 0 1"/></joint>' + _revolute("j1", "base", "l1", 0.0)
                 + _revolute("j2", "l1", "l2", 1.0)
                 + '<joint name="fix" type="fixed"><parent link="l2"/><child link="tool"/>'
                 '<origin xyz="1 0 0"/></joint>')


def test_a_planar_root_is_fixed_at_the_reference(tmp_path):
    robot = extjac.load_robot(_planar_arm(tmp_path))
    assert robot.fixed_base_joints == ("base_planar",) and robot.joint_names == ["j1", "j2"]
    # the planar base at its neutral pose: the tool at (1 + cos a, sin a, 0) for j1 = 0, j2 = a
    for a in (0.0, 0.7, -1.3):
        q = robot.q_from_x(np.array([0.0, a]))
        np.testing.assert_allclose(_placement(robot, "tool", q)[:3, 3], [1 + np.cos(a), np.sin(a), 0.0],
                                   rtol=0, atol=1e-12)
    with pytest.raises(UnsupportedJointError, match="'base_planar' is of type JointModelPlanar: it is the floating"):
        extjac.load_robot(_planar_arm(tmp_path), free_base=True)


def test_a_planar_base_alone_has_nothing_to_move(tmp_path):
    path = _urdf(tmp_path, _link("world") + _link("base") + '<joint name="base_planar" type="planar">'
                 '<parent link="world"/><child link="base"/><axis xyz="0 0 1"/></joint>')
    with pytest.raises(RobotLoadError, match="nothing to move: its only joint, base_planar, is a floating base"):
        extjac.load_robot(path)


def test_a_free_flyer_past_the_root_keeps_the_error_of_today(tmp_path):
    links = "".join(_link(n) for n in ("world", "l1", "l2"))
    path = _urdf(tmp_path, links + _revolute("j1", "world", "l1", 0.0)
                 + '<joint name="hover" type="floating"><parent link="l1"/><child link="l2"/></joint>')
    with pytest.raises(UnsupportedJointError, match="'hover' is of type JointModelFreeFlyer: extjac needs a "
                                                    "fixed-base chain of 1-dof joints .*lock this joint"):
        extjac.load_robot(path)
    assert extjac.load_robot(path, lock_joints=["hover"]).joint_names == ["j1"]


def _mimic_arm(tmp_path: Path) -> Path:
    """Two 1 m links turning about z; j2 declares <mimic> of j1 (twice j1, plus 0.1)."""
    links = "".join(_link(n) for n in ("base", "l1", "l2", "tool"))
    return _urdf(tmp_path, links + _revolute("j1", "base", "l1", 0.0)
                 + _revolute("j2", "l1", "l2", 1.0, '<mimic joint="j1" multiplier="2" offset="0.1"/>')
                 + '<joint name="fix" type="fixed"><parent link="l2"/><child link="tool"/>'
                 '<origin xyz="1 0 0"/></joint>')


def test_a_mimic_joint_of_a_urdf_is_a_coordinate_of_its_own(tmp_path):
    """Pinocchio's URDF parser reads <mimic> only with mimic=True: j2 moves on its own."""
    robot = extjac.load_robot(_mimic_arm(tmp_path))
    assert robot.joint_names == ["j1", "j2"]
    q = robot.q_from_x(np.array([0.0, np.pi / 2]))  # j2 at 90 degrees, j1 not: no coupling
    np.testing.assert_allclose(_placement(robot, "tool", q)[:3, 3], [1.0, 1.0, 0.0], rtol=0, atol=1e-12)


def test_a_pinocchio_mimic_joint_is_refused_in_one_line_naming_it(tmp_path):
    model = pin.buildModelFromUrdf(str(_mimic_arm(tmp_path)), mimic=True)
    assert model.joints[model.getJointId("j2")].shortname() == "JointModelMimic"
    with pytest.raises(UnsupportedJointError, match="'j2' is of type JointModelMimic: a mimic joint") as caught:
        extjac.load_robot(model)
    assert "\n" not in str(caught.value) and "mimic=False" in str(caught.value)
    assert extjac.load_robot(model, lock_joints=["j2"]).joint_names == ["j1"]


# --------------------------------------------------------------------------------- the CLI

def _extjac(*argv: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "extjac", *argv], capture_output=True, text=True, timeout=300,
                          env=dict(os.environ))


def test_the_cli_says_it_fixed_the_base_in_one_line():
    done = _extjac("info", "--robot", "talos", "--tip", ARM_FRAMES["talos"], "--json")
    assert done.returncode == 0, done.stderr
    assert done.stderr.splitlines() == [
        "extjac info: fixed talos's floating base root_joint at the reference pose (extjac moves 1-dof joints "
        "only; --lock root_joint says the same without this line)"]
    info = json.loads(done.stdout)
    assert info["dof"] == 9 and info["task_dim"] == 6 and info["redundancy"] == 3  # torso 2 + arm 7
    assert info["locked_joints"][0] == "root_joint"


def test_the_cli_with_the_root_locked_says_nothing():
    done = _extjac("info", "--robot", "talos", "--tip", ARM_FRAMES["talos"], "--lock", "root_joint", "--json")
    assert done.returncode == 0 and done.stderr == ""
    assert json.loads(done.stdout)["dof"] == 9


def test_the_cli_refuses_free_base_in_one_line():
    done = _extjac("info", "--robot", "talos", "--tip", ARM_FRAMES["talos"], "--free-base")
    assert done.returncode == 2 and done.stdout == "" and "Traceback" not in done.stderr
    lines = done.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("extjac: error: joint 'root_joint' is of type "
                                                   "JointModelFreeFlyer: it is the floating base of robot 'talos'")


def test_a_model_pinocchio_cannot_reduce_is_one_line(capsys):
    """talos_legs's own data has a joint whose velocity bounds are inverted: fixing its base
    (a reduction) is refused by Pinocchio, and that is one line, exit 2, no traceback."""
    from extjac.cli import main

    assert main(["info", "--robot", "talos_legs"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Pinocchio cannot lock joints of this model" in err and "Traceback" not in err
