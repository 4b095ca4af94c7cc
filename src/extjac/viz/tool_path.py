"""A tool's path in an animation: a tube along it, a marker where it starts and a
larger, near-black one where it ends (the target)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from .framing import translation
from .robot_geometry import copy_material

if TYPE_CHECKING:
    from ..solver import Trajectory
    from ..task_maps import FrameTaskMap

__all__ = ["TARGET_COLOUR", "TUBE_POINTS", "add_traces", "tube"]

#: Points of a tool path drawn as a tube (the path is subsampled to at most this many).
TUBE_POINTS = 240
#: The colour of the marker where a tool path ends.
TARGET_COLOUR = "#202020"


def add_traces(vis: Any, root: str, tools: list[FrameTaskMap], trajectory: Trajectory, colour: str,
                radius: float, layer: int) -> None:
    """Each tool's path along the trajectory: the first under ``trace``, the others under ``trace2``, ..."""
    for i, tool in enumerate(tools):
        _add_trace(vis, f"{root}/{'trace' if i == 0 else f'trace{i + 1}'}",
                   tool.kinematics(trajectory.x).position, colour, radius, layer)


def _add_trace(vis: Any, node: str, path_xyz: np.ndarray, colour: str, radius: float, layer: int) -> None:
    """The tool path (K, 3) in the copy's frame under ``node``: a tube of ``radius`` (m)
    and a sphere of twice that where it starts, in a darker shade of the copy's colour
    (to stand out against the robot), and a near-black sphere of three times that
    where it ends (the target)."""
    import meshcat.geometry as g

    shade = "#" + "".join(f"{round(0.55 * int(colour[i:i + 2], 16)):02x}" for i in (1, 3, 5))
    material = copy_material(shade, 1.0, layer)
    mesh = tube(path_xyz, radius)
    if mesh is not None:
        vis[f"{node}/tube"].set_object(g.TriangularMeshGeometry(*mesh), material)
    for name, p, size, m in (("start", path_xyz[0], 2.0, material),
                             ("end", path_xyz[-1], 3.0, copy_material(TARGET_COLOUR, 1.0, layer))):
        vis[f"{node}/{name}"].set_object(g.Sphere(size * radius), m)
        vis[f"{node}/{name}"].set_transform(translation(p))


def tube(path_xyz: np.ndarray, radius: float, sides: int = 8) -> tuple[np.ndarray, np.ndarray] | None:
    """(vertices, triangles) of a tube of ``radius`` around the polyline (K, 3), its
    rings carried along by parallel transport (no twist); None for a path that does
    not move."""
    step = np.linalg.norm(np.diff(path_xyz, axis=0), axis=1)
    keep = np.concatenate([[True], step > 1e-9 * max(1.0, float(np.max(step, initial=0.0)))])
    points = path_xyz[keep]
    if len(points) < 2:
        return None
    points = points[np.unique(np.linspace(0, len(points) - 1, min(TUBE_POINTS, len(points))).astype(int))]
    segment = np.diff(points, axis=0)
    segment /= np.linalg.norm(segment, axis=1, keepdims=True)
    # at a point, the bisector of its two segments; where the path turns straight back, the next segment
    tangent = np.vstack([segment[:1], segment[:-1] + segment[1:], segment[-1:]])
    turn = np.linalg.norm(tangent, axis=1) < 1e-6
    tangent[turn] = np.vstack([segment, segment[-1:]])[turn]
    tangent /= np.linalg.norm(tangent, axis=1, keepdims=True)
    normal = np.cross(tangent[0], np.eye(3)[int(np.argmin(np.abs(tangent[0])))])
    rings = []
    angles = np.linspace(0.0, 2 * np.pi, sides, endpoint=False)
    binormal = np.cross(tangent[0], normal)
    for p, t in zip(points, tangent, strict=True):
        projected = normal - (normal @ t) * t
        # a right-angle turn towards the normal: carry the binormal instead
        normal = projected if np.linalg.norm(projected) > 1e-6 else np.cross(binormal, t)
        normal /= np.linalg.norm(normal)
        binormal = np.cross(t, normal)
        rings.append(p + radius * (np.cos(angles)[:, None] * normal + np.sin(angles)[:, None] * binormal))
    vertices = np.vstack(rings)
    i = np.arange(len(points) - 1)[:, None] * sides
    j = np.arange(sides)[None, :]
    a, b = i + j, i + (j + 1) % sides
    faces = np.concatenate([np.stack([a, b, a + sides], -1), np.stack([b, b + sides, a + sides], -1)]).reshape(-1, 3)
    return vertices, faces
