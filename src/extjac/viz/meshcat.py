"""meshcat animations of trajectories on a robot's visual model.

Several algorithms are shown at once — semi-transparent copies of the robot in one
place (``layout="overlay"``) or side by side (``"side-by-side"``) — each with a trace
of its tool path. The robot is drawn through Pinocchio's MeshcatVisualizer and
animated with meshcat's Animation, so it works for any robot :func:`load_robot`
loads, meshes included. A robot without visual geometry (a URDF whose meshes could
not be found) is drawn as simple shapes instead: a sphere at every joint and a
cylinder between successive joint origins, up to the traced tool frame.

Two outputs:

* :func:`write_animation_html` — a self-contained static HTML page (meshcat's
  static export: viewer code, geometry and animation inline) that opens in a
  browser with no server;
* :func:`build_animation` — a live meshcat server on 127.0.0.1 playing the
  animation; returns the :class:`AnimationScene` (its URL; close it to stop).

Both run a meshcat server, a child process owned by
:class:`~extjac.viz.server.MeshcatServer`: it listens on 127.0.0.1 only (web and
ZeroMQ) and never outlives extjac.
"""

from __future__ import annotations

import contextlib
import io
import os
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from .._io import write_text_atomic
from .._validation import describe
from ..errors import InvalidValueError, ViewerError
from .server import MeshcatServer

if TYPE_CHECKING:
    from ..robot import Robot
    from ..solver import Trajectory
    from ..task_maps import FrameTaskMap

__all__ = ["AnimationScene", "build_animation", "hex_to_rgba", "legend_html", "write_animation_html"]

LAYOUTS = ("overlay", "side-by-side")
#: Seconds to wait for each reply of the meshcat server before giving up on it.
REPLY_TIMEOUT_S = 60.0


def hex_to_rgba(color: str, alpha: float = 1.0) -> list[float]:
    """'#rrggbb' → [r, g, b, alpha] in 0..1."""
    c = color.lstrip("#")
    return [int(c[i : i + 2], 16) / 255 for i in (0, 2, 4)] + [float(alpha)]


@dataclass(frozen=True)
class AnimationScene:
    """A meshcat visualizer holding an animated scene.

    Attributes:
        vis: The ``meshcat.Visualizer`` (its server runs on 127.0.0.1).
        url: The viewer's web address.
        frames: Number of animation frames.
        labels: The algorithms shown, in order.
        server: The server child process this scene started (stopped by :meth:`close`).
    """

    vis: Any
    url: str
    frames: int
    labels: list[str]
    server: MeshcatServer

    def close(self) -> None:
        """Disconnect and stop the meshcat server child process (again: nothing to do)."""
        with contextlib.suppress(Exception):
            self.vis.window.zmq_socket.close(linger=0)
        self.server.close()


def _start_visualizer() -> tuple[Any, MeshcatServer]:
    """A new ``meshcat.Visualizer`` connected to a new loopback server child process."""
    try:
        import meshcat
        import zmq
    except ImportError as exc:  # pragma: no cover - a declared dependency
        raise ViewerError(f"meshcat is not importable: {exc}") from None
    server = MeshcatServer()
    try:
        with contextlib.redirect_stdout(io.StringIO()):  # meshcat prints the URL
            vis = meshcat.Visualizer(zmq_url=server.zmq_url)  # connects; starts no server of its own
        # a server that stops answering is an error, not a hang
        vis.window.zmq_socket.setsockopt(zmq.RCVTIMEO, round(1000 * REPLY_TIMEOUT_S))
        vis.window.zmq_socket.setsockopt(zmq.LINGER, 0)
    except BaseException as exc:
        server.close()
        if isinstance(exc, Exception):
            raise ViewerError(f"cannot connect to the meshcat server at {server.zmq_url}: {exc}") from None
        raise
    return vis, server


@contextlib.contextmanager
def _server_replies() -> Iterator[None]:
    """ZeroMQ failures of the calls inside (no reply in time, a closed socket) as ViewerError."""
    import zmq

    try:
        yield
    except zmq.ZMQError as exc:
        reason = f"no reply within {REPLY_TIMEOUT_S:g} s" if isinstance(exc, zmq.Again) else str(exc)
        raise ViewerError(f"the meshcat server stopped answering: {reason}") from None


def _resample(traj: Trajectory, theta: np.ndarray) -> np.ndarray:
    """x(θ) of a trajectory at the given θ, holding its last configuration after it ends."""
    t = np.clip(theta, traj.theta[0], traj.theta[-1])
    return np.stack([np.interp(t, traj.theta, traj.x[:, j]) for j in range(traj.x.shape[1])], axis=1)


def build_animation(
    robot: Robot,
    trajectories: Mapping[str, Trajectory],
    *,
    frame: str | Sequence[str] | None = None,
    layout: str = "overlay",
    colors: Mapping[str, str] | None = None,
    fps: int = 30,
    seconds: float = 6.0,
    alpha: float = 0.55,
    trace_points: int = 60,
) -> AnimationScene:
    """Load one robot copy per trajectory into a new meshcat scene and animate them.

    The scene is served live by a meshcat server on 127.0.0.1 until it is closed.

    Args:
        robot: The :class:`~extjac.robot.Robot`.
        trajectories: {label: :class:`~extjac.solver.Trajectory`} in x coordinates.
        frame: The tool frame whose path is traced (default: the robot's default), or
            several frames (a multi-frame task): every one's path is traced, the first
            places the camera and ends the simple shapes.
        layout: ``"overlay"`` (semi-transparent copies in one place) or
            ``"side-by-side"`` (copies spaced along y, opaque).
        colors: {label: '#rrggbb'} (default: the figures' colours).
        fps, seconds: Frame rate and length of the animation (the θ range of the
            longest trajectory is mapped onto it).
        alpha: Opacity of the copies in the overlay layout.
        trace_points: Number of markers along each tool path.

    Returns:
        The :class:`AnimationScene` (close it to stop the server).

    Raises:
        InvalidValueError: An unknown layout, or no trajectories.
        ViewerError: The meshcat server cannot be started, or stops answering.
    """
    from meshcat.animation import Animation

    from ..task_maps import FrameTaskMap
    from .plots import color_of

    if layout not in LAYOUTS:
        raise InvalidValueError(f"unknown layout {describe(layout)}; expected one of {', '.join(LAYOUTS)}")
    if not trajectories:
        raise InvalidValueError("nothing to animate: no trajectories given")
    labels = list(trajectories)
    frames = [frame] if frame is None or isinstance(frame, str) else list(frame)
    tools = [FrameTaskMap(robot, f, "position") for f in frames]
    tool = tools[0]
    n_frames = max(2, round(fps * seconds))
    theta_end = max(float(t.theta[-1]) for t in trajectories.values())
    theta = np.linspace(0.0, theta_end, n_frames)

    vis, server = _start_visualizer()
    scene = AnimationScene(vis, vis.url(), n_frames, labels, server)
    try:
        with _server_replies():
            spacing = _spacing(tool, trajectories) if layout == "side-by-side" else 0.0
            opacity = alpha if layout == "overlay" and len(labels) > 1 else 1.0
            copies = []
            for k, label in enumerate(labels):
                colour = (colors or {}).get(label) or color_of(label, k)
                offset = spacing * (k - (len(labels) - 1) / 2) if layout == "side-by-side" else 0.0
                root = f"extjac/{_safe(label)}"
                copies.append(_add_copy(vis, robot, tools, trajectories[label], theta, root, colour, opacity,
                                        offset, trace_points))
            anim = Animation(default_framerate=fps)
            _record_frames(vis, anim, copies, n_frames)
            _place_camera(vis, tool, trajectories, spacing, len(labels))
            vis.set_animation(anim, play=True, repetitions=1000)
    except BaseException:  # Ctrl-C too: the server goes with the scene
        scene.close()
        raise
    return scene


def _add_copy(
    vis: Any,
    robot: Robot,
    tools: list[FrameTaskMap],
    trajectory: Trajectory,
    theta: np.ndarray,
    root: str,
    colour: str,
    opacity: float,
    offset: float,
    trace_points: int,
) -> tuple[Any, np.ndarray]:
    """One robot copy under ``root`` in ``colour``, shifted by ``offset`` (m) along y,
    with the trace of each tool's path (``trace_points`` markers); shown at its first
    configuration.

    Returns:
        (its Pinocchio ``MeshcatVisualizer``, or its simple shapes when the robot has
        no visual geometry; its configurations q at the frames' θ).
    """
    if robot.visual_model.ngeoms == 0:
        shapes = _LinkShapes(robot, tools[0].frame_id, vis, root, colour, opacity)
        vis[root].set_transform(_translation([0.0, offset, 0.0]))
        Q_shapes = robot.q_from_x(_resample(trajectory, theta))
        _add_traces(vis, root, tools, trajectory, colour, trace_points)
        shapes.display(Q_shapes[0])
        return shapes, Q_shapes

    from pinocchio.visualize import MeshcatVisualizer

    viz = MeshcatVisualizer(robot.model, robot.collision_model, robot.visual_model)
    viz.initViewer(viewer=vis)
    with contextlib.redirect_stderr(io.StringIO()):
        viz.loadViewerModel(rootNodeName=root, visual_color=hex_to_rgba(colour, opacity))
    vis[root].set_transform(_translation([0.0, offset, 0.0]))
    Q = robot.q_from_x(_resample(trajectory, theta))
    _add_traces(vis, root, tools, trajectory, colour, trace_points)
    viz.display(Q[0])
    return viz, Q


def _y_to(direction: np.ndarray) -> np.ndarray:
    """The rotation (3, 3) taking the y axis (meshcat's cylinder axis) to a unit vector."""
    y = np.array([0.0, 1.0, 0.0])
    c = float(y @ direction)
    if c < -1.0 + 1e-12:
        return np.diag([1.0, -1.0, -1.0])  # half a turn about x
    v = np.cross(y, direction)
    K = np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])
    return np.eye(3) + K + K @ K / (1.0 + c)


class _LinkShapes:
    """A robot without visual geometry, drawn as simple shapes under ``root/shapes``.

    A sphere at every joint frame and at the tool frame, and a cylinder between
    the origins of each joint and its parent (the first from the world origin) and
    from the tool's joint to the tool frame, stretched to their distance in every
    frame (a prismatic joint changes it). Sizes follow the robot's reach: the
    spheres' radius is 2.5 % of the summed link lengths at the zero configuration
    (8 mm to 40 mm), the cylinders' 60 % of that.

    Like Pinocchio's ``MeshcatVisualizer`` it has a ``viewer`` it draws into and
    ``display(q)``, so the animation records it in the same way.
    """

    def __init__(self, robot: Robot, tool_frame: int, viewer: Any, root: str, colour: str, opacity: float):
        import meshcat.geometry as g

        self.viewer = viewer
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
        material = g.MeshLambertMaterial(color=int(colour.lstrip("#"), 16), opacity=opacity,
                                         transparent=opacity < 1.0)
        self._joints = [f"joint{j:03d}" for j in range(1, model.njoints)] + ["joint_tool"]
        for node in self._joints:
            viewer[f"{root}/shapes/{node}"].set_object(g.Sphere(radius), material)
        for node, _, _ in self._links:  # unit height, stretched by display()
            viewer[f"{root}/shapes/{node}"].set_object(g.Cylinder(1.0, 0.6 * radius), material)

    def display(self, q: np.ndarray) -> None:
        """Place every shape at configuration q (nq,)."""
        import pinocchio as pin

        model, data = self._model, self._data
        pin.forwardKinematics(model, data, q)
        tool = pin.updateFramePlacement(model, data, self._tool).homogeneous
        frames = [data.oMi[j].homogeneous for j in range(1, model.njoints)] + [tool]
        for node, T in zip(self._joints, frames, strict=True):
            self.viewer[f"{self._root}/shapes/{node}"].set_transform(T)
        for node, parent, child in self._links:
            a = data.oMi[parent].translation
            b = tool[:3, 3] if child < 0 else data.oMi[child].translation
            length = float(np.linalg.norm(b - a))
            T = np.eye(4)
            if length > 1e-9:  # a zero-length link is a zero-height cylinder
                T[:3, :3] = _y_to((b - a) / length)
            T[:3, :3] = T[:3, :3] @ np.diag([1.0, max(length, 1e-9), 1.0])
            T[:3, 3] = 0.5 * (a + b)
            self.viewer[f"{self._root}/shapes/{node}"].set_transform(T)


def _add_traces(vis: Any, root: str, tools: list[FrameTaskMap], trajectory: Trajectory, colour: str,
                trace_points: int) -> None:
    """Each tool's path along the trajectory: the first under ``trace``, the others under ``trace2``, ..."""
    for i, tool in enumerate(tools):
        _add_trace(vis, root, tool.kinematics(trajectory.x).position, colour, trace_points,
                   "trace" if i == 0 else f"trace{i + 1}")


def _add_trace(vis: Any, root: str, path_xyz: np.ndarray, colour: str, trace_points: int,
               node: str = "trace") -> None:
    """The tool path (K, 3), as a line and markers, in the copy's frame, under ``root/node``."""
    import meshcat.geometry as g

    rgb = np.array(hex_to_rgba(colour)[:3])
    vis[f"{root}/{node}/line"].set_object(
        g.Line(g.PointsGeometry(path_xyz.T, color=np.repeat(rgb[:, None], len(path_xyz), axis=1)),
               g.LineBasicMaterial(vertexColors=True, linewidth=3))
    )
    marks = path_xyz[np.linspace(0, len(path_xyz) - 1, min(trace_points, len(path_xyz))).astype(int)]
    sphere = g.Sphere(0.018)
    material = g.MeshLambertMaterial(color=int(colour.lstrip("#"), 16))
    for i, p in enumerate(marks):
        marker = vis[f"{root}/{node}/marker{i:03d}"]
        marker.set_object(sphere, material)
        marker.set_transform(_translation(p))


def _record_frames(vis: Any, anim: Any, copies: list[tuple[Any, np.ndarray]], n_frames: int) -> None:
    """Every copy's configuration in every animation frame.

    Pinocchio's visualizer draws into its ``viewer``; pointing it at the frame's
    recorder for one call records the display instead of sending it.
    """
    for f in range(n_frames):
        with anim.at_frame(vis, f) as frame_vis:
            for viz, Q in copies:
                live = viz.viewer
                viz.viewer = frame_vis
                try:
                    viz.display(Q[f])
                finally:
                    viz.viewer = live


def _safe(label: str) -> str:
    """A label as a meshcat path component."""
    return "".join(c if c.isalnum() or c in "-_" else "_" for c in label) or "robot"


def _spacing(tool: FrameTaskMap, trajectories: Mapping[str, Trajectory]) -> float:
    """Distance between side-by-side copies: the reach of the tool plus a margin."""
    x = next(iter(trajectories.values())).x[0]
    reach = float(np.linalg.norm(tool.kinematics(x).position[0][:2]))
    return max(0.6, 2.2 * reach)


def _place_camera(
    vis: Any, tool: FrameTaskMap, trajectories: Mapping[str, Trajectory], spacing: float, count: int
) -> None:
    """Frame the robots: meshcat 0.3's camera orbits the world origin, so the scene is
    shifted to put the middle of the motion there (meshcat's grid, which would not
    follow, is hidden; a floor of our own at z = 0 moves with the scene)."""
    points = np.vstack([tool.kinematics(t.x[[0, -1]]).position for t in trajectories.values()])
    target = points.mean(axis=0)
    target[2] *= 0.55
    reach = float(np.max(np.linalg.norm(points, axis=1)))
    span = max(1.2, 1.6 * reach, 0.8 * spacing * count)
    shift = _translation(-target)
    vis["extjac"].set_transform(shift)
    vis["/Grid"].set_property("visible", False)
    _add_floor(vis, target, span)
    vis["/Axes"].set_property("visible", False)
    # the camera's frame is y-up: (a, b, c) here is (a, -c, b) in the world
    vis["/Cameras/default/rotated/<object>"].set_property("position", [0.4 * span, 0.5 * span, 0.5 * span])


def _add_floor(vis: Any, target: np.ndarray, span: float) -> None:
    """A light square at the world's z = 0 under the robots (one object: a few bytes of
    the page), 2 span wide, centred below the middle of the motion."""
    import meshcat.geometry as g

    vis["extjac/floor"].set_object(g.Box([2.0 * span, 2.0 * span, 0.002]),
                                   g.MeshLambertMaterial(color=0xD8D8D8))
    vis["extjac/floor"].set_transform(_translation([target[0], target[1], -0.002]))


def _translation(p: ArrayLike) -> np.ndarray:
    """The 4 × 4 homogeneous transform of a translation p (m)."""
    T = np.eye(4)
    T[:3, 3] = p
    return T


def write_animation_html(
    robot: Robot, trajectories: Mapping[str, Trajectory], path: str | os.PathLike[str],
    drift: Mapping[str, float] | None = None, **options: Any,
) -> Path:
    """Write a self-contained static HTML animation (no server needed to view it), with
    a legend on the page: each method's colour (the figures'), name and velocity norm
    ∫‖dx/dθ‖² dθ, and its drift when given.

    Takes the options of :func:`build_animation`; its server is stopped once the page
    is exported. The page is written atomically.

    Args:
        robot, trajectories: As for :func:`build_animation`.
        path: The page to write.
        drift: {label: the largest ‖x − x0‖ after a loop (rad)} for the legend, or None.
        options: :func:`build_animation`'s keyword options.

    Returns:
        The path written.
    """
    scene = build_animation(robot, trajectories, **options)
    try:
        with _server_replies():
            html = scene.vis.static_html()
    finally:
        scene.close()
    legend = legend_html(trajectories, options.get("colors"), drift)
    return write_text_atomic(path, html.replace("</body>", legend + "</body>", 1))


def legend_html(
    trajectories: Mapping[str, Trajectory], colors: Mapping[str, str] | None = None,
    drift: Mapping[str, float] | None = None,
) -> str:
    """The page's legend: a box in the top-left corner, one row a method (its colour as
    in :func:`build_animation` and the figures, its name, velocity norm, drift)."""
    import html as markup

    from .plots import color_of

    rows = []
    for k, (label, traj) in enumerate(trajectories.items()):
        colour = (colors or {}).get(label) or color_of(label, k)
        moved = "" if drift is None or label not in drift else f", drift {drift[label]:.2g} rad"
        rows.append(f"<div><span style='display:inline-block;width:14px;height:14px;background:{colour};"
                    f"margin-right:6px;vertical-align:middle'></span>{markup.escape(label)}: velocity norm "
                    f"{traj.velocity_norm:.4g}{moved}</div>")
    return ("<div id='extjac-legend' style='position:fixed;top:10px;left:10px;z-index:10;background:rgba(255,255,"
            "255,0.92);padding:8px 10px;border-radius:6px;font:14px system-ui,sans-serif;color:#222'>"
            + "".join(rows) + "</div>")

