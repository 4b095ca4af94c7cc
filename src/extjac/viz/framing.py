"""Where the robots of an animation stand and are seen from: the points they reach,
the spacing of side-by-side copies, the camera and the floor."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

if TYPE_CHECKING:
    from ..robot import Robot

__all__ = ["add_floor", "copy_spacing", "place_camera", "robot_points", "scene_view", "translation"]


def robot_points(robot: Robot, Q: np.ndarray) -> np.ndarray:
    """(frames, points, 3): the origins of the robot's joints and visual geometry (m) at
    each configuration of Q — what the camera, the floor and the spacing go by (the
    geometry's, so that parts locked out of the chain count too)."""
    import pinocchio as pin

    model, visual = robot.model, robot.visual_model
    data, vdata = model.createData(), pin.GeometryData(visual)
    out = np.empty((len(Q), model.njoints + visual.ngeoms, 3))
    for f, q in enumerate(Q):
        pin.forwardKinematics(model, data, q)
        pin.updateGeometryPlacements(model, data, visual, vdata)
        for j in range(model.njoints):
            out[f, j] = data.oMi[j].translation
        for g in range(visual.ngeoms):
            out[f, model.njoints + g] = vdata.oMg[g].translation
    return out


def copy_spacing(points: np.ndarray) -> float:
    """Distance (m) between side-by-side copies: the widest the robots get along y in
    the motion, plus a margin for the links' thickness."""
    return max(0.6, 1.2 * float(np.max(np.ptp(points[..., 1], axis=-1))) + 0.3)


def scene_view(points: np.ndarray, spacing: float, count: int) -> tuple[np.ndarray, float]:
    """(the point the camera looks at, the width of the scene (m)) from the robots'
    points (copies, frames, points, 3) where the motion starts and ends: the middle of
    their box, and its largest side or the row of copies."""
    flat = points.reshape(-1, 3)
    low, high = flat.min(axis=0), flat.max(axis=0)
    return 0.5 * (low + high), max(0.8, 1.3 * float(np.max(high - low)), 0.8 * spacing * count)


def place_camera(vis: Any, target: np.ndarray, span: float, layout: str) -> None:
    """Frame the robots: meshcat 0.3's camera orbits the world origin, so the scene is
    shifted to put ``target`` there (meshcat's grid and axes, which would not follow,
    are hidden). Copies side by side along y are seen from the x side, one beside the
    other."""
    vis["extjac"].set_transform(translation(-target))
    vis["/Grid"].set_property("visible", False)
    vis["/Axes"].set_property("visible", False)
    # the camera's frame is y-up: (a, b, c) here is (a, -c, b) in the world
    where = [0.72, 0.4, 0.24] if layout == "side-by-side" else [0.4, 0.5, 0.5]
    vis["/Cameras/default/rotated/<object>"].set_property("position", [w * span for w in where])


def add_floor(vis: Any, target: np.ndarray, span: float, height: float) -> None:
    """A light square at z = ``height`` (m; 0, or below the lowest the robots reach),
    2 span wide, centred below the middle of the motion (one object: a few bytes)."""
    import meshcat.geometry as g

    vis["extjac/floor"].set_object(g.Box([2.0 * span, 2.0 * span, 0.002]),
                                   g.MeshLambertMaterial(color=0xD8D8D8))
    vis["extjac/floor"].set_transform(translation([target[0], target[1], height - 0.002]))


def translation(p: ArrayLike) -> np.ndarray:
    """The 4 × 4 homogeneous transform of a translation p (m)."""
    T = np.eye(4)
    T[:3, 3] = p
    return T
