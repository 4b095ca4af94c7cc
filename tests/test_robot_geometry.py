"""A robot's visual model as meshcat draws it: meshes read with their scale, decimated
to a triangle budget, primitives kept, materials set apart in depth per copy."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import extjac
from extjac.viz.robot_geometry import (
    DISPLAY_TRIANGLES,
    MIN_MESH_TRIANGLES,
    RobotGeometry,
    copy_material,
    display_geometry,
    mesh_arrays,
    y_to,
)

SCALED_URDF = """<robot name="scaled">
  <link name="base"><visual><geometry><mesh filename="{mesh}" scale="0.5 0.5 2"/></geometry></visual></link>
  <link name="arm"><visual><geometry><mesh filename="{mesh}"/></geometry></visual></link>
  <joint name="j" type="revolute"><parent link="base"/><child link="arm"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
</robot>
"""


@pytest.fixture(scope="module")
def scaled_robot(tmp_path_factory, panda_robot):
    mesh = next(o.meshPath for o in panda_robot.visual_model.geometryObjects if o.meshPath.endswith("link1.dae"))
    urdf = tmp_path_factory.mktemp("scaled") / "scaled.urdf"
    urdf.write_text(SCALED_URDF.format(mesh=mesh))
    return extjac.load_robot(urdf)


def test_mesh_vertices_carry_the_urdf_scale(scaled_robot):
    """The same mesh with scale (0.5, 0.5, 2) and without: extents in that ratio, so the
    drawer must not scale a mesh's placement again."""
    (v_scaled, f_scaled), (v_plain, f_plain) = (mesh_arrays(o.geometry) for o in
                                                scaled_robot.visual_model.geometryObjects)
    assert np.array_equal(f_scaled, f_plain) and f_plain.shape[1] == 3
    assert np.allclose(np.ptp(v_scaled, axis=0) / np.ptp(v_plain, axis=0), [0.5, 0.5, 2.0], rtol=1e-9)
    assert f_plain.max() < len(v_plain)
    drawn = display_geometry(scaled_robot)
    assert [d.scaled for d in drawn] == [False, False]


def test_meshes_are_decimated_to_the_budget_in_proportion(panda_robot):
    sources = {o.name: mesh_arrays(o.geometry)[1].shape[0] for o in panda_robot.visual_model.geometryObjects}
    total = sum(sources.values())
    assert total > 2 * DISPLAY_TRIANGLES  # Panda's meshes are worth decimating
    drawn = display_geometry(panda_robot)
    assert [d.name for d in drawn] == list(sources)
    for d in drawn:
        source, kept = d.triangles
        assert source == sources[d.name]
        assert kept <= source
        assert kept >= min(source, MIN_MESH_TRIANGLES) * 0.9
        expected = max(MIN_MESH_TRIANGLES, DISPLAY_TRIANGLES * source / total)
        assert abs(kept - expected) <= 0.02 * expected + 4, d  # within the decimator's rounding
        assert d.geometry.faces.shape == (kept, 3) and d.geometry.faces.max() < len(d.geometry.vertices)
    assert abs(sum(d.triangles[1] for d in drawn) - DISPLAY_TRIANGLES) < 0.03 * DISPLAY_TRIANGLES


def test_a_decimated_mesh_keeps_its_shape(panda_robot):
    """The hand's display mesh spans the same box as the source, to a few millimetres."""
    hand = next(o for o in panda_robot.visual_model.geometryObjects if o.name.startswith("panda_hand"))
    vertices, _ = mesh_arrays(hand.geometry)
    drawn = next(d for d in display_geometry(panda_robot) if d.name == hand.name)
    assert drawn.triangles[1] < drawn.triangles[0]
    assert np.allclose(drawn.geometry.vertices.min(axis=0), vertices.min(axis=0), atol=3e-3)
    assert np.allclose(drawn.geometry.vertices.max(axis=0), vertices.max(axis=0), atol=3e-3)


def test_small_meshes_are_left_as_they_are(scaled_robot):
    drawn = display_geometry(scaled_robot, triangles=10**6)
    assert all(d.triangles[0] == d.triangles[1] for d in drawn)


def test_primitives_are_drawn_as_primitives(polycrank_robot):
    drawn = display_geometry(polycrank_robot)
    assert len(drawn) == polycrank_robot.visual_model.ngeoms
    assert all(d.scaled and d.triangles == (0, 0) for d in drawn)
    kinds = {type(d.geometry).__name__ for d in drawn}
    assert kinds <= {"Box", "Sphere", "RotatedCylinder", "Cylinder", "TriangularMeshGeometry"} and kinds


class _Recorder:
    """A meshcat viewer stand-in keeping each node's object."""

    def __init__(self):
        self.objects = {}

    def __getitem__(self, path):
        outer = self

        class _Node:
            def set_object(self, geometry, material):
                outer.objects[path] = (geometry, material)

        return _Node()


def _pinocchio_placements(robot, q):
    data, vdata = robot.model.createData(), pin.GeometryData(robot.visual_model)
    pin.forwardKinematics(robot.model, data, q)
    pin.updateGeometryPlacements(robot.model, data, robot.visual_model, vdata)
    return vdata.oMg


def test_primitives_are_placed_where_pinocchio_places_them(polycrank_robot):
    robot = polycrank_robot
    viewer = _Recorder()
    drawer = RobotGeometry(robot, display_geometry(robot), viewer, "copy", copy_material("#1f4e9c", 1.0, 0))
    q = robot.q_from_x(np.array([0.8, 2.3, 1.5, 0.1, 2.0, 0.5, 1.5]))
    placed = {p.node: p for p in drawer.placements(q)}
    oMg = _pinocchio_placements(robot, q)
    for i, o in enumerate(robot.visual_model.geometryObjects):
        where = placed[f"copy/visuals/{o.name}"]
        assert np.allclose(where.matrix[:3, :3], oMg[i].rotation @ np.diag(o.meshScale), atol=1e-12)
        assert np.allclose(where.matrix[:3, 3], oMg[i].translation, atol=1e-12)
        assert where.scaled == (not np.allclose(o.meshScale, 1.0))
    assert set(viewer.objects) == set(placed)


def test_scaled_meshes_are_placed_without_scaling_again(scaled_robot):
    """The scaled mesh's vertices carry its scale: its placement is Pinocchio's, rigid."""
    viewer = _Recorder()
    drawer = RobotGeometry(scaled_robot, display_geometry(scaled_robot), viewer, "c", copy_material("#000000", 1, 0))
    q = np.array([0.4])
    oMg = _pinocchio_placements(scaled_robot, q)
    for i, where in enumerate(drawer.placements(q)):
        assert not where.scaled and np.allclose(where.matrix, oMg[i].homogeneous, atol=1e-12)


def test_copies_get_distinct_depth_offsets():
    """Copy k is pushed back k polygon-offset steps: coincident faces of overlaid copies
    resolve one way, instead of striping."""
    lowered = [copy_material("#2a9d3a", 0.55, k).lower(None) for k in range(3)]
    assert all(m["polygonOffset"] is True for m in lowered)
    assert [m["polygonOffsetFactor"] for m in lowered] == [0.0, 1.0, 2.0]
    assert [m["polygonOffsetUnits"] for m in lowered] == [0.0, 4.0, 8.0]
    assert lowered[1]["color"] == 0x2A9D3A and lowered[1]["opacity"] == 0.55 and lowered[1]["transparent"] is True
    assert copy_material("#2a9d3a", 1.0, 0).lower(None)["transparent"] is False
    # see-through copies write no depth: where they coincide they blend instead of hiding one another
    assert lowered[1]["depthWrite"] is False and copy_material("#2a9d3a", 1.0, 1).lower(None)["depthWrite"] is True


def test_cylinder_rotation_takes_y_to_the_link():
    rng = np.random.default_rng(0)
    directions = [np.array([0.0, 1.0, 0.0]), np.array([0.0, -1.0, 0.0])] + list(rng.normal(size=(20, 3)))
    for d in directions:
        d = d / np.linalg.norm(d)
        R = y_to(d)
        assert np.allclose(R @ [0.0, 1.0, 0.0], d, atol=1e-12)
        assert np.allclose(R.T @ R, np.eye(3), atol=1e-12) and np.isclose(np.linalg.det(R), 1.0)
