"""Reading URDF files: kinematics without meshes, the package:// search, its messages."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest

import extjac
from extjac.errors import ExtjacWarning, InvalidValueError, URDFError
from extjac.robot.urdf import PACKAGE_DIR_HINT, build_from_urdf, default_package_dirs, package_search_dirs
from helpers import BOX_STL


def tinybot(mesh: str = "package://tinybot/meshes/box.stl", collision: bool = False) -> str:
    """A 4-joint arm whose four links show ``mesh`` (and collide with it if ``collision``)."""

    def link(name: str) -> str:
        geometry = f'<geometry><mesh filename="{mesh}"/></geometry>'
        coll = f"<collision>{geometry}</collision>" if collision else ""
        return (f'<link name="{name}"><inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" '
                f'iyz="0" izz="0.01"/></inertial><visual>{geometry}</visual>{coll}</link>')

    def joint(i: int, parent: str, child: str, xyz: str, axis: str) -> str:
        return (f'<joint name="j{i}" type="revolute"><parent link="{parent}"/><child link="{child}"/>'
                f'<origin xyz="{xyz}"/><axis xyz="{axis}"/><limit lower="-3" upper="3" effort="1" velocity="1"/>'
                "</joint>")

    return ('<robot name="tinybot"><link name="base"/>'
            + "".join(link(f"l{i}") for i in range(1, 5))
            + joint(1, "base", "l1", "0 0 0.1", "0 0 1") + joint(2, "l1", "l2", "0 0 0.1", "0 1 0")
            + joint(3, "l2", "l3", "0.3 0 0", "0 1 0") + joint(4, "l3", "l4", "0.3 0 0", "0 1 0")
            + '<joint name="tipj" type="fixed"><parent link="l4"/><child link="tip"/><origin xyz="0.2 0 0"/>'
            + '</joint><link name="tip"/></robot>')


def write(path: Path, text: str) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    return path


def load_quietly(*args, **kwargs):
    """load_robot, returning (robot, the ExtjacWarnings it gave)."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        robot = extjac.load_robot(*args, **kwargs)
    return robot, [w for w in caught if issubclass(w.category, ExtjacWarning)]


@pytest.fixture
def no_ros_paths(monkeypatch):
    monkeypatch.delenv("ROS_PACKAGE_PATH", raising=False)
    monkeypatch.delenv("AMENT_PREFIX_PATH", raising=False)


# ------------------------------------------------------------------ meshes that cannot be found


def test_missing_meshes_load_the_kinematics_with_one_warning(tmp_path, no_ros_paths):
    urdf = write(tmp_path / "robots" / "tinybot.urdf", tinybot(collision=True))
    robot, caught = load_quietly(urdf)
    assert len(caught) == 1
    message = str(caught[0].message)
    assert "\n" not in message and str(urdf) in message
    assert "mesh package://tinybot/meshes/box.stl could not be found" in message
    assert "simple shapes" in message and "--package-dir DIR" in message
    assert robot.nx == 4 and robot.visual_model.ngeoms == 0 and robot.collision_model.ngeoms == 0
    # the same kinematics as with the meshes found
    write(tmp_path / "pkgs" / "tinybot" / "meshes" / "box.stl", BOX_STL)
    full, none = load_quietly(urdf, package_dirs=[tmp_path / "pkgs"])
    assert not none and full.visual_model.ngeoms == 4 and full.collision_model.ngeoms == 4
    x = np.array([0.3, -0.4, 0.5, 0.2])
    a, b = (extjac.FrameTaskMap(r, "tip", "position") for r in (robot, full))
    assert np.array_equal(a.value(x), b.value(x)) and np.array_equal(a.jacobian(x), b.jacobian(x))


def test_only_the_geometry_that_fails_is_dropped(tmp_path, no_ros_paths):
    write(tmp_path / "meshes" / "box.stl", BOX_STL)
    text = tinybot("meshes/box.stl").replace("</visual>", '</visual><collision><geometry><mesh filename="gone.stl"/>'
                                              "</geometry></collision>")
    robot, caught = load_quietly(write(tmp_path / "tinybot.urdf", text))
    assert robot.visual_model.ngeoms == 4 and robot.collision_model.ngeoms == 0
    assert len(caught) == 1 and "mesh gone.stl could not be found" in str(caught[0].message)
    assert "without collision geometry" in str(caught[0].message)


def test_required_meshes_raise_with_the_directories_searched(tmp_path, no_ros_paths):
    urdf = write(tmp_path / "robots" / "tinybot.urdf", tinybot())
    with pytest.raises(URDFError) as err:
        extjac.load_robot(urdf, package_dirs=[tmp_path / "elsewhere"], meshes="required")
    message = str(err.value)
    assert "package://tinybot/meshes/box.stl could not be found; searched package directories: " in message
    searched = message.split("searched package directories: ")[1].split("; ")[0].split(", ")
    assert searched[:3] == [str(tmp_path / "elsewhere"), str(urdf.parent), str(tmp_path)]
    assert searched[-1] == "/" and message.endswith(PACKAGE_DIR_HINT)
    assert "use --package-dir DIR (package_dirs=[...] in Python)" in message
    with pytest.raises(InvalidValueError, match="meshes='maybe': expected one of 'optional', 'required'"):
        extjac.load_robot(urdf, meshes="maybe")


def test_a_robot_without_joints_reports_its_missing_mesh(tmp_path, no_ros_paths):
    """Nothing moves: the geometry is all the file has, so a missing mesh is an error."""
    path = write(tmp_path / "still.urdf", '<robot name="r"><link name="a"><visual><geometry>'
                                          '<mesh filename="package://nopkg/m.stl"/></geometry></visual></link></robot>')
    with pytest.raises(URDFError, match="could not be found; searched package directories: .*use --package-dir"):
        extjac.load_robot(path)


def test_relative_mesh_paths_resolve_beside_the_urdf(tmp_path, no_ros_paths):
    urdf = write(tmp_path / "tinybot.urdf", tinybot("meshes/box.stl"))
    robot, caught = load_quietly(urdf)
    assert robot.visual_model.ngeoms == 0 and "mesh meshes/box.stl could not be found" in str(caught[0].message)
    write(tmp_path / "meshes" / "box.stl", BOX_STL)
    robot, caught = load_quietly(urdf)
    assert robot.visual_model.ngeoms == 4 and not caught


# ------------------------------------------------------------------------ the package:// search


def test_packages_are_found_in_any_folder_above_the_urdf(tmp_path, no_ros_paths):
    write(tmp_path / "ws" / "src" / "tinybot" / "meshes" / "box.stl", BOX_STL)
    urdf = write(tmp_path / "ws" / "src" / "tinybot" / "robots" / "urdf" / "v1" / "tinybot.urdf", tinybot())
    robot, caught = load_quietly(urdf)
    assert robot.visual_model.ngeoms == 4 and not caught
    assert str(tmp_path / "ws" / "src") in robot.package_dirs


def test_packages_are_found_through_ros_package_path(tmp_path, monkeypatch):
    write(tmp_path / "pkgs" / "tinybot" / "meshes" / "box.stl", BOX_STL)
    urdf = write(tmp_path / "robots" / "tinybot.urdf", tinybot())
    monkeypatch.setenv("ROS_PACKAGE_PATH", f"{tmp_path / 'nothing'}:{tmp_path / 'pkgs'}")
    monkeypatch.delenv("AMENT_PREFIX_PATH", raising=False)
    robot, caught = load_quietly(urdf)
    assert robot.visual_model.ngeoms == 4 and not caught
    assert str(tmp_path / "nothing") not in robot.package_dirs  # only folders that exist


def test_packages_are_found_through_ament_prefix_path(tmp_path, monkeypatch):
    write(tmp_path / "install" / "share" / "tinybot" / "meshes" / "box.stl", BOX_STL)
    urdf = write(tmp_path / "robots" / "tinybot.urdf", tinybot())
    monkeypatch.delenv("ROS_PACKAGE_PATH", raising=False)
    monkeypatch.setenv("AMENT_PREFIX_PATH", str(tmp_path / "install"))
    robot, caught = load_quietly(urdf)
    assert robot.visual_model.ngeoms == 4 and not caught


def test_default_package_dirs_order(tmp_path, monkeypatch):
    (tmp_path / "ros").mkdir()
    (tmp_path / "prefix" / "share").mkdir(parents=True)
    monkeypatch.setenv("ROS_PACKAGE_PATH", str(tmp_path / "ros"))
    monkeypatch.setenv("AMENT_PREFIX_PATH", str(tmp_path / "prefix"))
    urdf = tmp_path / "a" / "b" / "r.urdf"
    dirs = default_package_dirs(urdf)
    parents = [str(p) for p in urdf.resolve().parents]
    assert dirs == parents + [str(tmp_path / "ros"), str(tmp_path / "prefix" / "share")]
    given = package_search_dirs(urdf, [tmp_path / "mine", tmp_path / "a"])
    assert given[:2] == [str(tmp_path / "mine"), str(tmp_path / "a")] and len(given) == len(set(given))


def test_build_from_urdf_returns_the_three_models(tmp_path, no_ros_paths):
    write(tmp_path / "meshes" / "box.stl", BOX_STL)
    urdf = write(tmp_path / "tinybot.urdf", tinybot("meshes/box.stl", collision=True))
    model, visual, collision = build_from_urdf(urdf, package_search_dirs(urdf), meshes="required")
    assert model.nq == 4 and visual.ngeoms == 4 and collision.ngeoms == 4


# ------------------------------------------------------------------- what the checks still accept


def _arm(declaration: str = "", name: str = "arm", axis: str = "0 0 2", xyz: str = "0 0 0.1",
         limits: str = 'lower="-1" upper="1"') -> str:
    """A two-link arm with one revolute joint."""
    return (f'{declaration}<robot name="{name}"><link name="a"/><link name="b"/><joint name="j" type="revolute">'
            f'<parent link="a"/><child link="b"/><origin xyz="{xyz}"/><axis xyz="{axis}"/>'
            f'<limit {limits} effort="1" velocity="1"/></joint></robot>')


def test_encodings_that_read_the_same_as_utf8_load(tmp_path):
    ascii_latin1 = write(tmp_path / "latin1.urdf", _arm('<?xml version="1.0" encoding="ISO-8859-1"?>'))
    assert extjac.load_robot(ascii_latin1).nx == 1
    bom = tmp_path / "bom.urdf"
    bom.write_bytes(b"\xef\xbb\xbf" + _arm('<?xml version="1.0" encoding="UTF-8"?>', name="bras_\u00e9").encode())
    assert extjac.load_robot(bom).name == "bras_\u00e9"


def test_numbers_at_the_bounds_load(tmp_path):
    """An origin at MAX_URDF_MAGNITUDE, Gazebo's ±1e16 "no limit", an axis of any non-zero length."""
    robot = extjac.load_robot(write(tmp_path / "far.urdf", _arm(xyz="1e6 0 0", axis="0 0 1e-6",
                                                                limits='lower="-1e16" upper="1e16"')))
    assert robot.lower_limits.tolist() == [-1e16] and robot.upper_limits.tolist() == [1e16]
    assert np.allclose(robot.model.jointPlacements[1].translation, [1e6, 0, 0])
    held = extjac.load_robot(write(tmp_path / "held.urdf", _arm(limits='lower="0.5" upper="0.5"')))
    assert held.lower_limits.tolist() == held.upper_limits.tolist() == [0.5]  # lower = upper is allowed
    with pytest.raises(URDFError, match=r"<origin xyz='1000001 0 0'>: 1e\+06 is not a finite number of magnitude "
                                        r"at most 1e\+06"):
        extjac.load_robot(write(tmp_path / "farther.urdf", _arm(xyz="1000001 0 0")))
    with pytest.raises(URDFError, match=r"<limit lower='-1e19'>: -1e\+19 is not a finite number of magnitude "
                                        r"at most 1e\+18"):
        extjac.load_robot(write(tmp_path / "wide.urdf", _arm(limits='lower="-1e19" upper="1"')))


def test_a_continuous_joint_needs_no_ordered_limits(tmp_path):
    """urdfdom ignores a continuous joint's lower and upper: they are not compared."""
    text = _arm(limits='lower="1" upper="-1"').replace('type="revolute"', 'type="continuous"')
    robot = extjac.load_robot(write(tmp_path / "spin.urdf", text))
    assert robot.nx == 1 and robot.nq == 2


def test_a_directory_is_refused_by_the_reader(tmp_path):
    (tmp_path / "dir.urdf").mkdir()
    with pytest.raises(URDFError, match="dir.urdf: is a directory; expected a regular file"):
        build_from_urdf(tmp_path / "dir.urdf", [])
