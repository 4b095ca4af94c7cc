"""The simulated arm: MuJoCo's model of a robot has Pinocchio's dynamics, the
computed-torque law gives the acceleration it asks for, and a fixed-rate loop closed
through the simulation keeps a repeatable design's repeatability."""

from __future__ import annotations

import subprocess
import sys
import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin
import pytest

mujoco = pytest.importorskip("mujoco")

import extjac  # noqa: E402
from extjac.bench.run import fitted_panda_map  # noqa: E402
from extjac.controller import Controller, ControllerOptions, Posture  # noqa: E402
from extjac.errors import InvalidValueError, SimulationError, UnknownFrameError  # noqa: E402
from extjac.inverses import ExtendedJacobian, PseudoInverse  # noqa: E402
from extjac.paths import CirclePath  # noqa: E402
from extjac.sim import MujocoArm, computed_torque, run_simulated_loop  # noqa: E402
from extjac.task_maps import FrameTaskMap  # noqa: E402

#: Relative agreement of two double-precision evaluations of the same rigid-body terms
#: (each a few hundred flops from the same inertias: round-off is ~1e-15).
AGREE = 1e-8
RATE, PERIOD, LOOPS = 1000, 1.0, 10
TICKS = int(RATE * PERIOD)

#: A small tree with what the Panda lacks: a continuous joint on a skew axis, a
#: prismatic joint, two branches, rotated joint origins and full inertia tensors off
#: the joints' frames.
TREE_URDF = """<robot name="tree">
  <link name="base"/>
  <link name="a"><inertial><origin xyz="0.01 0.02 0.1" rpy="0.3 -0.2 0.5"/><mass value="2.0"/>
    <inertia ixx="0.02" ixy="0.001" ixz="-0.002" iyy="0.03" iyz="0.0015" izz="0.015"/></inertial></link>
  <link name="b"><inertial><origin xyz="0 0.05 0.02" rpy="0 0.4 0"/><mass value="0.7"/>
    <inertia ixx="0.004" ixy="0" ixz="0.0003" iyy="0.005" iyz="0" izz="0.003"/></inertial></link>
  <link name="c"><inertial><origin xyz="0.08 0 0" rpy="0.1 0 0.2"/><mass value="1.1"/>
    <inertia ixx="0.006" ixy="-0.0004" ixz="0" iyy="0.009" iyz="0.0002" izz="0.007"/></inertial></link>
  <link name="d"><inertial><origin xyz="0 0 0.04"/><mass value="0.4"/>
    <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.0005"/></inertial></link>
  <link name="tool"/>
  <joint name="spin" type="continuous"><parent link="base"/><child link="a"/>
    <origin xyz="0 0 0.1" rpy="0.2 0.1 0"/><axis xyz="0.36 0.48 0.8"/></joint>
  <joint name="slide" type="prismatic"><parent link="a"/><child link="b"/>
    <origin xyz="0.1 0 0.2" rpy="0 0 0.7"/><axis xyz="0 1 0"/>
    <limit lower="-0.2" upper="0.2" effort="10" velocity="1"/></joint>
  <joint name="elbow" type="revolute"><parent link="a"/><child link="c"/>
    <origin xyz="-0.1 0 0.2" rpy="1.2 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-2" upper="2" effort="10" velocity="1"/></joint>
  <joint name="wrist" type="revolute"><parent link="c"/><child link="d"/>
    <origin xyz="0.15 0 0" rpy="0 -0.6 0"/><axis xyz="0 0 1"/>
    <limit lower="-2" upper="2" effort="10" velocity="1"/></joint>
  <joint name="tool_joint" type="fixed"><parent link="d"/><child link="tool"/>
    <origin xyz="0 0.03 0.06" rpy="0.4 0.3 0.2"/></joint>
</robot>
"""


@pytest.fixture(scope="module")
def panda():
    return extjac.load_robot("panda", tip="panda_hand")


@pytest.fixture(scope="module")
def tree(tmp_path_factory):
    path = tmp_path_factory.mktemp("tree") / "tree.urdf"
    path.write_text(TREE_URDF)
    return extjac.load_robot(str(path))


def _relative(a, b):
    return float(np.linalg.norm(np.asarray(a) - b) / np.linalg.norm(b))


def _configurations(robot, count, seed):
    """Seeded configurations x inside the limits (unbounded joints over ±π) and velocities."""
    rng = np.random.default_rng(seed)
    low = np.maximum(robot.lower_limits, -np.pi)
    high = np.minimum(robot.upper_limits, np.pi)
    return rng.uniform(low, high, (count, robot.nx)), rng.normal(0.0, 1.0, (count, robot.nx))


@pytest.mark.parametrize("name,frame", [("panda", "panda_hand"), ("tree", "tool")])
def test_the_arm_has_pinocchios_mass_matrix_bias_gravity_and_frames(request, name, frame):
    robot = request.getfixturevalue(name)
    arm = MujocoArm(robot, frames=[frame])
    model, data = robot.model, robot.model.createData()
    worst = {"M": 0.0, "bias": 0.0, "gravity": 0.0, "position": 0.0, "rotation": 0.0}
    for x, v in zip(*_configurations(robot, 8, seed=3), strict=True):
        q = robot.q_from_x(x)
        arm.reset(q, v)
        mass, bias = arm.dynamics()
        crba = pin.crba(model, data, q)
        crba = np.triu(crba) + np.triu(crba, 1).T  # Pinocchio fills the upper triangle
        worst["M"] = max(worst["M"], _relative(mass, crba))
        worst["bias"] = max(worst["bias"], _relative(bias, pin.rnea(model, data, q, v, np.zeros(robot.nx))))
        arm.reset(q)
        worst["gravity"] = max(worst["gravity"], _relative(arm.dynamics()[1],
                                                           pin.computeGeneralizedGravity(model, data, q)))
        pin.framesForwardKinematics(model, data, q)
        pose = data.oMf[robot.frame_id(frame)]
        position, rotation = arm.frame_pose(frame)
        worst["position"] = max(worst["position"], float(np.linalg.norm(position - pose.translation)))
        worst["rotation"] = max(worst["rotation"], float(np.linalg.norm(rotation - pose.rotation)))
    print(name, {k: f"{w:.1e}" for k, w in worst.items()})
    assert max(worst.values()) <= AGREE, worst  # positions in m against ~1 m: relative too


def _panda_through_mujocos_urdf_compiler(robot):
    """MuJoCo's own URDF import of the Panda's file: meshes dropped, the locked fingers
    made fixed where the loaded model locked them (read off its frames)."""
    root = ET.parse(robot.source).getroot()
    for link in root.iter("link"):
        for tag in ("visual", "collision"):
            for element in link.findall(tag):
                link.remove(element)
    model = robot.model
    hand = model.frames[model.getFrameId("panda_hand")].placement
    for joint in root.findall("joint"):
        if joint.get("name") in robot.locked_joints:
            child = model.frames[model.getFrameId(joint.find("child").get("link"))].placement
            offset = (hand.inverse() * child).translation
            joint.set("type", "fixed")
            joint.find("origin").set("xyz", " ".join(repr(float(c)) for c in offset))
    ET.SubElement(ET.SubElement(root, "mujoco"), "compiler", fusestatic="false", discardvisual="true")
    return mujoco.MjModel.from_xml_string(ET.tostring(root, encoding="unicode"))


def test_mujocos_urdf_compiler_reads_the_same_panda(panda):
    """The MJCF comes from Pinocchio's model; MuJoCo's URDF parser reads the file itself:
    the same inertias, the same dynamics (damping, which MuJoCo reads, enters neither)."""
    other = _panda_through_mujocos_urdf_compiler(panda)
    other_data = mujoco.MjData(other)
    arm = MujocoArm(panda)
    for x, v in zip(*_configurations(panda, 5, seed=4), strict=True):
        other_data.qpos[:], other_data.qvel[:] = x, v
        mujoco.mj_forward(other, other_data)
        full = np.zeros((7, 7))
        mujoco.mj_fullM(other, other_data, full)
        arm.reset(panda.q_from_x(x), v)
        mass, bias = arm.dynamics()
        assert _relative(mass, full) <= AGREE and _relative(bias, other_data.qfrc_bias) <= AGREE


def test_the_computed_torque_gives_the_acceleration_it_asks_for(tree):
    """MuJoCo's forward dynamics under τ: q̈ = M⁻¹(τ − b) = q̈_d + Kp e + Kd ė."""
    arm = MujocoArm(tree)
    rng = np.random.default_rng(5)
    (x,), (v,) = _configurations(tree, 1, seed=6)
    arm.reset(tree.q_from_x(x), v)
    q_d, dq_d, ddq_d = arm.data.qpos + rng.normal(0, 0.1, 4), rng.normal(0, 1, 4), rng.normal(0, 5, 4)
    kp, kd = np.array([400.0, 300.0, 200.0, 100.0]), 40.0
    arm.data.qfrc_applied[:] = computed_torque(arm.model, arm.data, q_d, dq_d, ddq_d, kp, kd)
    mujoco.mj_forward(arm.model, arm.data)
    wanted = ddq_d + kp * (q_d - arm.data.qpos) + kd * (dq_d - arm.data.qvel)
    assert _relative(arm.data.qacc, wanted) <= AGREE


def test_an_unbounded_joint_is_its_angle(tree):
    arm = MujocoArm(tree)
    x = np.array([3.0, 0.1, -0.5, 0.7])
    q = tree.q_from_x(x)  # the continuous joint as (cos, sin)
    assert q.size == 5
    np.testing.assert_allclose(arm.qpos_of(q), x, rtol=0, atol=1e-15)


@pytest.fixture(scope="module")
def loops(panda):
    """The Panda hand's 5 cm circle, 1 s a loop at 1 kHz, closed through the simulated
    arm: the fitted design for 10 loops, pinv and posture for 3 (their loop-to-loop
    differences settle within two loops)."""
    task = FrameTaskMap(panda, "panda_hand", "zxz")
    x0 = task.reference
    path = CirclePath(task.value(x0), 0.05, PERIOD, (0, 0, 1))
    targets, _ = path.sample(np.arange(1, LOOPS * TICKS + 1) / RATE)
    designs = {"fitted": (ExtendedJacobian(fitted_panda_map(panda, points=1 << 12)[0]), LOOPS),
               "pinv": (PseudoInverse(), 3), "posture": (Posture(), 3)}
    runs = {}
    for name, (design, count) in designs.items():
        controller = Controller(task, design, ControllerOptions(rate=float(RATE)), x0)
        runs[name] = run_simulated_loop(controller, targets[: count * TICKS], TICKS, kp=400.0, kd=40.0)
        print(name, "loop-to-loop", " ".join(f"{d:.1e}" for d in runs[name].loop_differences),
              "tracking", " ".join(f"{e:.1e}" for e in runs[name].tracking_error))
    return runs


def test_the_fitted_designs_simulated_joints_come_back_loop_after_loop(loops):
    fitted = loops["fitted"]
    assert fitted.q_ends.shape == (LOOPS + 1, 7)
    assert fitted.loop_differences[-1] <= 1e-5


def test_the_simulated_arm_follows_the_command(loops):
    """A still arm would come back too: the arm tracks what it is sent, to within one
    tick's motion (below 1e-3 rad at the hand's 0.31 m/s), after the start's transient."""
    for run in loops.values():
        assert np.all(run.tracking_error[1:] <= 1e-3)


def test_pinv_drifts_in_simulation_and_posture_comes_back(loops):
    fitted, pinv, posture = (loops[k].loop_differences[-1] for k in ("fitted", "pinv", "posture"))
    assert pinv > 1e-2 and pinv > 1e3 * fitted  # the pseudo-inverse drifts ~5e-2 rad a loop
    assert posture <= 1e-5


def test_importing_extjac_does_not_import_mujoco():
    code = "import sys, extjac, extjac.sim; sys.exit('mujoco' in sys.modules)"
    assert subprocess.run([sys.executable, "-c", code], capture_output=True).returncode == 0


def test_without_mujoco_the_arm_says_which_extra(panda, monkeypatch):
    monkeypatch.setitem(sys.modules, "mujoco", None)  # import mujoco now raises ImportError
    with pytest.raises(SimulationError, match=r"needs MuJoCo: install extjac\[sim\]"):
        MujocoArm(panda)


def test_a_screw_joint_has_no_mujoco_counterpart():
    model = pin.Model()
    joint = model.addJoint(0, pin.JointModelHZ(0.01), pin.SE3.Identity(), "screw")
    model.appendBodyToJoint(joint, pin.Inertia.FromBox(1.0, 0.1, 0.1, 0.1), pin.SE3.Identity())
    model.addBodyFrame("nut", joint, pin.SE3.Identity(), 0)
    with pytest.raises(SimulationError, match=r"joint 'screw' \(JointModelHZ\) has no MuJoCo counterpart"):
        MujocoArm(extjac.load_robot(model))


def test_the_loop_refuses_what_does_not_fit(panda):
    task = FrameTaskMap(panda, "panda_hand", "zxz")
    controller = Controller(task, PseudoInverse(), ControllerOptions(rate=500.0))
    targets = np.repeat(task.value(task.reference)[None, :], 4, axis=0)
    with pytest.raises(InvalidValueError, match=r"whole loops of 3 ticks, got 4 targets"):
        run_simulated_loop(controller, targets, 3)
    with pytest.raises(InvalidValueError, match=r"the arm steps 0.001 s, the controller ticks every 0.002 s"):
        run_simulated_loop(controller, targets, 2, arm=MujocoArm(panda))
    arm = MujocoArm(panda)
    with pytest.raises(InvalidValueError, match=r"kd must be finite and at least 0 \(one number or 7\), got -1"):
        computed_torque(arm.model, arm.data, np.zeros(7), np.zeros(7), np.zeros(7), 400.0, -1.0)
    with pytest.raises(UnknownFrameError, match=r"panda_link9"):
        MujocoArm(panda).frame_pose("panda_link9")
