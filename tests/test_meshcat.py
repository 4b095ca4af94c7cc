"""meshcat animations: the static page, the live server, and a real headless browser."""

from __future__ import annotations

import contextlib
import io
import os
import signal

import numpy as np
import psutil
import pytest

import extjac
from browser import LOADED, browser
from extjac import polycrank as pc
from extjac.errors import ExtjacWarning, InvalidValueError, ViewerError
from extjac.inverses import PseudoInverse
from extjac.solver import SolveOptions, solve
from extjac.viz.meshcat import build_animation, write_animation_html
from extjac.viz.server import MeshcatServer

#: The animation has played for a while by itself (3 s, or half of a shorter one).
PLAYED = "window.extjacViewer.animator.time >= Math.min(3, window.extjacViewer.animator.duration / 2)"


def changed(a, b):
    return int(np.count_nonzero(np.abs(a - b).sum(axis=2) > 30))


@pytest.fixture(scope="module")
def problem1(problem1_trajectories):
    return problem1_trajectories


def page_data(page):
    """(the commands, the buffers as numpy arrays) a page replays: the format the page's
    loader reads, decoded here on its own (base64, gzip, JSON with array references)."""
    import base64
    import gzip
    import json
    import re

    text = page.read_text()

    def part(name):
        found = re.search(rf"<script type='application/octet-stream' id='{name}'>([A-Za-z0-9+/=]+)</script>", text)
        assert found, f"no {name} in {page}"
        return gzip.decompress(base64.b64decode(found.group(1)))

    scene = json.loads(part("extjac-scene"))
    blob = part("extjac-buffers")
    arrays = [np.frombuffer(blob, dtype=kind, count=count, offset=offset) for kind, offset, count in scene["buffers"]]
    return scene["commands"], arrays


def commands(page):
    return page_data(page)[0]


def array(ref, arrays):
    return arrays[ref["$b"]]


@pytest.fixture(scope="module")
def pages(polycrank_robot, problem1, tmp_path_factory):
    folder = tmp_path_factory.mktemp("pages")
    robot_page = write_animation_html(polycrank_robot, problem1, folder / "anim.html").path
    # the same robot standing at another configuration (a one-sample "trajectory")
    other = {"pinv": _still(problem1["pinv"], np.array(pc.PROBLEM_2.x0))}
    other_page = write_animation_html(polycrank_robot, other, folder / "other.html").path
    return robot_page, other_page, _empty_page(folder / "empty.html")


def _still(traj, x):
    import dataclasses

    return dataclasses.replace(traj, theta=np.array([0.0, 1.0]), x=np.stack([x, x]))


def _empty_page(path):
    import meshcat

    with MeshcatServer() as server:
        with contextlib.redirect_stdout(io.StringIO()):
            vis = meshcat.Visualizer(zmq_url=server.zmq_url)
        vis["/Grid"].set_property("visible", False)
        vis["/Axes"].set_property("visible", False)
        path.write_text(vis.static_html())
        vis.window.zmq_socket.close(linger=0)
    return path


def test_static_page_is_self_contained_and_made_without_a_server(polycrank_robot, problem1, tmp_path):
    import base64
    import gzip
    import re

    written = write_animation_html(polycrank_robot, problem1, tmp_path / "anim.html")
    assert not psutil.Process().children(recursive=True)  # no meshcat server was started
    html = written.path.read_text()
    assert html.startswith("<!DOCTYPE html>") and written.size == written.path.stat().st_size
    viewer = re.search(r"id='extjac-viewer'>([A-Za-z0-9+/=]+)<", html).group(1)
    assert b"MeshCat" in gzip.decompress(base64.b64decode(viewer))  # meshcat's viewer, inline
    assert "http://" not in html and "https://" not in html.split("extjac-viewer")[0]  # nothing fetched
    cmds = commands(written.path)
    assert {c["type"] for c in cmds} >= {"set_object", "set_transform", "set_property", "set_animation"}


def test_browser_shows_the_robot_and_its_motion(pages, tmp_path):
    robot_page, other_page, empty_page = pages
    with browser(tmp_path) as b:
        empty = b.shot(empty_page.as_uri(), tmp_path / "empty.png", ready=LOADED)
        early = b.shot(robot_page.as_uri(), tmp_path / "early.png")
        late = b.shot(robot_page.as_uri(), tmp_path / "late.png", then=PLAYED)
        other = b.shot(other_page.as_uri(), tmp_path / "other.png")
    pixels = empty.shape[0] * empty.shape[1]
    assert changed(late, empty) > 0.015 * pixels  # the robot is drawn
    assert changed(other, empty) > 0.015 * pixels
    assert changed(late, early) > 200  # the animation plays by itself
    assert changed(other, late) > 200  # another configuration looks different


def test_frames_along_the_tool_path_look_different(pages, tmp_path):
    """``page.html#frame=K`` opens the page paused at frame K: the first frame, one
    half-way along the tool path and the last are three different pictures, and the
    same frame twice is the same picture."""
    page = pages[0]
    with browser(tmp_path) as b:
        def at(frame, name):
            return b.shot(f"{page.as_uri()}#frame={frame}", tmp_path / f"{name}.png")

        first, middle, last, first_again = at(0, "f0"), at(90, "f90"), at(179, "f179"), at(0, "f0b")
    assert changed(middle, first) > 200 and changed(last, middle) > 200 and changed(last, first) > 200
    assert changed(first_again, first) < 20


def test_the_page_has_play_pause_and_a_frame_slider(pages, tmp_path):
    """The controls are in the page as Chromium renders it, and ``#frame=K`` moved the
    slider and its label to frame K (the page's script ran and sought the animation)."""
    with browser(tmp_path) as b:
        dom = b.page_dom(f"{pages[0].as_uri()}#frame=42")
    assert "id=\"extjac-play\"" in dom and "id=\"extjac-time\"" in dom
    assert 'max="179"' in dom and "frame 42 / 179" in dom and 'data-extjac-ready="1"' in dom


def test_page_size_budgets(polycrank_robot, panda_robot, problem1, tmp_path):
    """POLYCRANK's two-method page is under 1 MB; a three-method Panda page with its
    meshes under 5 MB, each mesh stored once for the three copies."""
    poly = write_animation_html(polycrank_robot, problem1, tmp_path / "poly.html")
    assert poly.budget == 1_000_000 and poly.size <= 1_000_000 and poly.within_budget, poly
    task = extjac.FrameTaskMap(panda_robot, "panda_hand", "position")
    x0 = panda_robot.x_reference
    moves = {"pinv": [0.05, 0.05, -0.05], "geometric": [-0.05, 0.08, 0.0], "variational": [0.0, -0.06, 0.06]}
    trajs = {m: solve(task, PseudoInverse(), x0, task.value(x0) + np.array(d),
                      SolveOptions(theta_max=4.0, n_samples=41))
             for m, d in moves.items()}
    panda = write_animation_html(panda_robot, trajs, tmp_path / "panda.html", frame="panda_hand")
    assert panda.budget == 5_000_000 and panda.size <= 5_000_000 and panda.within_budget, panda
    cmds, arrays = page_data(panda.path)
    meshes = [c for c in cmds if c["type"] == "set_object" and "/visuals/" in c["path"]]
    assert len(meshes) == 3 * panda_robot.visual_model.ngeoms
    vertex_refs = {m["object"]["geometries"][0]["data"]["attributes"]["position"]["array"]["$b"] for m in meshes}
    assert len(vertex_refs) <= panda_robot.visual_model.ngeoms  # stored once, not once a copy
    triangles = sum(len(array(m["object"]["geometries"][0]["data"]["index"]["array"], arrays)) // 3
                    for m in meshes[: panda_robot.visual_model.ngeoms])
    assert triangles == panda.triangles and 40_000 < triangles <= 62_000


def test_a_page_above_its_budget_says_so(polycrank_robot, problem1, tmp_path):
    with pytest.warns(ExtjacWarning, match=r"above its 1 MB budget"):
        page = write_animation_html(polycrank_robot, problem1, tmp_path / "long.html", seconds=120.0)
    assert not page.within_budget and page.path.is_file()


def test_layouts(polycrank_robot, problem1, tmp_path):
    """Several copies stand side by side by default (they share their base and start),
    one copy in place; overlaid copies are pushed apart in depth (polygon offsets), so
    their coincident faces do not z-fight."""
    auto = write_animation_html(polycrank_robot, problem1, tmp_path / "auto.html")
    single = write_animation_html(polycrank_robot, {"pinv": problem1["pinv"]}, tmp_path / "one.html")
    overlay = write_animation_html(polycrank_robot, problem1, tmp_path / "overlay.html", layout="overlay")
    assert (auto.layout, single.layout, overlay.layout) == ("side-by-side", "overlay", "overlay")

    def roots(page):
        return {c["path"]: c["matrix"][13] for c in commands(page.path) if c["type"] == "set_transform"
                and c["path"] in ("/meshcat/extjac/pinv", "/meshcat/extjac/eq28")}

    side = roots(auto)
    assert side["/meshcat/extjac/pinv"] == -side["/meshcat/extjac/eq28"] != 0.0  # y offsets about the middle
    assert set(roots(overlay).values()) == {0.0}

    def offsets(page, label):
        return {(c["object"]["materials"][0]["polygonOffsetFactor"], c["object"]["materials"][0]["opacity"])
                for c in commands(page.path) if c["type"] == "set_object"
                and c["path"].startswith(f"/meshcat/extjac/{label}/visuals/")}

    assert offsets(overlay, "pinv") == {(0.0, 0.55)} and offsets(overlay, "eq28") == {(1.0, 0.55)}
    assert offsets(auto, "eq28") == {(1.0, 1.0)}


def test_the_tool_path_is_a_tube_with_start_and_target_markers(polycrank_robot, problem1, tmp_path):
    """Each copy's tool path is a tube (not a one-pixel line) whose rings sit on the
    path of the tool frame, a sphere where it starts and a larger, near-black one at
    its end."""
    page = write_animation_html(polycrank_robot, problem1, tmp_path / "path.html").path
    cmds, arrays = page_data(page)
    objects = {c["path"]: c["object"] for c in cmds if c["type"] == "set_object"}
    placed = {c["path"]: np.array(c["matrix"]).reshape(4, 4).T for c in cmds if c["type"] == "set_transform"}
    tool = extjac.FrameTaskMap(polycrank_robot, "tool", "position")
    path = tool.kinematics(problem1["pinv"].x).position
    tube = objects["/meshcat/extjac/pinv/trace/tube"]["geometries"][0]["data"]
    vertices = array(tube["attributes"]["position"]["array"], arrays).reshape(-1, 3)
    distance = np.min(np.linalg.norm(vertices[:, None, :] - path[None, :, :], axis=2), axis=1)
    radius = distance.max()
    assert 0.005 < radius < 0.05 and np.all(distance > 0.9 * radius)  # every vertex on a ring about the path
    start = objects["/meshcat/extjac/pinv/trace/start"]["geometries"][0]["radius"]
    end = objects["/meshcat/extjac/pinv/trace/end"]
    assert np.isclose(start, 2 * radius, rtol=0.05)
    assert np.isclose(end["geometries"][0]["radius"], 3 * radius, rtol=0.05)
    assert end["materials"][0]["color"] == 0x202020
    assert np.allclose(placed["/meshcat/extjac/pinv/trace/end"][:3, 3], path[-1], atol=1e-6)
    assert np.allclose(placed["/meshcat/extjac/pinv/trace/start"][:3, 3], path[0], atol=1e-6)


def test_animation_keys_are_float32_arrays_of_every_frame(polycrank_robot, problem1, tmp_path):
    """Each animated node's track holds one float32 key a frame, and its last position
    is where Pinocchio places that geometry at the trajectory's end."""
    import pinocchio as pin

    page = write_animation_html(polycrank_robot, problem1, tmp_path / "keys.html", seconds=1.0).path
    cmds, arrays = page_data(page)
    (animation,) = [c for c in cmds if c["type"] == "set_animation"]
    name = polycrank_robot.visual_model.geometryObjects[3].name
    clip = next(a["clip"] for a in animation["animations"] if a["path"] == f"/meshcat/extjac/eq28/visuals/{name}")
    position = next(t for t in clip["tracks"] if t["name"] == ".position")
    times, values = array(position["times"], arrays), array(position["values"], arrays).reshape(-1, 3)
    assert times.dtype == np.float32 and np.array_equal(times, np.arange(30, dtype=np.float32))
    model, visual = polycrank_robot.model, polycrank_robot.visual_model
    data, vdata = model.createData(), pin.GeometryData(visual)
    pin.forwardKinematics(model, data, polycrank_robot.q_from_x(problem1["eq28"].x[-1]))
    pin.updateGeometryPlacements(model, data, visual, vdata)
    side = next(c["matrix"][13] for c in cmds if c["type"] == "set_transform" and c["path"] == "/meshcat/extjac/eq28")
    assert np.allclose(values[-1], vdata.oMg[3].translation, atol=1e-5)  # in the copy's frame
    assert side != 0.0  # which is itself shifted


def test_animation_of_a_mesh_robot(panda_robot, tmp_path):
    """Panda's meshes, decimated for display, in a side-by-side page Chromium renders."""
    task = extjac.FrameTaskMap(panda_robot, "panda_hand", "position")
    x0 = panda_robot.x_reference
    traj = solve(task, PseudoInverse(), x0, task.value(x0) + np.array([0.05, 0.05, -0.05]),
                 SolveOptions(theta_max=4.0, n_samples=41))
    page = write_animation_html(panda_robot, {"pinv": traj, "copy": traj}, tmp_path / "panda.html",
                                frame="panda_hand", seconds=1.0)
    assert page.layout == "side-by-side" and 0 < page.triangles <= 62_000
    kinds = {c["object"]["geometries"][0]["type"] for c in commands(page.path)
             if c["type"] == "set_object" and "/visuals/" in c["path"]}
    assert kinds == {"BufferGeometry"}


def test_live_server_binds_to_loopback(polycrank_robot, problem1):
    scene = build_animation(polycrank_robot, problem1, seconds=1.0)
    try:
        assert scene.url.startswith("http://127.0.0.1:")
        assert scene.vis.window.zmq_url.startswith("tcp://127.0.0.1:")
        assert scene.frames == 30 and scene.labels == ["pinv", "eq28"]
        # the scene's own server, nothing listening beyond loopback (the socket table)
        server = psutil.Process(scene.server.pid)
        assert scene.vis.window.server_proc is None
        sockets = [c.laddr for c in server.net_connections(kind="inet") if c.status == psutil.CONN_LISTEN]
        assert len(sockets) == 2 and {a.ip for a in sockets} == {"127.0.0.1"}, sockets
    finally:
        scene.close()
    assert not scene.server.running and not server.is_running()
    scene.close()  # again: nothing to do


def test_a_dead_server_is_a_viewer_error(polycrank_robot, problem1, tmp_path):
    """A server killed behind extjac's back: a ViewerError naming it, no page, no process."""
    import zmq

    from extjac.viz import meshcat as viewer

    scene = build_animation(polycrank_robot, problem1, seconds=0.2)
    try:
        os.kill(scene.server.pid, signal.SIGKILL)
        scene.vis.window.zmq_socket.setsockopt(zmq.RCVTIMEO, 200)  # instead of REPLY_TIMEOUT_S
        with pytest.raises(ViewerError, match=r"the meshcat server stopped answering"), \
                viewer._server_replies():
            scene.vis.static_html()
    finally:
        scene.close()
    assert not psutil.Process().children(recursive=True)


def test_bad_layout(polycrank_robot, problem1):
    with pytest.raises(extjac.ExtjacError, match="unknown layout 'stacked'"):
        build_animation(polycrank_robot, problem1, layout="stacked")
    with pytest.raises(extjac.ExtjacError, match="nothing to animate"):
        build_animation(polycrank_robot, {})


# ------------------------------------------------------------- robots without visual geometry


@pytest.fixture(scope="module")
def bare_robot(polycrank_robot):
    """POLYCRANK's kinematics with no geometry at all (as when its meshes are missing)."""
    bare = extjac.load_robot(polycrank_robot.model, joint_map=polycrank_robot.joint_map, name="bare")
    assert bare.visual_model.ngeoms == 0
    return bare


@pytest.fixture(scope="module")
def shapes_page(bare_robot, problem1, tmp_path_factory):
    return write_animation_html(bare_robot, problem1, tmp_path_factory.mktemp("shapes") / "shapes.html").path


def test_a_robot_without_meshes_is_drawn_as_simple_shapes(bare_robot, problem1, shapes_page, pages):
    cmds = commands(shapes_page)
    njoints = bare_robot.model.njoints
    for label in problem1:
        root = f"/meshcat/extjac/{label}/shapes/"
        kinds = [c["object"]["geometries"][0]["type"] for c in cmds
                 if c["type"] == "set_object" and c["path"].startswith(root)]
        # a sphere at every joint and the tool, a cylinder from each joint's parent and to the tool
        assert kinds.count("SphereGeometry") == njoints and kinds.count("CylinderGeometry") == njoints
    animated = {a["path"] for c in cmds if c["type"] == "set_animation" for a in c["animations"]}
    assert {f"/meshcat/extjac/pinv/shapes/joint{j:03d}" for j in range(1, njoints)} <= animated
    assert "/meshcat/extjac/eq28/shapes/link_tool" in animated
    # the tool's sphere starts where the tool is
    first = next(c for c in cmds if c["type"] == "set_transform" and c["path"].endswith("pinv/shapes/joint_tool"))
    tool = extjac.FrameTaskMap(bare_robot, "tool", "position").value(problem1["pinv"].x[0])
    assert np.allclose(first["matrix"][12:15], tool, atol=1e-12)
    # a robot with visuals is drawn from them, as before
    assert not any("/shapes/" in c.get("path", "") for c in commands(pages[0]))


def test_browser_shows_the_simple_shapes_moving(shapes_page, pages, tmp_path):
    with browser(tmp_path) as b:
        empty = b.shot(pages[2].as_uri(), tmp_path / "empty.png", ready=LOADED)
        early = b.shot(shapes_page.as_uri(), tmp_path / "early.png")
        late = b.shot(shapes_page.as_uri(), tmp_path / "late.png", then=PLAYED)
    pixels = empty.shape[0] * empty.shape[1]
    assert changed(late, empty) > 0.005 * pixels  # the arm is drawn
    assert changed(late, early) > 100  # and moves


def test_animation_of_a_urdf_whose_meshes_are_missing(tmp_path):
    import warnings

    from test_urdf import tinybot

    urdf = tmp_path / "tinybot.urdf"
    urdf.write_text(tinybot())
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ExtjacWarning)
        robot = extjac.load_robot(urdf)
    task = extjac.FrameTaskMap(robot, "tip", "position")
    x0 = np.array([0.2, 0.5, -0.6, 0.4])
    traj = solve(task, PseudoInverse(), x0, task.value(x0) + np.array([0.02, 0.02, -0.02]),
                 SolveOptions(theta_max=2.0, n_samples=21))
    page = write_animation_html(robot, {"pinv": traj}, tmp_path / "tiny.html", frame="tip", seconds=0.5).path
    kinds = [c["object"]["geometries"][0]["type"] for c in commands(page) if c["type"] == "set_object"
             and "/shapes/" in c["path"]]
    assert kinds.count("SphereGeometry") == 5 and kinds.count("CylinderGeometry") == 5


def test_the_legend_is_on_the_rendered_page(polycrank_robot, problem1, tmp_path):
    """Every method's name, how its run ended, velocity norm and drift are in the page's DOM as Chromium
    renders it (not only in meshcat's scene tree), in a box whose colour swatches, the
    figures' colours, are drawn in the top-left corner of the screenshot; a floor is
    drawn under the robots."""
    from extjac.viz.plots import COLORS

    trajs = {k: problem1[k] for k in ("pinv", "eq28")}
    page = write_animation_html(polycrank_robot, trajs, tmp_path / "legend.html",
                                drift={"pinv": 0.16, "eq28": 1e-11}).path
    with browser(tmp_path) as b:
        dom = b.page_dom(page.as_uri())
        px = b.shot(page.as_uri(), tmp_path / "legend.png")
    outcomes = {"pinv": "not repeatable", "eq28": "completed"}  # the drifts given: 0.16 rad, 1e-11 rad
    for label in trajs:
        assert f"{label} ({outcomes[label]}): velocity norm {trajs[label].velocity_norm:.4g}" in dom
    assert "drift 0.16 rad" in dom and "drift 1e-11 rad" in dom
    corner = px[:80, :400]
    for label in trajs:
        rgb = np.array([int(COLORS[label][i:i + 2], 16) for i in (1, 3, 5)])
        assert np.count_nonzero(np.abs(corner - rgb).sum(axis=2) < 30) >= 100, label  # a 14 x 14 swatch
    bottom = px[300:]  # the floor under the robots: grey (r = g = b), where the background is blue
    grey = (np.ptp(bottom, axis=2) < 12) & (bottom.min(axis=2) > 120)
    assert np.mean(grey) > 0.2


SLIDER = """<robot name="slider"><link name="base"/><link name="l1"/><link name="l0"/><link name="l2"/>
  <link name="tip"/>
  <joint name="turn" type="revolute"><parent link="base"/><child link="l1"/><origin xyz="0 0 0.3"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="lift" type="revolute"><parent link="l1"/><child link="l0"/><origin xyz="0 0 0.1"/>
    <axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="slide" type="prismatic"><parent link="l0"/><child link="l2"/><origin xyz="0.1 0 0"/>
    <axis xyz="1 0 0"/><limit lower="0" upper="0.6" effort="1" velocity="1"/></joint>
  <joint name="tipj" type="fixed"><parent link="l2"/><child link="tip"/><origin xyz="0.1 0 0"/></joint>
</robot>"""


def test_a_prismatic_link_is_stretched_in_every_frame(tmp_path):
    """Simple shapes: the cylinder to a prismatic joint carries a scale track whose
    length along its axis is the joint's distance in that frame (meshcat's frame
    recorder alone would keep the first frame's length)."""
    import dataclasses

    urdf = tmp_path / "slider.urdf"
    urdf.write_text(SLIDER)
    robot = extjac.load_robot(urdf)
    assert robot.visual_model.ngeoms == 0
    x = np.stack([np.linspace(0.0, 1.0, 11), np.linspace(0.0, 0.3, 11), np.linspace(0.0, 0.5, 11)], axis=1)
    traj = _still(problem_like(), x[0])
    traj = dataclasses.replace(traj, theta=np.linspace(0.0, 1.0, 11), x=x)
    page = write_animation_html(robot, {"slide": traj}, tmp_path / "slide.html", frame="tip", fps=10,
                                seconds=1.0).path
    cmds, arrays = page_data(page)
    (animation,) = [c for c in cmds if c["type"] == "set_animation"]
    clips = {a["path"]: a["clip"] for a in animation["animations"]}
    link = robot.model.getJointId("slide")
    tracks = {t["name"]: t for t in clips[f"/meshcat/extjac/slide/shapes/link{link:03d}"]["tracks"]}
    scale = array(tracks[".scale"]["values"], arrays).reshape(-1, 3)
    frames = np.linspace(0.0, 1.0, 10)
    expected = 0.1 + np.interp(frames, traj.theta, x[:, 2])  # the joint's offset plus its travel (m)
    assert np.allclose(scale[:, 1], expected, atol=1e-6) and np.allclose(scale[:, [0, 2]], 1.0)
    # joints' spheres are rigid: no scale track
    assert ".scale" not in {t["name"] for t in clips[f"/meshcat/extjac/slide/shapes/joint{link:03d}"]["tracks"]}


def problem_like():
    """A one-method Trajectory to replace fields of (the first of Problem 1's, solved here)."""
    from extjac.solver import SolveOptions
    from extjac.solver import solve as run

    task = extjac.FrameTaskMap(extjac.load_robot("polycrank"), "tool", "position")
    x0 = np.array(pc.PROBLEM_1.x0)
    return run(task, PseudoInverse(), x0, task.value(x0), SolveOptions(theta_max=0.1, n_samples=3))


def test_the_floor_is_below_a_robot_that_reaches_below_its_base(tmp_path):
    """UR5's forearm hangs below z = 0 at this start: the floor goes below its lowest
    joint, where otherwise it sits at z = 0."""
    import pinocchio as pin

    robot = extjac.load_robot("ur5")
    task = extjac.FrameTaskMap(robot, robot.default_frame, "position")
    x0 = np.array([0.0, 0.4, 1.8, 0.0, 0.0, 0.0])
    traj = solve(task, PseudoInverse(), x0, task.value(x0) + np.array([0.0, 0.03, 0.0]),
                 SolveOptions(theta_max=2.0, n_samples=11))
    data = robot.model.createData()
    lowest = np.inf
    for x in traj.x:
        pin.forwardKinematics(robot.model, data, robot.q_from_x(x))
        lowest = min(lowest, min(data.oMi[j].translation[2] for j in range(robot.model.njoints)))
    assert lowest < -0.1
    cmds = commands(write_animation_html(robot, {"pinv": traj}, tmp_path / "ur5.html", seconds=0.5).path)
    floor = [c["matrix"][14] for c in cmds if c["type"] == "set_transform" and c["path"] == "/meshcat/extjac/floor"]
    assert floor[-1] < lowest


def test_side_by_side_copies_do_not_overlap(polycrank_robot, problem1, tmp_path):
    """Every joint of one copy stays on its own side of the next copy along y, in every
    frame (the copies' offsets read from the page, the joints from Pinocchio)."""
    import pinocchio as pin

    page = write_animation_html(polycrank_robot, problem1, tmp_path / "side.html", seconds=1.0).path
    offsets = {c["path"].rsplit("/", 1)[1]: c["matrix"][13] for c in commands(page) if c["type"] == "set_transform"
               and c["path"] in ("/meshcat/extjac/pinv", "/meshcat/extjac/eq28")}
    data = polycrank_robot.model.createData()

    def ys(label):
        out = []
        for x in problem1[label].x:
            pin.forwardKinematics(polycrank_robot.model, data, polycrank_robot.q_from_x(x))
            out += [data.oMi[j].translation[1] + offsets[label] for j in range(polycrank_robot.model.njoints)]
        return np.array(out)

    left, right = sorted(("pinv", "eq28"), key=lambda k: offsets[k])
    assert ys(left).max() + 0.2 < ys(right).min()


def test_pages_are_the_same_however_often_they_are_made(polycrank_robot, problem1, tmp_path):
    first = write_animation_html(polycrank_robot, problem1, tmp_path / "a.html", seconds=0.5).path
    second = write_animation_html(polycrank_robot, problem1, tmp_path / "b.html", seconds=0.5).path
    assert first.read_bytes() == second.read_bytes()


def test_a_trajectory_with_nan_is_refused(polycrank_robot, problem1, tmp_path):
    import dataclasses

    bad = dataclasses.replace(problem1["pinv"], x=problem1["pinv"].x * np.nan)
    with pytest.raises(InvalidValueError, match=r"cannot animate 'pinv': its trajectory holds non-finite"):
        write_animation_html(polycrank_robot, {"pinv": bad}, tmp_path / "nan.html")
    assert not (tmp_path / "nan.html").exists()


@pytest.mark.parametrize("options, message", [
    ({"fps": 0}, r"fps \(frames a second\) must be an integer in \[1, 120\], got 0"),
    ({"fps": 2.5}, r"fps \(frames a second\) must be an integer"),
    ({"fps": True}, r"fps \(frames a second\) must be an integer"),
    ({"seconds": 0.0}, r"seconds must be a finite number in \[0.1, 600.0\], got 0.0"),
    ({"seconds": float("nan")}, r"seconds must be a finite number"),
    ({"seconds": "6"}, r"seconds must be a finite number"),
    ({"seconds": 10**400}, r"seconds must be a finite number"),
    ({"seconds": np.timedelta64(6, "s")}, r"seconds must be a finite number"),
    ({"seconds": np.complex128(6 + 1j)}, r"seconds must be a finite number"),
])
def test_bad_frame_rates_and_lengths_are_refused(polycrank_robot, problem1, tmp_path, options, message):
    with pytest.raises(InvalidValueError, match=message):
        write_animation_html(polycrank_robot, problem1, tmp_path / "x.html", **options)
    with pytest.raises(InvalidValueError, match=message):
        build_animation(polycrank_robot, problem1, **options)
    assert not (tmp_path / "x.html").exists() and not psutil.Process().children(recursive=True)
