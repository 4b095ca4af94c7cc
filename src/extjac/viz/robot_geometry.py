"""A robot drawn in a meshcat scene: its visual model (meshes decimated for display),
or simple shapes when it has none, in one colour per copy.

Both drawers load their objects into a meshcat viewer once and give the
:class:`Placement` of every node at a configuration (``placements(q)``): the scene
applies those live or records them as animation frames.

Every copy of a robot reuses the same geometry objects (one decimated mesh per visual
geometry), so a page that stores each distinct buffer once stores the meshes once,
however many copies it shows. Copies get distinct polygon offsets: overlaid copies
share faces (they start at one configuration) and would otherwise z-fight.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np

from ..errors import ExtjacWarning

if TYPE_CHECKING:
    from ..robot import Robot

__all__ = ["DISPLAY_TRIANGLES", "DisplayGeometry", "LinkShapes", "Placement", "RobotGeometry", "copy_material",
           "display_geometry", "is_mesh", "mesh_arrays", "y_to"]

#: Triangles of all of a robot's distinct display meshes together; larger meshes are
#: decimated (quadric error) to share this budget in proportion to their size.
DISPLAY_TRIANGLES = 60_000
#: A mesh is never decimated below this many triangles.
MIN_MESH_TRIANGLES = 200


class Placement(NamedTuple):
    """Where one node of a drawn robot goes.

    Attributes:
        node: Its meshcat path.
        matrix: Its 4 × 4 transform (m), a scale included.
        scaled: Whether the transform carries a scale (an animation must record it as
            its own track: meshcat's frame recorder keeps position and rotation only).
    """

    node: str
    matrix: np.ndarray
    scaled: bool


@dataclass(frozen=True)
class DisplayGeometry:
    """One visual geometry object as meshcat draws it.

    Attributes:
        name: The geometry object's name (its node under ``visuals``).
        index: Its index in the robot's visual model.
        geometry: The meshcat geometry (shared by every copy).
        scaled: Whether the placement is scaled by the object's ``meshScale``
            (primitives; a mesh's vertices are stored scaled already).
        triangles: (source, drawn) triangle counts of a mesh; (0, 0) for a primitive.
    """

    name: str
    index: int
    geometry: Any
    scaled: bool
    triangles: tuple[int, int]

    def scale_of(self, visual_model: Any) -> np.ndarray | None:
        """The scale (3,) its placement carries: a primitive's ``meshScale`` when it is
        not one, else None."""
        if not self.scaled:
            return None
        scale = np.asarray(visual_model.geometryObjects[self.index].meshScale, dtype=float)
        return None if np.allclose(scale, 1.0, rtol=0.0, atol=1e-12) else scale


def copy_material(colour: str, opacity: float, layer: int) -> Any:
    """The Phong material of copy number ``layer`` in ``colour`` ('#rrggbb'): copies are
    pushed back in depth by ``layer`` polygon-offset units each, so coincident faces of
    opaque copies resolve the same way in every pixel instead of striping. A
    see-through copy (``opacity`` < 1) writes no depth: coincident copies then blend,
    both visible, in every pixel alike."""
    import meshcat.geometry as g

    see_through = opacity < 1.0
    return g.MeshPhongMaterial(color=int(colour.lstrip("#"), 16), opacity=opacity, transparent=see_through,
                               depthWrite=not see_through, polygonOffset=True, polygonOffsetFactor=float(layer),
                               polygonOffsetUnits=float(4 * layer))


def is_mesh(geometry: Any) -> bool:
    """Whether a geometry Pinocchio loaded is a mesh (a BVH model or a convex hull), drawn
    decimated, rather than a primitive shape."""
    import coal

    return isinstance(geometry, (coal.BVHModelBase, coal.ConvexBase))


def mesh_arrays(mesh: Any) -> tuple[np.ndarray, np.ndarray]:
    """(vertices (V, 3) in m, scale applied; triangles (T, 3) vertex indices) of a BVH
    model or convex hull Pinocchio loaded."""
    import coal

    if isinstance(mesh, coal.ConvexBase):
        vertices = np.asarray(mesh.points(), dtype=float)
        tris = [mesh.polygons(k) for k in range(mesh.num_polygons)]
    else:
        vertices = np.asarray(mesh.vertices(), dtype=float)
        tris = [mesh.tri_indices(k) for k in range(mesh.num_tris)]
    faces = np.array([[t[0], t[1], t[2]] for t in tris], dtype=np.int64).reshape(-1, 3)
    return vertices.reshape(-1, 3), faces


def _decimated(vertices: np.ndarray, faces: np.ndarray, keep: int) -> tuple[np.ndarray, np.ndarray]:
    """The mesh reduced to about ``keep`` triangles by quadric decimation (as given if it
    has no more)."""
    if len(faces) <= keep:
        return vertices, faces
    import fast_simplification

    v, f = fast_simplification.simplify(vertices.astype(np.float32), faces.astype(np.int32),
                                        target_reduction=1.0 - keep / len(faces))
    return np.asarray(v), np.asarray(f)


def display_geometry(robot: Robot, triangles: int = DISPLAY_TRIANGLES) -> list[DisplayGeometry]:
    """The robot's visual geometry objects as meshcat geometry, meshes decimated so that
    together they have about ``triangles`` triangles (a mesh keeps at least
    ``MIN_MESH_TRIANGLES``). Geometry of a kind meshcat cannot draw (height fields,
    octrees) is left out with one warning naming it."""
    import coal
    import meshcat.geometry as g
    from pinocchio.visualize import MeshcatVisualizer

    objects = list(robot.visual_model.geometryObjects)
    meshes = {i: mesh_arrays(o.geometry) for i, o in enumerate(objects) if is_mesh(o.geometry)}
    total = sum(len(f) for _, f in meshes.values())
    share = min(1.0, triangles / total) if total else 1.0
    primitives = MeshcatVisualizer(robot.model, robot.collision_model, robot.visual_model)
    drawn, skipped = [], []
    for i, o in enumerate(objects):
        if i in meshes:
            v, f = meshes[i]
            dv, df = _decimated(v, f, max(MIN_MESH_TRIANGLES, round(share * len(f))))
            drawn.append(DisplayGeometry(o.name, i, g.TriangularMeshGeometry(dv, df), False, (len(f), len(df))))
            continue
        shape = primitives.loadPrimitive(o) if isinstance(o.geometry, coal.ShapeBase) else None
        if shape is None:
            skipped.append(o.name)
        else:
            drawn.append(DisplayGeometry(o.name, i, shape, True, (0, 0)))
    if skipped:
        warnings.warn(f"{len(skipped)} visual geometries of kinds meshcat cannot draw are not shown: "
                      f"{', '.join(skipped[:5])}{', ...' if len(skipped) > 5 else ''}", ExtjacWarning, stacklevel=2)
    return drawn


class RobotGeometry:
    """A robot's visual model under ``root/visuals``: one node per drawn geometry object,
    in one material (see :func:`copy_material`), placed by Pinocchio's
    ``updateGeometryPlacements``."""

    def __init__(self, robot: Robot, geometry: Sequence[DisplayGeometry], viewer: Any, root: str, material: Any):
        import pinocchio as pin

        self._model, self._visual = robot.model, robot.visual_model
        self._data, self._visual_data = robot.model.createData(), pin.GeometryData(robot.visual_model)
        self._items = [(f"{root}/visuals/{item.name}", item.index, item.scale_of(robot.visual_model))
                       for item in geometry]
        for item, (node, _, _) in zip(geometry, self._items, strict=True):
            viewer[node].set_object(item.geometry, material)

    def placements(self, q: np.ndarray) -> list[Placement]:
        """Every drawn geometry's placement at configuration q (nq,)."""
        import pinocchio as pin

        pin.forwardKinematics(self._model, self._data, q)
        pin.updateGeometryPlacements(self._model, self._data, self._visual, self._visual_data)
        out = []
        for node, index, scale in self._items:
            T = self._visual_data.oMg[index].homogeneous
            out.append(Placement(node, T if scale is None else T @ np.diag([*scale, 1.0]), scale is not None))
        return out


def y_to(direction: np.ndarray) -> np.ndarray:
    """The rotation (3, 3) taking the y axis (meshcat's cylinder axis) to a unit vector."""
    y = np.array([0.0, 1.0, 0.0])
    c = float(y @ direction)
    if c < -1.0 + 1e-12:
        return np.diag([1.0, -1.0, -1.0])  # half a turn about x
    v = np.cross(y, direction)
    K = np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])
    return np.eye(3) + K + K @ K / (1.0 + c)


class LinkShapes:
    """A robot without visual geometry, drawn as simple shapes under ``root/shapes``.

    A sphere at every joint frame and at the tool frame, and a cylinder between
    the origins of each joint and its parent (the first from the world origin) and
    from the tool's joint to the tool frame, stretched to their distance in every
    frame (a prismatic joint changes it). Sizes follow the robot's reach: the
    spheres' radius is 2.5 % of the summed link lengths at the zero configuration
    (8 mm to 40 mm), the cylinders' 60 % of that.
    """

    def __init__(self, robot: Robot, tool_frame: int, viewer: Any, root: str, material: Any):
        import meshcat.geometry as g

        self._model = model = robot.model
        self._data = model.createData()
        self._tool = tool_frame
        self._root = root
        tool_joint = int(model.frames[tool_frame].parentJoint)
        # (node, parent joint, child joint or -1 for the tool frame)
        self._links = [(f"link{j:03d}", int(model.parents[j]), j) for j in range(1, model.njoints)]
        self._links.append(("link_tool", tool_joint, -1))
        reach = sum(float(np.linalg.norm(model.jointPlacements[j].translation)) for j in range(1, model.njoints))
        reach += float(np.linalg.norm(model.frames[tool_frame].placement.translation))
        radius = float(np.clip(0.025 * reach, 0.008, 0.04))
        self._joints = [f"joint{j:03d}" for j in range(1, model.njoints)] + ["joint_tool"]
        for node in self._joints:
            viewer[f"{root}/shapes/{node}"].set_object(g.Sphere(radius), material)
        for node, _, _ in self._links:  # unit height, stretched by placements()
            viewer[f"{root}/shapes/{node}"].set_object(g.Cylinder(1.0, 0.6 * radius), material)

    def placements(self, q: np.ndarray) -> list[Placement]:
        """Every shape's placement at configuration q (nq,): the cylinders scaled along
        their axis to the link's length."""
        import pinocchio as pin

        model, data = self._model, self._data
        pin.forwardKinematics(model, data, q)
        tool = pin.updateFramePlacement(model, data, self._tool).homogeneous
        frames = [data.oMi[j].homogeneous for j in range(1, model.njoints)] + [tool]
        out = [Placement(f"{self._root}/shapes/{node}", T, False) for node, T in zip(self._joints, frames, strict=True)]
        for node, parent, child in self._links:
            a = data.oMi[parent].translation
            b = tool[:3, 3] if child < 0 else data.oMi[child].translation
            length = float(np.linalg.norm(b - a))
            T = np.eye(4)
            if length > 1e-9:  # a zero-length link is a zero-height cylinder
                T[:3, :3] = y_to((b - a) / length)
            T[:3, :3] = T[:3, :3] @ np.diag([1.0, max(length, 1e-9), 1.0])
            T[:3, 3] = 0.5 * (a + b)
            out.append(Placement(f"{self._root}/shapes/{node}", T, True))
        return out
