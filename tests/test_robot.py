"""Robot loading: POLYCRANK, example-robot-data, URDF files, Pinocchio models; JointMap."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yourdfpy

import extjac
from extjac import polycrank as pc
from extjac.errors import (
    InvalidValueError,
    RobotLoadError,
    ShapeError,
    UnknownJointError,
    UnknownRobotError,
    UnsupportedJointError,
    URDFError,
)
from extjac.robot import JointMap, polycrank_urdf_path
from helpers import regular_polycrank_configurations

# ----------------------------------------------------------------------------- POLYCRANK


def test_polycrank_loads_with_the_absolute_angle_map(polycrank_robot):
    r = polycrank_robot
    assert r.name == "polycrank"
    assert r.nx == 7 and r.nq == 7
    assert r.joint_names == [f"joint{i}" for i in range(1, 8)]
    assert np.array_equal(r.joint_map.matrix, pc.T)
    assert not r.joint_map.is_identity
    assert "tool" in r.frame_names and r.default_frame == "tool"
    assert r.visual_model.ngeoms > 0 and r.collision_model.ngeoms > 0
    assert np.all(r.lower_limits <= -2 * np.pi + 1e-9) and np.all(r.upper_limits >= 2 * np.pi - 1e-9)


def test_coordinate_changes_round_trip(polycrank_robot):
    x = regular_polycrank_configurations(50, seed=1)
    q = polycrank_robot.q_from_x(x)
    assert np.allclose(q, np.linalg.solve(pc.T, x.T).T, atol=1e-14)
    assert np.allclose(polycrank_robot.x_from_q(q), x, atol=1e-14)
    assert polycrank_robot.q_from_x(x[0]).shape == (7,)


def test_yourdfpy_gives_the_same_tool_placement(polycrank_robot):
    path = polycrank_urdf_path()
    urdf = yourdfpy.URDF.load(str(path), load_meshes=False, build_collision_scene_graph=False)
    assert urdf.validate()
    assert urdf.actuated_joint_names == polycrank_robot.joint_names
    model = polycrank_robot.model
    data = model.createData()
    fid = model.getFrameId("tool")
    for x in regular_polycrank_configurations(60, seed=2):
        q = polycrank_robot.q_from_x(x)
        urdf.update_cfg(q)
        T_yourdfpy = urdf.get_transform("tool", urdf.base_link)
        pin.framesForwardKinematics(model, data, q)
        T_pin = data.oMf[fid].homogeneous
        assert np.max(np.abs(T_yourdfpy - T_pin)) <= 1e-12


def test_polycrank_urdf_has_inertias_and_primitive_geometry():
    urdf = yourdfpy.URDF.load(str(polycrank_urdf_path()), load_meshes=False)
    moving = [f"link{i}" for i in range(1, 8)]
    for name in moving:
        link = urdf.link_map[name]
        assert link.inertial is not None and link.inertial.mass > 0
        assert link.visuals and link.collisions
        for v in link.visuals:
            g = v.geometry
            assert g.mesh is None and (g.box or g.cylinder or g.sphere)
    column = urdf.link_map["base_link"].visuals[0].geometry.cylinder
    assert column is not None and column.length > 0.9 * pc.L3


def test_polycrank_description_is_found_from_any_directory(tmp_path):
    code = "import extjac; print(extjac.robot.polycrank_urdf_path()); print(extjac.load_robot('polycrank').nx)"
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    out = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, env=env, capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    path, nx = out.stdout.split()
    assert Path(path).is_file() and nx == "7"


# ------------------------------------------------------------------ example-robot-data


def test_panda_with_locked_fingers(panda_robot):
    assert panda_robot.nx == 7
    assert panda_robot.locked_joints == ("panda_finger_joint1", "panda_finger_joint2")
    assert all("finger" not in n for n in panda_robot.joint_names)
    assert "panda_hand" in panda_robot.frame_names
    assert panda_robot.visual_model.ngeoms > 0
    assert panda_robot.joint_map.is_identity


def test_panda_without_locking_keeps_the_fingers():
    robot = extjac.load_robot("panda")
    assert robot.nx == 9


def test_unbounded_joints_use_the_angle_as_coordinate():
    kinova = extjac.load_robot("kinova")  # three unbounded revolute joints: nq = 9, nv = 6
    assert kinova.nx == 6 and kinova.nq == 9
    x = np.random.default_rng(3).uniform(-3, 3, size=(20, 6))
    q = kinova.q_from_x(x)
    for qi, xi in zip(q, x, strict=True):
        assert np.allclose(pin.difference(kinova.model, pin.neutral(kinova.model), qi), xi, atol=1e-12)
    assert np.allclose(kinova.x_from_q(q), x, atol=1e-12)


def test_a_free_base_kept_free_is_refused_clearly():
    with pytest.raises(UnsupportedJointError, match="root_joint.*FreeFlyer: it is the floating base"):
        extjac.load_robot("talos", free_base=True)


# ---------------------------------------------------------------- URDF files and models


def test_load_from_urdf_path(tmp_path):
    robot = extjac.load_robot(str(polycrank_urdf_path()))
    assert robot.nx == 7 and robot.joint_map.is_identity  # a plain URDF knows no x = T q
    assert robot.name == "polycrank"


def test_load_from_urdf_with_package_meshes():
    import example_robot_data

    panda = extjac.load_robot("panda")
    # The same URDF by path, with package:// meshes resolved through package_dirs.
    robot = extjac.load_robot(panda.source, package_dirs=list(panda.package_dirs))
    assert robot.nx == 9 and robot.visual_model.ngeoms == panda.visual_model.ngeoms
    assert example_robot_data is not None


def test_load_from_pinocchio_model_and_robot_wrapper(polycrank_robot):
    model = polycrank_robot.model
    r1 = extjac.load_robot(pin.RobotWrapper(model, visual_model=polycrank_robot.visual_model))
    assert r1.nx == 7 and r1.visual_model.ngeoms == polycrank_robot.visual_model.ngeoms
    wrapper = pin.RobotWrapper(model, polycrank_robot.collision_model, polycrank_robot.visual_model)
    r2 = extjac.load_robot(wrapper, joint_map=polycrank_robot.joint_map)
    assert r2.collision_model.ngeoms == polycrank_robot.collision_model.ngeoms
    assert np.array_equal(r2.joint_map.matrix, pc.T)


# --------------------------------------------------------------------------- bad input


def test_unknown_robot_name_lists_accepted_forms():
    with pytest.raises(UnknownRobotError) as err:
        extjac.load_robot("polycrankk")
    msg = str(err.value)
    assert "'polycrankk'" in msg and "example-robot-data" in msg and "panda" in msg and ".urdf" in msg


def test_missing_urdf_names_the_file(tmp_path):
    path = tmp_path / "nothing.urdf"
    with pytest.raises(URDFError, match="nothing.urdf: file not found"):
        extjac.load_robot(str(path))


def test_malformed_urdf_names_file_and_parser_message(tmp_path):
    path = tmp_path / "broken.urdf"
    path.write_text('<robot name="r"><link name="a"></robot>')
    with pytest.raises(URDFError) as err:
        extjac.load_robot(path)
    assert str(path) in str(err.value) and "malformed XML" in str(err.value) and "line 1" in str(err.value)


def test_joint_to_missing_link(tmp_path):
    path = tmp_path / "dangling.urdf"
    path.write_text(
        '<robot name="r"><link name="a"/><joint name="j" type="revolute"><parent link="a"/>'
        '<child link="b"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/>'
        "</joint></robot>"
    )
    with pytest.raises(URDFError, match="joint 'j' refers to child link 'b'"):
        extjac.load_robot(path)


def test_missing_mesh_is_reported_with_the_search_path(tmp_path):
    path = tmp_path / "meshy.urdf"
    path.write_text(
        '<robot name="r"><link name="a"><visual><geometry><mesh filename="package://nopkg/m.stl"/>'
        "</geometry></visual></link></robot>"
    )
    with pytest.raises(URDFError, match="package://nopkg/m.stl could not be found.*searched"):
        extjac.load_robot(path)


def test_not_a_robot_file(tmp_path):
    path = tmp_path / "other.urdf"
    path.write_text("<html></html>")
    with pytest.raises(URDFError, match="root element is <html>"):
        extjac.load_robot(path)


def test_unknown_joint_to_lock_lists_joints():
    with pytest.raises(UnknownJointError, match="unknown joint 'finger'.*panda_finger_joint1"):
        extjac.load_robot("panda", lock_joints=["finger"])


def test_spec_of_the_wrong_type():
    with pytest.raises(UnknownRobotError):
        extjac.load_robot(42)


def test_joint_map_validation():
    with pytest.raises(ShapeError, match="expected a square matrix"):
        JointMap(np.ones((2, 3)), np.zeros(2))
    with pytest.raises(ShapeError, match="expected 2 values, got 3"):
        JointMap(np.eye(2), np.zeros(3))
    with pytest.raises(RobotLoadError, match="singular"):
        JointMap(np.ones((2, 2)), np.zeros(2))
    with pytest.raises(ShapeError, match="7 coordinates"):
        extjac.load_robot("polycrank", joint_map=JointMap.identity(6))


def test_x_of_the_wrong_length(polycrank_robot):
    with pytest.raises(ShapeError, match="x: expected 7 values, got 6"):
        polycrank_robot.q_from_x(np.zeros(6))


def _one_joint_model(lower: float, upper: float) -> pin.Model:
    model = pin.Model()
    model.addJoint(0, pin.JointModelRZ(), pin.SE3.Identity(), "hinge")
    model.lowerPositionLimit[:] = lower
    model.upperPositionLimit[:] = upper
    return model


def test_a_model_with_inverted_limits_is_refused_at_load():
    with pytest.raises(InvalidValueError, match="joint 'hinge' has inverted limits: lower 1 > upper -1"):
        extjac.load_robot(_one_joint_model(1.0, -1.0))
    with pytest.raises(InvalidValueError, match="joint 'hinge' has a NaN limit"):
        extjac.load_robot(_one_joint_model(np.nan, 1.0))
    robot = extjac.load_robot(_one_joint_model(-0.5, 0.5))
    assert robot.lower_limits.tolist() == [-0.5] and robot.upper_limits.tolist() == [0.5]
