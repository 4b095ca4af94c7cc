"""meshcat animations of trajectories on a robot's visual model.

Several algorithms are shown at once — copies of the robot side by side
(``layout="side-by-side"``, the default for several copies: they share their base
and start configuration, so in one place they would hide each other) or
semi-transparent in one place (``"overlay"``) — each with its tool path drawn as a
tube, a marker where it starts and a larger one where it ends (the target). The robot
is drawn from its visual model (meshes decimated for display,
:mod:`extjac.viz.robot_geometry`), or as simple shapes when it has none, and
animated with meshcat's Animation, so it works for any robot :func:`load_robot` loads.

Two outputs:

* :func:`write_animation_html` — a light self-contained page
  (:mod:`extjac.viz.static_page`: meshes stored once, compressed) with a legend and
  play/pause/slider controls; made without a server;
* :func:`build_animation` — a live meshcat server on 127.0.0.1 playing the
  animation; returns the :class:`AnimationScene` (its URL; close it to stop). The
  server is a child process owned by :class:`~extjac.viz.server.MeshcatServer`: it
  listens on 127.0.0.1 only (web and ZeroMQ) and never outlives extjac.
"""

from __future__ import annotations

import contextlib
import io
import os
import warnings
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .._io import write_text_atomic
from .._validation import describe, integer, real
from ..errors import ExtjacWarning, InvalidValueError, ViewerError
from .framing import add_floor, copy_spacing, place_camera, robot_points, scene_view, translation
from .legend import legend_html
from .robot_geometry import LinkShapes, RobotGeometry, copy_material, display_geometry, is_mesh
from .server import MeshcatServer
from .static_page import PAGE_BUDGET_MESHES, PAGE_BUDGET_SHAPES, CommandLog, scene_page
from .tool_path import add_traces

if TYPE_CHECKING:
    from ..robot import Robot
    from ..solver import Trajectory

__all__ = ["AnimationPage", "AnimationScene", "build_animation", "page_budget", "write_animation_html"]

LAYOUTS = ("auto", "overlay", "side-by-side")
#: Seconds to wait for each reply of the meshcat server before giving up on it.
REPLY_TIMEOUT_S = 60.0
#: Frame rates (frames a second) and lengths (s) an animation may have.
MAX_FPS = 120
MIN_SECONDS, MAX_SECONDS = 0.1, 600.0


@dataclass(frozen=True)
class AnimationScene:
    """A meshcat visualizer holding an animated scene.

    Attributes:
        vis: The ``meshcat.Visualizer`` (its server runs on 127.0.0.1).
        url: The viewer's web address.
        frames: Number of animation frames.
        labels: The algorithms shown, in order.
        server: The server child process this scene started (stopped by :meth:`close`).
        layout: The layout drawn ("overlay" or "side-by-side").
    """

    vis: Any
    url: str
    frames: int
    labels: list[str]
    server: MeshcatServer
    layout: str

    def close(self) -> None:
        """Disconnect and stop the meshcat server child process (again: nothing to do)."""
        with contextlib.suppress(Exception):
            self.vis.window.zmq_socket.close(linger=0)
        self.server.close()


@dataclass(frozen=True)
class AnimationPage:
    """A static animation page written.

    Attributes:
        path: The page.
        size: Its size (bytes).
        budget: The size it aims at (bytes): :func:`page_budget`.
        frames: Number of animation frames.
        layout: The layout drawn ("overlay" or "side-by-side").
        triangles: Triangles of one copy's meshes as drawn (0 for primitives or shapes);
            identical meshes (two fingers) count twice, though the page stores them once.
    """

    path: Path
    size: int
    budget: int
    frames: int
    layout: str
    triangles: int

    @property
    def within_budget(self) -> bool:
        """Whether the page is no larger than its budget."""
        return self.size <= self.budget


def page_budget(robot: Robot) -> int:
    """The size (bytes) an animation page of ``robot`` aims at: 5 MB when it is drawn
    from meshes, 1 MB from primitives or simple shapes."""
    meshes = any(is_mesh(o.geometry) for o in robot.visual_model.geometryObjects)
    return PAGE_BUDGET_MESHES if meshes else PAGE_BUDGET_SHAPES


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


@dataclass(frozen=True)
class _Drawn:
    """What :func:`_draw_scene` drew: frames, layout and mesh triangles."""

    frames: int
    layout: str
    triangles: int


def _check(layout: str, trajectories: Mapping[str, Trajectory], fps: object, seconds: object) -> None:
    integer(fps, "fps (frames a second)", minimum=1, maximum=MAX_FPS)
    real(seconds, "seconds", minimum=MIN_SECONDS, maximum=MAX_SECONDS)
    if layout not in LAYOUTS:
        raise InvalidValueError(f"unknown layout {describe(layout)}; expected one of {', '.join(LAYOUTS)}")
    if not trajectories:
        raise InvalidValueError("nothing to animate: no trajectories given")
    for label, traj in trajectories.items():
        if not (np.all(np.isfinite(traj.x)) and np.all(np.isfinite(traj.theta))):
            raise InvalidValueError(f"cannot animate {describe(label)}: its trajectory holds non-finite values")


def _draw_scene(
    vis: Any, robot: Robot, trajectories: Mapping[str, Trajectory], *, frame: str | Sequence[str] | None,
    layout: str, colors: Mapping[str, str] | None, fps: int, seconds: float, alpha: float,
) -> _Drawn:
    """Every copy, its tool paths, the floor, the camera and the animation into ``vis``."""
    from meshcat.animation import Animation

    from ..task_maps import FrameTaskMap
    from .plots import color_of

    labels = list(trajectories)
    frames = [frame] if frame is None or isinstance(frame, str) else list(frame)
    tools = [FrameTaskMap(robot, f, "position") for f in frames]
    n_frames = max(2, round(fps * seconds))
    theta = np.linspace(0.0, max(float(t.theta[-1]) for t in trajectories.values()), n_frames)
    if layout == "auto":
        layout = "side-by-side" if len(labels) > 1 else "overlay"
    Qs = [robot.q_from_x(_resample(traj, theta)) for traj in trajectories.values()]
    points = np.stack([robot_points(robot, Q) for Q in Qs])  # (copies, frames, points, 3)
    spacing = copy_spacing(points) if layout == "side-by-side" else 0.0
    target, span = scene_view(points[:, [0, -1]], spacing, len(labels))
    geometry = display_geometry(robot) if robot.visual_model.ngeoms else []
    opacity = alpha if layout == "overlay" and len(labels) > 1 else 1.0
    copies = []
    for k, label in enumerate(labels):
        colour = (colors or {}).get(label) or color_of(label, k)
        root = f"extjac/{_safe(label)}"
        material = copy_material(colour, opacity, k)
        drawer: RobotGeometry | LinkShapes
        if geometry:
            drawer = RobotGeometry(robot, geometry, vis, root, material)
        else:
            drawer = LinkShapes(robot, tools[0].frame_id, vis, root, material)
        vis[root].set_transform(translation([0.0, spacing * (k - (len(labels) - 1) / 2), 0.0]))
        add_traces(vis, root, tools, trajectories[label], colour, 0.005 * span, k)
        for where in drawer.placements(Qs[k][0]):
            vis[where.node].set_transform(where.matrix)
        copies.append((drawer, Qs[k]))
    anim = Animation(default_framerate=fps)
    _record_frames(vis, anim, copies, n_frames)
    place_camera(vis, target, span, layout)
    add_floor(vis, target, span, min(0.0, float(points[..., 2].min()) - 0.03 * span))
    vis.set_animation(anim, play=True, repetitions=1000)
    return _Drawn(n_frames, layout, sum(g.triangles[1] for g in geometry))


def build_animation(
    robot: Robot,
    trajectories: Mapping[str, Trajectory],
    *,
    frame: str | Sequence[str] | None = None,
    layout: str = "auto",
    colors: Mapping[str, str] | None = None,
    fps: int = 30,
    seconds: float = 6.0,
    alpha: float = 0.55,
) -> AnimationScene:
    """Load one robot copy per trajectory into a new meshcat scene and animate them.

    The scene is served live by a meshcat server on 127.0.0.1 until it is closed.

    Args:
        robot: The :class:`~extjac.robot.Robot`.
        trajectories: {label: :class:`~extjac.solver.Trajectory`} in x coordinates.
        frame: The tool frame whose path is traced (default: the robot's default), or
            several frames (a multi-frame task): every one's path is traced, the first
            places the camera and ends the simple shapes.
        layout: ``"auto"`` (side by side for several copies, else in place),
            ``"overlay"`` (semi-transparent copies in one place) or ``"side-by-side"``
            (copies spaced along y, opaque).
        colors: {label: '#rrggbb'} (default: the figures' colours).
        fps, seconds: Frame rate (an integer in [1, MAX_FPS] frames a second) and
            length (s, in [MIN_SECONDS, MAX_SECONDS]) of the animation; the θ range of
            the longest trajectory is mapped onto it.
        alpha: Opacity of the copies in the overlay layout.

    Returns:
        The :class:`AnimationScene` (close it to stop the server).

    Raises:
        InvalidValueError: An unknown layout, a frame rate or length out of range, no
            trajectories, or one with non-finite values.
        ViewerError: The meshcat server cannot be started, or stops answering.
    """
    _check(layout, trajectories, fps, seconds)
    vis, server = _start_visualizer()
    try:
        with _server_replies():
            drawn = _draw_scene(vis, robot, trajectories, frame=frame, layout=layout, colors=colors, fps=fps,
                                seconds=seconds, alpha=alpha)
    except BaseException:  # Ctrl-C too: the server goes with the scene
        server.close()
        with contextlib.suppress(Exception):
            vis.window.zmq_socket.close(linger=0)
        raise
    return AnimationScene(vis, vis.url(), drawn.frames, list(trajectories), server, drawn.layout)


def write_animation_html(
    robot: Robot, trajectories: Mapping[str, Trajectory], path: str | os.PathLike[str],
    drift: Mapping[str, float] | None = None, **options: Any,
) -> AnimationPage:
    """Write a self-contained static HTML animation (no server needed to make or view
    it), with a legend on the page: each method's colour (the figures'), name and
    velocity norm ∫‖dx/dθ‖² dθ, and its drift when given; and play/pause and a frame
    slider (``page.html#frame=K`` opens it paused at frame K). The page is written
    atomically.

    Args:
        robot, trajectories: As for :func:`build_animation`.
        path: The page to write.
        drift: {label: the largest ‖x − x0‖ after a loop (rad)} for the legend, or None.
        options: :func:`build_animation`'s keyword options.

    Returns:
        The :class:`AnimationPage`: where, its size against its budget, the layout drawn.

    Warns:
        ExtjacWarning: The page is larger than its :func:`page_budget`.
    """
    import meshcat

    options = {"frame": None, "layout": "auto", "colors": None, "fps": 30, "seconds": 6.0, "alpha": 0.55,
               **options}
    _check(options["layout"], trajectories, options["fps"], options["seconds"])
    log = CommandLog()
    drawn = _draw_scene(meshcat.Visualizer(window=log), robot, trajectories, **options)
    legend = legend_html(trajectories, options["colors"], drift)
    text = scene_page(log.commands, title=f"extjac: {robot.name}", frames=drawn.frames, fps=options["fps"],
                      overlay=legend)
    written = write_text_atomic(path, text)
    result = AnimationPage(written, written.stat().st_size, page_budget(robot), drawn.frames, drawn.layout,
                           drawn.triangles)
    if not result.within_budget:
        warnings.warn(f"the animation page {written} is {result.size / 1e6:.2f} MB, above its "
                      f"{result.budget / 1e6:g} MB budget (fewer frames a second, seconds or methods make "
                      "it lighter)",
                      ExtjacWarning, stacklevel=2)
    return result


def _record_frames(vis: Any, anim: Any, copies: list[tuple[RobotGeometry | LinkShapes, np.ndarray]],
                   n_frames: int) -> None:
    """Every copy's placements in every animation frame: position and rotation, and the
    scale as a track of its own where a placement carries one (meshcat's recorder
    drops it from the transform)."""
    for f in range(n_frames):
        with anim.at_frame(vis, f) as frame_vis:
            for drawer, Q in copies:
                for where in drawer.placements(Q[f]):
                    T = where.matrix
                    if where.scaled:
                        scale = np.linalg.norm(T[:3, :3], axis=0)
                        T = T.copy()
                        T[:3, :3] = T[:3, :3] / scale
                        frame_vis[where.node].set_property("scale", "vector3", scale.tolist())
                    frame_vis[where.node].set_transform(T)


def _safe(label: str) -> str:
    """A label as a meshcat path component."""
    return "".join(c if c.isalnum() or c in "-_" else "_" for c in label) or "robot"
